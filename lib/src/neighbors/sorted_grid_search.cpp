// A cell-sorted uniform grid in the manner of CompactNSearch: cell size = search radius, particles
// sorted by the Z-order (Morton) key of their cell, a sorted copy of the positions so that the
// candidates of a cell are contiguous in memory, and an open-addressing table from occupied cell
// key to its [begin, end) range in sorted order.
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include "../builtins.hpp"
#include "search_common.hpp"
#include "surfrec/config/param_reader.hpp"

namespace surfrec::neighbors {
namespace {

constexpr int morton_bits = 21;
constexpr std::int64_t morton_limit = std::int64_t{1} << morton_bits;

/// Spreads the low 21 bits of x so that bit k moves to bit 3k.
constexpr std::uint64_t spread_bits(std::uint64_t x) {
  x &= 0x1fffffULL;
  x = (x | (x << 32)) & 0x1f00000000ffffULL;
  x = (x | (x << 16)) & 0x1f0000ff0000ffULL;
  x = (x | (x << 8)) & 0x100f00f00f00f00fULL;
  x = (x | (x << 4)) & 0x10c30c30c30c30c3ULL;
  x = (x | (x << 2)) & 0x1249249249249249ULL;
  return x;
}

constexpr std::uint64_t morton_key(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  return spread_bits(x) | (spread_bits(y) << 1) | (spread_bits(z) << 2);
}

class SortedGridSearch final : public NeighborSearch {
 public:
  std::string name() const override { return "sorted_grid"; }

  void build(std::span<const Vec3f> positions, float radius, Context& ctx) override {
    ctx.throw_if_cancelled();
    const double inverse_cell = detail::validate_build(positions, radius, "sorted_grid", true);
    positions_ = {};
    sorted_positions_.clear();
    sorted_index_.clear();
    rank_.clear();
    table_.clear();
    inverse_cell_ = inverse_cell;
    radius_squared_ = radius * radius;
    const std::size_t n = positions.size();
    const auto sn = static_cast<std::ptrdiff_t>(n);
    if (n == 0) {
      positions_ = positions;
      return;
    }

    // Cell range: Morton keys need every axis to span fewer than 2^21 cells.
    std::int64_t min_x = std::numeric_limits<std::int64_t>::max(), min_y = min_x, min_z = min_x;
    std::int64_t max_x = std::numeric_limits<std::int64_t>::lowest(), max_y = max_x, max_z = max_x;
    // Per-thread bounds merged in a critical section: MSVC's OpenMP 2.0 has no min/max reductions.
#pragma omp parallel
    {
      std::int64_t lo_x = std::numeric_limits<std::int64_t>::max(), lo_y = lo_x, lo_z = lo_x;
      std::int64_t hi_x = std::numeric_limits<std::int64_t>::lowest(), hi_y = hi_x, hi_z = hi_x;
#pragma omp for schedule(static) nowait
      for (std::ptrdiff_t i = 0; i < sn; ++i) {
        const detail::Cell c = detail::cell_of(positions[static_cast<std::size_t>(i)], inverse_cell);
        lo_x = std::min(lo_x, c.x);
        lo_y = std::min(lo_y, c.y);
        lo_z = std::min(lo_z, c.z);
        hi_x = std::max(hi_x, c.x);
        hi_y = std::max(hi_y, c.y);
        hi_z = std::max(hi_z, c.z);
      }
#pragma omp critical(surfrec_sorted_grid_bounds)
      {
        min_x = std::min(min_x, lo_x);
        min_y = std::min(min_y, lo_y);
        min_z = std::min(min_z, lo_z);
        max_x = std::max(max_x, hi_x);
        max_y = std::max(max_y, hi_y);
        max_z = std::max(max_z, hi_z);
      }
    }
    min_cell_ = {min_x, min_y, min_z};
    max_offset_ = {max_x - min_x, max_y - min_y, max_z - min_z};
    morton_ = max_offset_.x < morton_limit && max_offset_.y < morton_limit && max_offset_.z < morton_limit;

    std::vector<std::uint64_t> keys(n);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < sn; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      keys[ui] = cell_key(detail::cell_of(positions[ui], inverse_cell));
    }
    ctx.throw_if_cancelled();

    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), std::uint32_t{0});
    detail::radix_sort(keys, order);
    ctx.throw_if_cancelled();

    sorted_positions_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < sn; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      sorted_positions_[uk] = positions[order[uk]];
    }
    sorted_index_ = std::move(order);
    rank_.resize(n);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < sn; ++k)
      rank_[sorted_index_[static_cast<std::size_t>(k)]] = static_cast<std::uint32_t>(k);

    std::size_t cells = 1;
    for (std::size_t k = 1; k < n; ++k) cells += keys[k] != keys[k - 1] ? 1 : 0;
    const std::size_t capacity = std::bit_ceil(std::max<std::size_t>(2, 2 * cells));
    table_.assign(capacity, Slot{});
    mask_ = capacity - 1;
    shift_ = 64 - std::countr_zero(capacity);
    std::size_t begin = 0;
    for (std::size_t k = 1; k <= n; ++k) {
      if (k == n || keys[k] != keys[begin]) {
        insert(keys[begin], static_cast<std::uint32_t>(begin), static_cast<std::uint32_t>(k));
        begin = k;
      }
    }
    positions_ = positions;
  }

  void query(std::size_t first, std::size_t last, NeighborList& out) const override {
    detail::check_query_range(first, last, positions_.size(), "sorted_grid");
    // Process the queries in sorted (Z-order) sequence, whatever order they come in: consecutive
    // queries then share cells, so the 27 cell lookups are reused and the candidates are in cache.
    const std::size_t count = last - first;
    std::vector<std::uint64_t> ranks(count);
    std::vector<std::uint32_t> order(count);
    for (std::size_t q = 0; q < count; ++q) {
      ranks[q] = rank_[first + q];
      order[q] = static_cast<std::uint32_t>(q);
    }
    detail::radix_sort(ranks, order);
    std::vector<std::uint64_t>().swap(ranks);
    detail::fill_neighbor_list<CellCache>(
        first, last, out, order, [this](std::size_t i, detail::IndexBuffer& buffer, CellCache& cache) {
          const Vec3f p = sorted_positions_[rank_[i]];
          const CellCache& cells = candidate_cells(p, cache);
          const Vec3f* pos = sorted_positions_.data();
          const std::uint32_t* index = sorted_index_.data();
          for (int r = 0; r < cells.count; ++r) {
            const Range range = cells.ranges[static_cast<std::size_t>(r)];
            detail::scan_candidates(pos, index, range.begin, range.end, p, radius_squared_, buffer);
          }
        });
  }

  std::span<const std::uint32_t> storage_order() const override { return sorted_index_; }
  std::span<const Vec3f> stored_positions() const override { return sorted_positions_; }

  // The queries are in sorted order already; each candidate is stored as its sorted number, and
  // the candidates come in the order query() scans them.
  void query_stored(std::size_t first, std::size_t last, NeighborList& out) const override {
    detail::check_query_range(first, last, positions_.size(), "sorted_grid");
    detail::fill_neighbor_list<CellCache>(
        first, last, out, {}, [this](std::size_t k, detail::IndexBuffer& buffer, CellCache& cache) {
          const Vec3f p = sorted_positions_[k];
          const CellCache& cells = candidate_cells(p, cache);
          for (int r = 0; r < cells.count; ++r) {
            const Range range = cells.ranges[static_cast<std::size_t>(r)];
            detail::scan_stored_candidates(sorted_positions_.data(), range.begin, range.end, p, radius_squared_, buffer);
          }
        });
  }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t begin = 0, end = 0;  ///< end == 0: empty slot (an occupied cell has end > begin)
  };
  struct Range {
    std::uint32_t begin = 0, end = 0;
  };
  /// The candidate ranges of the last query cell, per chunk of queries.
  struct CellCache {
    bool valid = false;
    detail::Cell cell;
    std::array<Range, 27> ranges;
    int count = 0;
  };

  /// The candidate ranges around position p: the cache's, refreshed when p is in another cell.
  const CellCache& candidate_cells(Vec3f p, CellCache& cache) const {
    const detail::Cell c = detail::cell_of(p, inverse_cell_);
    if (!cache.valid || !(cache.cell == c)) {
      if (morton_) {
        collect_morton(c, cache);
      } else {
        collect_hashed(c, cache);
      }
      cache.cell = c;
      cache.valid = true;
    }
    return cache;
  }

  std::uint64_t cell_key(const detail::Cell& c) const {
    if (morton_)
      return morton_key(static_cast<std::uint64_t>(c.x - min_cell_.x), static_cast<std::uint64_t>(c.y - min_cell_.y),
                        static_cast<std::uint64_t>(c.z - min_cell_.z));
    return detail::hash_cell(c);
  }

  std::size_t home_slot(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9e3779b97f4a7c15ULL) >> shift_);
  }

  void insert(std::uint64_t key, std::uint32_t begin, std::uint32_t end) {
    std::size_t s = home_slot(key);
    while (table_[s].end != 0) s = (s + 1) & mask_;
    table_[s] = Slot{key, begin, end};
  }

  const Slot* find(std::uint64_t key) const {
    std::size_t s = home_slot(key);
    while (table_[s].end != 0) {
      if (table_[s].key == key) return &table_[s];
      s = (s + 1) & mask_;
    }
    return nullptr;
  }

  /// Sorts the collected ranges and merges those that touch (cells adjacent in Z-order), so
  /// each scan runs over as long a contiguous stretch as possible.
  static void merge_ranges(CellCache& cache) {
    auto* r = cache.ranges.data();
    std::sort(r, r + cache.count, [](const Range& a, const Range& b) { return a.begin < b.begin; });
    int merged = 0;
    for (int k = 0; k < cache.count; ++k) {
      if (merged > 0 && r[merged - 1].end == r[k].begin) {
        r[merged - 1].end = r[k].end;
      } else {
        r[merged++] = r[k];
      }
    }
    cache.count = merged;
  }

  void collect_morton(const detail::Cell& c, CellCache& cache) const {
    const std::int64_t o[3] = {c.x - min_cell_.x, c.y - min_cell_.y, c.z - min_cell_.z};
    const std::int64_t hi[3] = {max_offset_.x, max_offset_.y, max_offset_.z};
    // Spread coordinates of the three neighbouring cells per axis, and whether they are in range.
    std::array<std::array<std::uint64_t, 3>, 3> spread{};
    std::array<std::array<bool, 3>, 3> valid{};
    for (int a = 0; a < 3; ++a)
      for (int d = 0; d < 3; ++d) {
        const std::int64_t v = o[a] + d - 1;
        valid[a][d] = v >= 0 && v <= hi[a];
        spread[a][d] = valid[a][d] ? spread_bits(static_cast<std::uint64_t>(v)) << a : 0;
      }
    cache.count = 0;
    for (int dz = 0; dz < 3; ++dz) {
      if (!valid[2][dz]) continue;
      for (int dy = 0; dy < 3; ++dy) {
        if (!valid[1][dy]) continue;
        const std::uint64_t yz = spread[1][dy] | spread[2][dz];
        for (int dx = 0; dx < 3; ++dx) {
          if (!valid[0][dx]) continue;
          if (const Slot* slot = find(spread[0][dx] | yz))
            cache.ranges[static_cast<std::size_t>(cache.count++)] = Range{slot->begin, slot->end};
        }
      }
    }
    merge_ranges(cache);
  }

  void collect_hashed(const detail::Cell& c, CellCache& cache) const {
    // Keys are 64-bit hashes of the cell coordinates: two cells whose hashes collide share one
    // sorted range, so a range is taken once even if several of the 27 cells map to it.
    cache.count = 0;
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const Slot* slot = find(detail::hash_cell(detail::Cell{c.x + dx, c.y + dy, c.z + dz}));
          if (!slot) continue;
          bool seen = false;
          for (int k = 0; k < cache.count; ++k)
            seen = seen || cache.ranges[static_cast<std::size_t>(k)].begin == slot->begin;
          if (!seen) cache.ranges[static_cast<std::size_t>(cache.count++)] = Range{slot->begin, slot->end};
        }
    merge_ranges(cache);
  }

  std::span<const Vec3f> positions_;
  float radius_squared_ = 0;
  double inverse_cell_ = 0;
  bool morton_ = true;
  detail::Cell min_cell_, max_offset_;
  std::vector<Vec3f> sorted_positions_;
  std::vector<std::uint32_t> sorted_index_;  ///< original index of each sorted position
  std::vector<std::uint32_t> rank_;          ///< sorted position of each original index
  std::vector<Slot> table_;
  std::size_t mask_ = 0;
  int shift_ = 63;
};

}  // namespace
}  // namespace surfrec::neighbors

namespace surfrec::detail {

std::unique_ptr<neighbors::NeighborSearch> make_sorted_grid_search(config::ParamReader&) {
  // No parameters: the caller's finish() rejects any key given.
  return std::make_unique<neighbors::SortedGridSearch>();
}

}  // namespace surfrec::detail
