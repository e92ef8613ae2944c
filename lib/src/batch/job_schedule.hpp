#pragma once
// The scheduling `surfrec batch` and `surfrec post` share (private header): the jobs that need
// work run, the first alone with all threads (its own peak is the plan's per-job estimate), the
// rest as many at a time as threads and memory allow, each worker with its own components; a job
// that fails is reported and the others go on.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <vector>

#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/context.hpp"

namespace surfrec::batch::detail {

/// A job's context: cancelled when the whole run is; its stages are not reported.
class JobContext final : public Context {
 public:
  explicit JobContext(const Context& run) : run_(run) {}
  bool cancelled() const override { return run_.cancelled() || Context::cancelled(); }

 private:
  const Context& run_;
};

/// Runs job `index` (into the results) on one worker, its own peak measured as `peak` says. It
/// never throws: the outcome is in the job's FrameResult (see run_guarded()).
using JobRun = std::function<void(std::size_t index, PeakKind peak)>;
/// Makes a worker (its own components) whose jobs may use `budget_bytes` of memory each.
using WorkerFactory = std::function<JobRun(std::uint64_t budget_bytes)>;

/// Calls `work` and stores what it returns in `result` (keeping its frame number); Cancelled, out
/// of memory and any error become the status and message instead.
void run_guarded(FrameResult& result, const Context& run_ctx, const std::function<FrameResult()>& work);

/// Serialises the per-job callback: counts finished jobs, calls `on_frame` one at a time.
class Reporter {
 public:
  Reporter(const FrameCallback& on_frame, std::size_t total) : on_frame_(on_frame), total_(total) {}
  void operator()(const FrameResult& result);

 private:
  const FrameCallback& on_frame_;
  std::size_t total_, finished_ = 0;
  std::mutex mutex_;
};

/// Fills `result` from the sidecar of its mesh (a job that is skipped as current); a sidecar that
/// cannot be read leaves the figures 0.
void take_sidecar_metrics(FrameResult& result);

/// Marks every job whose output `is_current(i)` says is up to date as skipped (its sidecar's
/// figures taken, reported) unless `force`, and every other one as not started; returns the
/// indices of the others, the jobs to run.
std::vector<std::size_t> skip_current_jobs(std::vector<FrameResult>& results, bool force,
                                           const std::function<bool(std::size_t)>& is_current,
                                           const std::function<void(const FrameResult&)>& report);

/// Removes the temporaries ("<output>.tmp-<n>") that a killed run left beside any of `outputs`.
void remove_stale_temporaries(const std::vector<std::filesystem::path>& outputs);

/// Runs the jobs `todo` (indices into `results`, whose entries the workers fill) with `threads`
/// in total and `limit` bytes for all concurrent jobs. `before_start` sees the plan when it is
/// chosen, before the concurrent jobs start (it may set config_sets_budget and frame_budget_bytes).
/// Jobs not started because `ctx` was cancelled keep the status they had.
/// \return the plan, with the process's peak at the end
BatchPlan run_jobs(const std::vector<std::size_t>& todo, const std::vector<FrameResult>& results, int threads,
                   std::uint64_t limit, const WorkerFactory& make_worker,
                   const std::function<void(BatchPlan&)>& before_start, Context& ctx);

}  // namespace surfrec::batch::detail
