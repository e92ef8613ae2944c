#pragma once
// Particle-to-grid splatting without atomics: particles are binned by the block of the lattice
// point below them; each grid block gathers the particles of its 27 neighbouring bins.
// Private to the library.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::levelset::detail {

/// Block edge (in lattice points) such that a particle only reaches its own and adjacent blocks.
int block_size_for(float support, float cube_size);

class ParticleBlocks {
 public:
  /// Bins `positions`; throws InvalidInput if coordinates are too far out for the cube size, or
  /// if the candidate blocks would exceed `memory_budget_bytes` (with the numbers and a hint).
  ParticleBlocks(std::span<const Vec3f> positions, float cube_size, float support, int block_size,
                 std::uint64_t memory_budget_bytes, std::size_t bytes_per_point, Context& ctx);

  int block_size() const { return block_size_; }
  float cube_size() const { return cube_size_; }
  float support() const { return support_; }
  /// Original index of the particle at sorted position s.
  const std::vector<std::uint32_t>& order() const { return order_; }
  const std::vector<Vec3f>& sorted_positions() const { return sorted_; }
  /// Blocks that particles may reach (a superset of those they do reach).
  const std::vector<BlockCoord>& candidates() const { return candidates_; }

  /// Calls f(first, last) for the sorted-particle ranges of the 27 bins around `block`.
  template <class F>
  void for_each_source_range(const BlockCoord& block, F&& f) const {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = bins_.find(SparseGrid::key({block[0] + dx, block[1] + dy, block[2] + dz}));
          if (it != bins_.end()) f(it->second.first, it->second.second);
        }
  }

  /// Calls f(local_index, r2) for every lattice point of `block` strictly within the support of
  /// sorted particle s.
  template <class F>
  void for_each_point_in_support(const BlockCoord& block, std::uint32_t s, F&& f) const {
    const int B = block_size_;
    const float H2 = support_ * support_;
    const auto& range = ranges_[s];
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      const std::int32_t base = block[a] * B;
      lo[a] = std::max(range[a] - base, 0);
      hi[a] = std::min(range[3 + a] - base, B - 1);
      if (lo[a] > hi[a]) return;
    }
    const Vec3f x = sorted_[s];
    const double c = cube_size_;
    float dx2[64];
    const int nx = hi[0] - lo[0] + 1;  // ≤ B ≤ 64
    const double bx = static_cast<double>(block[0]) * B, by = static_cast<double>(block[1]) * B,
                 bz = static_cast<double>(block[2]) * B;
    for (int i = 0; i < nx; ++i) {
      const auto d = static_cast<float>((bx + lo[0] + i) * c - x.x);
      dx2[i] = d * d;
    }
    for (int k = lo[2]; k <= hi[2]; ++k) {
      const auto dz = static_cast<float>((bz + k) * c - x.z);
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const auto dy = static_cast<float>((by + j) * c - x.y);
        const float dyz = dy * dy + dz * dz;
        if (dyz >= H2) continue;
        const int row = (k * B + j) * B + lo[0];
        for (int i = 0; i < nx; ++i) {
          const float r2 = dx2[i] + dyz;
          if (r2 < H2) f(row + i, r2);
        }
      }
    }
  }

 private:
  int block_size_;
  float cube_size_, support_;
  std::vector<std::uint32_t> order_;
  std::vector<Vec3f> sorted_;
  std::vector<std::array<std::int32_t, 6>> ranges_;  // lattice points within the support: lo xyz, hi xyz
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> bins_;
  std::vector<BlockCoord> candidates_;
};

}  // namespace surfrec::levelset::detail
