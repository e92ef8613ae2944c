// The proof that lets the anisotropic level set skip blocks deep inside the fluid: its bound against
// a direct sum over tilted and stretched kernels, its decisions against the splat on random,
// clustered and adversarial particle sets, and the mesh with and without it.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "helpers/level_set_grid.hpp"
#include "helpers/synthetic.hpp"
#include "levelset/ellipsoid_bound.hpp"
#include "levelset/particle_blocks.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using json = nlohmann::json;

namespace {

template <class Drop>
std::vector<Vec3f> lattice(int nx, int ny, int nz, float r, float jitter, unsigned seed, Drop drop) {
  return test::jittered_box(nx, ny, nz, r, jitter, seed, drop);
}
const auto none = [](int, int, int) { return false; };

// A symmetric positive definite A = R diag(λ) Rᵀ from a random rotation and λ in [low, high],
// as (a00, a01, a02, a11, a12, a22), with the half extents of {x : |A x| < H} per axis.
struct Metric {
  std::array<float, 6> A;
  std::array<float, 3> reach;
  float det;
};
Metric random_metric(std::mt19937& rng, float low, float high, float H) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(low, high);
  double R[3][3];
  for (auto& row : R)  // Gram–Schmidt on random vectors: a random rotation
    for (double& v : row) v = g(rng);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < i; ++j) {
      double d = 0;
      for (int a = 0; a < 3; ++a) d += R[i][a] * R[j][a];
      for (int a = 0; a < 3; ++a) R[i][a] -= d * R[j][a];
    }
    double n = 0;
    for (int a = 0; a < 3; ++a) n += R[i][a] * R[i][a];
    for (int a = 0; a < 3; ++a) R[i][a] /= std::sqrt(n);
  }
  const double lambda[3] = {u(rng), u(rng), u(rng)};
  auto entry = [&](int a, int b, double power) {
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += R[i][a] * std::pow(lambda[i], power) * R[i][b];
    return sum;
  };
  Metric m;
  m.A = {static_cast<float>(entry(0, 0, 1)), static_cast<float>(entry(0, 1, 1)), static_cast<float>(entry(0, 2, 1)),
         static_cast<float>(entry(1, 1, 1)), static_cast<float>(entry(1, 2, 1)), static_cast<float>(entry(2, 2, 1))};
  for (int a = 0; a < 3; ++a) m.reach[static_cast<std::size_t>(a)] = static_cast<float>(H * std::sqrt(entry(a, a, -2)) * (1 + 1e-5));
  m.det = static_cast<float>(lambda[0] * lambda[1] * lambda[2]);
  return m;
}

}  // namespace

TEST_CASE("ellipsoid bound: the brick bound lies below Φ at every sample of its brick, tilted kernels included") {
  const float r = 0.01f;
  config::ParamReader reader(json::object(), "/kernel/params");
  const auto kernel = kernels::kernel_registry().find("cubic_spline")->factory(reader);
  const kernels::KernelTable table = kernel->make_table(2.0f * r);  // support H = 4r
  const float H = table.support();
  struct Set {
    std::string name;
    std::vector<Vec3f> centres;
    float low, high;  // eigenvalues of A: 1 is the isotropic kernel, > 1 shorter axes
  };
  std::vector<Set> sets;
  sets.push_back({"spheres on a jittered lattice", lattice(12, 12, 12, r, 0.2f, 1, none), 1.0f, 1.0f});
  sets.push_back({"mildly tilted ellipsoids", lattice(12, 12, 12, r, 0.2f, 2, none), 0.8f, 1.25f});
  sets.push_back({"flat and stretched ellipsoids", lattice(12, 12, 12, r, 0.1f, 3, none), 0.5f, 2.5f});
  sets.push_back({"a lattice with a hole and a slot", lattice(12, 12, 12, r, 0.1f, 4, [](int i, int j, int k) {
                    return (i == 6 && j == 6 && k == 6) || j == 3;
                  }), 0.8f, 1.25f});
  for (const Set& set : sets)
    for (const double cube : {1.0, 0.5}) {
      CAPTURE(set.name);
      CAPTURE(cube);
      std::mt19937 rng(7);
      std::uniform_real_distribution<float> spread(0.7f, 1.3f);
      std::vector<levelset::detail::EllipsoidKernel> unsorted(set.centres.size());
      float widest = H;
      for (auto& k : unsorted) {
        const Metric m = random_metric(rng, set.low, set.high, H);
        k = {m.A, 8 * r * r * r * m.det * spread(rng), m.reach};
        widest = std::max({widest, m.reach[0], m.reach[1], m.reach[2]});
      }
      const auto c = static_cast<float>(cube * r);
      const int B = levelset::detail::block_size_for(widest, c);
      const levelset::detail::ParticleBlocks blocks(set.centres, c, widest, B, nullptr, null_context());
      std::vector<levelset::detail::EllipsoidKernel> sorted(unsorted.size());
      for (std::size_t s = 0; s < sorted.size(); ++s) sorted[s] = unsorted[blocks.order()[s]];
      const float iso = 0.6f;
      const levelset::detail::EllipsoidBound bound(blocks, sorted, table, iso), scalar(blocks, sorted, table, iso, false);
      REQUIRE(bound.usable());
      const auto phi = [&](double x, double y, double z) {
        double sum = 0;
        for (std::size_t s = 0; s < sorted.size(); ++s) {
          const auto& k = sorted[s];
          const Vec3f p = blocks.sorted_positions()[s];
          const double dx = x - p.x, dy = y - p.y, dz = z - p.z;
          const double q0 = k.A[0] * dx + k.A[1] * dy + k.A[2] * dz, q1 = k.A[1] * dx + k.A[3] * dy + k.A[4] * dz,
                       q2 = k.A[2] * dx + k.A[4] * dy + k.A[5] * dz;
          const double u = q0 * q0 + q1 * q1 + q2 * q2;
          if (u < table.support_squared()) sum += k.weight * table.value(static_cast<float>(u));
        }
        return sum - iso;
      };
      const int k = bound.brick_size(), nb = bound.bricks_per_edge();
      double worst = 1e30, tightest = -1e30, apart = 0;
      std::size_t bricks = 0;
      for (const auto& coord : blocks.candidates()) {
        if (!blocks.surrounded(coord)) continue;
        for (int bz = 0; bz < nb; ++bz)
          for (int by = 0; by < nb; ++by)
            for (int bx = 0; bx < nb; ++bx) {
              const double lower = bound.brick_lower_bound(coord, bx, by, bz);
              apart = std::max(apart, std::abs(lower - scalar.brick_lower_bound(coord, bx, by, bz)));
              tightest = std::max(tightest, lower);
              double smallest = 1e30;
              for (int z = 0; z < k && bz * k + z < B; ++z)
                for (int y = 0; y < k && by * k + y < B; ++y)
                  for (int x = 0; x < k && bx * k + x < B; ++x)
                    smallest = std::min(smallest, phi((static_cast<double>(coord[0]) * B + bx * k + x) * c,
                                                      (static_cast<double>(coord[1]) * B + by * k + y) * c,
                                                      (static_cast<double>(coord[2]) * B + bz * k + z) * c));
              worst = std::min(worst, smallest - lower);
              ++bricks;
            }
      }
      MESSAGE(set.name << ", cube " << cube << ": " << bricks << " bricks of " << k << "^3 compared, min(Φ − bound) = "
                       << worst << ", largest bound " << tightest << ", AVX2 − scalar up to " << apart);
      CHECK(bricks > 0);
      CHECK(worst > -1e-5);
      CHECK(apart < 1e-9);
    }
}

TEST_CASE("ellipsoid bound: no block of the anisotropic level set is proven inside against its samples") {
  const float r = 0.01f;
  std::vector<std::pair<std::string, std::vector<Vec3f>>> sets;
  sets.emplace_back("jittered box", lattice(20, 20, 20, r, 0.2f, 11, none));
  sets.emplace_back("box with holes", lattice(20, 20, 20, r, 0.1f, 12, [](int i, int j, int k) {
                      return (i == 10 && j == 10 && k == 10) || (i / 2 == 4 && j / 2 == 6 && k / 2 == 5);
                    }));
  sets.emplace_back("box with a slot", lattice(20, 20, 20, r, 0.1f, 13, [](int i, int, int) { return i == 9; }));
  {
    auto two = lattice(20, 20, 20, r, 0.1f, 14, none);
    const auto b = lattice(13, 13, 13, 1.5f * r, 0.3f, 15, none);
    two.insert(two.end(), b.begin(), b.end());
    sets.emplace_back("two lattices", two);
  }
  std::size_t proven = 0;
  for (const auto& set : sets)
    for (const double cube : {1.0, 0.5})
      for (const double iso : {0.3, 0.6, 0.85}) {
        if (cube == 0.5 && iso != 0.6) continue;
        const std::string& name = set.first;  // not a structured binding: CAPTURE's lambda reads it
        const std::vector<Vec3f>& positions = set.second;
        CAPTURE(name);
        CAPTURE(cube);
        CAPTURE(iso);
        json cfg = config::default_config();
        cfg["particle_radius"] = r;
        cfg["cube_size"] = cube;
        cfg["iso_value"] = iso;
        cfg["level_set"] = {{"type", "anisotropic"}, {"params", {{"skip_interior", true}}}};
        const auto evaluated = test::evaluate_level_set(positions, cfg);
        const levelset::Field& field = *evaluated->result.field;
        const int B = field.block_size();
        std::vector<float> values(static_cast<std::size_t>(B) * B * B + levelset::Field::kPadding);
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < field.blocks().size(); ++i) {
          if (field.sign(i) != levelset::Field::Sign::inside) continue;
          ++proven;
          field.evaluate(i, values.data());
          for (std::size_t k = 0; k < static_cast<std::size_t>(B) * B * B; ++k) wrong += !(values[k] > 0);
        }
        CHECK(wrong == 0);
      }
  MESSAGE("blocks proven inside: " << proven);
  CHECK(proven > 0);
}

TEST_CASE("anisotropic level set: the mesh is the same bit for bit with skip_interior on and off") {
  const float r = 0.01f;
  ParticleSet particles;
  particles.positions = lattice(36, 36, 36, r, 0.2f, 21, none);  // 4³ runs of surrounded blocks inside
  TriangleMesh meshes[2];
  std::size_t proven = 0;
  for (int skip = 0; skip < 2; ++skip) {
    json cfg = config::default_config();
    cfg["particle_radius"] = r;
    cfg["cube_size"] = 1.0;
    cfg["level_set"] = {{"type", "anisotropic"}, {"params", {{"skip_interior", skip == 1}}}};
    const config::Settings settings = config::build_settings(cfg);
    const recon::Reconstruction result = recon::reconstruct_surface(ParticleView(particles), settings.pipeline);
    meshes[skip] = result.mesh;
    if (skip == 1) proven = result.stats.proven_inside_blocks;
  }
  MESSAGE("blocks proven inside: " << proven << ", triangles " << meshes[1].triangle_count());
  CHECK(proven > 0);
  REQUIRE(meshes[0].vertex_count() == meshes[1].vertex_count());
  REQUIRE(meshes[0].triangle_count() == meshes[1].triangle_count());
  CHECK(meshes[0].vertices == meshes[1].vertices);
  CHECK(meshes[0].normals == meshes[1].normals);
  CHECK(meshes[0].triangles == meshes[1].triangles);
}
