// ParticleBlocks: the particles sorted by block in slab order, in input order within a block, whichever sort
// (counting over a dense box of blocks, or radix over keys for sparse ones) is taken.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "levelset/particle_blocks.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace {

using surfrec::Vec3f;
using surfrec::levelset::SparseGrid;
using surfrec::levelset::detail::ParticleBlocks;

// Slab order of the blocks (z, then y, then x), stable: what the sort must give.
std::vector<std::uint32_t> expected_order(const std::vector<Vec3f>& x, float c, int B) {
  auto key = [&](const Vec3f& p) {
    surfrec::levelset::BlockCoord b{};
    for (int a = 0; a < 3; ++a)
      b[a] = static_cast<std::int32_t>(
          surfrec::levelset::floor_div(static_cast<std::int64_t>(std::floor(p[a] / static_cast<double>(c))), B));
    return SparseGrid::key({b[2], b[1], b[0]});
  };
  std::vector<std::uint32_t> order(x.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t i, std::uint32_t j) { return key(x[i]) < key(x[j]); });
  return order;
}

void check_sorted(const std::vector<Vec3f>& x, float c, float support) {
  const int B = surfrec::levelset::detail::block_size_for(support, c);
  ParticleBlocks blocks(x, c, support, B, nullptr, surfrec::null_context());
  CHECK(blocks.order() == expected_order(x, c, B));
  // The bins cover the sorted particles once, each bin's particles lie in its block.
  std::size_t covered = 0;
  for (const auto& bin : blocks.bin_ranges()) {
    covered += bin.last - bin.first;
    for (std::uint32_t s = bin.first; s < bin.last; ++s)
      for (int a = 0; a < 3; ++a) {
        const double x = blocks.sorted_positions()[s][a];
        const auto lattice = static_cast<std::int64_t>(std::floor(x / static_cast<double>(c)));
        CHECK(surfrec::levelset::floor_div(lattice, B) == bin.coord[a]);
      }
  }
  CHECK(covered == x.size());
  for (std::size_t s = 0; s < x.size(); ++s) CHECK(blocks.sorted_positions()[s] == x[blocks.order()[s]]);
  // The candidates are the bins and their 26 neighbours, unique, in key order (marked in a dense
  // box or sorted, whichever the bins' box allows).
  std::vector<std::uint64_t> keys;
  for (const auto& bin : blocks.bin_ranges())
    for (int d = 0; d < 27; ++d)
      keys.push_back(
          SparseGrid::key({bin.coord[0] + d % 3 - 1, bin.coord[1] + (d / 3) % 3 - 1, bin.coord[2] + d / 9 - 1}));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::uint64_t> candidates;
  for (const auto& coord : blocks.candidates()) candidates.push_back(SparseGrid::key(coord));
  CHECK(candidates == keys);
  // surrounded() (through the bins' index) against the list of bins: all 27 around occupied.
  std::vector<std::uint64_t> bins;
  for (const auto& bin : blocks.bin_ranges()) bins.push_back(SparseGrid::key(bin.coord));
  std::sort(bins.begin(), bins.end());
  for (const auto& coord : blocks.candidates()) {
    bool all = true;
    for (int d = 0; d < 27; ++d)
      all = all && std::binary_search(
                       bins.begin(), bins.end(),
                       SparseGrid::key({coord[0] + d % 3 - 1, coord[1] + (d / 3) % 3 - 1, coord[2] + d / 9 - 1}));
    CHECK(blocks.surrounded(coord) == all);
  }
}

}  // namespace

TEST_CASE("particle_blocks: sorted by block, input order within, dense and sparse boxes alike") {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  const float c = 0.02f, support = 0.08f;
  SUBCASE("a dense box (counted)") {
    std::vector<Vec3f> x(20000);
    for (auto& p : x) p = {unit(random), 0.5f * unit(random), 0.25f * unit(random)};
    check_sorted(x, c, support);
  }
  SUBCASE("duplicates and particles on block boundaries") {
    std::vector<Vec3f> x;
    for (int i = 0; i < 5000; ++i) {
      const float on_boundary = static_cast<float>(i % 9 - 4) * 8 * c;
      x.push_back({on_boundary, on_boundary * 0.5f, 0.0f});
      x.push_back({on_boundary, on_boundary * 0.5f, 0.0f});
    }
    check_sorted(x, c, support);
  }
  SUBCASE("two clusters far apart (the box is too sparse to count: radix over keys)") {
    std::vector<Vec3f> x(6000);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const float offset = i % 2 ? 500.0f : -300.0f;
      x[i] = {offset + 0.1f * unit(random), 0.1f * unit(random), offset * 0.5f + 0.1f * unit(random)};
    }
    check_sorted(x, c, support);
  }
  SUBCASE("one particle") {
    check_sorted({{0.3f, -0.2f, 0.1f}}, c, support);
  }
}
