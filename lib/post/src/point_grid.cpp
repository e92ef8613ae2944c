#include "point_grid.hpp"

#include <limits>
#include <numeric>

#include "mesh_util.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {

PointGrid::PointGrid(std::span<const Vec3f> points, float cell) : cell_(cell) {
  if (!(cell > 0) || !std::isfinite(cell)) throw InvalidInput("grid cell size must be positive and finite");
  if (points.size() >= std::numeric_limits<std::uint32_t>::max()) throw InvalidInput("too many points for a grid");
  Aabb box;
  for (const Vec3f& p : points) box.extend(p);
  origin_ = box.empty() ? Vec3f{} : box.min;

  std::vector<std::pair<Key, std::uint32_t>> keyed(points.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(points.size()); ++i)
    keyed[static_cast<std::size_t>(i)] = {key_of(points[static_cast<std::size_t>(i)]), static_cast<std::uint32_t>(i)};
  std::sort(keyed.begin(), keyed.end());

  order_.resize(points.size());
  sorted_points_.resize(points.size());
  starts_.clear();
  cells_.clear();
  for (std::size_t s = 0; s < keyed.size(); ++s) {
    if (s == 0 || keyed[s].first != keyed[s - 1].first) {
      cells_.push_back(keyed[s].first);
      starts_.push_back(static_cast<std::uint32_t>(s));
    }
    order_[s] = keyed[s].second;
    sorted_points_[s] = points[keyed[s].second];
  }
  starts_.push_back(static_cast<std::uint32_t>(keyed.size()));
}

long long PointGrid::nearest(Vec3f p) const {
  long long best = -1;
  float best_d2 = std::numeric_limits<float>::max();
  for_each_within(p, cell_ * 2.0f, [&](std::uint32_t j, float d2) {
    if (d2 < best_d2) best_d2 = d2, best = j;
  });
  return best;
}

float support_radius(const PostInput& input) {
  if (input.kernel && input.kernel->support() > 0) return input.kernel->support();
  if (input.particle_radius > 0) return 4 * input.particle_radius;
  throw InvalidInput("post-processing needs the kernel or the particle radius of the reconstruction");
}

std::vector<float> particle_densities(const PostInput& input, const PointGrid& grid, Context& ctx) {
  const ParticleView& particles = *input.particles;
  if (input.densities.size() == particles.size()) return {input.densities.begin(), input.densities.end()};
  if (!input.kernel) throw InvalidInput("particle densities are missing and there is no kernel to compute them");
  const kernels::KernelTable& W = *input.kernel;
  std::vector<float> rho(particles.size());
  parallel_for(particles.size(), ctx, [&](std::size_t i) {
    double sum = 0;
    grid.for_each_within(particles.positions[i], W.support(), [&](std::uint32_t, float d2) { sum += W.value(d2); });
    rho[i] = static_cast<float>(sum);
  });
  return rho;
}

std::vector<std::uint32_t> vertex_neighbor_counts(std::span<const Vec3f> vertices, const PointGrid& grid,
                                                  float support, Context& ctx) {
  std::vector<std::uint32_t> counts(vertices.size());
  parallel_for(vertices.size(), ctx, [&](std::size_t v) {
    std::uint32_t n = 0;
    grid.for_each_within(vertices[v], support, [&](std::uint32_t, float) { ++n; });
    counts[v] = n;
  });
  return counts;
}

}  // namespace surfrec::post::detail
