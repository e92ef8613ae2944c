#include "core/application.hpp"

#include <cstdio>
#include <exception>
#include <mutex>

#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/post/post_step.hpp"


namespace surfrec::viewer {

namespace fs = std::filesystem;


namespace {

std::string seconds_text(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f s", s);
  return buffer;
}

}  // namespace

Application::Application(ApplicationOptions options)
    : job_(options.clock, options.debounce), auto_rerun_(options.auto_rerun) {
  register_optional_components();
  config_.reset_to_defaults();  // again, now that the optional components are registered
}

void Application::post(Message::Level level, std::string text) {
  messages_.push_back({level, std::move(text), ++message_serial_});
  while (messages_.size() > 200) messages_.pop_front();
}

bool Application::has_error() const {
  for (const auto& m : messages_)
    if (m.level == Message::Level::error) return true;
  return false;
}

bool Application::open_folder(const fs::path& folder) {
  if (!folder_.open(folder)) {
    post(Message::Level::error, folder_.error());
    return false;
  }
  post(Message::Level::info, "opened " + folder_.summary());
  return true;
}

bool Application::select_frame(long long number) {
  if (!folder_.select_number(number)) {
    post(Message::Level::error, folder_.error());
    return false;
  }
  return true;
}

bool Application::step_frame(int delta) { return folder_.step(delta); }

bool Application::load_config(const fs::path& path) {
  if (!config_.load(path)) {
    post(Message::Level::error, config_.error());
    return false;
  }
  try {
    cluster = batch::cluster_settings_from_json(config_.document().value("cluster", nlohmann::json::object()));
  } catch (const std::exception& e) {
    post(Message::Level::warning, std::string("cluster settings ignored: ") + e.what());
  }
  post(Message::Level::info, "loaded configuration " + io::display(path) + " (hash " + config_.validation().hash + ")");
  return true;
}

bool Application::save_config(const fs::path& path) {
  if (!config_.save(path)) {
    post(Message::Level::error, config_.error());
    return false;
  }
  post(Message::Level::info, "saved configuration " + io::display(path) + " (hash " + config_.validation().hash +
                                 "); reproduce with: surfrec frame " + io::display(path) + " --folder DIR --frame N");
  return true;
}

std::optional<ReconstructionRequest> Application::make_request() {
  const auto frame = folder_.selected();
  if (!frame) return std::nullopt;
  return ReconstructionRequest{frame->path, frame->number, config_.document()};
}

void Application::rerun() {
  auto request = make_request();
  if (!request) {
    post(Message::Level::error, "nothing to reconstruct: open a simulation folder first");
    return;
  }
  const Validation& v = config_.validation();
  if (!v.ok) {
    reconstruction_error_ = "invalid parameter: " + v.message;
    post(Message::Level::error, reconstruction_error_);
    return;
  }
  requested_input_ = request->input;
  requested_revision_ = config_.revision();
  job_.request_now(std::move(*request));
}

void Application::cancel() { job_.cancel(); }

void Application::update() {
  if (auto_rerun_) {
    const auto frame = folder_.selected();
    if (frame && (frame->path != requested_input_ || config_.revision() != requested_revision_)) {
      const Validation& v = config_.validation();
      if (!v.ok) {
        if (reported_invalid_revision_ != config_.revision()) {
          reported_invalid_revision_ = config_.revision();
          reconstruction_error_ = "invalid parameter: " + v.message;
          post(Message::Level::error, reconstruction_error_);
        }
      } else {
        requested_input_ = frame->path;
        requested_revision_ = config_.revision();
        job_.request(*make_request());
      }
    }
  }
  job_.update();

  if (auto result = job_.take_result()) {
    last_ = result;
    switch (result->status) {
      case ReconstructionResult::Status::done: {
        current_ = result;
        reconstruction_error_.clear();
        const auto& s = result->frame_result.stats;
        post(Message::Level::info, "frame " + std::to_string(result->frame) + ": " + std::to_string(s.vertices) +
                                       " vertices, " + std::to_string(s.triangles) + " triangles in " +
                                       seconds_text(result->frame_result.seconds) + " -> " +
                                       io::display(result->mesh_path.filename()));
        for (const auto& w : result->warnings) post(Message::Level::warning, w);
        break;
      }
      case ReconstructionResult::Status::failed:
        reconstruction_error_ = result->error;
        post(Message::Level::error, result->error);
        break;
      case ReconstructionResult::Status::cancelled:
        post(Message::Level::info, result->error);
        break;
    }
  }

  if (auto outcome = batch_.take_outcome()) {
    if (!outcome->error.empty()) {
      post(Message::Level::error, outcome->error);
    } else {
      post(outcome->failed ? Message::Level::warning : Message::Level::info,
           "batch: " + std::to_string(outcome->results.size()) + " frames, " + std::to_string(outcome->done) + " done, " +
               std::to_string(outcome->skipped) + " skipped (current), " + std::to_string(outcome->failed) + " failed" +
               (outcome->cancelled ? ", cancelled" : "") + " in " + seconds_text(outcome->seconds) + "; summary " +
               io::display(outcome->summary) + ".json");
      for (const auto& r : outcome->results)
        if (r.status == batch::FrameResult::Status::failed)
          post(Message::Level::error, "batch frame " + std::to_string(r.number) + ": " + r.message);
    }
    last_batch_ = std::move(outcome);
  }
}

bool Application::start_batch() {
  if (!folder_.is_open()) {
    post(Message::Level::error, "open a simulation folder before starting a batch");
    return false;
  }
  const Validation& v = config_.validation();
  if (!v.ok) {
    post(Message::Level::error, "invalid parameter: " + v.message);
    return false;
  }
  if (batch_writes_slurm) {
    try {
      SlurmRequest request;
      request.folder = folder_.folder();
      request.pattern = folder_.sequence().pattern;
      request.frames = folder_.frames();
      request.config = config_.document();
      request.cluster = cluster;
      request.surfrec = surfrec_executable.empty() ? fs::path("surfrec") : surfrec_executable;
      if (!config_.path().empty()) request.config_name = config_.path().stem().string();
      last_slurm_ = write_slurm_job(request);
      post(Message::Level::info, "wrote " + io::display(last_slurm_->array_script) + " (" +
                                     std::to_string(last_slurm_->tasks) + " array tasks) and " +
                                     io::display(last_slurm_->summary_script.filename()) + "; submit with: sbatch " +
                                     io::display(last_slurm_->array_script));
      return true;
    } catch (const std::exception& e) {
      post(Message::Level::error, std::string("slurm: ") + e.what());
      return false;
    }
  }
  BatchRequest request{folder_.folder(), folder_.frames(), config_.document(), batch_threads, batch_force};
  std::string error;
  if (!batch_.start(std::move(request), &error)) {
    post(Message::Level::error, "batch: " + error);
    return false;
  }
  post(Message::Level::info, "batch started: " + std::to_string(folder_.frame_count()) + " frames on " +
                                 std::to_string(batch_threads) + " threads");
  return true;
}

}  // namespace surfrec::viewer
