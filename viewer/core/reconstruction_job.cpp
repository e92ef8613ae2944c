#include "core/reconstruction_job.hpp"

#include <algorithm>
#include <exception>
#include <new>

#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"

namespace surfrec::viewer {

ReconstructionJob::ReconstructionJob(Clock clock, std::chrono::milliseconds debounce)
    : clock_(std::move(clock)), debounce_(debounce), thread_([this] { worker(); }) {}

ReconstructionJob::~ReconstructionJob() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    pending_.reset();
    next_.reset();
    if (context_) context_->request_cancel();
  }
  wake_.notify_all();
  thread_.join();
}

void ReconstructionJob::request(ReconstructionRequest request) {
  std::lock_guard lock(mutex_);
  pending_ = std::move(request);
  pending_since_ = clock_();
}

void ReconstructionJob::request_now(ReconstructionRequest request) {
  std::lock_guard lock(mutex_);
  pending_.reset();
  submit_locked(std::move(request));
}

void ReconstructionJob::update() {
  std::lock_guard lock(mutex_);
  if (pending_ && clock_() - pending_since_ >= debounce_) {
    ReconstructionRequest r = std::move(*pending_);
    pending_.reset();
    submit_locked(std::move(r));
  }
}

void ReconstructionJob::submit_locked(ReconstructionRequest request) {
  next_ = std::move(request);
  ++runs_started_;
  if (running_ && context_) context_->request_cancel();  // superseded
  wake_.notify_one();
}

void ReconstructionJob::cancel() {
  std::lock_guard lock(mutex_);
  pending_.reset();
  next_.reset();
  if (running_ && context_) {
    explicit_cancel_ = true;
    context_->request_cancel();
  }
}

ReconstructionJob::State ReconstructionJob::state() const {
  std::lock_guard lock(mutex_);
  if (running_ || next_) return State::running;
  if (pending_) return State::waiting;
  return State::idle;
}

ProgressSnapshot ReconstructionJob::progress() const {
  std::shared_ptr<ProgressContext> ctx;
  {
    std::lock_guard lock(mutex_);
    if (!running_) return {};
    ctx = context_;
  }
  return ctx ? ctx->snapshot() : ProgressSnapshot{};
}

std::shared_ptr<const ReconstructionResult> ReconstructionJob::take_result() {
  std::lock_guard lock(mutex_);
  return std::exchange(result_, nullptr);
}

std::uint64_t ReconstructionJob::runs_started() const {
  std::lock_guard lock(mutex_);
  return runs_started_;
}

bool ReconstructionJob::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (pending_) {
    ReconstructionRequest r = std::move(*pending_);
    pending_.reset();
    submit_locked(std::move(r));
  }
  return finished_.wait_for(lock, timeout, [&] { return !running_ && !next_; });
}

void ReconstructionJob::worker() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || next_.has_value(); });
    if (stopping_) return;
    const ReconstructionRequest request = std::move(*next_);
    next_.reset();
    const std::uint64_t id = ++next_id_;
    auto ctx = std::make_shared<ProgressContext>();
    context_ = ctx;
    running_ = true;
    explicit_cancel_ = false;
    lock.unlock();
    std::shared_ptr<ReconstructionResult> result = run(request, id, *ctx);
    lock.lock();
    running_ = false;
    // A run superseded by a newer request is dropped; an explicit cancel is reported.
    const bool superseded = next_.has_value() && !explicit_cancel_;
    if (!superseded && !stopping_) result_ = std::move(result);
    finished_.notify_all();
  }
}

std::shared_ptr<ReconstructionResult> ReconstructionJob::run(const ReconstructionRequest& request, std::uint64_t id,
                                                             ProgressContext& ctx) {
  auto result = std::make_shared<ReconstructionResult>();
  result->id = id;
  result->frame = request.frame;
  result->input = request.input;
  const std::string where = "frame " + std::to_string(request.frame) + " (" + io::display(request.input) + ")";
  try {
    recon::Reconstructor reconstructor(request.config);
    result->config_hash = reconstructor.config_hash();
    result->mesh_path =
        batch::mesh_path_for(request.input, "", result->config_hash, reconstructor.settings().output.format);
    io::mesh_formats().for_path(result->mesh_path, true);

    batch::Frame data = batch::reconstruct_frame(request.input, reconstructor, ctx, batch::PeakKind::process, true);
    batch::FrameResult frame = batch::write_frame(data, result->mesh_path, reconstructor, ctx);
    frame.number = request.frame;
    result->warnings = frame.stats.warnings;
    for (const auto& w : ctx.warnings()) result->warnings.push_back(w);
    result->metrics = batch::metrics_json(frame);
    result->frame_result = std::move(frame);
    recon::Reconstruction& rec = data.reconstruction;
    split_quads(rec.mesh);  // the renderer draws triangles; the file keeps the quads
    result->mesh = std::make_shared<const TriangleMesh>(std::move(rec.mesh));
    result->particles = std::make_shared<const ParticleSet>(
        rec.filtered_particles ? std::move(*rec.filtered_particles) : std::move(data.particles));
    result->densities = std::move(rec.densities);
    result->status = ReconstructionResult::Status::done;
  } catch (const Cancelled&) {
    result->status = ReconstructionResult::Status::cancelled;
    result->error = "reconstruction of " + where + " cancelled";
  } catch (const ConfigError& e) {
    result->status = ReconstructionResult::Status::failed;
    result->error = "invalid parameter: " + std::string(e.what());
  } catch (const std::bad_alloc&) {
    result->status = ReconstructionResult::Status::failed;
    result->error = "out of memory while reconstructing " + where +
                    "; use a larger cube_size, or a memory_budget_mb below the free memory so that such a frame stops "
                    "before allocating";
  } catch (const std::exception& e) {
    result->status = ReconstructionResult::Status::failed;
    result->error = where + ": " + e.what();
  }
  return result;
}

}  // namespace surfrec::viewer
