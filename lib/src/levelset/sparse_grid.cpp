#include "surfrec/levelset/sparse_grid.hpp"

#include <algorithm>
#include <cstring>

#include "surfrec/core/error.hpp"

namespace surfrec::levelset {

SparseGrid::SparseGrid(float cube_size, int block_size, float background)
    : cube_size_(cube_size), block_size_(block_size), background_(background) {
  if (!(cube_size > 0)) throw InvalidInput("sparse grid: cube size must be positive");
  if (block_size < 2) throw InvalidInput("sparse grid: block size must be at least 2");
}

void SparseGrid::set_blocks(std::vector<Block> blocks) {
  std::sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) { return key(a.coord) < key(b.coord); });
  blocks_ = std::move(blocks);
  index_.clear();
  index_.reserve(blocks_.size() * 2);
  coords_.clear();
  coords_.reserve(blocks_.size());
  for (std::uint32_t b = 0; b < blocks_.size(); ++b) {
    index_.emplace(key(blocks_[b].coord), b);
    coords_.push_back(blocks_[b].coord);
  }
}

const SparseGrid::Block* SparseGrid::find_block(const BlockCoord& coord) const {
  auto it = index_.find(key(coord));
  return it == index_.end() ? nullptr : &blocks_[it->second];
}

void SparseGrid::evaluate(std::size_t index, float* out) const {
  const auto& values = blocks_[index].values;
  std::memcpy(out, values.data(), values.size() * sizeof(float));
}

float SparseGrid::value(std::int64_t i, std::int64_t j, std::int64_t k) const {
  const std::int64_t B = block_size_;
  const BlockCoord c{static_cast<std::int32_t>(floor_div(i, B)), static_cast<std::int32_t>(floor_div(j, B)),
                     static_cast<std::int32_t>(floor_div(k, B))};
  const Block* block = find_block(c);
  if (!block) return background_;
  const std::int64_t lx = i - c[0] * B, ly = j - c[1] * B, lz = k - c[2] * B;
  return block->values[static_cast<std::size_t>((lz * B + ly) * B + lx)];
}

std::uint64_t SparseGrid::memory_bytes() const {
  std::uint64_t bytes = blocks_.capacity() * sizeof(Block) + index_.size() * 32 + coords_.capacity() * sizeof(BlockCoord);
  for (const auto& b : blocks_) bytes += b.values.capacity() * sizeof(float);
  return bytes;
}

}  // namespace surfrec::levelset
