// The parallel stages on two threads, every neighbour search, level set and extractor: the mesh is
// one closed component and the densities equal those of one thread. Its main reader is the
// ThreadSanitizer build (scripts/reliability/sanitizers.sh), which checks every access on the way.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <string>

#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"
#include "surfrec/recon/reconstruct.hpp"
#include "surfrec/recon/surface_extractor.hpp"

using namespace surfrec;

namespace {
recon::Reconstruction run(const ParticleSet& particles, const std::string& search, const std::string& level_set,
                          const std::string& extractor, int threads) {
  nlohmann::json config = config::default_config();
  config["particle_radius"] = 0.025;
  config["neighbor_search"] = search;
  config["level_set"] = level_set;
  config["extractor"] = extractor;
  const config::Settings settings = config::build_settings(config);
  omp_set_num_threads(threads);
  return recon::reconstruct_surface(particles, settings.pipeline);
}
}  // namespace

TEST_CASE("parallel pipeline: two threads give a closed mesh and the one-thread densities, for every component") {
  const ParticleSet particles = test::jittered_sphere(0.2f, 0.025f, {0.1f, -0.3f, 0.2f}, 0.1f, 5);
  for (const auto& search : neighbors::neighbor_search_registry().names()) {
    if (search == "brute_force") continue;  // quadratic: too slow under the sanitizers, and serial
    for (const auto& level_set : levelset::level_set_registry().names())
      for (const auto& extractor : recon::extractor_registry().names()) {
        const std::string combination = search + " / " + level_set + " / " + extractor;
        CAPTURE(combination);
        const recon::Reconstruction two = run(particles, search, level_set, extractor, 2);
        const recon::Reconstruction one = run(particles, search, level_set, extractor, 1);
        const MeshTopology topology = analyze_topology(two.mesh);
        CHECK(topology.closed_manifold());
        CHECK(topology.components == 1);
        REQUIRE(two.densities.size() == one.densities.size());
        std::size_t differing = 0;
        for (std::size_t i = 0; i < one.densities.size(); ++i)
          differing += std::abs(two.densities[i] - one.densities[i]) > 1e-5f * std::abs(one.densities[i]);
        CHECK(differing == 0);
      }
  }
}
