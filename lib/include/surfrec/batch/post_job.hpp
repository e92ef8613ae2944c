#pragma once
/// \file
/// \brief Post-processing meshes that exist already (`surfrec post`): a configuration's
/// `postprocess` steps run on mesh files, one file or a folder's sequence in parallel, resumably,
/// each output written atomically with a sidecar, as `surfrec batch` does for reconstructions.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::batch {

/// \brief Eight hex digits identifying what changes a post-processed mesh: the `postprocess` list
/// and the values the steps read (`particle_radius`, `smoothing_length`, `cube_size`, `kernel`,
/// `particle_filter`), output-neutral parameters left out as in config::config_hash().
std::string post_config_hash(const nlohmann::json& effective);

/// \brief config::config_hash() of `effective` with an empty `postprocess`: the hash in the names of
/// the raw meshes this configuration reconstructs (`<name>_surface_<hash>.<ext>`).
std::string raw_mesh_hash(const nlohmann::json& effective);

/// \brief Where the post-processed mesh of `input` goes: `<output_dir>/<stem>_post_<post_hash>.<format>`
/// (`<stem>`: the input's name without its extension; output_dir empty: the input's folder).
std::filesystem::path post_path_for(const std::filesystem::path& input, const std::filesystem::path& output_dir,
                                    const std::string& post_hash, const std::string& format);

/// \brief The meshes of a folder, numbered like frames.
///
/// With a `pattern` (file name with "{}" for the number), exactly the files matching it.
/// Otherwise, among the files of a readable mesh format (no temporaries, no `surfrec post`
/// outputs `*_post_<hash>.*`): surfrec's meshes `<name><N>_surface_<hash>.<ext>` grouped by name and
/// hash, other numbered meshes `<name><N>.<ext>` by name. The group of `preferred_hash` wins (the
/// raw meshes of the configuration, raw_mesh_hash()); else the only group of surfrec meshes; else,
/// if there are none, the largest group of other meshes.
/// \throw IoError if the folder holds no numbered meshes, or surfrec meshes of several
/// configurations and none of `preferred_hash` (the message lists them and asks for `--pattern`).
io::FrameSequence find_mesh_sequence(const std::filesystem::path& folder, const std::string& pattern = "",
                                     const std::string& preferred_hash = "");

/// \brief The particle file a mesh was made from, as its sidecar records it (the `particles` of a
/// `surfrec post` output, else the `input` of a reconstruction); nullopt without a readable sidecar.
std::optional<std::filesystem::path> recorded_particle_file(const std::filesystem::path& mesh);

/// \brief One mesh to post-process.
/// \ingroup batch
struct PostJob {
  long long number = 0;             ///< frame number (0 for a single file: messages then name the mesh only)
  std::filesystem::path mesh;       ///< input mesh
  std::filesystem::path output;     ///< post-processed mesh to write
  /// The frame's particle file, for steps that read particles; empty: the one the mesh's sidecar
  /// records (recorded_particle_file()).
  std::filesystem::path particles;
  /// Why `particles` is empty although particles were given for the run (e.g. "--particles DIR has
  /// no frame 12"); part of the error if a step needs them.
  std::string particles_note;
};

/// \brief The jobs of a mesh sequence for `config` (its post hash and output format): outputs by
/// post_path_for(), particles by frame number from
/// `particle_folder` (empty: none, each mesh's sidecar is asked when a step needs particles).
std::vector<PostJob> post_jobs_for(const std::vector<io::FrameFile>& meshes, const std::filesystem::path& output_dir,
                                   const nlohmann::json& config, const std::filesystem::path& particle_folder = {});

/// \brief The steps of `settings` that read the frame's particles, with their reason, e.g.
/// "laplacian (weighting neighbor_count)"; empty if none does.
std::vector<std::string> steps_needing_particles(const config::Settings& settings);

/// \brief Post-processes one mesh file: reads it, reads the frame's particles if a step needs them
/// (the configuration's particle filter applied, densities computed with the configuration's kernel
/// and neighbour search if a step reads them), runs the steps, writes the mesh (format by the
/// output's extension, binary as the configuration's `output.binary`) and then its sidecar
/// (`config_hash`: post_config_hash(); the effective configuration; the stamps of the input mesh and
/// of the particles; the metrics), both atomically. Stages: "read", "read_particles",
/// "particle_filter", "densities", "post:<step>", "write". A value the steps read (`particle_radius`,
/// `smoothing_length`, `cube_size`, `kernel`) that differs from the one in the mesh's sidecar is
/// a warning in stats.warnings (the configuration's value is used).
/// \return the result (status done); stats.particles is the particles used (0 if none)
/// \throw InvalidInput naming the step and the frame if a step needs particles that cannot be found;
///        IoError for unreadable or unwritable files; Cancelled via `ctx`
FrameResult post_process_mesh(const PostJob& job, const config::Settings& settings, Context& ctx,
                              PeakKind peak = PeakKind::process);

/// \brief True if `job.output` and its sidecar exist and the sidecar records `post_hash`, the same
/// input mesh (size and modification time) and, if it used particles, the same particle file.
bool post_output_is_current(const PostJob& job, const std::string& post_hash);

/// \brief How a post run goes (the subset of BatchOptions that applies).
struct PostOptions {
  int threads = 0;                      ///< total threads; 0 = all hardware threads
  bool force = false;                   ///< redo outputs that are current
  std::uint64_t memory_limit_bytes = 0;  ///< all concurrent files together; 0: platform default
  std::function<void(const BatchPlan& plan)> on_plan;  ///< as BatchOptions::on_plan
};

/// \brief Post-processes `jobs` with the `postprocess` steps of `config`, scheduled as run_batch()
/// schedules frames: outputs that are current are skipped (unless `force`), the first file that
/// needs work runs alone with all threads and its peak memory sizes the plan, the rest run as many
/// at a time as threads and memory allow. A file that fails is reported with its error while the
/// others go on; nothing half-written is left. Cancelling `ctx` stops starting new files.
/// \return one result per job, in order
/// \throw ConfigError if `config` is invalid
/// \ingroup batch
std::vector<FrameResult> run_post(const std::vector<PostJob>& jobs, const nlohmann::json& config,
                                  const PostOptions& options, Context& ctx, const FrameCallback& on_file = {},
                                  BatchPlan* plan = nullptr);

}  // namespace surfrec::batch
