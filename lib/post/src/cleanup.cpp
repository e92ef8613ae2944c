// Mesh cleanup: merge (nearly) coincident vertices, drop triangles that repeat a vertex and
// duplicate triangles (a pair with opposite orientation is a zero-volume fin: both go), and
// optionally remove small connected components (floating blobs from stray particles).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <omp.h>

#include "mesh_util.hpp"
#include "point_grid.hpp"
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
std::vector<std::uint32_t> merge_clusters(const std::vector<Vec3f>& vertices, float tolerance, float cell, Context& ctx) {
  const PointGrid grid(vertices, cell);
  const float tol2 = tolerance * tolerance;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> pairs(static_cast<std::size_t>(omp_get_max_threads()));
  parallel_for(vertices.size(), ctx, [&](std::size_t v) {
    auto& mine = pairs[static_cast<std::size_t>(omp_get_thread_num())];
    grid.for_each_within(vertices[v], cell, [&](std::uint32_t u, float d2) {
      if (u < v && d2 <= tol2) mine.emplace_back(u, static_cast<std::uint32_t>(v));
    });
  });
  UnionFind sets(vertices.size());
  for (const auto& list : pairs)
    for (const auto& [u, v] : list) sets.unite(u, v);
  std::vector<std::uint32_t> rep(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) rep[v] = sets.find(static_cast<std::uint32_t>(v));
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
  std::vector<std::uint32_t> order(tris.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const Tri ka = sorted_key(tris[a]), kb = sorted_key(tris[b]);
    return ka != kb ? ka < kb : a < b;
  });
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
    if (mesh.vertices.empty()) return;
    if (p_.merge_distance > 0 && !(input.cube_size > 0))
      throw InvalidInput("cleanup: merge_distance is in cube sizes, but the cube size is unknown");
    if (p_.min_volume > 0 && !(input.particle_radius > 0))
      throw InvalidInput("cleanup: min_volume is in particle volumes (2r)^3, but the particle radius is unknown");

    // 1. Merge vertices. The grid cell only has to be positive: distances are checked exactly.
    Aabb box;
    for (const Vec3f& v : mesh.vertices) box.extend(v);
    const Vec3f extent = box.extent();
    const float largest = std::max({extent.x, extent.y, extent.z, 1e-30f});
    const float tolerance = static_cast<float>(p_.merge_distance * input.cube_size);
    const float cell = std::max(tolerance, largest * 1e-6f);
    const std::vector<std::uint32_t> rep = merge_clusters(mesh.vertices, tolerance, cell, ctx);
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
