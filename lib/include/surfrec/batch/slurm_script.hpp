#pragma once
/// \file
/// \brief sbatch job-array scripts that run `surfrec batch` on slices of a frame sequence.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::batch {

/// \brief The `"cluster"` section of a configuration, with RWTH CLAIX-style defaults.
/// \ingroup batch
struct ClusterSettings {
  std::string account;                 ///< `--account` (empty: none)
  std::string partition = "c23ms";     ///< `--partition`
  std::string time = "01:00:00";       ///< `--time` per array task
  std::string mem_per_cpu = "3900M";   ///< `--mem-per-cpu`
  int cpus_per_task = 8;               ///< `--cpus-per-task`; surfrec batch uses as many threads
  int max_array_size = 1001;           ///< the cluster's MaxArraySize (largest index + 1)
  std::string shell = "/usr/bin/env bash";  ///< interpreter of the script
  std::vector<std::string> modules = {"GCCcore/13.2.0"};  ///< `module load` lines (empty: none)
  std::vector<std::string> extra_directives;              ///< further `#SBATCH` options, e.g. "--mail-type=FAIL"
};

/// \brief Reads the `"cluster"` object (missing keys keep their defaults).
/// \throw ConfigError naming unknown keys or wrong types (pointer `/cluster/...`).
ClusterSettings cluster_settings_from_json(const nlohmann::json& cluster);
/// \brief The settings as JSON (all keys).
nlohmann::json to_json(const ClusterSettings& settings);

/// \brief Everything one job array needs.
struct SlurmJob {
  ClusterSettings cluster;
  std::filesystem::path surfrec;      ///< absolute path of the surfrec binary
  std::filesystem::path config;       ///< absolute path of the (effective) configuration
  std::filesystem::path folder;       ///< absolute path of the frames
  std::string pattern;                ///< frame file pattern with "{}"
  std::vector<long long> frames;      ///< frame numbers to do, sorted
  long long step = 1;                 ///< selection step (frames are first + k·step)
  int frames_per_task = 1;            ///< raised if needed to stay within max_array_size
  int max_parallel = 0;               ///< `%P` throttle (0: none)
  std::filesystem::path output_dir;   ///< meshes (empty: next to the frames)
  std::filesystem::path log_dir;      ///< per-task logs
  std::string job_name = "surfrec";
};

/// \brief The array script and the summary script written for a job.
struct SlurmScripts {
  std::string array_script, summary_script;
  int tasks = 0;            ///< array tasks
  int frames_per_task = 0;  ///< after chunking
};

/// \brief Builds the scripts: each array task runs `surfrec batch` on its contiguous slice of
/// the frames with `--threads $SLURM_CPUS_PER_TASK`; the summary script merges the sidecars
/// (`surfrec summarize`) and is meant to run after the array (`--dependency=afterok:<id>`).
/// \throw InvalidInput if there are no frames.
SlurmScripts make_slurm_scripts(const SlurmJob& job);

}  // namespace surfrec::batch
