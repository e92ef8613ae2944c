#pragma once
// Block coordinate → index, for the many neighbour lookups of binning and extraction: a dense array over the
// blocks' bounding box when that box is not much larger than the number of blocks (the usual case),
// else a hash map. Private to the library.

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::levelset::detail {

/// True if a dense array over a box of `cells` blocks is worth it for `count` blocks: at most
/// about four cells per block (plus a little). BlockIndex and the other dense-box passes decide so.
inline bool dense_box_pays(double cells, std::size_t count) {
  return cells <= 4.0 * static_cast<double>(count) + 65536.0;
}

class BlockIndex {
 public:
  static constexpr std::uint32_t npos = ~std::uint32_t{0};

  BlockIndex() = default;
  /// Indexes coords[i] → i (coordinates unique).
  explicit BlockIndex(const std::vector<BlockCoord>& coords);

  /// The index of `coord`, or npos.
  std::uint32_t find(const BlockCoord& coord) const {
    if (!dense_) {
      auto it = hashed_.find(SparseGrid::key(coord));
      return it == hashed_.end() ? npos : it->second;
    }
    std::size_t at = 0;
    for (int a = 2; a >= 0; --a) {
      const std::int64_t local =
          static_cast<std::int64_t>(coord[static_cast<std::size_t>(a)]) - lo_[static_cast<std::size_t>(a)];
      if (local < 0 || local >= dims_[static_cast<std::size_t>(a)]) return npos;
      at = at * static_cast<std::size_t>(dims_[static_cast<std::size_t>(a)]) + static_cast<std::size_t>(local);
    }
    return slots_[at];
  }
  /// True if the index is a dense array over box_lo() … box_lo() + box_dims() − 1.
  bool dense() const { return dense_; }
  const std::array<std::int64_t, 3>& box_lo() const { return lo_; }
  const std::array<std::int64_t, 3>& box_dims() const { return dims_; }
  /// Bytes held.
  std::uint64_t memory_bytes() const { return slots_.capacity() * 4 + hashed_.size() * 32; }

 private:
  bool dense_ = false;
  std::array<std::int64_t, 3> lo_{}, dims_{};
  std::vector<std::uint32_t> slots_;  // dense: z-major, then y, then x
  std::unordered_map<std::uint64_t, std::uint32_t> hashed_;
};

}  // namespace surfrec::levelset::detail
