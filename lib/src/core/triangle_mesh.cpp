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

}  // namespace

MeshTopology analyze_topology(const TriangleMesh& mesh) {
  MeshTopology topo;
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  std::vector<std::uint32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<char> used(mesh.vertices.size(), 0);

  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++topo.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      EdgeUse& e = edges[edge_key(a, b)];
      ++e.count;
      if (a < b) ++e.forward;
      const std::uint32_t ra = find_root(parent, a), rb = find_root(parent, b);
      if (ra != rb) parent[ra] = rb;
      used[a] = 1;
    }
  }
  topo.edges = edges.size();
  for (const auto& [key, e] : edges) {
    if (e.count == 1) ++topo.boundary_edges;
    else if (e.count > 2) ++topo.nonmanifold_edges;
    else if (e.forward != 1) ++topo.misoriented_edges;
  }
  for (std::uint32_t v = 0; v < parent.size(); ++v)
    if (used[v] && find_root(parent, v) == v) ++topo.components;
  return topo;
}

double signed_volume(const TriangleMesh& mesh) {
  double volume = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    volume += static_cast<double>(a.x) * (static_cast<double>(b.y) * c.z - static_cast<double>(b.z) * c.y) -
              static_cast<double>(a.y) * (static_cast<double>(b.x) * c.z - static_cast<double>(b.z) * c.x) +
              static_cast<double>(a.z) * (static_cast<double>(b.x) * c.y - static_cast<double>(b.y) * c.x);
  }
  return volume / 6.0;
}

void compute_face_weighted_normals(TriangleMesh& mesh) {
  mesh.normals.assign(mesh.vertices.size(), Vec3f{});
  for (const auto& t : mesh.triangles) {
    const Vec3f n = cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) mesh.normals[t[k]] += n;
  }
  for (Vec3f& n : mesh.normals) n = normalized(n);
}

}  // namespace surfrec
