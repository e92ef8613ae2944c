#pragma once
/// \file
/// \brief The library's entry point: a configuration validated and its components built once, then
/// any number of frames reconstructed from particles in memory. The CLI, the viewer, batches and the
/// Python module all reconstruct through it; writing files is a separate step (batch::write_frame()).

#include <string>

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/particle_set.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace surfrec::recon {

/// \brief Reconstructs frames with one configuration.
///
/// The configuration is validated and its components (kernel, neighbour search, level set,
/// extractor, post steps) are built once, in the constructor; each reconstruct() reuses them, so
/// a search keeps its buffers from one frame to the next. The result is a value: the mesh (with
/// normals and attributes if post steps made them), the statistics, the particle densities.
/// Not thread-safe: one frame at a time per Reconstructor (a batch gives each worker its own).
/// \ingroup recon
class Reconstructor {
 public:
  /// \brief Validates `config` (any subset of the keys of config::default_config()).
  /// \throw ConfigError naming the JSON pointer of the first problem
  explicit Reconstructor(const nlohmann::json& config);
  /// \brief Takes settings that were already built.
  explicit Reconstructor(config::Settings settings);

  /// \brief Reconstructs one frame. The particles are read in place (a ParticleView of memory the
  /// caller owns, or a ParticleSet); they must stay alive and unchanged during the call.
  /// \throw InvalidInput for unusable particles or a grid over the memory budget; Cancelled once
  ///        `ctx` is cancelled
  Reconstruction reconstruct(const ParticleView& particles, Context& ctx = null_context());
  /// \brief reconstruct() that frees what `release` names as soon as nothing reads it (see
  /// EarlyRelease): for callers that drop the particles or the densities after the frame anyway.
  Reconstruction reconstruct(const ParticleView& particles, const EarlyRelease& release, Context& ctx = null_context());

  /// \brief The validated settings: the effective configuration (every default filled in), the
  /// pipeline and the output settings.
  const config::Settings& settings() const { return settings_; }
  /// \brief The effective configuration as JSON.
  const nlohmann::json& effective_config() const { return settings_.effective; }
  /// \brief config::config_hash() of the effective configuration (the one in output file names).
  const std::string& config_hash() const { return hash_; }
  /// \brief True if a post step reads the particles' attributes (velocity, …); otherwise a caller
  /// may drop them before reconstructing.
  bool uses_particle_attributes() const;

 private:
  config::Settings settings_;
  std::string hash_;
};

}  // namespace surfrec::recon
