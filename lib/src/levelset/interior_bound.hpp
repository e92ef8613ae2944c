#pragma once
// Proves, without evaluating its samples, that a block of the SPH level set lies inside the fluid
// (every sample > 0) or outside it (every sample < 0). Private to the library.
//
// Inside. The kernel table T is piecewise linear in u = r² and, for the built-in kernels, convex in
// u on [0, H²], zero beyond: so every tangent lies below it, T(u) ≥ T(u₀) + s·(u − u₀) with s the
// slope of the piece holding u₀ (this also holds where the splat masks u ≥ H² to 0). For a brick of
// k³ samples with centre x₀ and a sample x = x₀ + v, u_j(x) − u_j(x₀) = 2 (x₀ − x_j)·v + |v|², so
//     Φ(x) + c = Σ_j V_j T(u_j(x)) ≥ F + G·v + S |v|²,
//     F = Σ V_j T(u_j(x₀)),  G = 2 Σ V_j s_j (x₀ − x_j),  S = Σ V_j s_j ≤ 0,
// summed over the particles with u_j(x₀) < H² (the others add ≥ 0). S ≤ 0 makes the right side
// concave in v, so its minimum over the brick is at a corner: F − Σ_a |G_a| e/2 + S·3(e/2)² for
// brick edge e. The linear term cancels deep inside the fluid (G ≈ ∇Φ ≈ 0), which is what makes the
// bound tight there; per-particle minima (kernel at the largest particle-to-brick distance) are not:
// for the cubic spline at t = 0.6 they fail already on bricks of a quarter of h.
//
// Outside. T decreases in u, so Φ(x) + c ≤ Σ_j V_j T(d_j²) with d_j the distance from particle j to
// the block's box.
//
// Both are compared with a margin that covers the float rounding of the splat. The brick edge is at
// most 0.6 h, where the quadratic term stays below the interior value 1 − c.

#include <cstdint>
#include <vector>

#include "../core/cpu.hpp"
#include "particle_blocks.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/field.hpp"

namespace surfrec::levelset::detail {

class InteriorBound {
 public:
  /// `volumes` per sorted particle of `blocks`; `iso` is c. usable() is false (and nothing is
  /// proven) if the table is not convex, non-negative and zero at the support.
  InteriorBound(const ParticleBlocks& blocks, const std::vector<float>& volumes, const kernels::KernelTable& kernel,
                float iso);

  bool usable() const { return usable_; }
  /// Samples per brick edge (divides the block size).
  int brick_size() const { return brick_; }
  /// True if every sample of `block` is proven outside (Φ < 0).
  bool proven_outside(const BlockCoord& block) const;
  /// For each of `targets`, whether every brick is proven inside. The bound of brick_lower_bound(),
  /// with the sums accumulated bin by bin (each particle's reach computed once, then added to
  /// every block it reaches; z-slab by z-slab, three slabs of sums alive) instead of block by block.
  std::vector<char> prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const;
  /// The lower bound of Φ over brick (bx, by, bz) (brick indices within `block`), for tests.
  double brick_lower_bound(const BlockCoord& block, int bx, int by, int bz) const;
  /// The upper bound of Φ over `block`, for tests.
  double block_upper_bound(const BlockCoord& block) const;

  /// Absolute safety margin on Φ (the splat's float rounding is far below it).
  static constexpr double kMargin = 2e-3;

 private:
  struct Table {
    double value(double u, double* slope) const;
    const float* samples;
    double inverse_step;
    std::size_t size;
    double support_squared;
  };
  /// A particle's reach over the anchors of a block and its 26 neighbours, computed once per
  /// particle: the range of anchors within the support per axis (block-relative indices
  /// −nb … 2nb − 1) and, in a separate buffer of 3·window() floats per particle, the squared
  /// distances along each axis to those anchors (axis a, anchor i at a·window() + i + nb).
  struct Reach {
    float xr[3];  // relative to the block's first lattice point
    float volume;
    int lo[3], hi[3];
    int from[3], to[3];  // the neighbour offsets (−1, 0, 1) it reaches per axis
    std::size_t distances;  // start of its squared distances in the buffer
  };
  int window() const { return 3 * (blocks_.block_size() / brick_); }
  void brick_bounds(const BlockCoord& block, std::vector<double>& lower) const;
  /// Appends the reach of particle p (relative to `block`) to `reaches` and `distances`, unless it
  /// reaches no anchor.
  void add_particle_reach(const BlockCoord& block, std::uint32_t p, std::vector<Reach>& reaches,
                          std::vector<float>& distances) const;
  /// Adds the particle of `reach` to the sums of the neighbour block at `offset` (each −1, 0 or 1).
  void add_reach(const Reach& reach, const float* distances, const int* offset, float* sums) const;
  void lower_bounds(const float* sums, std::vector<double>& lower) const;
  std::size_t sums_size() const;
#ifdef SURFREC_AVX2
  void add_rows_avx2(const float* const* d, const int* lo, const int* hi, float v, const float* vx, float* sums) const;
  bool use_avx2_ = false;
#endif

  const ParticleBlocks& blocks_;
  const std::vector<float>& volumes_;
  Table table_;
  float last_table_index_;  // just below the table's last index
  double iso_;
  int brick_;
  bool usable_;
};

}  // namespace surfrec::levelset::detail
