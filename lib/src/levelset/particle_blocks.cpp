#include "particle_blocks.hpp"

#include <algorithm>
#include <string>

#include "surfrec/core/error.hpp"

namespace surfrec::levelset::detail {

int block_size_for(float support, float cube_size) {
  const double reach = std::ceil(static_cast<double>(support) / cube_size);
  return static_cast<int>(std::clamp(reach, 8.0, 64.0));
}

namespace {
std::string megabytes(std::uint64_t bytes) {
  return std::to_string((bytes + (1u << 19)) >> 20) + " MB";
}
}  // namespace

ParticleBlocks::ParticleBlocks(std::span<const Vec3f> positions, float cube_size, float support, int block_size,
                               std::uint64_t memory_budget_bytes, std::size_t bytes_per_point, Context& ctx)
    : block_size_(block_size), cube_size_(cube_size), support_(support) {
  if (!(cube_size > 0) || !(support > 0)) throw InvalidInput("cube size and kernel support must be positive");
  if (static_cast<double>(support) / cube_size > 64.0)
    throw InvalidInput("the kernel support is " + std::to_string(support / cube_size) +
                       " cube sizes; at most 64 are supported (increase cube_size)");
  const std::size_t n = positions.size();
  const double limit = static_cast<double>(SparseGrid::max_block_coordinate - 2) * block_size;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  bool out_of_range = false;
#pragma omp parallel for schedule(static)
  for (std::int64_t p = 0; p < static_cast<std::int64_t>(n); ++p) {
    BlockCoord b{};
    for (int a = 0; a < 3; ++a) {
      const double lattice = std::floor(positions[static_cast<std::size_t>(p)][a] / static_cast<double>(cube_size));
      if (!(std::abs(lattice) < limit)) {
        out_of_range = true;
        b[a] = 0;
      } else {
        b[a] = static_cast<std::int32_t>(floor_div(static_cast<std::int64_t>(lattice), block_size));
      }
    }
    keyed[static_cast<std::size_t>(p)] = {SparseGrid::key(b), static_cast<std::uint32_t>(p)};
  }
  if (out_of_range)
    throw InvalidInput("particle coordinates are too far from the origin for cube size " + std::to_string(cube_size) +
                       " (more than " + std::to_string(limit) + " cubes); increase cube_size");
  ctx.throw_if_cancelled();
  std::sort(keyed.begin(), keyed.end());
  order_.resize(n);
  sorted_.resize(n);
  ranges_.resize(n);
  const double c = cube_size, H = support;
#pragma omp parallel for schedule(static)
  for (std::int64_t si = 0; si < static_cast<std::int64_t>(n); ++si) {
    const auto s = static_cast<std::size_t>(si);
    order_[s] = keyed[s].second;
    const Vec3f x = positions[keyed[s].second];
    sorted_[s] = x;
    for (int a = 0; a < 3; ++a) {
      ranges_[s][a] = static_cast<std::int32_t>(std::ceil((x[a] - H) / c));
      ranges_[s][3 + a] = static_cast<std::int32_t>(std::floor((x[a] + H) / c));
    }
  }
  std::vector<BlockCoord> homes;
  for (std::size_t s = 0; s < n;) {
    std::size_t e = s;
    while (e < n && keyed[e].first == keyed[s].first) ++e;
    bins_.emplace(keyed[s].first, std::make_pair(static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(e)));
    homes.push_back(SparseGrid::coord_from_key(keyed[s].first));
    s = e;
  }
  std::vector<std::uint64_t> candidate_keys;
  candidate_keys.reserve(homes.size() * 27);
  for (const auto& h : homes)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) candidate_keys.push_back(SparseGrid::key({h[0] + dx, h[1] + dy, h[2] + dz}));
  std::sort(candidate_keys.begin(), candidate_keys.end());
  candidate_keys.erase(std::unique(candidate_keys.begin(), candidate_keys.end()), candidate_keys.end());

  const std::uint64_t points_per_block = static_cast<std::uint64_t>(block_size) * block_size * block_size;
  const std::uint64_t estimate = candidate_keys.size() * points_per_block * bytes_per_point;
  if (estimate > memory_budget_bytes)
    throw InvalidInput("the level-set grid would need up to " + megabytes(estimate) + " (" +
                       std::to_string(candidate_keys.size()) + " blocks of " + std::to_string(block_size) +
                       "^3 points), more than the memory budget of " + megabytes(memory_budget_bytes) +
                       "; use a larger cube_size or raise memory_budget_mb");
  candidates_.reserve(candidate_keys.size());
  for (std::uint64_t k : candidate_keys) candidates_.push_back(SparseGrid::coord_from_key(k));
}

}  // namespace surfrec::levelset::detail
