#pragma once
// Edge collapses on an indexed triangle mesh that keep a closed manifold closed and manifold, for
// the local clean-up steps (mc_cleanup, barnacles). Each vertex keeps the list of its live
// triangles; a collapse is refused unless
//  - the edge has exactly two triangles and both end points are interior manifold vertices (every
//    edge around them has two triangles),
//  - the link condition holds: the end points share exactly the two opposite vertices as
//    neighbours (so the result around the merged vertex is still a disc, no fin or pinch appears),
//  - no vertex drops below valence 3 (a tetrahedron is never collapsed into a doubled triangle),
//  - no surviving triangle turns over: its new normal agrees with its old one (unless it was a
//    sliver) and with the area-weighted normal of the two vertices' rings, and keeps an area.
// A collapse touches only the two vertices, their rings and the ring triangles, so collapses in
// regions whose rings are disjoint may run in parallel.
#include <cstdint>
#include <span>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::post::detail {

class CollapsibleMesh {
 public:
  /// Indexes `mesh` (which must stay alive); triangles repeating a vertex are dropped.
  CollapsibleMesh(TriangleMesh& mesh, Context& ctx);

  const Vec3f& position(std::uint32_t v) const { return mesh_.vertices[v]; }
  /// Live triangles around v (its valence on a closed manifold).
  std::size_t triangle_count(std::uint32_t v) const { return around_[v].size(); }
  /// Distinct neighbours of v, unsorted.
  std::vector<std::uint32_t> neighbors(std::uint32_t v) const;
  /// The same into `out` (cleared first), without allocating once `out` is large enough.
  void neighbors(std::uint32_t v, std::vector<std::uint32_t>& out) const;
  /// Collapses `gone` into `keep`, which moves to `target`; false (nothing changed) if refused.
  bool try_collapse(std::uint32_t keep, std::uint32_t gone, Vec3f target);
  /// Writes the live triangles back, drops vertices no triangle uses and recomputes the normals.
  void finish();

 private:
  /// `ring`: v's neighbours, as neighbors() gives them.
  bool interior_manifold(std::uint32_t v, const std::vector<std::uint32_t>& ring) const;
  bool keeps_orientation(std::uint32_t keep, std::uint32_t gone, Vec3f target) const;
  void erase_triangle(std::uint32_t t);

  TriangleMesh& mesh_;
  std::vector<std::vector<std::uint32_t>> around_;  // live triangle ids per vertex
  std::vector<char> dead_;                          // per triangle
};

}  // namespace surfrec::post::detail
