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

constexpr const char* kHint = "use a larger cube_size or raise memory_budget_mb";

// Sorts (block key, particle) pairs; the keys of particles too far out are flagged.
std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed_by_block(std::span<const Vec3f> positions, float cube_size,
                                                                     int block_size) {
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
  std::sort(keyed.begin(), keyed.end());
  return keyed;
}

}  // namespace

ParticleBlocks::ParticleBlocks(std::span<const Vec3f> positions, float cube_size, float support, int block_size,
                               MemoryBudget* budget, Context& ctx)
    : block_size_(block_size), cube_size_(cube_size), support_(support) {
  if (!(cube_size > 0) || !(support > 0)) throw InvalidInput("cube size and kernel support must be positive");
  if (static_cast<double>(support) / cube_size > 64.0)
    throw InvalidInput("the kernel support is " + std::to_string(support / cube_size) +
                       " cube sizes; at most 64 are supported (increase cube_size)");
  const std::size_t n = positions.size();
  {
    MemoryBudget::Reservation sorting;
    if (budget) sorting = budget->reserve(n * 16, "sorting the particles into blocks", kHint);
    auto keyed = keyed_by_block(positions, cube_size, block_size);
    ctx.throw_if_cancelled();
    std::vector<BlockCoord> homes;
    for (std::size_t s = 0; s < n;) {
      std::size_t e = s;
      while (e < n && keyed[e].first == keyed[s].first) ++e;
      bins_.emplace(keyed[s].first, std::make_pair(static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(e)));
      homes.push_back(SparseGrid::coord_from_key(keyed[s].first));
      s = e;
    }
    order_.resize(n);
    for (std::size_t s = 0; s < n; ++s) order_[s] = keyed[s].second;
    std::vector<std::uint64_t> candidate_keys;
    candidate_keys.reserve(homes.size() * 27);
    for (const auto& h : homes)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) candidate_keys.push_back(SparseGrid::key({h[0] + dx, h[1] + dy, h[2] + dz}));
    std::sort(candidate_keys.begin(), candidate_keys.end());
    candidate_keys.erase(std::unique(candidate_keys.begin(), candidate_keys.end()), candidate_keys.end());
    candidates_.reserve(candidate_keys.size());
    for (std::uint64_t k : candidate_keys) candidates_.push_back(SparseGrid::coord_from_key(k));
  }
  if (budget) held_ = budget->reserve(memory_bytes() + n * sizeof(Vec3f), "the particles sorted into blocks", kHint);
  sorted_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::int64_t si = 0; si < static_cast<std::int64_t>(n); ++si)
    sorted_[static_cast<std::size_t>(si)] = positions[order_[static_cast<std::size_t>(si)]];
}

}  // namespace surfrec::levelset::detail
