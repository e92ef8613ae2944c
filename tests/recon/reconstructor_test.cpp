// recon::Reconstructor: components built once, many frames, particles read in place.
#include <doctest/doctest.h>

#include <vector>

#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/recon/reconstructor.hpp"

using nlohmann::json;
using namespace surfrec;

namespace {
json sphere_config() {
  json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  cfg["neighbor_search"] = "spatial_hash";
  cfg["level_set"] = "zhu_bridson";  // one that uses the neighbour search, whose buffers are reused
  return cfg;
}

bool same_mesh(const TriangleMesh& a, const TriangleMesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.triangles != b.triangles) return false;
  for (std::size_t v = 0; v < a.vertices.size(); ++v)
    if (!(a.vertices[v] == b.vertices[v])) return false;
  return true;
}
}  // namespace

TEST_CASE("reconstructor: many frames through one reconstructor equal fresh ones, in any order") {
  const ParticleSet small = test::jittered_sphere(0.2f, 0.025f, {}, 0.1f, 1);
  const ParticleSet large = test::jittered_sphere(0.3f, 0.025f, {0.1f, 0, 0}, 0.1f, 2);
  recon::Reconstructor reused(sphere_config());
  const auto first_small = reused.reconstruct(small);
  const auto first_large = reused.reconstruct(large);
  const auto second_small = reused.reconstruct(small);
  CHECK(first_small.mesh.triangle_count() > 1000);
  CHECK(same_mesh(first_small.mesh, second_small.mesh));
  recon::Reconstructor fresh(sphere_config());
  CHECK(same_mesh(first_large.mesh, fresh.reconstruct(large).mesh));
  CHECK(reused.config_hash() == config::config_hash(reused.effective_config()));
  CHECK(reused.effective_config().at("level_set").at("type") == "zhu_bridson");
}

TEST_CASE("reconstructor: a view of caller memory gives the same mesh as a particle set, attributes filtered along") {
  const ParticleSet set = test::jittered_sphere(0.2f, 0.025f);
  std::vector<float> speed(set.size());
  for (std::size_t i = 0; i < speed.size(); ++i) speed[i] = static_cast<float>(i);
  const ParticleView view(set.positions, {AttributeView{"speed", ScalarType::Float32, 1, speed, {}}});
  CHECK(view.attribute("speed") != nullptr);
  CHECK(view.attribute("none") == nullptr);

  json cfg = sphere_config();
  recon::Reconstructor reconstructor(cfg);
  CHECK(same_mesh(reconstructor.reconstruct(view).mesh, reconstructor.reconstruct(set).mesh));

  cfg["particle_filter"]["aabb_max"] = json::array({0.0, 1.0, 1.0});  // keeps the half x <= 0
  recon::Reconstructor filtered(cfg);
  const auto rec = filtered.reconstruct(view);
  REQUIRE(rec.filtered_particles.has_value());
  const ParticleSet& kept = *rec.filtered_particles;
  REQUIRE(kept.attribute("speed") != nullptr);
  CHECK(kept.attribute("speed")->size() == kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) CHECK(kept.positions[k].x <= 0.0f);
}

TEST_CASE("reconstructor: an invalid configuration fails in the constructor, naming the key") {
  json cfg = config::default_config();
  cfg["iso_value"] = 2;
  CHECK_THROWS_WITH_AS(recon::Reconstructor{cfg}, doctest::Contains("/iso_value"), ConfigError);
}

TEST_CASE("reconstructor: early release frees the particles once the level set has its copy, same mesh") {
  const ParticleSet original = test::jittered_sphere(0.25f, 0.025f, {}, 0.1f, 3);
  json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  for (const std::string densities : {"blocks", "neighbor_search"}) {
    CAPTURE(densities);
    cfg["level_set"] = {{"type", "sph"}, {"params", {{"densities", densities}}}};
    recon::Reconstructor reconstructor(cfg);
    const auto kept = reconstructor.reconstruct(original);
    REQUIRE(kept.densities.size() == original.size());

    ParticleSet particles = original;
    int released = 0;
    recon::EarlyRelease release;
    release.particles = [&] {
      ++released;
      particles = ParticleSet{};  // what a caller that drops them does
    };
    release.densities = true;
    const auto lean = reconstructor.reconstruct(particles, release);
    CHECK(released == 1);
    CHECK(particles.positions.empty());
    CHECK(lean.densities.empty());
    CHECK(lean.stats.particles == original.size());
    CHECK(same_mesh(lean.mesh, kept.mesh));
  }
}
