// Yu & Turk 2013, §4: covariance, clamped eigenvalues, kernel shape, smoothed centres.
#include "anisotropy.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "../core/page_buffer.hpp"

namespace surfrec::levelset::detail {

namespace {
using Mat3 = std::array<std::array<double, 3>, 3>;

// One Jacobi rotation zeroing a[p][q], applied to a and accumulated into v (columns: vectors).
void rotate(Mat3& a, Mat3& v, int p, int q) {
  if (a[p][q] == 0) return;
  const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
  const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
  const double c = 1 / std::sqrt(t * t + 1), s = t * c;
  for (int k = 0; k < 3; ++k) {  // a ← a·J
    const double akp = a[k][p], akq = a[k][q];
    a[k][p] = c * akp - s * akq;
    a[k][q] = s * akp + c * akq;
  }
  for (int k = 0; k < 3; ++k) {  // a ← Jᵀ·a
    const double apk = a[p][k], aqk = a[q][k];
    a[p][k] = c * apk - s * aqk;
    a[q][k] = s * apk + c * aqk;
  }
  for (int k = 0; k < 3; ++k) {
    const double vkp = v[k][p], vkq = v[k][q];
    v[k][p] = c * vkp - s * vkq;
    v[k][q] = s * vkp + c * vkq;
  }
}
}  // namespace

SymmetricEigen symmetric_eigen(const std::array<double, 6>& m) {
  Mat3 a{{{m[0], m[1], m[2]}, {m[1], m[3], m[4]}, {m[2], m[4], m[5]}}};
  Mat3 v{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  const double scale = std::abs(m[0]) + std::abs(m[3]) + std::abs(m[5]) + 2 * (std::abs(m[1]) + std::abs(m[2]) + std::abs(m[4]));
  for (int sweep = 0; sweep < 32 && scale > 0; ++sweep) {
    const double off = std::abs(a[0][1]) + std::abs(a[0][2]) + std::abs(a[1][2]);
    if (off <= 1e-15 * scale) break;
    rotate(a, v, 0, 1);
    rotate(a, v, 0, 2);
    rotate(a, v, 1, 2);
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int i, int j) { return a[i][i] > a[j][j]; });
  SymmetricEigen out;
  for (int k = 0; k < 3; ++k) {
    out.values[k] = a[order[k]][order[k]];
    for (int r = 0; r < 3; ++r) out.vectors[k][r] = v[r][order[k]];
  }
  // A right-handed frame: the third vector is the cross product of the first two.
  const auto& e0 = out.vectors[0];
  const auto& e1 = out.vectors[1];
  out.vectors[2] = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2], e0[0] * e1[1] - e0[1] * e1[0]};
  return out;
}

namespace {

// A sphere whose radius is `scale` times the isotropic kernel's: A = I / scale.
ParticleKernel sphere(Vec3f centre, double scale) {
  ParticleKernel k;
  k.centre = centre;
  const auto inv = static_cast<float>(1 / scale);
  k.A = {inv, 0, 0, inv, 0, inv};
  k.det = inv * inv * inv;
  k.reach = {static_cast<float>(scale), static_cast<float>(scale), static_cast<float>(scale)};
  return k;
}

// Where a clamped eigenvalue lies between the clamp (λ₁ / k_r: 0) and the largest (λ₁: 1); with
// k_r = 1 every clamped eigenvalue is the largest.
double clamp_position(double clamped, double largest, double k_r) {
  if (!(k_r > 1)) return 1;
  if (!(largest > 0)) return 0;
  return std::clamp((clamped / largest - 1 / k_r) / (1 - 1 / k_r), 0.0, 1.0);
}

// The clamped, dimensionless semi-axis factors Σ̃ (descending) from the covariance's eigenvalues.
// The scale goes from k_s for an isotropic neighbourhood to k_s_flat for a flat one (the smallest
// eigenvalue at the clamp), by its flatness f = 1 − clamp_position(λ₃); a flat kernel's long axes
// are stretched further by 1 + (flat_stretch − 1)·f·clamp_position(λ_k) (along the surface of a
// plane, along a filament's line, not along its normal).
// Flatness of eigenvalues (descending): 1 − clamp_position of the smallest after the clamp.
double flatness_of(const std::array<double, 3>& lambda, const AnisotropyParams& p) {
  const double largest = std::max(lambda[0], 0.0);
  return 1 - clamp_position(std::max(lambda[2], largest / p.k_r), largest, p.k_r);
}

std::array<double, 3> clamped_axes(const std::array<double, 3>& lambda, double reference, const AnisotropyParams& p) {
  const double largest = std::max(lambda[0], 0.0);
  std::array<double, 3> clamped{};
  for (int k = 0; k < 3; ++k) clamped[static_cast<std::size_t>(k)] = std::max(lambda[k], largest / p.k_r);
  const double scale = p.volume_preserving ? std::cbrt(clamped[0] * clamped[1] * clamped[2]) : reference;
  const double flatness = flatness_of(lambda, p);
  const double k_s = p.k_s + (p.k_s_flat - p.k_s) * flatness;
  std::array<double, 3> axes{};
  for (std::size_t k = 0; k < 3; ++k) {
    const double stretch = 1 + (p.flat_stretch - 1) * flatness * clamp_position(clamped[k], largest, p.k_r);
    axes[k] = std::clamp(k_s * stretch * clamped[k] / scale, 1e-6, p.max_stretch);
  }
  return axes;
}

}  // namespace

namespace {
// w = 1 − (d/R)³ within R (eq. 5's weight), 0 beyond.
double weight_between(Vec3f x, Vec3f y, double R) {
  const double d = std::sqrt(static_cast<double>(squared_norm(y - x)));
  return d < R ? 1 - (d / R) * (d / R) * (d / R) : 0.0;
}
}  // namespace

Neighbourhood neighbourhood_of(Vec3f x, std::span<const Vec3f> neighbours, const AnisotropyParams& p) {
  const double R = p.neighborhood_radius;
  double weight = 0, mean[3] = {0, 0, 0};
  Neighbourhood hood;
  // Weighted mean (x̄ʷ of eq. 6) over the neighbours within R.
  for (const Vec3f& y : neighbours) {
    const double w = weight_between(x, y, R);
    if (w <= 0) continue;
    if (!(y == x)) ++hood.others;
    weight += w;
    for (int a = 0; a < 3; ++a) mean[a] += w * y[a];
  }
  hood.centre = x;
  if (weight <= 0) return hood;
  hood.empty = false;
  for (double& m : mean) m /= weight;
  // The smoothed centre (eq. 6): (1 − λ) x + λ x̄ʷ.
  for (int a = 0; a < 3; ++a) hood.centre[a] = static_cast<float>((1 - p.lambda) * x[a] + p.lambda * mean[a]);
  // The weighted covariance (eq. 5) about the weighted mean.
  auto& C = hood.covariance;
  for (const Vec3f& y : neighbours) {
    const double w = weight_between(x, y, R);
    if (w <= 0) continue;
    const double d[3] = {y.x - mean[0], y.y - mean[1], y.z - mean[2]};
    C[0] += w * d[0] * d[0], C[1] += w * d[0] * d[1], C[2] += w * d[0] * d[2];
    C[3] += w * d[1] * d[1], C[4] += w * d[1] * d[2], C[5] += w * d[2] * d[2];
  }
  for (double& c : C) c /= weight;
  return hood;
}

ParticleKernel kernel_from(const Neighbourhood& hood, const AnisotropyParams& p) {
  const double R = p.neighborhood_radius;
  if (hood.empty || hood.others < p.min_neighbors + 1) return sphere(hood.centre, p.k_n);
  const SymmetricEigen e = symmetric_eigen(hood.covariance);
  if (!(e.values[0] > 1e-12 * R * R)) return sphere(hood.centre, p.k_n);  // all neighbours on one spot
  const std::array<double, 3> axes = clamped_axes(e.values, reference_variance(R), p);
  // A = R Σ̃⁻¹ Rᵀ (eq. 9 times h), det A = 1 / Π Σ̃; the support box of the ellipsoid |A r| < H
  // has half extents H · sqrt(Σ_k e_k[a]² Σ̃_k²) along axis a.
  ParticleKernel k;
  k.centre = hood.centre;
  k.spherical = false;
  std::array<double, 6> A{};
  double reach2[3] = {0, 0, 0};
  for (int m = 0; m < 3; ++m) {
    const auto& v = e.vectors[static_cast<std::size_t>(m)];
    const double s = axes[static_cast<std::size_t>(m)], inv = 1 / s;
    A[0] += inv * v[0] * v[0], A[1] += inv * v[0] * v[1], A[2] += inv * v[0] * v[2];
    A[3] += inv * v[1] * v[1], A[4] += inv * v[1] * v[2], A[5] += inv * v[2] * v[2];
    for (int a = 0; a < 3; ++a) reach2[a] += v[static_cast<std::size_t>(a)] * v[static_cast<std::size_t>(a)] * s * s;
  }
  for (int i = 0; i < 6; ++i) k.A[static_cast<std::size_t>(i)] = static_cast<float>(A[static_cast<std::size_t>(i)]);
  k.det = static_cast<float>(1 / (axes[0] * axes[1] * axes[2]));
  for (int a = 0; a < 3; ++a) k.reach[static_cast<std::size_t>(a)] = static_cast<float>(std::sqrt(reach2[a]));
  return k;
}

ParticleKernel kernel_of(Vec3f x, std::span<const Vec3f> neighbours, const AnisotropyParams& p) {
  return kernel_from(neighbourhood_of(x, neighbours, p), p);
}

namespace {
// One batch's neighbour lists: those of particle first + q are indices[offsets[q] … offsets[q + 1]).
struct ListView {
  const std::uint64_t* offsets;
  const std::uint32_t* indices;
};

// The neighbour passes of compute_kernels(): f(first, last, lists) for the particles in batches.
// The first pass queries the search; its lists are kept for the later passes while they and their
// offsets fit in `keep_bytes` (one query pass instead of one a pass), else dropped, and the later
// passes query again batch by batch (bounded memory).
class NeighbourPasses {
 public:
  /// `stored`: the particles are numbered as the search stores them (query_stored()).
  NeighbourPasses(std::size_t n, const neighbors::NeighborSearch& search, bool stored, std::size_t keep_bytes)
      : n_(n), search_(search), stored_(stored), keep_bytes_(keep_bytes), keeping_(keep_bytes > 0) {}

  template <class F>
  void run(Context& ctx, F&& f) {
    const bool reuse = kept_;
    neighbors::NeighborList list;
    for (std::size_t first = 0; first < n_; first += kBatch) {
      ctx.throw_if_cancelled();
      const std::size_t last = std::min(n_, first + kBatch);
      if (reuse) {
        f(first, last, ListView{kept_offsets_.data() + first, kept_indices_.data()});
        continue;
      }
      if (stored_)
        search_.query_stored(first, last, list);
      else
        search_.query(first, last, list);
      f(first, last, ListView{list.offsets.data(), list.indices.data()});
      if (keeping_) keep(list);
    }
    if (keeping_ && !reuse) kept_ = true;
    keeping_ = false;
  }

 private:
  static constexpr std::size_t kBatch = 1 << 14;

  // Appends a batch's lists to the kept ones. The arrays are allocated once at their most and
  // written in parallel: their pages (hundreds of MB on large frames) are first touched by every
  // thread instead of one.
  void keep(const neighbors::NeighborList& list) {
    if (kept_offsets_.empty()) {  // address space for all of it at once, untouched
      kept_offsets_ = surfrec::detail::PageBuffer<std::uint64_t>(n_ + 1);
      kept_indices_ = surfrec::detail::PageBuffer<std::uint32_t>(keep_bytes_ / sizeof(std::uint32_t));
      kept_offsets_[0] = 0;
    }
    const std::size_t base = kept_count_, added = list.indices.size();
    if ((base + added) * sizeof(std::uint32_t) + (n_ + 1) * sizeof(std::uint64_t) > keep_bytes_) {
      keeping_ = false;  // too many: every pass queries
      kept_indices_ = {};
      kept_offsets_ = {};
      return;
    }
    const std::uint32_t* from = list.indices.data();
    std::uint32_t* to = kept_indices_.data() + base;
    constexpr std::int64_t kPiece = std::int64_t{1} << 16;
    const auto pieces = static_cast<std::int64_t>((added + kPiece - 1) / kPiece);
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < pieces; ++k) {
      const auto a = static_cast<std::size_t>(k * kPiece);
      std::copy(from + a, from + std::min(added, a + static_cast<std::size_t>(kPiece)), to + a);
    }
    for (std::size_t q = 1; q < list.offsets.size(); ++q) kept_offsets_[kept_queries_ + q] = base + list.offsets[q];
    kept_queries_ += list.offsets.size() - 1;
    kept_count_ = base + added;
  }

  std::size_t n_;
  const neighbors::NeighborSearch& search_;
  bool stored_;
  std::size_t keep_bytes_;
  bool keeping_;
  bool kept_ = false;
  surfrec::detail::PageBuffer<std::uint64_t> kept_offsets_;  // n + 1 once keeping, the first kept_queries_ + 1 set
  surfrec::detail::PageBuffer<std::uint32_t> kept_indices_;  // the first kept_count_ set
  std::size_t kept_queries_ = 0, kept_count_ = 0;
};

// One pass of covariance smoothing: each covariance becomes the weighted mean of those of its
// neighbours (itself included) that have one, under the covariance's weights.
void smooth_covariances(std::span<const Vec3f> positions, NeighbourPasses& passes, const AnisotropyParams& p,
                        std::vector<Neighbourhood>& hoods, Context& ctx) {
  std::vector<std::array<double, 6>> smoothed(hoods.size());
  const double R = p.neighborhood_radius;
  passes.run(ctx, [&](std::size_t first, std::size_t last, const ListView& list) {
    const auto count = static_cast<std::int64_t>(last - first);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t q = 0; q < count; ++q) {
      const std::size_t i = first + static_cast<std::size_t>(q);
      std::array<double, 6> sum{};
      double weight = 0;
      for (std::uint64_t k = list.offsets[q]; k < list.offsets[q + 1]; ++k) {
        const std::uint32_t j = list.indices[k];
        if (hoods[j].empty || hoods[j].others < p.min_neighbors + 1) continue;
        const double w = weight_between(positions[i], positions[j], R);
        if (w <= 0) continue;
        weight += w;
        for (int c = 0; c < 6; ++c) sum[static_cast<std::size_t>(c)] += w * hoods[j].covariance[static_cast<std::size_t>(c)];
      }
      if (weight > 0)
        for (double& c : sum) c /= weight;
      smoothed[i] = weight > 0 ? sum : hoods[i].covariance;
    }
  });
  for (std::size_t i = 0; i < hoods.size(); ++i) hoods[i].covariance = smoothed[i];
}
}  // namespace

namespace {
// Which particles are flat, their normals, and whether each normal could be turned outwards.
struct SurfaceFrame {
  std::vector<char> flat, oriented;
  std::vector<Vec3f> normal;
};

// The frame from the neighbourhoods' covariances. A normal is turned away from the neighbours'
// mean: x − x̄ = λ (x − mean) points outwards at a surface. Where the particle sits at that mean
// along the normal (the middle of a one-particle-thick sheet), or with λ = 0 (no mean to tell),
// it stays as it is, not oriented.
SurfaceFrame surface_frame(std::span<const Vec3f> positions, const std::vector<Neighbourhood>& hoods,
                           const AnisotropyParams& p) {
  const std::size_t n = hoods.size();
  SurfaceFrame f{std::vector<char>(n, 0), std::vector<char>(n, 0), std::vector<Vec3f>(n)};
  const double R = p.neighborhood_radius;
#pragma omp parallel for schedule(static)
  for (std::int64_t q = 0; q < static_cast<std::int64_t>(n); ++q) {
    const auto i = static_cast<std::size_t>(q);
    if (hoods[i].empty || hoods[i].others < p.min_neighbors + 1) continue;
    if (surely_not_flat(hoods[i].covariance, p)) continue;  // most particles: no decomposition
    const SymmetricEigen e = symmetric_eigen(hoods[i].covariance);
    const double largest = std::max(e.values[0], 0.0);
    if (!(largest > 1e-12 * R * R)) continue;
    if (flatness_of(e.values, p) < p.surface_flatness) continue;
    f.flat[i] = 1;
    Vec3f normal{static_cast<float>(e.vectors[2][0]), static_cast<float>(e.vectors[2][1]),
                 static_cast<float>(e.vectors[2][2])};
    const double away = dot(positions[i] - hoods[i].centre, normal);  // 0 for every particle when λ = 0
    if (p.lambda > 0 && std::abs(away) >= 0.05 * p.lambda * R) {
      f.oriented[i] = 1;
      if (away < 0) normal = normal * -1.0f;
    }
    f.normal[i] = normal;
  }
  return f;
}

// Flat particles i and j lie on one surface: their normals about parallel, and facing the same way
// where both are oriented (the two faces of a thin sheet face opposite ways).
bool same_surface(const SurfaceFrame& f, std::size_t i, std::size_t j, double agreement) {
  if (!f.flat[j]) return false;
  const double d = dot(f.normal[i], f.normal[j]);
  return (f.oriented[i] && f.oriented[j] ? d : std::abs(d)) >= agreement;
}

// Per flat particle, the flat neighbours on its surface (itself included) with their weights: one
// pass over the neighbour lists, after which the surface passes only sweep these links.
struct SurfaceLinks {
  std::vector<std::uint32_t> particle;  // the flat particles, ascending
  std::vector<std::uint64_t> first;     // links of particle[f]: [first[f], first[f + 1])
  std::vector<std::uint32_t> neighbour;
  std::vector<float> weight;
};

// The bytes `links` holds once it has `flat` particles and `count` links.
std::uint64_t link_bytes(std::uint64_t flat, std::uint64_t count) {
  return flat * (sizeof(std::uint32_t) + sizeof(std::uint64_t)) + count * (sizeof(std::uint32_t) + sizeof(float));
}

// `held` (if there is a budget) covers the links as they grow, batch by batch.
SurfaceLinks surface_links(std::span<const Vec3f> positions, NeighbourPasses& passes, const SurfaceFrame& frame,
                           const AnisotropyParams& p, MemoryBudget* budget, MemoryBudget::Reservation& held,
                           Context& ctx) {
  SurfaceLinks links;
  links.first.push_back(0);
  const double R = p.neighborhood_radius;
  std::vector<std::uint32_t> count;
  passes.run(ctx, [&](std::size_t first, std::size_t last, const ListView& list) {
    const auto n = static_cast<std::int64_t>(last - first);
    count.assign(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t q = 0; q < n; ++q) {
      const std::size_t i = first + static_cast<std::size_t>(q);
      if (!frame.flat[i]) continue;
      std::uint32_t c = 0;
      for (std::uint64_t k = list.offsets[q]; k < list.offsets[q + 1]; ++k) {
        const std::uint32_t j = list.indices[k];
        c += same_surface(frame, i, j, p.surface_agreement) && weight_between(positions[i], positions[j], R) > 0;
      }
      count[static_cast<std::size_t>(q) + 1] = c;
    }
    // Offsets within the batch, then the links in place.
    const std::size_t base = links.neighbour.size();
    std::uint64_t flat = links.particle.size();
    for (std::int64_t q = 0; q < n; ++q) {
      flat += frame.flat[first + static_cast<std::size_t>(q)] != 0;
      count[static_cast<std::size_t>(q) + 1] += count[static_cast<std::size_t>(q)];
    }
    if (budget) {
      held.release();
      held = budget->reserve(link_bytes(flat, base + count.back()),
                             "the surface passes' links between " + std::to_string(flat) + " flat particles",
                             "raise memory_budget_mb or set surface_covariance and surface_smoothing to 0");
    }
    links.neighbour.resize(base + count.back());
    links.weight.resize(base + count.back());
    for (std::int64_t q = 0; q < n; ++q) {
      const std::size_t i = first + static_cast<std::size_t>(q);
      if (!frame.flat[i]) continue;
      links.particle.push_back(static_cast<std::uint32_t>(i));
      links.first.push_back(base + count[static_cast<std::size_t>(q) + 1]);
    }
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t q = 0; q < n; ++q) {
      const std::size_t i = first + static_cast<std::size_t>(q);
      if (!frame.flat[i]) continue;
      std::size_t at = base + count[static_cast<std::size_t>(q)];
      for (std::uint64_t k = list.offsets[q]; k < list.offsets[q + 1]; ++k) {
        const std::uint32_t j = list.indices[k];
        if (!same_surface(frame, i, j, p.surface_agreement)) continue;
        const double w = weight_between(positions[i], positions[j], R);
        if (!(w > 0)) continue;
        links.neighbour[at] = j;
        links.weight[at++] = static_cast<float>(w);
      }
    }
  });
  return links;
}

// The surface covariance passes (see AnisotropyParams): the frame and links stay those of the first.
void smooth_surface_covariances(const SurfaceLinks& links, const AnisotropyParams& p, std::vector<Neighbourhood>& hoods,
                                Context& ctx) {
  const auto flat = static_cast<std::int64_t>(links.particle.size());
  std::vector<std::array<double, 6>> smoothed(links.particle.size());
  for (int pass = 0; pass < p.surface_covariance; ++pass) {
    ctx.throw_if_cancelled();
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t f = 0; f < flat; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      std::array<double, 6> sum{};
      double weight = 0;
      for (std::uint64_t k = links.first[fi]; k < links.first[fi + 1]; ++k) {
        const double w = links.weight[k];
        weight += w;
        for (std::size_t c = 0; c < 6; ++c) sum[c] += w * hoods[links.neighbour[k]].covariance[c];
      }
      smoothed[fi] = hoods[links.particle[fi]].covariance;
      if (weight > 0)
        for (std::size_t c = 0; c < 6; ++c) smoothed[fi][c] = sum[c] / weight;
    }
    for (std::size_t f = 0; f < links.particle.size(); ++f) hoods[links.particle[f]].covariance = smoothed[f];
  }
}

// The surface centre passes (see AnisotropyParams); returns each particle's step in all.
std::vector<Vec3f> smooth_surface_centres(const SurfaceFrame& frame, const SurfaceLinks& links, const AnisotropyParams& p,
                                          std::vector<ParticleKernel>& kernels, Context& ctx) {
  const double cap = p.surface_max_shift * p.neighborhood_radius;
  const auto flat = static_cast<std::int64_t>(links.particle.size());
  std::vector<Vec3f> step(kernels.size()), moved(links.particle.size());
  for (int pass = 0; pass < p.surface_smoothing; ++pass) {
    ctx.throw_if_cancelled();
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t f = 0; f < flat; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const std::size_t i = links.particle[fi];
      const Vec3f normal = frame.normal[i], centre = kernels[i].centre;
      double weight = 0, offset = 0;
      for (std::uint64_t k = links.first[fi]; k < links.first[fi + 1]; ++k) {
        const double w = links.weight[k];
        weight += w;
        offset += w * dot(kernels[links.neighbour[k]].centre - centre, normal);
      }
      moved[fi] = centre;
      if (!(weight > 0)) continue;
      // The whole move along the normal stays within ±cap (thin tubes and sheets would otherwise
      // keep closing in on their middle).
      const double so_far = dot(step[i], normal);
      const double along = std::clamp(so_far + offset / weight, -cap, cap) - so_far;
      moved[fi] = centre + normal * static_cast<float>(along);
    }
    for (std::size_t f = 0; f < links.particle.size(); ++f) {
      const std::size_t i = links.particle[f];
      step[i] += moved[f] - kernels[i].centre;
      kernels[i].centre = moved[f];
    }
  }
  return step;
}

// The densities of the particles moved by `step`, over the same lists, summed as compute_kernels()
// sums them at the positions themselves.
void densities_moved(std::span<const Vec3f> positions, const std::vector<Vec3f>& step, NeighbourPasses& passes,
                     const kernels::KernelTable& kernel, std::vector<float>& densities, Context& ctx) {
  passes.run(ctx, [&](std::size_t first, std::size_t last, const ListView& list) {
    const auto count = static_cast<std::int64_t>(last - first);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t q = 0; q < count; ++q) {
      const std::size_t i = first + static_cast<std::size_t>(q);
      const Vec3f x = positions[i] + step[i];
      double rho = 0.0;
      for (std::uint64_t k = list.offsets[q]; k < list.offsets[q + 1]; ++k) {
        const std::uint32_t j = list.indices[k];
        rho += kernel.value(squared_norm(positions[j] + step[j] - x));
      }
      densities[i] = static_cast<float>(rho);
    }
  });
}
}  // namespace

bool surely_not_flat(const std::array<double, 6>& m, const AnisotropyParams& p) {
  if (!(p.k_r > 1)) return false;
  const double r0 = std::abs(m[1]) + std::abs(m[2]), r1 = std::abs(m[1]) + std::abs(m[4]),
               r2 = std::abs(m[2]) + std::abs(m[4]);
  const double lowest = std::min({m[0] - r0, m[3] - r1, m[5] - r2}), highest = std::max({m[0] + r0, m[3] + r1, m[5] + r2});
  if (!(lowest > 0)) return false;
  const double ratio = 1 / p.k_r + (1 - p.surface_flatness) * (1 - 1 / p.k_r);
  return lowest > highest * (ratio + 1e-9);
}

std::size_t kernel_bytes_per_particle(const AnisotropyParams& params) {
  if (!keeps_neighbourhoods(params)) return sizeof(ParticleKernel);
  // The neighbourhoods, plus the largest of a pass's smoothed covariances, and the kernels made
  // after with the surface passes' frame, steps and moved centres.
  const std::size_t surface = params.surface_smoothing > 0 ? 3 * sizeof(Vec3f) + 2 : 0;
  return sizeof(Neighbourhood) + std::max(sizeof(std::array<double, 6>) + surface, sizeof(ParticleKernel) + surface);
}

namespace {

// compute_kernels() with the particles numbered as `positions` and the search's lists number
// them: the particles' own numbering, or with `stored` the search's storage order.
std::vector<ParticleKernel> kernels_in_numbering(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                                 bool stored, const AnisotropyParams& params, Context& ctx,
                                                 const kernels::KernelTable* density_kernel,
                                                 std::vector<float>* densities, MemoryBudget* budget) {
  const bool smoothing = keeps_neighbourhoods(params);
  // With smoothing the kernels are made after the passes, when the smoothed copies are gone.
  std::vector<ParticleKernel> out(smoothing ? 0 : positions.size());
  if (densities) densities->assign(positions.size(), 0.0f);
  // Where the surface passes move centres, every density is taken afterwards (densities_moved()).
  const bool moves_centres = params.surface_smoothing > 0;
  ctx.begin_stage("anisotropy", positions.size());
  std::vector<Neighbourhood> hoods(smoothing ? positions.size() : 0);
  NeighbourPasses passes(positions.size(), search, stored, smoothing ? params.kept_list_bytes : 0);
  passes.run(ctx, [&](std::size_t first, std::size_t last, const ListView& list) {
    const auto count = static_cast<std::int64_t>(last - first);
#pragma omp parallel
    {
      std::vector<Vec3f> near;
#pragma omp for schedule(dynamic, 256)
      for (std::int64_t q = 0; q < count; ++q) {
        near.clear();
        for (std::uint64_t k = list.offsets[q]; k < list.offsets[q + 1]; ++k) near.push_back(positions[list.indices[k]]);
        const std::size_t i = first + static_cast<std::size_t>(q);
        if (densities && !moves_centres) {  // as compute_densities() sums them: in double, in list order
          double rho = 0.0;
          for (const Vec3f& y : near) rho += density_kernel->value(squared_norm(y - positions[i]));
          (*densities)[i] = static_cast<float>(rho);
        }
        const Neighbourhood hood = neighbourhood_of(positions[i], near, params);
        if (smoothing)
          hoods[i] = hood;
        else
          out[i] = kernel_from(hood, params);
      }
    }
    ctx.advance(last - first);
  });
  if (!smoothing) return out;
  for (int pass = 0; pass < params.covariance_smoothing; ++pass) smooth_covariances(positions, passes, params, hoods, ctx);
  // The surface passes share one frame and its links, from the covariances as the ordinary
  // smoothing left them.
  SurfaceFrame frame;
  MemoryBudget::Reservation links_held;  // outlives the links
  SurfaceLinks links;
  if (params.surface_covariance > 0 || params.surface_smoothing > 0) {
    frame = surface_frame(positions, hoods, params);
    links = surface_links(positions, passes, frame, params, budget, links_held, ctx);
  }
  if (params.surface_covariance > 0) smooth_surface_covariances(links, params, hoods, ctx);
  out.resize(positions.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(hoods.size()); ++i)
    out[static_cast<std::size_t>(i)] = kernel_from(hoods[static_cast<std::size_t>(i)], params);
  if (moves_centres) {
    const std::vector<Vec3f> step = smooth_surface_centres(frame, links, params, out, ctx);
    if (densities) densities_moved(positions, step, passes, *density_kernel, *densities, ctx);
  }
  return out;
}

// `values` (in storage order) put in the particles' own: values[k] belongs to particle order[k].
template <class T>
std::vector<T> in_particle_order(const std::vector<T>& values, std::span<const std::uint32_t> order) {
  std::vector<T> out(values.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(values.size()); ++k)
    out[order[static_cast<std::size_t>(k)]] = values[static_cast<std::size_t>(k)];
  return out;
}

}  // namespace

std::vector<ParticleKernel> compute_kernels(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                            const AnisotropyParams& params, Context& ctx,
                                            const kernels::KernelTable* density_kernel, std::vector<float>* densities,
                                            MemoryBudget* budget) {
  const std::span<const std::uint32_t> order = search.storage_order();
  if (order.size() != positions.size() || search.stored_positions().size() != positions.size())
    return kernels_in_numbering(positions, search, false, params, ctx, density_kernel, densities, budget);
  // In the search's (spatial) order, every pass finds a particle's neighbours close to it in
  // memory; the lists hold the same neighbours in the same order, so every sum is the same.
  std::vector<float> stored_densities;
  std::vector<ParticleKernel> kernels =
      kernels_in_numbering(search.stored_positions(), search, true, params, ctx, density_kernel,
                           densities ? &stored_densities : nullptr, budget);
  if (densities) *densities = in_particle_order(stored_densities, order);
  return in_particle_order(kernels, order);
}

}  // namespace surfrec::levelset::detail
