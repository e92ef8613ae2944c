#pragma once
// The one place where surfrec meshes become OpenMesh meshes and back. Only the post-processing
// target includes this file (and OpenMesh).

#include <cstdint>
#include <vector>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::post::detail {

/// OpenMesh's array-kernel triangle mesh with float points (the precision of TriangleMesh).
///
/// The three members below hide OpenMesh's own versions for template code instantiated on this
/// type (the Decimater calls them for every candidate collapse). The originals live in the shared
/// library, and Debian builds it with assertions on, which makes each call allocate strings; these
/// are inline, and is_collapse_ok() is stricter: it refuses every collapse that touches the
/// boundary, so boundaries (there are none on closed meshes) stay exactly as they were.
class OmMesh : public OpenMesh::TriMesh_ArrayKernelT<OpenMesh::DefaultTraits> {
 public:
  /// True if collapsing `h` (its start vertex v0 into its end vertex v1) keeps the mesh a 2-manifold:
  /// neither the edge nor a vertex is deleted or on the boundary, the two opposite vertices vl and
  /// vr differ, the only common neighbours of v0 and v1 are vl and vr (the link condition), and
  /// the edge is not part of a tetrahedron (both v0 and v1 of valence 3).
  bool is_collapse_ok(HalfedgeHandle h) {
    const HalfedgeHandle o = opposite_halfedge_handle(h);
    const VertexHandle v0 = to_vertex_handle(o), v1 = to_vertex_handle(h);
    if (status(edge_handle(h)).deleted() || status(v0).deleted() || status(v1).deleted()) return false;
    if (is_boundary(h) || is_boundary(o) || is_boundary(v0) || is_boundary(v1)) return false;
    const VertexHandle vl = to_vertex_handle(next_halfedge_handle(h)), vr = to_vertex_handle(next_halfedge_handle(o));
    if (vl == vr) return false;
    constexpr int kMaxRing = 64;
    VertexHandle ring[kMaxRing];
    int n0 = 0;
    for (const auto w : vv_range(v0)) {
      if (n0 == kMaxRing) return false;  // extreme valence: leave it alone
      ring[n0++] = w;
    }
    int n1 = 0;
    for (const auto w : vv_range(v1)) {
      ++n1;
      if (w == vl || w == vr || w == v0) continue;
      for (int k = 0; k < n0; ++k)
        if (ring[k] == w) return false;
    }
    return !(n0 == 3 && n1 == 3);
  }
  /// The half-edge from `a` to `b`, or an invalid handle.
  HalfedgeHandle find_halfedge(VertexHandle a, VertexHandle b) const {
    for (const auto h : voh_range(a))
      if (to_vertex_handle(h) == b) return h;
    return HalfedgeHandle();
  }
  using TriMesh_ArrayKernelT::valence;
  /// Number of neighbours of `v`.
  unsigned valence(VertexHandle v) const {
    unsigned n = 0;
    for (const auto h : voh_range(v)) (void)h, ++n;
    return n;
  }
};

/// What to_openmesh() did with triangles OpenMesh's half-edge structure cannot hold.
struct OmConversion {
  std::vector<std::uint32_t> source_vertex;  ///< OpenMesh vertex index → TriangleMesh vertex index
  std::size_t skipped_degenerate = 0;         ///< triangles repeating a vertex (dropped)
  std::size_t detached = 0;  ///< triangles at non-manifold edges or vertices, added with their own vertex copies
};

/// Builds `out` (cleared first) from `mesh`: OpenMesh vertex i is mesh vertex i; extra vertices
/// (copies for detached triangles) follow, recorded in source_vertex.
OmConversion to_openmesh(const TriangleMesh& mesh, OmMesh& out);

/// Replaces `mesh`'s vertices and triangles by the non-deleted elements of `om` (no garbage
/// collection needed), carrying normals and attributes of the surviving vertices along.
void from_openmesh(const OmMesh& om, const OmConversion& conversion, TriangleMesh& mesh);

}  // namespace surfrec::post::detail
