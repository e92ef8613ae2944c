#include "interior_bound.hpp"

#include <algorithm>
#include <array>
#include <cmath>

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
      iso_(iso),
      brick_(brick_size_for(blocks.block_size(), blocks.cube_size(), blocks.support())),
      usable_(table_is_convex(kernel) && brick_ >= 2) {}

void InteriorBound::brick_bounds(const BlockCoord& block, std::vector<double>& lower) const {
  const int B = blocks_.block_size(), k = brick_, nb = B / k;
  const double c = blocks_.cube_size();
  const double H = blocks_.support(), H2 = table_.support_squared;
  // Anchors: brick centres, lattice coordinate block·B + k·i + (k − 1)/2 per axis.
  const std::size_t n_anchors = static_cast<std::size_t>(nb) * nb * nb;
  std::vector<std::array<double, 5>> sums(n_anchors, {0, 0, 0, 0, 0});  // F, Gx, Gy, Gz, S
  double origin[3];
  for (int a = 0; a < 3; ++a) origin[a] = (static_cast<double>(block[a]) * B + 0.5 * (k - 1)) * c;
  const auto& x = blocks_.sorted_positions();
  blocks_.for_each_source_particle(block, [&](std::uint32_t p) {
    {
      const Vec3f xp = x[p];
      int lo[3], hi[3];
      double d[3][64];
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::max(0, static_cast<int>(std::ceil((xp[a] - H - origin[a]) / (k * c))));
        hi[a] = std::min(nb - 1, static_cast<int>(std::floor((xp[a] + H - origin[a]) / (k * c))));
        if (lo[a] > hi[a]) empty = true;
        for (int i = lo[a]; i <= hi[a]; ++i) d[a][i] = origin[a] + i * k * c - xp[a];  // x₀ − x_j
      }
      if (empty) return;
      const double v = volumes_[p];
      for (int iz = lo[2]; iz <= hi[2]; ++iz)
        for (int iy = lo[1]; iy <= hi[1]; ++iy) {
          const double uyz = d[1][iy] * d[1][iy] + d[2][iz] * d[2][iz];
          if (uyz >= H2) continue;
          for (int ix = lo[0]; ix <= hi[0]; ++ix) {
            const double u = d[0][ix] * d[0][ix] + uyz;
            if (u >= H2) continue;
            double slope = 0;
            const double w = table_.value(u, &slope);
            auto& s = sums[static_cast<std::size_t>((iz * nb + iy) * nb + ix)];
            s[0] += v * w;
            s[1] += 2 * v * slope * d[0][ix];
            s[2] += 2 * v * slope * d[1][iy];
            s[3] += 2 * v * slope * d[2][iz];
            s[4] += v * slope;
          }
        }
    }
  });
  const double half = 0.5 * (k - 1) * c;
  lower.resize(n_anchors);
  for (std::size_t i = 0; i < n_anchors; ++i) {
    const auto& s = sums[i];
    lower[i] = s[0] - (std::abs(s[1]) + std::abs(s[2]) + std::abs(s[3])) * half + s[4] * 3 * half * half - iso_;
  }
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

bool InteriorBound::all_bricks_inside(const BlockCoord& block) const {
  std::vector<double> lower;
  brick_bounds(block, lower);
  return std::all_of(lower.begin(), lower.end(), [](double l) { return l > kMargin; });
}

Field::Sign InteriorBound::classify(const BlockCoord& block) const {
  if (!usable_) return Field::Sign::unknown;
  // Blocks next to an empty bin are near the surface: not worth a proof attempt.
  if (blocks_.surrounded(block)) return all_bricks_inside(block) ? Field::Sign::inside : Field::Sign::unknown;
  return block_upper_bound(block) < -kMargin ? Field::Sign::outside : Field::Sign::unknown;
}

}  // namespace surfrec::levelset::detail
