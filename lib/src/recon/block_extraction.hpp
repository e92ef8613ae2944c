#pragma once
// Surface extraction over a SparseGrid, block by block, in parallel. A cell polygonizer says,
// for one cell's 8 corner values, which lattice edges form triangles; this file creates one
// vertex per crossing edge (shared by every cell around it) and stitches block borders.
// Private to the library.
//
// Polygonizer concept:
//   static constexpr int kDirections;                      // lattice edge directions used
//   static constexpr std::array<std::array<int,3>, kDirections> kOffsets;  // non-negative steps
//   std::uint16_t cell_index(const float (&v)[8]) const;   // the cell's configuration
//   template <class Out> void triangles(std::uint16_t index, Out&& emit) const;
//     calls emit(a, b, c) per triangle, each an EdgeRef{corner 0–7, direction}, counter-clockwise
//     seen from outside (Φ < 0).
// Between the two passes a block keeps only its vertices (with their sorted local edge ids) and
// the configuration of each cell the surface crosses, not its samples.

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "../core/parallel.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::recon::detail {

struct EdgeRef {
  std::uint8_t corner;  // cube corner of the edge's origin, bits x | y << 1 | z << 2; kCentre | L: centre of loop L
  std::uint8_t direction;
  static constexpr std::uint8_t kCentre = 0x80;
};

/// Extraction statistics for the result's metrics.
struct ExtractionStats {
  std::size_t cell_blocks = 0, surface_blocks = 0;
};

template <class Polygonizer>
TriangleMesh extract_blocks(const levelset::SparseGrid& grid, const Polygonizer& polygonizer, Context& ctx,
                            ExtractionStats* stats = nullptr) {
  using levelset::BlockCoord;
  using levelset::SparseGrid;
  constexpr int D = Polygonizer::kDirections;
  constexpr std::uint32_t kExtraBit = 0x80000000u;      // block-local loop-centre vertex
  constexpr std::uint32_t kCentreId = UINT32_MAX - 1;   // kCentreId − L: centre of loop L (placeholder)
  const int B = grid.block_size();
  const int G = B + 3;  // gathered samples per axis: local −1 … B+1
  const double c = grid.cube_size();
  const float background = grid.background();

  // Cells with a sign change have a corner in a stored block; their origin block is that block or
  // one of its 7 lower neighbours.
  std::vector<std::uint64_t> keys;
  keys.reserve(grid.blocks().size() * 8);
  for (const auto& b : grid.blocks())
    for (int d = 0; d < 8; ++d)
      keys.push_back(SparseGrid::key({b.coord[0] - (d & 1), b.coord[1] - ((d >> 1) & 1), b.coord[2] - ((d >> 2) & 1)}));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  const auto n_blocks = static_cast<std::int64_t>(keys.size());
  std::unordered_map<std::uint64_t, std::uint32_t> block_index;
  block_index.reserve(keys.size() * 2);
  for (std::uint32_t i = 0; i < keys.size(); ++i) block_index.emplace(keys[i], i);

  // Sign state of each stored block: 0 all outside, 1 all inside, 2 mixed. Cell blocks whose eight
  // covering blocks share one uniform state hold no surface and are skipped without gathering.
  const auto& stored = grid.blocks();
  std::vector<std::uint8_t> state(stored.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < static_cast<std::int64_t>(stored.size()); ++b) {
    bool in = false, out = false;
    for (float value : stored[static_cast<std::size_t>(b)].values) (value > 0 ? in : out) = true;
    state[static_cast<std::size_t>(b)] = in && out ? 2 : (in ? 1 : 0);
  }
  auto covering_state = [&](const BlockCoord& coord) {
    int seen = -1;
    for (int d = 0; d < 8; ++d) {
      const auto* nb = grid.find_block({coord[0] + (d & 1), coord[1] + ((d >> 1) & 1), coord[2] + ((d >> 2) & 1)});
      const int st = nb ? state[static_cast<std::size_t>(nb - stored.data())]
                        : (grid.is_interior({coord[0] + (d & 1), coord[1] + ((d >> 1) & 1), coord[2] + ((d >> 2) & 1)}) ? 1 : 0);
      if (st == 2 || (seen >= 0 && st != seen)) return 2;
      seen = st;
    }
    return seen;
  };

  struct Work {
    std::vector<std::uint32_t> edge_ids;  // local edge id (local point · D + direction) per vertex, ascending
    std::vector<std::pair<std::uint32_t, std::uint16_t>> cells;  // crossed cells: local cell id, configuration
    std::vector<Vec3f> positions, normals;
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::vector<Vec3f> extra_positions, extra_normals;  // loop centres (rare)
    std::uint32_t first_vertex = 0, first_extra = 0;
  };
  std::vector<Work> work(keys.size());

  auto gather = [&](const BlockCoord& coord, std::vector<float>& s) {
    s.assign(static_cast<std::size_t>(G) * G * G, background);
    // Neighbours of the block, looked up once.
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto* nb = grid.find_block({coord[0] + dx, coord[1] + dy, coord[2] + dz});
          if (!nb) continue;
          // Local range of this neighbour inside −1 … B+1.
          const int lo[3] = {dx < 0 ? B - 1 : 0, dy < 0 ? B - 1 : 0, dz < 0 ? B - 1 : 0};
          const int hi[3] = {dx > 0 ? 1 : B - 1, dy > 0 ? 1 : B - 1, dz > 0 ? 1 : B - 1};
          for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
              for (int x = lo[0]; x <= hi[0]; ++x) {
                const int gx = x + dx * B + 1, gy = y + dy * B + 1, gz = z + dz * B + 1;
                s[static_cast<std::size_t>((gz * G + gy) * G + gx)] =
                    nb->values[static_cast<std::size_t>((z * B + y) * B + x)];
              }
        }
  };
  auto sample = [&](const std::vector<float>& s, int x, int y, int z) {
    return s[static_cast<std::size_t>(((z + 1) * G + (y + 1)) * G + (x + 1))];
  };

  // Per-thread scratch of pass 1: the gathered samples and their sign rows.
  struct Scratch {
    std::vector<float> samples;
    std::vector<std::uint64_t> low, high;
  };

  // Pass 1: vertices on the crossing edges each block owns (edges starting in the block).
  ctx.begin_stage("extraction", static_cast<std::uint64_t>(n_blocks));
  ctx.begin_stage("extraction", static_cast<std::uint64_t>(2 * n_blocks));
  std::atomic<std::size_t> surface_blocks{0};
  surfrec::detail::parallel_for(
      n_blocks, ctx, [] { return Scratch(); },  // reused while blocks hold no surface
      [&](Scratch& scratch_rows, std::int64_t b) {
      std::vector<float>& scratch = scratch_rows.samples;
      auto& rows = scratch_rows;
      Work& w = work[static_cast<std::size_t>(b)];
      const BlockCoord coord = SparseGrid::coord_from_key(keys[static_cast<std::size_t>(b)]);
      if (covering_state(coord) != 2) return;
      gather(coord, scratch);
      const std::vector<float>& samples = scratch;
      // Signs as bit rows: for each (y, z) in 0 … B, bit x of `low` is "Φ > 0 at x" for x < B and
      // `high` holds x = B. Crossing edges and cells are then found a row at a time, and only
      // those are visited.
      const int R = B + 1;
      rows.low.assign(static_cast<std::size_t>(R) * R, 0);
      rows.high.assign(static_cast<std::size_t>(R) * R, 0);
      std::uint64_t any_in = 0, all_in = ~std::uint64_t{0};
      const std::uint64_t full = B == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << B) - 1;
      for (int z = 0; z <= B; ++z)
        for (int y = 0; y <= B; ++y) {
          std::uint64_t bits = 0;
          for (int x = 0; x < B; ++x)  // a branch, not a shifted comparison (GCC 12 UBSan miscompiles that)
            if (sample(samples, x, y, z) > 0) bits |= std::uint64_t{1} << x;
          const std::uint64_t last = sample(samples, B, y, z) > 0 ? 1 : 0;
          rows.low[static_cast<std::size_t>(z * R + y)] = bits;
          rows.high[static_cast<std::size_t>(z * R + y)] = last;
          any_in |= bits | last;
          all_in &= (bits == full && last) ? ~std::uint64_t{0} : 0;
        }
      if (!any_in || all_in) return;
      // Row (y, z) seen from x + 1: bit x is the sign at x + 1.
      auto low_at = [&](int y, int z) { return rows.low[static_cast<std::size_t>(z * R + y)]; };
      auto next_at = [&](int y, int z) {
        const auto row = static_cast<std::size_t>(z * R + y);
        return (rows.low[row] >> 1) | (rows.high[row] << (B - 1));
      };
      surface_blocks.fetch_add(1, std::memory_order_relaxed);
      w.positions.reserve(static_cast<std::size_t>(4 * B * B));
      w.normals.reserve(static_cast<std::size_t>(4 * B * B));
      w.edge_ids.reserve(static_cast<std::size_t>(4 * B * B));
      auto gradient = [&](int x, int y, int z) {
        const auto inv = static_cast<float>(0.5 / c);
        return Vec3f{(sample(samples, x + 1, y, z) - sample(samples, x - 1, y, z)) * inv,
                     (sample(samples, x, y + 1, z) - sample(samples, x, y - 1, z)) * inv,
                     (sample(samples, x, y, z + 1) - sample(samples, x, y, z - 1)) * inv};
      };
      std::uint64_t crossing[D];
      for (int z = 0; z < B; ++z)
        for (int y = 0; y < B; ++y) {
          const std::uint64_t here = low_at(y, z);
          std::uint64_t any = 0;
          for (int d = 0; d < D; ++d) {
            const auto& o = Polygonizer::kOffsets[static_cast<std::size_t>(d)];
            crossing[d] = here ^ (o[0] ? next_at(y + o[1], z + o[2]) : low_at(y + o[1], z + o[2]));
            any |= crossing[d];
          }
          // Ascending x, then direction: the order of the edge ids the second pass searches.
          for (std::uint64_t bits = any; bits; bits &= bits - 1) {
            const int x = std::countr_zero(bits);
            const float a = sample(samples, x, y, z);
            for (int d = 0; d < D; ++d) {
              if (!((crossing[d] >> x) & 1)) continue;
              const auto& o = Polygonizer::kOffsets[static_cast<std::size_t>(d)];
              const float v = sample(samples, x + o[0], y + o[1], z + o[2]);
              // α = Φa/(Φa − Φb); kept off the end points so vertices never coincide.
              const double alpha = std::clamp(static_cast<double>(a) / (static_cast<double>(a) - v), 1e-5, 1.0 - 1e-5);
              const double gx = static_cast<double>(coord[0]) * B + x, gy = static_cast<double>(coord[1]) * B + y,
                           gz = static_cast<double>(coord[2]) * B + z;
              w.edge_ids.push_back(static_cast<std::uint32_t>(((z * B + y) * B + x) * D + d));
              w.positions.push_back({static_cast<float>((gx + alpha * o[0]) * c), static_cast<float>((gy + alpha * o[1]) * c),
                                     static_cast<float>((gz + alpha * o[2]) * c)});
              const Vec3f ga = gradient(x, y, z), gb = gradient(x + o[0], y + o[1], z + o[2]);
              const auto t = static_cast<float>(alpha);
              w.normals.push_back(normalized((ga * (1 - t) + gb * t) * -1.0f));
            }
          }
        }
      float v[8];
      for (int z = 0; z < B; ++z)
        for (int y = 0; y < B; ++y) {
          // Corner k of cell x is at (x + (k & 1), y + (k >> 1 & 1), z + (k >> 2 & 1)).
          std::uint64_t inside = ~std::uint64_t{0}, outside = ~std::uint64_t{0};
          for (int k = 0; k < 8; k += 2) {
            const int cy = y + ((k >> 1) & 1), cz = z + ((k >> 2) & 1);
            const std::uint64_t l = low_at(cy, cz), n = next_at(cy, cz);
            inside &= l & n;
            outside &= ~l & ~n;
          }
          for (std::uint64_t bits = ~(inside | outside) & full; bits; bits &= bits - 1) {
            const int x = std::countr_zero(bits);
            for (int k = 0; k < 8; ++k) v[k] = sample(samples, x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
            w.cells.push_back({static_cast<std::uint32_t>((z * B + y) * B + x), polygonizer.cell_index(v)});
          }
        }
      }, 8);

  std::uint32_t total_vertices = 0;
  for (auto& w : work) {
    w.first_vertex = total_vertices;
    total_vertices += static_cast<std::uint32_t>(w.positions.size());
  }

  // Pass 2: triangles; edges starting in an upper neighbour block are looked up there.
  // Each thread keeps a dense local-edge → vertex table for the block at hand (its own edges are
  // most lookups); edges owned by upper neighbours are found by binary search in their lists.
  const std::size_t dense_size = static_cast<std::size_t>(B) * B * B * D;
  surfrec::detail::parallel_for(
      n_blocks, ctx, [&] { return std::vector<std::int32_t>(dense_size, -1); },
      [&](std::vector<std::int32_t>& own, std::int64_t b) {
      Work& w = work[static_cast<std::size_t>(b)];
      if (w.cells.empty()) return;
      for (std::size_t l = 0; l < w.edge_ids.size(); ++l) own[w.edge_ids[l]] = static_cast<std::int32_t>(l);
      const BlockCoord coord = SparseGrid::coord_from_key(keys[static_cast<std::size_t>(b)]);
      const Work* upper[8];
      for (int d = 0; d < 8; ++d) {
        auto it = block_index.find(
            SparseGrid::key({coord[0] + (d & 1), coord[1] + ((d >> 1) & 1), coord[2] + ((d >> 2) & 1)}));
        upper[d] = it == block_index.end() ? nullptr : &work[it->second];
      }
      // Global vertex id of a crossing edge, and where its position and normal are (read only for
      // the rare cells with a loop centre).
      struct CellVertex {
        std::uint32_t id;
        const Work* owner;
        std::uint32_t local;
        Vec3f position() const { return owner->positions[local]; }
        Vec3f normal() const { return owner->normals[local]; }
      };
      auto vertex_of = [&](int x, int y, int z, EdgeRef e) -> CellVertex {
        if (e.corner & EdgeRef::kCentre) return {kCentreId - (e.corner & 0x0f), nullptr, 0};
        int ox = x + (e.corner & 1), oy = y + ((e.corner >> 1) & 1), oz = z + ((e.corner >> 2) & 1);
        const int which = (ox >= B ? 1 : 0) | (oy >= B ? 2 : 0) | (oz >= B ? 4 : 0);
        ox -= (which & 1) ? B : 0;
        oy -= (which & 2) ? B : 0;
        oz -= (which & 4) ? B : 0;
        const Work* owner = upper[which];
        if (!owner) return {UINT32_MAX, nullptr, 0};
        const auto id = static_cast<std::uint32_t>(((oz * B + oy) * B + ox) * D + e.direction);
        if (which == 0) {
          const std::int32_t l = own[id];
          if (l < 0) return {UINT32_MAX, nullptr, 0};
          return {w.first_vertex + static_cast<std::uint32_t>(l), &w, static_cast<std::uint32_t>(l)};
        }
        const auto it = std::lower_bound(owner->edge_ids.begin(), owner->edge_ids.end(), id);
        if (it == owner->edge_ids.end() || *it != id) return {UINT32_MAX, nullptr, 0};
        const auto l = static_cast<std::uint32_t>(it - owner->edge_ids.begin());
        return {owner->first_vertex + l, owner, l};
      };
      std::vector<std::array<CellVertex, 3>> cell;
      cell.reserve(16);
      w.triangles.reserve(2 * w.positions.size() + 16);
      for (const auto& [local_cell, index] : w.cells) {
            const int x = static_cast<int>(local_cell % B), y = static_cast<int>((local_cell / B) % B),
                      z = static_cast<int>(local_cell / (B * B));
            // Fast path: ids only. A cell with a loop centre (rare) is redone below with positions.
            const std::size_t before = w.triangles.size();
            bool has_centre = false;
            polygonizer.triangles(index, [&](EdgeRef e0, EdgeRef e1, EdgeRef e2) {
              has_centre = has_centre || ((e0.corner | e1.corner | e2.corner) & EdgeRef::kCentre);
              w.triangles.push_back({vertex_of(x, y, z, e0).id, vertex_of(x, y, z, e1).id, vertex_of(x, y, z, e2).id});
            });
            if (!has_centre) continue;
            w.triangles.resize(before);
            cell.clear();
            polygonizer.triangles(index, [&](EdgeRef e0, EdgeRef e1, EdgeRef e2) {
              cell.push_back({vertex_of(x, y, z, e0), vertex_of(x, y, z, e1), vertex_of(x, y, z, e2)});
            });
            // Each loop centre becomes a new vertex at the mean of the loop's vertices.
            for (std::uint32_t loop = 0; loop < 4; ++loop) {
              Vec3f sum_p{}, sum_n{};
              int count = 0;
              for (const auto& t : cell)
                if (t[0].id == kCentreId - loop)
                  for (int k = 1; k < 3; ++k)
                    if (t[k].owner) sum_p += t[k].position(), sum_n += t[k].normal(), ++count;
              if (count == 0) continue;
              const auto id = kExtraBit | static_cast<std::uint32_t>(w.extra_positions.size());
              w.extra_positions.push_back(sum_p * (1.0f / static_cast<float>(count)));
              w.extra_normals.push_back(normalized(sum_n));
              for (auto& t : cell)
                if (t[0].id == kCentreId - loop) t[0].id = id;
            }
            for (const auto& t : cell) w.triangles.push_back({t[0].id, t[1].id, t[2].id});
      }
      for (std::uint32_t id : w.edge_ids) own[id] = -1;
      w.cells = {};  // edge ids stay: blocks below still look vertices up here
      }, 8);

  for (auto& w : work) {
    w.first_extra = total_vertices;
    total_vertices += static_cast<std::uint32_t>(w.extra_positions.size());
  }
  TriangleMesh mesh;
  mesh.vertices.reserve(total_vertices);
  mesh.normals.reserve(total_vertices);
  std::size_t total_triangles = 0;
  for (const auto& w : work) total_triangles += w.triangles.size();
  mesh.triangles.reserve(total_triangles);
  for (auto& w : work) {
    mesh.vertices.insert(mesh.vertices.end(), w.positions.begin(), w.positions.end());
    mesh.normals.insert(mesh.normals.end(), w.normals.begin(), w.normals.end());
    for (auto t : w.triangles) {
      for (auto& id : t)
        if (id != UINT32_MAX && (id & kExtraBit)) id = w.first_extra + (id & ~kExtraBit);
      if (t[0] != UINT32_MAX && t[1] != UINT32_MAX && t[2] != UINT32_MAX) mesh.triangles.push_back(t);
    }
  }
  for (auto& w : work) {
    mesh.vertices.insert(mesh.vertices.end(), w.extra_positions.begin(), w.extra_positions.end());
    mesh.normals.insert(mesh.normals.end(), w.extra_normals.begin(), w.extra_normals.end());
    w = Work{};
  }
  if (stats) {
    stats->cell_blocks = keys.size();
    stats->surface_blocks = surface_blocks.load();
  }
  return mesh;
}

}  // namespace surfrec::recon::detail
