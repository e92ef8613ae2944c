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

/// \brief How a batch runs.
struct BatchOptions {
  std::filesystem::path output_dir;  ///< empty: next to each input
  int threads = 0;                   ///< total OpenMP threads; 0 = all hardware threads
  bool force = false;                ///< redo frames whose output is current
  std::uint64_t memory_budget_bytes = 0;  ///< for all concurrent frames together; 0 = 80 % of physical memory
};

/// \brief How the threads were split (reported in summaries).
struct BatchPlan {
  int threads = 1;             ///< total
  int concurrent_frames = 1;   ///< frames reconstructed at the same time
  int threads_per_frame = 1;   ///< OpenMP threads inside each frame
};

/// \brief Called after each frame (from worker threads, one call at a time).
using FrameCallback = std::function<void(const FrameResult& result, std::size_t finished, std::size_t total)>;

/// \brief Reconstructs `frames` with the configuration `config` (validated first).
///
/// Frames whose output is current are skipped (unless `force`). The first frame that needs work
/// runs alone with all threads and its memory use (grid + mesh + particles) is measured; the rest
/// run `concurrent_frames` at a time, as many as threads and the memory budget allow, each with
/// threads / concurrent_frames threads inside. A frame that fails is reported with its error and
/// the others go on. Cancelling `ctx` stops starting new frames and abandons the running ones.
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
