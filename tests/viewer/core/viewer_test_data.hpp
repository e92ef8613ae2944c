#pragma once
// Generated simulation folders for the viewer tests: spheres of particles with velocity and density.

#include <cmath>
#include <filesystem>
#include <string>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include <nlohmann/json.hpp>

#include "surfrec/io/particle_io.hpp"

namespace surfrec::test {

/// Particle radius of the generated frames.
inline constexpr float viewer_radius = 0.025f;

/// Writes `frames` frames `ParticleData_Fluid_<k>.bgeo` (k = 1..frames) into a fresh scratch folder:
/// a sphere of radius `sphere_radius` whose centre moves with k, with a velocity and a density attribute.
inline std::filesystem::path make_sequence(const std::string& name, int frames, float sphere_radius = 0.2f) {
  const std::filesystem::path dir = scratch_dir(name);
  for (int k = 1; k <= frames; ++k) {
    ParticleSet set = jittered_sphere(sphere_radius, viewer_radius, Vec3f{0.05f * static_cast<float>(k), 0, 0}, 0.1f,
                                      static_cast<unsigned>(k));
    Attribute velocity{"velocity", ScalarType::Float32, 3, {}, {}};
    Attribute density{"density", ScalarType::Float32, 1, {}, {}};
    for (const Vec3f& p : set.positions) {
      velocity.floats.insert(velocity.floats.end(), {p.y, -p.x, 0.1f * static_cast<float>(k)});
      density.floats.push_back(1000.f + 10.f * p.z);
    }
    set.attributes = {velocity, density};
    io::write_particles(set, dir / ("ParticleData_Fluid_" + std::to_string(k) + ".bgeo"));
  }
  return dir;
}

/// A small, fast configuration for the generated frames.
inline nlohmann::json small_config() {
  return {{"particle_radius", viewer_radius}, {"smoothing_length", 2.0}, {"cube_size", 1.0}, {"iso_value", 0.6}};
}

}  // namespace surfrec::test
