// The `anisotropic` level set's samples against a direct sum of its ellipsoidal kernels: the splat
// cuts every row to the chord of each ellipsoid, which must lose no point of any support.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "helpers/level_set_grid.hpp"
#include "helpers/synthetic.hpp"
#include "levelset/anisotropy.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/levelset/density.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

using namespace surfrec;
using nlohmann::json;

TEST_CASE("anisotropic level set: every sample equals the direct sum of the ellipsoidal kernels") {
  const float r = 0.025f;
  // A jittered ball with a flat slab on top: spheres inside, flattened and tilted kernels at the
  // curved surface, flat ones on the slab.
  ParticleSet particles = test::jittered_sphere(0.12f, r, {0.011f, -0.3f, 0.7f}, 0.25f, 5);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> jitter(-0.3f * r, 0.3f * r);
  for (int i = -8; i <= 8; ++i)
    for (int k = -8; k <= 8; ++k)
      particles.positions.push_back({0.011f + 2 * r * i + jitter(rng), -0.14f + jitter(rng), 0.7f + 2 * r * k + jitter(rng)});
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["cube_size"] = 0.5;
  cfg["level_set"] = {{"type", "anisotropic"}};
  const auto evaluated = test::evaluate_level_set(particles.positions, cfg);
  const auto& p = evaluated->settings.pipeline;
  const kernels::KernelTable& table = evaluated->table;
  const levelset::SparseGrid& grid = evaluated->grid;

  // The level set's defaults: the neighbourhood is the support (l = 2 h). The densities are those
  // the kernels come with (taken where the surface passes moved the particles).
  levelset::detail::AnisotropyParams params;
  params.neighborhood_radius = table.support();
  std::vector<float> rho;
  const auto kernels =
      levelset::detail::compute_kernels(particles.positions, *p.neighbor_search, params, null_context(), &table, &rho);
  std::size_t tilted = 0;  // ellipsoids whose axes are not the lattice's
  for (const auto& k : kernels)
    tilted += !k.spherical && std::max({std::abs(k.A[1]), std::abs(k.A[2]), std::abs(k.A[4])}) >
                                     0.05f * std::max({k.A[0], k.A[3], k.A[5]});
  REQUIRE(tilted >= 10);  // the ball's surface: tilted ellipsoids, not only axis-aligned ones

  const auto phi = [&](Vec3f x) {
    double sum = 0;
    for (std::size_t j = 0; j < kernels.size(); ++j) {
      const auto& k = kernels[j];
      const Vec3f d = x - k.centre;
      const float qx = k.A[0] * d.x + k.A[1] * d.y + k.A[2] * d.z, qy = k.A[1] * d.x + k.A[3] * d.y + k.A[4] * d.z,
                  qz = k.A[2] * d.x + k.A[4] * d.y + k.A[5] * d.z;
      sum += static_cast<double>(k.det / rho[j]) * table.value(qx * qx + qy * qy + qz * qz);
    }
    return sum - p.params.iso_value;
  };
  const auto& blocks = grid.stored_blocks();
  REQUIRE(!blocks.empty());
  const int B = grid.block_size();
  double max_error = 0;
  std::size_t near_surface = 0;
  for (int n = 0; n < 4000; ++n) {
    const auto& b = blocks[rng() % blocks.size()];
    const int lx = static_cast<int>(rng() % B), ly = static_cast<int>(rng() % B), lz = static_cast<int>(rng() % B);
    const std::int64_t i = std::int64_t{b.coord[0]} * B + lx, j = std::int64_t{b.coord[1]} * B + ly,
                       k = std::int64_t{b.coord[2]} * B + lz;
    const double expected = phi(grid.position(i, j, k));
    near_surface += std::abs(expected) < 0.3;
    max_error = std::max(max_error, std::abs(grid.value(i, j, k) - expected));
  }
  MESSAGE("max |Phi - direct sum| at 4000 grid points: " << max_error << ", " << near_surface << " near the surface");
  CHECK(near_surface > 100);
  CHECK(max_error < 1e-4);
}

TEST_CASE("anisotropic level set: the AVX2 splat gives the scalar one's samples bit for bit") {
  const float r = 0.025f;
  const ParticleSet particles = test::jittered_sphere(0.1f, r, {0.3f, 0.01f, -0.2f}, 0.3f, 9);
  std::vector<float> grids[2];  // every stored sample, block by block
  for (int simd = 0; simd < 2; ++simd) {
    json cfg = config::default_config();
    cfg["particle_radius"] = r;
    cfg["cube_size"] = 0.45;
    cfg["level_set"] = {{"type", "anisotropic"}, {"params", {{"simd", simd == 1}}}};
    const auto evaluated = test::evaluate_level_set(particles.positions, cfg);
    const levelset::SparseGrid& grid = evaluated->grid;
    const int B = grid.block_size();
    for (const auto& b : grid.stored_blocks())
      for (int k = 0; k < B * B * B; ++k) {
        const std::int64_t i = std::int64_t{b.coord[0]} * B + k % B, j = std::int64_t{b.coord[1]} * B + (k / B) % B,
                           l = std::int64_t{b.coord[2]} * B + k / (B * B);
        grids[simd].push_back(grid.value(i, j, l));
      }
  }
  REQUIRE(grids[0].size() > 10000);
  REQUIRE(grids[0].size() == grids[1].size());
  CHECK(std::memcmp(grids[0].data(), grids[1].data(), grids[0].size() * sizeof(float)) == 0);
}
