#include "surfrec/levelset/sparse_grid.hpp"

#include <algorithm>
#include <limits>

#include "surfrec/core/error.hpp"

namespace surfrec::levelset {

SparseGrid::SparseGrid(float cube_size, int block_size, float background)
    : cube_size_(cube_size), block_size_(block_size), background_(background) {
  if (!(cube_size > 0)) throw InvalidInput("sparse grid: cube size must be positive");
  if (block_size < 2) throw InvalidInput("sparse grid: block size must be at least 2");
}

void SparseGrid::set_blocks(std::vector<Block> blocks) {
  interior_.clear();
  std::sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) { return key(a.coord) < key(b.coord); });
  blocks_ = std::move(blocks);
  index_.clear();
  index_.reserve(blocks_.size() * 2);
  for (std::uint32_t b = 0; b < blocks_.size(); ++b) index_.emplace(key(blocks_[b].coord), b);
}

const SparseGrid::Block* SparseGrid::find_block(const BlockCoord& coord) const {
  auto it = index_.find(key(coord));
  return it == index_.end() ? nullptr : &blocks_[it->second];
}

std::size_t SparseGrid::drop_deep_interior() {
  std::vector<char> inside(blocks_.size());
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    inside[b] = std::all_of(blocks_[b].values.begin(), blocks_[b].values.end(), [](float v) { return v > 0; });
  std::vector<char> drop(blocks_.size(), 0);
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    if (!inside[b]) continue;
    bool deep = true;
    const BlockCoord& c = blocks_[b].coord;
    for (int dz = -1; dz <= 1 && deep; ++dz)
      for (int dy = -1; dy <= 1 && deep; ++dy)
        for (int dx = -1; dx <= 1 && deep; ++dx) {
          auto it = index_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          deep = it != index_.end() && inside[it->second];
        }
    drop[b] = deep;
  }
  const auto dropped = static_cast<std::size_t>(std::count(drop.begin(), drop.end(), 1));
  if (dropped == 0) return 0;
  std::vector<Block> kept;
  float smallest = interior_.empty() ? std::numeric_limits<float>::max() : interior_value_;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    if (drop[b]) {
      smallest = std::min(smallest, *std::min_element(blocks_[b].values.begin(), blocks_[b].values.end()));
      interior_.insert(key(blocks_[b].coord));
    } else {
      kept.push_back(std::move(blocks_[b]));
    }
  }
  interior_value_ = smallest;
  std::unordered_set<std::uint64_t> interior = std::move(interior_);
  set_blocks(std::move(kept));
  interior_ = std::move(interior);
  return dropped;
}

float SparseGrid::value(std::int64_t i, std::int64_t j, std::int64_t k) const {
  const std::int64_t B = block_size_;
  const BlockCoord c{static_cast<std::int32_t>(floor_div(i, B)), static_cast<std::int32_t>(floor_div(j, B)),
                     static_cast<std::int32_t>(floor_div(k, B))};
  const Block* block = find_block(c);
  if (!block) return is_interior(c) ? interior_value_ : background_;
  const std::int64_t lx = i - c[0] * B, ly = j - c[1] * B, lz = k - c[2] * B;
  return block->values[static_cast<std::size_t>((lz * B + ly) * B + lx)];
}

std::size_t SparseGrid::memory_bytes() const {
  std::size_t bytes = blocks_.capacity() * sizeof(Block) + (index_.size() + interior_.size()) * 32;
  for (const auto& b : blocks_) bytes += b.values.capacity() * sizeof(float);
  return bytes;
}

}  // namespace surfrec::levelset
