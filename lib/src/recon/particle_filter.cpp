// The particle filters run before the level set: the box, the droplet (neighbour count) filter,
// and the gathering of the kept particles with all their attributes.
#include "surfrec/recon/particle_filter.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <string>

#include "../core/parallel.hpp"
#include "../neighbors/search_common.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::recon {

namespace {

using CellKey = std::array<std::int64_t, 3>;  // (z, y, x): cells of one (z, y) row are contiguous when sorted

// The particles sorted by grid cell: the positions of cells[c] are positions[start[c] … start[c+1]−1].
struct SortedCells {
  std::vector<CellKey> cells;        // distinct occupied cells, ascending
  std::vector<std::uint32_t> start;  // cells.size() + 1 offsets into `order` / `positions`
  std::vector<std::uint32_t> order;  // input index of each sorted slot
  std::vector<Vec3f> positions;      // positions in sorted order
};

SortedCells sort_by_cell(std::span<const Vec3f> positions, double inverse_cell) {
  std::vector<std::pair<CellKey, std::uint32_t>> keyed(positions.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(positions.size()); ++i) {
    const auto c = neighbors::detail::cell_of(positions[static_cast<std::size_t>(i)], inverse_cell);
    keyed[static_cast<std::size_t>(i)] = {{c.z, c.y, c.x}, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  SortedCells s;
  s.order.resize(keyed.size());
  s.positions.resize(keyed.size());
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      s.cells.push_back(keyed[k].first);
      s.start.push_back(static_cast<std::uint32_t>(k));
    }
    s.order[k] = keyed[k].second;
    s.positions[k] = positions[keyed[k].second];
  }
  s.start.push_back(static_cast<std::uint32_t>(keyed.size()));
  return s;
}

struct SlotRange {
  std::uint32_t first = 0, last = 0;
};

// The sorted slots of the (up to 9 non-empty) rows of three cells around `cell`, the cell's own
// row first (where a capped count is most likely to end early).
void neighbor_ranges(const SortedCells& s, const CellKey& cell, std::vector<SlotRange>& out) {
  constexpr std::int64_t kOffsets[] = {0, -1, 1};
  out.clear();
  for (const std::int64_t dz : kOffsets)
    for (const std::int64_t dy : kOffsets) {
      const CellKey low{cell[0] + dz, cell[1] + dy, cell[2] - 1}, high{cell[0] + dz, cell[1] + dy, cell[2] + 1};
      const auto a = std::lower_bound(s.cells.begin(), s.cells.end(), low);
      const auto b = std::upper_bound(a, s.cells.end(), high);
      if (a != b) out.push_back({s.start[static_cast<std::size_t>(a - s.cells.begin())],
                                 s.start[static_cast<std::size_t>(b - s.cells.begin())]});
    }
}

// Other particles closer than sqrt(r2) to sorted slot `slot`, counted up to `cap`.
std::uint32_t count_around(const SortedCells& s, std::uint32_t slot, const std::vector<SlotRange>& ranges, float r2,
                           std::uint32_t cap) {
  const Vec3f p = s.positions[slot];
  std::uint32_t count = 0;
  for (const SlotRange& range : ranges)
    for (std::uint32_t t = range.first; t < range.last; ++t)
      if (t != slot && neighbors::detail::squared_distance(p, s.positions[t]) < r2 && ++count >= cap) return count;
  return count;
}

std::vector<std::uint32_t> indices_inside_box(std::span<const Vec3f> positions, const ParticleFilterSettings& settings) {
  std::vector<std::uint32_t> kept;
  kept.reserve(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (inside_box(positions[i], settings)) kept.push_back(static_cast<std::uint32_t>(i));
  return kept;
}

template <class T>
std::vector<T> gather_values(std::span<const T> values, std::size_t components, std::span<const std::uint32_t> indices) {
  std::vector<T> out(indices.size() * components);
  for (std::size_t k = 0; k < indices.size(); ++k)
    std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(indices[k] * components), components,
                out.begin() + static_cast<std::ptrdiff_t>(k * components));
  return out;
}

}  // namespace

bool inside_box(Vec3f p, const ParticleFilterSettings& settings) {
  // Written so that a NaN coordinate is outside any box.
  if (settings.box_min) {
    const Vec3f m = *settings.box_min;
    if (!(p.x >= m.x && p.y >= m.y && p.z >= m.z)) return false;
  }
  if (settings.box_max) {
    const Vec3f m = *settings.box_max;
    if (!(p.x <= m.x && p.y <= m.y && p.z <= m.z)) return false;
  }
  return true;
}

std::vector<std::uint32_t> count_neighbors_up_to(std::span<const Vec3f> positions, float radius, std::uint32_t cap,
                                                 Context& ctx) {
  std::vector<std::uint32_t> counts(positions.size(), 0);
  if (cap == 0 || positions.empty()) return counts;
  const double inverse_cell = neighbors::detail::validate_build(positions, radius, "droplet filter", true);
  const SortedCells sorted = sort_by_cell(positions, inverse_cell);
  const float r2 = radius * radius;
  ctx.begin_stage("droplet filter", sorted.cells.size());
  surfrec::detail::parallel_for(
      static_cast<std::int64_t>(sorted.cells.size()), ctx, [] { return std::vector<SlotRange>(); },
      [&](std::vector<SlotRange>& ranges, std::int64_t c) {
        const auto cell = static_cast<std::size_t>(c);
        neighbor_ranges(sorted, sorted.cells[cell], ranges);
        for (std::uint32_t slot = sorted.start[cell]; slot < sorted.start[cell + 1]; ++slot)
          counts[sorted.order[slot]] = count_around(sorted, slot, ranges, r2, cap);
      },
      16);
  return counts;
}

ParticleSelection select_particles(std::span<const Vec3f> positions, const ParticleFilterSettings& settings,
                                   float support, Context& ctx) {
  ParticleSelection out;
  ParticleFilterStats& stats = out.stats;
  stats.particles_in = positions.size();
  stats.spray = settings.min_neighbors > 0 && settings.droplets == DropletMode::spray;
  std::vector<std::uint32_t> in_box = indices_inside_box(positions, settings);
  stats.particles_filtered_box = positions.size() - in_box.size();
  if (settings.min_neighbors == 0) {
    out.kept = std::move(in_box);
    return out;
  }
  std::vector<Vec3f> boxed;
  if (in_box.size() < positions.size()) {
    boxed.reserve(in_box.size());
    for (std::uint32_t i : in_box) boxed.push_back(positions[i]);
  }
  const std::span<const Vec3f> candidates = in_box.size() < positions.size() ? std::span<const Vec3f>(boxed) : positions;
  const std::vector<std::uint32_t> counts = count_neighbors_up_to(candidates, support, settings.min_neighbors, ctx);
  out.kept.reserve(in_box.size());
  for (std::size_t k = 0; k < in_box.size(); ++k) {
    if (counts[k] >= settings.min_neighbors) {
      out.kept.push_back(in_box[k]);
      continue;
    }
    ++stats.droplets;
    if (stats.spray && stats.spray_indices.size() < max_listed_spray_points) {
      stats.spray_indices.push_back(in_box[k]);
      stats.spray_positions.push_back(candidates[k]);
    }
  }
  return out;
}

ParticleSet gather_particles(const ParticleView& particles, std::span<const std::uint32_t> indices) {
  const std::size_t n = particles.size();
  ParticleSet out;
  out.positions.reserve(indices.size());
  for (std::uint32_t i : indices) {
    if (i >= n) throw InvalidInput("particle index " + std::to_string(i) + " is beyond the " + std::to_string(n) + " particles");
    out.positions.push_back(particles.positions[i]);
  }
  for (const AttributeView& a : particles.attributes) {
    if (a.size() != n)
      throw InvalidInput("particle attribute \"" + a.name + "\" has " + std::to_string(a.size()) + " values for " +
                         std::to_string(n) + " particles");
    Attribute g{a.name, a.type, a.components, {}, {}};
    const auto c = static_cast<std::size_t>(a.components);
    if (a.type == ScalarType::Float32) g.floats = gather_values(a.floats, c, indices);
    else g.ints = gather_values(a.ints, c, indices);
    out.attributes.push_back(std::move(g));
  }
  return out;
}

}  // namespace surfrec::recon
