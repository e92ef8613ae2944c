#include "mesh_util.hpp"

#include <algorithm>
#include <limits>

#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {

VertexGraph build_vertex_graph(const TriangleMesh& mesh, Context& ctx) {
  const std::size_t n = mesh.vertices.size();
  // Every triangle names each of its vertices' two other corners; rows are deduplicated after.
  std::vector<std::uint64_t> start(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) start[t[k] + 1] += 2;
  for (const auto& q : mesh.quads)
    for (int k = 0; k < 4; ++k) start[q[k] + 1] += 2;
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> raw(start[n]);
  {
    std::vector<std::uint64_t> fill(start.begin(), start.end() - 1);
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = t[k];
        raw[fill[a]++] = t[(k + 1) % 3];
        raw[fill[a]++] = t[(k + 2) % 3];
      }
    for (const auto& q : mesh.quads)
      for (int k = 0; k < 4; ++k) {
        const std::uint32_t a = q[k];
        raw[fill[a]++] = q[(k + 1) % 4];
        raw[fill[a]++] = q[(k + 3) % 4];
      }
  }
  std::vector<std::uint64_t> unique_count(n, 0);
  parallel_for(n, ctx, [&](std::size_t v) {
    auto first = raw.begin() + static_cast<std::ptrdiff_t>(start[v]);
    auto last = raw.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
    std::sort(first, last);
    unique_count[v] = static_cast<std::uint64_t>(std::unique(first, last) - first);
  });
  VertexGraph g;
  g.offsets.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) g.offsets[v + 1] = g.offsets[v] + unique_count[v];
  g.neighbors.resize(g.offsets[n]);
  parallel_for(n, ctx, [&](std::size_t v) {
    std::copy_n(raw.begin() + static_cast<std::ptrdiff_t>(start[v]), unique_count[v],
                g.neighbors.begin() + static_cast<std::ptrdiff_t>(g.offsets[v]));
  });
  return g;
}

void gather_vertices(TriangleMesh& mesh, std::span<const std::uint32_t> old_index) {
  const std::size_t n = mesh.vertices.size();
  std::vector<Vec3f> vertices(old_index.size());
  for (std::size_t i = 0; i < old_index.size(); ++i) vertices[i] = mesh.vertices[old_index[i]];
  mesh.vertices = std::move(vertices);
  if (mesh.normals.size() == n) {
    std::vector<Vec3f> normals(old_index.size());
    for (std::size_t i = 0; i < old_index.size(); ++i) normals[i] = mesh.normals[old_index[i]];
    mesh.normals = std::move(normals);
  } else {
    mesh.normals.clear();
  }
  for (Attribute& a : mesh.attributes) {
    if (a.size() != n) continue;  // not per-vertex; left as it is
    const auto c = static_cast<std::size_t>(a.components);
    auto gather = [&](auto& values) {
      std::remove_reference_t<decltype(values)> out(old_index.size() * c);
      for (std::size_t i = 0; i < old_index.size(); ++i)
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(old_index[i] * c), c,
                    out.begin() + static_cast<std::ptrdiff_t>(i * c));
      values = std::move(out);
    };
    if (a.type == ScalarType::Float32) gather(a.floats);
    else gather(a.ints);
  }
}

void remove_unreferenced_vertices(TriangleMesh& mesh) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> new_index(mesh.vertices.size(), kNone);
  for (const auto& t : mesh.triangles)
    for (std::uint32_t v : t) new_index[v] = 0;
  for (const auto& q : mesh.quads)
    for (std::uint32_t v : q) new_index[v] = 0;
  // Kept vertices stay in their original order (stable output, cache-friendly for the next step).
  std::vector<std::uint32_t> old_index;
  old_index.reserve(mesh.vertices.size());
  for (std::size_t v = 0; v < new_index.size(); ++v)
    if (new_index[v] != kNone) {
      new_index[v] = static_cast<std::uint32_t>(old_index.size());
      old_index.push_back(static_cast<std::uint32_t>(v));
    }
  if (old_index.size() == mesh.vertices.size()) return;
  for (auto& t : mesh.triangles)
    for (auto& v : t) v = new_index[v];
  for (auto& q : mesh.quads)
    for (auto& v : q) v = new_index[v];
  gather_vertices(mesh, old_index);
}

void check_indices(const TriangleMesh& mesh, const std::string& step) {
  const std::size_t n = mesh.vertices.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint32_t v : mesh.triangles[t])
      if (v >= n)
        throw InvalidInput(step + ": triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) +
                           " of a mesh with " + std::to_string(n) + " vertices");
  for (std::size_t q = 0; q < mesh.quads.size(); ++q)
    for (std::uint32_t v : mesh.quads[q])
      if (v >= n)
        throw InvalidInput(step + ": quad " + std::to_string(q) + " refers to vertex " + std::to_string(v) +
                           " of a mesh with " + std::to_string(n) + " vertices");
}

void require_no_quads(const TriangleMesh& mesh, const std::string& step) {
  if (!mesh.quads.empty()) throw InvalidInput(step + ": the mesh has quads; run \"quads\" as the last step");
}

}  // namespace surfrec::post::detail
