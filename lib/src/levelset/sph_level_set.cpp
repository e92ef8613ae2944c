// The SPH level set of spec eq. 12: Φ(x) = Σ_j W(x − x_j; h)/ρ_j − c, splatted particle → grid.
#include <algorithm>
#include <chrono>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include "../builtins.hpp"
#include "particle_blocks.hpp"
#include "interior_bound.hpp"
#include "../core/parallel.hpp"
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
  float inverse_step;
  float last_position;  // the largest sample position below n − 1
  float support_squared;
};

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define SURFREC_SPLAT_AVX2 1
// splat_block_scalar with AVX2, eight points of a row at a time (gathers from the table): the same
// operations, no fused multiply-add, so the same bits. The whole loop lives in this
// one function so that nothing AVX2 is called across a function boundary.
__attribute__((target("avx2"))) bool splat_block_avx2(const detail::ParticleBlocks& blocks, const BlockCoord& coord,
                                                      const std::vector<float>& volumes, const RowSplat& k, float* out) {
  std::array<std::pair<std::uint32_t, std::uint32_t>, 27> ranges;
  const int n_ranges = blocks.source_ranges(coord, ranges);
  const int B = blocks.block_size();
  const __m256 inv = _mm256_set1_ps(k.inverse_step), last = _mm256_set1_ps(k.last_position),
               h2 = _mm256_set1_ps(k.support_squared);
  detail::ParticleBlocks::SupportBox box;
  bool reached = false;
  for (int r = 0; r < n_ranges; ++r)
    for (std::uint32_t p = ranges[static_cast<std::size_t>(r)].first; p < ranges[static_cast<std::size_t>(r)].second; ++p) {
      if (!blocks.support_box(coord, p, box)) continue;
      reached = reached || box.reached;
      const __m256 v = _mm256_set1_ps(volumes[p]);
      for (int z = 0; z < box.n[2]; ++z)
        for (int y = 0; y < box.n[1]; ++y) {
          const float dyz = box.dy2[y] + box.dz2[z];
          if (dyz >= k.support_squared) continue;
          float* const o = out + ((box.lo[2] + z) * B + box.lo[1] + y) * B + box.lo[0];
          const __m256 yz = _mm256_set1_ps(dyz);
          for (int i = 0; i < box.n[0]; i += 8) {  // writes past the row add 0 (dx2 is padded with H²)
            const __m256 r2 = _mm256_add_ps(_mm256_loadu_ps(box.dx2 + i), yz);
            const __m256 x = _mm256_min_ps(_mm256_mul_ps(r2, inv), last);
            const __m256i j = _mm256_cvttps_epi32(x);
            const __m256 t = _mm256_sub_ps(x, _mm256_cvtepi32_ps(j));
            const __m256 a = _mm256_i32gather_ps(k.table, j, 4), b = _mm256_i32gather_ps(k.table + 1, j, 4);
            const __m256 w = _mm256_add_ps(a, _mm256_mul_ps(t, _mm256_sub_ps(b, a)));
            const __m256 term = _mm256_and_ps(_mm256_mul_ps(v, w), _mm256_cmp_ps(r2, h2, _CMP_LT_OQ));
            _mm256_storeu_ps(o + i, _mm256_add_ps(_mm256_loadu_ps(o + i), term));
          }
        }
    }
  return reached;
}

#endif

// Fills one block's values (zeroed, with at least 8 floats of padding) from the particles around
// it; returns false if none reached it.
using SplatBlock = bool (*)(const detail::ParticleBlocks&, const BlockCoord&, const std::vector<float>&,
                            const RowSplat&, float*);

bool splat_block_scalar(const detail::ParticleBlocks& blocks, const BlockCoord& coord,
                        const std::vector<float>& volumes, const RowSplat& k, float* out) {
  bool reached = false;
  blocks.for_each_source_range(coord, [&](std::uint32_t first, std::uint32_t last) {
    for (std::uint32_t p = first; p < last; ++p) {
      const float v = volumes[p];
      reached |= blocks.for_each_row_in_support(coord, p, [&](int row, const float* dx2, int n, float dyz) {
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
#ifdef SURFREC_SPLAT_AVX2
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  if (simd && has_avx2) return splat_block_avx2;
#else
  (void)simd;
#endif
  return splat_block_scalar;
}

// The SPH level set as a Field: particles binned, densities and volumes computed, blocks classified
// up front; samples splatted when the extractor asks for a block.
class SphField final : public Field {
 public:
  SphField(const LevelSetInput& input, bool simd, bool skip, const std::vector<float>& densities,
           MemoryBudget::Reservation densities_held, Context& ctx)
      : blocks_(input.positions, input.cube_size, input.kernel->support(),
                detail::block_size_for(input.kernel->support(), input.cube_size), input.budget, ctx),
        iso_(input.iso_value),
        row_splat_{input.kernel->samples(), input.kernel->inverse_step(),
                   std::nextafter(static_cast<float>(input.kernel->size() - 1), 0.0f),
                   input.kernel->support() * input.kernel->support()},
        splat_block_(choose_splat_block(simd)),
        densities_held_(std::move(densities_held)) {
    const auto n = blocks_.order().size();
    if (input.budget)
      held_ = input.budget->reserve(n * sizeof(float) + blocks_.candidates().size(), "the particle volumes",
                                    "use a larger cube_size or raise memory_budget_mb");
    volumes_.resize(n);
    for (std::size_t s = 0; s < n; ++s) volumes_[s] = 1.0f / densities[blocks_.order()[s]];
    signs_.assign(blocks_.candidates().size(), Sign::unknown);
    stats_.blocks = signs_.size();
    if (skip) classify(*input.kernel, ctx);
  }

  float cube_size() const override { return blocks_.cube_size(); }
  int block_size() const override { return blocks_.block_size(); }
  float background() const override { return -iso_; }
  const std::vector<BlockCoord>& blocks() const override { return blocks_.candidates(); }
  Sign sign(std::size_t index) const override { return signs_[index]; }
  void evaluate(std::size_t index, float* out) const override {
    const std::size_t points = static_cast<std::size_t>(block_size()) * block_size() * block_size();
    std::fill(out, out + points + kPadding, 0.0f);
    splat_block_(blocks_, blocks_.candidates()[index], volumes_, row_splat_, out);
    for (std::size_t i = 0; i < points; ++i) out[i] -= iso_;
  }
  std::uint64_t memory_bytes() const override {
    return blocks_.memory_bytes() + volumes_.capacity() * sizeof(float) + signs_.capacity();
  }
  FieldStats stats() const override { return stats_; }

 private:
  void classify(const kernels::KernelTable& kernel, Context& ctx) {
    const auto start = std::chrono::steady_clock::now();
    const detail::InteriorBound bound(blocks_, volumes_, kernel, iso_);
    if (!bound.usable()) return;
    const auto& candidates = blocks_.candidates();
    ctx.begin_stage("classification", candidates.size());
    surfrec::detail::parallel_for(
        static_cast<std::int64_t>(candidates.size()), ctx, [] { return 0; },
        [&](int&, std::int64_t b) { signs_[static_cast<std::size_t>(b)] = bound.classify(candidates[static_cast<std::size_t>(b)]); });
    for (Sign s : signs_) {
      stats_.proven_inside += s == Sign::inside;
      stats_.proven_outside += s == Sign::outside;
    }
    stats_.classification_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  detail::ParticleBlocks blocks_;
  float iso_;
  RowSplat row_splat_;
  SplatBlock splat_block_;
  std::vector<float> volumes_;  // per sorted particle
  std::vector<Sign> signs_;     // per candidate block
  MemoryBudget::Reservation densities_held_, held_;
  FieldStats stats_;
};

class SphLevelSet final : public LevelSet {
 public:
  SphLevelSet(bool simd, bool skip) : simd_(simd), skip_(skip) {}
  std::string name() const override { return "sph"; }
  bool needs_neighbor_search() const override { return true; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel || !input.search) throw InvalidInput("sph level set: kernel and neighbour search required");
    LevelSetResult result;
    const auto start = std::chrono::steady_clock::now();
    MemoryBudget::Reservation densities_held;
    if (input.budget)
      densities_held = input.budget->reserve(input.positions.size() * sizeof(float), "the particle densities",
                                             "raise memory_budget_mb");
    result.densities = compute_densities(input.positions, *input.search, *input.kernel, ctx, input.budget);
    const double densities_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    auto field = std::make_unique<SphField>(input, simd_, skip_, result.densities, std::move(densities_held), ctx);
    result.field = std::move(field);
    result.densities_seconds = densities_seconds;
    return result;
  }

 private:
  bool simd_, skip_;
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
                                   "instead of evaluating their samples; the mesh is the same bit for bit either way");
  return std::make_unique<levelset::SphLevelSet>(simd, skip);
}
}  // namespace surfrec::detail
