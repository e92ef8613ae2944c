#include "particle_blocks.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <bit>
#include <climits>
#include <optional>
#include <stdexcept>
#include <string>

#include "../core/cpu.hpp"
#include "../core/parallel.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/level_set.hpp"

namespace surfrec::levelset::detail {

int block_size_for(float support, float cube_size) {
  const double reach = std::ceil(static_cast<double>(support) / cube_size);
  return static_cast<int>(std::clamp(reach, 8.0, 64.0));
}

namespace {

constexpr const char* kHint = "use a larger cube_size or raise memory_budget_mb";

// Sorts `items` by key(item), stably: a radix sort, eleven bits a pass, over the windows of bits
// that differ between keys (a frame's blocks span a few bits of each coordinate: usually three
// passes). For (key, particle) pairs with ascending particles this is the order std::sort gives.
template <class T, class Key>
void radix_sort(std::vector<T>& items, Key key) {
  if (items.size() < 2) return;
  std::uint64_t varying = 0;
  const std::uint64_t first = key(items.front());
  for (const T& item : items) varying |= key(item) ^ first;
  if (!varying) return;
  constexpr int kBits = 11;
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kBits) - 1;
  std::vector<T> other(items.size());
  std::vector<std::size_t> start(kMask + 2);
  for (int shift = std::countr_zero(varying); shift < 64;) {
    std::fill(start.begin(), start.end(), 0);
    for (const T& item : items) ++start[((key(item) >> shift) & kMask) + 1];
    for (std::size_t b = 0; b <= kMask; ++b) start[b + 1] += start[b];
    for (const T& item : items) other[start[(key(item) >> shift) & kMask]++] = item;
    items.swap(other);
    const std::uint64_t rest = shift + kBits < 64 ? varying >> (shift + kBits) : 0;
    if (!rest) break;
    shift += kBits + std::countr_zero(rest);
  }
}

// The particles sorted by block in slab order (z, then y, then x), in input order within a block:
// `order` holds the particle indices, bin b (in ascending slab_key order) is order[starts[b]] …
// order[starts[b + 1] − 1]. Slab order is the order in which the streamed extraction evaluates
// blocks, so the particles it no longer needs are a prefix of the sorted copy.
struct BlockOrder {
  std::vector<std::uint32_t> order;
  std::vector<std::uint64_t> keys;  // slab_key() of each bin
  std::vector<std::uint32_t> starts;
};

// A key whose order is slab order (SparseGrid::key() of the reversed coordinates).
inline std::uint64_t slab_key(const BlockCoord& b) { return SparseGrid::key({b[2], b[1], b[0]}); }
inline BlockCoord coord_from_slab_key(std::uint64_t k) {
  const BlockCoord r = SparseGrid::coord_from_key(k);
  return {r[2], r[1], r[0]};
}

// The block coordinates of the lattice point below x; false if x is too far out (or not finite).
inline bool block_of(const Vec3f& x, double cube_size, int block_size, double limit, BlockCoord& b) {
  bool ok = true;
  for (int a = 0; a < 3; ++a) {
    const double lattice = std::floor(x[a] / cube_size);
    ok = ok && std::abs(lattice) < limit;
    b[a] = ok ? static_cast<std::int32_t>(floor_div(static_cast<std::int64_t>(lattice), block_size)) : 0;
  }
  return ok;
}

// Sorts by block with a counting sort over the blocks of the particles' bounding box, in slab
// order, when that box has at most half as many blocks as there
// are particles: no 16-byte keys, only each particle's block index in the box (4 bytes, so that the
// divisions that find it run once). The chunks of the input are counted and scattered in parallel,
// each into its own offsets, which keeps the input order within a block. Returns nothing when the
// box is too sparse, or when some coordinate is not finite or too far out (the general path then
// reports it).
std::optional<BlockOrder> counting_sort_by_block(std::span<const Vec3f> positions, float cube_size, int block_size,
                                                 double limit) {
  const std::size_t n = positions.size();
  if (n == 0) return std::nullopt;
  const double c = cube_size;
  // The box of blocks from the coordinates' extremes: block_of() is monotone in each coordinate.
  Vec3f lo_x = positions[0], hi_x = positions[0];
  bool finite = true;
#pragma omp parallel
  {
    Vec3f own_lo = positions[0], own_hi = positions[0];
    bool own_finite = true;
#pragma omp for schedule(static) nowait
    for (std::int64_t p = 0; p < static_cast<std::int64_t>(n); ++p) {
      const Vec3f& x = positions[static_cast<std::size_t>(p)];
      for (int a = 0; a < 3; ++a) {
        own_finite = own_finite && std::isfinite(x[a]);
        own_lo[a] = std::min(own_lo[a], x[a]);
        own_hi[a] = std::max(own_hi[a], x[a]);
      }
    }
#pragma omp critical
    {
      finite = finite && own_finite;
      for (int a = 0; a < 3; ++a) {
        lo_x[a] = std::min(lo_x[a], own_lo[a]);
        hi_x[a] = std::max(hi_x[a], own_hi[a]);
      }
    }
  }
  BlockCoord lo{}, hi{};
  if (!finite || !block_of(lo_x, c, block_size, limit, lo) || !block_of(hi_x, c, block_size, limit, hi))
    return std::nullopt;
  const std::array<std::uint64_t, 3> dims{static_cast<std::uint64_t>(hi[0] - lo[0]) + 1,
                                          static_cast<std::uint64_t>(hi[1] - lo[1]) + 1,
                                          static_cast<std::uint64_t>(hi[2] - lo[2]) + 1};
  const double box = static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * static_cast<double>(dims[2]);
  if (box > static_cast<double>(n) / 2) return std::nullopt;
  const auto cells = static_cast<std::size_t>(box);
  // Chunks of the input, as many as threads while their counts stay below a quarter of the input.
  const auto threads = static_cast<std::size_t>(omp_get_max_threads());
  const std::size_t chunks = std::clamp<std::size_t>(n / (4 * std::max<std::size_t>(cells, 1)), 1, threads);
  auto chunk_begin = [&](std::int64_t k) { return n * static_cast<std::size_t>(k) / chunks; };
  std::vector<std::uint32_t> dense(n);                    // each particle's block in the box
  std::vector<std::uint32_t> offsets(chunks * cells, 0);  // counts, then each chunk's next slot per block
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(chunks); ++k) {
    std::uint32_t* count = offsets.data() + static_cast<std::size_t>(k) * cells;
    for (std::size_t p = chunk_begin(k); p < chunk_begin(k + 1); ++p) {
      BlockCoord b;
      block_of(positions[p], c, block_size, limit, b);
      dense[p] = static_cast<std::uint32_t>(
          (static_cast<std::size_t>(b[2] - lo[2]) * dims[1] + static_cast<std::size_t>(b[1] - lo[1])) * dims[0] +
          static_cast<std::size_t>(b[0] - lo[0]));
      ++count[dense[p]];
    }
  }
  BlockOrder out;
  std::uint32_t next = 0;
  for (std::size_t d = 0; d < cells; ++d) {
    const std::uint32_t first = next;
    for (std::size_t k = 0; k < chunks; ++k) {
      const std::uint32_t count = offsets[k * cells + d];
      offsets[k * cells + d] = next;
      next += count;
    }
    if (next == first) continue;
    const auto z = static_cast<std::int32_t>(d / (dims[1] * dims[0]));
    const auto y = static_cast<std::int32_t>(d / dims[0] % dims[1]);
    const auto x = static_cast<std::int32_t>(d % dims[0]);
    out.keys.push_back(slab_key({lo[0] + x, lo[1] + y, lo[2] + z}));
    out.starts.push_back(first);
  }
  out.starts.push_back(next);
  out.order.resize(n);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(chunks); ++k) {
    std::uint32_t* slot = offsets.data() + static_cast<std::size_t>(k) * cells;
    for (std::size_t p = chunk_begin(k); p < chunk_begin(k + 1); ++p)
      out.order[slot[dense[p]]++] = static_cast<std::uint32_t>(p);
  }
  return out;
}

// Sorts (block key, particle) pairs; the keys of particles too far out are flagged.
std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed_by_block(std::span<const Vec3f> positions, float cube_size,
                                                                    int block_size, double limit) {
  const std::size_t n = positions.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  bool out_of_range = false;
#pragma omp parallel for schedule(static) reduction(|| : out_of_range)
  for (std::int64_t p = 0; p < static_cast<std::int64_t>(n); ++p) {
    BlockCoord b{};
    out_of_range = !block_of(positions[static_cast<std::size_t>(p)], cube_size, block_size, limit, b) || out_of_range;
    keyed[static_cast<std::size_t>(p)] = {slab_key(b), static_cast<std::uint32_t>(p)};
  }
  if (out_of_range)
    throw InvalidInput("particle coordinates are too far from the origin for cube size " + std::to_string(cube_size) +
                       " (more than " + std::to_string(limit) + " cubes); increase cube_size");
  radix_sort(keyed, [](const std::pair<std::uint64_t, std::uint32_t>& k) { return k.first; });
  return keyed;
}

// The particles sorted by block (see BlockOrder): by counting where the blocks of their bounding
// box are few, else by a radix sort of (key, particle) pairs (16 bytes a particle).
BlockOrder sort_by_block(std::span<const Vec3f> positions, float cube_size, int block_size) {
  const double limit = static_cast<double>(SparseGrid::max_block_coordinate - 2) * block_size;
  if (std::optional<BlockOrder> counted = counting_sort_by_block(positions, cube_size, block_size, limit))
    return std::move(*counted);
  const auto keyed = keyed_by_block(positions, cube_size, block_size, limit);
  BlockOrder out;
  out.order.resize(keyed.size());
  for (std::size_t s = 0; s < keyed.size(); ++s) {
    out.order[s] = keyed[s].second;
    if (s == 0 || keyed[s].first != keyed[s - 1].first) {
      out.keys.push_back(keyed[s].first);
      out.starts.push_back(static_cast<std::uint32_t>(s));
    }
  }
  out.starts.push_back(static_cast<std::uint32_t>(keyed.size()));
  return out;
}

}  // namespace

namespace {
// Most fine cells per block edge such that every fine cell spans at least the support.
int fine_cells_for(int block_size, double cube_size, double support) {
  for (int m = 4; m > 1; --m)  // m³ ≤ 64 cells: one bit each in SourceRange::cells
    if (static_cast<double>(block_size / m) * cube_size >= support) return m;
  return 1;
}
}  // namespace

ParticleBlocks::ParticleBlocks(std::span<const Vec3f> positions, float cube_size, float support, int block_size,
                               MemoryBudget* budget, Context& ctx, const std::function<void()>& positions_done)
    : block_size_(block_size),
      cube_size_(cube_size),
      support_(support),
      inverse_cube_(1.0 / static_cast<double>(cube_size)),
      fine_(fine_cells_for(block_size, cube_size, support)) {
  if (!(cube_size > 0) || !(support > 0)) throw InvalidInput("cube size and kernel support must be positive");
  if (static_cast<double>(support) / cube_size > max_support_cubes)
    throw InvalidInput("the kernel support is " + std::to_string(support / cube_size) + " cube sizes; at most " +
                       std::to_string(static_cast<int>(max_support_cubes)) + " are supported (increase cube_size)");
  const std::size_t n = positions.size();
  const int m = fine_, cells = m * m * m;
  {
    MemoryBudget::Reservation sorting;
    if (budget) sorting = budget->reserve(n * 16, "sorting the particles into blocks", kHint);
    BlockOrder sorted = sort_by_block(positions, cube_size, block_size);
    sorting.release();  // the sort's keys are gone
    ctx.throw_if_cancelled();
    order_ = std::move(sorted.order);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> ranges;  // per occupied bin
    std::vector<BlockCoord> homes;
    for (std::size_t b = 0; b < sorted.keys.size(); ++b) {
      ranges.emplace_back(sorted.starts[b], sorted.starts[b + 1]);
      homes.push_back(coord_from_slab_key(sorted.keys[b]));
    }
    // The sorted copy first, so that the caller can free the input before the fine-cell lists
    // exist (the input, its copy and the lists at once were a frame's peak on deep pools).
    if (budget)
      held_ = budget->reserve(n * (sizeof(Vec3f) + 2 * sizeof(std::uint32_t) + 1) +
                                  homes.size() * ((cells + 1) * sizeof(std::uint32_t) + sizeof(Bin)),
                              "the particles sorted into blocks", kHint);
    sorted_ = surfrec::detail::PageBuffer<Vec3f>(n);
#pragma omp parallel for schedule(static)
    for (std::int64_t si = 0; si < static_cast<std::int64_t>(n); ++si)
      sorted_[static_cast<std::size_t>(si)] = positions[order_[static_cast<std::size_t>(si)]];
    if (positions_done) positions_done();
    fine_cell_.resize(n);
    fine_order_.resize(n);
    cell_start_.resize(homes.size() * static_cast<std::size_t>(cells + 1));
    bins_.reserve(homes.size());
    for (std::size_t b = 0; b < homes.size(); ++b)
      bins_.push_back(Bin{homes[b], ranges[b].first, ranges[b].second, static_cast<std::uint32_t>(b * (cells + 1))});
    bin_index_ = BlockIndex(homes);
    // Fine cell of each particle (lattice point below it, m per block edge); per bin a counting sort
    // of its particles by fine cell into fine_order_.
    const double c = cube_size;
#pragma omp parallel for schedule(dynamic, 16)
    for (std::int64_t bi = 0; bi < static_cast<std::int64_t>(homes.size()); ++bi) {
      const auto b = static_cast<std::size_t>(bi);
      const auto [first, last] = ranges[b];
      std::uint32_t* start = cell_start_.data() + b * static_cast<std::size_t>(cells + 1);
      std::vector<std::uint32_t> count(static_cast<std::size_t>(cells) + 1, 0);
      for (std::uint32_t s = first; s < last; ++s) {
        const Vec3f x = sorted_[s];
        int f[3];
        for (int a = 0; a < 3; ++a) {
          const auto lattice = static_cast<std::int64_t>(std::floor(x[a] / c));
          const auto local = static_cast<int>(lattice - static_cast<std::int64_t>(homes[b][a]) * block_size);
          f[a] = std::clamp(local, 0, block_size - 1) * m / block_size;
        }
        fine_cell_[s] = static_cast<std::uint8_t>((f[2] * m + f[1]) * m + f[0]);
        ++count[fine_cell_[s] + 1u];
      }
      for (int k = 0; k < cells; ++k) count[static_cast<std::size_t>(k) + 1] += count[static_cast<std::size_t>(k)];
      for (int k = 0; k <= cells; ++k) start[k] = first + count[static_cast<std::size_t>(k)];
      for (std::uint32_t s = first; s < last; ++s) fine_order_[first + count[fine_cell_[s]]++] = s;
    }
    find_candidates(homes);
  }
  if (budget) {  // what is held now, candidates and the bins' index included
    held_.release();
    held_ = budget->reserve(memory_bytes(), "the particles sorted into blocks", kHint);
  }
}

// The bins and their 26 neighbours, unique, in key order (x, then y, then z): marked in a dense box
// where the bins' index is dense, else 27 keys per bin sorted.
void ParticleBlocks::find_candidates(const std::vector<BlockCoord>& homes) {
  if (homes.empty()) return;
  if (bin_index_.dense()) {
    const auto& lo = bin_index_.box_lo();
    const auto& dims = bin_index_.box_dims();
    const std::int64_t nx = dims[0] + 2, ny = dims[1] + 2, nz = dims[2] + 2;  // one more either side
    auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return static_cast<std::size_t>((x * ny + y) * nz + z);
    };
    std::vector<char> marked(static_cast<std::size_t>(nx * ny * nz), 0);
    for (const auto& h : homes) {
      const std::int64_t x = h[0] - lo[0] + 1, y = h[1] - lo[1] + 1, z = h[2] - lo[2] + 1;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          std::fill_n(marked.begin() + static_cast<std::ptrdiff_t>(at(x + dx, y + dy, z - 1)), 3, 1);
    }
    for (std::int64_t x = 0; x < nx; ++x)
      for (std::int64_t y = 0; y < ny; ++y)
        for (std::int64_t z = 0; z < nz; ++z)
          if (marked[at(x, y, z)])
            candidates_.push_back({static_cast<std::int32_t>(x + lo[0] - 1), static_cast<std::int32_t>(y + lo[1] - 1),
                                   static_cast<std::int32_t>(z + lo[2] - 1)});
    return;
  }
  std::vector<std::uint64_t> candidate_keys;
  candidate_keys.reserve(homes.size() * 27);
  for (const auto& h : homes)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) candidate_keys.push_back(SparseGrid::key({h[0] + dx, h[1] + dy, h[2] + dz}));
  radix_sort(candidate_keys, [](std::uint64_t k) { return k; });
  candidate_keys.erase(std::unique(candidate_keys.begin(), candidate_keys.end()), candidate_keys.end());
  candidates_.reserve(candidate_keys.size());
  for (std::uint64_t k : candidate_keys) candidates_.push_back(SparseGrid::coord_from_key(k));
}

int ParticleBlocks::source_ranges(const BlockCoord& block, Ranges& out) const {
  const int m = fine_;
  // Per axis: the last fine layer of the lower neighbour, all of the block, the first of the upper.
  auto lo = [&](int d) { return d < 0 ? m - 1 : 0; };
  auto hi = [&](int d) { return d > 0 ? 0 : m - 1; };
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::uint32_t bin = bin_index_.find({block[0] + dx, block[1] + dy, block[2] + dz});
        if (bin == BlockIndex::npos) continue;
        std::uint64_t mask = 0;
        for (int fz = lo(dz); fz <= hi(dz); ++fz)
          for (int fy = lo(dy); fy <= hi(dy); ++fy)
            for (int fx = lo(dx); fx <= hi(dx); ++fx) mask |= std::uint64_t{1} << ((fz * m + fy) * m + fx);
        out[static_cast<std::size_t>(n++)] = {bins_[bin].first, bins_[bin].last, mask};
      }
  return n;
}

namespace {

constexpr std::size_t kLanes = 8;

// Candidate arrays padded to a multiple of kLanes with a far point (never within the support).
void pad_candidates(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z, std::size_t count) {
  const std::size_t padded = (count + kLanes - 1) / kLanes * kLanes;
  x.resize(padded, 3.0e38f);
  y.resize(padded, 3.0e38f);
  z.resize(padded, 3.0e38f);
}

// Writes to `out`, in candidate order, the squared distances from p of the candidates within the
// support (r² < H²), each computed as squared_norm(x_j − p) is: dx·dx + dy·dy + dz·dz, no fused
// operations. Returns their number. The arrays are padded (pad_candidates); `out` has room for
// count + kLanes values.
std::size_t within_support_scalar(const float* xs, const float* ys, const float* zs, std::size_t count, Vec3f p,
                                  float H2, float* out) {
  std::size_t n = 0;
  for (std::size_t j = 0; j < count; ++j) {
    const float dx = xs[j] - p.x, dy = ys[j] - p.y, dz = zs[j] - p.z;
    const float d2 = dx * dx + dy * dy + dz * dz;
    out[n] = d2;
    n += d2 < H2;  // branch-free: most candidates are outside
  }
  return n;
}

#ifdef SURFREC_AVX2
// Lane indices of the set bits of each 8-bit mask, packed to the front.
struct LeftPack {
  alignas(32) std::int32_t lanes[256][8];
  LeftPack() {
    for (int m = 0; m < 256; ++m) {
      int n = 0;
      for (int b = 0; b < 8; ++b)
        if (m >> b & 1) lanes[m][n++] = b;
      while (n < 8) lanes[m][n++] = 0;
    }
  }
};

__attribute__((target("avx2,popcnt"))) std::size_t within_support_avx2(const float* xs, const float* ys,
                                                                       const float* zs, std::size_t count, Vec3f p,
                                                                       float H2, float* out) {
  static const LeftPack pack;
  const __m256 px = _mm256_set1_ps(p.x), py = _mm256_set1_ps(p.y), pz = _mm256_set1_ps(p.z), h2 = _mm256_set1_ps(H2);
  std::size_t n = 0;
  for (std::size_t j = 0; j < count; j += kLanes) {
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(xs + j), px), dy = _mm256_sub_ps(_mm256_loadu_ps(ys + j), py),
                 dz = _mm256_sub_ps(_mm256_loadu_ps(zs + j), pz);
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
    const unsigned mask = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(d2, h2, _CMP_LT_OQ)));
    if (!mask) continue;
    const __m256i lanes = _mm256_load_si256(reinterpret_cast<const __m256i*>(pack.lanes[mask]));
    _mm256_storeu_ps(out + n, _mm256_permutevar8x32_ps(d2, lanes));
    n += static_cast<std::size_t>(__builtin_popcount(mask));
  }
  return n;
}
#endif

std::size_t within_support(const float* xs, const float* ys, const float* zs, std::size_t count, Vec3f p, float H2,
                           float* out) {
#ifdef SURFREC_AVX2
  if (surfrec::detail::cpu_has_avx2()) return within_support_avx2(xs, ys, zs, count, p, H2, out);
#endif
  return within_support_scalar(xs, ys, zs, count, p, H2, out);
}

// Σ_j W(r_j²) over squared distances within the support, each term in float as
// KernelTable::value_within_support() computes it, summed in double.
double kernel_sum_scalar(const kernels::KernelTable& kernel, const float* d2, std::size_t n) {
  double sum = 0.0;
  for (std::size_t j = 0; j < n; ++j) sum += kernel.value_within_support(d2[j]);
  return sum;
}

#ifdef SURFREC_AVX2
// kernel_sum_scalar with the terms eight at a time: the same float terms, added to the double sum
// one by one in candidate order, so the densities are the scalar ones bit for bit. `d2` has room
// for n + kLanes values.
__attribute__((target("avx2"))) double kernel_sum_avx2(const kernels::KernelTable& kernel, const float* d2,
                                                       std::size_t n) {
  const float* const table = kernel.samples();
  const __m256 inv = _mm256_set1_ps(kernel.inverse_step());
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  float terms[kLanes];  // stored unaligned: MinGW-w64's GCC does not align 32-byte stack variables
  double sum = 0.0;
  for (std::size_t j = 0; j < n; j += kLanes) {
    // Lanes past n hold stale values: 0 there (a valid index); they are not added.
    const __m256i live = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n - j)), lane);
    const __m256 r2 = _mm256_and_ps(_mm256_loadu_ps(d2 + j), _mm256_castsi256_ps(live));
    const __m256 x = _mm256_mul_ps(r2, inv);
    const __m256i i = _mm256_cvttps_epi32(x);
    const __m256 t = _mm256_sub_ps(x, _mm256_cvtepi32_ps(i));
    const __m256 a = _mm256_i32gather_ps(table, i, 4), b = _mm256_i32gather_ps(table + 1, i, 4);
    _mm256_storeu_ps(terms, _mm256_add_ps(a, _mm256_mul_ps(t, _mm256_sub_ps(b, a))));
    const std::size_t live_lanes = std::min(kLanes, n - j);
    for (std::size_t l = 0; l < live_lanes; ++l) sum += terms[l];
  }
  return sum;
}
#endif

double kernel_sum(const kernels::KernelTable& kernel, const float* d2, std::size_t n) {
#ifdef SURFREC_AVX2
  if (surfrec::detail::cpu_has_avx2()) return kernel_sum_avx2(kernel, d2, n);
#endif
  return kernel_sum_scalar(kernel, d2, n);
}

}  // namespace

void ParticleBlocks::densities(const kernels::KernelTable& kernel, std::span<float> out, Context& ctx) const {
  const int m = fine_, cells = m * m * m;
  if (out.size() != sorted_.size()) throw std::logic_error("ParticleBlocks::densities: one value per particle");
  std::fill(out.begin(), out.end(), 0.0f);
  std::vector<BlockCoord> homes;
  homes.reserve(bins_.size());
  std::vector<std::uint32_t> offsets;
  offsets.reserve(bins_.size());
  for (const Bin& bin : bins_) {
    homes.push_back(bin.coord);
    offsets.push_back(bin.cells);
  }
  const float H2 = kernel.support_squared();
  ctx.begin_stage("densities", homes.size());
  // Per fine cell, the positions of the 27 cells around it are copied into contiguous x, y, z
  // arrays once; each particle of the cell then computes its squared distances to all of them in a
  // loop the compiler vectorises, and adds the kernel for those within the support.
  struct Scratch {
    std::vector<float> x, y, z, d2;
  };
  surfrec::detail::parallel_for(
      static_cast<std::int64_t>(homes.size()), ctx, [] { return Scratch(); },
      [&](Scratch& scratch, std::int64_t bi) {
        const auto b = static_cast<std::size_t>(bi);
        const BlockCoord home = homes[b];
        const std::uint32_t* around[27];  // the fine-cell starts of the 27 bins around, or nullptr
        for (int d = 0; d < 27; ++d)
          around[d] = cells_of({home[0] + d % 3 - 1, home[1] + (d / 3) % 3 - 1, home[2] + d / 9 - 1});
        const std::uint32_t* own = cell_start_.data() + offsets[b];
        std::pair<std::uint32_t, std::uint32_t> ranges[27];
        for (int cell = 0; cell < cells; ++cell) {
          if (own[cell] == own[cell + 1]) continue;
          const int f[3] = {cell % m, (cell / m) % m, cell / (m * m)};
          int n = 0;
          for (int gz = f[2] - 1; gz <= f[2] + 1; ++gz)
            for (int gy = f[1] - 1; gy <= f[1] + 1; ++gy)
              for (int gx = f[0] - 1; gx <= f[0] + 1; ++gx) {
                const int bx = gx < 0 ? -1 : (gx >= m ? 1 : 0), by = gy < 0 ? -1 : (gy >= m ? 1 : 0),
                          bz = gz < 0 ? -1 : (gz >= m ? 1 : 0);
                const std::uint32_t* start = around[(bz + 1) * 9 + (by + 1) * 3 + bx + 1];
                if (!start) continue;
                const int local = ((gz - bz * m) * m + (gy - by * m)) * m + (gx - bx * m);
                if (start[local] < start[local + 1]) ranges[n++] = {start[local], start[local + 1]};
              }
          std::size_t count = 0;
          for (int r = 0; r < n; ++r) count += ranges[r].second - ranges[r].first;
          scratch.x.resize(count);
          scratch.y.resize(count);
          scratch.z.resize(count);
          scratch.d2.resize(count);
          std::size_t at = 0;
          for (int r = 0; r < n; ++r)
            for (std::uint32_t l = ranges[r].first; l < ranges[r].second; ++l, ++at) {
              const Vec3f q = sorted_[fine_order_[l]];
              scratch.x[at] = q.x;
              scratch.y[at] = q.y;
              scratch.z[at] = q.z;
            }
          pad_candidates(scratch.x, scratch.y, scratch.z, count);
          scratch.d2.resize(count + kLanes);
          const float* xs = scratch.x.data();
          const float* ys = scratch.y.data();
          const float* zs = scratch.z.data();
          float* d2 = scratch.d2.data();
          for (std::uint32_t k = own[cell]; k < own[cell + 1]; ++k) {
            const std::uint32_t i = fine_order_[k];
            const Vec3f p = sorted_[i];
            // The squared distances within the support, in candidate order.
            const std::size_t within = within_support(xs, ys, zs, count, p, H2, d2);
            out[i] = static_cast<float>(kernel_sum(kernel, d2, within));
          }
        }
      },
      4);
}

double ParticleBlocks::estimated_mean_neighbors() const {
  // Σ_i (particles in the 27 fine cells around i) × (support sphere / 27 fine cells) / n, with the
  // fine cells' nominal edge.
  const int m = fine_, cells = m * m * m;
  const double edge = static_cast<double>(block_size_) * cube_size_ / m;
  const double fraction =
      std::min(1.0, 4.18879 * std::pow(static_cast<double>(support_), 3) / (27 * edge * edge * edge));
  double pairs = 0;
  for (const Bin& bin : bins_) {
    const std::uint32_t* own = cell_start_.data() + bin.cells;
    for (int cell = 0; cell < cells; ++cell) {
      const double count = own[cell + 1] - own[cell];
      if (count == 0) continue;
      // The bin's own 27-neighbourhood total, spread over its cells: cheap and good enough.
      pairs += count * count * 27;
    }
  }
  return sorted_.empty() ? 0 : pairs * fraction / static_cast<double>(sorted_.size());
}

}  // namespace surfrec::levelset::detail
