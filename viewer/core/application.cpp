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
    : job_(options.clock, options.debounce), auto_rerun_(options.auto_rerun), player_(options.clock) {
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
  if (meshes_only_) {  // back from meshes without their simulation
    meshes_only_ = false;
    source_ = ViewSource::reconstruction;
    player_.close();
  }
  meshes_key_.clear();  // the meshes follow the new folder
  return true;
}

namespace {

// A mesh file that is not a numbered particle file (surfrec's own meshes never are): played as a mesh.
bool opens_as_mesh(const fs::path& file) {
  return is_mesh_file(file) && !io::parse_frame_name(io::display(file.filename()));
}

}  // namespace

bool Application::open_path(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return count_frames(path) > 0 ? open_folder(path) : open_meshes(path);
  if (!fs::exists(path, ec)) {
    post(Message::Level::error, io::display(path) + ": no such file or folder");
    return false;
  }
  if (opens_as_mesh(path)) return open_meshes(path);
  if (!open_folder(path.parent_path())) return false;
  for (const auto& f : folder_.frames())
    if (fs::equivalent(f.path, path, ec)) return select_frame(f.number);
  post(Message::Level::warning, io::display(path.filename()) + " is not a frame of " + folder_.sequence().pattern);
  return true;
}

bool Application::open_meshes(const fs::path& path) {
  try {
    std::error_code ec;
    const std::string hash = config_.validation().ok ? config_.validation().hash : "";
    MeshSequence seq = fs::is_directory(path, ec) ? find_mesh_sequence(path, hash) : single_mesh(path);
    if (fs::is_directory(path, ec) && !hash.empty() && !seq.config_hash.empty() && seq.config_hash != hash)
      post(Message::Level::warning, "no meshes of the current configuration (" + hash + ") in " + io::display(path) +
                                        "; showing those of configuration " + seq.config_hash);
    post(Message::Level::info, "playing " + seq.description);
    folder_.close();
    meshes_only_ = true;
    source_ = ViewSource::meshes;
    meshes_key_.clear();
    player_.open(std::move(seq));
    return true;
  } catch (const std::exception& e) {
    post(Message::Level::error, e.what());
    return false;
  }
}

void Application::show_computed_meshes(bool on) {
  if (meshes_only_) return;  // nothing else to show
  source_ = on ? ViewSource::meshes : ViewSource::reconstruction;
  if (!on) player_.playback().pause();
  meshes_key_.clear();
}

void Application::follow_configuration() {
  if (!folder_.is_open()) return;
  const Validation& v = config_.validation();
  if (!v.ok) return;
  const auto& frames = folder_.frames();
  const std::string key = folder_.folder().string() + "|" + std::to_string(frames.size()) + "|" +
                          std::to_string(frames.front().number) + "|" + std::to_string(frames.back().number) + "|" +
                          v.hash + "|" + v.format;
  if (key == meshes_key_) return;
  meshes_key_ = key;
  const auto selected = folder_.selected_index();
  player_.open(meshes_of_frames(frames, v.hash, v.format));
  if (selected) player_.seek(*selected);
  synced_selection_ = player_.position();
  std::size_t computed = 0;
  for (const auto s : player_.cache().statuses()) computed += s != FrameStatus::not_computed;
  post(Message::Level::info, "showing the meshes of configuration " + v.hash + ": " + std::to_string(computed) + " of " +
                                 std::to_string(frames.size()) + " frames computed");
}

void Application::update_meshes() {
  if (!meshes_only_) follow_configuration();
  if (!player_.is_open()) return;
  const BatchProgress progress = batch_.progress();
  if (progress.finished != batch_finished_seen_) {  // the batch wrote meshes
    batch_finished_seen_ = progress.finished;
    player_.cache().rescan();
  }
  const bool linked = !meshes_only_ && folder_.is_open();
  if (linked) {  // the frame picked in the simulation panel moves the play head
    const auto selected = folder_.selected_index();
    if (selected && *selected != synced_selection_ && *selected != player_.position()) player_.seek(*selected);
  }
  player_.update();
  if (linked && folder_.selected_index() != player_.position()) folder_.select_index(player_.position());
  synced_selection_ = player_.position();
}

bool Application::compute_shown_frame() {
  const MeshFrame* frame = player_.frame();
  if (!frame || frame->particles.empty() || meshes_only_) {
    post(Message::Level::error, "this frame has no particle file here to reconstruct it from; open its simulation folder");
    return false;
  }
  player_.playback().pause();
  rerun();
  return true;
}

bool Application::compute_missing_frames() {
  const auto missing = player_.missing_frames();
  if (missing.empty()) {
    post(Message::Level::info, "every frame of the sequence has its mesh");
    return false;
  }
  const Validation& v = config_.validation();
  if (!v.ok) {
    post(Message::Level::error, "invalid parameter: " + v.message);
    return false;
  }
  std::string error;
  if (!batch_.start({folder_.folder(), missing, config_.document(), batch_threads, false}, &error)) {
    post(Message::Level::error, "batch: " + error);
    return false;
  }
  post(Message::Level::info, "computing the " + std::to_string(missing.size()) + " missing frames on " +
                                 std::to_string(batch_threads) + " threads");
  return true;
}

bool Application::select_frame(long long number) {
  if (!folder_.select_number(number)) {
    post(Message::Level::error, folder_.error());
    return false;
  }
  return true;
}

bool Application::step_frame(int delta) {
  if (source_ != ViewSource::meshes) return folder_.step(delta);
  player_.playback().step(delta);  // the simulation panel's selection follows in update()
  return player_.is_open();
}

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
  if (auto_rerun_ && source_ == ViewSource::reconstruction) {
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
  take_reconstruction_result();
  take_batch_outcome();
  if (source_ == ViewSource::meshes) update_meshes();
}

void Application::take_reconstruction_result() {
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
        if (player_.is_open() && result->config_hash == player_.sequence().config_hash)  // the sequence gains it
          if (const auto index = player_.index_of_particles(result->input)) player_.cache().insert(*index, result->mesh);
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
}

void Application::take_batch_outcome() {
  if (auto outcome = batch_.take_outcome()) {
    if (player_.is_open()) player_.cache().rescan();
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
