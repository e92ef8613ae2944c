#pragma once
// A uniform grid over a point set for fixed-radius queries at arbitrary positions (mesh vertices
// around particles, vertices around vertices). Points are sorted by cell; the occupied cells are
// kept as a sorted list, so memory follows the points, not their bounding box.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "surfrec/core/types.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec::post::detail {

class PointGrid {
 public:
  /// Indexes `points` (copied) with cubic cells of edge `cell` (> 0).
  PointGrid(std::span<const Vec3f> points, float cell);

  float cell() const { return cell_; }
  std::size_t size() const { return sorted_points_.size(); }

  /// Calls f(index, squared distance) for every point closer than `radius` (≤ cell) to `p`.
  template <class F>
  void for_each_within(Vec3f p, float radius, F&& f) const {
    const float r2 = radius * radius;
    const Key c = key_of(p);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        const Key first{c[0] + dz, c[1] + dy, c[2] - 1}, last{c[0] + dz, c[1] + dy, c[2] + 1};
        auto it = std::lower_bound(cells_.begin(), cells_.end(), first);
        for (; it != cells_.end() && !(last < *it); ++it) {
          const std::size_t cell = static_cast<std::size_t>(it - cells_.begin());
          for (std::uint32_t s = starts_[cell]; s < starts_[cell + 1]; ++s) {
            const float d2 = squared_norm(sorted_points_[s] - p);
            if (d2 < r2) f(order_[s], d2);
          }
        }
      }
  }

  /// Index of the point nearest to `p` among the 27 cells around it, or -1 if there is none.
  long long nearest(Vec3f p) const;

 private:
  // (z, y, x) cell coordinates, ordered lexicographically so that x-neighbours are adjacent.
  using Key = std::array<std::int32_t, 3>;
  Key key_of(Vec3f p) const {
    auto coord = [&](float v, float o) {
      const double c = std::floor((static_cast<double>(v) - o) / cell_);
      return static_cast<std::int32_t>(std::clamp(c, -2.0e9, 2.0e9));
    };
    return {coord(p.z, origin_.z), coord(p.y, origin_.y), coord(p.x, origin_.x)};
  }

  float cell_;
  Vec3f origin_;
  std::vector<Key> cells_;             // occupied cells, sorted
  std::vector<std::uint32_t> starts_;  // cells_.size() + 1 offsets into order_ / sorted_points_
  std::vector<std::uint32_t> order_;   // original point index, grouped by cell
  std::vector<Vec3f> sorted_points_;   // points in the order of order_
};

/// Kernel support radius of the reconstruction (4r when no kernel table is given).
float support_radius(const PostInput& input);

/// Normalised particle densities ρ_j (eq. 14): `input.densities` when it has one value per
/// particle, otherwise computed with `input.kernel` over `grid` (cell = support).
std::vector<float> particle_densities(const PostInput& input, const PointGrid& grid, Context& ctx);

/// Number of particles within the kernel support of each vertex.
std::vector<std::uint32_t> vertex_neighbor_counts(std::span<const Vec3f> vertices, const PointGrid& grid,
                                                  float support, Context& ctx);

}  // namespace surfrec::post::detail
