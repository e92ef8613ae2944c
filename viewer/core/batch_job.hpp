#pragma once
/// \file
/// \brief The whole sequence from the viewer: `surfrec batch` on a worker thread with progress
/// and cancel, or the Slurm job-array scripts of `surfrec slurm`.

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/slurm_script.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::viewer {

/// \brief All hardware threads (at least 1): the default of the threads field.
int default_thread_count();

/// \brief What a batch runs.
struct BatchRequest {
  std::filesystem::path folder;          ///< the simulation folder (summary goes there)
  std::vector<io::FrameFile> frames;     ///< frames to reconstruct
  nlohmann::json config;                 ///< the configuration
  int threads = 0;                       ///< total threads (0: all hardware threads)
  bool force = false;                    ///< redo frames whose mesh is current
};

/// \brief How a finished batch went.
struct BatchOutcome {
  std::vector<batch::FrameResult> results;  ///< one per frame, in frame order
  std::filesystem::path summary;            ///< summary stem (.json and .csv written)
  std::string error;                        ///< set when the batch could not run at all
  bool cancelled = false;
  std::size_t done = 0, skipped = 0, failed = 0;
  double seconds = 0;
};

/// \brief Progress of a running batch.
struct BatchProgress {
  bool running = false;
  std::size_t finished = 0, total = 0, failed = 0;
  std::string last;  ///< one line about the last finished frame
};

/// \brief run_batch on its own thread. All calls return at once.
class BatchJob {
 public:
  BatchJob() = default;
  /// \brief Cancels a running batch and joins it.
  ~BatchJob();
  BatchJob(const BatchJob&) = delete;
  BatchJob& operator=(const BatchJob&) = delete;

  /// \brief Starts a batch; false (with `error`) if one is running or the request is empty.
  bool start(BatchRequest request, std::string* error = nullptr);
  /// \brief Asks the running batch to stop (frames in progress are abandoned).
  void cancel();
  /// \brief Finished frames so far.
  BatchProgress progress() const;
  /// \brief The outcome of a finished batch, once; null while running or when already taken.
  std::optional<BatchOutcome> take_outcome();
  /// \brief Blocks until the batch finished (tests only). \return false on timeout
  bool wait(std::chrono::milliseconds timeout);

 private:
  void join_finished();
  mutable std::mutex mutex_;
  BatchProgress progress_;
  std::optional<BatchOutcome> outcome_;
  std::shared_ptr<Context> ctx_;
  std::thread thread_;
};

/// \brief The files written by write_slurm_job().
struct SlurmFiles {
  std::filesystem::path array_script, summary_script, config_copy;
  int tasks = 0;
  int frames_per_task = 0;
};

/// \brief What write_slurm_job() needs.
struct SlurmRequest {
  std::filesystem::path folder;       ///< frames (scripts and the frozen config go here)
  std::string pattern;                ///< frame pattern with "{}"
  std::vector<io::FrameFile> frames;  ///< frames to do
  nlohmann::json config;              ///< the configuration
  batch::ClusterSettings cluster;     ///< the cluster settings edited in the window
  std::filesystem::path surfrec;      ///< the surfrec executable the job runs
  std::string config_name = "viewer"; ///< used in file and job names
};

/// \brief Writes the job-array and summary scripts and a frozen copy of the effective
/// configuration, named like `surfrec slurm` names them.
/// \throw ConfigError, IoError, InvalidInput (the caller turns them into messages)
SlurmFiles write_slurm_job(const SlurmRequest& request);

}  // namespace surfrec::viewer
