#include "block_index.hpp"

#include <algorithm>

namespace surfrec::levelset::detail {

BlockIndex::BlockIndex(const std::vector<BlockCoord>& coords) {
  if (coords.empty()) return;
  std::array<std::int64_t, 3> hi{};
  for (std::size_t a = 0; a < 3; ++a) lo_[a] = hi[a] = coords[0][a];
  for (const auto& c : coords)
    for (std::size_t a = 0; a < 3; ++a) {
      lo_[a] = std::min<std::int64_t>(lo_[a], c[a]);
      hi[a] = std::max<std::int64_t>(hi[a], c[a]);
    }
  double box = 1;
  for (std::size_t a = 0; a < 3; ++a) {
    dims_[a] = hi[a] - lo_[a] + 1;
    box *= static_cast<double>(dims_[a]);
  }
  dense_ = dense_box_pays(box, coords.size());
  if (dense_) {
    slots_.assign(static_cast<std::size_t>(box), npos);
    for (std::uint32_t i = 0; i < coords.size(); ++i) {
      const auto& c = coords[i];
      const auto at =
          static_cast<std::size_t>(((c[2] - lo_[2]) * dims_[1] + (c[1] - lo_[1])) * dims_[0] + (c[0] - lo_[0]));
      slots_[at] = i;
    }
    return;
  }
  hashed_.reserve(coords.size() * 2);
  for (std::uint32_t i = 0; i < coords.size(); ++i) hashed_.emplace(SparseGrid::key(coords[i]), i);
}

}  // namespace surfrec::levelset::detail
