#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "helpers/test_data.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/context.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

using surfrec::Vec3f;
using surfrec::neighbors::neighbor_search_registry;
using surfrec::neighbors::NeighborList;
using surfrec::neighbors::NeighborSearch;

namespace {

using Sets = std::vector<std::vector<std::uint32_t>>;

std::unique_ptr<NeighborSearch> make(const std::string& name) {
  const auto* entry = neighbor_search_registry().find(name);
  REQUIRE(entry != nullptr);
  surfrec::config::ParamReader reader(nlohmann::json::object(), "/neighbor_search/params");
  auto search = entry->factory(reader);
  reader.finish();
  REQUIRE(search != nullptr);
  return search;
}

/// The oracle, written independently of the library: all j with |x_i − x_j|² < r² (float, in the
/// same operation order as the library's test), for queries first … last−1.
Sets reference_sets(const std::vector<Vec3f>& p, float radius, std::size_t first, std::size_t last) {
  const float r2 = radius * radius;
  Sets sets(last - first);
#pragma omp parallel for schedule(dynamic, 16)
  for (std::ptrdiff_t q = 0; q < static_cast<std::ptrdiff_t>(last - first); ++q) {
    const Vec3f a = p[first + static_cast<std::size_t>(q)];
    for (std::size_t j = 0; j < p.size(); ++j) {
      const float dx = p[j].x - a.x, dy = p[j].y - a.y, dz = p[j].z - a.z;
      if (dx * dx + dy * dy + dz * dz < r2) sets[static_cast<std::size_t>(q)].push_back(static_cast<std::uint32_t>(j));
    }
  }
  return sets;
}

/// Sorted per-query sets of a NeighborList; checks its CSR structure on the way.
Sets to_sets(const NeighborList& list) {
  REQUIRE(!list.offsets.empty());
  REQUIRE(list.offsets.front() == 0);
  REQUIRE(list.offsets.back() == list.indices.size());
  Sets sets(list.size());
  for (std::size_t q = 0; q < list.size(); ++q) {
    REQUIRE(list.offsets[q] <= list.offsets[q + 1]);
    sets[q].assign(list.indices.begin() + static_cast<std::ptrdiff_t>(list.offsets[q]),
                   list.indices.begin() + static_cast<std::ptrdiff_t>(list.offsets[q + 1]));
    std::sort(sets[q].begin(), sets[q].end());
  }
  return sets;
}

Sets query_sets(const NeighborSearch& search, std::size_t first, std::size_t last) {
  NeighborList list;
  search.query(first, last, list);
  REQUIRE(list.size() == last - first);
  return to_sets(list);
}

/// Compares every registered search with the oracle on queries first … last−1 and returns the
/// mean neighbour count.
double check_all_searches(const std::vector<Vec3f>& p, float radius, std::size_t first, std::size_t last) {
  const Sets expected = reference_sets(p, radius, first, last);
  std::size_t total = 0;
  for (std::size_t q = 0; q < expected.size(); ++q) {
    // self included
    REQUIRE(std::binary_search(expected[q].begin(), expected[q].end(), static_cast<std::uint32_t>(first + q)));
    total += expected[q].size();
  }
  for (const auto& name : neighbor_search_registry().names()) {
    CAPTURE(name);
    auto search = make(name);
    CHECK(search->name() == name);
    search->build(p, radius, surfrec::null_context());
    const Sets got = query_sets(*search, first, last);
    std::size_t mismatches = 0;
    for (std::size_t q = 0; q < expected.size(); ++q) mismatches += got[q] != expected[q] ? 1 : 0;
    CHECK(mismatches == 0);
  }
  return expected.empty() ? 0.0 : static_cast<double>(total) / static_cast<double>(expected.size());
}

std::vector<Vec3f> uniform_points(std::size_t n, std::uint32_t seed, Vec3f offset, float extent) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<Vec3f> p(n);
  for (auto& x : p) x = Vec3f{u(rng), u(rng), u(rng)} + offset;
  return p;
}

std::vector<Vec3f> clustered_points(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<Vec3f> p;
  for (int c = 0; c < 6; ++c) {
    const Vec3f centre{u(rng), u(rng), u(rng)};
    const float spread = 0.02f + 0.1f * static_cast<float>(c);
    for (int k = 0; k < 500; ++k) p.push_back(centre + spread * Vec3f{g(rng), g(rng), g(rng)});
  }
  // Duplicates, and points exactly on cell boundaries (multiples of the radius 0.1).
  for (int k = 0; k < 50; ++k) p.push_back(p[static_cast<std::size_t>(k * 7)]);
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) p.push_back(Vec3f{0.1f * static_cast<float>(i), 0.1f * static_cast<float>(j), 0.0f});
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

class CountingContext : public surfrec::Context {
 public:
  int polls = 0;
  bool cancelled() const override {
    ++const_cast<CountingContext*>(this)->polls;
    return Context::cancelled();
  }
};

}  // namespace

TEST_CASE("the neighbour search registry holds the three built-in searches") {
  const std::vector<std::string> expected{"brute_force", "sorted_grid", "spatial_hash"};
  CHECK(neighbor_search_registry().names() == expected);
}

TEST_CASE("every search returns exactly the brute-force neighbour sets on random points") {
  struct Case {
    std::uint32_t seed;
    Vec3f offset;
    float extent, radius;
  };
  const Case cases[] = {
      {1, {0, 0, 0}, 1.0f, 0.15f},             // around the origin: negative and positive coordinates
      {2, {-5.0f, -7.5f, -2.0f}, 0.5f, 0.1f},  // all negative
      {3, {1e3f, 1e3f, -1e3f}, 1.0f, 0.2f},    // far from the origin
      {4, {0, 0, 0}, 10.0f, 0.5f},             // sparse: few neighbours
      {5, {1e3f, 0, 0}, 0.3f, 0.064f},
  };
  for (const auto& c : cases) {
    CAPTURE(c.seed);
    const auto p = uniform_points(3000, c.seed, c.offset, c.extent);
    const double mean = check_all_searches(p, c.radius, 0, p.size());
    MESSAGE("seed " << c.seed << ": mean neighbour count " << mean);
  }
}

TEST_CASE("every search is exact on clustered points with duplicates and points on cell boundaries") {
  for (const std::uint32_t seed : {11u, 12u}) {
    const auto p = clustered_points(seed);
    const double mean = check_all_searches(p, 0.1f, 0, p.size());
    MESSAGE("clustered seed " << seed << ": " << p.size() << " points, mean neighbour count " << mean);
  }
  // A lattice whose spacing equals the radius: the axis neighbours lie at distance ~r exactly.
  std::vector<Vec3f> lattice;
  for (int i = -5; i < 5; ++i)
    for (int j = -5; j < 5; ++j)
      for (int k = -5; k < 5; ++k)
        lattice.push_back(
            Vec3f{0.25f * static_cast<float>(i), 0.25f * static_cast<float>(j), 0.25f * static_cast<float>(k)});
  check_all_searches(lattice, 0.25f, 0, lattice.size());
  check_all_searches(lattice, std::nextafter(0.25f, 1.0f), 0, lattice.size());
}

TEST_CASE("every search is exact for query ranges that do not start at 0") {
  const auto p = uniform_points(4000, 21, Vec3f{-0.3f, 0.2f, 5.0f}, 1.0f);
  const float radius = 0.12f;
  const Sets all = reference_sets(p, radius, 0, p.size());
  for (const auto& name : neighbor_search_registry().names()) {
    CAPTURE(name);
    auto search = make(name);
    search->build(p, radius, surfrec::null_context());
    const std::pair<std::size_t, std::size_t> ranges[] = {{1, 2}, {17, 1500}, {1234, 4000}, {3999, 4000}, {2000, 2000}};
    for (const auto& range : ranges) {
      const std::size_t first = range.first, last = range.second;
      CAPTURE(first);
      const Sets got = query_sets(*search, first, last);
      for (std::size_t q = 0; q < got.size(); ++q) REQUIRE(got[q] == all[first + q]);
    }
    // Consecutive batches reuse the output list.
    NeighborList list;
    for (std::size_t first = 0; first < p.size(); first += 999) {
      const std::size_t last = std::min(p.size(), first + 999);
      search->query(first, last, list);
      const Sets got = to_sets(list);
      for (std::size_t q = 0; q < got.size(); ++q) REQUIRE(got[q] == all[first + q]);
    }
    CHECK_THROWS_AS(search->query(0, p.size() + 1, list), surfrec::InvalidInput);
    CHECK_THROWS_AS(search->query(10, 5, list), surfrec::InvalidInput);
  }
}

TEST_CASE("query_stored gives query()'s lists in the search's storage order, neighbour for neighbour") {
  const auto p = uniform_points(5000, 41, Vec3f{-0.4f, 0.1f, 2.0f}, 1.0f);
  const float radius = 0.11f;
  for (const auto& name : neighbor_search_registry().names()) {
    CAPTURE(name);
    auto search = make(name);
    search->build(p, radius, surfrec::null_context());
    const auto order = search->storage_order();
    const auto stored = search->stored_positions();
    REQUIRE(order.size() == stored.size());
    // Without an order of its own the stored numbering is the particles' own.
    std::vector<std::uint32_t> identity(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) identity[i] = static_cast<std::uint32_t>(i);
    const std::span<const std::uint32_t> to_particle = order.empty() ? std::span<const std::uint32_t>(identity) : order;
    if (!order.empty()) {
      REQUIRE(order.size() == p.size());
      std::vector<std::uint32_t> sorted(order.begin(), order.end());
      std::sort(sorted.begin(), sorted.end());
      CHECK(sorted == identity);  // a permutation
      bool same_positions = true;
      for (std::size_t k = 0; k < p.size(); ++k) same_positions = same_positions && stored[k] == p[order[k]];
      CHECK(same_positions);
    }
    for (const auto& range : {std::pair<std::size_t, std::size_t>{0, p.size()}, {1234, 3210}}) {
      const std::size_t first = range.first, last = range.second;
      CAPTURE(first);
      NeighborList in_stored;
      search->query_stored(first, last, in_stored);
      REQUIRE(in_stored.size() == last - first);
      bool same = true;
      for (std::size_t q = 0; q < in_stored.size(); ++q) {
        NeighborList direct;
        const std::size_t particle = to_particle[first + q];
        search->query(particle, particle + 1, direct);
        const std::size_t count = in_stored.offsets[q + 1] - in_stored.offsets[q];
        same = same && count == direct.indices.size();
        for (std::size_t k = 0; same && k < count; ++k)
          same = to_particle[in_stored.indices[in_stored.offsets[q] + k]] == direct.indices[k];
      }
      CHECK(same);
    }
  }
}

TEST_CASE("the sorted grid is exact when the domain spans more than 2^21 cells per axis") {
  // Two clusters 1e6 apart with radius 0.05: 2e7 cells along x, beyond the 21-bit Morton range.
  auto p = uniform_points(1500, 31, Vec3f{-5e5f, 0, 0}, 0.3f);
  const auto q = uniform_points(1500, 32, Vec3f{5e5f, 1.0f, -2.0f}, 0.3f);
  p.insert(p.end(), q.begin(), q.end());
  p.push_back(Vec3f{0, 3e6f, -3e6f});  // a lone particle
  const double mean = check_all_searches(p, 0.05f, 0, p.size());
  MESSAGE("wide domain: mean neighbour count " << mean);
  // Lines whose extent is just below, at and beyond the Morton range (2^21 cells of ~1).
  for (const float far : {2.0e6f, 2.0971e6f, 2.0972e6f, 2.2e6f}) {
    CAPTURE(far);
    std::vector<Vec3f> line;
    for (int k = 0; k < 200; ++k) line.push_back(Vec3f{static_cast<float>(k) * 0.3f, 0, 0});
    line.push_back(Vec3f{far, 0.1f, 0});
    line.push_back(Vec3f{far + 0.5f, 0.1f, 0});
    line.push_back(Vec3f{far - 0.75f, -0.2f, 0.5f});
    check_all_searches(line, 1.0f, 0, line.size());
  }
}

TEST_CASE("every search handles empty and tiny inputs, and rejects bad radii and params") {
  for (const auto& name : neighbor_search_registry().names()) {
    CAPTURE(name);
    auto search = make(name);
    const std::vector<Vec3f> none;
    search->build(none, 1.0f, surfrec::null_context());
    NeighborList list;
    list.indices = {1, 2, 3};
    search->query(0, 0, list);
    CHECK(list.size() == 0);
    CHECK(list.indices.empty());

    const std::vector<Vec3f> one{{1, 2, 3}};
    search->build(one, 0.5f, surfrec::null_context());
    search->query(0, 1, list);
    REQUIRE(list.size() == 1);
    CHECK(list.indices == std::vector<std::uint32_t>{0});

    for (const float bad :
         {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), 1e-30f}) {
      CAPTURE(bad);
      CHECK_THROWS_AS(search->build(one, bad, surfrec::null_context()), surfrec::InvalidInput);
    }
    const std::vector<Vec3f> nan_point{{0, 0, 0}, {std::numeric_limits<float>::quiet_NaN(), 0, 0}};
    CHECK_THROWS_AS(search->build(nan_point, 1.0f, surfrec::null_context()), surfrec::InvalidInput);

    const auto* entry = neighbor_search_registry().find(name);
    surfrec::config::ParamReader unknown(nlohmann::json{{"cell_size", 1}}, "/neighbor_search/params");
    CHECK(entry->factory(unknown) != nullptr);
    CHECK_THROWS_AS(unknown.finish(), surfrec::ConfigError);
    CHECK(unknown.infos().empty());
    surfrec::config::ParamReader null_params(nlohmann::json(), "/neighbor_search/params");
    CHECK(entry->factory(null_params) != nullptr);
    CHECK_NOTHROW(null_params.finish());
  }
}

TEST_CASE("every search polls the context and stops when cancelled") {
  const auto p = uniform_points(1000, 41, Vec3f{}, 1.0f);
  for (const auto& name : neighbor_search_registry().names()) {
    CAPTURE(name);
    auto search = make(name);
    CountingContext ctx;
    search->build(p, 0.2f, ctx);
    CHECK(ctx.polls > 0);
    ctx.request_cancel();
    CHECK_THROWS_AS(search->build(p, 0.2f, ctx), surfrec::Cancelled);
  }
}

TEST_CASE("the searches agree on real data (damsmall frame 12, radius 0.064)") {
  const auto dir = surfrec::test::require_shared_data("neighbour searches on damsmall");
  if (!dir) return;
  const auto particles = surfrec::io::read_particles(*dir / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo");
  const std::vector<Vec3f>& p = particles.positions;
  const float radius = 4.0f * 0.016f;
  REQUIRE(p.size() > 10000);

  // Brute force on 2,500 query particles in the middle of the file, against all particles.
  const std::size_t first = p.size() / 3, last = first + 2500;
  const double mean = check_all_searches(p, radius, first, last);
  MESSAGE("damsmall frame 12: " << p.size() << " particles, mean neighbour count " << mean);
  CHECK(mean > 10.0);

  // The grid searches agree with each other on every particle.
  auto hash = make("spatial_hash");
  auto sorted = make("sorted_grid");
  auto t0 = std::chrono::steady_clock::now();
  hash->build(p, radius, surfrec::null_context());
  auto t1 = std::chrono::steady_clock::now();
  sorted->build(p, radius, surfrec::null_context());
  auto t2 = std::chrono::steady_clock::now();
  NeighborList a, b;
  double hash_query = 0, sorted_query = 0;
  std::size_t mismatches = 0, pairs = 0;
  for (std::size_t begin = 0; begin < p.size(); begin += 65536) {
    const std::size_t end = std::min(p.size(), begin + 65536);
    auto q0 = std::chrono::steady_clock::now();
    hash->query(begin, end, a);
    auto q1 = std::chrono::steady_clock::now();
    sorted->query(begin, end, b);
    auto q2 = std::chrono::steady_clock::now();
    hash_query += std::chrono::duration<double>(q1 - q0).count();
    sorted_query += std::chrono::duration<double>(q2 - q1).count();
    const Sets sa = to_sets(a), sb = to_sets(b);
    for (std::size_t q = 0; q < sa.size(); ++q) mismatches += sa[q] != sb[q] ? 1 : 0;
    pairs += a.indices.size();
  }
  CHECK(mismatches == 0);
  MESSAGE("damsmall frame 12: " << pairs << " pairs; spatial_hash build "
                                << std::chrono::duration<double>(t1 - t0).count() * 1e3 << " ms, query "
                                << hash_query * 1e3 << " ms; sorted_grid build "
                                << std::chrono::duration<double>(t2 - t1).count() * 1e3 << " ms, query "
                                << sorted_query * 1e3 << " ms");
}
