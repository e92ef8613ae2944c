// Mesh cleanup: merge (nearly) coincident vertices, drop triangles that repeat a vertex and
// duplicate triangles (a pair with opposite orientation is a zero-volume fin: both go), and
// optionally remove small connected components (floating blobs from stray particles).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <omp.h>
#if defined(__GLIBCXX__) && defined(_OPENMP) && !defined(__clang__)
#include <parallel/algorithm>
#endif

#include "mesh_util.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

struct CleanupParams {
  double merge_distance = 1e-4;  // cube sizes; 0: bit-identical positions only
  long long min_triangles = 0;   // components with fewer triangles are removed; 0: keep all
  double min_volume = 0;         // in particle volumes (2r)^3; 0: keep all
};

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t v) {
    while (parent_[v] != v) v = parent_[v] = parent_[parent_[v]];
    return v;
  }
  // The smaller index becomes the root, so each set is represented by its first vertex.
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a < b) parent_[b] = a;
    else if (b < a) parent_[a] = b;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// Representative (smallest index) of each vertex's cluster of vertices within `tolerance`.
// Vertices are sorted by their projection onto a generic direction d; two vertices within the
// tolerance project within tolerance · |d| of each other (Cauchy–Schwarz), so each vertex is
// compared only with the few that follow it in that order. A generic direction, unlike an axis,
// spreads the vertices of a Marching Cubes mesh (many share a grid plane): nearly linear time.
std::vector<std::uint32_t> merge_clusters(const std::vector<Vec3f>& vertices, float tolerance, Context& ctx) {
  const double dx = 1.0, dy = 0.7548776662466927, dz = 0.5698402909980532;  // (1, 1/φ₃, 1/φ₃²), φ₃ the plastic number
  const double window = tolerance * std::sqrt(dx * dx + dy * dy + dz * dz) * (1 + 1e-6) + 1e-30;
  const std::size_t n = vertices.size();
  std::vector<std::pair<double, std::uint32_t>> order(n);
  parallel_for(n, ctx, [&](std::size_t v) {
    const Vec3f p = vertices[v];
    order[v] = {dx * p.x + dy * p.y + dz * p.z, static_cast<std::uint32_t>(v)};
  });
#if defined(__GLIBCXX__) && defined(_OPENMP) && !defined(__clang__)
  __gnu_parallel::sort(order.begin(), order.end());
#else
  std::sort(order.begin(), order.end());
#endif
  const float tol2 = tolerance * tolerance;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> pairs(static_cast<std::size_t>(omp_get_max_threads()));
  parallel_for(n, ctx, [&](std::size_t i) {
    for (std::size_t j = i + 1; j < n && order[j].first - order[i].first <= window; ++j) {
      const std::uint32_t a = order[i].second, b = order[j].second;
      if (squared_norm(vertices[a] - vertices[b]) <= tol2)
        pairs[static_cast<std::size_t>(omp_get_thread_num())].emplace_back(std::min(a, b), std::max(a, b));
    }
  });
  UnionFind sets(n);
  for (const auto& list : pairs)
    for (const auto& [u, v] : list) sets.unite(u, v);
  std::vector<std::uint32_t> rep(n);
  for (std::size_t v = 0; v < n; ++v) rep[v] = sets.find(static_cast<std::uint32_t>(v));
  return rep;
}

// Removes triangles repeating a vertex, and duplicates of a vertex triple: of the triangles on the
// same three vertices, one of the majority orientation is kept (none if both orientations are
// equally frequent).
void drop_degenerate_and_duplicates(TriangleMesh& mesh) {
  using Tri = std::array<std::uint32_t, 3>;
  auto& tris = mesh.triangles;
  std::erase_if(tris, [](const Tri& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; });
  // Rotate so the smallest index comes first: orientation is then "t[1] < t[2]".
  for (Tri& t : tris) {
    const int m = t[0] < t[1] ? (t[0] < t[2] ? 0 : 2) : (t[1] < t[2] ? 1 : 2);
    std::rotate(t.begin(), t.begin() + m, t.end());
  }
  auto sorted_key = [](const Tri& t) { return t[1] < t[2] ? t : Tri{t[0], t[2], t[1]}; };
  // Sorted by a 64-bit mix of the vertex triple, then exactly: triangles on the same three
  // vertices end up next to each other (a mix collision only costs a comparison).
  auto mix = [&](const Tri& t) {
    const Tri k = sorted_key(t);
    std::uint64_t h = (static_cast<std::uint64_t>(k[0]) << 32 | k[1]) * 0x9E3779B97F4A7C15ull;
    return h ^ (static_cast<std::uint64_t>(k[2]) * 0xC2B2AE3D27D4EB4Full + (h >> 29));
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) keyed[t] = {mix(tris[t]), static_cast<std::uint32_t>(t)};
#if defined(__GLIBCXX__) && defined(_OPENMP) && !defined(__clang__)
  __gnu_parallel::sort(keyed.begin(), keyed.end());
#else
  std::sort(keyed.begin(), keyed.end());
#endif
  std::vector<std::uint32_t> order;  // triangles of hash groups with more than one member, grouped by key
  for (std::size_t g = 0; g < keyed.size();) {
    std::size_t e = g + 1;
    while (e < keyed.size() && keyed[e].first == keyed[g].first) ++e;
    if (e - g > 1) {
      const std::size_t start = order.size();
      for (std::size_t k = g; k < e; ++k) order.push_back(keyed[k].second);
      std::sort(order.begin() + static_cast<std::ptrdiff_t>(start), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        const Tri ka = sorted_key(tris[a]), kb = sorted_key(tris[b]);
        return ka != kb ? ka < kb : a < b;
      });
    }
    g = e;
  }
  std::vector<char> keep(tris.size(), 1);
  for (std::size_t g = 0; g < order.size();) {
    std::size_t e = g + 1;
    while (e < order.size() && sorted_key(tris[order[e]]) == sorted_key(tris[order[g]])) ++e;
    if (e - g > 1) {
      // Same orientation: duplicates, one stays. Opposite orientations cancel pairwise (a fin).
      long long balance = 0;
      for (std::size_t k = g; k < e; ++k) balance += tris[order[k]][1] < tris[order[k]][2] ? 1 : -1;
      bool kept_one = balance == 0;
      for (std::size_t k = g; k < e; ++k) {
        const bool positive = tris[order[k]][1] < tris[order[k]][2];
        if (!kept_one && positive == (balance > 0)) kept_one = true;
        else keep[order[k]] = 0;
      }
    }
    g = e;
  }
  std::size_t out = 0;
  for (std::size_t t = 0; t < tris.size(); ++t)
    if (keep[t]) tris[out++] = tris[t];
  tris.resize(out);
}

// Removes the vertex-connected components with fewer than `min_triangles` triangles or an enclosed
// volume below `min_volume` (world units; 0 disables either test).
void remove_small_components(TriangleMesh& mesh, long long min_triangles, double min_volume) {
  UnionFind sets(mesh.vertices.size());
  for (const auto& t : mesh.triangles) sets.unite(t[0], t[1]), sets.unite(t[0], t[2]);
  std::vector<std::uint32_t> count(mesh.vertices.size(), 0);
  std::vector<double> volume(mesh.vertices.size(), 0.0);
  std::vector<std::uint32_t> root(mesh.triangles.size());
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    const auto& t = mesh.triangles[k];
    const std::uint32_t r = root[k] = sets.find(t[0]);
    ++count[r];
    // Signed volume of the tetrahedron (origin = the component's first vertex, for precision).
    const Vec3f o = mesh.vertices[r];
    const Vec3f a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o, c = mesh.vertices[t[2]] - o;
    volume[r] += (static_cast<double>(a.x) * (static_cast<double>(b.y) * c.z - static_cast<double>(b.z) * c.y) +
                  static_cast<double>(a.y) * (static_cast<double>(b.z) * c.x - static_cast<double>(b.x) * c.z) +
                  static_cast<double>(a.z) * (static_cast<double>(b.x) * c.y - static_cast<double>(b.y) * c.x)) /
                 6.0;
  }
  std::size_t out = 0;
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    const std::uint32_t r = root[k];
    const bool too_few = min_triangles > 0 && count[r] < static_cast<unsigned long long>(min_triangles);
    const bool too_small = min_volume > 0 && std::abs(volume[r]) < min_volume;
    if (!too_few && !too_small) mesh.triangles[out++] = mesh.triangles[k];
  }
  mesh.triangles.resize(out);
}

class Cleanup final : public PostStep {
 public:
  explicit Cleanup(CleanupParams p) : p_(p) {}
  std::string name() const override { return "cleanup"; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, "cleanup");
    require_no_quads(mesh, "cleanup");
    if (mesh.vertices.empty()) return;
    if (p_.merge_distance > 0 && !(input.cube_size > 0))
      throw InvalidInput("cleanup: merge_distance is in cube sizes, but the cube size is unknown");
    if (p_.min_volume > 0 && !(input.particle_radius > 0))
      throw InvalidInput("cleanup: min_volume is in particle volumes (2r)^3, but the particle radius is unknown");

    // 1. Merge vertices.
    const float tolerance = static_cast<float>(p_.merge_distance * input.cube_size);
    const std::vector<std::uint32_t> rep = merge_clusters(mesh.vertices, tolerance, ctx);
    for (auto& t : mesh.triangles)
      for (auto& v : t) v = rep[v];

    // 2. Degenerate and duplicate triangles.
    drop_degenerate_and_duplicates(mesh);
    ctx.throw_if_cancelled();

    // 3. Small components.
    const double particle_volume = std::pow(2.0 * input.particle_radius, 3);
    if (p_.min_triangles > 0 || p_.min_volume > 0)
      remove_small_components(mesh, p_.min_triangles, p_.min_volume * particle_volume);

    remove_unreferenced_vertices(mesh);
  }

 private:
  CleanupParams p_;
};

}  // namespace

std::unique_ptr<PostStep> make_cleanup(config::ParamReader& reader) {
  CleanupParams p;
  p.merge_distance = reader.number("merge_distance", 1e-4, 0, 1,
                                   "vertices closer than this (in cube sizes) become one; 0: only identical positions");
  p.min_triangles = reader.integer("min_triangles", 0, 0, 4000000000LL,
                                   "remove connected components with fewer triangles; 0: keep all (spray stays)");
  p.min_volume = reader.number("min_volume", 0, 0, 1e12,
                               "remove connected components enclosing less volume, in particle volumes (2r)^3; "
                               "0: keep all");
  return std::make_unique<Cleanup>(p);
}

}  // namespace surfrec::post::detail
