// Zhu & Bridson 2005, "Animating sand as a fluid": Φ(x) = r̄(x) − |x − x̄(x)| with the weighted
// averages x̄ = Σ w_i x_i / Σ w_i and r̄ = Σ w_i r_i / Σ w_i, w_i = k(|x − x_i| / R),
// k(s) = max(0, 1 − s²)³, R = the kernel support. Positive inside, like every surfrec level set.
#include <algorithm>
#include <cmath>

#include "../builtins.hpp"
#include "particle_blocks.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::levelset {
namespace {

// Φ of one block at a time, from the particles of the 27 bins around it.
class ZhuBridsonField final : public Field {
 public:
  ZhuBridsonField(const LevelSetInput& input, float particle_radius, Context& ctx)
      : R_(input.kernel->support()),
        r_particle_(particle_radius),
        blocks_(input.positions, input.cube_size, R_, detail::block_size_for(R_, input.cube_size), input.budget, ctx) {}

  float cube_size() const override { return blocks_.cube_size(); }
  int block_size() const override { return blocks_.block_size(); }
  float background() const override { return -R_; }
  const std::vector<BlockCoord>& blocks() const override { return blocks_.candidates(); }
  Sign sign(std::size_t) const override { return Sign::unknown; }
  std::uint64_t memory_bytes() const override { return blocks_.memory_bytes(); }

  void evaluate(std::size_t index, float* values) const override {
    const BlockCoord coord = blocks_.candidates()[index];
    const int B = blocks_.block_size();
    const std::size_t points = static_cast<std::size_t>(B) * B * B;
    const float inv_R2 = 1.0f / (R_ * R_);
    const auto& x = blocks_.sorted_positions();
    thread_local std::vector<float> sum_w, sum_x;
    sum_w.assign(points, 0.0f);
    sum_x.assign(points * 3, 0.0f);
    blocks_.for_each_source_particle(coord, [&](std::uint32_t p) {
      {
        const Vec3f xp = x[p];
        blocks_.for_each_point_in_support(coord, p, [&](int point, float r2) {
          const float s = 1.0f - r2 * inv_R2;
          const float w = s * s * s;
          const auto i = static_cast<std::size_t>(point);
          sum_w[i] += w;
          sum_x[3 * i] += w * xp.x;
          sum_x[3 * i + 1] += w * xp.y;
          sum_x[3 * i + 2] += w * xp.z;
        });
      }
    });
    const double c = blocks_.cube_size();
    for (int lz = 0; lz < B; ++lz)
      for (int ly = 0; ly < B; ++ly)
        for (int lx = 0; lx < B; ++lx) {
          const auto i = static_cast<std::size_t>((lz * B + ly) * B + lx);
          if (!(sum_w[i] > 0)) {
            values[i] = -R_;
            continue;
          }
          const double inv = 1.0 / sum_w[i];
          const double px = (static_cast<double>(coord[0]) * B + lx) * c, py = (static_cast<double>(coord[1]) * B + ly) * c,
                       pz = (static_cast<double>(coord[2]) * B + lz) * c;
          const double ex = px - sum_x[3 * i] * inv, ey = py - sum_x[3 * i + 1] * inv, ez = pz - sum_x[3 * i + 2] * inv;
          // r̄ = r for equal radii; clamp to the background so far points stay outside.
          values[i] = std::max(static_cast<float>(r_particle_ - std::sqrt(ex * ex + ey * ey + ez * ez)), -R_);
        }
  }

 private:
  float R_, r_particle_;
  detail::ParticleBlocks blocks_;
};

class ZhuBridsonLevelSet final : public LevelSet {
 public:
  explicit ZhuBridsonLevelSet(double radius_factor) : radius_factor_(radius_factor) {}
  std::string name() const override { return "zhu_bridson"; }
  bool needs_neighbor_search() const override { return false; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel) throw InvalidInput("zhu_bridson level set: kernel (for its support radius) required");
    LevelSetResult result;
    result.field = std::make_unique<ZhuBridsonField>(input, static_cast<float>(input.particle_radius * radius_factor_), ctx);
    return result;
  }

 private:
  double radius_factor_;
};

}  // namespace
}  // namespace surfrec::levelset

namespace surfrec::detail {
std::unique_ptr<levelset::LevelSet> make_zhu_bridson_level_set(config::ParamReader& reader) {
  const double factor = reader.number("radius_factor", 2.0, 0.0, 100.0,
                                      "particle radius r_i used in the averaged radius, in multiples of particle_radius",
                                      true);
  return std::make_unique<levelset::ZhuBridsonLevelSet>(factor);
}
}  // namespace surfrec::detail
