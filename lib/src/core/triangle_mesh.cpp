#include "surfrec/core/triangle_mesh.hpp"

#include <algorithm>
#include <numeric>
#include <unordered_map>

namespace surfrec {

namespace {

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

struct EdgeUse {
  std::uint32_t count = 0;
  std::uint32_t forward = 0;  // traversals from the smaller to the larger index
};

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

template <std::size_t N>
bool repeats_vertex(const std::array<std::uint32_t, N>& cell) {
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j)
      if (cell[i] == cell[j]) return true;
  return false;
}

double triangle_volume6(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  return static_cast<double>(a.x) * (static_cast<double>(b.y) * c.z - static_cast<double>(b.z) * c.y) -
         static_cast<double>(a.y) * (static_cast<double>(b.x) * c.z - static_cast<double>(b.z) * c.x) +
         static_cast<double>(a.z) * (static_cast<double>(b.x) * c.y - static_cast<double>(b.y) * c.x);
}

/// Edge uses and vertex unions of the cells of a mesh, for analyze_topology().
class EdgeCounter {
 public:
  explicit EdgeCounter(const TriangleMesh& mesh) : parent_(mesh.vertices.size()), used_(mesh.vertices.size(), 0) {
    edges_.reserve(mesh.triangles.size() * 2 + mesh.quads.size() * 2);
    std::iota(parent_.begin(), parent_.end(), 0u);
  }

  /// Counts the sides of `cell`; false (nothing counted) if it repeats a vertex.
  template <std::size_t N>
  bool add(const std::array<std::uint32_t, N>& cell) {
    if (repeats_vertex(cell)) return false;
    for (std::size_t k = 0; k < N; ++k) {
      const std::uint32_t a = cell[k], b = cell[(k + 1) % N];
      EdgeUse& e = edges_[edge_key(a, b)];
      ++e.count;
      if (a < b) ++e.forward;
      const std::uint32_t ra = find_root(parent_, a), rb = find_root(parent_, b);
      if (ra != rb) parent_[ra] = rb;
      used_[a] = 1;
    }
    return true;
  }

  void summarize(MeshTopology& topo) {
    topo.edges = edges_.size();
    for (const auto& [key, e] : edges_) {
      if (e.count == 1) ++topo.boundary_edges;
      else if (e.count > 2) ++topo.nonmanifold_edges;
      else if (e.forward != 1) ++topo.misoriented_edges;
    }
    for (std::uint32_t v = 0; v < parent_.size(); ++v)
      if (used_[v] && find_root(parent_, v) == v) ++topo.components;
  }

 private:
  std::unordered_map<std::uint64_t, EdgeUse> edges_;
  std::vector<std::uint32_t> parent_;
  std::vector<char> used_;
};

}  // namespace

EdgeTable edge_table(const TriangleMesh& mesh) {
  // Loop k of every cell runs from corner k to corner k + 1. The loops are bucketed by their lower
  // vertex (a counting sort; each entry keeps its higher vertex next to its loop index, so the
  // pass below reads the buckets in order), then the distinct higher vertices of each bucket are
  // numbered: a bucket holds a vertex's few edges, so the search in it is short.
  const std::size_t n = mesh.vertices.size();
  const std::size_t loops = 3 * mesh.triangles.size() + 4 * mesh.quads.size();
  auto for_each_side = [&](auto&& f) {
    std::uint32_t loop = 0;
    for (const auto& t : mesh.triangles)
      for (std::size_t k = 0; k < 3; ++k) f(loop++, t[k], t[(k + 1) % 3]);
    for (const auto& q : mesh.quads)
      for (std::size_t k = 0; k < 4; ++k) f(loop++, q[k], q[(k + 1) % 4]);
  };
  std::vector<std::uint32_t> start(n + 1, 0);
  for_each_side([&](std::uint32_t, std::uint32_t a, std::uint32_t b) { ++start[std::min(a, b) + 1]; });
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  struct Entry {
    std::uint32_t other, loop;
  };
  std::vector<Entry> bucket(loops);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for_each_side([&](std::uint32_t loop, std::uint32_t a, std::uint32_t b) {
      bucket[fill[std::min(a, b)]++] = {std::max(a, b), loop};
    });
  }
  EdgeTable table;
  table.loop_edges.resize(loops);
  table.edges.reserve(loops / 2 + 16);  // each edge of a closed surface has two loops
  for (std::uint32_t v = 0; v < n; ++v) {
    const auto first_edge = static_cast<std::uint32_t>(table.edges.size());
    for (std::uint32_t s = start[v]; s < start[v + 1]; ++s) {
      const Entry entry = bucket[s];
      auto e = first_edge;
      const auto end = static_cast<std::uint32_t>(table.edges.size());
      while (e < end && table.edges[e][1] != entry.other) ++e;
      if (e == end) table.edges.push_back({v, entry.other});
      table.loop_edges[entry.loop] = e;
    }
  }
  return table;
}

MeshTopology analyze_topology(const TriangleMesh& mesh) {
  MeshTopology topo;
  EdgeCounter counter(mesh);
  for (const auto& t : mesh.triangles)
    if (!counter.add(t)) ++topo.degenerate_triangles;
  for (const auto& q : mesh.quads)
    if (!counter.add(q)) ++topo.degenerate_triangles;
  counter.summarize(topo);
  return topo;
}

double signed_volume(const TriangleMesh& mesh) {
  const auto& x = mesh.vertices;
  double volume = 0;
  for (const auto& t : mesh.triangles) volume += triangle_volume6(x[t[0]], x[t[1]], x[t[2]]);
  for (const auto& q : mesh.quads)
    volume += triangle_volume6(x[q[0]], x[q[1]], x[q[2]]) + triangle_volume6(x[q[0]], x[q[2]], x[q[3]]);
  return volume / 6.0;
}

void compute_face_weighted_normals(TriangleMesh& mesh) {
  const auto& x = mesh.vertices;
  mesh.normals.assign(x.size(), Vec3f{});
  for (const auto& t : mesh.triangles) {
    const Vec3f n = cross(x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
    for (int k = 0; k < 3; ++k) mesh.normals[t[k]] += n;
  }
  for (const auto& q : mesh.quads) {
    // Twice the vector area of the (possibly non-planar) quad: the sum over its two triangles.
    const Vec3f n = cross(x[q[1]] - x[q[0]], x[q[2]] - x[q[0]]) + cross(x[q[2]] - x[q[0]], x[q[3]] - x[q[0]]);
    for (int k = 0; k < 4; ++k) mesh.normals[q[k]] += n;
  }
  for (Vec3f& n : mesh.normals) n = normalized(n);
}

void split_quads(TriangleMesh& mesh) {
  mesh.triangles.reserve(mesh.triangles.size() + 2 * mesh.quads.size());
  for (const auto& q : mesh.quads) {
    mesh.triangles.push_back({q[0], q[1], q[2]});
    mesh.triangles.push_back({q[0], q[2], q[3]});
  }
  mesh.quads.clear();
}

}  // namespace surfrec
