#pragma once
// Proves, without evaluating its samples, that a block of the anisotropic level set lies inside the
// fluid (every sample > 0). Private to the library.
//
// The tangent bound of interior_bound.hpp, with each particle's own metric: Φ(x) + c =
// Σ_j w_j T(u_j(x)), u_j(x) = |A_j (x − x̄_j)|², A_j symmetric, T convex in u, zero beyond H².
// For a brick with centre x₀ and a sample x = x₀ + v, with q_j = A_j (x₀ − x̄_j),
//     u_j(x) − u_j(x₀) = 2 (A_j q_j)·v + |A_j v|²,   |A_j v|² ≤ σ_j² |v|²,
// σ_j an upper bound of A_j's largest eigenvalue (Gershgorin's: the largest row sum of |A_j|).
// Every tangent lies below T and its slope s_j is ≤ 0, so
//     Φ(x) + c ≥ F + g·v + S |v|²,
//     F = Σ w_j T(u_j(x₀)),  g = 2 Σ w_j s_j A_j q_j,  S = Σ w_j s_j σ_j² ≤ 0,
// summed over the particles with |q_j| < f·H at the anchor x₀, f = reach_share() (0.85 for the cubic
// spline: the kernel's tail beyond holds 1 % of its integral; each particle left out adds T ≥ 0 to Φ).
// S ≤ 0 makes the right side concave in v: its minimum over the brick is at a corner,
// F − Σ_a |g_a| e/2 + 3 S (e/2)² for brick edge e. Sums in double; the result is compared with a
// margin far above the splat's float rounding. Bricks as in interior_bound.hpp (edge up to h/2).
//
// Only "inside" is proven: outside blocks are few and cheap next to a deep fluid's interior.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "interior_bound.hpp"
#include "particle_blocks.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/field.hpp"

namespace surfrec::levelset::detail {

/// A particle's anisotropic kernel as the splat and the bound read it (sorted order).
struct EllipsoidKernel {
  std::array<float, 6> A;      ///< symmetric: a00, a01, a02, a11, a12, a22; q = A (x − x̄)
  float weight;                ///< det(A) / ρ
  std::array<float, 3> reach;  ///< half extents of the support box (|q| < H), world units
};

class EllipsoidBound {
 public:
  /// `kernels` per sorted particle of `blocks` (whose sorted positions are the kernels' centres);
  /// `iso` is c. usable() is false (and nothing is proven) if the table does not allow tangents.
  /// `simd` sums four anchors at a time with AVX2 where the processor has it (the same bound up to
  /// rounding, far below kMargin).
  EllipsoidBound(const ParticleBlocks& blocks, std::span<const EllipsoidKernel> kernels,
                 const kernels::KernelTable& kernel, float iso, bool simd = true);

  bool usable() const { return usable_; }
  /// Samples per brick edge; bricks start every brick_size() samples from the block's first.
  int brick_size() const { return brick_; }
  /// Bricks per block edge: ceil(block size / brick size).
  int bricks_per_edge() const { return bricks_; }
  /// For each of `targets`, whether every brick is proven inside (targets in parallel).
  std::vector<char> prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const;
  /// The lower bound of Φ (c subtracted) over brick (bx, by, bz) of `block`; for tests.
  double brick_lower_bound(const BlockCoord& block, int bx, int by, int bz) const;

  /// Absolute safety margin on Φ (the splat's float rounding is far below it).
  static constexpr double kMargin = 2e-3;

 private:
  /// Anchors per field of the sums: rows of row_ (bricks_ rounded up to four) per (y, z).
  std::size_t field_size() const { return static_cast<std::size_t>(bricks_) * bricks_ * row_; }
  /// One row of anchors (fixed y and z) a particle reaches: anchors lo … hi at x0 + ix·step_ from
  /// it along x, starting at `offset` in each field; qyz the y and z part of q = A·(anchor − x̄).
  struct AnchorRow {
    std::size_t offset;
    int lo, hi;
    double x0;
    double qyz[3];
  };
  /// Per thread: the sums of one block (five fields of field_size(): F, S, g_x, g_y, g_z at anchor
  /// (iz·n + iy)·row_ + ix) and one particle's rows.
  struct Scratch {
    std::vector<double> sums;
    std::vector<AnchorRow> rows;
  };
  void accumulate(const BlockCoord& block, Scratch& scratch) const;
  /// Sorted particle p's rows within its box of |q| < share·H into `rows`; false if it adds nothing.
  /// `origin` is the block's first lattice point.
  bool rows_of(std::uint32_t p, const double (&origin)[3], std::vector<AnchorRow>& rows) const;
  void add_particle(std::uint32_t p, const std::vector<AnchorRow>& rows, double* sums) const;
#ifdef SURFREC_AVX2
  void add_particle_avx2(std::uint32_t p, const std::vector<AnchorRow>& rows, double* sums) const;
  bool use_avx2_ = false;
#endif
  /// Lower bound of Φ − c over the brick of `anchor`.
  double lower_bound(const double* sums, std::size_t anchor) const;

  const ParticleBlocks& blocks_;
  std::span<const EllipsoidKernel> kernels_;
  TableTangents table_;
  double iso_;
  int brick_, bricks_;
  double half_;   // half a brick edge, (brick − 1)·c / 2; also the first anchor's offset from the block's first point
  double share_;  // reach_share(): the particles within share·H (in q) of an anchor are summed
  int row_;       // anchors per row in the sums: bricks_ rounded up to four
  double step_;   // between anchors, brick·c
  bool usable_;
};

}  // namespace surfrec::levelset::detail
