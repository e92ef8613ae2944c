#include "interior_bound.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>

#include "../core/parallel.hpp"

namespace surfrec::levelset::detail {

namespace {

// Convex, non-negative, zero at the end: the tangent bound holds for this table.
bool table_is_convex(const kernels::KernelTable& kernel) {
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

// Largest power-of-two brick (≤ block size, dividing it) whose edge is at most 0.6 h.
int brick_size_for(int block_size, double cube_size, double support) {
  const double h = 0.5 * support;
  int k = 2;
  while (2 * k <= block_size && block_size % (2 * k) == 0 && (2 * k - 1) * cube_size <= 0.6 * h) k *= 2;
  return block_size % k == 0 ? k : 1;
}

}  // namespace

double InteriorBound::Table::value(double u, double* slope) const {
  const double x = std::min(u * inverse_step, static_cast<double>(size - 1));
  const auto j = std::min(static_cast<std::size_t>(x), size - 2);
  const double a = samples[j], b = samples[j + 1];
  if (slope) *slope = (b - a) * inverse_step;
  return a + (x - static_cast<double>(j)) * (b - a);
}

InteriorBound::InteriorBound(const ParticleBlocks& blocks, const std::vector<float>& volumes,
                             const kernels::KernelTable& kernel, float iso)
    : blocks_(blocks),
      volumes_(volumes),
      table_{kernel.samples(), kernel.inverse_step(), kernel.size(), static_cast<double>(kernel.support_squared())},
      last_table_index_(std::nextafter(static_cast<float>(kernel.size() - 1), 0.0f)),
      iso_(iso),
      brick_(brick_size_for(blocks.block_size(), blocks.cube_size(), blocks.support())),
      usable_(table_is_convex(kernel) && brick_ >= 2) {
#ifdef SURFREC_AVX2
  use_avx2_ = surfrec::detail::cpu_has_avx2();
#endif
}

// Coordinates relative to the block's first lattice point (small numbers: no cancellation in G).
// Anchor i (brick centre) is at a_i = (k·i + (k − 1)/2)·c on each axis; i runs over −nb … 2nb − 1
// here, the block and its neighbours on either side.
void InteriorBound::add_particle_reach(const BlockCoord& block, std::uint32_t p, std::vector<Reach>& reaches,
                                       std::vector<float>& distances) const {
  const int B = blocks_.block_size(), k = brick_, nb = B / k, W = window();
  const double c = blocks_.cube_size();
  const auto step = static_cast<float>(k * c), inverse_step = static_cast<float>(1.0 / (k * c));
  const auto H = static_cast<float>(blocks_.support());
  const auto first = static_cast<float>(0.5 * (k - 1) * c);
  const Vec3f xp = blocks_.sorted_positions()[p];
  Reach reach{};
  reach.distances = distances.size();
  for (int a = 0; a < 3; ++a) {
    const float xr = static_cast<float>(xp[a] - static_cast<double>(block[a]) * B * c);
    reach.xr[a] = xr;
    // Anchors within the support along this axis (one more either side is harmless: u ≥ H² is skipped).
    reach.lo[a] = std::max(-nb, static_cast<int>(std::floor((xr - H - first) * inverse_step)));
    reach.hi[a] = std::min(2 * nb - 1, static_cast<int>(std::ceil((xr + H - first) * inverse_step)));
    if (reach.lo[a] > reach.hi[a]) return;
    reach.from[a] = reach.lo[a] < 0 ? -1 : (reach.lo[a] < nb ? 0 : 1);
    reach.to[a] = reach.hi[a] >= nb ? 1 : (reach.hi[a] >= 0 ? 0 : -1);
  }
  distances.resize(reach.distances + 3 * static_cast<std::size_t>(W));
  for (int a = 0; a < 3; ++a) {
    float* const d = distances.data() + reach.distances + static_cast<std::size_t>(a * W + nb);
    for (int i = reach.lo[a]; i <= reach.hi[a]; ++i) {
      const float di = first + static_cast<float>(i) * step - reach.xr[a];
      d[i] = di * di;
    }
  }
  reach.volume = volumes_[p];
  reaches.push_back(reach);
}

// Per anchor the sums F = Σ v T(u), S = Σ v s and M = Σ v s x_j, from which G = 2 (a·S − M). Float
// sums of at most a few hundred terms of size ≤ 1: their rounding (~1e-5) is far below kMargin.
void InteriorBound::add_reach(const Reach& reach, const float* distances, const int* offset, float* sums) const {
  const int B = blocks_.block_size(), k = brick_, nb = B / k, W = window();
  const double c = blocks_.cube_size();
  int lo[3], hi[3];
  const float* d[3];  // d[a][i]: squared distance along axis a to this block's anchor i
  float xr[3];
  for (int a = 0; a < 3; ++a) {
    const int shift = offset[a] * nb;
    lo[a] = std::max(reach.lo[a] - shift, 0);
    hi[a] = std::min(reach.hi[a] - shift, nb - 1);
    if (lo[a] > hi[a]) return;
    d[a] = distances + reach.distances + static_cast<std::size_t>(a * W + nb + shift);
    xr[a] = reach.xr[a] - static_cast<float>(offset[a] * B * c);
  }
  const float v = reach.volume;
  const float vx[3] = {v * xr[0], v * xr[1], v * xr[2]};
#ifdef SURFREC_AVX2
  if (nb == 4 && use_avx2_) {  // blocks of 8 points, bricks of 2: two rows of four anchors, eight lanes
    add_rows_avx2(d, lo, hi, v, vx, sums);
    return;
  }
#endif
  const std::size_t n_anchors = static_cast<std::size_t>(nb) * nb * nb;
  float* const F = sums;
  float* const S = F + n_anchors;
  float* const M[3] = {S + n_anchors, S + 2 * n_anchors, S + 3 * n_anchors};
  const auto H2 = static_cast<float>(table_.support_squared);
  const auto inverse_step = static_cast<float>(1.0 / (k * c));
  const auto first = static_cast<float>(0.5 * (k - 1) * c);
  const float* const table = table_.samples;
  const auto inverse_table_step = static_cast<float>(table_.inverse_step);
  const float x0 = xr[0] - first;  // the particle in anchor units along x: anchors ix with |ix·step − x0| < reach
  for (int iz = lo[2]; iz <= hi[2]; ++iz)
    for (int iy = lo[1]; iy <= hi[1]; ++iy) {
      const float uyz = d[1][iy] + d[2][iz];
      if (uyz >= H2) continue;
      const std::size_t row = static_cast<std::size_t>((iz * nb + iy) * nb);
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
// add_reach's rows for nb = 4 with AVX2: rows iy and iy + 1 of a z-plane are eight consecutive
// anchors; the same float operations per anchor as the scalar loop, anchors outside the support
// (or outside this particle's range) masked to 0.
__attribute__((target("avx2"))) void InteriorBound::add_rows_avx2(const float* const* d, const int* lo, const int* hi,
                                                                  float v, const float* vx, float* sums) const {
  constexpr std::size_t n_anchors = 64;
  float* const F = sums;
  float* const S = F + n_anchors;
  float* const M0 = S + n_anchors;
  float* const M1 = M0 + n_anchors;
  float* const M2 = M1 + n_anchors;
  const auto H2 = static_cast<float>(table_.support_squared);
  const auto inverse_table_step = static_cast<float>(table_.inverse_step);
  // Lanes outside [lo[0], hi[0]] get u = H² (masked).
  alignas(32) float dx[8];
  for (int i = 0; i < 4; ++i) dx[i] = dx[i + 4] = (i >= lo[0] && i <= hi[0]) ? d[0][i] : H2;
  const __m256 dxv = _mm256_load_ps(dx), h2 = _mm256_set1_ps(H2), inv = _mm256_set1_ps(inverse_table_step),
               lastv = _mm256_set1_ps(last_table_index_), vv = _mm256_set1_ps(v), vx0 = _mm256_set1_ps(vx[0]),
               vx1 = _mm256_set1_ps(vx[1]), vx2 = _mm256_set1_ps(vx[2]);
  for (int iz = lo[2]; iz <= hi[2]; ++iz)
    for (int pair = lo[1] / 2; pair <= hi[1] / 2; ++pair) {
      const int iy = 2 * pair;
      const float u0 = iy >= lo[1] ? d[1][iy] + d[2][iz] : H2;
      const float u1 = iy + 1 <= hi[1] ? d[1][iy + 1] + d[2][iz] : H2;
      if (u0 >= H2 && u1 >= H2) continue;
      const std::size_t row = static_cast<std::size_t>((iz * 4 + iy) * 4);
      const __m256 u = _mm256_add_ps(dxv, _mm256_set_m128(_mm_set1_ps(u1), _mm_set1_ps(u0)));
      const __m256 mask = _mm256_cmp_ps(u, h2, _CMP_LT_OQ);
      const __m256 t = _mm256_min_ps(_mm256_mul_ps(u, inv), lastv);
      const __m256i j = _mm256_cvttps_epi32(t);
      const __m256 w0 = _mm256_i32gather_ps(table_.samples, j, 4), w1 = _mm256_i32gather_ps(table_.samples + 1, j, 4);
      const __m256 dw = _mm256_sub_ps(w1, w0);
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
#endif

void InteriorBound::lower_bounds(const float* sums, std::vector<double>& lower) const {
  const int k = brick_, nb = blocks_.block_size() / k;
  const double c = blocks_.cube_size();
  const std::size_t n_anchors = static_cast<std::size_t>(nb) * nb * nb;
  const float* const F = sums;
  const float* const S = F + n_anchors;
  const float* const M[3] = {S + n_anchors, S + 2 * n_anchors, S + 3 * n_anchors};
  const double half = 0.5 * (k - 1) * c, step = k * c;
  lower.resize(n_anchors);
  for (int iz = 0; iz < nb; ++iz)
    for (int iy = 0; iy < nb; ++iy)
      for (int ix = 0; ix < nb; ++ix) {
        const auto i = static_cast<std::size_t>((iz * nb + iy) * nb + ix);
        const double anchor[3] = {half + ix * step, half + iy * step, half + iz * step};
        double g = 0;
        for (int a = 0; a < 3; ++a) g += std::abs(2.0 * (anchor[a] * S[i] - M[a][i]));
        lower[i] = F[i] - g * half + S[i] * 3.0 * half * half - iso_;
      }
}

std::size_t InteriorBound::sums_size() const {
  const int nb = blocks_.block_size() / brick_;
  return 5 * static_cast<std::size_t>(nb) * nb * nb;
}

void InteriorBound::brick_bounds(const BlockCoord& block, std::vector<double>& lower) const {
  std::vector<float> sums(sums_size(), 0.0f);
  std::vector<Reach> reaches;
  std::vector<float> distances;
  blocks_.for_each_source_particle(block, [&](std::uint32_t p) { add_particle_reach(block, p, reaches, distances); });
  const int here[3] = {0, 0, 0};
  for (const Reach& reach : reaches) add_reach(reach, distances.data(), here, sums.data());
  lower_bounds(sums.data(), lower);
}

std::vector<char> InteriorBound::prove_inside(const std::vector<BlockCoord>& targets, Context& ctx) const {
  struct Scratch {
    std::vector<Reach> reaches;
    std::vector<float> distances;
  };
  std::vector<char> inside(targets.size(), 0);
  if (!usable_ || targets.empty()) return inside;
  using Key = std::uint64_t;
  std::map<std::int32_t, std::vector<std::uint32_t>> by_z;  // target slab z → target indices
  for (std::uint32_t t = 0; t < targets.size(); ++t) by_z[targets[t][2]].push_back(t);
  std::map<std::int32_t, std::vector<ParticleBlocks::BinRange>> bins_by_z;
  for (const auto& bin : blocks_.bin_ranges())
    if (by_z.count(bin.coord[2] - 1) || by_z.count(bin.coord[2]) || by_z.count(bin.coord[2] + 1))
      bins_by_z[bin.coord[2]].push_back(bin);
  std::unordered_map<Key, float*> live;  // target block → its sums, for three slabs at a time
  // Each block's sums start on a cache line and fill whole lines: blocks written by different
  // threads at once never share one (sharing them made two threads slower than one).
  constexpr std::size_t kLineFloats = 64 / sizeof(float);
  const std::size_t sums_floats = (sums_size() + kLineFloats - 1) / kLineFloats * kLineFloats;
  std::vector<std::vector<float>> storage(targets.size());
  std::vector<float*> sums_of(targets.size(), nullptr);
  auto open_slab = [&](std::int32_t z) {
    auto it = by_z.find(z);
    if (it == by_z.end()) return;
    for (std::uint32_t t : it->second) {
      storage[t].assign(sums_floats + kLineFloats, 0.0f);
      const auto address = reinterpret_cast<std::uintptr_t>(storage[t].data());
      sums_of[t] = storage[t].data() + (kLineFloats - address / sizeof(float) % kLineFloats) % kLineFloats;
      live.emplace(SparseGrid::key(targets[t]), sums_of[t]);
    }
  };
  auto close_slab = [&](std::int32_t z) {
    auto it = by_z.find(z);
    if (it == by_z.end()) return;
    std::vector<double> lower;
    for (std::uint32_t t : it->second) {
      lower_bounds(sums_of[t], lower);
      inside[t] = std::all_of(lower.begin(), lower.end(), [](double l) { return l > kMargin; });
      live.erase(SparseGrid::key(targets[t]));
      std::vector<float>().swap(storage[t]);
    }
  };
  const std::int32_t z_first = by_z.begin()->first - 1, z_last = by_z.rbegin()->first + 1;
  open_slab(z_first - 1);
  open_slab(z_first);
  for (std::int32_t z = z_first; z <= z_last; ++z) {
    open_slab(z + 1);
    // Bins of slab z write the sums of blocks z − 1 … z + 1; bins three apart in x and y never
    // write the same block, so each of the nine colours runs in parallel without atomics.
    auto it = bins_by_z.find(z);
    if (it != bins_by_z.end())
      for (int colour = 0; colour < 9; ++colour) {
        std::vector<const ParticleBlocks::BinRange*> mine;
        for (const auto& bin : it->second)
          if (((bin.coord[0] % 3 + 3) % 3) * 3 + (bin.coord[1] % 3 + 3) % 3 == colour) mine.push_back(&bin);
        surfrec::detail::parallel_for(
            static_cast<std::int64_t>(mine.size()), ctx, [] { return Scratch(); },
            [&](Scratch& scratch, std::int64_t b) {
              const ParticleBlocks::BinRange& bin = *mine[static_cast<std::size_t>(b)];
              float* slots[27];
              bool any = false;
              for (int d = 0; d < 27; ++d) {
                auto slot = live.find(SparseGrid::key(
                    {bin.coord[0] + d % 3 - 1, bin.coord[1] + (d / 3) % 3 - 1, bin.coord[2] + d / 9 - 1}));
                slots[d] = slot == live.end() ? nullptr : slot->second;
                any = any || slots[d];
              }
              if (!any) return;
              // The bin's particles' reaches once, then block by block, so that one block's sums
              // are written at a time (they stay in the first-level cache).
              scratch.reaches.clear();
              scratch.distances.clear();
              for (std::uint32_t p = bin.first; p < bin.last; ++p)
                add_particle_reach(bin.coord, p, scratch.reaches, scratch.distances);
              for (int d = 0; d < 27; ++d) {
                if (!slots[d]) continue;
                const int offset[3] = {d % 3 - 1, (d / 3) % 3 - 1, d / 9 - 1};
                for (const Reach& reach : scratch.reaches) {
                  bool reaches = true;
                  for (int a = 0; a < 3; ++a) reaches = reaches && offset[a] >= reach.from[a] && offset[a] <= reach.to[a];
                  if (reaches) add_reach(reach, scratch.distances.data(), offset, slots[d]);
                }
              }
            },
            1);
      }
    close_slab(z - 1);
  }
  close_slab(z_last);
  return inside;
}

double InteriorBound::brick_lower_bound(const BlockCoord& block, int bx, int by, int bz) const {
  std::vector<double> lower;
  brick_bounds(block, lower);
  const int nb = blocks_.block_size() / brick_;
  return lower[static_cast<std::size_t>((bz * nb + by) * nb + bx)];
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
