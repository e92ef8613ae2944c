// The particle filters (box, droplets) on particles with known positions, their configuration
// section and its effect on the config hash.
#include <doctest/doctest.h>

#include <random>
#include <string>

#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/recon/particle_filter.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {

/// An n×n×n lattice of the given spacing starting at `origin`, with attributes that name each
/// particle: "id" (float, its index), "velocity" (3 floats: i, 2i, 3i) and "tag" (int, −i).
ParticleSet lattice(int n, float spacing, Vec3f origin = {}) {
  ParticleSet p;
  Attribute id{"id", ScalarType::Float32, 1, {}, {}}, velocity{"velocity", ScalarType::Float32, 3, {}, {}},
      tag{"tag", ScalarType::Int32, 1, {}, {}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const auto index = static_cast<float>(p.positions.size());
        p.positions.push_back(origin + Vec3f{i * spacing, j * spacing, k * spacing});
        id.floats.push_back(index);
        velocity.floats.insert(velocity.floats.end(), {index, 2 * index, 3 * index});
        tag.ints.push_back(-static_cast<std::int32_t>(index));
      }
  p.attributes = {id, velocity, tag};
  return p;
}

/// Appends a particle (attributes continue the lattice's numbering).
void add_particle(ParticleSet& p, Vec3f x) {
  const auto index = static_cast<float>(p.positions.size());
  p.positions.push_back(x);
  p.attributes[0].floats.push_back(index);
  p.attributes[1].floats.insert(p.attributes[1].floats.end(), {index, 2 * index, 3 * index});
  p.attributes[2].ints.push_back(-static_cast<std::int32_t>(index));
}

/// Every attribute of particle k of `filtered` belongs to the input particle at `positions[k]`.
void check_aligned(const ParticleSet& input, const ParticleSet& filtered) {
  REQUIRE(filtered.attributes.size() == 3);
  for (const Attribute& a : filtered.attributes) REQUIRE(a.size() == filtered.size());
  for (std::size_t k = 0; k < filtered.size(); ++k) {
    const auto i = static_cast<std::size_t>(filtered.attributes[0].value(k));
    REQUIRE(i < input.size());
    CHECK(filtered.positions[k] == input.positions[i]);
    CHECK(filtered.attributes[1].value(k, 2) == 3.0 * static_cast<double>(i));
    CHECK(filtered.attributes[2].value(k) == -static_cast<double>(i));
  }
}

config::Settings settings(json filter, float r = 0.025f) {
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["particle_filter"] = std::move(filter);
  return config::build_settings(cfg);
}

std::string filter_error(const json& filter) {
  try {
    settings(filter);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

recon::ParticleFilterSettings box(Vec3f min, Vec3f max) {
  recon::ParticleFilterSettings s;
  s.box_min = min;
  s.box_max = max;
  return s;
}

std::size_t brute_neighbors(const std::vector<Vec3f>& x, std::size_t i, float radius) {
  std::size_t count = 0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const Vec3f d = x[i] - x[j];
    if (j != i && d.x * d.x + d.y * d.y + d.z * d.z < radius * radius) ++count;
  }
  return count;
}

}  // namespace

TEST_CASE("particle filter: the box keeps exactly the particles inside it, boundary included") {
  const ParticleSet particles = lattice(10, 1.0f);  // integer coordinates 0 … 9
  // x in [2, 5] (4 values), y in [0, 9] (10), z = 3 exactly (1): the box is closed.
  const auto selection = recon::select_particles(particles.positions, box({2, -0.5f, 3}, {5, 9, 3}), 1.0f);
  CHECK(selection.kept.size() == 40);
  CHECK(selection.stats.particles_in == 1000);
  CHECK(selection.stats.particles_filtered_box == 960);
  CHECK(selection.stats.droplets == 0);
  for (std::uint32_t i : selection.kept) {
    const Vec3f p = particles.positions[i];
    CHECK((p.x >= 2 && p.x <= 5 && p.z == 3));
  }
  const ParticleSet kept = recon::gather_particles(particles, selection.kept);
  CHECK(kept.size() == 40);
  check_aligned(particles, kept);

  // One corner alone bounds one side only.
  recon::ParticleFilterSettings above;
  above.box_min = Vec3f{0, 0, 7.5f};
  CHECK(recon::select_particles(particles.positions, above, 1.0f).kept.size() == 200);
  recon::ParticleFilterSettings below;
  below.box_max = Vec3f{0.5f, 100, 100};
  CHECK(recon::select_particles(particles.positions, below, 1.0f).kept.size() == 100);
}

TEST_CASE("particle filter: neighbour counts equal a brute-force count, up to the cap") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
  std::vector<Vec3f> x(3000);
  for (auto& p : x) p = {coordinate(rng), coordinate(rng), 0.3f * coordinate(rng)};
  const float radius = 0.11f;
  const auto counts = recon::count_neighbors_up_to(x, radius, 1000);
  const auto capped = recon::count_neighbors_up_to(x, radius, 4);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t expected = brute_neighbors(x, i, radius);
    REQUIRE(counts[i] == expected);
    REQUIRE(capped[i] == std::min<std::size_t>(expected, 4));
  }
  CHECK(recon::count_neighbors_up_to(x, radius, 0) == std::vector<std::uint32_t>(x.size(), 0));
  CHECK_THROWS_AS(recon::count_neighbors_up_to(x, 0.0f, 3), InvalidInput);
}

TEST_CASE("particle filter: the droplet filter drops exactly the isolated particles") {
  // Spacing 0.04 and support 0.1: a lattice corner has 19 neighbours, none on the support sphere.
  ParticleSet particles = lattice(6, 0.04f);
  const std::size_t lattice_size = particles.size();
  add_particle(particles, {1, 1, 1});  // three isolated particles
  add_particle(particles, {-1, 0.5f, 0});
  add_particle(particles, {0.1f, 2, 0.1f});
  add_particle(particles, {3, 0, 0});  // a pair 0.05 apart: one neighbour each
  add_particle(particles, {3.05f, 0, 0});
  const float support = 0.1f;

  recon::ParticleFilterSettings one;
  one.min_neighbors = 1;
  const auto singles = recon::select_particles(particles.positions, one, support);
  CHECK(singles.stats.droplets == 3);
  CHECK(singles.kept.size() == lattice_size + 2);
  CHECK(singles.stats.spray_indices.empty());  // mode "drop" lists nothing

  recon::ParticleFilterSettings two = one;
  two.min_neighbors = 2;
  two.droplets = recon::DropletMode::spray;
  const auto pairs = recon::select_particles(particles.positions, two, support);
  CHECK(pairs.stats.droplets == 5);
  CHECK(pairs.kept.size() == lattice_size);
  CHECK(pairs.kept.back() == lattice_size - 1);
  CHECK(pairs.stats.spray);
  REQUIRE(pairs.stats.spray_indices.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) {
    CHECK(pairs.stats.spray_indices[k] == lattice_size + k);
    CHECK(pairs.stats.spray_positions[k] == particles.positions[lattice_size + k]);
  }
  recon::ParticleFilterSettings many = one;
  many.min_neighbors = 20;  // more than a corner has: the 8 corners go too
  CHECK(recon::select_particles(particles.positions, many, support).stats.droplets == 5 + 8);

  // Neighbours outside the box do not count: a box around the pair's left particle leaves it alone.
  recon::ParticleFilterSettings boxed = box({2.9f, -1, -1}, {3.01f, 1, 1});
  boxed.min_neighbors = 1;
  const auto alone = recon::select_particles(particles.positions, boxed, support);
  CHECK(alone.stats.particles_filtered_box == particles.size() - 1);
  CHECK(alone.stats.droplets == 1);
  CHECK(alone.kept.empty());
}

TEST_CASE("particle filter: reconstruct_surface filters positions and attributes before the level set") {
  const float r = 0.025f;
  ParticleSet particles = lattice(8, 0.04f, {0.3f, 0.3f, 0.3f});
  add_particle(particles, {1, 1, 1});
  add_particle(particles, {-1, 0.5f, 0});
  const std::size_t n = particles.size();

  const auto plain = recon::reconstruct_surface(particles, settings(json::object(), r).pipeline);
  CHECK_FALSE(plain.filtered_particles.has_value());  // no filter: no copy
  CHECK(plain.stats.particles == n);
  CHECK(plain.stats.particle_filter.particles_in == n);
  CHECK(analyze_topology(plain.mesh).components == 3);  // the block and two single-particle blobs

  const auto dropped = recon::reconstruct_surface(particles, settings({{"min_neighbors", 3}}, r).pipeline);
  REQUIRE(dropped.filtered_particles.has_value());
  CHECK(dropped.stats.particle_filter.droplets == 2);
  CHECK(dropped.stats.particles == n - 2);
  CHECK(dropped.densities.size() == n - 2);
  check_aligned(particles, *dropped.filtered_particles);
  CHECK(analyze_topology(dropped.mesh).components == 1);
  CHECK(dropped.stats.stages.front().name == "particle_filter");

  // A filter that removes nothing makes no copy either.
  const auto kept_all = recon::reconstruct_surface(particles, settings({{"aabb_min", {-5, -5, -5}}}, r).pipeline);
  CHECK_FALSE(kept_all.filtered_particles.has_value());
  CHECK(kept_all.mesh.triangle_count() == plain.mesh.triangle_count());

  // The box cuts the lattice in half (x < 0.43: 4 of its 8 columns) and the strays.
  const auto half = recon::reconstruct_surface(particles, settings({{"aabb_min", {0, 0, 0}}, {"aabb_max", {0.43, 1, 1}}}, r).pipeline);
  REQUIRE(half.filtered_particles.has_value());
  CHECK(half.stats.particles == 8 * 8 * 4);
  CHECK(half.stats.particle_filter.particles_filtered_box == n - half.stats.particles);
  check_aligned(particles, *half.filtered_particles);
}

TEST_CASE("particle filter: a filter that removes every particle gives an empty mesh and a warning") {
  const ParticleSet particles = test::jittered_sphere(0.1f, 0.025f, {}, 0.1f, 3);
  const auto rec = recon::reconstruct_surface(particles, settings({{"aabb_min", {5, 5, 5}}}).pipeline);
  CHECK(rec.mesh.vertex_count() == 0);
  CHECK(rec.stats.particles == 0);
  CHECK(rec.stats.particle_filter.particles_filtered_box == particles.size());
  REQUIRE(rec.stats.warnings.size() == 1);
  CHECK(rec.stats.warnings[0].find("removed all") != std::string::npos);
}

TEST_CASE("particle filter: the configuration section is validated, with the JSON pointer in messages") {
  CHECK(filter_error({{"aabb_min", {0, 1, 0}}, {"aabb_max", {1, 0, 1}}}) ==
        "/particle_filter/aabb_max: lies below aabb_min on the y axis (0.0 < 1.0)");
  CHECK(filter_error({{"aabb_min", {0, 0}}}) == "/particle_filter/aabb_min: must be a point [x, y, z], null or [], got [0,0]");
  CHECK(filter_error({{"aabb_max", {0, "a", 0}}}).find("/particle_filter/aabb_max: must be a point [x, y, z] of numbers") == 0);
  CHECK(filter_error({{"aabb", {0, 0, 0}}}) ==
        "/particle_filter/aabb: unknown parameter; valid: aabb_min, aabb_max, min_neighbors, droplets");
  CHECK(filter_error({{"min_neighbors", -1}}).find("/particle_filter/min_neighbors: value -1 is outside") == 0);
  CHECK(filter_error({{"droplets", "keep"}}) == "/particle_filter/droplets: must be one of drop, spray, got \"keep\"");
  CHECK(filter_error(5).find("/particle_filter: must be an object") == 0);
  CHECK(filter_error({{"aabb_min", {0, 0, 0}}, {"aabb_max", {0, 0, 0}}}).empty());  // a point is a valid box

  const auto s = settings({{"aabb_min", json::array()}, {"aabb_max", {1, 2, 3}}, {"min_neighbors", 4}, {"droplets", "spray"}});
  CHECK(s.effective["particle_filter"] ==
        json({{"aabb_min", nullptr}, {"aabb_max", {1, 2, 3}}, {"min_neighbors", 4}, {"droplets", "spray"}}));
  const auto& f = s.pipeline.particle_filter;
  CHECK_FALSE(f.box_min.has_value());
  REQUIRE(f.box_max.has_value());
  CHECK(*f.box_max == Vec3f{1, 2, 3});
  CHECK(f.min_neighbors == 4);
  CHECK(f.droplets == recon::DropletMode::spray);
  CHECK_FALSE(settings(json::object()).pipeline.particle_filter.active());

  // --set works on the section of a file that leaves it out.
  json sparse = {{"particle_radius", 0.016}};
  config::apply_override(sparse, "particle_filter.min_neighbors=2");
  config::apply_override(sparse, "particle_filter.aabb_max=[1,1,1]");
  const auto overridden = config::build_settings(sparse).pipeline.particle_filter;
  CHECK(overridden.min_neighbors == 2);
  CHECK(overridden.box_max.has_value());
}

TEST_CASE("particle filter: an inactive section leaves the config hash as before; an active one changes it") {
  // The damsmall configuration (configs/damsmall.json; the comment is not hashed) keeps its hash.
  const json damsmall = {{"particle_radius", 0.016}, {"smoothing_length", 2.0}, {"cube_size", 1.0}, {"iso_value", 0.6}};
  const auto effective = config::build_settings(damsmall).effective;
  CHECK(effective.contains("particle_filter"));
  CHECK(config::config_hash(effective) == "4b6d169c");
  json without = effective;
  without.erase("particle_filter");  // an effective configuration written before the section existed
  CHECK(config::config_hash(without) == "4b6d169c");

  const auto hash_with = [&](const json& filter) {
    json cfg = damsmall;
    cfg["particle_filter"] = filter;
    return config::config_hash(config::build_settings(cfg).effective);
  };
  CHECK(hash_with({{"aabb_min", json::array()}, {"aabb_max", nullptr}}) == "4b6d169c");
  CHECK(hash_with({{"droplets", "spray"}}) == "4b6d169c");  // no droplet filter: the mode changes nothing
  CHECK(hash_with({{"min_neighbors", 3}}) != "4b6d169c");
  CHECK(hash_with({{"min_neighbors", 3}}) != hash_with({{"min_neighbors", 3}, {"droplets", "spray"}}));
  CHECK(hash_with({{"aabb_max", {1, 1, 1}}}) != "4b6d169c");
  CHECK(hash_with({{"aabb_max", {1, 1, 1}}}) != hash_with({{"aabb_max", {1, 1, 2}}}));
}
