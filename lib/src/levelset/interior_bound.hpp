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
// summed over any subset of the particles (each one left out adds T ≥ 0 to Φ, which only helps):
// here, the particles the block gathers for its splat, the terms of those at u ≥ H² masked to 0.
// S ≤ 0 makes the right side concave in v, so its minimum over the brick is at a corner: F − Σ_a |G_a| e/2 + S·3(e/2)²
// for brick edge e. The linear term cancels deep inside the fluid (G ≈ ∇Φ ≈ 0), which is what makes the bound tight
// there; per-particle minima (kernel at the largest particle-to-brick distance) are not: for the cubic spline at t =
// 0.6 they fail already on bricks of a quarter of h.
//
// Each anchor first sums only the particles within reach() < H of it (the kernel's tail beyond holds
// at most 1 % of its volume integral): fewer terms, the same proofs in practice; a block that falls
// just short is summed again with every particle within the support.
//
// Outside. T decreases in u, so Φ(x) + c ≤ Σ_j V_j T(d_j²) with d_j the distance from particle j to
// the block's box.
//
// Both are compared with a margin that covers the float rounding of the splat. The brick edge is the
// largest up to h/2, but at least two samples: where the quadratic term stays below the interior
// value 1 − c (bricks of 0.75 h prove nothing on a jittered lattice at c = 0.6).

#include <cstdint>
#include <span>
#include <vector>

#include "../core/cpu.hpp"
#include "particle_blocks.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/field.hpp"

namespace surfrec::levelset::detail {

/// A kernel table T(u), u = r², read in double as the piecewise linear function it is, with the
/// slope of each piece (the tangent bound's s).
struct TableTangents {
  explicit TableTangents(const kernels::KernelTable& kernel);
  /// T(u) (u ≥ 0; beyond the support the last piece, 0 there), and the slope of its piece in *slope if given.
  double value(double u, double* slope) const;
  const float* samples;
  double inverse_step;
  std::size_t size;
  double support_squared;
};

/// True if the tangent bound holds for `kernel`'s table: convex in u, non-negative, zero at the support.
bool tangent_bound_holds(const kernels::KernelTable& kernel);

/// The smallest share f of the support (steps of 0.05) beyond which the kernel's volume integral
/// holds at most 1 % of the whole (the cubic spline: 0.85): the particles farther than f·H from an
/// anchor can be left out of a first try at little loss.
double reach_share(const kernels::KernelTable& kernel);

/// Largest brick (samples per edge, at least 2, at most the block size) whose edge is at most h/2
/// (h = support / 2).
int brick_size_for(int block_size, double cube_size, double support);

class InteriorBound {
 public:
  /// `volumes` per sorted particle of `blocks`; `iso` is c. usable() is false (and nothing is
  /// proven) if the table is not convex, non-negative and zero at the support. `simd` sums with
  /// AVX2 where the processor has it (the same sums bit for bit).
  InteriorBound(const ParticleBlocks& blocks, std::span<const float> volumes, const kernels::KernelTable& kernel,
                float iso, bool simd = true);

  bool usable() const { return usable_; }
  /// Samples per brick edge. Bricks start every brick_size() samples from the block's first; the
  /// last one per axis may reach past the block (its bound then covers more than the block needs).
  int brick_size() const { return brick_; }
  /// Bricks per block edge: ceil(block size / brick size).
  int bricks_per_edge() const { return bricks_; }
  /// True if every sample of `block` is proven outside (Φ < 0).
  bool proven_outside(const BlockCoord& block) const;
  /// For each of `targets`, whether every brick is proven inside: each target gathers the particles
  /// that may reach it and sums them at its brick centres (targets in parallel, no shared writes).
  std::vector<char> prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const;
  /// The lower bound of Φ over brick (bx, by, bz) (brick indices within `block`), from the
  /// particles within reach() of its anchor if `reduced`, else within the support; for tests.
  double brick_lower_bound(const BlockCoord& block, int bx, int by, int bz, bool reduced = false) const;
  /// How far from an anchor particles are summed on the first try (at most the support).
  float reach() const { return reach_; }
  /// The upper bound of Φ over `block`, for tests.
  double block_upper_bound(const BlockCoord& block) const;

  /// Absolute safety margin on Φ (the splat's float rounding is far below it).
  static constexpr double kMargin = 2e-3;
  /// A block whose first bound (particles within reach()) falls short of kMargin by less than
  /// this is tried again with every particle within the support.
  static constexpr double kRetryBelow = 0.05;

 private:
  using Table = TableTangents;
  /// One block's sums at its brick centres (anchors): F, S, M_x, M_y, M_z (see above, with
  /// G = 2 (a·S − M) for anchor a), each field row_ × row_ × bricks_ floats, anchor (ix, iy, iz) at
  /// (iz·row_ + iy)·row_ + ix. Rows are padded to four anchors when bricks_ ≤ 4 (for eight-lane
  /// pairs of rows).
  std::size_t field_size() const { return static_cast<std::size_t>(row_) * row_ * bricks_; }
  /// Sums (from zero) every particle of `block`'s sources at the anchors within `reach` of it.
  void accumulate(const BlockCoord& block, float reach, float* sums) const;
  /// Adds one particle at `xr` (relative to the block's first lattice point) with volume v.
  void add_particle(const float* xr, float v, float reach, float* sums) const;
  /// Lower bound of Φ (iso subtracted) at the brick of anchor (ix, iy, iz).
  double lower_bound(const float* sums, int ix, int iy, int iz) const;
  /// The smallest brick bound of `sums`, or the first one found below `stop_below`.
  double smallest_bound(const float* sums, double stop_below) const;
  /// Whether every brick of `block` is proven inside: first from the particles within reach_, then,
  /// for a near miss, from all within the support (`sums` is scratch).
  bool proves_inside(const BlockCoord& block, float* sums) const;
#ifdef SURFREC_AVX2
  void accumulate_avx2(const BlockCoord& block, float reach, float* sums) const;
  bool use_avx2_ = false;
#endif

  const ParticleBlocks& blocks_;
  std::span<const float> volumes_;
  Table table_;
  std::vector<float> table_pairs_;  // (T[j], T[j + 1] − T[j]), for the AVX2 rows
  float last_table_index_;          // just below the table's last index
  double iso_;
  float support_;  // H
  float reach_;    // the particles each anchor sums first (see reach_share() in the .cpp)
  int brick_, bricks_, row_;
  bool usable_;
};

}  // namespace surfrec::levelset::detail
