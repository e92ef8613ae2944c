// The anisotropic SPH level set of Yu & Turk 2013: Φ(x) = Σ_j det(G_j) P(|G_j (x − x̄_j)|) / ρ_j − c,
// each particle's kernel an ellipsoid shaped by its neighbourhood (anisotropy.hpp), splatted block
// by block over the ellipsoids' support boxes on the same streamed blocks as `sph`.
//
// Choices (docs/user_guide.md, "Anisotropic kernels"):
//  - ρ_j is the isotropic SPH density at the particle's own position (eq. 14), as in the paper, so
//    the level set is the isotropic one wherever the kernels are spheres of the isotropic size;
//    where the surface passes moved particles, at the positions moved by the same steps;
//  - the covariance's eigenvalues are divided by the variance of a full neighbourhood (0.15 R²), so
//    that k_s is dimensionless and k_s = 1 gives an interior particle the isotropic kernel (the
//    paper's k_s = 1400 absorbs its scene's units);
//  - the scale k_s grows with a neighbourhood's flatness to k_s_flat, and a flat kernel's long
//    axes are stretched by up to flat_stretch: interior kernels keep the isotropic size (their
//    samples are most of the splat's work), surface kernels reach the layer below and average
//    flat water over more particles;
//  - semi-axes are capped at max_stretch times the isotropic support, which bounds every
//    particle's reach and so the blocks a particle can touch;
//  - surface passes (not in the paper): surface particles average their covariances, then their
//    centres' offsets along the normal, over the surface particles around them on the same
//    surface only (anisotropy.hpp), which levels flat water without sinking it into the layer
//    below; hence λ = 0.5 rather than the paper's 0.9, and k_r = 5 rather than 4.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "../builtins.hpp"
#include "../core/cpu.hpp"
#include "../core/stopwatch.hpp"
#include "../kernels/value_pairs.hpp"
#include "anisotropy.hpp"
#include "ellipsoid_bound.hpp"
#include "particle_blocks.hpp"
#include "proof_targets.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/density.hpp"

namespace surfrec::levelset {
namespace {

using surfrec::detail::seconds_since;

// A particle's kernel in sorted order, with its weight det(A) / ρ folded in.
using SortedKernel = detail::EllipsoidKernel;

// The kernel table as the row loops read it.
struct RowTable {
  const float* samples;
  const float* pairs;  // kernels::detail::value_pairs(): one 64-bit gather per point
  float inverse_step;
  float last_position;  // the largest sample position below the table's last index
  float support_squared;
};

// Adds a kernel (A, weight) to n consecutive points of a row with x offsets dx and fixed dy, dz:
// q = A·r, the term weight·W(|q|²) where |q|² < H², nothing elsewhere. The same operations for
// every point (the table position clamped into the table, the term masked), so that the AVX2
// build of this loop gives the bits of the scalar one.
[[gnu::always_inline]] inline void add_row(const std::array<float, 6>& A, float weight, float dy, float dz,
                                           const float* dx, int n, float* row, const RowTable& W) {
  const float qx0 = A[1] * dy + A[2] * dz, qy0 = A[3] * dy + A[4] * dz, qz0 = A[4] * dy + A[5] * dz;
  const float a0 = A[0], a1 = A[1], a2 = A[2];
  for (int i = 0; i < n; ++i) {
    const float qx = qx0 + a0 * dx[i], qy = qy0 + a1 * dx[i], qz = qz0 + a2 * dx[i];
    const float q2 = qx * qx + qy * qy + qz * qz;
    const float position = std::min(q2 * W.inverse_step, W.last_position);
    const auto j = static_cast<std::int32_t>(position);
    const float t = position - static_cast<float>(j);
    const float w = W.samples[j] + t * (W.samples[j + 1] - W.samples[j]);
    row[i] += q2 < W.support_squared ? weight * w : 0.0f;
  }
}

using AddRow = void (*)(const std::array<float, 6>&, float, float, float, const float*, int, float*, const RowTable&);

void add_row_scalar(const std::array<float, 6>& A, float weight, float dy, float dz, const float* dx, int n, float* row,
                    const RowTable& W) {
  add_row(A, weight, dy, dz, dx, n, row, W);
}

#ifdef SURFREC_AVX2
// add_row() eight points at a time: the same operations in the same order (no fused
// multiply-add), so the same bits. Reads dx and writes row up to 7 floats past n: dx is padded
// with offsets far outside every support (those terms are 0) and the block buffers have
// Field::kPadding floats after their last row.
__attribute__((target("avx2"))) void add_row_avx2(const std::array<float, 6>& A, float weight, float dy, float dz,
                                                  const float* dx, int n, float* row, const RowTable& W) {
  const __m256 qx0 = _mm256_set1_ps(A[1] * dy + A[2] * dz), qy0 = _mm256_set1_ps(A[3] * dy + A[4] * dz),
               qz0 = _mm256_set1_ps(A[4] * dy + A[5] * dz);
  const __m256 a0 = _mm256_set1_ps(A[0]), a1 = _mm256_set1_ps(A[1]), a2 = _mm256_set1_ps(A[2]);
  const __m256 inv = _mm256_set1_ps(W.inverse_step), last = _mm256_set1_ps(W.last_position),
               h2 = _mm256_set1_ps(W.support_squared), v = _mm256_set1_ps(weight);
  const __m256i pair_order = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
  const auto* const pairs = reinterpret_cast<const double*>(W.pairs);
  const __m256d zero = _mm256_setzero_pd(), all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  for (int i = 0; i < n; i += 8) {
    const __m256 d = _mm256_loadu_ps(dx + i);
    const __m256 qx = _mm256_add_ps(qx0, _mm256_mul_ps(a0, d)), qy = _mm256_add_ps(qy0, _mm256_mul_ps(a1, d)),
                 qz = _mm256_add_ps(qz0, _mm256_mul_ps(a2, d));
    const __m256 q2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(qx, qx), _mm256_mul_ps(qy, qy)), _mm256_mul_ps(qz, qz));
    const __m256 position = _mm256_min_ps(_mm256_mul_ps(q2, inv), last);
    const __m256i j = _mm256_cvttps_epi32(position);
    const __m256 t = _mm256_sub_ps(position, _mm256_cvtepi32_ps(j));
    // Points (0, 1, 4, 5) and (2, 3, 6, 7) gathered as (value, difference) pairs, so that the
    // shuffles give them in point order: the differences are those the scalar loop computes.
    const __m256i jp = _mm256_permutevar8x32_epi32(j, pair_order);
    const __m256 lo = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, pairs, _mm256_castsi256_si128(jp), all, 8));
    const __m256 hi = _mm256_castpd_ps(_mm256_mask_i32gather_pd(zero, pairs, _mm256_extracti128_si256(jp, 1), all, 8));
    const __m256 w0 = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0)), dw = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
    const __m256 w = _mm256_add_ps(w0, _mm256_mul_ps(t, dw));
    const __m256 term = _mm256_and_ps(_mm256_mul_ps(v, w), _mm256_cmp_ps(q2, h2, _CMP_LT_OQ));
    _mm256_storeu_ps(row + i, _mm256_add_ps(_mm256_loadu_ps(row + i), term));
  }
}
#endif

// Where a row (dy, dz) meets the ellipsoid |A r| < H: r = (t, dy, dz) with t in [from, to].
// With M = AᵀA = A², q²(t) = M₀₀ t² + 2 b t + e. H2 here is the widened H² of splat().
struct Chords {
  Chords(const std::array<float, 6>& A, float support_squared) : H2(support_squared * (1 + 1e-4)) {
    const double a00 = A[0], a01 = A[1], a02 = A[2], a11 = A[3], a12 = A[4], a22 = A[5];
    m00 = a00 * a00 + a01 * a01 + a02 * a02;
    m01 = a00 * a01 + a01 * a11 + a02 * a12;
    m02 = a00 * a02 + a01 * a12 + a02 * a22;
    m11 = a01 * a01 + a11 * a11 + a12 * a12;
    m12 = a01 * a02 + a11 * a12 + a12 * a22;
    m22 = a02 * a02 + a12 * a12 + a22 * a22;
    inverse_m00 = 1 / m00;  // m00 = |A e_x|² > 0: A is not singular
  }
  double H2, m00, m01, m02, m11, m12, m22, inverse_m00;
};

// Which samples of a block's row an x interval [from, to] (offsets from the particle) covers:
// local x indices ⌈(from − x0)/c⌉ … ⌊(to − x0)/c⌋ within lo … hi, x0 the offset of the block's
// first sample.
struct RowWindow {
  double x0, inverse_c;
  int lo, hi;
};

// ⌊v⌋ and ⌈v⌉ of finite doubles within the lattice's range, without a call into libm.
std::int64_t floor_of(double v) {
  const auto i = static_cast<std::int64_t>(v);
  return i - (v < static_cast<double>(i));
}
std::int64_t ceil_of(double v) {
  const auto i = static_cast<std::int64_t>(v);
  return i + (v > static_cast<double>(i));
}

// The samples of n rows (dy[i], dz) within the ellipsoid: first[i] … last[i] (last < first: none).
void row_spans_scalar(const Chords& c, const float* dy, int n, float dz, const RowWindow& w, int* first, int* last) {
  const double z = dz;
  for (int i = 0; i < n; ++i) {
    const double y = dy[i];
    const double b = c.m01 * y + c.m02 * z, e = c.m11 * y * y + 2 * c.m12 * y * z + c.m22 * z * z;
    const double root = std::sqrt(std::max(b * b - c.m00 * (e - c.H2), 0.0));
    const bool meets = e - b * b * c.inverse_m00 <= c.H2;
    const double from = (-b - root) * c.inverse_m00, to = (-b + root) * c.inverse_m00;
    // Clamped in double before rounding (first into lo … hi + 1, last into lo − 1 … hi): a row
    // far outside the block stays far from overflow and still comes out empty.
    const double lo = w.lo, hi = w.hi;
    first[i] = meets ? static_cast<int>(ceil_of(std::clamp((from - w.x0) * w.inverse_c, lo, hi + 1))) : w.hi + 1;
    last[i] = meets ? static_cast<int>(floor_of(std::clamp((to - w.x0) * w.inverse_c, lo - 1, hi))) : w.lo - 1;
  }
}

#ifdef SURFREC_AVX2
// row_spans_scalar() four rows at a time. Reads dy and writes first/last up to 3 entries past n
// (the arrays are padded). The chords may differ from the scalar ones in the last bits, which the
// widened support covers: the samples splatted are the same.
__attribute__((target("avx2"))) void row_spans_avx2(const Chords& c, const float* dy, int n, float dz,
                                                    const RowWindow& w, int* first, int* last) {
  const __m256d m00 = _mm256_set1_pd(c.m00), m01 = _mm256_set1_pd(c.m01), m02z = _mm256_set1_pd(c.m02 * dz),
                m11 = _mm256_set1_pd(c.m11), m12z2 = _mm256_set1_pd(2 * c.m12 * dz),
                m22zz = _mm256_set1_pd(c.m22 * dz * dz), H2 = _mm256_set1_pd(c.H2),
                inv = _mm256_set1_pd(c.inverse_m00), zero = _mm256_setzero_pd(), x0 = _mm256_set1_pd(w.x0),
                inverse_c = _mm256_set1_pd(w.inverse_c), lo = _mm256_set1_pd(w.lo), hi = _mm256_set1_pd(w.hi),
                below = _mm256_set1_pd(w.lo - 1.0), above = _mm256_set1_pd(w.hi + 1.0);
  const __m128i none_first = _mm_set1_epi32(w.hi + 1), none_last = _mm_set1_epi32(w.lo - 1);
  for (int i = 0; i < n; i += 4) {
    const __m256d y = _mm256_cvtps_pd(_mm_loadu_ps(dy + i));
    const __m256d b = _mm256_add_pd(_mm256_mul_pd(m01, y), m02z);
    const __m256d e = _mm256_add_pd(_mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(m11, y), m12z2), y), m22zz);
    const __m256d bb = _mm256_mul_pd(b, b);
    const __m256d disc = _mm256_sub_pd(bb, _mm256_mul_pd(m00, _mm256_sub_pd(e, H2)));
    const __m256d root = _mm256_sqrt_pd(_mm256_max_pd(disc, zero));
    const __m256d meets = _mm256_cmp_pd(_mm256_sub_pd(e, _mm256_mul_pd(bb, inv)), H2, _CMP_LE_OQ);
    const __m256d nb = _mm256_sub_pd(zero, b);
    const __m256d from = _mm256_mul_pd(_mm256_sub_pd(nb, root), inv), to = _mm256_mul_pd(_mm256_add_pd(nb, root), inv);
    const __m256d from_c = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(from, x0), inverse_c), lo), above);
    const __m256d to_c = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(to, x0), inverse_c), below), hi);
    const __m128i f = _mm256_cvtpd_epi32(_mm256_ceil_pd(from_c));
    const __m128i l = _mm256_cvtpd_epi32(_mm256_floor_pd(to_c));
    // The four lanes' "meets" as 32-bit masks.
    const __m128i hit = _mm256_castsi256_si128(
        _mm256_permutevar8x32_epi32(_mm256_castpd_si256(meets), _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(first + i), _mm_blendv_epi8(none_first, f, hit));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(last + i), _mm_blendv_epi8(none_last, l, hit));
  }
}
#endif

// The row loops the splat runs: AVX2 where asked for and the processor has it, else scalar.
struct RowFunctions {
  AddRow add;
  void (*spans)(const Chords&, const float* dy, int n, float dz, const RowWindow& window, int* first, int* last);
};

RowFunctions choose_row_functions(bool simd) {
#ifdef SURFREC_AVX2
  if (simd && surfrec::detail::cpu_has_avx2()) return {add_row_avx2, row_spans_avx2};
#else
  (void)simd;
#endif
  return {add_row_scalar, row_spans_scalar};
}

class AnisotropicField final : public Field {
 public:
  AnisotropicField(const LevelSetInput& input, const std::vector<detail::ParticleKernel>& kernels,
                   std::vector<float> densities, float reach, bool simd, Context& ctx)
      : W_(*input.kernel),
        pairs_(kernels::detail::value_pairs(W_)),
        table_{W_.samples(), pairs_.data(), W_.inverse_step(), std::nextafter(static_cast<float>(W_.size() - 1), 0.0f),
               W_.support_squared()},
        rows_(choose_row_functions(simd)),
        iso_(input.iso_value),
        centres_(centres_of(kernels)),
        blocks_(centres_, input.cube_size, reach, detail::block_size_for(reach, input.cube_size), input.budget, ctx),
        densities_(std::move(densities)),
        simd_(simd) {
    stats_.blocks = blocks_.candidates().size();
    std::vector<Vec3f>().swap(centres_);  // ParticleBlocks keeps its own sorted copy
    const float H = W_.support();
    sorted_.resize(kernels.size());
    const auto& order = blocks_.order();
    for (std::size_t s = 0; s < order.size(); ++s) {
      const detail::ParticleKernel& k = kernels[order[s]];
      const float rho = densities_[order[s]];
      sorted_[s] = {k.A, rho > 0 ? k.det / rho : 0.0f, {H * k.reach[0], H * k.reach[1], H * k.reach[2]}};
    }
  }

  float cube_size() const override { return blocks_.cube_size(); }
  int block_size() const override { return blocks_.block_size(); }
  float background() const override { return -iso_; }
  const std::vector<BlockCoord>& blocks() const override { return blocks_.candidates(); }
  Sign sign(std::size_t index) const override { return signs_.empty() ? Sign::unknown : signs_[index]; }
  FieldStats stats() const override { return stats_; }

  // Proves blocks deep inside the fluid (EllipsoidBound): the extractor then evaluates none of the
  // blocks whose surroundings are all proven, and the rest only where a neighbour needs them.
  void classify(Context& ctx) {
    const auto start = std::chrono::steady_clock::now();
    const detail::EllipsoidBound bound(blocks_, sorted_, W_, iso_, simd_);
    const auto& candidates = blocks_.candidates();
    signs_.assign(candidates.size(), Sign::unknown);
    if (!bound.usable()) return;
    const std::vector<char> surrounded = detail::surrounded_blocks(blocks_);
    std::vector<std::uint32_t> tried;
    std::vector<BlockCoord> targets;
    for (std::uint32_t b : detail::blocks_worth_proving(blocks_, surrounded))
      if (surrounded[b]) tried.push_back(b), targets.push_back(candidates[b]);
    ctx.begin_stage("classification", 0);
    const std::vector<char> inside = bound.prove_inside(targets, ctx);
    for (std::size_t t = 0; t < tried.size(); ++t)
      if (inside[t]) signs_[tried[t]] = Sign::inside, ++stats_.proven_inside;
    stats_.classification_seconds = seconds_since(start);
  }
  std::uint64_t memory_bytes() const override {
    return blocks_.memory_bytes() + sorted_.capacity() * sizeof(SortedKernel) + densities_.capacity() * sizeof(float);
  }
  std::vector<float> particle_densities() const override { return densities_; }

  void evaluate(std::size_t index, float* values) const override { splat_block(index, nullptr, values); }
  // A block proven inside: only the rows (y, z) within two steps of a neighbour not proven inside
  // are splatted; the others are set to 1 (the block's sign, all evaluate_near promises for them).
  void evaluate_near(std::size_t index, std::uint32_t exact, float* values) const override {
    std::uint64_t rows[64] = {};
    const bool every_row = detail::exact_rows(block_size(), exact, rows);
    splat_block(index, every_row ? nullptr : rows, values);
  }

 private:
  static std::vector<Vec3f> centres_of(const std::vector<detail::ParticleKernel>& kernels) {
    std::vector<Vec3f> out(kernels.size());
    for (std::size_t i = 0; i < kernels.size(); ++i) out[i] = kernels[i].centre;
    return out;
  }

  // A block's place on the lattice: its first point's index and the world span of its points.
  struct BlockFrame {
    BlockFrame(const BlockCoord& c, int B, double cube) : coord(c), cube_size(cube) {
      for (int a = 0; a < 3; ++a) {
        base[a] = static_cast<std::int64_t>(c[a]) * B;
        from[a] = static_cast<double>(base[a]) * cube;
        to[a] = static_cast<double>(base[a] + B - 1) * cube;
      }
    }
    BlockCoord coord;
    double cube_size;
    std::int64_t base[3];
    double from[3], to[3];
  };

  // Φ of block `index` in the rows `rows` flags (bit y of rows[z]; all if null), 1 elsewhere.
  void splat_block(std::size_t index, const std::uint64_t* rows, float* values) const {
    const BlockFrame block(blocks_.candidates()[index], blocks_.block_size(), blocks_.cube_size());
    const int B = blocks_.block_size();
    std::fill(values, values + static_cast<std::size_t>(B) * B * B, -iso_);
    blocks_.for_each_source_particle(block.coord, [&](std::uint32_t s) { splat(block, s, rows, values); });
    if (!rows) return;
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y)
        if (!((rows[z] >> y) & 1)) std::fill_n(values + (static_cast<std::size_t>(z) * B + y) * B, B, 1.0f);
  }

  // Adds particle s's kernel to the points of `block` within its support ellipsoid (in the rows
  // `rows` flags, all if null). Rows (y, z)
  // are cut to the ellipsoid's chord along x (solved in double for a support whose square is
  // 10⁻⁴ wider than H², far more than float rounding moves q²), and the test q² < H² stays in the
  // loop: the same samples get the same terms as when every point of the support box was tested,
  // bit for bit.
  void splat(const BlockFrame& block, std::uint32_t s, const std::uint64_t* rows, float* values) const {
    const SortedKernel& k = sorted_[s];
    const Vec3f x = blocks_.sorted_positions()[s];
    for (int a = 0; a < 3; ++a)  // most particles the bins hand over miss the block: rejected first
      if (x[a] + k.reach[a] < block.from[a] || x[a] - k.reach[a] > block.to[a]) return;
    if (!(k.weight > 0)) return;
    const int B = blocks_.block_size();
    const double c = block.cube_size;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<int>(std::max<std::int64_t>(ceil_of((x[a] - k.reach[a]) / c) - block.base[a], 0));
      hi[a] = static_cast<int>(std::min<std::int64_t>(floor_of((x[a] + k.reach[a]) / c) - block.base[a], B - 1));
      if (hi[a] < lo[a]) return;
    }
    // The x offsets of the block's points from the centre; past the box, offsets beyond every
    // support (the padding add_row_avx2 reads).
    float dx[64 + 8];
    for (int lx = lo[0]; lx <= hi[0]; ++lx) dx[lx] = static_cast<float>((static_cast<double>(block.base[0] + lx)) * c - x.x);
    std::fill(dx + hi[0] + 1, dx + hi[0] + 9, 1e30f);
    const Chords chords(k.A, W_.support_squared());
    const RowWindow window{block.from[0] - x.x, 1 / c, lo[0], hi[0]};  // x0: offset of the block's first x
    float dy[64 + 4];  // padded for the four-row loads of row_spans_avx2 (their spans go unused)
    for (int ly = lo[1]; ly <= hi[1]; ++ly) dy[ly] = static_cast<float>(static_cast<double>(block.base[1] + ly) * c - x.y);
    std::fill(dy + hi[1] + 1, dy + hi[1] + 4, 0.0f);
    int first[64 + 4], last[64 + 4];
    for (int lz = lo[2]; lz <= hi[2]; ++lz) {
      if (rows && rows[lz] == 0) continue;  // no row of this plane is needed
      const auto dz = static_cast<float>(static_cast<double>(block.base[2] + lz) * c - x.z);
      rows_.spans(chords, dy + lo[1], hi[1] - lo[1] + 1, dz, window, first, last);  // branch-free, all rows at once
      for (int ly = lo[1]; ly <= hi[1]; ++ly) {
        const int r = ly - lo[1];
        if (last[r] < first[r]) continue;  // the row misses the ellipsoid (or the block)
        if (rows && !((rows[lz] >> ly) & 1)) continue;
        float* row = values + (static_cast<std::size_t>(lz) * B + static_cast<std::size_t>(ly)) * B;
        rows_.add(k.A, k.weight, dy[ly], dz, dx + first[r], last[r] - first[r] + 1, row + first[r], table_);
      }
    }
  }

  const kernels::KernelTable& W_;
  std::vector<float> pairs_;
  RowTable table_;
  RowFunctions rows_;
  float iso_;
  std::vector<Vec3f> centres_;
  detail::ParticleBlocks blocks_;
  std::vector<float> densities_;  // input order
  std::vector<SortedKernel> sorted_;
  bool simd_;                // the bound's AVX2 rows too
  std::vector<Sign> signs_;  // per candidate block, once classify() ran
  FieldStats stats_;
};

// The bytes of neighbour lists (with their offsets) compute_kernels() may keep for the smoothing
// passes: at most params.kept_list_bytes, what the particles are likely to have (twice the mean,
// as compute_densities() plans its batches) and a quarter of what a budget has left after the
// kernels; none without smoothing or where the mean alone would not fit.
std::size_t kept_list_allowance(const detail::AnisotropyParams& params, std::size_t n, double mean_neighbors,
                                std::uint64_t kernel_bytes, const MemoryBudget* budget) {
  if (!detail::keeps_neighbourhoods(params)) return 0;
  const auto likely = static_cast<std::size_t>(static_cast<double>(n) * (2 * mean_neighbors + 64) * sizeof(std::uint32_t));
  std::size_t allowance = std::min(params.kept_list_bytes, likely);
  if (budget && budget->limit() != MemoryBudget::unlimited) {
    const std::uint64_t left = budget->limit() > budget->in_use() ? budget->limit() - budget->in_use() : 0;
    allowance = std::min<std::size_t>(allowance, left > kernel_bytes ? (left - kernel_bytes) / 4 : 0);
  }
  const double expected = static_cast<double>(n) * ((mean_neighbors + 1) * sizeof(std::uint32_t) + sizeof(std::uint64_t));
  return expected > static_cast<double>(allowance) ? 0 : allowance;
}

class AnisotropicLevelSet final : public LevelSet {
 public:
  AnisotropicLevelSet(detail::AnisotropyParams params, double radius_in_h, double max_shift_in_h, bool simd, bool skip)
      : params_(params), radius_in_h_(radius_in_h), max_shift_in_h_(max_shift_in_h), simd_(simd), skip_(skip) {}
  std::string name() const override { return "anisotropic"; }
  bool needs_neighbor_search() const override { return true; }

  LevelSetResult evaluate(const LevelSetInput& input, Context& ctx) const override {
    if (!input.kernel || !input.search) throw InvalidInput("anisotropic level set: kernel and neighbour search required");
    const float H = input.kernel->support();
    detail::AnisotropyParams p = params_;
    // The kernels' support is 2h, so a radius of l·h is l/2 of it; the search reaches the support.
    p.neighborhood_radius = static_cast<float>(radius_in_h_ * H / 2);
    p.surface_max_shift = radius_in_h_ > 0 ? max_shift_in_h_ / radius_in_h_ : 0.0;  // a share of the radius
    LevelSetResult result;
    auto t = std::chrono::steady_clock::now();
    const double mean_neighbors = check_mean_neighbors(input.positions.size(), *input.search, *input.kernel);
    // The densities come from the anisotropy's neighbour lists (the search's radius is the support).
    std::vector<float> densities;
    const std::uint64_t kernel_bytes = detail::kernel_bytes_per_particle(p) * input.positions.size();
    p.kept_list_bytes = kept_list_allowance(p, input.positions.size(), mean_neighbors, kernel_bytes, input.budget);
    MemoryBudget::Reservation held, lists;
    if (input.budget) {
      held = input.budget->reserve(kernel_bytes, "the anisotropic kernels", "raise memory_budget_mb");
      lists = input.budget->reserve(p.kept_list_bytes, "the neighbour lists of the smoothing passes",
                                    "raise memory_budget_mb or set covariance_smoothing, surface_covariance and "
                                    "surface_smoothing to 0");
    }
    const std::vector<detail::ParticleKernel> kernels =
        detail::compute_kernels(input.positions, *input.search, p, ctx, input.kernel, &densities, input.budget);
    lists.release();  // freed by compute_kernels()
    float reach = 0;
    for (const auto& k : kernels) reach = std::max({reach, k.reach[0], k.reach[1], k.reach[2]});
    result.timings.emplace_back("densities and anisotropy", seconds_since(t));
    t = std::chrono::steady_clock::now();
    auto field =
        std::make_unique<AnisotropicField>(input, kernels, std::move(densities), std::max(reach, 1e-3f) * H, simd_, ctx);
    result.timings.emplace_back("sorting", seconds_since(t));
    if (skip_) {
      t = std::chrono::steady_clock::now();
      field->classify(ctx);
      result.timings.emplace_back("classification", seconds_since(t));
    }
    result.field = std::move(field);
    return result;
  }

 private:
  detail::AnisotropyParams params_;
  double radius_in_h_, max_shift_in_h_;
  bool simd_, skip_;
};

}  // namespace
}  // namespace surfrec::levelset

namespace surfrec::detail {
namespace {
// A count of smoothing passes, 0 … most.
int passes(config::ParamReader& reader, const std::string& key, int default_passes, int most,
           const std::string& description) {
  return static_cast<int>(reader.integer(key, default_passes, 0, most, description));
}
}  // namespace

std::unique_ptr<levelset::LevelSet> make_anisotropic_level_set(config::ParamReader& reader) {
  levelset::detail::AnisotropyParams p;
  const double radius = reader.number("neighborhood_radius", 2.0, 0.0, 2.0,
                                      "r_i in multiples of h: the neighbours within it shape a particle's kernel "
                                      "(at most the kernel support 2h)",
                                      true);
  p.k_r = reader.number("k_r", 5.0, 1.0, 100.0,
                        "largest ratio of a kernel's longest to its shortest axis (the paper's k_r, 4 there)");
  p.k_s = reader.number("k_s", 1.0, 0.0, 10.0,
                        "scale of the clamped axes of a particle whose neighbourhood is isotropic (deep in the fluid); "
                        "1 gives about the isotropic kernel (dimensionless: the paper's k_s = 1400 absorbs its units)",
                        true);
  p.k_s_flat = reader.number("k_s_flat", 1.6, 0.0, 10.0,
                             "scale of the clamped axes of a particle whose neighbourhood is flat (its smallest "
                             "eigenvalue at the k_r clamp: surface and sheet particles), interpolated by flatness "
                             "in between; wider than k_s so that flattened surface kernels keep overlapping the layer "
                             "below (not in the paper, which has one k_s)",
                             true);
  p.flat_stretch = reader.number("flat_stretch", 1.5, 1.0, 4.0,
                                 "further factor on the long axes of a flat particle's kernel (along the surface, "
                                 "not along its normal), interpolated by flatness: flat water averages over more "
                                 "particles (not in the paper)");
  p.k_n = reader.number("k_n", 0.5, 0.0, 2.0,
                        "radius of the spherical kernel of particles with few neighbours, relative to the "
                        "isotropic kernel (the paper's k_n)",
                        true);
  p.min_neighbors = static_cast<int>(reader.integer(
      "min_neighbors", 2, 0, 1000,
      "N_ε: particles with at most this many other particles within r_i keep a spherical kernel"));
  p.max_stretch = reader.number("max_stretch", 2.0, 1.0, 4.0,
                                "longest semi-axis a kernel may have, relative to the isotropic support 2h "
                                "(bounds how far a particle reaches)");
  p.volume_preserving = reader.choice("normalization", "reference", {"reference", "volume"},
                                      "how the clamped eigenvalues become axes: divided by the variance of a full "
                                      "neighbourhood (\"reference\": kernels grow where neighbours are far apart) or "
                                      "by their geometric mean (\"volume\": every kernel keeps the isotropic volume)") ==
                        "volume";
  p.covariance_smoothing = passes(
      reader, "covariance_smoothing", 2, 8,
      "passes that replace each particle's covariance by the weighted mean of its neighbours' before the "
      "decomposition (not in the paper): steadier kernels, flatter jittered flat surfaces (with the other "
      "defaults a resting pool's top face has 0.33 of the isotropic height spread, 0.40 with 0 passes, and "
      "0 leaves enclosed bubbles: 8 components instead of 1), one neighbour pass each");
  p.surface_flatness = reader.number(
      "surface_flatness", 0.3, 0.0, 1.0,
      "flatness (0: isotropic neighbourhood, 1: smallest eigenvalue at the k_r clamp) from which a particle counts "
      "as on a surface for the surface passes");
  p.surface_agreement = reader.number(
      "surface_agreement", 0.9, 0.0, 1.0,
      "cosine of the angle within which two surface particles' normals (turned outwards) must agree to be on "
      "one surface for the surface passes");
  p.surface_covariance = passes(
      reader, "surface_covariance", 8, 16,
      "passes, after covariance_smoothing, that replace each surface particle's covariance by the weighted mean "
      "of those of the surface particles around it on the same surface (not in the paper): surface kernels as "
      "steady as the surface, not mixed with the layer below");
  p.surface_smoothing = passes(
      reader, "surface_smoothing", 12, 32,
      "passes that move each surface particle's smoothed centre along its normal to the weighted mean offset of "
      "the surface particles around it on the same surface (not in the paper); volumes are then taken where the "
      "particles moved. With the defaults a resting jittered pool's top face has 0.33 of the isotropic height "
      "spread (0.62 with 0 passes)");
  const double max_shift = reader.number(
      "surface_max_shift", 0.125, 0.0, 1.0,
      "in multiples of h: how far the surface passes may move a centre in all (thin tubes and sheets would "
      "otherwise keep closing in on their middle)",
      true);
  p.lambda = reader.number("lambda", 0.5, 0.0, 1.0,
                           "λ of the centre smoothing: x̄ = (1 − λ) x + λ · (weighted mean of the neighbours); the "
                           "paper's 0.9 sinks a flat top face by half a particle, which the surface passes make "
                           "unnecessary");
  const bool simd = reader.boolean("simd", true,
                                   "splat eight grid points (and solve four rows' chords) at a time with AVX2 where "
                                   "the processor has it; the values are the same bit for bit either way");
  p.kept_list_bytes = static_cast<std::size_t>(reader.number(
                          "kept_lists_mb", 512.0, 0.0, 1048576.0,
                          "memory (MB) for the neighbour lists the smoothing passes share: a frame whose lists "
                          "fit (4 bytes per neighbour, about 40 a particle: up to some 3 million particles with "
                          "the default) searches its neighbours once instead of once per pass (a 1.6M-particle "
                          "pool: 3.5 s and 510 MB against 5.2 s and 325 MB with 64); larger frames search again "
                          "each pass. At most a quarter of the memory budget left; the kernels are the same "
                          "either way")) << 20;
  const bool skip = reader.boolean("skip_interior", true,
                                   "classify blocks deep inside the fluid by a proven bound on Φ (each kernel's "
                                   "ellipsoid taken into account) instead of evaluating their samples; the mesh is "
                                   "the same bit for bit either way");
  for (const char* key : {"simd", "skip_interior", "kept_lists_mb"}) reader.mark_output_neutral(key);
  return std::make_unique<levelset::AnisotropicLevelSet>(p, radius, max_shift, simd, skip);
}
}  // namespace surfrec::detail
