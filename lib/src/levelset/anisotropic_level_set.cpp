// The anisotropic SPH level set of Yu & Turk 2013: Φ(x) = Σ_j det(G_j) P(|G_j (x − x̄_j)|) / ρ_j − c,
// each particle's kernel an ellipsoid shaped by its neighbourhood (anisotropy.hpp), splatted block
// by block over the ellipsoids' support boxes on the same streamed blocks as `sph`.
//
// Choices (docs/user_guide.md, "Anisotropic kernels"):
//  - ρ_j is the isotropic SPH density at the particle's own position (eq. 14), as in the paper, so
//    the level set is the isotropic one wherever the kernels are spheres of the isotropic size;
//  - the covariance's eigenvalues are divided by the variance of a full neighbourhood (0.15 R²), so
//    that k_s is dimensionless and k_s = 1 gives an interior particle the isotropic kernel (the
//    paper's k_s = 1400 absorbs its scene's units);
//  - semi-axes are capped at max_stretch times the isotropic support, which bounds every
//    particle's reach and so the blocks a particle can touch.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "../builtins.hpp"
#include "../core/stopwatch.hpp"
#include "anisotropy.hpp"
#include "particle_blocks.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/density.hpp"

namespace surfrec::levelset {
namespace {

using surfrec::detail::seconds_since;

// A particle's kernel in sorted order, with its weight det(A) / ρ folded in.
struct SortedKernel {
  std::array<float, 6> A;
  float weight;
  std::array<float, 3> reach;  // half extents of the support box, world units
};

class AnisotropicField final : public Field {
 public:
  AnisotropicField(const LevelSetInput& input, const std::vector<detail::ParticleKernel>& kernels,
                   std::vector<float> densities, float reach, Context& ctx)
      : W_(*input.kernel),
        iso_(input.iso_value),
        centres_(centres_of(kernels)),
        blocks_(centres_, input.cube_size, reach, detail::block_size_for(reach, input.cube_size), input.budget, ctx),
        densities_(std::move(densities)) {
    std::vector<Vec3f>().swap(centres_);  // ParticleBlocks keeps its own sorted copy
    const float H = W_.support();
    sorted_.resize(kernels.size());
    const auto& order = blocks_.order();
    for (std::size_t s = 0; s < order.size(); ++s) {
      const detail::ParticleKernel& k = kernels[order[s]];
      const float rho = densities_[order[s]];
      sorted_[s] = {k.A, rho > 0 ? k.det / rho : 0.0f, {H * k.reach[0], H * k.reach[1], H * k.reach[2]}};
    }
  }

  float cube_size() const override { return blocks_.cube_size(); }
  int block_size() const override { return blocks_.block_size(); }
  float background() const override { return -iso_; }
  const std::vector<BlockCoord>& blocks() const override { return blocks_.candidates(); }
  Sign sign(std::size_t) const override { return Sign::unknown; }
  std::uint64_t memory_bytes() const override {
    return blocks_.memory_bytes() + sorted_.capacity() * sizeof(SortedKernel) + densities_.capacity() * sizeof(float);
  }
  std::vector<float> particle_densities() const override { return densities_; }

  void evaluate(std::size_t index, float* values) const override {
    const BlockCoord coord = blocks_.candidates()[index];
    const int B = blocks_.block_size();
    std::fill(values, values + static_cast<std::size_t>(B) * B * B, -iso_);
    blocks_.for_each_source_particle(coord, [&](std::uint32_t s) { splat(coord, s, values); });
  }

 private:
  static std::vector<Vec3f> centres_of(const std::vector<detail::ParticleKernel>& kernels) {
    std::vector<Vec3f> out(kernels.size());
    for (std::size_t i = 0; i < kernels.size(); ++i) out[i] = kernels[i].centre;
    return out;
  }

  // Adds particle s's kernel to the points of block `coord` within its support box.
  void splat(const BlockCoord& coord, std::uint32_t s, float* values) const {
    const SortedKernel& k = sorted_[s];
    if (!(k.weight > 0)) return;
    const Vec3f x = blocks_.sorted_positions()[s];
    const int B = blocks_.block_size();
    const double c = blocks_.cube_size();
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      const std::int64_t base = static_cast<std::int64_t>(coord[a]) * B;
      lo[a] = static_cast<int>(std::max<std::int64_t>(static_cast<std::int64_t>(std::ceil((x[a] - k.reach[a]) / c)) - base, 0));
      hi[a] = static_cast<int>(std::min<std::int64_t>(static_cast<std::int64_t>(std::floor((x[a] + k.reach[a]) / c)) - base, B - 1));
      if (hi[a] < lo[a]) return;
    }
    const float H2 = W_.support_squared();
    const auto& A = k.A;
    for (int lz = lo[2]; lz <= hi[2]; ++lz) {
      const auto dz = static_cast<float>((static_cast<double>(coord[2]) * B + lz) * c - x.z);
      for (int ly = lo[1]; ly <= hi[1]; ++ly) {
        const auto dy = static_cast<float>((static_cast<double>(coord[1]) * B + ly) * c - x.y);
        // q = A·r with r = (dx, dy, dz): the y and z parts are fixed along the row.
        const float qx0 = A[1] * dy + A[2] * dz, qy0 = A[3] * dy + A[4] * dz, qz0 = A[4] * dy + A[5] * dz;
        float* row = values + (static_cast<std::size_t>(lz) * B + static_cast<std::size_t>(ly)) * B;
        for (int lx = lo[0]; lx <= hi[0]; ++lx) {
          const auto dx = static_cast<float>((static_cast<double>(coord[0]) * B + lx) * c - x.x);
          const float qx = qx0 + A[0] * dx, qy = qy0 + A[1] * dx, qz = qz0 + A[2] * dx;
          const float q2 = qx * qx + qy * qy + qz * qz;
          if (q2 < H2) row[lx] += k.weight * W_.value_within_support(q2);
        }
      }
    }
  }

  const kernels::KernelTable& W_;
  float iso_;
  std::vector<Vec3f> centres_;
  detail::ParticleBlocks blocks_;
  std::vector<float> densities_;  // input order
  std::vector<SortedKernel> sorted_;
};

class AnisotropicLevelSet final : public LevelSet {
 public:
  AnisotropicLevelSet(detail::AnisotropyParams params, double radius_in_h)
      : params_(params), radius_in_h_(radius_in_h) {}
  std::string name() const override { return "anisotropic"; }
  bool needs_neighbor_search() const override { return true; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel || !input.search) throw InvalidInput("anisotropic level set: kernel and neighbour search required");
    const float H = input.kernel->support();
    detail::AnisotropyParams p = params_;
    // The kernels' support is 2h, so a radius of l·h is l/2 of it; the search reaches the support.
    p.neighborhood_radius = static_cast<float>(radius_in_h_ * H / 2);
    LevelSetResult result;
    auto t = std::chrono::steady_clock::now();
    ctx.begin_stage("densities", 0);
    std::vector<float> densities = compute_densities(input.positions, *input.search, *input.kernel, ctx, input.budget);
    result.timings.emplace_back("densities", seconds_since(t));
    t = std::chrono::steady_clock::now();
    const std::vector<detail::ParticleKernel> kernels = detail::compute_kernels(input.positions, *input.search, p, ctx);
    float reach = 0;
    for (const auto& k : kernels) reach = std::max({reach, k.reach[0], k.reach[1], k.reach[2]});
    result.timings.emplace_back("anisotropy", seconds_since(t));
    t = std::chrono::steady_clock::now();
    result.field = std::make_unique<AnisotropicField>(input, kernels, std::move(densities), std::max(reach, 1e-3f) * H, ctx);
    result.timings.emplace_back("sorting", seconds_since(t));
    return result;
  }

 private:
  detail::AnisotropyParams params_;
  double radius_in_h_;
};

}  // namespace
}  // namespace surfrec::levelset

namespace surfrec::detail {
std::unique_ptr<levelset::LevelSet> make_anisotropic_level_set(config::ParamReader& reader) {
  levelset::detail::AnisotropyParams p;
  const double radius = reader.number("neighborhood_radius", 2.0, 0.0, 2.0,
                                      "r_i in multiples of h: the neighbours within it shape a particle's kernel "
                                      "(at most the kernel support 2h)",
                                      true);
  p.k_r = reader.number("k_r", 4.0, 1.0, 100.0,
                        "largest ratio of a kernel's longest to its shortest axis (the paper's k_r)");
  p.k_s = reader.number("k_s", 1.6, 0.0, 10.0,
                        "scale of the clamped axes; 1 gives a particle with a full neighbourhood about the isotropic "
                        "kernel, 1.6 (default) a wider one that keeps the flattened kernels of surface particles "
                        "overlapping the layer below (dimensionless: the paper's k_s = 1400 absorbs its units)",
                        true);
  p.k_n = reader.number("k_n", 0.5, 0.0, 2.0,
                        "radius of the spherical kernel of particles with few neighbours, relative to the "
                        "isotropic kernel (the paper's k_n)",
                        true);
  p.min_neighbors = static_cast<int>(reader.integer(
      "min_neighbors", 2, 0, 1000,
      "N_ε: particles with at most this many other particles within r_i keep a spherical kernel"));
  p.max_stretch = reader.number("max_stretch", 2.0, 1.0, 4.0,
                                "longest semi-axis a kernel may have, relative to the isotropic support 2h "
                                "(bounds how far a particle reaches)");
  p.volume_preserving = reader.choice("normalization", "reference", {"reference", "volume"},
                                      "how the clamped eigenvalues become axes: divided by the variance of a full "
                                      "neighbourhood (\"reference\": kernels grow where neighbours are far apart) or "
                                      "by their geometric mean (\"volume\": every kernel keeps the isotropic volume)") ==
                        "volume";
  p.lambda = reader.number("lambda", 0.9, 0.0, 1.0,
                           "λ of the centre smoothing: x̄ = (1 − λ) x + λ · (weighted mean of the neighbours)");
  return std::make_unique<levelset::AnisotropicLevelSet>(p, radius);
}
}  // namespace surfrec::detail
