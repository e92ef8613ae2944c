#include "ellipsoid_bound.hpp"

#include <algorithm>
#include <cmath>

#include "../core/cpu.hpp"
#include "../core/parallel.hpp"

namespace surfrec::levelset::detail {

namespace {
// An upper bound of the largest |eigenvalue| of the symmetric A, so that |A v| ≤ it · |v|
// (Gershgorin: every eigenvalue lies within a row's diagonal ± the rest of the row); exact for a
// diagonal A, as deep inside the fluid.
double largest_eigenvalue_bound(const std::array<float, 6>& A) {
  const double a00 = std::abs(A[0]), a01 = std::abs(A[1]), a02 = std::abs(A[2]), a11 = std::abs(A[3]),
               a12 = std::abs(A[4]), a22 = std::abs(A[5]);
  return std::max({a00 + a01 + a02, a11 + a01 + a12, a22 + a02 + a12});
}
}  // namespace

EllipsoidBound::EllipsoidBound(const ParticleBlocks& blocks, std::span<const EllipsoidKernel> kernels,
                               const kernels::KernelTable& kernel, float iso, bool simd)
    : blocks_(blocks),
      kernels_(kernels),
      table_(kernel),
      iso_(iso),
      brick_(brick_size_for(blocks.block_size(), blocks.cube_size(), kernel.support())),
      bricks_((blocks.block_size() + brick_ - 1) / brick_),
      half_(0.5 * (brick_ - 1) * blocks.cube_size()),
      share_(reach_share(kernel)),
      row_((bricks_ + 3) / 4 * 4),
      step_(brick_ * blocks.cube_size()),
      usable_(tangent_bound_holds(kernel) && kernels.size() == blocks.sorted_positions().size()) {
#ifdef SURFREC_AVX2
  use_avx2_ = simd && surfrec::detail::cpu_has_avx2();
#else
  (void)simd;
#endif
}

// Anchor i of an axis (brick centre) is at half_ + i·step_ from the block's first lattice point.
bool EllipsoidBound::rows_of(std::uint32_t p, const double (&origin)[3], std::vector<AnchorRow>& rows) const {
  rows.clear();
  const EllipsoidKernel& k = kernels_[p];
  if (!(k.weight > 0)) return false;
  const int n = bricks_;
  const Vec3f x = blocks_.sorted_positions()[p];
  double rel[3];
  // Most particles the bins hand over reach none of the block's anchors: rejected before dividing.
  const double last = half_ + (n - 1) * step_;
  for (int a = 0; a < 3; ++a) {
    rel[a] = static_cast<double>(x[a]) - origin[a];
    const double reach = share_ * k.reach[a];
    if (rel[a] + reach < half_ || rel[a] - reach > last) return false;
  }
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double reach = share_ * k.reach[a];  // the box of |q| < share·H
    lo[a] = std::max(0, static_cast<int>(std::ceil((rel[a] - reach - half_) / step_)));
    hi[a] = std::min(n - 1, static_cast<int>(std::floor((rel[a] + reach - half_) / step_)));
    if (lo[a] > hi[a]) return false;
  }
  const double a01 = k.A[1], a02 = k.A[2], a11 = k.A[3], a12 = k.A[4], a22 = k.A[5];
  for (int iz = lo[2]; iz <= hi[2]; ++iz) {
    const double dz = half_ + iz * step_ - rel[2];
    for (int iy = lo[1]; iy <= hi[1]; ++iy) {
      const double dy = half_ + iy * step_ - rel[1];
      // q = A·(anchor − x̄) is linear in the anchor's x: its part from y and z here.
      rows.push_back({static_cast<std::size_t>(iz * n + iy) * static_cast<std::size_t>(row_), lo[0], hi[0],
                      half_ - rel[0], {a01 * dy + a02 * dz, a11 * dy + a12 * dz, a12 * dy + a22 * dz}});
    }
  }
  return true;
}

// The terms of each anchor within |q| < share·H: F += w T, S += w s σ², g += 2 w s A q.
void EllipsoidBound::add_particle(std::uint32_t p, const std::vector<AnchorRow>& rows, double* sums) const {
  const EllipsoidKernel& k = kernels_[p];
  const double a00 = k.A[0], a01 = k.A[1], a02 = k.A[2], a11 = k.A[3], a12 = k.A[4], a22 = k.A[5];
  const double sigma = largest_eigenvalue_bound(k.A), w = k.weight, H2 = share_ * share_ * table_.support_squared;
  const std::size_t field = field_size();
  for (const AnchorRow& r : rows)
    for (int ix = r.lo; ix <= r.hi; ++ix) {
      const double dx = r.x0 + ix * step_;
      const double q0 = r.qyz[0] + a00 * dx, q1 = r.qyz[1] + a01 * dx, q2 = r.qyz[2] + a02 * dx;
      const double u = q0 * q0 + q1 * q1 + q2 * q2;
      if (u >= H2) continue;
      double s = 0;
      const double T = table_.value(u, &s);
      const double ws = w * s, two_ws = 2 * ws;
      double* sum = sums + r.offset + static_cast<std::size_t>(ix);
      sum[0] += w * T;
      sum[field] += ws * sigma * sigma;
      sum[2 * field] += two_ws * (a00 * q0 + a01 * q1 + a02 * q2);
      sum[3 * field] += two_ws * (a01 * q0 + a11 * q1 + a12 * q2);
      sum[4 * field] += two_ws * (a02 * q0 + a12 * q1 + a22 * q2);
    }
}

#ifdef SURFREC_AVX2
namespace {
__attribute__((target("avx2"))) inline void add_to(double* at, __m256d v) {
  _mm256_storeu_pd(at, _mm256_add_pd(_mm256_loadu_pd(at), v));
}
}  // namespace

// add_particle() four anchors of a row at a time (rows are padded to a multiple of four; the
// lanes outside lo … hi or at |q| ≥ share·H are masked to 0). The same bound up to rounding.
__attribute__((target("avx2,fma"))) void EllipsoidBound::add_particle_avx2(std::uint32_t p,
                                                                          const std::vector<AnchorRow>& rows,
                                                                          double* sums) const {
  const EllipsoidKernel& k = kernels_[p];
  const __m256d a00 = _mm256_set1_pd(k.A[0]), a01 = _mm256_set1_pd(k.A[1]), a02 = _mm256_set1_pd(k.A[2]),
                a11 = _mm256_set1_pd(k.A[3]), a12 = _mm256_set1_pd(k.A[4]), a22 = _mm256_set1_pd(k.A[5]);
  const double sigma = largest_eigenvalue_bound(k.A);
  const __m256d w = _mm256_set1_pd(k.weight), w_sigma2 = _mm256_set1_pd(k.weight * sigma * sigma),
                two_w = _mm256_set1_pd(2.0 * k.weight), step = _mm256_set1_pd(step_);
  const __m256d H2 = _mm256_set1_pd(share_ * share_ * table_.support_squared),
                inv = _mm256_set1_pd(table_.inverse_step), last = _mm256_set1_pd(static_cast<double>(table_.size - 1)),
                last_piece = _mm256_set1_pd(static_cast<double>(table_.size - 2));
  const __m256d lanes = _mm256_setr_pd(0, 1, 2, 3);
  const std::size_t field = field_size();
  for (const AnchorRow& r : rows) {
    const __m256d qy0 = _mm256_set1_pd(r.qyz[0]), qy1 = _mm256_set1_pd(r.qyz[1]), qy2 = _mm256_set1_pd(r.qyz[2]);
    const __m256d x0 = _mm256_set1_pd(r.x0), from = _mm256_set1_pd(r.lo - 0.5), to = _mm256_set1_pd(r.hi + 0.5);
    for (int ix0 = r.lo & ~3; ix0 <= r.hi; ix0 += 4) {
      const __m256d ix = _mm256_add_pd(lanes, _mm256_set1_pd(ix0));
      const __m256d dx = _mm256_fmadd_pd(ix, step, x0);
      const __m256d q0 = _mm256_fmadd_pd(a00, dx, qy0), q1 = _mm256_fmadd_pd(a01, dx, qy1),
                    q2 = _mm256_fmadd_pd(a02, dx, qy2);
      const __m256d u = _mm256_fmadd_pd(q2, q2, _mm256_fmadd_pd(q1, q1, _mm256_mul_pd(q0, q0)));
      const __m256d in = _mm256_and_pd(_mm256_cmp_pd(u, H2, _CMP_LT_OQ),
                                       _mm256_and_pd(_mm256_cmp_pd(ix, from, _CMP_GT_OQ), _mm256_cmp_pd(ix, to, _CMP_LT_OQ)));
      if (_mm256_movemask_pd(in) == 0) continue;
      // T and its slope from the table's piece j = ⌊x⌋ (at most the last piece), x = u / step.
      const __m256d x = _mm256_min_pd(_mm256_mul_pd(u, inv), last);
      const __m256d j = _mm256_min_pd(_mm256_floor_pd(x), last_piece);
      const __m128i ji = _mm256_cvttpd_epi32(j);
      const __m256d a = _mm256_cvtps_pd(_mm_i32gather_ps(table_.samples, ji, 4));
      const __m256d b = _mm256_cvtps_pd(_mm_i32gather_ps(table_.samples + 1, ji, 4));
      const __m256d rise = _mm256_sub_pd(b, a);
      const __m256d T = _mm256_and_pd(_mm256_fmadd_pd(_mm256_sub_pd(x, j), rise, a), in);
      const __m256d s = _mm256_and_pd(_mm256_mul_pd(rise, inv), in);
      const __m256d two_ws = _mm256_mul_pd(two_w, s);
      double* sum = sums + r.offset + static_cast<std::size_t>(ix0);
      add_to(sum, _mm256_mul_pd(w, T));
      add_to(sum + field, _mm256_mul_pd(w_sigma2, s));
      add_to(sum + 2 * field, _mm256_mul_pd(two_ws, _mm256_fmadd_pd(a02, q2, _mm256_fmadd_pd(a01, q1, _mm256_mul_pd(a00, q0)))));
      add_to(sum + 3 * field, _mm256_mul_pd(two_ws, _mm256_fmadd_pd(a12, q2, _mm256_fmadd_pd(a11, q1, _mm256_mul_pd(a01, q0)))));
      add_to(sum + 4 * field, _mm256_mul_pd(two_ws, _mm256_fmadd_pd(a22, q2, _mm256_fmadd_pd(a12, q1, _mm256_mul_pd(a02, q0)))));
    }
  }
}
#endif

void EllipsoidBound::accumulate(const BlockCoord& block, Scratch& scratch) const {
  scratch.sums.assign(5 * field_size(), 0.0);
  const double B = blocks_.block_size(), c = blocks_.cube_size();
  const double origin[3] = {block[0] * B * c, block[1] * B * c, block[2] * B * c};
  blocks_.for_each_source_particle(block, [&](std::uint32_t p) {
    if (!rows_of(p, origin, scratch.rows)) return;
#ifdef SURFREC_AVX2
    if (use_avx2_) return add_particle_avx2(p, scratch.rows, scratch.sums.data());
#endif
    add_particle(p, scratch.rows, scratch.sums.data());
  });
}

double EllipsoidBound::lower_bound(const double* sums, std::size_t anchor) const {
  const std::size_t field = field_size();
  const double* sum = sums + anchor;
  const double gradient = std::abs(sum[2 * field]) + std::abs(sum[3 * field]) + std::abs(sum[4 * field]);
  return sum[0] - iso_ - gradient * half_ + 3.0 * sum[field] * half_ * half_;
}

std::vector<char> EllipsoidBound::prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const {
  std::vector<char> inside(targets.size(), 0);
  if (!usable_) return inside;
  const int n = bricks_;
  surfrec::detail::parallel_for(
      static_cast<std::int64_t>(targets.size()), ctx, [] { return Scratch(); },
      [&](Scratch& scratch, std::int64_t t) {
        accumulate(targets[static_cast<std::size_t>(t)], scratch);
        const double* sums = scratch.sums.data();
        bool all = true;
        for (int iz = 0; iz < n && all; ++iz)
          for (int iy = 0; iy < n && all; ++iy)
            for (int ix = 0; ix < n && all; ++ix)
              all = lower_bound(sums, static_cast<std::size_t>(iz * n + iy) * row_ + static_cast<std::size_t>(ix)) > kMargin;
        inside[static_cast<std::size_t>(t)] = all ? 1 : 0;
      },
      1);
  return inside;
}

double EllipsoidBound::brick_lower_bound(const BlockCoord& block, int bx, int by, int bz) const {
  Scratch scratch;
  accumulate(block, scratch);
  return lower_bound(scratch.sums.data(), static_cast<std::size_t>(bz * bricks_ + by) * row_ + static_cast<std::size_t>(bx));
}

}  // namespace surfrec::levelset::detail
