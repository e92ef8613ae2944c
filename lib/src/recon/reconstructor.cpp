#include "surfrec/recon/reconstructor.hpp"

#include <algorithm>

namespace surfrec::recon {

Reconstructor::Reconstructor(const nlohmann::json& config) : Reconstructor(config::build_settings(config)) {}

Reconstructor::Reconstructor(config::Settings settings)
    : settings_(std::move(settings)), hash_(config::config_hash(settings_.effective)) {}

Reconstruction Reconstructor::reconstruct(const ParticleView& particles, Context& ctx) {
  return reconstruct_surface(particles, settings_.pipeline, ctx);
}

Reconstruction Reconstructor::reconstruct(const ParticleView& particles, const EarlyRelease& release, Context& ctx) {
  return reconstruct_surface(particles, settings_.pipeline, release, ctx);
}

bool Reconstructor::uses_particle_attributes() const {
  const auto& steps = settings_.pipeline.post_steps;
  // A volume output interpolates the particles' velocity onto the lattice.
  return settings_.pipeline.keep_level_set ||
         std::any_of(steps.begin(), steps.end(), [](const auto& step) { return step->uses_particle_attributes(); });
}

}  // namespace surfrec::recon
