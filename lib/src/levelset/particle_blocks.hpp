#pragma once
// Particle-to-grid splatting without atomics: particles are sorted by the block of the lattice
// point below them (in input order inside a block, so that sums run in a fixed order); each also
// has a fine cell of m³ per block (edge ≥ the kernel support). A grid block gathers the particles of
// its 27 neighbouring bins whose fine cell lies within one support of it; a particle's neighbours
// lie in the 27 fine cells around its own, which are listed cell by cell for the densities.
// Private to the library.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "../core/page_buffer.hpp"
#include "block_index.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::levelset::detail {

/// Block edge (in lattice points) such that a particle only reaches its own and adjacent blocks.
int block_size_for(float support, float cube_size);

class ParticleBlocks {
 public:
  /// Bins `positions` (a sorted copy, 16 bytes a particle, reserved in `budget` if given); throws
  /// InvalidInput if coordinates are too far out for the cube size, if the kernel support covers
  /// implausibly many particles (a particle radius in the wrong unit), or if the budget is exceeded.
  /// `positions_done`, if given, is called as soon as `positions` is no longer read (the copy exists).
  ParticleBlocks(std::span<const Vec3f> positions, float cube_size, float support, int block_size, MemoryBudget* budget,
                 Context& ctx, const std::function<void()>& positions_done = {});

  int block_size() const { return block_size_; }
  float cube_size() const { return cube_size_; }
  float support() const { return support_; }
  /// Original index of the particle at sorted position s.
  const std::vector<std::uint32_t>& order() const { return order_; }
  std::span<const Vec3f> sorted_positions() const { return {sorted_.data(), sorted_.size()}; }
  /// Blocks that particles may reach (a superset of those they do reach).
  const std::vector<BlockCoord>& candidates() const { return candidates_; }
  /// True if all 27 bins around `block` hold particles.
  bool surrounded(const BlockCoord& block) const {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (bin_index_.find({block[0] + dx, block[1] + dy, block[2] + dz}) == BlockIndex::npos) return false;
    return true;
  }
  /// Bytes held (sorted copy, order, fine cells, bins, candidates).
  std::uint64_t memory_bytes() const {
    return order_.capacity() * 4 + sorted_.size() * sizeof(Vec3f) + fine_cell_.capacity() +
           fine_order_.capacity() * 4 + bins_.capacity() * sizeof(Bin) + bin_index_.memory_bytes() +
           cell_start_.capacity() * 4 + candidates_.capacity() * 12;
  }

  /// The particles [first, last) of one bin, and which of its fine cells (bit (fz·m + fy)·m + fx)
  /// lie within one support of the block asking.
  struct SourceRange {
    std::uint32_t first, last;
    std::uint64_t cells;
  };
  using Ranges = std::array<SourceRange, 27>;
  /// The occupied bins among the 27 around `block`; returns how many there are.
  int source_ranges(const BlockCoord& block, Ranges& out) const;
  /// True if sorted particle s is in one of the fine cells of `range`.
  bool reaches(const SourceRange& range, std::uint32_t s) const { return (range.cells >> fine_cell_[s]) & 1; }
  /// Calls f(s) for the sorted particles of the bins around `block` that may reach it, in sorted order.
  template <class F>
  void for_each_source_particle(const BlockCoord& block, F&& f) const {
    Ranges ranges;
    const int n = source_ranges(block, ranges);
    for (int r = 0; r < n; ++r) {
      const SourceRange& range = ranges[static_cast<std::size_t>(r)];
      for (std::uint32_t s = range.first; s < range.last; ++s)
        if (reaches(range, s)) f(s);
    }
  }
  /// One occupied bin: its block and its sorted particles [first, last).
  struct BinRange {
    BlockCoord coord;
    std::uint32_t first, last;
  };
  std::vector<BinRange> bin_ranges() const {
    std::vector<BinRange> out;
    out.reserve(bins_.size());
    for (const Bin& bin : bins_) out.push_back({bin.coord, bin.first, bin.last});
    return out;
  }
  /// Fine cells per block edge (m).
  int fine_cells() const { return fine_; }
  /// Particle ranges of the bins: number of occupied bins.
  std::size_t bin_count() const { return bins_.size(); }

  /// ρ of every particle, in sorted order, into `out` (one per particle): Σ_j W(|x_i − x_j|) over
  /// the 27 fine cells around i (spec eq. 14), summed in double like compute_densities().
  void densities(const kernels::KernelTable& kernel, std::span<float> out, Context& ctx) const;
  /// The first sorted particle of the first bin at or above slab `z` (the bins are in slab order).
  std::uint32_t first_particle_from_slab(std::int32_t z) const {
    const auto bin = std::lower_bound(bins_.begin(), bins_.end(), z,
                                      [](const Bin& b, std::int32_t slab) { return b.coord[2] < slab; });
    return bin == bins_.end() ? static_cast<std::uint32_t>(sorted_.size()) : bin->first;
  }
  /// Gives back the sorted positions [first, last) (whole pages only); for a caller that will not
  /// read them again.
  void discard_sorted(std::uint32_t first, std::uint32_t last) const { sorted_.discard(first, last); }
  /// Frees the per-cell lists densities() reads (4 bytes a particle); densities() is then unavailable.
  void release_cell_lists() {
    std::vector<std::uint32_t>().swap(fine_order_);
    std::vector<std::uint32_t>().swap(cell_start_);
  }
  /// Frees order() (4 bytes a particle), for callers that will not map back to the input order.
  void release_order() { std::vector<std::uint32_t>().swap(order_); }
  /// Mean number of particles within the support of a particle, estimated from the fine-cell
  /// counts (the fraction of the 27 cells' volume the support sphere covers), cheaply.
  double estimated_mean_neighbors() const;

  /// The lattice points of a block around one particle, in the particle's bounding range: local
  /// indices lo[a] … lo[a]+n[a]−1 per axis, with separable squared distances: the point (i, j, k)
  /// is at r² = dx2[i] + (dy2[j] + dz2[k]) from the particle.
  struct SupportBox {
    int lo[3], n[3];
    float dx2[64 + 8];  // dx2[n[0] … n[0]+7] hold H² (outside the support), for 8-wide loops
    float dy2[64 + 8], dz2[64 + 8];  // (room for four-wide fills past n)
    float nearest_dx2;  // the smallest of dx2[0 … n[0]−1]
    bool reached;       // some point of the box is strictly within the support
  };
  /// Fills `box` for sorted particle s; false if its bounding range misses `block`.
  bool support_box(const BlockCoord& block, std::uint32_t s, SupportBox& box) const {
    const int B = block_size_;
    const float H2 = support_ * support_;
    const Vec3f x = sorted_[s];
    const double c = cube_size_;
    for (int a = 0; a < 3; ++a) {
      // Lattice points within the support along this axis: ceil((x − H)/c) … floor((x + H)/c).
      const double H = support_;
      const auto lo = static_cast<std::int32_t>(ceil_of_quotient(x[a] - H, c, inverse_cube_));
      const auto hi = static_cast<std::int32_t>(floor_of_quotient(x[a] + H, c, inverse_cube_));
      const std::int32_t base = block[a] * B;
      box.lo[a] = std::max(lo - base, 0);
      box.n[a] = std::min(hi - base, B - 1) - box.lo[a] + 1;  // ≤ B ≤ 64
      if (box.n[a] <= 0) return false;
    }
    float nearest[3] = {H2, H2, H2};
    float* const out[3] = {box.dx2, box.dy2, box.dz2};
    for (int a = 0; a < 3; ++a) {
      const double base = static_cast<double>(block[a]) * B + box.lo[a];
      for (int i = 0; i < box.n[a]; ++i) {
        const auto d = static_cast<float>((base + i) * c - x[a]);
        out[a][i] = d * d;
        nearest[a] = std::min(nearest[a], out[a][i]);
      }
    }
    for (int i = box.n[0]; i < box.n[0] + 8; ++i) box.dx2[i] = H2;
    // Float addition is monotone, so the smallest sum is the sum of the smallest terms.
    box.nearest_dx2 = nearest[0];
    box.reached = nearest[0] + (nearest[1] + nearest[2]) < H2;
    return true;
  }

  /// Calls f(row, dx2, n, dyz) for every row of `block` (fixed y and z) that may hold lattice points
  /// strictly within the support of sorted particle s: the row's points at local indices row … row+n−1
  /// have squared distances dx2[i] + dyz to the particle, some of them possibly ≥ H² (callers
  /// compare); dx2[n … n+7] hold H². Returns false if no point of the block is within the support.
  template <class F>
  bool for_each_row_in_support(const BlockCoord& block, std::uint32_t s, F&& f) const {
    SupportBox box;
    if (!support_box(block, s, box)) return false;
    const int B = block_size_;
    const float H2 = support_ * support_;
    for (int k = 0; k < box.n[2]; ++k)
      for (int j = 0; j < box.n[1]; ++j) {
        const float dyz = box.dy2[j] + box.dz2[k];
        if (dyz >= H2) continue;
        f(((box.lo[2] + k) * B + box.lo[1] + j) * B + box.lo[0], static_cast<const float*>(box.dx2), box.n[0], dyz);
      }
    return box.reached;
  }

  /// Calls f(local_index, r2) for every lattice point of `block` strictly within the support of
  /// sorted particle s.
  template <class F>
  void for_each_point_in_support(const BlockCoord& block, std::uint32_t s, F&& f) const {
    const float H2 = support_ * support_;
    for_each_row_in_support(block, s, [&](int row, const float* dx2, int n, float dyz) {
      for (int i = 0; i < n; ++i) {
        const float r2 = dx2[i] + dyz;
        if (r2 < H2) f(row + i, r2);
      }
    });
  }

 private:
  // ceil(a / c) and floor(a / c) as the division gives them, from a multiplication by 1/c: the two
  // quotients differ by a few ulps, which moves the result only when the quotient lies that close
  // to an integer; then the division decides.
  static double ceil_of_quotient(double a, double c, double inverse_c) {
    const double q = a * inverse_c, f = q - std::floor(q), tolerance = 1e-9 * (1.0 + std::abs(q));
    return f < tolerance || f > 1.0 - tolerance ? std::ceil(a / c) : std::ceil(q);
  }
  static double floor_of_quotient(double a, double c, double inverse_c) {
    const double q = a * inverse_c, f = q - std::floor(q), tolerance = 1e-9 * (1.0 + std::abs(q));
    return f < tolerance || f > 1.0 - tolerance ? std::floor(a / c) : std::floor(q);
  }

  int block_size_;
  float cube_size_, support_;
  double inverse_cube_;  // 1 / cube_size_ (in double)
  std::vector<std::uint32_t> order_;
  surfrec::detail::PageBuffer<Vec3f> sorted_;  // a PageBuffer, so that release_below() can give its pages back
  MemoryBudget::Reservation held_;
  // Occupied bins in slab order (z, then y, then x): their sorted particles [first, last) and the offset of their m³ + 1
  // fine-cell starts in cell_start_, which index fine_order_: the bin's sorted particles grouped by
  // fine cell. fine_cell_ is each sorted particle's cell.
  struct Bin {
    BlockCoord coord;
    std::uint32_t first, last, cells;
  };
  std::vector<Bin> bins_;
  BlockIndex bin_index_;  // bin coordinate → index in bins_
  std::vector<std::uint32_t> cell_start_, fine_order_;
  std::vector<std::uint8_t> fine_cell_;
  int fine_ = 1;
  const std::uint32_t* cells_of(const BlockCoord& block) const {
    const std::uint32_t i = bin_index_.find(block);
    return i == BlockIndex::npos ? nullptr : cell_start_.data() + bins_[i].cells;
  }
  std::vector<BlockCoord> candidates_;
  void find_candidates(const std::vector<BlockCoord>& homes);
};

}  // namespace surfrec::levelset::detail
