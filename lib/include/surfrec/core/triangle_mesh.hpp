#pragma once
/// \file
/// \brief The indexed triangle mesh produced by surface extraction and written to disk.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "surfrec/core/attribute.hpp"
#include "surfrec/core/types.hpp"

namespace surfrec {

/// \brief Vertices, triangles (counter-clockwise seen from outside), optional quads, optional
/// vertex normals and per-vertex attributes.
///
/// Cells = triangles + quads. Quads (v0, v1, v2, v3) are counter-clockwise seen from outside like
/// the triangles and stand for the two triangles (v0, v1, v2), (v0, v2, v3) wherever a triangle
/// view is needed (volume, face normals). Only the post step "quads" creates them (and the mesh
/// readers, for 4-vertex polygons); most steps require quads to be empty and refuse a mesh with
/// quads, so "quads" runs last.
/// \ingroup core
struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::array<std::uint32_t, 4>> quads;  ///< usually empty; see above
  std::vector<Vec3f> normals;         ///< empty, or one unit normal per vertex
  std::vector<Attribute> attributes;  ///< per-vertex arrays

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
  std::size_t quad_count() const { return quads.size(); }
  std::size_t cell_count() const { return triangles.size() + quads.size(); }
  const Attribute* attribute(const std::string& name) const { return find_attribute(attributes, name); }
};

/// \brief Topological facts about a mesh, used by tests and reported in metrics.
struct MeshTopology {
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;     ///< edges with one incident cell
  std::size_t nonmanifold_edges = 0;  ///< edges with more than two incident cells
  std::size_t misoriented_edges = 0;  ///< manifold edges traversed twice in the same direction
  std::size_t degenerate_triangles = 0;  ///< cells (triangles or quads) repeating a vertex index
  std::size_t components = 0;            ///< edge-connected components of cells
  /// \brief No boundary, no non-manifold edge, consistently oriented.
  bool closed_manifold() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate_triangles == 0;
  }
};

/// \brief The unique edges of a mesh and the edge of every cell corner ("loop"), as polygon-mesh
/// data structures (Blender's, for one) store them.
struct EdgeTable {
  std::vector<std::array<std::uint32_t, 2>> edges;  ///< (lower, higher) vertex index, by lower index
  /// Per loop: the index into `edges` of the side from this corner to the next. Loops are the
  /// triangles' corners in order, then the quads'.
  std::vector<std::uint32_t> loop_edges;
};

/// \brief The edge table of `mesh`, in time linear in its cells (a bucket per lower vertex).
EdgeTable edge_table(const TriangleMesh& mesh);

/// \brief Computes edge and component statistics of `mesh`. The edges of a quad are its four
/// sides (not its diagonals), so a closed quad-dominant mesh is a closed manifold.
MeshTopology analyze_topology(const TriangleMesh& mesh);

/// \brief Signed volume enclosed by the mesh (positive for outward-oriented closed meshes); a quad
/// counts as its triangles (v0, v1, v2), (v0, v2, v3).
double signed_volume(const TriangleMesh& mesh);

/// \brief Sets `mesh.normals` to area-weighted averages of the incident face normals (quads as
/// their two triangles).
void compute_face_weighted_normals(TriangleMesh& mesh);

/// \brief Replaces every quad (v0, v1, v2, v3) by the triangles (v0, v1, v2), (v0, v2, v3),
/// appended after the existing triangles; for formats and consumers that hold triangles only.
void split_quads(TriangleMesh& mesh);

}  // namespace surfrec
