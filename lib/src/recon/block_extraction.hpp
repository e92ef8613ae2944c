#pragma once
// Streamed surface extraction over a levelset::Field, in slabs of blocks along z. A cell
// polygonizer says, for one cell's 8 corner values, which lattice edges form triangles; this file
// decides which blocks need samples, asks the field for them a slab at a time, creates one vertex
// per crossing edge (shared by every cell around it, found by its global lattice edge id) and
// releases each slab's samples as soon as the cells that read them are done.
// Private to the library.
//
// Polygonizer concept:
//   static constexpr int kDirections;                      // lattice edge directions used
//   static constexpr std::array<std::array<int,3>, kDirections> kOffsets;  // non-negative steps
//   std::uint16_t cell_index(const float (&v)[8]) const;   // the cell's configuration
//   template <class Out> void triangles(std::uint16_t index, Out&& emit) const;
//     calls emit(a, b, c) per triangle, each an EdgeRef{corner 0–7, direction}, counter-clockwise
//     seen from outside (Φ < 0).
//
// The passes, for slab z (the cell blocks whose block coordinate z is z):
//   plan_blocks:      which cell blocks may hold surface (their 8 covering blocks are not all proven
//                     of one sign), and which field blocks their cells and gradients read (the 27
//                     around each); done once.
//   evaluate_slab:    the needed field blocks of slab z + 1 (slab z is already there, and the top
//                     layer of slab z − 1).
//   find_vertices:    vertices on the crossing edges each cell block owns, and its crossed cells.
//   keep_top_layers:  slab z's top layer copied apart (all that slab z + 1's cells read of it); its
//                     samples' pages are then free for slab z + 2.
//   number_vertices:  global ids for slab z's vertices, appended to the mesh.
//   make_triangles:   triangles of slab z − 1 (its upper neighbours' vertices are numbered now).
//   release_slab:     vertex tables of slab z − 1.
// So at most two slabs of samples and a layer, and two slabs of vertex tables, exist at once.

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "../core/page_buffer.hpp"
#include "../core/parallel.hpp"
#include "../levelset/block_index.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/levelset/field.hpp"
#include "surfrec/levelset/sparse_grid.hpp"
#include "surfrec/recon/surface_extractor.hpp"

namespace surfrec::recon::detail {

struct EdgeRef {
  std::uint8_t corner;  // cube corner of the edge's origin, bits x | y << 1 | z << 2; kCentre | L: centre of loop L
  std::uint8_t direction;
  static constexpr std::uint8_t kCentre = 0x80;
};

/// Frees a vector's memory (`v = {}` would keep its capacity).
template <class T>
void free_vector(std::vector<T>& v) {
  std::vector<T>().swap(v);
}

template <class Polygonizer>
class StreamedExtraction {
  using BlockCoord = levelset::BlockCoord;
  using Sign = levelset::Field::Sign;
  using SparseGrid = levelset::SparseGrid;
  static constexpr int D = Polygonizer::kDirections;
  static constexpr std::uint32_t kExtraBit = 0x80000000u;     // block-local loop-centre vertex
  static constexpr std::uint32_t kCentreId = UINT32_MAX - 1;  // kCentreId − L: centre of loop L (placeholder)
  static constexpr std::uint32_t kNone = UINT32_MAX;

 public:
  StreamedExtraction(const levelset::Field& field, const Polygonizer& polygonizer, Context& ctx, MemoryBudget* budget)
      : field_(field),
        polygonizer_(polygonizer),
        ctx_(ctx),
        budget_(budget),
        B_(field.block_size()),
        G_(B_ + 3),
        c_(field.cube_size()),
        background_(field.background()) {}

  TriangleMesh run(ExtractionStats* stats) {
    plan_blocks();
    reserve_mesh();
    ctx_.begin_stage("extraction", needed_count_ + 2 * cells_.size());
    if (!cells_.empty()) {
      const std::int32_t z_first = cells_.front()[2], z_last = cells_.back()[2];
      evaluate_slab(z_first - 1);
      keep_top_layers(z_first - 1);
      evaluate_slab(z_first);
      for (std::int32_t z = z_first; z <= z_last + 1; ++z) {
        if (z <= z_last) {
          evaluate_slab(z + 1);
          field_.release_below(z + 2);  // the next slab evaluated is z + 2 or above
          timed(polygonize_seconds_, [&] { find_vertices(z); });
          keep_top_layers(z);
          number_vertices(z);
        }
        timed(polygonize_seconds_, [&] { make_triangles(z - 1); });
        release_slab(z - 1);
      }
    }
    if (stats) {
      stats->cell_blocks = cells_.size();
      stats->evaluated_blocks = needed_count_;
      stats->evaluation_seconds = evaluate_seconds_;
      stats->polygonization_seconds = polygonize_seconds_;
      stats->peak_window_bytes = peak_window_bytes_;
    }
    return std::move(mesh_);
  }

 private:
  using BlockIndex = levelset::detail::BlockIndex;
  struct Work {
    BlockCoord coord{};
    std::vector<std::uint32_t> edge_ids;  // local edge id (local point · D + direction) per vertex, ascending
    std::vector<std::pair<std::uint32_t, std::uint16_t>> cells;  // crossed cells: local cell id, configuration
    std::vector<Vec3f> positions, normals;                       // until numbered
    std::vector<std::array<std::uint32_t, 3>> triangles;
    std::vector<Vec3f> extra_positions, extra_normals;  // loop centres (rare)
    std::uint32_t first_vertex = 0;
  };
  // Per-thread scratch of find_vertices: the gathered samples and their sign rows.
  struct Scratch {
    std::vector<float> samples;
    std::vector<std::uint64_t> low, high;
    std::vector<std::uint64_t> crossing;  // per row (y, z): the crossing edges of each direction
  };

  template <class F>
  static void timed(double& total, F&& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  static std::uint64_t slab_key(const BlockCoord& c) {  // z first, then y, then x
    return SparseGrid::key({c[2], c[1], c[0]});
  }

  Sign sign_of(const BlockCoord& coord) const {
    const std::uint32_t i = field_index_.find(coord);
    return i == BlockIndex::npos ? Sign::outside : field_.sign(i);
  }

  // --- plan_blocks ---------------------------------------------------------------------------
  void plan_blocks() {
    const auto& coords = field_.blocks();
    field_index_ = BlockIndex(coords);
    for (const BlockCoord& coord : origin_blocks(coords))
      if (may_hold_surface(coord)) cells_.push_back(coord);
    cell_index_ = BlockIndex(cells_);
    std::vector<char> needed(coords.size(), 0);
    for (const BlockCoord& coord : cells_)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::uint32_t i = field_index_.find({coord[0] + dx, coord[1] + dy, coord[2] + dz});
            if (i != BlockIndex::npos) needed[i] = 1;
          }
    for (std::uint32_t i = 0; i < coords.size(); ++i)
      if (needed[i]) slabs_[coords[i][2]].push_back(i);
    for (auto& [z, list] : slabs_) needed_count_ += list.size();
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      auto& range = cell_slabs_[cells_[i][2]];
      if (range.second == 0) range.first = i;
      range.second = i + 1;
    }
    values_.assign(coords.size(), nullptr);
    top_.assign(coords.size(), nullptr);
    std::array<std::size_t, 2> largest{};
    std::size_t widest = 0;
    for (const auto& [z, list] : slabs_) {
      largest[parity(z)] = std::max(largest[parity(z)], list.size());
      widest = std::max(widest, list.size());
    }
    for (std::size_t r = 0; r < 2; ++r) arenas_[r].pages = surfrec::detail::PageBuffer<float>(largest[r] * block_floats());
    layers_.resize(widest * static_cast<std::size_t>(B_) * B_);
  }

  // Which of the two per-slab buffers (samples, work) slab z uses; z may be negative.
  static std::size_t parity(std::int32_t z) { return static_cast<std::uint32_t>(z) & 1u; }

  std::size_t block_floats() const { return static_cast<std::size_t>(B_) * B_ * B_ + levelset::Field::kPadding; }

  // Cells with a sign change have a corner in a field block; their origin block is that block or
  // one of its 7 lower neighbours. These origin blocks, unique, in slab order (z, then y, then x):
  // marked in a dense box where the field's index is dense, else sorted by key.
  std::vector<BlockCoord> origin_blocks(const std::vector<BlockCoord>& coords) const {
    std::vector<BlockCoord> out;
    if (field_index_.dense()) {
      const auto& lo = field_index_.box_lo();
      const auto& dims = field_index_.box_dims();
      const std::int64_t nx = dims[0] + 1, ny = dims[1] + 1, nz = dims[2] + 1;  // one more below
      std::vector<char> marked(static_cast<std::size_t>(nx * ny * nz), 0);
      for (const auto& b : coords)
        for (int d = 0; d < 8; ++d) {
          const std::int64_t x = b[0] - lo[0] + 1 - (d & 1), y = b[1] - lo[1] + 1 - ((d >> 1) & 1),
                             z = b[2] - lo[2] + 1 - ((d >> 2) & 1);
          marked[static_cast<std::size_t>((z * ny + y) * nx + x)] = 1;
        }
      for (std::int64_t z = 0; z < nz; ++z)
        for (std::int64_t y = 0; y < ny; ++y)
          for (std::int64_t x = 0; x < nx; ++x)
            if (marked[static_cast<std::size_t>((z * ny + y) * nx + x)])
              out.push_back({static_cast<std::int32_t>(x + lo[0] - 1), static_cast<std::int32_t>(y + lo[1] - 1),
                             static_cast<std::int32_t>(z + lo[2] - 1)});
      return out;
    }
    std::vector<std::uint64_t> keys;
    keys.reserve(coords.size() * 8);
    for (const auto& b : coords)
      for (int d = 0; d < 8; ++d)
        keys.push_back(slab_key({b[0] - (d & 1), b[1] - ((d >> 1) & 1), b[2] - ((d >> 2) & 1)}));
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    out.reserve(keys.size());
    for (std::uint64_t k : keys) {
      const BlockCoord s = SparseGrid::coord_from_key(k);
      out.push_back({s[2], s[1], s[0]});
    }
    return out;
  }

  // The covering blocks of the cells of `coord` (it and its 7 upper neighbours) are not all proven
  // of one sign.
  bool may_hold_surface(const BlockCoord& coord) const {
    const Sign first = sign_of(coord);
    if (first == Sign::unknown) return true;
    for (int d = 1; d < 8; ++d)
      if (sign_of({coord[0] + (d & 1), coord[1] + ((d >> 1) & 1), coord[2] + ((d >> 2) & 1)}) != first) return true;
    return false;
  }

  // Bit (dz + 1)·9 + (dy + 1)·3 + dx + 1 for each neighbour of `coord` not proven `sign`.
  std::uint32_t neighbours_not(Sign sign, const BlockCoord& coord) const {
    std::uint32_t bits = 0;
    for (int d = 0; d < 27; ++d)
      if (d != 13 && sign_of({coord[0] + d % 3 - 1, coord[1] + (d / 3) % 3 - 1, coord[2] + d / 9 - 1}) != sign)
        bits |= std::uint32_t{1} << d;
    return bits;
  }

  // --- evaluate_slab -------------------------------------------------------------------------
  void evaluate_slab(std::int32_t z) {
    auto it = slabs_.find(z);
    if (it == slabs_.end()) return;
    const std::vector<std::uint32_t>& list = it->second;
    const std::size_t floats = block_floats();
    reserve_window(list.size() * floats * sizeof(float));
    SampleArena& arena = arena_of(z);  // slab z − 2's, whose top layers are kept apart
    arena.touched = std::max(arena.touched, list.size() * floats);
    for (std::size_t k = 0; k < list.size(); ++k) values_[list[k]] = arena.pages.data() + k * floats;
    timed(evaluate_seconds_, [&] {
      surfrec::detail::parallel_for_contiguous(
          static_cast<std::int64_t>(list.size()), ctx_, [] { return 0; },
          [&](int&, std::int64_t k) {
            const std::uint32_t i = list[static_cast<std::size_t>(k)];
            const Sign sign = field_.sign(i);
            if (sign != Sign::unknown)
              field_.evaluate_near(i, neighbours_not(sign, field_.blocks()[i]), values_[i]);
            else
              field_.evaluate(i, values_[i]);
          },
          1);
    });
  }

  void reserve_window(std::uint64_t more) {
    window_bytes_ += more;
    peak_window_bytes_ = std::max(peak_window_bytes_, window_bytes_);
    if (budget_ && window_bytes_ > window_held_.bytes()) {
      window_held_.release();
      window_held_ =
          budget_->reserve(window_bytes_ + window_bytes_ / 2, "the level-set samples of two slabs of blocks",
                           "use a larger cube_size or raise memory_budget_mb");
    }
  }

  // Samples −1 … B+1 around a cell block, from the 27 field blocks around it.
  void gather(const BlockCoord& coord, std::vector<float>& s) const {
    s.assign(static_cast<std::size_t>(G_) * G_ * G_, background_);
    const int B = B_, G = G_;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::uint32_t i = field_index_.find({coord[0] + dx, coord[1] + dy, coord[2] + dz});
          if (i == BlockIndex::npos) continue;
          // The slab below is read at its top layer only, which is all that is kept of it.
          const float* values = dz < 0 ? top_[i] : values_[i];
          if (!values) throw std::logic_error("surface extraction: a needed level-set block was not evaluated");
          const int lo[3] = {dx < 0 ? B - 1 : 0, dy < 0 ? B - 1 : 0, dz < 0 ? B - 1 : 0};
          const int hi[3] = {dx > 0 ? 1 : B - 1, dy > 0 ? 1 : B - 1, dz > 0 ? 1 : B - 1};
          const int z_of_values = dz < 0 ? B - 1 : 0;  // the layer values[0] belongs to
          for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
              for (int x = lo[0]; x <= hi[0]; ++x) {
                const int gx = x + dx * B + 1, gy = y + dy * B + 1, gz = z + dz * B + 1;
                s[static_cast<std::size_t>((gz * G + gy) * G + gx)] =
                    values[static_cast<std::size_t>(((z - z_of_values) * B + y) * B + x)];
              }
        }
  }

  // --- find_vertices -------------------------------------------------------------------------
  void find_vertices(std::int32_t z) {
    auto it = cell_slabs_.find(z);
    if (it == cell_slabs_.end()) return;
    const std::size_t first = it->second.first, last = it->second.second;
    SlabWork& slab = work_[parity(z)];  // slab z − 2's, released
    slab.z = z;
    slab.first = first;
    slab.works.resize(last - first);
    for (std::size_t i = first; i < last; ++i) slab.works[i - first].coord = cells_[i];
    // Neighbouring cell blocks read each other's samples and vertex tables: contiguous shares.
    surfrec::detail::parallel_for_contiguous(
        static_cast<std::int64_t>(last - first), ctx_, [] { return Scratch(); },
        [&](Scratch& scratch, std::int64_t k) { find_block_vertices(slab.works[static_cast<std::size_t>(k)], scratch); },
        1);
  }

  void find_block_vertices(Work& w, Scratch& rows) const {
    const int B = B_, G = G_;
    const double c = c_;
    gather(w.coord, rows.samples);
    const std::vector<float>& samples = rows.samples;
    auto sample = [&](int x, int y, int z) {
      return samples[static_cast<std::size_t>(((z + 1) * G + (y + 1)) * G + (x + 1))];
    };
    // Signs as bit rows: for each (y, z) in 0 … B, bit x of `low` is "Φ > 0 at x" for x < B and
    // `high` holds x = B. Crossing edges and cells are then found a row at a time.
    const int R = B + 1;
    rows.low.assign(static_cast<std::size_t>(R) * R, 0);
    rows.high.assign(static_cast<std::size_t>(R) * R, 0);
    std::uint64_t any_in = 0, all_in = ~std::uint64_t{0};
    const std::uint64_t full = B == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << B) - 1;
    for (int z = 0; z <= B; ++z)
      for (int y = 0; y <= B; ++y) {
        std::uint64_t bits = 0;
        for (int x = 0; x < B; ++x)  // a branch, not a shifted comparison (GCC 12 UBSan miscompiles that)
          if (sample(x, y, z) > 0) bits |= std::uint64_t{1} << x;
        const std::uint64_t last = sample(B, y, z) > 0 ? 1 : 0;
        rows.low[static_cast<std::size_t>(z * R + y)] = bits;
        rows.high[static_cast<std::size_t>(z * R + y)] = last;
        any_in |= bits | last;
        all_in &= (bits == full && last) ? ~std::uint64_t{0} : 0;
      }
    if (!any_in || all_in) return;
    auto low_at = [&](int y, int z) { return rows.low[static_cast<std::size_t>(z * R + y)]; };
    auto next_at = [&](int y, int z) {  // row (y, z) seen from x + 1: bit x is the sign at x + 1
      const auto row = static_cast<std::size_t>(z * R + y);
      return (rows.low[row] >> 1) | (rows.high[row] << (B - 1));
    };
    // The crossing edges of every row, counted first, so that the block's vertex arrays are
    // allocated once at their size (these arrays of a whole slab are alive at once: a guess large
    // enough for most blocks was 13 times what a typical one needs).
    rows.crossing.resize(static_cast<std::size_t>(B) * B * D);
    std::size_t count = 0;
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y) {
        const std::uint64_t here = low_at(y, z);
        std::uint64_t* crossing = rows.crossing.data() + static_cast<std::size_t>(z * B + y) * D;
        for (int d = 0; d < D; ++d) {
          const auto& o = Polygonizer::kOffsets[static_cast<std::size_t>(d)];
          crossing[d] = here ^ (o[0] ? next_at(y + o[1], z + o[2]) : low_at(y + o[1], z + o[2]));
          count += static_cast<std::size_t>(std::popcount(crossing[d]));
        }
      }
    w.positions.reserve(count);
    w.normals.reserve(count);
    w.edge_ids.reserve(count);
    w.cells.reserve(count);  // about one crossed cell per crossing edge
    auto gradient = [&](int x, int y, int z) {
      const auto inv = static_cast<float>(0.5 / c);
      return Vec3f{(sample(x + 1, y, z) - sample(x - 1, y, z)) * inv, (sample(x, y + 1, z) - sample(x, y - 1, z)) * inv,
                   (sample(x, y, z + 1) - sample(x, y, z - 1)) * inv};
    };
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y) {
        const std::uint64_t* crossing = rows.crossing.data() + static_cast<std::size_t>(z * B + y) * D;
        std::uint64_t any = 0;
        for (int d = 0; d < D; ++d) any |= crossing[d];
        // Ascending x, then direction: the order of the edge ids make_triangles searches.
        for (std::uint64_t bits = any; bits; bits &= bits - 1) {
          const int x = std::countr_zero(bits);
          const float a = sample(x, y, z);
          for (int d = 0; d < D; ++d) {
            if (!((crossing[d] >> x) & 1)) continue;
            const auto& o = Polygonizer::kOffsets[static_cast<std::size_t>(d)];
            const float v = sample(x + o[0], y + o[1], z + o[2]);
            // α = Φa/(Φa − Φb); kept off the end points so vertices never coincide.
            const double alpha = std::clamp(static_cast<double>(a) / (static_cast<double>(a) - v), 1e-5, 1.0 - 1e-5);
            const double gx = static_cast<double>(w.coord[0]) * B + x, gy = static_cast<double>(w.coord[1]) * B + y,
                         gz = static_cast<double>(w.coord[2]) * B + z;
            w.edge_ids.push_back(static_cast<std::uint32_t>(((z * B + y) * B + x) * D + d));
            w.positions.push_back({static_cast<float>((gx + alpha * o[0]) * c),
                                   static_cast<float>((gy + alpha * o[1]) * c),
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
          for (int k = 0; k < 8; ++k) v[k] = sample(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
          w.cells.push_back({static_cast<std::uint32_t>((z * B + y) * B + x), polygonizer_.cell_index(v)});
        }
      }
  }

  // --- number_vertices -----------------------------------------------------------------------
  void number_vertices(std::int32_t z) {
    auto it = cell_slabs_.find(z);
    if (it == cell_slabs_.end()) return;
    const std::size_t first = it->second.first, last = it->second.second;
    std::size_t added = 0;
    for (std::size_t i = first; i < last; ++i) added += work(i).positions.size();
    grow_mesh(added, 0);
    for (std::size_t i = first; i < last; ++i) {
      Work& w = work(i);
      w.first_vertex = static_cast<std::uint32_t>(mesh_.vertices.size());
      mesh_.vertices.insert(mesh_.vertices.end(), w.positions.begin(), w.positions.end());
      mesh_.normals.insert(mesh_.normals.end(), w.normals.begin(), w.normals.end());
      free_vector(w.positions);
      free_vector(w.normals);
    }
  }

  // The mesh's arrays are reserved once, from the cell blocks that may hold surface: over the
  // shared datasets and generated pools a cell block holds 0.07 to 0.71 B² vertices, 0.3 B²
  // typically (a plane through it ~B²·|n|₁/… of its B³ cells). Capacity is reserved for the most
  // (memory not written is never touched, so it costs address space only), the budget for the
  // typical count, raised as the mesh grows: growing the arrays themselves would hold the old and
  // new ones at once. This also makes a frame whose mesh cannot fit the budget (a tiny cube size)
  // fail here, before any sample is evaluated.
  void reserve_mesh() {
    const double cell_blocks = static_cast<double>(cells_.size()) * B_ * B_;
    const auto typical = static_cast<std::size_t>(0.45 * cell_blocks) + 64;
    const auto most = static_cast<std::size_t>(0.75 * cell_blocks) + 64;
    budget_mesh(typical, 2 * typical, false);
    mesh_.vertices.reserve(most);
    mesh_.normals.reserve(most);
    mesh_.triangles.reserve(2 * most);
    advise_huge_mesh_pages();
  }

  // The mesh's arrays are filled once, front to back: where they are large, 2 MB pages make that
  // first touch several times cheaper than 4 KB page faults (hilbert at c = 0.5: 20 MB of mesh).
  // Smaller arrays are left alone: a huge page is resident whole, up to 2 MB of it unused.
  void advise_huge_mesh_pages() {
    auto advise = [](auto& v) {
      const std::size_t bytes = v.capacity() * sizeof(v[0]);
      if (bytes >= kHugePageArrayBytes) platform::advise_huge_pages(v.data(), bytes);
    };
    advise(mesh_.vertices);
    advise(mesh_.normals);
    advise(mesh_.triangles);
  }
  static constexpr std::size_t kHugePageArrayBytes = std::size_t{4} << 20;

  // Makes room (in the arrays and in the budget) before `vertices` and `triangles` more are appended.
  void grow_mesh(std::size_t vertices, std::size_t triangles) {
    auto grown = [](std::size_t size, std::size_t capacity) {
      return size <= capacity ? capacity : std::max(size, capacity + capacity / 2);
    };
    const std::size_t nv = mesh_.vertices.size() + vertices, nt = mesh_.triangles.size() + triangles;
    const bool moves = nv > mesh_.vertices.capacity() || nt > mesh_.triangles.capacity();
    if (nv > budgeted_vertices_ || nt > budgeted_triangles_ || moves)
      budget_mesh(grown(nv, budgeted_vertices_), grown(nt, budgeted_triangles_), moves);
    if (!moves) return;
    mesh_.vertices.reserve(grown(nv, mesh_.vertices.capacity()));
    mesh_.normals.reserve(grown(nv, mesh_.normals.capacity()));
    mesh_.triangles.reserve(grown(nt, mesh_.triangles.capacity()));
    advise_huge_mesh_pages();
    budget_mesh(budgeted_vertices_, budgeted_triangles_, false);  // the old arrays are gone
  }

  // Reserves the budget for a mesh of `vertices` and `triangles` in place of the earlier
  // reservation; `and_current` adds the arrays as they are (they exist beside the new ones while
  // the arrays move).
  void budget_mesh(std::size_t vertices, std::size_t triangles, bool and_current) {
    budgeted_vertices_ = vertices;
    budgeted_triangles_ = triangles;
    if (!budget_) return;
    mesh_held_.release();
    std::uint64_t bytes = vertices * 2 * sizeof(Vec3f) + triangles * sizeof(mesh_.triangles[0]);
    if (and_current)
      bytes += mesh_.vertices.size() * 2 * sizeof(Vec3f) + mesh_.triangles.size() * sizeof(mesh_.triangles[0]);
    const std::string what =
        "the surface mesh (estimated from " + std::to_string(cells_.size()) + " blocks of cells near the surface)";
    MemoryBudget::Reservation next = budget_->reserve(bytes, what, "use a larger cube_size or raise memory_budget_mb");
    mesh_held_ = std::move(next);
  }

  // --- make_triangles ------------------------------------------------------------------------
  void make_triangles(std::int32_t z) {
    auto it = cell_slabs_.find(z);
    if (it == cell_slabs_.end()) return;
    const std::size_t first = it->second.first, last = it->second.second;
    const std::size_t dense_size = static_cast<std::size_t>(B_) * B_ * B_ * D;
    surfrec::detail::parallel_for_contiguous(
        static_cast<std::int64_t>(last - first), ctx_, [&] { return std::vector<std::int32_t>(dense_size, -1); },
        [&](std::vector<std::int32_t>& own, std::int64_t k) {
          make_block_triangles(work(first + static_cast<std::size_t>(k)), own);
        },
        1);
    append_triangles(first, last);
  }

  // Global vertex id of a crossing edge; its position and normal are read only for the rare cells
  // with a loop centre.
  struct CellVertex {
    std::uint32_t id;
    bool found;
  };

  void make_block_triangles(Work& w, std::vector<std::int32_t>& own) const {
    if (w.cells.empty()) return;
    const int B = B_;
    for (std::size_t l = 0; l < w.edge_ids.size(); ++l) own[w.edge_ids[l]] = static_cast<std::int32_t>(l);
    // Edges owned by upper neighbours are found by binary search in their (ascending) lists.
    const Work* upper[8];
    upper[0] = &w;
    for (int d = 1; d < 8; ++d) {
      const std::uint32_t i =
          cell_index_.find({w.coord[0] + (d & 1), w.coord[1] + ((d >> 1) & 1), w.coord[2] + ((d >> 2) & 1)});
      upper[d] = i == BlockIndex::npos ? nullptr : &work(i);
    }
    auto vertex_of = [&](int x, int y, int z, EdgeRef e) -> CellVertex {
      if (e.corner & EdgeRef::kCentre) return {kCentreId - (e.corner & 0x0f), false};
      int ox = x + (e.corner & 1), oy = y + ((e.corner >> 1) & 1), oz = z + ((e.corner >> 2) & 1);
      const int which = (ox >= B ? 1 : 0) | (oy >= B ? 2 : 0) | (oz >= B ? 4 : 0);
      ox -= (which & 1) ? B : 0;
      oy -= (which & 2) ? B : 0;
      oz -= (which & 4) ? B : 0;
      const Work* owner = upper[which];
      if (!owner) return {kNone, false};
      const auto id = static_cast<std::uint32_t>(((oz * B + oy) * B + ox) * D + e.direction);
      if (which == 0) {
        const std::int32_t l = own[id];
        return l < 0 ? CellVertex{kNone, false} : CellVertex{w.first_vertex + static_cast<std::uint32_t>(l), true};
      }
      const auto it = std::lower_bound(owner->edge_ids.begin(), owner->edge_ids.end(), id);
      if (it == owner->edge_ids.end() || *it != id) return {kNone, false};
      return {owner->first_vertex + static_cast<std::uint32_t>(it - owner->edge_ids.begin()), true};
    };
    std::vector<std::array<CellVertex, 3>> cell;
    cell.reserve(16);
    w.triangles.reserve(2 * w.edge_ids.size() + 16);
    for (const auto& [local_cell, index] : w.cells) {
      const int x = static_cast<int>(local_cell % B), y = static_cast<int>((local_cell / B) % B),
                z = static_cast<int>(local_cell / (B * B));
      // Fast path: ids only. A cell with a loop centre (rare) is redone below with positions.
      const std::size_t before = w.triangles.size();
      bool has_centre = false;
      polygonizer_.triangles(index, [&](EdgeRef e0, EdgeRef e1, EdgeRef e2) {
        has_centre = has_centre || ((e0.corner | e1.corner | e2.corner) & EdgeRef::kCentre);
        w.triangles.push_back({vertex_of(x, y, z, e0).id, vertex_of(x, y, z, e1).id, vertex_of(x, y, z, e2).id});
      });
      if (!has_centre) continue;
      w.triangles.resize(before);
      cell.clear();
      polygonizer_.triangles(index, [&](EdgeRef e0, EdgeRef e1, EdgeRef e2) {
        cell.push_back({vertex_of(x, y, z, e0), vertex_of(x, y, z, e1), vertex_of(x, y, z, e2)});
      });
      add_loop_centres(w, cell);
      for (const auto& t : cell) w.triangles.push_back({t[0].id, t[1].id, t[2].id});
    }
    for (std::uint32_t id : w.edge_ids) own[id] = -1;
    free_vector(w.cells);
  }

  // Each loop centre of a cell becomes a new vertex at the mean of the loop's vertices.
  void add_loop_centres(Work& w, std::vector<std::array<CellVertex, 3>>& cell) const {
    for (std::uint32_t loop = 0; loop < 4; ++loop) {
      Vec3f sum_p{}, sum_n{};
      int count = 0;
      for (const auto& t : cell)
        if (t[0].id == kCentreId - loop)
          for (int k = 1; k < 3; ++k)
            if (t[k].found) sum_p += mesh_.vertices[t[k].id], sum_n += mesh_.normals[t[k].id], ++count;
      if (count == 0) continue;
      const auto id = kExtraBit | static_cast<std::uint32_t>(w.extra_positions.size());
      w.extra_positions.push_back(sum_p * (1.0f / static_cast<float>(count)));
      w.extra_normals.push_back(normalized(sum_n));
      for (auto& t : cell)
        if (t[0].id == kCentreId - loop) t[0].id = id;
    }
  }

  void append_triangles(std::size_t first, std::size_t last) {
    std::size_t vertices = 0, triangles = 0;
    for (std::size_t i = first; i < last; ++i) {
      vertices += work(i).extra_positions.size();
      triangles += work(i).triangles.size();
    }
    grow_mesh(vertices, triangles);
    for (std::size_t i = first; i < last; ++i) {
      Work& w = work(i);
      const auto first_extra = static_cast<std::uint32_t>(mesh_.vertices.size());
      mesh_.vertices.insert(mesh_.vertices.end(), w.extra_positions.begin(), w.extra_positions.end());
      mesh_.normals.insert(mesh_.normals.end(), w.extra_normals.begin(), w.extra_normals.end());
      for (auto t : w.triangles) {
        for (auto& id : t)
          if (id != kNone && (id & kExtraBit)) id = first_extra + (id & ~kExtraBit);
        if (t[0] != kNone && t[1] != kNone && t[2] != kNone) mesh_.triangles.push_back(t);
      }
      free_vector(w.triangles);
      free_vector(w.extra_positions);
      free_vector(w.extra_normals);
    }
  }

  // --- release -------------------------------------------------------------------------------
  // After find_vertices(z), slab z is read only by the cells of slab z + 1, at its top layer: that
  // layer is copied apart (in place of slab z − 1's, which only find_vertices(z) read) and the
  // slab's arena is free for slab z + 2.
  void keep_top_layers(std::int32_t z) {
    const std::size_t floats = block_floats(), layer = static_cast<std::size_t>(B_) * B_;
    if (auto below = slabs_.find(z - 1); below != slabs_.end()) {
      for (std::uint32_t i : below->second) top_[i] = nullptr;
      window_bytes_ -= below->second.size() * layer * sizeof(float);
    }
    auto it = slabs_.find(z);
    if (it == slabs_.end()) return;
    const std::vector<std::uint32_t>& list = it->second;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::uint32_t i = list[k];
      float* kept = layers_.data() + k * layer;
      std::copy_n(values_[i] + (B_ - 1) * layer, layer, kept);
      top_[i] = kept;
      values_[i] = nullptr;
    }
    window_bytes_ -= list.size() * (floats - layer) * sizeof(float);
    // The arena's next slab is z + 2: if it needs clearly less, the rest goes back to the system
    // (the mesh grows meanwhile); a small shrink keeps its pages for reuse.
    SampleArena& arena = arena_of(z);
    const auto next = slabs_.find(z + 2);
    const std::size_t needed = next == slabs_.end() ? 0 : next->second.size() * floats;
    const std::size_t spare = arena.touched > needed ? arena.touched - needed : 0;
    if (spare > arena.touched / 8 && spare * sizeof(float) >= surfrec::detail::PageBuffer<float>::kWorthDiscarding) {
      arena.pages.discard(needed, arena.touched);
      arena.touched = needed;
    }
  }

  void release_slab(std::int32_t z) {
    // Vertex tables of slab z were read by the triangles of slabs z and z − 1: both done.
    if (SlabWork& slab = work_[parity(z)]; slab.z == z) {
      slab.works.clear();
      slab.z = kNoSlab;
    }
  }

  // The work of cell block `i` (of a slab in the window).
  Work& work(std::size_t i) {
    SlabWork& slab = work_[parity(cells_[i][2])];
    return slab.works[i - slab.first];
  }
  const Work& work(std::size_t i) const { return const_cast<StreamedExtraction*>(this)->work(i); }

  const levelset::Field& field_;
  const Polygonizer& polygonizer_;
  Context& ctx_;
  MemoryBudget* budget_;
  const int B_, G_;
  const double c_;
  const float background_;

  BlockIndex field_index_;   // block → index in field_.blocks()
  std::vector<BlockCoord> cells_;  // cell blocks that may hold surface, slab order
  BlockIndex cell_index_;          // block → index in cells_
  // The work of the two slabs of cell blocks in the window: slab z at [z & 1].
  static constexpr std::int32_t kNoSlab = INT32_MIN;
  struct SlabWork {
    std::int32_t z = kNoSlab;
    std::size_t first = 0;  // index in cells_ of works[0]
    std::vector<Work> works;
  };
  std::array<SlabWork, 2> work_;
  std::map<std::int32_t, std::pair<std::size_t, std::size_t>> cell_slabs_;  // z → [first, last) of cells_
  std::map<std::int32_t, std::vector<std::uint32_t>> slabs_;                // z → needed field blocks
  std::size_t needed_count_ = 0;
  std::vector<float*> values_;     // per field block, its samples while its slab is in the window
  std::vector<const float*> top_;  // per field block, its kept top layer (in layers_)
  std::vector<float> layers_;      // the top layers of one slab
  // The samples of the window's two whole slabs: slab z's in arena z mod 2, each sized for its
  // largest slab (pages are resident only once written); what a smaller slab leaves unused goes
  // back to the system (PageBuffer::discard) instead of staying resident to the end.
  struct SampleArena {
    surfrec::detail::PageBuffer<float> pages;
    std::size_t touched = 0;  // floats from the start that may be resident
  };
  std::array<SampleArena, 2> arenas_;
  SampleArena& arena_of(std::int32_t z) { return arenas_[parity(z)]; }
  std::uint64_t window_bytes_ = 0, peak_window_bytes_ = 0;
  MemoryBudget::Reservation window_held_, mesh_held_;
  std::size_t budgeted_vertices_ = 0, budgeted_triangles_ = 0;  // the mesh size mesh_held_ covers
  double evaluate_seconds_ = 0, polygonize_seconds_ = 0;
  TriangleMesh mesh_;
};

/// Extracts the surface of `field` with `polygonizer`, streaming the field's blocks.
template <class Polygonizer>
TriangleMesh extract_streamed(const levelset::Field& field, const Polygonizer& polygonizer, Context& ctx,
                              MemoryBudget* budget, ExtractionStats* stats) {
  return StreamedExtraction<Polygonizer>(field, polygonizer, ctx, budget).run(stats);
}

}  // namespace surfrec::recon::detail
