#include "local_collapse.hpp"

#include <algorithm>

#include "mesh_util.hpp"

namespace surfrec::post::detail {
namespace {

bool contains(const std::array<std::uint32_t, 3>& t, std::uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; }

Vec3f triangle_normal(Vec3f a, Vec3f b, Vec3f c) { return cross(b - a, c - a); }

}  // namespace

CollapsibleMesh::CollapsibleMesh(TriangleMesh& mesh, Context& ctx) : mesh_(mesh), around_(mesh.vertices.size()) {
  std::erase_if(mesh_.triangles, [](const auto& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; });
  dead_.assign(mesh_.triangles.size(), 0);
  std::vector<std::uint32_t> count(mesh_.vertices.size(), 0);
  for (const auto& t : mesh_.triangles)
    for (std::uint32_t v : t) ++count[v];
  parallel_for(around_.size(), ctx, [&](std::size_t v) { around_[v].reserve(count[v]); });
  for (std::uint32_t t = 0; t < mesh_.triangles.size(); ++t)
    for (std::uint32_t v : mesh_.triangles[t]) around_[v].push_back(t);
}

std::vector<std::uint32_t> CollapsibleMesh::neighbors(std::uint32_t v) const {
  std::vector<std::uint32_t> out;
  neighbors(v, out);
  return out;
}

void CollapsibleMesh::neighbors(std::uint32_t v, std::vector<std::uint32_t>& out) const {
  out.clear();
  for (std::uint32_t t : around_[v])
    for (std::uint32_t u : mesh_.triangles[t])
      if (u != v && std::find(out.begin(), out.end(), u) == out.end()) out.push_back(u);
}

bool CollapsibleMesh::interior_manifold(std::uint32_t v, const std::vector<std::uint32_t>& ring) const {
  // Around an interior manifold vertex every neighbour is in exactly two of its triangles.
  if (ring.size() != around_[v].size()) return false;
  for (std::uint32_t u : ring) {
    int n = 0;
    for (std::uint32_t t : around_[v]) n += contains(mesh_.triangles[t], u);
    if (n != 2) return false;
  }
  return true;
}

bool CollapsibleMesh::keeps_orientation(std::uint32_t keep, std::uint32_t gone, Vec3f target) const {
  Vec3f ring{};
  double ring_area = 0;
  std::size_t ring_triangles = 0;
  for (std::uint32_t v : {keep, gone})
    for (std::uint32_t t : around_[v]) {
      const auto& tri = mesh_.triangles[t];
      if (v == gone && contains(tri, keep)) continue;  // counted once
      const Vec3f n = triangle_normal(position(tri[0]), position(tri[1]), position(tri[2]));
      ring += n;
      ring_area += norm(n);
      ++ring_triangles;
    }
  const double mean_area = ring_area / static_cast<double>(std::max<std::size_t>(ring_triangles, 1));
  for (std::uint32_t v : {keep, gone})
    for (std::uint32_t t : around_[v]) {
      const auto& tri = mesh_.triangles[t];
      if (contains(tri, keep) && contains(tri, gone)) continue;  // disappears
      Vec3f p[3];
      for (int k = 0; k < 3; ++k) p[k] = (tri[k] == keep || tri[k] == gone) ? target : position(tri[k]);
      const Vec3f before = triangle_normal(position(tri[0]), position(tri[1]), position(tri[2]));
      const Vec3f after = triangle_normal(p[0], p[1], p[2]);
      const double area_after = norm(after);
      if (!(area_after > 1e-6 * mean_area)) return false;
      if (dot(after, ring) <= 0) return false;
      if (norm(before) > 1e-2 * mean_area && dot(after, before) <= 0) return false;
    }
  return true;
}

void CollapsibleMesh::erase_triangle(std::uint32_t t) {
  dead_[t] = 1;
  for (std::uint32_t v : mesh_.triangles[t]) std::erase(around_[v], t);
}

bool CollapsibleMesh::try_collapse(std::uint32_t keep, std::uint32_t gone, Vec3f target) {
  if (keep == gone || around_[keep].empty() || around_[gone].empty()) return false;
  std::uint32_t shared[2], opposite[2];
  int n_shared = 0;
  for (std::uint32_t t : around_[gone]) {
    const auto& tri = mesh_.triangles[t];
    if (!contains(tri, keep)) continue;
    if (n_shared == 2) return false;  // a non-manifold edge
    shared[n_shared] = t;
    for (std::uint32_t u : tri)
      if (u != keep && u != gone) opposite[n_shared] = u;
    ++n_shared;
  }
  if (n_shared != 2 || opposite[0] == opposite[1]) return false;
  // The rings in buffers of the calling thread (collapses run in parallel), kept between calls.
  thread_local std::vector<std::uint32_t> ring_keep, ring_gone;
  neighbors(keep, ring_keep);
  neighbors(gone, ring_gone);
  if (!interior_manifold(keep, ring_keep) || !interior_manifold(gone, ring_gone)) return false;
  // Link condition: the two rings share exactly the two opposite vertices.
  std::size_t common = 0;
  for (std::uint32_t u : ring_gone)
    if (u != keep && std::find(ring_keep.begin(), ring_keep.end(), u) != ring_keep.end()) ++common;
  if (common != 2) return false;
  if (ring_keep.size() + ring_gone.size() - 4 < 3) return false;  // valence of the merged vertex
  if (around_[opposite[0]].size() <= 3 || around_[opposite[1]].size() <= 3) return false;
  if (!keeps_orientation(keep, gone, target)) return false;

  erase_triangle(shared[0]);
  erase_triangle(shared[1]);
  for (std::uint32_t t : around_[gone]) {
    for (auto& v : mesh_.triangles[t])
      if (v == gone) v = keep;
    around_[keep].push_back(t);
  }
  around_[gone].clear();
  mesh_.vertices[keep] = target;
  return true;
}

void CollapsibleMesh::finish() {
  std::size_t out = 0;
  for (std::size_t t = 0; t < mesh_.triangles.size(); ++t)
    if (!dead_[t]) mesh_.triangles[out++] = mesh_.triangles[t];
  mesh_.triangles.resize(out);
  around_.clear();
  dead_.clear();
  remove_unreferenced_vertices(mesh_);
  compute_face_weighted_normals(mesh_);
}

}  // namespace surfrec::post::detail
