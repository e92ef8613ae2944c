// The proof that lets the SPH level set skip blocks: checked against the splat itself on random,
// clustered and adversarial particle sets, for every kernel, several cube sizes and iso values.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "helpers/synthetic.hpp"
#include "levelset/interior_bound.hpp"
#include "levelset/particle_blocks.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/levelset/level_set.hpp"

using namespace surfrec;
using json = nlohmann::json;

namespace {

struct Case {
  std::string name;
  std::vector<Vec3f> positions;
};

template <class Drop>
std::vector<Vec3f> lattice(int nx, int ny, int nz, float r, float jitter, unsigned seed, Drop drop) {
  return test::jittered_box(nx, ny, nz, r, jitter, seed, drop);
}

std::vector<Case> cases(float r) {
  std::vector<Case> out;
  auto none = [](int, int, int) { return false; };
  out.push_back({"jittered box", lattice(18, 18, 18, r, 0.2f, 1, none)});
  out.push_back({"exact lattice on block boundaries", lattice(18, 18, 18, r, 0.0f, 2, none)});
  // One missing particle deep inside, and a missing 2x2x2 cluster: the densest-looking
  // neighbourhoods with a hole, where a loose bound would wrongly prove "inside".
  out.push_back({"lattice with holes", lattice(18, 18, 18, r, 0.1f, 3, [](int i, int j, int k) {
                   return (i == 9 && j == 9 && k == 9) || (i / 2 == 3 && j / 2 == 6 && k / 2 == 6);
                 })});
  // A one-particle-wide slot through the middle: Φ dips between two dense halves.
  out.push_back({"lattice with a slot", lattice(18, 18, 18, r, 0.1f, 4, [](int i, int, int) { return i == 8; })});
  {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 36 * r);
    std::vector<Vec3f> p(5800);
    for (auto& x : p) x = {u(rng), u(rng), u(rng)};
    out.push_back({"uniform random", p});
  }
  {
    std::mt19937 rng(6);
    std::normal_distribution<float> g(0.0f, 3 * r);
    std::uniform_real_distribution<float> u(0.0f, 30 * r);
    std::vector<Vec3f> p;
    for (int c = 0; c < 20; ++c) {
      const Vec3f centre{u(rng), u(rng), u(rng)};
      for (int i = 0; i < 400; ++i) p.push_back(centre + Vec3f{g(rng), g(rng), g(rng)});
    }
    out.push_back({"gaussian clusters", p});
  }
  {
    // Two interpenetrating lattices of different spacing: densities far from uniform.
    auto a = lattice(18, 18, 18, r, 0.1f, 7, none);
    const auto b = lattice(12, 12, 12, 1.5f * r, 0.3f, 8, none);
    a.insert(a.end(), b.begin(), b.end());
    out.push_back({"two lattices", a});
  }
  return out;
}

// The field of `config` over `positions`, with the blocks it proves.
struct Built {
  config::Settings settings;
  kernels::KernelTable table;
  levelset::LevelSetResult level;
};

Built build(const std::vector<Vec3f>& positions, const json& overrides) {
  json config = config::default_config();
  config.merge_patch(overrides);
  Built b{config::build_settings(config), kernels::KernelTable(1.0f, {1.0f, 0.0f}, {0.0f, 0.0f}), {}};
  const auto& p = b.settings.pipeline;
  b.table = p.kernel->make_table(p.params.smoothing_length);
  levelset::LevelSetInput input{positions, &b.table, nullptr, p.params.particle_radius, p.params.cube_size,
                                p.params.iso_value};
  b.level = p.level_set->evaluate(input, null_context());
  return b;
}

}  // namespace

TEST_CASE("interior bound: no block is ever classified against its evaluated samples") {
  const float r = 0.01f;
  std::size_t inside_total = 0, outside_total = 0;
  for (const Case& c : cases(r))
    for (const char* kernel : {"cubic_spline", "wendland_c2", "wendland_c4", "poly6"})
      for (const double cube : {1.0, 0.5, 0.3})
        for (const double iso : {0.3, 0.6, 0.85}) {
          // Every kernel at the usual iso value; the cubic spline (the default) at all three.
          if (std::string(kernel) != "cubic_spline" && (iso != 0.6 || cube == 0.3)) continue;
          CAPTURE(c.name);
          CAPTURE(kernel);
          CAPTURE(cube);
          CAPTURE(iso);
          const Built b = build(c.positions, {{"particle_radius", r},
                                              {"cube_size", cube},
                                              {"iso_value", iso},
                                              {"kernel", {{"type", kernel}}},
                                              {"level_set", {{"type", "sph"}, {"params", {{"skip_interior", true}}}}}});
          const levelset::Field& field = *b.level.field;
          const int B = field.block_size();
          std::vector<float> values(static_cast<std::size_t>(B) * B * B + levelset::Field::kPadding);
          std::size_t wrong = 0;
          for (std::size_t i = 0; i < field.blocks().size(); ++i) {
            const auto sign = field.sign(i);
            if (sign == levelset::Field::Sign::unknown) continue;
            (sign == levelset::Field::Sign::inside ? inside_total : outside_total) += 1;
            field.evaluate(i, values.data());
            for (std::size_t k = 0; k < static_cast<std::size_t>(B) * B * B; ++k)
              wrong += sign == levelset::Field::Sign::inside ? !(values[k] > 0) : values[k] > 0;
          }
          CHECK(wrong == 0);
        }
  MESSAGE("blocks proven inside: " << inside_total << ", outside: " << outside_total);
  CHECK(inside_total > 0);
  CHECK(outside_total > 0);
}

TEST_CASE("interior bound: the brick bound lies below every sample of its brick") {
  // The bound itself, not just the decision: for every brick of every block with all 27 bins
  // occupied, min over the brick's samples of Φ ≥ the bound (up to float rounding).
  const float r = 0.01f;
  for (const Case& c : cases(r))
    for (const double cube : {1.0, 0.5, 0.25}) {
      CAPTURE(c.name);
      CAPTURE(cube);
      const Built b = build(c.positions, {{"particle_radius", r}, {"cube_size", cube}, {"iso_value", 0.6},
                                          {"level_set", {{"type", "sph"}, {"params", {{"skip_interior", false}}}}}});
      const levelset::Field& field = *b.level.field;
      const auto& p = b.settings.pipeline;
      const int B = field.block_size();
      levelset::detail::ParticleBlocks blocks(c.positions, p.params.cube_size, b.table.support(), B, nullptr, null_context());
      std::vector<float> volumes(c.positions.size());
      blocks.densities(b.table, volumes, null_context());
      for (float& v : volumes) v = 1.0f / v;
      const levelset::detail::InteriorBound bound(blocks, volumes, b.table, p.params.iso_value);
      const levelset::detail::InteriorBound scalar(blocks, volumes, b.table, p.params.iso_value, /*simd=*/false);
      REQUIRE(bound.usable());
      const int k = bound.brick_size(), nb = bound.bricks_per_edge();
      std::size_t differing = 0;  // the AVX2 and scalar sums are the same operations: the same bits
      std::vector<float> values(static_cast<std::size_t>(B) * B * B + levelset::Field::kPadding);
      double worst = 1e30, tightest = -1e30;
      std::size_t bricks = 0;
      for (std::size_t i = 0; i < field.blocks().size(); ++i) {
        const auto& coord = field.blocks()[i];
        if (!blocks.surrounded(coord)) continue;
        field.evaluate(i, values.data());
        for (int bz = 0; bz < nb; ++bz)
          for (int by = 0; by < nb; ++by)
            for (int bx = 0; bx < nb; ++bx) {
              float smallest = 1e30f;  // over the brick's samples within the block
              for (int z = 0; z < k && bz * k + z < B; ++z)
                for (int y = 0; y < k && by * k + y < B; ++y)
                  for (int x = 0; x < k && bx * k + x < B; ++x)
                    smallest = std::min(smallest, values[static_cast<std::size_t>(((bz * k + z) * B + by * k + y) * B + bx * k + x)]);
              const double lower = bound.brick_lower_bound(coord, bx, by, bz);
              differing += lower != scalar.brick_lower_bound(coord, bx, by, bz);
              // The first try's bound, from the particles within reach() of the anchor only.
              const double reduced = bound.brick_lower_bound(coord, bx, by, bz, /*reduced=*/true);
              differing += reduced != scalar.brick_lower_bound(coord, bx, by, bz, true);
              worst = std::min({worst, smallest - lower, smallest - reduced});
              tightest = std::max(tightest, lower);
              ++bricks;
            }
      }
      MESSAGE(c.name << ", cube " << cube << ": " << bricks << " bricks of " << k << "^3, min(Φ − bound) = " << worst
                     << ", largest bound " << tightest);
      CHECK(worst > -1e-5);
      CHECK(differing == 0);
    }
}

TEST_CASE("interior bound: the first try sums the particles within 0.85 of the cubic spline's support") {
  // The cubic spline's volume integral beyond q = 1.7 (of 2) is 0.63 % of the whole, beyond 1.6
  // 1.8 %: the first share of the support whose tail is at most 1 % is 0.85.
  const std::vector<Vec3f> one{{0, 0, 0}};
  const Built b = build(one, {{"particle_radius", 0.01}});
  levelset::detail::ParticleBlocks blocks(one, 0.01f, b.table.support(), 8, nullptr, null_context());
  const std::vector<float> volumes{1.0f};
  const levelset::detail::InteriorBound bound(blocks, volumes, b.table, 0.6f);
  CHECK(bound.reach() == doctest::Approx(0.85 * b.table.support()).epsilon(1e-6));
}

TEST_CASE("interior bound: degenerate and non-convex inputs fall back to evaluation") {
  // A non-convex kernel table: no proof is attempted.
  const kernels::KernelTable bumpy(1.0f, {1.0f, 0.2f, 0.5f, 0.0f}, {0, 0, 0, 0});
  const std::vector<Vec3f> one{{0, 0, 0}};
  levelset::detail::ParticleBlocks blocks(one, 0.1f, 1.0f, 10, nullptr, null_context());
  const std::vector<float> volumes{1.0f};
  CHECK_FALSE(levelset::detail::InteriorBound(blocks, volumes, bumpy, 0.5f).usable());
  // A lone particle proves nothing inside; its far blocks may be proven outside.
  const Built b = build(one, {{"particle_radius", 0.01},
                              {"level_set", {{"type", "sph"}, {"params", {{"skip_interior", true}}}}}});
  for (std::size_t i = 0; i < b.level.field->blocks().size(); ++i)
    CHECK(b.level.field->sign(i) != levelset::Field::Sign::inside);
}
