#include "proof_targets.hpp"

#include <algorithm>
#include <array>
#include <unordered_set>

#include "block_index.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::levelset::detail {

namespace {
// blocks_worth_proving() on sets of block keys: the same erosion and dilation, for frames whose
// blocks are spread too thinly for a dense grid.
std::vector<std::uint32_t> worth_proving_sparse(const ParticleBlocks& blocks, const std::vector<char>& surrounded) {
  const auto& candidates = blocks.candidates();
  std::unordered_set<std::uint64_t> set;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (surrounded[i]) set.insert(SparseGrid::key(candidates[i]));
  auto shifted = [](std::uint64_t key, int axis, int d) {
    BlockCoord c = SparseGrid::coord_from_key(key);
    c[static_cast<std::size_t>(axis)] += d;
    return SparseGrid::key(c);
  };
  for (int axis = 0; axis < 3; ++axis) {  // erosion: b stays if b − 1 … b + 2 are all in
    std::unordered_set<std::uint64_t> kept;
    for (std::uint64_t k : set) {
      bool all = true;
      for (int d = -1; d <= 2 && all; ++d) all = set.count(shifted(k, axis, d)) != 0;
      if (all) kept.insert(k);
    }
    set = std::move(kept);
  }
  for (int axis = 0; axis < 3; ++axis) {  // dilation: x is in if some b with x ∈ b − 1 … b + 2 is
    std::unordered_set<std::uint64_t> grown = set;
    for (std::uint64_t k : set)
      for (int d = -1; d <= 2; ++d) grown.insert(shifted(k, axis, d));
    set = std::move(grown);
  }
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < candidates.size(); ++i)
    if (set.count(SparseGrid::key(candidates[i])) || !surrounded[i]) out.push_back(i);
  return out;
}
}  // namespace

std::vector<char> surrounded_blocks(const ParticleBlocks& blocks) {
  const auto& candidates = blocks.candidates();
  std::vector<char> out(candidates.size(), 0);
#pragma omp parallel for schedule(static, 1024)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(candidates.size()); ++i)
    out[static_cast<std::size_t>(i)] = blocks.surrounded(candidates[static_cast<std::size_t>(i)]) ? 1 : 0;
  return out;
}

std::vector<std::uint32_t> blocks_worth_proving(const ParticleBlocks& blocks, const std::vector<char>& surrounded) {
  const auto& candidates = blocks.candidates();
  std::vector<std::uint32_t> out;
  if (candidates.empty()) return out;
  constexpr std::int64_t kMargin = 2;  // the erosion reads b − 1 … b + 2, the dilation b − 2 … b + 1
  std::array<std::int64_t, 3> lo{}, dims{};
  double cells = 1;
  for (std::size_t a = 0; a < 3; ++a) {
    std::int64_t low = candidates[0][a], high = low;
    for (const auto& c : candidates)
      low = std::min<std::int64_t>(low, c[a]), high = std::max<std::int64_t>(high, c[a]);
    lo[a] = low - kMargin;
    dims[a] = high - low + 1 + 2 * kMargin;
    cells *= static_cast<double>(dims[a]);
  }
  if (!dense_box_pays(cells, candidates.size())) return worth_proving_sparse(blocks, surrounded);
  const std::array<std::int64_t, 3> stride{1, dims[0], dims[0] * dims[1]};
  auto at = [&](const BlockCoord& c) {
    return static_cast<std::size_t>((c[0] - lo[0]) * stride[0] + (c[1] - lo[1]) * stride[1] +
                                    (c[2] - lo[2]) * stride[2]);
  };
  std::vector<char> set(static_cast<std::size_t>(cells), 0), next(set.size(), 0);
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (surrounded[i]) set[at(candidates[i])] = 1;
  // One pass along `axis`: next[x] = AND (or OR) of set[x + d·e] for d in [from, to] (outside
  // the box: 0), line by line along the axis.
  auto pass = [&](std::size_t axis, int from, int to, bool all) {
    const std::size_t u = (axis + 1) % 3, v = (axis + 2) % 3;
    const std::int64_t n = dims[axis], step = stride[axis];
    for (std::int64_t j = 0; j < dims[v]; ++j)
      for (std::int64_t i = 0; i < dims[u]; ++i) {
        const std::int64_t line = i * stride[u] + j * stride[v];
        for (std::int64_t k = 0; k < n; ++k) {
          bool result = all;
          for (int d = from; d <= to && result == all; ++d)
            result = k + d >= 0 && k + d < n && set[static_cast<std::size_t>(line + (k + d) * step)];
          next[static_cast<std::size_t>(line + k * step)] = result ? 1 : 0;
        }
      }
    set.swap(next);
  };
  for (std::size_t axis = 0; axis < 3; ++axis) pass(axis, -1, 2, true);   // erosion: b − 1 … b + 2 all in
  for (std::size_t axis = 0; axis < 3; ++axis) pass(axis, -2, 1, false);  // dilation: some of x − 2 … x + 1 in
  for (std::uint32_t i = 0; i < candidates.size(); ++i)
    if (set[at(candidates[i])] || !surrounded[i]) out.push_back(i);
  return out;
}

bool exact_rows(int B, std::uint32_t exact, std::uint64_t* rows) {
  const std::uint64_t all = B == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << B) - 1;
  const std::uint64_t band[3] = {0x3, all, std::uint64_t{0x3} << (B - 2)};  // d = −1, 0, +1
  for (int d = 0; d < 27; ++d) {
    if (!((exact >> d) & 1) || d == 13) continue;
    const int dy = (d / 3) % 3, dz = d / 9;  // 0, 1, 2 for −1, 0, +1
    for (int z = 0; z < B; ++z)
      if ((band[dz] >> z) & 1) rows[z] |= band[dy];
  }
  return std::all_of(rows, rows + B, [&](std::uint64_t r) { return r == all; });
}

}  // namespace surfrec::levelset::detail
