#pragma once
/// \file
/// \brief Reconstructing many frames in parallel, resumably, with per-frame fault tolerance.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::batch {

struct BatchPlan;

/// \brief How a batch runs.
struct BatchOptions {
  std::filesystem::path output_dir;  ///< empty: next to each input
  int threads = 0;                   ///< total OpenMP threads; 0 = all hardware threads
  bool force = false;                ///< redo frames whose output is current
  /// Memory for all concurrent frames together, bytes (`surfrec batch --memory`);
  /// 0 = platform::default_memory_budget_bytes() (80 % of the RAM or of the Slurm job's memory).
  std::uint64_t memory_limit_bytes = 0;
  /// Called once when the plan is chosen (after the frames that run alone), before the others start.
  std::function<void(const BatchPlan& plan)> on_plan;
};

/// \brief How the frames were split over threads and memory (reported in summaries), and the
/// process's peak memory over the batch.
struct BatchPlan {
  int threads = 1;             ///< total
  int concurrent_frames = 1;   ///< frames reconstructed at the same time
  int threads_per_frame = 1;   ///< OpenMP threads inside each frame
  std::uint64_t memory_limit_bytes = 0;    ///< for all concurrent frames together
  std::uint64_t frame_estimate_bytes = 0;  ///< one frame's peak memory the plan assumes (before headroom)
  /// Where frame_estimate_bytes comes from: "rss" (the measured peak of frame `estimate_frame`,
  /// which ran alone) or "accounted" (its accounted peak, when that is larger), "default" (no frame
  /// succeeded alone: 256 MB assumed), or "none" (nothing to run).
  std::string estimate_source = "none";
  long long estimate_frame = 0;            ///< the frame number measured (if measured)
  /// The `memory_budget_mb` each frame ran with: memory_limit_bytes / concurrent_frames, or the
  /// configuration's own value (then config_sets_budget).
  std::uint64_t frame_budget_bytes = 0;
  bool config_sets_budget = false;         ///< the configuration sets memory_budget_mb (> 0) itself
  std::uint64_t process_peak_rss_bytes = 0;  ///< the process's peak resident memory at the end of the batch
};

/// \brief Headroom of the plan: frames at a time = limit / (headroom × frame estimate).
inline constexpr double plan_headroom = 1.25;

/// \brief Frames at a time and threads per frame for `remaining` frames that each need
/// `frame_estimate_bytes`: min(threads, remaining, floor(limit / (plan_headroom × estimate))),
/// at least 1; threads_per_frame = threads / concurrent_frames. Sets those and memory_limit_bytes,
/// frame_estimate_bytes, threads and frame_budget_bytes (= limit / concurrent_frames) of the result.
BatchPlan plan_frames(int threads, std::size_t remaining, std::uint64_t memory_limit_bytes,
                      std::uint64_t frame_estimate_bytes);

/// \brief The plan as JSON (the summary's `"plan"` object).
nlohmann::json plan_json(const BatchPlan& plan);

/// \brief Called after each frame (from worker threads, one call at a time).
using FrameCallback = std::function<void(const FrameResult& result, std::size_t finished, std::size_t total)>;

/// \brief Reconstructs `frames` with the configuration `config` (validated first).
///
/// Frames whose output is current are skipped (unless `force`). The first frame that needs work
/// runs alone with all threads (if it fails, the next one, until one succeeds) and its own peak
/// memory is measured (PeakKind::rss); that, or its accounted peak if larger (each frame's budget
/// must hold its reserved working set), is the plan's frame estimate (plan_frames()): the
/// rest run `concurrent_frames` at a time, as many as threads and the memory limit allow, each
/// with threads / concurrent_frames threads inside and, unless the configuration sets
/// `memory_budget_mb`, memory_budget_mb = limit / concurrent_frames. Each frame's own peak is
/// measured as PeakKind::rss when frames run one at a time, else PeakKind::accounted. A frame that
/// fails is reported with its error and the others go on. Cancelling `ctx` stops starting new
/// frames and abandons the running ones.
/// \return one result per frame, in frame order
/// \throw ConfigError if `config` is invalid
/// \ingroup batch
std::vector<FrameResult> run_batch(const std::vector<io::FrameFile>& frames, const nlohmann::json& config,
                                   const BatchOptions& options, Context& ctx, const FrameCallback& on_frame = {},
                                   BatchPlan* plan = nullptr);

/// \brief Writes `<stem>.json` and `<stem>.csv` with one row per frame (atomically).
void write_summary(const std::vector<FrameResult>& results, const std::filesystem::path& stem,
                   const nlohmann::json& extra = nlohmann::json::object());

/// \brief Collects the sidecars of `config_hash` in `folder` into results (for merging the
/// per-task outputs of a cluster job). Frames of `frames` without a current sidecar are failed.
std::vector<FrameResult> collect_results(const std::vector<io::FrameFile>& frames, const std::filesystem::path& output_dir,
                                         const std::string& config_hash, const std::string& format);

}  // namespace surfrec::batch
