#pragma once
/// \file
/// \brief Scalar field samples on a global lattice, stored in sparse cubic blocks.

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "surfrec/core/types.hpp"
#include "surfrec/levelset/field.hpp"

namespace surfrec::levelset {


/// \brief A level set Φ sampled at the lattice points x = (i, j, k)·cube_size, Φ > 0 inside the
/// fluid, Φ < 0 outside, the surface at Φ = 0.
///
/// Only blocks that particles reach are stored; every other lattice point has the background
/// value (outside). Lattice points are integer multiples of the cube size everywhere, so the
/// samples do not depend on the particles' bounding box. As a Field it hands out its stored
/// blocks (all of them of unknown sign): extractors run on it as on a streamed level set.
/// \ingroup levelset
class SparseGrid final : public Field {
 public:
  /// \brief One block of B³ samples, x fastest: value(lx, ly, lz) = values[(lz·B + ly)·B + lx].
  struct Block {
    BlockCoord coord{};
    std::vector<float> values;
  };

  SparseGrid() = default;
  /// \param cube_size  lattice spacing (> 0)
  /// \param block_size points per block edge B (≥ 2)
  /// \param background value of every point outside the stored blocks (< 0)
  SparseGrid(float cube_size, int block_size, float background);

  float cube_size() const override { return cube_size_; }
  int block_size() const override { return block_size_; }
  float background() const override { return background_; }
  const std::vector<BlockCoord>& blocks() const override { return coords_; }
  Sign sign(std::size_t) const override { return Sign::unknown; }
  void evaluate(std::size_t index, float* out) const override;
  std::uint64_t memory_bytes() const override;
  /// \brief World position of lattice point (i, j, k).
  Vec3f position(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return {static_cast<float>(static_cast<double>(i) * cube_size_), static_cast<float>(static_cast<double>(j) * cube_size_),
            static_cast<float>(static_cast<double>(k) * cube_size_)};
  }

  /// \brief Takes ownership of computed blocks (each with B³ values, coordinates unique).
  void set_blocks(std::vector<Block> blocks);
  /// \brief The stored blocks, in the order of blocks().
  const std::vector<Block>& stored_blocks() const { return blocks_; }
  /// \brief The block with these coordinates, or nullptr (background).
  const Block* find_block(const BlockCoord& coord) const;
  /// \brief Φ at lattice point (i, j, k); background where no block is stored. For tests and tools.
  float value(std::int64_t i, std::int64_t j, std::int64_t k) const;

  /// \brief Packs block coordinates (each within ±2²⁰) into one 64-bit key.
  static std::uint64_t key(const BlockCoord& c) {
    constexpr std::int64_t offset = 1 << 20;
    return (static_cast<std::uint64_t>(c[0] + offset) << 42) | (static_cast<std::uint64_t>(c[1] + offset) << 21) |
           static_cast<std::uint64_t>(c[2] + offset);
  }
  /// \brief Inverse of key().
  static BlockCoord coord_from_key(std::uint64_t k) {
    constexpr std::int64_t offset = 1 << 20;
    constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
    return {static_cast<std::int32_t>(static_cast<std::int64_t>((k >> 42) & mask) - offset),
            static_cast<std::int32_t>(static_cast<std::int64_t>((k >> 21) & mask) - offset),
            static_cast<std::int32_t>(static_cast<std::int64_t>(k & mask) - offset)};
  }
  /// \brief Largest |block coordinate| key() supports.
  static constexpr std::int32_t max_block_coordinate = (1 << 20) - 2;

 private:
  float cube_size_ = 1;
  int block_size_ = 8;
  float background_ = -1;
  std::vector<Block> blocks_;
  std::vector<BlockCoord> coords_;
  std::unordered_map<std::uint64_t, std::uint32_t> index_;
};

/// \brief Floor division for lattice → block coordinates.
inline std::int64_t floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

}  // namespace surfrec::levelset
