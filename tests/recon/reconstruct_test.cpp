#include <doctest/doctest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>

#include "helpers/brute_force.hpp"
#include "helpers/level_set_grid.hpp"
#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/density.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {
config::Settings settings(json overrides = json::object()) {
  json cfg = config::default_config();
  for (auto it = overrides.begin(); it != overrides.end(); ++it) cfg[it.key()] = it.value();
  return config::build_settings(cfg);
}
}  // namespace

TEST_CASE("level set: grid values equal a brute-force evaluation of eq. 12") {
  const float r = 0.025f;
  const ParticleSet particles = test::jittered_sphere(0.2f, r, {0.013f, -0.4f, 1.1f}, 0.2f, 3);
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["cube_size"] = 0.8;
  const auto evaluated = test::evaluate_level_set(particles.positions, cfg);
  const auto& p = evaluated->settings.pipeline;
  const auto& result = evaluated->result;
  const levelset::SparseGrid& grid = evaluated->grid;
  const std::vector<float> densities = result.field->particle_densities();
  REQUIRE(densities.size() == particles.size());
  const auto rho = test::brute_densities(particles.positions, *p.kernel, p.params.smoothing_length);
  double max_rho_error = 0;
  for (std::size_t i = 0; i < rho.size(); ++i)
    max_rho_error = std::max(max_rho_error, std::abs(densities[i] - rho[i]) / rho[i]);
  MESSAGE("max relative density error " << max_rho_error);
  CHECK(max_rho_error < 1e-5);

  std::mt19937 rng(7);
  const auto& blocks = grid.stored_blocks();
  REQUIRE(!blocks.empty());
  const int B = grid.block_size();
  double max_error = 0;
  for (int n = 0; n < 3000; ++n) {
    const auto& b = blocks[rng() % blocks.size()];
    const int lx = static_cast<int>(rng() % B), ly = static_cast<int>(rng() % B), lz = static_cast<int>(rng() % B);
    const std::int64_t i = std::int64_t{b.coord[0]} * B + lx, j = std::int64_t{b.coord[1]} * B + ly,
                       k = std::int64_t{b.coord[2]} * B + lz;
    const double expected = test::brute_phi(grid.position(i, j, k), particles.positions, rho, *p.kernel,
                                            p.params.smoothing_length, p.params.iso_value);
    max_error = std::max(max_error, std::abs(grid.value(i, j, k) - expected));
  }
  MESSAGE("max |Phi - brute force| at 3000 grid points: " << max_error);
  CHECK(max_error < 2e-5);
}

TEST_CASE("level set: the SIMD splat gives the scalar splat's values bit for bit") {
  const float r = 0.025f;
  const ParticleSet particles = test::jittered_sphere(0.15f, r, {0.013f, -0.4f, 1.1f}, 0.2f, 5);
  for (const double cube : {1.0, 0.5, 0.3, 0.12}) {  // blocks of 8, 8, 14 and 34 points: rows in 1 to 5 chunks
    CAPTURE(cube);
    levelset::SparseGrid grids[2];
    for (int simd = 0; simd < 2; ++simd) {
      json cfg = config::default_config();
      cfg["particle_radius"] = r;
      cfg["cube_size"] = cube;
      cfg["level_set"] = {{"type", "sph"}, {"params", {{"simd", simd == 1}}}};
      grids[simd] = std::move(test::evaluate_level_set(particles.positions, cfg)->grid);
    }
    REQUIRE(grids[0].stored_blocks().size() == grids[1].stored_blocks().size());
    REQUIRE(grids[0].stored_blocks().size() > 0);
    std::size_t differing = 0, values = 0;
    for (std::size_t b = 0; b < grids[0].stored_blocks().size(); ++b) {
      const auto& x = grids[0].stored_blocks()[b];
      const auto& y = grids[1].stored_blocks()[b];
      REQUIRE(x.coord == y.coord);
      REQUIRE(x.values.size() == y.values.size());
      for (std::size_t i = 0; i < x.values.size(); ++i, ++values)
        differing += std::memcmp(&x.values[i], &y.values[i], sizeof(float)) != 0;
    }
    MESSAGE("cube " << cube << ": " << values << " values in " << grids[0].stored_blocks().size() << " blocks, "
                    << differing << " differ");
    CHECK(differing == 0);
  }
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
  const bool avx2 = __builtin_cpu_supports("avx2");
  MESSAGE((avx2 ? "AVX2 splat compared with the scalar one" : "no AVX2 on this processor: both runs were scalar"));
#endif
}

TEST_CASE("level set: a single-pass field gives back the particles behind the extraction, same mesh") {
  // A tall jittered column, 110k particles over 200 layers: the sorted copy (1.3 MB) is given back
  // in steps of 256 KB as the slabs pass, so a read of a particle given back (its volume would read
  // as zero) would change the mesh.
  const float r = 0.025f;
  ParticleSet particles;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> jitter(-0.2f * r, 0.2f * r);
  for (int z = 0; z < 200; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        particles.positions.push_back(Vec3f{0.013f + 2 * r * x, -0.4f + 2 * r * y, 1.1f + 2 * r * z} +
                                      Vec3f{jitter(rng), jitter(rng), jitter(rng)});
  for (const char* level_set : {"sph", "zhu_bridson"}) {
    for (const double cube : {1.0, 0.5}) {
      CAPTURE(level_set);
      CAPTURE(cube);
      const config::Settings s = settings({{"particle_radius", r}, {"cube_size", cube}, {"level_set", {{"type", level_set}}}});
      const auto& p = s.pipeline;
      const kernels::KernelTable table = p.kernel->make_table(p.params.smoothing_length);
      TriangleMesh meshes[2];
      for (int single = 0; single < 2; ++single) {
        levelset::LevelSetInput input{particles.positions, &table, nullptr, r, p.params.cube_size, p.params.iso_value};
        input.densities_wanted = single == 0;
        input.single_pass = single == 1;
        const levelset::LevelSetResult level = p.level_set->evaluate(input, null_context());
        meshes[single] = p.extractor->extract(*level.field, null_context());
        // The lowest block: a field built for one pass has given back its particles by now.
        const auto& blocks = level.field->blocks();
        REQUIRE(!blocks.empty());
        std::size_t lowest = 0;
        for (std::size_t i = 0; i < blocks.size(); ++i)
          if (blocks[i][2] < blocks[lowest][2]) lowest = i;
        const int B = level.field->block_size();
        std::vector<float> values(static_cast<std::size_t>(B) * B * B + levelset::Field::kPadding);
        if (single == 1 && std::string(level_set) == "sph") {
          CHECK_THROWS_AS(level.field->evaluate(lowest, values.data()), std::logic_error);
          CHECK(level.field->stats().released_particles > particles.positions.size() / 2);
        } else {
          CHECK(level.field->stats().released_particles == 0);
          CHECK_NOTHROW(level.field->evaluate(lowest, values.data()));  // other fields keep theirs
        }
      }
      REQUIRE(meshes[0].vertex_count() > 0);
      CHECK(meshes[0].vertices == meshes[1].vertices);  // bit for bit
      CHECK(meshes[0].normals == meshes[1].normals);
      CHECK(meshes[0].triangles == meshes[1].triangles);
    }
  }
}

TEST_CASE("reconstruction: a jittered sphere is one closed outward component at the radius of Phi = 0") {
  const float r = 0.025f, R = 0.3f;
  const ParticleSet particles = test::jittered_sphere(R, r, {0.5f, 0.25f, -1.0f}, 0.1f, 11);
  for (const char* search : {"sorted_grid", "spatial_hash"}) {
    CAPTURE(search);
    auto s = settings({{"particle_radius", r}, {"neighbor_search", {{"type", search}}}});
    const recon::Reconstruction rec = recon::reconstruct_surface(particles, s.pipeline);
    const TriangleMesh& mesh = rec.mesh;
    const MeshTopology topo = analyze_topology(mesh);
    CHECK(topo.closed_manifold());
    CHECK(topo.components == 1);
    CHECK(signed_volume(mesh) > 0);
    // Normals point outward.
    std::size_t outward = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      outward += dot(mesh.normals[v], mesh.vertices[v] - Vec3f{0.5f, 0.25f, -1.0f}) > 0;
    CHECK(outward == mesh.vertices.size());

    // Φ = 0 along rays from the centre, solved by bisection on the brute-force Φ.
    const auto& p = s.pipeline.params;
    const auto rho = test::brute_densities(particles.positions, *s.pipeline.kernel, p.smoothing_length);
    std::mt19937 rng(5);
    double max_gap = 0;
    for (int n = 0; n < 40; ++n) {
      const Vec3f v = mesh.vertices[rng() % mesh.vertices.size()];
      const Vec3f dir = normalized(v - Vec3f{0.5f, 0.25f, -1.0f});
      double lo = 0.5 * R, hi = R + 4 * r;
      auto phi_at = [&](double t) {
        return test::brute_phi(Vec3f{0.5f, 0.25f, -1.0f} + dir * static_cast<float>(t), particles.positions, rho,
                               *s.pipeline.kernel, p.smoothing_length, p.iso_value);
      };
      for (int it = 0; it < 40; ++it) ((phi_at(0.5 * (lo + hi)) > 0) ? lo : hi) = 0.5 * (lo + hi);
      max_gap = std::max(max_gap, std::abs(norm(v - Vec3f{0.5f, 0.25f, -1.0f}) - lo));
    }
    MESSAGE(std::string(search) << ": max distance vertex to ray root " << max_gap << " (cube " << p.cube_size
                                << ")");
    CHECK(max_gap < 0.15 * p.cube_size);

    // Every vertex: |Φ(v)| is within the error bound of linear interpolation along its edge,
    // c²/8 · max|d²Φ/ds²|, with |d²Φ/ds²| ≤ Σ_j V_j · max_r max(|W''(r)|, |W'(r)/r|) over the
    // particles within the support (plus one cube) of v.
    const auto& kernel = *s.pipeline.kernel;
    const double h = p.smoothing_length, H = kernel.support(h);
    double k2 = 0;
    for (int i = 1; i < 4000; ++i) {
      const double rr = H * i / 4000.0, dr = 1e-5 * H;
      const double second = (kernel.value(rr + dr, h) - 2 * kernel.value(rr, h) + kernel.value(rr - dr, h)) / (dr * dr);
      k2 = std::max({k2, std::abs(second), std::abs(kernel.derivative(rr, h) / rr)});
    }
    std::size_t violations = 0;
    double worst_ratio = 0;
    for (const Vec3f& v : mesh.vertices) {
      double volume_near = 0;
      for (std::size_t j = 0; j < particles.size(); ++j)
        if (norm(v - particles.positions[j]) < H + p.cube_size) volume_near += 1.0 / rho[j];
      const double bound = p.cube_size * p.cube_size / 8.0 * k2 * volume_near + 1e-5;
      const double phi = std::abs(test::brute_phi(v, particles.positions, rho, kernel, h, p.iso_value));
      worst_ratio = std::max(worst_ratio, phi / bound);
      violations += phi > bound;
    }
    MESSAGE("all " << mesh.vertices.size() << " vertices: worst |Phi(v)| / interpolation bound = " << worst_ratio);
    CHECK(violations == 0);
  }
}

TEST_CASE("reconstruction: memory follows the fluid, not the bounding box") {
  const float r = 0.025f;
  auto s = settings({{"particle_radius", r}});
  const ParticleSet one = test::jittered_sphere(0.1f, r, {0, 0, 0}, 0.1f, 1);
  ParticleSet two = one;
  for (const Vec3f& x : test::jittered_sphere(0.1f, r, {1000 * r, 0, 0}, 0.1f, 2).positions) two.positions.push_back(x);
  const auto a = recon::reconstruct_surface(one, s.pipeline);
  const auto b = recon::reconstruct_surface(two, s.pipeline);
  MESSAGE("grid bytes: one blob " << a.stats.grid_bytes << ", two blobs 1000 r apart " << b.stats.grid_bytes);
  CHECK(b.stats.grid_bytes <= 2 * a.stats.grid_bytes + 4096);
  CHECK(analyze_topology(b.mesh).components == 2);
}

TEST_CASE("reconstruction: the lattice is global, so translating by whole cubes translates the mesh") {
  const float r = 0.025f;
  auto s = settings({{"particle_radius", r}});
  const ParticleSet a = test::jittered_sphere(0.15f, r, {0.01f, 0.02f, 0.03f}, 0.1f, 4);
  ParticleSet b = a;
  const float shift = 37 * s.pipeline.params.cube_size;
  for (auto& x : b.positions) x.x += shift;
  const auto ma = recon::reconstruct_surface(a, s.pipeline).mesh, mb = recon::reconstruct_surface(b, s.pipeline).mesh;
  CHECK(ma.vertex_count() == mb.vertex_count());
  CHECK(ma.triangle_count() == mb.triangle_count());
}

TEST_CASE("reconstruction: every level set and extractor from the registries gives a closed mesh") {
  const float r = 0.025f;
  const ParticleSet particles = test::jittered_sphere(0.2f, r, {}, 0.1f, 9);
  for (const auto& ls : levelset::level_set_registry().names())
    for (const auto& ex : recon::extractor_registry().names())
      for (const auto& k : kernels::kernel_registry().names()) {
        CAPTURE(ls);
        CAPTURE(ex);
        CAPTURE(k);
        auto s = settings({{"particle_radius", r},
                           {"level_set", {{"type", ls}}},
                           {"extractor", {{"type", ex}}},
                           {"kernel", {{"type", k}}}});
        const auto rec = recon::reconstruct_surface(particles, s.pipeline);
        const MeshTopology topo = analyze_topology(rec.mesh);
        CHECK(rec.mesh.triangle_count() > 100);
        CHECK(topo.closed_manifold());
        CHECK(topo.components == 1);
      }
}

TEST_CASE("config: unknown keys and impossible values are rejected with the key named") {
  auto error = [](json cfg) -> std::string {
    try {
      config::build_settings(cfg);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(error({{"particle_radiuss", 0.1}}).find("/particle_radiuss: unknown key; valid:") == 0);
  CHECK(error({{"particle_radius", 0}}).find("/particle_radius: value 0 is outside (0.0, 1e+30]") == 0);
  CHECK(error({{"particle_radius", -1}}).find("/particle_radius") == 0);
  CHECK(error({{"cube_size", 0}}).find("/cube_size") == 0);
  CHECK(error({{"iso_value", 1.0}}).find("/iso_value: value 1.0 is outside (0.0, 1.0)") == 0);
  CHECK(error({{"iso_value", "high"}}).find("/iso_value: must be a number") == 0);
  CHECK(error({{"kernel", {{"type", "gauss"}}}}).find("/kernel/type: unknown type \"gauss\"; valid: cubic_spline") == 0);
  CHECK(error({{"kernel", {{"type", "poly6"}, {"params", {{"table_sise", 10}}}}}})
            .find("/kernel/params/table_sise: unknown parameter; valid: table_size") == 0);
  CHECK(error({{"extractor", {{"type", "marching_cubes"}, {"params", {{"ambiguity", "x"}}}}}})
            .find("/extractor/params/ambiguity: must be one of") == 0);
  CHECK(error({{"output", {{"format", "stl"}}}}).find("/output/format: cannot write \"stl\"") == 0);
  CHECK(error({{"postprocess", json::array({{{"type", "no_such_step"}}})}}).find("/postprocess/0/type") == 0);
}

TEST_CASE("config: --set overrides by dotted path, and the effective config has every default") {
  json cfg = config::default_config();
  config::apply_override(cfg, "kernel.type=wendland_c2");
  config::apply_override(cfg, "cube_size=0.5");
  config::apply_override(cfg, "kernel.params.table_size=128");
  const auto s = config::build_settings(cfg);
  CHECK(s.effective["kernel"]["type"] == "wendland_c2");
  CHECK(s.effective["kernel"]["params"]["table_size"] == 128);
  CHECK(s.effective["cube_size"] == 0.5);
  CHECK(s.effective["extractor"]["params"]["ambiguity"] == "separate");
  CHECK(s.pipeline.kernel->name() == "wendland_c2");
  CHECK(s.pipeline.params.cube_size == doctest::Approx(0.0125));
  CHECK_THROWS_AS(config::apply_override(cfg, "no_equals_sign"), ConfigError);
  // A block the file leaves out (defaults) can still be set by path.
  json sparse = {{"particle_radius", 0.016}};
  config::apply_override(sparse, "kernel.type=poly6");
  CHECK(config::build_settings(sparse).pipeline.kernel->name() == "poly6");
  // So can a parameter alone: it belongs to the default component of that block.
  json params_only = {{"particle_radius", 0.016}};
  config::apply_override(params_only, "extractor.params.ambiguity=asymptotic_decider");
  const auto with_params = config::build_settings(params_only);
  CHECK(with_params.effective["extractor"]["type"] == "marching_cubes");
  CHECK(with_params.effective["extractor"]["params"]["ambiguity"] == "asymptotic_decider");
  config::apply_override(params_only, "extractor.params.no_such_key=1");
  CHECK_THROWS_AS(config::build_settings(params_only), ConfigError);
  CHECK(config::config_hash(s.effective) != config::config_hash(config::build_settings(config::default_config()).effective));
}

TEST_CASE("reconstruction: a grid over the memory budget fails before allocating, with numbers and a hint") {
  const ParticleSet particles = test::jittered_sphere(0.2f, 0.025f, {}, 0.1f, 9);
  auto s = settings({{"particle_radius", 0.025}, {"cube_size", 0.1}, {"memory_budget_mb", 1}});
  try {
    recon::reconstruct_surface(particles, s.pipeline);
    FAIL("expected InvalidInput");
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    CHECK(what.find("MB") != std::string::npos);
    CHECK(what.find("larger cube_size") != std::string::npos);
  }
}
