#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/density.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

using surfrec::Vec3f;

namespace {

std::unique_ptr<surfrec::kernels::Kernel> make_kernel(const std::string& name) {
  const auto* entry = surfrec::kernels::kernel_registry().find(name);
  REQUIRE(entry != nullptr);
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/kernel/params");
  auto kernel = entry->factory(reader);
  reader.finish();
  return kernel;
}

// A search's query() alone: no storage order of its own, so that callers work in particle order.
class OwnOrder final : public surfrec::neighbors::NeighborSearch {
 public:
  explicit OwnOrder(const surfrec::neighbors::NeighborSearch& inner) : inner_(inner) {}
  std::string name() const override { return "own_order"; }
  void build(std::span<const Vec3f>, float, surfrec::Context&) override {}
  void query(std::size_t first, std::size_t last, surfrec::neighbors::NeighborList& out) const override {
    inner_.query(first, last, out);
  }

 private:
  const surfrec::neighbors::NeighborSearch& inner_;
};

std::unique_ptr<surfrec::neighbors::NeighborSearch> make_search(const std::string& name) {
  const auto* entry = surfrec::neighbors::neighbor_search_registry().find(name);
  REQUIRE(entry != nullptr);
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/neighbor_search/params");
  auto search = entry->factory(reader);
  reader.finish();
  return search;
}

/// m³ particles on a cubic lattice of spacing d, optionally jittered by up to `jitter`·d.
std::vector<Vec3f> lattice(int m, float d, Vec3f origin, float jitter = 0.0f, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter * d, jitter * d);
  std::vector<Vec3f> p;
  p.reserve(static_cast<std::size_t>(m) * m * m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        Vec3f x = origin + d * Vec3f{static_cast<float>(i), static_cast<float>(j), static_cast<float>(k)};
        if (jitter > 0) x += Vec3f{u(rng), u(rng), u(rng)};
        p.push_back(x);
      }
  return p;
}

/// Σ_j table(|x_i − x_j|²) over all particles, in double.
double direct_density(const std::vector<Vec3f>& p, std::size_t i, const surfrec::kernels::KernelTable& table) {
  double sum = 0.0;
  for (const Vec3f& q : p) sum += table.value(surfrec::squared_norm(q - p[i]));
  return sum;
}

/// Σ_j W(|x_i − x_j|) with the analytic kernel, in double.
double analytic_density(const std::vector<Vec3f>& p, std::size_t i, const surfrec::kernels::Kernel& kernel, double h) {
  double sum = 0.0;
  for (const Vec3f& q : p) sum += kernel.value(static_cast<double>(surfrec::norm(q - p[i])), h);
  return sum;
}

class RecordingContext : public surfrec::Context {
 public:
  std::vector<std::string> stages;
  std::uint64_t total = 0, done = 0;
  int advances = 0;
  void begin_stage(std::string_view name, std::uint64_t t) override {
    stages.emplace_back(name);
    total = t;
  }
  void advance(std::uint64_t n) override {
    done += n;
    ++advances;
  }
};

}  // namespace

TEST_CASE("an interior lattice particle has density ~ 1/d^3 and equals the direct sum") {
  const int m = 11;
  const float d = 0.05f;
  const auto p = lattice(m, d, Vec3f{-0.2f, 0.3f, 1.0f});
  const double h = 1.2 * d;
  const auto kernel = make_kernel("cubic_spline");
  const auto table = kernel->make_table(h);
  const std::size_t centre = static_cast<std::size_t>((5 * m + 5) * m + 5);

  for (const auto& search_name : surfrec::neighbors::neighbor_search_registry().names()) {
    CAPTURE(search_name);
    auto search = make_search(search_name);
    search->build(p, table.support(), surfrec::null_context());
    RecordingContext ctx;
    const std::vector<float> rho = surfrec::levelset::compute_densities(p, *search, table, ctx);
    REQUIRE(rho.size() == p.size());
    CHECK(ctx.stages == std::vector<std::string>{"densities"});
    CHECK(ctx.total == p.size());
    CHECK(ctx.done == p.size());

    const double normalised = rho[centre] * std::pow(static_cast<double>(d), 3);
    MESSAGE(search_name << ": cubic spline, h = 1.2 d: interior density * d^3 = " << normalised);
    CHECK(std::abs(normalised - 1.0) < 0.03);
    // Equal to the direct brute-force sum over all particles, for every particle.
    double max_rel = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double direct = direct_density(p, i, table);
      max_rel = std::max(max_rel, std::abs(rho[i] - direct) / direct);
    }
    CHECK(max_rel < 1e-6);
    // And, to table accuracy, to the sum of the analytic kernel.
    const double analytic = analytic_density(p, centre, *kernel, h);
    CHECK(std::abs(rho[centre] - analytic) < 1e-5 * analytic);
    // A corner particle has itself and part of the neighbourhood only.
    CHECK(rho[0] > kernel->value(0.0, h));
    CHECK(rho[0] < 0.6 * rho[centre]);
  }
}

TEST_CASE("interior lattice densities for every kernel are ~ 1/d^3") {
  const int m = 13;
  const float d = 1.0f;
  const auto p = lattice(m, d, Vec3f{});
  const std::size_t centre = static_cast<std::size_t>((6 * m + 6) * m + 6);
  auto search = make_search("sorted_grid");
  for (const auto& name : surfrec::kernels::kernel_registry().names()) {
    const auto kernel = make_kernel(name);
    for (const double factor : {1.2, 2.0}) {
      const auto table = kernel->make_table(factor * d);
      search->build(p, table.support(), surfrec::null_context());
      const auto rho = surfrec::levelset::compute_densities(p, *search, table, surfrec::null_context());
      MESSAGE(name << ", h = " << factor << " d: interior density * d^3 = " << rho[centre]);
      CAPTURE(name);
      CAPTURE(factor);
      // Lattice sums converge to the integral (= 1) as h/d grows: measured 0.08 % (cubic spline,
      // poly6) to 1.7 % (Wendland C2) at h = 1.2 d, at most 0.06 % at h = 2 d.
      CHECK(std::abs(rho[centre] - 1.0) < (factor > 1.5 ? 0.002 : 0.03));
      CHECK(std::abs(rho[centre] - direct_density(p, centre, table)) < 1e-5 * rho[centre]);
    }
  }
}

TEST_CASE("densities are computed in several batches with progress, and honour cancellation") {
  // 42³ = 74,088 particles: two batches of the 65,536-particle query loop.
  const float d = 0.02f;
  const auto p = lattice(42, d, Vec3f{-1.0f, -0.5f, 3.0f}, 0.2f, 7);
  const auto kernel = make_kernel("cubic_spline");
  const auto table = kernel->make_table(1.2 * d);
  auto search = make_search("sorted_grid");
  search->build(p, table.support(), surfrec::null_context());

  RecordingContext ctx;
  const auto rho = surfrec::levelset::compute_densities(p, *search, table, ctx);
  REQUIRE(rho.size() == p.size());
  CHECK(ctx.stages == std::vector<std::string>{"densities"});
  CHECK(ctx.total == p.size());
  CHECK(ctx.done == p.size());
  CHECK(ctx.advances == 2);

  std::mt19937 rng(3);
  std::uniform_int_distribution<std::size_t> pick(0, p.size() - 1);
  double max_rel = 0.0;
  for (int k = 0; k < 300; ++k) {
    const std::size_t i = k < 4 ? std::size_t{65534} + static_cast<std::size_t>(k) : pick(rng);  // batch border too
    const double direct = direct_density(p, i, table);
    max_rel = std::max(max_rel, std::abs(rho[i] - direct) / direct);
  }
  MESSAGE("74,088 jittered particles: max relative difference to the direct sum " << max_rel);
  CHECK(max_rel < 1e-6);

  auto hash = make_search("spatial_hash");
  hash->build(p, table.support(), surfrec::null_context());
  const auto rho_hash = surfrec::levelset::compute_densities(p, *hash, table, surfrec::null_context());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    max_diff = std::max(max_diff, std::abs(static_cast<double>(rho_hash[i] - rho[i])) / rho[i]);
  CHECK(max_diff < 1e-6);

  // The sorted grid hands over its storage order; the same search without it gives the same bits.
  REQUIRE(search->storage_order().size() == p.size());
  const OwnOrder own_order(*search);
  CHECK(surfrec::levelset::compute_densities(p, own_order, table, surfrec::null_context()) == rho);

  RecordingContext cancelled;
  cancelled.request_cancel();
  CHECK_THROWS_AS(surfrec::levelset::compute_densities(p, *search, table, cancelled), surfrec::Cancelled);
}

TEST_CASE("densities of no particles, and of a lone particle") {
  const auto kernel = make_kernel("wendland_c2");
  const auto table = kernel->make_table(0.1);
  auto search = make_search("spatial_hash");
  const std::vector<Vec3f> none;
  search->build(none, table.support(), surfrec::null_context());
  CHECK(surfrec::levelset::compute_densities(none, *search, table, surfrec::null_context()).empty());

  const std::vector<Vec3f> one{{5, 5, 5}};
  search->build(one, table.support(), surfrec::null_context());
  const auto rho = surfrec::levelset::compute_densities(one, *search, table, surfrec::null_context());
  REQUIRE(rho.size() == 1);
  CHECK(rho[0] == doctest::Approx(kernel->value(0.0, 0.1)).epsilon(1e-6));
}
