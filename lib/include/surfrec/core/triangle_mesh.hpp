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

/// \brief Vertices, triangles (counter-clockwise seen from outside), optional vertex normals and
/// per-vertex attributes.
/// \ingroup core
struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Vec3f> normals;         ///< empty, or one unit normal per vertex
  std::vector<Attribute> attributes;  ///< per-vertex arrays

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
  const Attribute* attribute(const std::string& name) const { return find_attribute(attributes, name); }
};

/// \brief Topological facts about a mesh, used by tests and reported in metrics.
struct MeshTopology {
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;     ///< edges with one incident triangle
  std::size_t nonmanifold_edges = 0;  ///< edges with more than two incident triangles
  std::size_t misoriented_edges = 0;  ///< manifold edges traversed twice in the same direction
  std::size_t degenerate_triangles = 0;  ///< triangles repeating a vertex index
  std::size_t components = 0;            ///< edge-connected components of triangles
  /// \brief No boundary, no non-manifold edge, consistently oriented.
  bool closed_manifold() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate_triangles == 0;
  }
};

/// \brief Computes edge and component statistics of `mesh`.
MeshTopology analyze_topology(const TriangleMesh& mesh);

/// \brief Signed volume enclosed by the mesh (positive for outward-oriented closed meshes).
double signed_volume(const TriangleMesh& mesh);

/// \brief Sets `mesh.normals` to area-weighted averages of the incident face normals.
void compute_face_weighted_normals(TriangleMesh& mesh);

}  // namespace surfrec
