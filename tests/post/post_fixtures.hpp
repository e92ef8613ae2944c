#pragma once
// What every post-processing test file needs: the steps registered once for the whole post_test
// executable, and validated settings for a particle radius, cube size and postprocess list.

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"
#include "surfrec/post/openmesh_steps.hpp"

namespace surfrec::test {

/// Registers the post-processing steps on first use; every settings builder calls it.
inline void register_post_steps_once() {
  static const bool registered = [] {
    post::register_post_steps(post::post_step_registry());
    return true;
  }();
  static_cast<void>(registered);
}

/// Settings for particle radius r, cube size (in r) and a postprocess list, through build_settings
/// (so the configuration is validated).
inline config::Settings post_settings(float r, double cube, nlohmann::json steps = nlohmann::json::array()) {
  register_post_steps_once();
  nlohmann::json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["cube_size"] = cube;
  cfg["postprocess"] = std::move(steps);
  return config::build_settings(cfg);
}

}  // namespace surfrec::test
