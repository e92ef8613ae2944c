// The SPH level set of spec eq. 12: Φ(x) = Σ_j W(x − x_j; h)/ρ_j − c, splatted particle → grid.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "../builtins.hpp"
#include "../core/cpu.hpp"
#include "../core/parallel.hpp"
#include "../kernels/value_pairs.hpp"
#include "block_index.hpp"
#include "interior_bound.hpp"
#include "proof_targets.hpp"
#include "particle_blocks.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/density.hpp"

namespace surfrec::levelset {
namespace {

// The kernel table as the splat loops read it. Their rows are branch-free: a point outside the
// support adds exactly 0 (its sample position is clamped into the table and its term masked), so
// the sums equal those of adding only the points within the support, in the same order, bit for bit.
struct RowSplat {
  const float* table;
  const float* pairs;  // (T[j], T[j + 1] − T[j]) for each j: one 64-bit gather per point
  float inverse_step;
  float last_position;  // the largest sample position below n − 1
  float support_squared;
};

#ifdef SURFREC_AVX2
// Lanes whose q lies within 1e-9·(1 + |q|) of an integer (as ParticleBlocks::ceil_of_quotient tests).
__attribute__((target("avx2"))) inline __m256d near_integer(__m256d q) {
  const __m256d one = _mm256_set1_pd(1.0), sign_mask = _mm256_set1_pd(-0.0);
  const __m256d f = _mm256_sub_pd(q, _mm256_floor_pd(q));
  const __m256d tolerance = _mm256_mul_pd(_mm256_set1_pd(1e-9), _mm256_add_pd(one, _mm256_andnot_pd(sign_mask, q)));
  return _mm256_or_pd(_mm256_cmp_pd(f, tolerance, _CMP_LT_OQ),
                      _mm256_cmp_pd(f, _mm256_sub_pd(one, tolerance), _CMP_GT_OQ));
}

// ParticleBlocks::support_box() for one particle, its three axes at once: the same boxes and the
// same distances bit for bit (the same double operations, rounded to float the same way). Where a
// box edge's quotient lies within rounding of an integer, support_box() decides.
__attribute__((target("avx2"))) inline bool support_box_avx2(const detail::ParticleBlocks& blocks,
                                                             const BlockCoord& coord, std::uint32_t p,
                                                             detail::ParticleBlocks::SupportBox& box) {
  const int B = blocks.block_size();
  const double c = blocks.cube_size();
  const Vec3f x = blocks.sorted_positions()[p];
  const __m256d xv = _mm256_cvtps_pd(_mm_setr_ps(x[0], x[1], x[2], 0.0f));
  const __m256d H = _mm256_set1_pd(static_cast<double>(blocks.support())), inverse = _mm256_set1_pd(1.0 / c);
  const __m256d q_lo = _mm256_mul_pd(_mm256_sub_pd(xv, H), inverse),
                q_hi = _mm256_mul_pd(_mm256_add_pd(xv, H), inverse);
  // Near an integer (|fraction| within 1e-9·(1 + |q|)): the division decides, as in support_box().
  if (_mm256_movemask_pd(_mm256_or_pd(near_integer(q_lo), near_integer(q_hi))) & 7)
    return blocks.support_box(coord, p, box);
  const __m128i base = _mm_setr_epi32(coord[0] * B, coord[1] * B, coord[2] * B, 0);
  const __m128i lo = _mm_max_epi32(_mm_sub_epi32(_mm256_cvtpd_epi32(_mm256_ceil_pd(q_lo)), base), _mm_setzero_si128());
  const __m128i hi =
      _mm_min_epi32(_mm_sub_epi32(_mm256_cvtpd_epi32(_mm256_floor_pd(q_hi)), base), _mm_set1_epi32(B - 1));
  const __m128i n = _mm_add_epi32(_mm_sub_epi32(hi, lo), _mm_set1_epi32(1));
  if (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(_mm_set1_epi32(1), n))) & 7) return false;  // some n ≤ 0
  alignas(16) std::int32_t lo_a[4], n_a[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lo_a), lo);
  _mm_store_si128(reinterpret_cast<__m128i*>(n_a), n);
  const float H2 = blocks.support() * blocks.support();
  const __m256d cv = _mm256_set1_pd(c), step = _mm256_setr_pd(0, 1, 2, 3), four = _mm256_set1_pd(4);
  float* const out[3] = {box.dx2, box.dy2, box.dz2};
  float nearest[3];
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = lo_a[a];
    box.n[a] = n_a[a];
    __m256d point = _mm256_add_pd(_mm256_set1_pd(static_cast<double>(coord[a]) * B + lo_a[a]), step);  // base + i
    const __m256d xa = _mm256_set1_pd(static_cast<double>(x[a]));
    __m128 smallest = _mm_set1_ps(H2);
    for (int i = 0; i < n_a[a]; i += 4, point = _mm256_add_pd(point, four)) {
      const __m128 d = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_mul_pd(point, cv), xa));
      const __m128 d2 = _mm_mul_ps(d, d);
      _mm_storeu_ps(out[a] + i, d2);
      const __m128 live = _mm_castsi128_ps(_mm_cmpgt_epi32(_mm_set1_epi32(n_a[a] - i), _mm_setr_epi32(0, 1, 2, 3)));
      smallest = _mm_min_ps(smallest, _mm_blendv_ps(_mm_set1_ps(H2), d2, live));
    }
    smallest = _mm_min_ps(smallest, _mm_movehl_ps(smallest, smallest));
    smallest = _mm_min_ss(smallest, _mm_shuffle_ps(smallest, smallest, 1));
    nearest[a] = _mm_cvtss_f32(smallest);
  }
  for (int i = box.n[0]; i < box.n[0] + 8; ++i) box.dx2[i] = H2;
  box.nearest_dx2 = nearest[0];
  box.reached = nearest[0] + (nearest[1] + nearest[2]) < H2;
  return true;
}

// splat_block_scalar with AVX2, eight points of a row at a time (gathers from the table): the same
// operations, no fused multiply-add, so the same bits. The whole loop lives in this
// one function so that nothing AVX2 is called across a function boundary.
__attribute__((target("avx2"))) bool splat_block_avx2(const detail::ParticleBlocks& blocks, const BlockCoord& coord,
                                                      std::span<const float> volumes, const RowSplat& k,
                                                      const std::uint64_t* rows, float* out) {
  detail::ParticleBlocks::Ranges ranges;
  const int n_ranges = blocks.source_ranges(coord, ranges);
  const int B = blocks.block_size();
  const __m256 inv = _mm256_set1_ps(k.inverse_step), last = _mm256_set1_ps(k.last_position),
               h2 = _mm256_set1_ps(k.support_squared);
  detail::ParticleBlocks::SupportBox box;
  bool reached = false;
  for (int r = 0; r < n_ranges; ++r)
    for (std::uint32_t p = ranges[static_cast<std::size_t>(r)].first; p < ranges[static_cast<std::size_t>(r)].last;
         ++p) {
      if (!blocks.reaches(ranges[static_cast<std::size_t>(r)], p) || !support_box_avx2(blocks, coord, p, box)) continue;
      if (!box.reached) continue;
      reached = true;
      const __m256 v = _mm256_set1_ps(volumes[p]);
      const float nearest_x = box.nearest_dx2;
      for (int z = 0; z < box.n[2]; ++z) {
        // The rows of this plane that the support reaches in x: nearest_x + dyz < H². dy2 falls then
        // rises along y and float addition is monotone, so they are one run of y; every point of
        // the rows outside it has r2 ≥ nearest_x + dyz ≥ H² and would add exactly 0.
        const float dz2 = box.dz2[z];
        int first = 0, end = box.n[1];
        while (first < end && !(nearest_x + (box.dy2[first] + dz2) < k.support_squared)) ++first;
        while (end > first && !(nearest_x + (box.dy2[end - 1] + dz2) < k.support_squared)) --end;
        for (int y = first; y < end; ++y) {
          const float dyz = box.dy2[y] + dz2;
          if (rows && !((rows[box.lo[2] + z] >> (box.lo[1] + y)) & 1)) continue;
          float* const o = out + ((box.lo[2] + z) * B + box.lo[1] + y) * B + box.lo[0];
          const __m256 yz = _mm256_set1_ps(dyz);
          for (int i = 0; i < box.n[0]; i += 8) {  // writes past the row add 0 (dx2 is padded with H²)
            const __m256 r2 = _mm256_add_ps(_mm256_loadu_ps(box.dx2 + i), yz);
            const __m256 x = _mm256_min_ps(_mm256_mul_ps(r2, inv), last);
            const __m256i j = _mm256_cvttps_epi32(x);
            const __m256 t = _mm256_sub_ps(x, _mm256_cvtepi32_ps(j));
            __m256 a, d;  // T[j] and T[j + 1] − T[j]
            kernels::detail::gather_value_pairs(k.pairs, j, a, d);
            const __m256 w = _mm256_add_ps(a, _mm256_mul_ps(t, d));
            const __m256 term = _mm256_and_ps(_mm256_mul_ps(v, w), _mm256_cmp_ps(r2, h2, _CMP_LT_OQ));
            _mm256_storeu_ps(o + i, _mm256_add_ps(_mm256_loadu_ps(o + i), term));
          }
        }
      }
    }
  return reached;
}

#endif

// Fills one block's values (zeroed, with at least 8 floats of padding) from the particles around
// it; returns false if none reached it.
// `rows`, if not null, says which rows to fill: bit y of rows[z] (the others are left as they are).
using SplatBlock = bool (*)(const detail::ParticleBlocks&, const BlockCoord&, std::span<const float>,
                            const RowSplat&, const std::uint64_t* rows, float*);

bool splat_block_scalar(const detail::ParticleBlocks& blocks, const BlockCoord& coord,
                        std::span<const float> volumes, const RowSplat& k, const std::uint64_t* rows, float* out) {
  bool reached = false;
  const int B = blocks.block_size();
  blocks.for_each_source_particle(coord, [&](std::uint32_t p) {
    {
      const float v = volumes[p];
      reached |= blocks.for_each_row_in_support(coord, p, [&](int row, const float* dx2, int n, float dyz) {
        if (rows && !((rows[row / (B * B)] >> ((row / B) % B)) & 1)) return;
        float* const o = out + row;
        for (int i = 0; i < n; ++i) {
          const float r2 = dx2[i] + dyz;
          const float x = std::min(r2 * k.inverse_step, k.last_position);
          const auto j = static_cast<std::int32_t>(x);
          const float t = x - static_cast<float>(j);
          const float w = k.table[j] + t * (k.table[j + 1] - k.table[j]);
          o[i] += r2 < k.support_squared ? v * w : 0.0f;
        }
      });
    }
  });
  return reached;
}

// The AVX2 block function where it is compiled and the processor has AVX2, else the scalar one.
SplatBlock choose_splat_block(bool simd) {
#ifdef SURFREC_AVX2
  if (simd && surfrec::detail::cpu_has_avx2()) return splat_block_avx2;
#else
  (void)simd;
#endif
  return splat_block_scalar;
}

// The SPH level set as a Field: particles binned, densities and volumes computed, blocks classified
// up front; samples splatted when the extractor asks for a block.
class SphField final : public Field {
 public:
  /// `volumes` per sorted particle of `blocks`; `held` reserves them.
  SphField(const LevelSetInput& input, detail::ParticleBlocks blocks, surfrec::detail::PageBuffer<float> volumes,
           MemoryBudget::Reservation held, bool simd, bool skip, Context& ctx)
      : blocks_(std::move(blocks)),
        iso_(input.iso_value),
        table_pairs_(kernels::detail::value_pairs(*input.kernel)),
        row_splat_{input.kernel->samples(), table_pairs_.data(), input.kernel->inverse_step(),
                   std::nextafter(static_cast<float>(input.kernel->size() - 1), 0.0f),
                   input.kernel->support() * input.kernel->support()},
        splat_block_(choose_splat_block(simd)),
        simd_(simd),
        single_pass_(input.single_pass),
        volumes_(std::move(volumes)),
        held_(std::move(held)) {
    signs_.assign(blocks_.candidates().size(), Sign::unknown);
    stats_.blocks = signs_.size();
    if (input.budget || skip) find_surrounded();  // what both of these read
    if (input.budget) check_mesh_fits(*input.budget);
    if (skip) classify(*input.kernel, ctx);
  }

  float cube_size() const override { return blocks_.cube_size(); }
  int block_size() const override { return blocks_.block_size(); }
  float background() const override { return -iso_; }
  const std::vector<BlockCoord>& blocks() const override { return blocks_.candidates(); }
  Sign sign(std::size_t index) const override { return signs_[index]; }
  void evaluate(std::size_t index, float* out) const override { splat(index, nullptr, out); }
  // The particles below slab z − 1 reach no block at or above z: their positions and volumes go.
  void release_below(std::int32_t z) const override {
    if (!single_pass_ || z <= released_below_) return;
    released_below_ = z;
    const std::uint32_t first = released_particles_, last = blocks_.first_particle_from_slab(z - 1);
    // Steps of 256 KB of positions: only single frames give pages back (EarlyRelease::pages), so
    // no later frame pays for them, and the last step's remainder is what stays at the peak.
    if (last <= first || (last - first) * sizeof(Vec3f) < (std::size_t{256} << 10)) return;
    // From a page before the last step's end: the page across that end is whole now.
    const std::uint32_t from = first > 1024 ? first - 1024 : 0;
    blocks_.discard_sorted(from, last);
    volumes_.discard(from, last);
    released_particles_ = last;
  }
  // Only the rows (y, z) that hold a sample within two steps of a flagged neighbour are splatted.
  void evaluate_near(std::size_t index, std::uint32_t exact, float* out) const override {
    std::uint64_t rows[64] = {};
    const bool every_row = detail::exact_rows(block_size(), exact, rows);
    splat(index, every_row ? nullptr : rows, out);
  }
  std::uint64_t memory_bytes() const override {
    return blocks_.memory_bytes() + volumes_.size() * sizeof(float) + signs_.capacity();
  }
  FieldStats stats() const override {
    FieldStats s = stats_;
    s.released_particles = released_particles_;
    return s;
  }
  std::vector<float> particle_densities() const override {
    if (blocks_.order().size() != volumes_.size() || released_particles_ > 0) return {};  // released: nobody asks
    std::vector<float> rho(volumes_.size());
    for (std::size_t s = 0; s < volumes_.size(); ++s) rho[blocks_.order()[s]] = 1.0f / volumes_[s];
    return rho;
  }

 private:
  // Φ of block `index` in the rows `rows` flags (all if null); the other rows are set to 1 in a
  // block proven inside and to the background (< 0) in one proven outside: right in sign, which is
  // all evaluate_near promises for them.
  void splat(std::size_t index, const std::uint64_t* rows, float* out) const {
    if (blocks_.candidates()[index][2] < released_below_)
      throw std::logic_error("sph level set: a block below the released slabs was evaluated");
    const int B = block_size();
    const std::size_t points = static_cast<std::size_t>(B) * B * B;
    std::fill(out, out + points + kPadding, 0.0f);
    splat_block_(blocks_, blocks_.candidates()[index], {volumes_.data(), volumes_.size()}, row_splat_, rows, out);
    if (!rows) {
      for (std::size_t i = 0; i < points; ++i) out[i] -= iso_;
      return;
    }
    const float filler = signs_[index] == Sign::inside ? 1.0f : background();
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y) {
        float* const row = out + static_cast<std::size_t>((z * B + y) * B);
        if ((rows[z] >> y) & 1)
          for (int x = 0; x < B; ++x) row[x] -= iso_;
        else
          std::fill(row, row + B, filler);
      }
  }

  void classify(const kernels::KernelTable& kernel, Context& ctx) {
    const auto start = std::chrono::steady_clock::now();
    const detail::InteriorBound bound(blocks_, {volumes_.data(), volumes_.size()}, kernel, iso_, simd_);
    if (!bound.usable()) return;
    const auto& candidates = blocks_.candidates();
    const std::vector<std::uint32_t> worth = blocks_worth_proving();
    // Inside: blocks with all 27 bins occupied, each gathering its particles (in parallel);
    // outside: the others, one by one (a single pass over their particles each).
    std::vector<std::uint32_t> surrounded, fringe;
    for (std::uint32_t b : worth) (surrounded_[b] ? surrounded : fringe).push_back(b);
    std::vector<BlockCoord> targets;
    for (std::uint32_t b : surrounded) targets.push_back(candidates[b]);
    ctx.begin_stage("classification", 0);
    const std::vector<char> inside = bound.prove_inside(targets, ctx);
    for (std::size_t t = 0; t < surrounded.size(); ++t)
      if (inside[t]) signs_[surrounded[t]] = Sign::inside;
    surfrec::detail::parallel_for(
        static_cast<std::int64_t>(fringe.size()), ctx, [] { return 0; },
        [&](int&, std::int64_t k) {
          const std::uint32_t b = fringe[static_cast<std::size_t>(k)];
          if (bound.proven_outside(candidates[b])) signs_[b] = Sign::outside;
        });
    for (Sign s : signs_) {
      stats_.proven_inside += s == Sign::inside;
      stats_.proven_outside += s == Sign::outside;
    }
    stats_.classification_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // The blocks next to an empty bin straddle the surface; the mesh will hold at least about
  // 0.2 B² vertices (48 bytes each with their normal and two triangles) for each of them. A frame
  // whose mesh cannot fit (a tiny cube size) fails here, before the classification and the splat.
  void check_mesh_fits(const MemoryBudget& budget) const {
    std::uint64_t straddling = 0;
    for (char s : surrounded_) straddling += !s;
    const double B = block_size();
    const auto bytes = static_cast<std::uint64_t>(0.2 * static_cast<double>(straddling) * B * B * 48.0);
    budget.check(bytes, "the surface mesh (at least, from " + std::to_string(straddling) + " blocks at the surface)",
                 "use a larger cube_size or raise memory_budget_mb");
  }

  void find_surrounded() { surrounded_ = detail::surrounded_blocks(blocks_); }
  std::vector<std::uint32_t> blocks_worth_proving() const { return detail::blocks_worth_proving(blocks_, surrounded_); }

  detail::ParticleBlocks blocks_;
  float iso_;
  std::vector<float> table_pairs_;
  RowSplat row_splat_;
  SplatBlock splat_block_;
  bool simd_;                     // the splat's and the proof's AVX2 loops
  bool single_pass_;              // release_below() may give back particles
  surfrec::detail::PageBuffer<float> volumes_;  // per sorted particle; pages given back by release_below()
  // What release_below() gave back: blocks below this slab, particles below this sorted index.
  mutable std::int32_t released_below_ = INT32_MIN;
  mutable std::uint32_t released_particles_ = 0;
  std::vector<Sign> signs_;       // per candidate block
  std::vector<char> surrounded_;  // per candidate block: all 27 bins around it occupied
  MemoryBudget::Reservation held_;
  FieldStats stats_;
};

class SphLevelSet final : public LevelSet {
 public:
  SphLevelSet(bool simd, bool skip, bool densities_from_search)
      : simd_(simd), skip_(skip), densities_from_search_(densities_from_search) {}
  std::string name() const override { return "sph"; }
  bool needs_neighbor_search() const override { return densities_from_search_; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel || (densities_from_search_ && !input.search))
      throw InvalidInput("sph level set: kernel and neighbour search required");
    LevelSetResult result;
    auto clock = std::chrono::steady_clock::now();
    auto lap = [&](const char* stage) {
      const auto now = std::chrono::steady_clock::now();
      result.timings.push_back({stage, std::chrono::duration<double>(now - clock).count()});
      clock = now;
    };
    const float support = input.kernel->support();
    // The densities below read the sorted copy, unless they come from the neighbour search: then
    // the input is freed only after them.
    detail::ParticleBlocks blocks(input.positions, input.cube_size, support,
                                  detail::block_size_for(support, input.cube_size), input.budget, ctx,
                                  densities_from_search_ ? std::function<void()>() : input.positions_done);
    const double neighbors = blocks.estimated_mean_neighbors();
    if (neighbors > kMaxMeanNeighbors)
      throw InvalidInput("the kernel support (radius " + std::to_string(support) + ") holds about " +
                         std::to_string(static_cast<long long>(neighbors)) +
                         " particles on average, where an SPH fluid has 30 to 60: check particle_radius (is it in "
                         "the simulation's length unit?) and smoothing_length");
    lap("sorting");
    const std::size_t n = input.positions.size();
    MemoryBudget::Reservation held;
    if (input.budget) held = input.budget->reserve(n * sizeof(float), "the particle volumes", "raise memory_budget_mb");
    surfrec::detail::PageBuffer<float> volumes(n);  // densities first, per sorted particle
    if (densities_from_search_) {
      const std::vector<float> rho =
          compute_densities(input.positions, *input.search, *input.kernel, ctx, input.budget);
      for (std::size_t s = 0; s < n; ++s) volumes[s] = rho[blocks.order()[s]];
    } else {
      blocks.densities(*input.kernel, {volumes.data(), n}, ctx);
    }
    blocks.release_cell_lists();
    if (densities_from_search_ && input.positions_done) input.positions_done();  // only the sorted copy is read now
    if (!input.densities_wanted) blocks.release_order();
    for (std::size_t s = 0; s < n; ++s) volumes[s] = 1.0f / volumes[s];
    lap("densities");
    result.field =
        std::make_unique<SphField>(input, std::move(blocks), std::move(volumes), std::move(held), simd_, skip_, ctx);
    lap("classification");
    return result;
  }

 private:
  bool simd_, skip_, densities_from_search_;
};

}  // namespace
}  // namespace surfrec::levelset

namespace surfrec::detail {
std::unique_ptr<levelset::LevelSet> make_sph_level_set(config::ParamReader& reader) {
  const bool simd = reader.boolean("simd", true,
                                   "splat eight grid points at a time with AVX2 where the processor has it; the "
                                   "values are the same bit for bit either way");
  const bool skip = reader.boolean("skip_interior", true,
                                   "classify blocks deep inside (or outside) the fluid by a proven bound on Φ "
                                   "instead of evaluating their samples; the mesh is the same bit for bit either way. "
                                   "On deep fluids it saves a quarter to a half of a frame's time "
                                   "(docs/benchmarks.md)");
  const std::string densities = reader.choice(
      "densities", "blocks", {"blocks", "neighbor_search"},
      "how particle densities are found: over the level set's own sorted fine cells (no neighbour lists), or "
      "with the configured neighbor_search (lists in batches; the reference path)");
  // The mesh is the same either way (the densities: the same sums in another order, within float
  // rounding), so none of the three is part of the config hash.
  for (const char* key : {"simd", "skip_interior", "densities"}) reader.mark_output_neutral(key);
  return std::make_unique<levelset::SphLevelSet>(simd, skip, densities == "neighbor_search");
}
}  // namespace surfrec::detail
