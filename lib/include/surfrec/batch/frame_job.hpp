#pragma once
/// \file
/// \brief One frame from file to mesh on disk: the unit of work of `surfrec frame`, `surfrec batch`
/// and the viewer, with the output naming scheme and the sidecar that makes batches resumable.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace surfrec::batch {

/// \brief Where the mesh of `input` goes: `<output_dir>/<stem>_surface_<config_hash>.<format>`
/// (output_dir empty: the input's folder).
std::filesystem::path mesh_path_for(const std::filesystem::path& input, const std::filesystem::path& output_dir,
                                    const std::string& config_hash, const std::string& format);

/// \brief The sidecar JSON beside a mesh (same name, extension `.json`).
std::filesystem::path sidecar_path_for(const std::filesystem::path& mesh);

/// \brief Outcome of one frame.
/// \ingroup batch
struct FrameResult {
  enum class Status { done, skipped, failed, cancelled };
  long long number = 0;
  std::filesystem::path input, mesh;
  Status status = Status::failed;
  std::string message;  ///< the error for failed frames
  recon::ReconstructionStats stats;
  double seconds = 0;  ///< wall time including reading and writing
};

/// \brief "done", "skipped", "failed" or "cancelled".
const char* status_name(FrameResult::Status status);

/// \brief What a caller may keep of a frame besides its statistics (the viewer shows them).
struct FrameData {
  ParticleSet particles;
  TriangleMesh mesh;             ///< the mesh as written
  std::vector<float> densities;  ///< per particle (empty if the level set computes none)
};

/// \brief Reads a particle file, reconstructs it and writes the mesh and then its sidecar, both
/// atomically (a crash never leaves a partial file; a mesh without sidecar counts as not done).
/// Stages "read" and "write" are added to the statistics. If `keep` is given, the particles,
/// the mesh and the densities are moved into it (no copy) once the sidecar is written.
/// \throw whatever reading, reconstruction or writing throws (IoError, InvalidInput, Cancelled …)
FrameResult reconstruct_frame_to_file(const std::filesystem::path& input, const std::filesystem::path& mesh,
                                      const config::Settings& settings, Context& ctx, FrameData* keep = nullptr);
/// \brief True if `mesh` and its sidecar exist and the sidecar records the same config hash and
/// the same input file (size and modification time) — the frame need not be redone.
bool output_is_current(const std::filesystem::path& input, const std::filesystem::path& mesh,
                       const std::string& config_hash);

/// \brief The metrics of a result as JSON (particles, vertices, triangles, peak_rss_bytes,
/// seconds, stages{…}, …), as printed by `surfrec frame --json` and stored in sidecars.
nlohmann::json metrics_json(const FrameResult& result);

/// \brief Reads a sidecar back into a FrameResult (status done).
/// \throw IoError if it is missing or malformed.
FrameResult read_sidecar(const std::filesystem::path& sidecar);

}  // namespace surfrec::batch
