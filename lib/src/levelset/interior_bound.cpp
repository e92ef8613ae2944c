#include "interior_bound.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "../core/parallel.hpp"
#include "../kernels/value_pairs.hpp"

namespace surfrec::levelset::detail {

bool tangent_bound_holds(const kernels::KernelTable& kernel) {
  const float* t = kernel.samples();
  const std::size_t n = kernel.size();
  if (n < 3 || t[n - 1] != 0.0f) return false;
  const double scale = std::abs(static_cast<double>(t[0])) + 1e-30;
  for (std::size_t i = 0; i < n; ++i)
    if (!(t[i] >= 0.0f)) return false;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double second = static_cast<double>(t[i - 1]) - 2.0 * t[i] + t[i + 1];
    if (second < -1e-6 * scale) return false;  // float rounding of a convex function's samples
  }
  return true;
}

int brick_size_for(int block_size, double cube_size, double support) {
  const double h = 0.5 * support;
  int k = 2;
  while (k < block_size && static_cast<double>(k) * cube_size <= 0.5 * h * (1.0 + 1e-9)) ++k;
  return k;
}

// The smallest share f of the support (in steps of 0.05) such that the kernel's volume integral
// beyond f·H is at most kTailShare of the whole: ∫ T(r²) r² dr over [fH, H] against [0, H], from the
// table (u = r², so r² dr = √u du / 2). Particles farther than f·H from an anchor are left out of
// its sums: each one left out is a term T ≥ 0 dropped, so the bound stays a lower bound, and deep
// inside it loses about that share of Φ + c (the cubic spline: 0.85, 0.6 %).
double reach_share(const kernels::KernelTable& kernel) {
  constexpr double kTailShare = 0.01;
  const float* t = kernel.samples();
  const std::size_t n = kernel.size();
  const double step = 1.0 / kernel.inverse_step();  // in u
  std::vector<double> beyond(n + 1, 0.0);           // ∫ from sample i to the end
  for (std::size_t i = n - 1; i-- > 0;) {
    const double u0 = static_cast<double>(i) * step, u1 = u0 + step;
    const double mid = 0.5 * (t[i] + t[i + 1]) * std::sqrt(0.5 * (u0 + u1));
    beyond[i] = beyond[i + 1] + std::max(mid, 0.0) * step;
  }
  if (!(beyond[0] > 0)) return 1.0;
  const double H2 = static_cast<double>(kernel.support_squared());
  double share = 1.0;
  for (double f = 0.95; f > 0.5; f -= 0.05) {
    const auto i = std::min(static_cast<std::size_t>(f * f * H2 / step), n - 1);
    if (beyond[i] > kTailShare * beyond[0]) break;
    share = f;
  }
  return share;
}


TableTangents::TableTangents(const kernels::KernelTable& kernel)
    : samples(kernel.samples()),
      inverse_step(kernel.inverse_step()),
      size(kernel.size()),
      support_squared(static_cast<double>(kernel.support_squared())) {}

double TableTangents::value(double u, double* slope) const {
  const double x = std::min(u * inverse_step, static_cast<double>(size - 1));
  const auto j = std::min(static_cast<std::size_t>(x), size - 2);
  const double a = samples[j], b = samples[j + 1];
  if (slope) *slope = (b - a) * inverse_step;
  return a + (x - static_cast<double>(j)) * (b - a);
}

InteriorBound::InteriorBound(const ParticleBlocks& blocks, std::span<const float> volumes,
                             const kernels::KernelTable& kernel, float iso, bool simd)
    : blocks_(blocks),
      volumes_(volumes),
      table_(kernel),
      table_pairs_(kernels::detail::value_pairs(kernel)),
      last_table_index_(std::nextafter(static_cast<float>(kernel.size() - 1), 0.0f)),
      iso_(iso),
      brick_(brick_size_for(blocks.block_size(), blocks.cube_size(), blocks.support())),
      bricks_((blocks.block_size() + brick_ - 1) / brick_),
      row_(bricks_ <= 4 ? 4 : bricks_),
      usable_(tangent_bound_holds(kernel)) {
  support_ = static_cast<float>(blocks.support());
  reach_ = support_ * static_cast<float>(reach_share(kernel));
#ifdef SURFREC_AVX2
  use_avx2_ = simd && surfrec::detail::cpu_has_avx2();
#else
  (void)simd;
#endif
}

// Coordinates relative to the block's first lattice point (small numbers: no cancellation in G).
// Anchor i (brick centre) is at a_i = (k·i + (k − 1)/2)·c on each axis.
void InteriorBound::accumulate(const BlockCoord& block, float reach, float* sums) const {
  const int B = blocks_.block_size();
  const double c = blocks_.cube_size();
  const auto& x = blocks_.sorted_positions();
  std::fill(sums, sums + 5 * field_size(), 0.0f);
#ifdef SURFREC_AVX2
  if (row_ == 4 && use_avx2_) {  // rows of four anchors: two rows at a time in eight lanes
    accumulate_avx2(block, reach, sums);
    return;
  }
#endif
  blocks_.for_each_source_particle(block, [&](std::uint32_t p) {
    float xr[3];
    for (int a = 0; a < 3; ++a) xr[a] = static_cast<float>(x[p][a] - static_cast<double>(block[a]) * B * c);
    add_particle(xr, volumes_[p], reach, sums);
  });
}

// Per anchor the sums F = Σ v T(u), S = Σ v s and M = Σ v s x_j, from which G = 2 (a·S − M). Float
// sums of at most a few hundred terms of size ≤ 1: their rounding (~1e-5) is far below kMargin.
void InteriorBound::add_particle(const float* xr, float v, float reach, float* sums) const {
  const int k = brick_, nb = bricks_;
  const double c = blocks_.cube_size();
  const auto step = static_cast<float>(k * c), inverse_step = static_cast<float>(1.0 / (k * c));
  const float H = reach;  // the particles within `reach` of an anchor
  const float H2 = reach >= support_ ? static_cast<float>(table_.support_squared) : reach * reach;
  const auto first = static_cast<float>(0.5 * (k - 1) * c);
  // Per axis the anchors within the support (one more either side is harmless: u ≥ H² adds 0) and
  // their squared distances along that axis; d[a][i] = H² outside that range.
  int lo[3], hi[3];
  float dist[3][64];
  const float* d[3] = {dist[0], dist[1], dist[2]};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, static_cast<int>(std::floor((xr[a] - H - first) * inverse_step)));
    hi[a] = std::min(nb - 1, static_cast<int>(std::ceil((xr[a] + H - first) * inverse_step)));
    if (lo[a] > hi[a]) return;
    for (int i = 0; i < row_; ++i) {
      const float di = first + static_cast<float>(i) * step - xr[a];
      dist[a][i] = i >= lo[a] && i <= hi[a] ? di * di : H2;
    }
  }
  const float vx[3] = {v * xr[0], v * xr[1], v * xr[2]};
  const std::size_t n = field_size();
  float* const F = sums;
  float* const S = F + n;
  float* const M[3] = {S + n, S + 2 * n, S + 3 * n};
  const float* const table = table_.samples;
  const auto inverse_table_step = static_cast<float>(table_.inverse_step);
  const float x0 = xr[0] - first;  // the particle in anchor units along x: anchors ix with |ix·step − x0| < reach
  for (int iz = lo[2]; iz <= hi[2]; ++iz)
    for (int iy = lo[1]; iy <= hi[1]; ++iy) {
      const float uyz = d[1][iy] + d[2][iz];
      if (uyz >= H2) continue;
      const std::size_t row = static_cast<std::size_t>((iz * row_ + iy) * row_);
      // The anchors of this row within the support (widened by one: the test below decides).
      const float row_reach = std::sqrt(H2 - uyz);
      const int from = std::max(lo[0], static_cast<int>(std::floor((x0 - row_reach) * inverse_step))),
                to = std::min(hi[0], static_cast<int>(std::ceil((x0 + row_reach) * inverse_step)));
      for (int ix = from; ix <= to; ++ix) {
        const float u = d[0][ix] + uyz;
        if (u >= H2) continue;
        const float t = std::min(u * inverse_table_step, last_table_index_);
        const auto j = static_cast<std::int32_t>(t);
        const float w0 = table[j], dw = table[j + 1] - w0;
        const float w = w0 + (t - static_cast<float>(j)) * dw;
        const float slope = dw * inverse_table_step;  // ≤ 0
        const std::size_t i = row + static_cast<std::size_t>(ix);
        F[i] += v * w;
        S[i] += v * slope;
        M[0][i] += vx[0] * slope;
        M[1][i] += vx[1] * slope;
        M[2][i] += vx[2] * slope;
      }
    }
}

#ifdef SURFREC_AVX2
// accumulate() and add_particle() for rows of four anchors with AVX2: a particle's anchor ranges
// and axis distances four anchors at a time, then rows iy and iy + 1 of a z-plane as eight
// consecutive anchors; the same float operations per anchor as the scalar loop, anchors outside
// the support (or outside the particle's range) masked to 0. The whole loop lives in this one
// function so that nothing AVX2 is called across a function boundary.
__attribute__((target("avx2"))) void InteriorBound::accumulate_avx2(const BlockCoord& block, float reach,
                                                                    float* sums) const {
  const int B = blocks_.block_size(), k = brick_;
  const double c = blocks_.cube_size();
  const auto& x = blocks_.sorted_positions();
  const std::size_t n = field_size();
  float* const F = sums;
  float* const S = F + n;
  float* const M0 = S + n;
  float* const M1 = M0 + n;
  float* const M2 = M1 + n;
  const auto step = static_cast<float>(k * c), inverse_step = static_cast<float>(1.0 / (k * c));
  const float H = reach;  // the particles within `reach` of an anchor
  const float H2 = reach >= support_ ? static_cast<float>(table_.support_squared) : reach * reach;
  const auto first = static_cast<float>(0.5 * (k - 1) * c);
  const __m128 first4 = _mm_set1_ps(first), inverse_step4 = _mm_set1_ps(inverse_step), H4 = _mm_set1_ps(H),
               H2_4 = _mm_set1_ps(H2);
  const __m128 anchors = _mm_add_ps(first4, _mm_mul_ps(_mm_setr_ps(0, 1, 2, 3), _mm_set1_ps(step)));
  const __m128i index = _mm_setr_epi32(0, 1, 2, 3), zero4 = _mm_setzero_si128(), last4 = _mm_set1_epi32(bricks_ - 1);
  const __m256d origin = _mm256_setr_pd(static_cast<double>(block[0]) * B * c, static_cast<double>(block[1]) * B * c,
                                        static_cast<double>(block[2]) * B * c, 0.0);
  const __m256 h2 = _mm256_set1_ps(H2), inv = _mm256_set1_ps(static_cast<float>(table_.inverse_step)),
               lastv = _mm256_set1_ps(last_table_index_);
  alignas(16) float dist[3][4];
  alignas(16) std::int32_t lo[4], hi[4];
  alignas(16) float xr[4];
  ParticleBlocks::Ranges ranges;
  const int n_ranges = blocks_.source_ranges(block, ranges);
  for (int range = 0; range < n_ranges; ++range)
    for (std::uint32_t p = ranges[static_cast<std::size_t>(range)].first;
         p < ranges[static_cast<std::size_t>(range)].last; ++p) {
      if (!blocks_.reaches(ranges[static_cast<std::size_t>(range)], p)) continue;
      const Vec3f& xp = x[p];
      const __m128 r = _mm256_cvtpd_ps(_mm256_sub_pd(
          _mm256_setr_pd(static_cast<double>(xp[0]), static_cast<double>(xp[1]), static_cast<double>(xp[2]), 0.0),
          origin));  // relative to the block's first lattice point, as in add_particle
      const __m128i lo4 = _mm_max_epi32(
          _mm_cvttps_epi32(_mm_floor_ps(_mm_mul_ps(_mm_sub_ps(_mm_sub_ps(r, H4), first4), inverse_step4))), zero4);
      const __m128i hi4 = _mm_min_epi32(
          _mm_cvttps_epi32(_mm_ceil_ps(_mm_mul_ps(_mm_sub_ps(_mm_add_ps(r, H4), first4), inverse_step4))), last4);
      if (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(lo4, hi4))) & 7) continue;
      _mm_store_si128(reinterpret_cast<__m128i*>(lo), lo4);
      _mm_store_si128(reinterpret_cast<__m128i*>(hi), hi4);
      _mm_store_ps(xr, r);
      for (int a = 0; a < 3; ++a) {
        const __m128 di = _mm_sub_ps(anchors, _mm_set1_ps(xr[a]));
        const __m128i in =
            _mm_andnot_si128(_mm_cmpgt_epi32(_mm_set1_epi32(lo[a]), index),
                             _mm_andnot_si128(_mm_cmpgt_epi32(index, _mm_set1_epi32(hi[a])), _mm_set1_epi32(-1)));
        _mm_store_ps(dist[a], _mm_blendv_ps(H2_4, _mm_mul_ps(di, di), _mm_castsi128_ps(in)));
      }
      const float v = volumes_[p];
      const __m128 dx4 = _mm_load_ps(dist[0]);  // H² outside [lo[0], hi[0]] (masked)
      const __m256 dxv = _mm256_set_m128(dx4, dx4), vv = _mm256_set1_ps(v), vx0 = _mm256_set1_ps(v * xr[0]),
                   vx1 = _mm256_set1_ps(v * xr[1]), vx2 = _mm256_set1_ps(v * xr[2]);
      for (int iz = lo[2]; iz <= hi[2]; ++iz)
        for (int pair = lo[1] / 2; pair <= hi[1] / 2; ++pair) {
          const int iy = 2 * pair;
          const float u0 = dist[1][iy] + dist[2][iz], u1 = dist[1][iy + 1] + dist[2][iz];  // H² + … outside the range
          if (u0 >= H2 && u1 >= H2) continue;
          const std::size_t row = static_cast<std::size_t>((iz * 4 + iy) * 4);
          const __m256 u = _mm256_add_ps(dxv, _mm256_set_m128(_mm_set1_ps(u1), _mm_set1_ps(u0)));
          const __m256 mask = _mm256_cmp_ps(u, h2, _CMP_LT_OQ);
          const __m256 t = _mm256_min_ps(_mm256_mul_ps(u, inv), lastv);
          const __m256i j = _mm256_cvttps_epi32(t);
          __m256 w0, dw;  // T[j] and T[j + 1] − T[j]
          kernels::detail::gather_value_pairs(table_pairs_.data(), j, w0, dw);
          const __m256 w =
              _mm256_and_ps(_mm256_add_ps(w0, _mm256_mul_ps(_mm256_sub_ps(t, _mm256_cvtepi32_ps(j)), dw)), mask);
          const __m256 slope = _mm256_and_ps(_mm256_mul_ps(dw, inv), mask);
          _mm256_storeu_ps(F + row, _mm256_add_ps(_mm256_loadu_ps(F + row), _mm256_mul_ps(vv, w)));
          _mm256_storeu_ps(S + row, _mm256_add_ps(_mm256_loadu_ps(S + row), _mm256_mul_ps(vv, slope)));
          _mm256_storeu_ps(M0 + row, _mm256_add_ps(_mm256_loadu_ps(M0 + row), _mm256_mul_ps(vx0, slope)));
          _mm256_storeu_ps(M1 + row, _mm256_add_ps(_mm256_loadu_ps(M1 + row), _mm256_mul_ps(vx1, slope)));
          _mm256_storeu_ps(M2 + row, _mm256_add_ps(_mm256_loadu_ps(M2 + row), _mm256_mul_ps(vx2, slope)));
        }
    }
}
#endif

double InteriorBound::lower_bound(const float* sums, int ix, int iy, int iz) const {
  const int k = brick_;
  const double c = blocks_.cube_size();
  const std::size_t n = field_size();
  const auto i = static_cast<std::size_t>((iz * row_ + iy) * row_ + ix);
  const double F = sums[i], S = sums[n + i];
  const double half = 0.5 * (k - 1) * c, step = k * c;
  const double anchor[3] = {half + ix * step, half + iy * step, half + iz * step};
  double g = 0;
  for (int a = 0; a < 3; ++a) g += std::abs(2.0 * (anchor[a] * S - sums[(2 + a) * n + i]));
  return F - g * half + S * 3.0 * half * half - iso_;
}

double InteriorBound::smallest_bound(const float* sums, double stop_below) const {
  double smallest = 1e30;
  for (int iz = 0; iz < bricks_; ++iz)
    for (int iy = 0; iy < bricks_; ++iy)
      for (int ix = 0; ix < bricks_; ++ix) {
        smallest = std::min(smallest, lower_bound(sums, ix, iy, iz));
        if (!(smallest >= stop_below)) return smallest;
      }
  return smallest;
}

bool InteriorBound::proves_inside(const BlockCoord& block, float* sums) const {
  accumulate(block, reach_, sums);
  const double smallest = smallest_bound(sums, kMargin - kRetryBelow);
  if (smallest > kMargin) return true;
  if (!(smallest >= kMargin - kRetryBelow) || reach_ >= support_) return false;
  accumulate(block, support_, sums);  // a near miss: every particle within the support
  return smallest_bound(sums, kMargin) > kMargin;
}

std::vector<char> InteriorBound::prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const {
  std::vector<char> inside(targets.size(), 0);
  if (!usable_ || targets.empty()) return inside;
  // Each thread's sums on cache lines of their own: sharing a line with the kernel tables (which
  // every thread reads) made two threads slower than one.
  constexpr std::size_t kLineFloats = 64 / sizeof(float);
  struct Scratch {
    std::vector<float> storage;
    float* sums;
  };
  surfrec::detail::parallel_for(
      static_cast<std::int64_t>(targets.size()), ctx,
      [&] {
        Scratch scratch{std::vector<float>(5 * field_size() + 3 * kLineFloats), nullptr};
        const auto address = reinterpret_cast<std::uintptr_t>(scratch.storage.data());
        scratch.sums =
            scratch.storage.data() + kLineFloats + (kLineFloats - address / sizeof(float) % kLineFloats) % kLineFloats;
        return scratch;
      },
      [&](Scratch& scratch, std::int64_t t) {
        inside[static_cast<std::size_t>(t)] = proves_inside(targets[static_cast<std::size_t>(t)], scratch.sums);
      });
  return inside;
}

double InteriorBound::brick_lower_bound(const BlockCoord& block, int bx, int by, int bz, bool reduced) const {
  std::vector<float> sums(5 * field_size());
  accumulate(block, reduced ? reach_ : support_, sums.data());
  return lower_bound(sums.data(), bx, by, bz);
}
double InteriorBound::block_upper_bound(const BlockCoord& block) const {
  const int B = blocks_.block_size();
  const double c = blocks_.cube_size();
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<double>(block[a]) * B * c;
    hi[a] = (static_cast<double>(block[a]) * B + B - 1) * c;
  }
  const auto& x = blocks_.sorted_positions();
  double sum = 0;
  blocks_.for_each_source_particle(block, [&](std::uint32_t p) {
    {
      double u = 0;
      for (int a = 0; a < 3; ++a) {
        const double d = std::max({lo[a] - x[p][a], 0.0, x[p][a] - hi[a]});
        u += d * d;
      }
      if (u < table_.support_squared) sum += volumes_[p] * table_.value(u, nullptr);
    }
  });
  return sum - iso_;
}

bool InteriorBound::proven_outside(const BlockCoord& block) const {
  return usable_ && block_upper_bound(block) < -kMargin;
}

}  // namespace surfrec::levelset::detail
