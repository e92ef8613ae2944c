#pragma once
/// \file
/// \brief Reconstruction of the displayed frame on one worker thread: debounced, coalescing
/// requests, cancellation, progress, and a result with the mesh kept in memory for display.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress_context.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::viewer {

/// \brief The clock debouncing uses; injectable so tests control time.
using Clock = std::function<std::chrono::steady_clock::time_point()>;

/// \brief What to reconstruct.
struct ReconstructionRequest {
  std::filesystem::path input;  ///< particle file
  long long frame = 0;          ///< its frame number (reported back)
  nlohmann::json config;        ///< configuration (validated by the worker)
};

/// \brief Outcome of one run.
struct ReconstructionResult {
  enum class Status { done, failed, cancelled };
  Status status = Status::failed;
  std::uint64_t id = 0;             ///< increases with every run
  long long frame = 0;
  std::filesystem::path input;
  std::filesystem::path mesh_path;  ///< the mesh written, named like `surfrec frame` names it
  std::string config_hash;
  std::string error;                ///< what went wrong (failed runs)
  batch::FrameResult frame_result;  ///< statistics (stages include "read" and "write")
  nlohmann::json metrics;           ///< batch::metrics_json of frame_result
  std::vector<std::string> warnings;
  std::shared_ptr<const TriangleMesh> mesh;        ///< the written mesh, for display (done runs)
  std::shared_ptr<const ParticleSet> particles;    ///< the frame's particles, for display (done runs)
  std::vector<float> densities;                    ///< per-particle densities of the level set (may be empty)
};

/// \brief Runs one frame at a time on a worker thread.
///
/// request() records a request and restarts the debounce interval; update(), called once per UI
/// frame, hands the newest request to the worker once the interval has passed since the last
/// request. Requests in between coalesce: only the newest runs. Handing over a request while
/// another runs cancels the running one (its result is dropped). Every call returns at once.
class ReconstructionJob {
 public:
  /// \brief What the job is doing.
  enum class State { idle, waiting, running };

  /// \param clock    time source for debouncing
  /// \param debounce interval after the last request before it runs
  explicit ReconstructionJob(Clock clock = std::chrono::steady_clock::now,
                             std::chrono::milliseconds debounce = std::chrono::milliseconds(300));
  /// \brief Cancels a running reconstruction and joins the worker.
  ~ReconstructionJob();
  ReconstructionJob(const ReconstructionJob&) = delete;
  ReconstructionJob& operator=(const ReconstructionJob&) = delete;

  /// \brief The debounce interval.
  std::chrono::milliseconds debounce() const { return debounce_; }
  /// \brief Changes the debounce interval.
  void set_debounce(std::chrono::milliseconds debounce) { debounce_ = debounce; }

  /// \brief Records a request; it runs after the debounce interval (see update()).
  void request(ReconstructionRequest request);
  /// \brief Runs a request at once (cancelling a running one).
  void request_now(ReconstructionRequest request);
  /// \brief Submits a pending request whose debounce interval has passed. Call once per UI frame.
  void update();
  /// \brief Drops a pending request and cancels the running one (its result has status cancelled).
  void cancel();

  /// \brief Idle, waiting (debouncing) or running.
  State state() const;
  /// \brief Progress of the running reconstruction.
  ProgressSnapshot progress() const;
  /// \brief The newest finished result not yet taken, or null.
  std::shared_ptr<const ReconstructionResult> take_result();
  /// \brief Number of reconstructions handed to the worker so far.
  std::uint64_t runs_started() const;
  /// \brief Blocks until nothing is pending or running (the UI never calls this; tests and
  /// screenshot mode do). Pending requests are submitted without waiting for the debounce.
  /// \return false on timeout
  bool wait_idle(std::chrono::milliseconds timeout);

 private:
  void submit_locked(ReconstructionRequest request);
  void worker();
  std::shared_ptr<ReconstructionResult> run(const ReconstructionRequest& request, std::uint64_t id, ProgressContext& ctx);

  Clock clock_;
  std::chrono::milliseconds debounce_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::optional<ReconstructionRequest> pending_;   // debouncing
  std::chrono::steady_clock::time_point pending_since_{};
  std::optional<ReconstructionRequest> next_;      // handed over, not yet picked up
  std::uint64_t next_id_ = 0, running_id_ = 0;
  bool running_ = false, stopping_ = false, explicit_cancel_ = false;
  std::shared_ptr<ProgressContext> context_;
  std::shared_ptr<const ReconstructionResult> result_;
  std::uint64_t runs_started_ = 0;
  std::thread thread_;
};

}  // namespace surfrec::viewer
