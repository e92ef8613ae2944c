#include "core/batch_job.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <condition_variable>
#include <exception>
#include <fstream>
#include <new>

#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;

int default_thread_count() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

BatchJob::~BatchJob() {
  cancel();
  if (thread_.joinable()) thread_.join();
}

void BatchJob::join_finished() {
  if (thread_.joinable()) thread_.join();
}

bool BatchJob::start(BatchRequest request, std::string* error) {
  std::lock_guard lock(mutex_);
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (progress_.running) return fail("a batch is already running");
  if (request.frames.empty()) return fail("no frames to reconstruct; open a simulation folder first");
  join_finished();
  progress_ = BatchProgress{true, 0, request.frames.size(), 0, ""};
  outcome_.reset();
  ctx_ = std::make_shared<Context>();
  std::shared_ptr<Context> ctx = ctx_;
  thread_ = std::thread([this, request = std::move(request), ctx] {
    BatchOutcome outcome;
    const auto start = std::chrono::steady_clock::now();
    try {
      batch::BatchOptions options;
      options.threads = request.threads > 0 ? request.threads : default_thread_count();
      options.force = request.force;
      auto on_frame = [this](const batch::FrameResult& r, std::size_t finished, std::size_t total) {
        std::lock_guard lock(mutex_);
        progress_.finished = finished;
        progress_.total = total;
        if (r.status == batch::FrameResult::Status::failed) ++progress_.failed;
        progress_.last = "frame " + std::to_string(r.number) + " " + batch::status_name(r.status) +
                         (r.status == batch::FrameResult::Status::failed ? ": " + r.message : "");
      };
      batch::BatchPlan plan;
      outcome.results = batch::run_batch(request.frames, request.config, options, *ctx, on_frame, &plan);
      outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const config::Settings settings = config::build_settings(request.config);
      const std::string hash = config::config_hash(settings.effective);
      outcome.summary = request.folder / ("surfrec_batch_" + hash);
      for (const auto& r : outcome.results) {
        outcome.done += r.status == batch::FrameResult::Status::done;
        outcome.skipped += r.status == batch::FrameResult::Status::skipped;
        outcome.failed += r.status == batch::FrameResult::Status::failed;
        outcome.cancelled = outcome.cancelled || r.status == batch::FrameResult::Status::cancelled;
      }
      const nlohmann::json extra = {{"config_hash", hash},
                                    {"folder", io::display(fs::absolute(request.folder))},
                                    {"threads", plan.threads},
                                    {"concurrent_frames", plan.concurrent_frames},
                                    {"threads_per_frame", plan.threads_per_frame},
                                    {"seconds", outcome.seconds}};
      batch::write_summary(outcome.results, outcome.summary, extra);
    } catch (const std::bad_alloc&) {
      outcome.error = "batch: out of memory";
    } catch (const std::exception& e) {
      outcome.error = std::string("batch: ") + e.what();
    }
    std::lock_guard lock(mutex_);
    outcome_ = std::move(outcome);
    progress_.running = false;
  });
  return true;
}

void BatchJob::cancel() {
  std::lock_guard lock(mutex_);
  if (ctx_ && progress_.running) ctx_->request_cancel();
}

BatchProgress BatchJob::progress() const {
  std::lock_guard lock(mutex_);
  return progress_;
}

std::optional<BatchOutcome> BatchJob::take_outcome() {
  std::lock_guard lock(mutex_);
  std::optional<BatchOutcome> out = std::move(outcome_);
  outcome_.reset();
  return out;
}

bool BatchJob::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard lock(mutex_);
      if (!progress_.running) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

namespace {

std::string sanitized(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return s;
}

void write_text(const fs::path& path, const std::string& text) {
  io::write_atomically(path, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) throw IoError(path, "write failed");
  });
}

}  // namespace

SlurmFiles write_slurm_job(const SlurmRequest& request) {
  if (request.frames.empty()) throw InvalidInput("no frames for the Slurm job; open a simulation folder first");
  const config::Settings settings = config::build_settings(request.config);
  const fs::path folder = fs::absolute(request.folder);
  const std::string hash = config::config_hash(settings.effective);
  const std::string config_name = sanitized(request.config_name.empty() ? "viewer" : request.config_name);
  const std::string base = "surfrec_" + config_name + "_" + sanitized(folder.filename().string());
  fs::create_directories(folder / "logs");

  nlohmann::json frozen = settings.effective;
  frozen["cluster"] = batch::to_json(request.cluster);
  SlurmFiles files;
  files.config_copy = folder / (base + "_" + hash + ".json");
  write_text(files.config_copy, frozen.dump(2) + "\n");

  batch::SlurmJob job;
  job.cluster = request.cluster;
  job.surfrec = request.surfrec;
  job.config = files.config_copy;
  job.folder = folder;
  job.pattern = request.pattern;
  for (const auto& f : request.frames) job.frames.push_back(f.number);
  job.output_dir = folder;
  job.log_dir = folder / "logs";
  job.job_name = sanitized("surfrec_" + config_name);
  const batch::SlurmScripts scripts = batch::make_slurm_scripts(job);
  files.array_script = folder / (base + ".sbatch");
  files.summary_script = folder / (base + "_summary.sbatch");
  write_text(files.array_script, scripts.array_script);
  write_text(files.summary_script, scripts.summary_script);
  std::error_code ec;
  fs::permissions(files.array_script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
  files.tasks = scripts.tasks;
  files.frames_per_task = scripts.frames_per_task;
  return files;
}

}  // namespace surfrec::viewer
