#pragma once
/// \file
/// \brief One frame from file to mesh on disk: the unit of work of `surfrec frame`, `surfrec batch`
/// and the viewer, with the output naming scheme and the sidecar that makes batches resumable.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/recon/reconstruct.hpp"
#include "surfrec/recon/reconstructor.hpp"

namespace surfrec::batch {

/// \brief Where the mesh of `input` goes: `<output_dir>/<stem>_surface_<config_hash>.<format>`
/// (output_dir empty: the input's folder).
std::filesystem::path mesh_path_for(const std::filesystem::path& input, const std::filesystem::path& output_dir,
                                    const std::string& config_hash, const std::string& format);

/// \brief The sidecar JSON beside a mesh (same name, extension `.json`).
std::filesystem::path sidecar_path_for(const std::filesystem::path& mesh);

/// \brief What a frame's own peak memory (FrameResult::peak_bytes) is, i.e. how it was measured.
/// \ingroup batch
enum class PeakKind {
  none,       ///< not measured (a failed or cancelled frame)
  rss,        ///< the process's resident-memory high-water mark during the frame, reset when the frame
              ///< started (platform::reset_peak_rss); it includes the process's baseline. Exact, but
              ///< only when no other frame runs at the same time
  accounted,  ///< ReconstructionStats::working_peak_bytes + the frame's particles (positions and
              ///< attributes) + its final mesh: for frames that ran concurrently, whose shares of the
              ///< process's RSS cannot be told apart (or where the high-water mark cannot be reset)
  process,    ///< the process's high-water mark when the frame ended, not reset: covers this frame and
              ///< whatever ran before it in the process (`surfrec frame`, the viewer, older sidecars)
};

/// \brief "none", "rss", "accounted" or "process".
const char* peak_kind_name(PeakKind kind);

/// \brief Outcome of one frame.
/// \ingroup batch
struct FrameResult {
  enum class Status { done, skipped, failed, cancelled };
  long long number = 0;
  std::filesystem::path input, mesh;
  Status status = Status::failed;
  std::string message;  ///< the error for failed frames
  /// Its `peak_rss_bytes` is the process's running maximum when the frame ended (see
  /// process_peak_rss_bytes()), not the frame's own peak: that is `peak_bytes`.
  recon::ReconstructionStats stats;
  double seconds = 0;  ///< wall time including reading and writing
  std::uint64_t peak_bytes = 0;        ///< the frame's own peak memory, bytes (what `peak_kind` says)
  PeakKind peak_kind = PeakKind::none;  ///< how `peak_bytes` was measured
  /// accounted_peak_bytes() of the frame, whatever `peak_kind` is (0 if unknown). The reserved
  /// working set is an upper bound, so this can exceed an `rss` peak.
  std::uint64_t accounted_bytes = 0;
};

/// \brief "done", "skipped", "failed" or "cancelled".
const char* status_name(FrameResult::Status status);

/// \brief The process's peak resident memory so far, bytes: platform::peak_rss_bytes(), and the
/// high-water marks it had before reconstruct_frame() reset it for PeakKind::rss frames.
std::uint64_t process_peak_rss_bytes();

/// \brief Starts measuring one job's own peak (PeakKind::rss): keeps the process's high-water mark so
/// far for process_peak_rss_bytes(), then resets it. Call it only when no other job runs.
/// \return false where the mark cannot be reset (then measure PeakKind::accounted instead)
bool reset_peak_for_job();

/// \brief What identifies an input file in a sidecar: `{"path": absolute, "size", "mtime"}` (size and
/// mtime 0 if the file cannot be read).
nlohmann::json file_stamp(const std::filesystem::path& input);

/// \brief A frame read and reconstructed in memory, not yet written: what reconstruct_frame()
/// returns and write_frame() writes. A caller may keep its particles and mesh afterwards (the
/// viewer shows them).
/// \ingroup batch
struct Frame {
  std::filesystem::path input;
  ParticleSet particles;                 ///< as read (see reconstruct_frame(): may be freed)
  recon::Reconstruction reconstruction;  ///< mesh, statistics, densities
  double read_seconds = 0;               ///< reading the particle file
  std::uint64_t particle_bytes = 0;      ///< held by `particles` as read (for the accounted peak)
  /// \brief The particles the mesh was made from: the particle filter's survivors if it removed
  /// any, else `particles`. The densities belong to these.
  const ParticleSet& reconstructed_particles() const {
    return reconstruction.filtered_particles ? *reconstruction.filtered_particles : particles;
  }

  // How the frame's own peak memory is measured (set by reconstruct_frame(), read by write_frame()).
  PeakKind peak = PeakKind::process;
  bool high_water_reset = false;
  std::chrono::steady_clock::time_point start;
};

/// \brief Reads a particle file and reconstructs it with `reconstructor`. Unless `keep_particles`
/// is set (the caller shows them, as the viewer does), what no step reads is not kept, so as not to
/// add to the frame's memory: the particles' attributes are not even read, the particles are freed
/// as soon as the level set has its own copy, and Reconstruction::densities stay empty.
///
/// `peak` chooses how the frame's own peak memory (FrameResult::peak_bytes, also in the sidecar)
/// is measured: PeakKind::rss resets the process's high-water mark before reading and reports it
/// after writing (call it only when no other frame runs; where the reset is unsupported the
/// result is PeakKind::accounted instead), PeakKind::accounted sums the frame's reserved working
/// set, particles and mesh, PeakKind::process (default) reports the process's high-water mark
/// without resetting it. `more_frames` (a batch) keeps the level set's particle copies to the end
/// of the extraction instead of giving their pages back (recon::EarlyRelease::pages): the next
/// frame reuses them.
/// \throw whatever reading or reconstruction throws (IoError, InvalidInput, Cancelled …)
Frame reconstruct_frame(const std::filesystem::path& input, recon::Reconstructor& reconstructor, Context& ctx,
                        PeakKind peak = PeakKind::process, bool keep_particles = false, bool more_frames = false);

/// \brief Writes a reconstructed frame's mesh to `mesh` and then its sidecar, both atomically (a
/// crash never leaves a partial file; a mesh without sidecar counts as not done), in the format of
/// its extension and the mode of the reconstructor's output settings. A volume extension (`.vdb`)
/// writes the level set kept by the reconstruction (recon::Pipeline::keep_level_set) and a signed
/// distance field of the mesh instead of the mesh. Returns the frame's result (status done), with
/// stages "read" and "write" added to the statistics and the peak memory measured as
/// reconstruct_frame() was told.
/// \throw IoError if a file cannot be written; Cancelled if `ctx` is cancelled before writing
FrameResult write_frame(const Frame& frame, const std::filesystem::path& mesh,
                        const recon::Reconstructor& reconstructor, Context& ctx);

/// \brief The accounted peak of a frame (PeakKind::accounted): `working_peak_bytes` plus the bytes
/// of the particles' positions and attributes plus those of the mesh's vertices, normals, triangles
/// and attributes.
std::uint64_t accounted_peak_bytes(std::uint64_t working_peak_bytes, const ParticleSet& particles,
                                   const TriangleMesh& mesh);
/// \brief True if `mesh` and its sidecar exist and the sidecar records the same config hash and
/// the same input file (size and modification time) — the frame need not be redone.
bool output_is_current(const std::filesystem::path& input, const std::filesystem::path& mesh,
                       const std::string& config_hash);

/// \brief The metrics of a result as JSON (particles (reconstructed), particles_in (read),
/// particles_filtered_box, droplets, vertices, triangles, peak_bytes, peak_kind,
/// accounted_peak_bytes, working_peak_bytes, peak_rss_bytes, seconds, stages{…}, …), as printed
/// by `surfrec frame --json` and stored in sidecars. With the droplet filter in mode "spray", also
/// `spray`: {count, listed, list_limit, indices (into the input file), positions [[x, y, z], ...]}
/// of the first recon::max_listed_spray_points droplets.
nlohmann::json metrics_json(const FrameResult& result);

/// \brief Reads a sidecar back into a FrameResult (status done). A sidecar written before frames had
/// their own peak gives peak_bytes = its peak_rss_bytes, PeakKind::process.
/// \throw IoError if it is missing or malformed.
FrameResult read_sidecar(const std::filesystem::path& sidecar);

}  // namespace surfrec::batch
