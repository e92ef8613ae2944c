// Yu & Turk's anisotropic kernels: the eigen decomposition and the kernels of particles in known
// neighbourhoods (a lattice's interior, a plane, a line, an isolated particle, degenerate ones)
// against values derived by hand.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <algorithm>
#include <memory>
#include <random>

#include "levelset/anisotropy.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

using namespace surfrec;
using namespace surfrec::levelset::detail;

namespace {
constexpr double d = 1.0;  // lattice spacing
AnisotropyParams params() {
  AnisotropyParams p;
  p.neighborhood_radius = static_cast<float>(2 * d);
  p.k_s = 1;  // the hand-derived values below are for unscaled axes (see the flatness test for the others)
  p.k_s_flat = 1;
  p.flat_stretch = 1;
  p.min_neighbors = 4;
  p.surface_covariance = 0;  // the surface passes have tests of their own below
  p.surface_smoothing = 0;
  return p;
}

// The points of the lattice {(i, j, k)·d} within the neighbourhood radius of the origin, keeping
// the axes listed (a plane: x, y; a line: x).
std::vector<Vec3f> lattice(bool y, bool z) {
  std::vector<Vec3f> out;
  for (int i = -2; i <= 2; ++i)
    for (int j = y ? -2 : 0; j <= (y ? 2 : 0); ++j)
      for (int k = z ? -2 : 0; k <= (z ? 2 : 0); ++k) {
        const Vec3f p{static_cast<float>(i * d), static_cast<float>(j * d), static_cast<float>(k * d)};
        if (squared_norm(p) < 4 * d * d) out.push_back(p);
      }
  return out;
}

// Σ w·x² / Σ w over `points`, w = 1 − (|p|/R)³: the covariance's xx entry about the origin.
double variance_x(const std::vector<Vec3f>& points, double R) {
  double sw = 0, sx = 0;
  for (const Vec3f& p : points) {
    const double r = std::sqrt(static_cast<double>(squared_norm(p))) / R;
    const double w = 1 - r * r * r;
    sw += w, sx += w * p.x * p.x;
  }
  return sx / sw;
}

void check_diagonal(const ParticleKernel& k, double axx, double ayy, double azz) {
  CHECK(k.A[0] == doctest::Approx(axx).epsilon(1e-5));
  CHECK(k.A[3] == doctest::Approx(ayy).epsilon(1e-5));
  CHECK(k.A[5] == doctest::Approx(azz).epsilon(1e-5));
  for (int off : {1, 2, 4}) CHECK(std::abs(k.A[static_cast<std::size_t>(off)]) < 1e-5);
  CHECK(k.det == doctest::Approx(axx * ayy * azz).epsilon(1e-5));
}
}  // namespace

TEST_CASE("anisotropy: the symmetric eigen decomposition") {
  // R·diag(3, 2, 1)·Rᵀ with R a rotation by 30° about z then 45° about x.
  const double pi = std::numbers::pi;
  const double c = std::cos(pi / 6), s = std::sin(pi / 6), cx = std::cos(pi / 4), sx = std::sin(pi / 4);
  const double R[3][3] = {{c, -s, 0}, {s * cx, c * cx, -sx}, {s * sx, c * sx, cx}};
  const double lambda[3] = {3, 2, 1};
  std::array<double, 6> m{};
  const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
  for (int e = 0; e < 6; ++e)
    for (int k = 0; k < 3; ++k) m[static_cast<std::size_t>(e)] += R[idx[e][0]][k] * lambda[k] * R[idx[e][1]][k];
  const SymmetricEigen eig = symmetric_eigen(m);
  for (int k = 0; k < 3; ++k) {
    CHECK(eig.values[static_cast<std::size_t>(k)] == doctest::Approx(lambda[k]).epsilon(1e-12));
    double dot_column = 0;  // the eigenvector is ± column k of R
    for (int r = 0; r < 3; ++r) dot_column += eig.vectors[static_cast<std::size_t>(k)][static_cast<std::size_t>(r)] * R[r][k];
    CHECK(std::abs(dot_column) == doctest::Approx(1).epsilon(1e-12));
  }
  const SymmetricEigen zero = symmetric_eigen({0, 0, 0, 0, 0, 0});
  for (double v : zero.values) CHECK(v == 0);
  const SymmetricEigen repeated = symmetric_eigen({2, 0, 0, 2, 0, 2});
  for (double v : repeated.values) CHECK(v == 2);
}

TEST_CASE("anisotropy: a lattice's interior is isotropic, k_s scaled") {
  const auto p = params();
  const auto points = lattice(true, true);
  const ParticleKernel k = kernel_of({0, 0, 0}, points, p);
  CHECK_FALSE(k.spherical);
  // Cubic symmetry: C = λ I with λ the weighted variance; Σ̃ = k_s λ / (0.15 R²) on every axis.
  const double axis = p.k_s * variance_x(points, 2 * d) / reference_variance(2 * d);
  check_diagonal(k, 1 / axis, 1 / axis, 1 / axis);
  CHECK(axis / p.k_s == doctest::Approx(1).epsilon(0.05));  // the continuum's reference variance fits the lattice
  CHECK(norm(k.centre) < 1e-6f);
}

TEST_CASE("anisotropy: a plane flattens the kernel along its normal by k_r") {
  const auto p = params();
  const auto points = lattice(true, false);
  const ParticleKernel k = kernel_of({0, 0, 0}, points, p);
  const double axis = p.k_s * variance_x(points, 2 * d) / reference_variance(2 * d);
  // C = diag(λ, λ, 0): the third eigenvalue is clamped to λ / k_r.
  check_diagonal(k, 1 / axis, 1 / axis, p.k_r / axis);
  CHECK(k.reach[2] == doctest::Approx(axis / p.k_r).epsilon(1e-5));
  CHECK(k.reach[0] == doctest::Approx(axis).epsilon(1e-5));
}

TEST_CASE("anisotropy: flat neighbourhoods get k_s_flat and their long axes flat_stretch; isotropic ones k_s") {
  AnisotropyParams p = params();
  p.k_s = 1.2;
  p.k_s_flat = 1.5;
  p.flat_stretch = 1.8;
  p.max_stretch = 4;  // no axis reaches the cap here
  const auto interior = lattice(true, true);
  const double interior_axis = p.k_s * variance_x(interior, 2 * d) / reference_variance(2 * d);
  check_diagonal(kernel_of({0, 0, 0}, interior, p), 1 / interior_axis, 1 / interior_axis, 1 / interior_axis);
  // A plane: the third eigenvalue at the clamp, so flatness 1: the in-plane axes get
  // k_s_flat·flat_stretch, the normal k_s_flat alone.
  const auto plane = lattice(true, false);
  const double lambda = variance_x(plane, 2 * d) / reference_variance(2 * d);
  const double along = p.k_s_flat * p.flat_stretch * lambda, across = p.k_s_flat * lambda / p.k_r;
  check_diagonal(kernel_of({0, 0, 0}, plane, p), 1 / along, 1 / along, 1 / across);
  // In between (a slab two layers thick, seen from its middle layer): scale and stretch in between.
  std::vector<Vec3f> slab = plane;
  for (const Vec3f& q : plane)
    if (squared_norm(q + Vec3f{0, 0, 1}) < 4 * d * d) slab.push_back(q + Vec3f{0, 0, 1});
  // The axes are x, y, z (the slab's symmetry); the unscaled ones are the clamped eigenvalues.
  AnisotropyParams plain = params();
  plain.max_stretch = 4;
  const ParticleKernel mid = kernel_of({0, 0, 0}, slab, p), unscaled = kernel_of({0, 0, 0}, slab, plain);
  const double a = unscaled.reach[0], c = unscaled.reach[2];
  REQUIRE(c < a);
  REQUIRE(c > a / p.k_r);
  const double position = (c / a - 1 / p.k_r) / (1 - 1 / p.k_r), flatness = 1 - position;
  const double scale = p.k_s + (p.k_s_flat - p.k_s) * flatness;
  CHECK(mid.reach[0] / a == doctest::Approx(scale * (1 + (p.flat_stretch - 1) * flatness)).epsilon(1e-5));
  CHECK(mid.reach[2] / c == doctest::Approx(scale * (1 + (p.flat_stretch - 1) * flatness * position)).epsilon(1e-5));
  CHECK(mid.reach[2] / c > p.k_s);
  CHECK(mid.reach[0] / a > mid.reach[2] / c);  // the long axes stretched more than the normal
}

TEST_CASE("anisotropy: a line stretches along itself") {
  const auto p = params();
  const auto points = lattice(false, false);  // (−1, 0, 0), (0, 0, 0), (1, 0, 0)
  AnisotropyParams few = p;
  few.min_neighbors = 1;
  const ParticleKernel k = kernel_of({0, 0, 0}, points, few);
  const double axis = std::min(p.max_stretch, p.k_s * variance_x(points, 2 * d) / reference_variance(2 * d));
  check_diagonal(k, 1 / axis, p.k_r / axis, p.k_r / axis);
  CHECK_FALSE(k.spherical);
}

TEST_CASE("anisotropy: a plane at any orientation has its normal as the short axis") {
  const Vec3f n = normalized(Vec3f{1, 1, 1});
  const Vec3f u = normalized(cross(n, Vec3f{0, 0, 1})), v = cross(n, u);
  std::vector<Vec3f> points;
  for (const Vec3f& q : lattice(true, false)) points.push_back(q.x * u + q.y * v);
  const ParticleKernel k = kernel_of({0, 0, 0}, points, params());
  // A·n = (k_r / Σ̃) n: n is the eigenvector with A's largest eigenvalue.
  const Vec3f An{k.A[0] * n.x + k.A[1] * n.y + k.A[2] * n.z, k.A[1] * n.x + k.A[3] * n.y + k.A[4] * n.z,
                 k.A[2] * n.x + k.A[4] * n.y + k.A[5] * n.z};
  const Vec3f An_u{k.A[0] * u.x + k.A[1] * u.y + k.A[2] * u.z, k.A[1] * u.x + k.A[3] * u.y + k.A[4] * u.z,
                   k.A[2] * u.x + k.A[4] * u.y + k.A[5] * u.z};
  CHECK(norm(cross(An, n)) < 1e-4f * norm(An));
  CHECK(norm(An) == doctest::Approx(params().k_r * norm(An_u)).epsilon(1e-4));
}

TEST_CASE("anisotropy: isolated and degenerate neighbourhoods give finite spheres") {
  const auto p = params();
  const auto expect_sphere = [&](const ParticleKernel& k) {
    CHECK(k.spherical);
    check_diagonal(k, 1 / p.k_n, 1 / p.k_n, 1 / p.k_n);
    for (float r : k.reach) CHECK(r == doctest::Approx(p.k_n));
    CHECK(is_finite(k.centre));
  };
  expect_sphere(kernel_of({0, 0, 0}, {}, p));                                    // no neighbours at all
  expect_sphere(kernel_of({0, 0, 0}, std::vector<Vec3f>{{0, 0, 0}}, p));         // only itself
  expect_sphere(kernel_of({0, 0, 0}, std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}}, p));  // one neighbour
  expect_sphere(kernel_of({0, 0, 0}, std::vector<Vec3f>(9, Vec3f{0.5f, 0, 0}), p));  // duplicates on one spot
  expect_sphere(kernel_of({0, 0, 0}, std::vector<Vec3f>(9, Vec3f{0, 0, 0}), p));     // duplicates of itself
  expect_sphere(kernel_of({0, 0, 0}, std::vector<Vec3f>{{5, 0, 0}, {0, 6, 0}}, p));  // all beyond the radius
  // Collinear (a line of 9) and coplanar neighbourhoods: finite ellipsoids within the stretch bound.
  std::vector<Vec3f> line;
  for (int i = -4; i <= 4; ++i) line.push_back({0.2f * static_cast<float>(i), 0, 0});
  const ParticleKernel k = kernel_of({0, 0, 0}, line, p);
  CHECK_FALSE(k.spherical);
  for (float a : k.A) CHECK(std::isfinite(a));
  for (float r : k.reach) CHECK(r <= p.max_stretch + 1e-6);
}

TEST_CASE("anisotropy: the centre moves by λ towards the weighted mean of the neighbours") {
  auto p = params();
  const std::vector<Vec3f> one_sided{{0, 0, 0}, {1, 0, 0}};  // the particle itself and one to the right
  p.min_neighbors = 0;
  const ParticleKernel k = kernel_of({0, 0, 0}, one_sided, p);
  // Weights 1 (itself) and 1 − (1/2)³ = 7/8: the mean is (7/8)/(15/8) = 7/15 along x.
  CHECK(k.centre.x == doctest::Approx(p.lambda * 7.0 / 15.0).epsilon(1e-6));
  CHECK(k.centre.y == 0);
}

namespace {
std::unique_ptr<surfrec::neighbors::NeighborSearch> sorted_grid_search() {
  const auto* entry = surfrec::neighbors::neighbor_search_registry().find("sorted_grid");
  REQUIRE(entry != nullptr);
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/neighbor_search/params");
  auto search = entry->factory(reader);
  reader.finish();
  return search;
}

// The angle (radians) between a kernel's short axis (A's largest eigenvalue) and the z axis.
double normal_tilt(const ParticleKernel& k) {
  const std::array<double, 6> A{k.A[0], k.A[1], k.A[2], k.A[3], k.A[4], k.A[5]};
  const SymmetricEigen e = symmetric_eigen(A);
  return std::acos(std::min(1.0, std::abs(e.vectors[0][2])));
}
}  // namespace

TEST_CASE("anisotropy: covariance smoothing steadies a jittered plane's normals and keeps a lattice's kernels") {
  // Two layers of a jittered lattice (a flat surface with the layer below it), and an unjittered
  // block of lattice, spacing d; neighbourhoods of radius 2d.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.25f, 0.25f);
  std::vector<Vec3f> slab, block;
  for (int i = 0; i < 24; ++i)
    for (int j = 0; j < 24; ++j)
      for (int k = 0; k < 2; ++k) slab.push_back({i + u(rng), j + u(rng), k + u(rng)});
  for (int i = 0; i < 14; ++i)
    for (int j = 0; j < 14; ++j)
      for (int k = 0; k < 14; ++k) block.push_back({static_cast<float>(i), static_cast<float>(j), static_cast<float>(k)});
  auto p = params();
  const auto mean_tilt = [&](int passes) {
    p.covariance_smoothing = passes;
    auto search = sorted_grid_search();
    search->build(slab, p.neighborhood_radius, null_context());
    const auto kernels = compute_kernels(slab, *search, p, null_context());
    double sum = 0;
    int count = 0;
    for (std::size_t i = 0; i < slab.size(); ++i) {
      const Vec3f x = slab[i];
      if (x.z < 0.5f || x.x < 4 || x.x > 19 || x.y < 4 || x.y > 19) continue;  // the top layer, away from edges
      REQUIRE_FALSE(kernels[i].spherical);
      sum += normal_tilt(kernels[i]), ++count;
    }
    return sum / count;
  };
  const double raw = mean_tilt(0), smoothed = mean_tilt(2);
  MESSAGE("mean tilt of the top layer's normals: " << raw << " rad raw, " << smoothed << " rad after 2 passes");
  CHECK(smoothed < 0.6 * raw);
  CHECK(mean_tilt(0) == raw);  // deterministic

  p.covariance_smoothing = 2;
  auto search = sorted_grid_search();
  search->build(block, p.neighborhood_radius, null_context());
  const auto smoothed_block = compute_kernels(block, *search, p, null_context());
  p.covariance_smoothing = 0;
  const auto raw_block = compute_kernels(block, *search, p, null_context());
  // Six spacings from every face (three neighbourhood radii: the covariance and two passes) all
  // the covariances averaged are equal, and so is their mean.
  int deep = 0;
  for (std::size_t i = 0; i < block.size(); ++i) {
    const Vec3f x = block[i];
    if (std::min({x.x, x.y, x.z}) < 6 || std::max({x.x, x.y, x.z}) > 7) continue;
    ++deep;
    for (int c = 0; c < 6; ++c)
      CHECK(smoothed_block[i].A[static_cast<std::size_t>(c)] ==
            doctest::Approx(raw_block[i].A[static_cast<std::size_t>(c)]).epsilon(1e-5));
  }
  CHECK(deep == 8);
}

namespace {
// A search that counts the particles it was queried for.
class CountingSearch final : public neighbors::NeighborSearch {
 public:
  explicit CountingSearch(const neighbors::NeighborSearch& inner) : inner_(inner) {}
  std::string name() const override { return "counting"; }
  void build(std::span<const Vec3f>, float, Context&) override {}
  void query(std::size_t first, std::size_t last, neighbors::NeighborList& out) const override {
    queried += last - first;
    inner_.query(first, last, out);
  }
  mutable std::size_t queried = 0;

 private:
  const neighbors::NeighborSearch& inner_;
};
}  // namespace

TEST_CASE("anisotropy: the smoothing passes give the same kernels over kept lists as over new queries") {
  // More particles than one batch of queries (16,384), so that the lists are kept over several
  // batches, dropped part way, or not kept at all.
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  std::vector<Vec3f> x;
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 32; ++j)
      for (int k = 0; k < 24; ++k) x.push_back({i + u(rng), j + u(rng), k + u(rng)});
  REQUIRE(x.size() > 16384);
  auto p = params();
  p.covariance_smoothing = 2;
  auto search = sorted_grid_search();
  search->build(x, p.neighborhood_radius, null_context());
  p.kept_list_bytes = std::size_t{256} << 20;
  CountingSearch counting(*search);
  const auto kept = compute_kernels(x, counting, p, null_context(), nullptr, nullptr);
  CHECK(counting.queried == x.size());  // one pass of queries, the smoothing passes on the kept lists
  neighbors::NeighborList first_batch;
  search->query(0, 16384, first_batch);
  const std::size_t first_batch_bytes =
      first_batch.indices.size() * sizeof(std::uint32_t) + (x.size() + 1) * sizeof(std::uint64_t);
  for (const std::size_t limit : {std::size_t{0}, first_batch_bytes + 1000}) {
    CAPTURE(limit);
    p.kept_list_bytes = limit;  // none kept; the first batch kept, the second one too many
    counting.queried = 0;
    const auto queried = compute_kernels(x, counting, p, null_context(), nullptr, nullptr);
    CHECK(counting.queried == 3 * x.size());  // every pass queries: the first and two smoothing passes
    REQUIRE(queried.size() == kept.size());
    bool same = true;
    for (std::size_t i = 0; i < kept.size(); ++i)
      same = same && queried[i].A == kept[i].A && queried[i].det == kept[i].det && queried[i].centre == kept[i].centre;
    CHECK(same);
  }
}

namespace {
// A jittered slab of `layers` layers (spacing d, z = 0 … layers − 1), 24 × 24 wide.
std::vector<Vec3f> jittered_slab(int layers, unsigned seed, float amplitude = 0.25f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-amplitude, amplitude);
  std::vector<Vec3f> out;
  for (int i = 0; i < 24; ++i)
    for (int j = 0; j < 24; ++j)
      for (int k = 0; k < layers; ++k) out.push_back({i + u(rng), j + u(rng), k + u(rng)});
  return out;
}

// Mean and standard deviation of the centres' z over the particles of layer `k`, away from the edges.
std::pair<double, double> layer_heights(const std::vector<Vec3f>& x, const std::vector<ParticleKernel>& kernels,
                                        int k) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::abs(x[i].z - k) > 0.5f || x[i].x < 5 || x[i].x > 18 || x[i].y < 5 || x[i].y > 18) continue;
    const double z = kernels[i].centre.z;
    sum += z, sum2 += z * z, ++n;
  }
  const double mean = sum / n;
  return {mean, std::sqrt(std::max(sum2 / n - mean * mean, 0.0))};
}

std::vector<ParticleKernel> kernels_with(const std::vector<Vec3f>& x, const AnisotropyParams& p,
                                         std::vector<float>* densities = nullptr,
                                         const kernels::KernelTable* table = nullptr) {
  auto search = sorted_grid_search();
  search->build(x, p.neighborhood_radius, null_context());
  return compute_kernels(x, *search, p, null_context(), table, densities);
}
}  // namespace

TEST_CASE("anisotropy: the surface passes level a jittered top face without sinking it") {
  const auto x = jittered_slab(5, 21);
  AnisotropyParams off = params(), on = params();
  on.surface_covariance = 6;
  on.surface_smoothing = 8;
  on.surface_max_shift = 0.25;  // half a spacing: the cap is not what is tested here
  const auto plain = kernels_with(x, off), levelled = kernels_with(x, on);
  const auto [mean_off, spread_off] = layer_heights(x, plain, 4);
  const auto [mean_on, spread_on] = layer_heights(x, levelled, 4);
  MESSAGE("top layer centres: spread " << spread_off << " → " << spread_on << ", mean " << mean_off << " → " << mean_on);
  CHECK(spread_on < 0.5 * spread_off);
  CHECK(std::abs(mean_on - mean_off) < 0.06 * d);  // moved along the normal to the layer's mean, not down
  // The interior (the middle layer) is not a surface: its centres stay where eq. 6 put them.
  std::size_t moved_inside = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::abs(x[i].z - 2) < 0.5f && x[i].x > 3 && x[i].x < 20 && x[i].y > 3 && x[i].y < 20)
      moved_inside += !(levelled[i].centre == plain[i].centre);
  CHECK(moved_inside == 0);
}

TEST_CASE("anisotropy: the surface passes keep a two-layer sheet's faces apart and move no centre past the cap") {
  // Each face's normal points away from the other (turned outwards), so the faces never average
  // with each other; without that the sheet would close in on its middle.
  const auto x = jittered_slab(2, 22, 0.1f);
  AnisotropyParams p = params();
  p.surface_covariance = 6;
  p.surface_smoothing = 8;
  p.surface_max_shift = 0.05;  // a tenth of a spacing with R = 2d
  const auto plain = kernels_with(x, params()), levelled = kernels_with(x, p);
  const double gap_off = layer_heights(x, plain, 1).first - layer_heights(x, plain, 0).first;
  const double gap_on = layer_heights(x, levelled, 1).first - layer_heights(x, levelled, 0).first;
  MESSAGE("distance between the faces' centres: " << gap_off << " → " << gap_on);
  CHECK(gap_on > 0.95 * gap_off);
  double largest = 0;
  for (std::size_t i = 0; i < x.size(); ++i) largest = std::max(largest, static_cast<double>(norm(levelled[i].centre - plain[i].centre)));
  CHECK(largest <= p.surface_max_shift * p.neighborhood_radius * (1 + 1e-5) + 1e-6);
  CHECK(largest > 0);
}

TEST_CASE("anisotropy: with the surface passes the densities are those of the particles where they moved") {
  // The kernels' densities against a direct sum at positions moved as the centres were (the
  // centres move by eq. 6 too; the surface passes' steps are the difference to the kernels
  // without them, which share eq. 6).
  const auto x = jittered_slab(4, 23);
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/kernel/params");
  const auto kernel = surfrec::kernels::kernel_registry().find("cubic_spline")->factory(reader);
  const kernels::KernelTable table = kernel->make_table(static_cast<float>(d));
  AnisotropyParams p = params(), off = params();
  p.neighborhood_radius = off.neighborhood_radius = table.support();
  p.surface_covariance = 6;
  p.surface_smoothing = 8;
  std::vector<float> rho, rho_off;
  const auto levelled = kernels_with(x, p, &rho, &table);
  // Without surface_smoothing the covariance passes still run: the same eq. 6 centres.
  AnisotropyParams same_centres = p;
  same_centres.surface_smoothing = 0;
  const auto plain = kernels_with(x, same_centres, &rho_off, &table);
  std::vector<Vec3f> moved(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) moved[i] = x[i] + (levelled[i].centre - plain[i].centre);
  double worst = 0;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double direct = 0;
    for (std::size_t j = 0; j < x.size(); ++j)
      if (squared_norm(x[j] - x[i]) < table.support() * table.support()) direct += table.value(squared_norm(moved[j] - moved[i]));
    worst = std::max(worst, std::abs(direct - rho[i]) / direct);
    differ += rho[i] != rho_off[i];
  }
  CHECK(worst < 1e-5);
  CHECK(differ > 0);
}

TEST_CASE("anisotropy: kernels and densities made in the search's storage order are those of the particles' own") {
  // The sorted grid hands compute_kernels() its spatial order (every pass then reads neighbours
  // near in memory); the same search without it (CountingSearch forwards no order) works in the
  // particles' order. Every pass sums the same terms in the same order: identical bits.
  const auto x = jittered_slab(6, 29);
  std::vector<Vec3f> shuffled = x;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(3));
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/kernel/params");
  const auto kernel = surfrec::kernels::kernel_registry().find("cubic_spline")->factory(reader);
  const kernels::KernelTable table = kernel->make_table(static_cast<float>(d));
  for (const bool surface : {false, true}) {
    CAPTURE(surface);
    AnisotropyParams p = params();
    p.neighborhood_radius = table.support();
    p.covariance_smoothing = 2;
    p.surface_covariance = surface ? 4 : 0;
    p.surface_smoothing = surface ? 6 : 0;
    auto search = sorted_grid_search();
    search->build(shuffled, p.neighborhood_radius, null_context());
    REQUIRE(search->storage_order().size() == shuffled.size());
    std::vector<float> rho_stored, rho_own;
    const auto stored = compute_kernels(shuffled, *search, p, null_context(), &table, &rho_stored);
    const CountingSearch own_order(*search);
    const auto own = compute_kernels(shuffled, own_order, p, null_context(), &table, &rho_own);
    REQUIRE(stored.size() == own.size());
    bool same = rho_stored == rho_own;
    for (std::size_t i = 0; i < own.size(); ++i)
      same = same && stored[i].A == own[i].A && stored[i].det == own[i].det && stored[i].centre == own[i].centre &&
             stored[i].reach == own[i].reach && stored[i].spherical == own[i].spherical;
    CHECK(same);
  }
}

TEST_CASE("anisotropy: with λ = 0 (no mean to orient the normals by) the surface passes still level a sheet") {
  // One layer: every particle sits at its neighbours' mean along the normal, so no normal is
  // oriented and neighbours count by |n_i · n_j|; a wrong sign taken as an orientation would
  // leave about half of each particle's neighbours out.
  const auto x = jittered_slab(1, 24);
  AnisotropyParams off = params(), on = params();
  off.lambda = on.lambda = 0;
  on.surface_smoothing = 8;
  on.surface_max_shift = 0.25;
  const auto [mean_off, spread_off] = layer_heights(x, kernels_with(x, off), 0);
  const auto [mean_on, spread_on] = layer_heights(x, kernels_with(x, on), 0);
  MESSAGE("one-layer sheet, λ = 0: spread " << spread_off << " → " << spread_on);
  CHECK(spread_on < 0.5 * spread_off);
  CHECK(std::abs(mean_on - mean_off) < 0.05 * d);
}

TEST_CASE("anisotropy: the surface passes' links are reserved in the memory budget") {
  // A one-layer sheet: every particle is flat, with about a dozen same-surface neighbours. The
  // kernels fit; the links (8 bytes each) are what a tight budget refuses, by name.
  const auto x = jittered_slab(1, 25);
  AnisotropyParams p = params();
  p.surface_smoothing = 4;
  auto search = sorted_grid_search();
  search->build(x, p.neighborhood_radius, null_context());
  MemoryBudget roomy;
  const auto kernels = compute_kernels(x, *search, p, null_context(), nullptr, nullptr, &roomy);
  CHECK(kernels.size() == x.size());
  CHECK(roomy.in_use() == 0);  // given back with the links
  const std::uint64_t least = x.size() * (4 + 8 + 4 * (4 + 4));  // each flat particle links at least 4
  MESSAGE("links reserved at the peak: " << roomy.peak() << " bytes for " << x.size() << " flat particles");
  CHECK(roomy.peak() >= least);
  MemoryBudget tight(roomy.peak() - 1);
  try {
    compute_kernels(x, *search, p, null_context(), nullptr, nullptr, &tight);
    FAIL("expected the budget to refuse the links");
  } catch (const InvalidInput& e) {
    const std::string message = e.what();
    CHECK(message.find("surface passes' links") != std::string::npos);
    CHECK(message.find("surface_smoothing") != std::string::npos);
  }
  CHECK(tight.in_use() == 0);
}

TEST_CASE("anisotropy: the Gershgorin shortcut only ever skips neighbourhoods the decomposition calls not flat") {
  // Random covariances around the isotropic one, from nearly diagonal to strongly coupled: whenever
  // surely_not_flat() says so, the eigenvalues give a flatness below surface_flatness.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> diagonal(0.5, 1.5), coupling(-1.0, 1.0);
  AnisotropyParams p = params();
  std::size_t skipped = 0, total = 0;
  for (const double spread : {0.02, 0.1, 0.3})
    for (const double flat : {0.1, 0.3, 0.6})
      for (int n = 0; n < 3000; ++n, ++total) {
        p.surface_flatness = flat;
        const std::array<double, 6> m{diagonal(rng), spread * coupling(rng), spread * coupling(rng),
                                      diagonal(rng), spread * coupling(rng), diagonal(rng)};
        if (!surely_not_flat(m, p)) continue;
        ++skipped;
        const auto lambda = symmetric_eigen(m).values;  // descending
        const double kr = p.k_r, clamped = std::max(lambda[2], lambda[0] / kr);
        const double flatness = 1 - std::clamp((clamped / lambda[0] - 1 / kr) / (1 - 1 / kr), 0.0, 1.0);
        REQUIRE(flatness < flat);
      }
  MESSAGE(skipped << " of " << total << " covariances skipped");
  CHECK(skipped > total / 10);
}
