#include "openmesh_adapter.hpp"

#include <limits>

#include "mesh_util.hpp"

namespace surfrec::post::detail {

OmConversion to_openmesh(const TriangleMesh& mesh, OmMesh& out) {
  out.clean();
  out.reserve(mesh.vertices.size(), mesh.triangles.size() * 3 / 2 + 3, mesh.triangles.size());
  OmConversion c;
  c.source_vertex.resize(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3f& p = mesh.vertices[v];
    out.add_vertex(OmMesh::Point(p.x, p.y, p.z));
    c.source_vertex[v] = static_cast<std::uint32_t>(v);
  }
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++c.skipped_degenerate;
      continue;
    }
    const OmMesh::VertexHandle a(static_cast<int>(t[0])), b(static_cast<int>(t[1])), d(static_cast<int>(t[2]));
    if (out.add_face(a, b, d).is_valid()) continue;
    // OpenMesh refuses a face that would make an edge or a vertex non-manifold: keep the triangle,
    // detached, on copies of its vertices.
    OmMesh::VertexHandle copy[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = mesh.vertices[t[k]];
      copy[k] = out.add_vertex(OmMesh::Point(p.x, p.y, p.z));
      c.source_vertex.push_back(t[k]);
    }
    out.add_face(copy[0], copy[1], copy[2]);
    ++c.detached;
  }
  return c;
}

void from_openmesh(const OmMesh& om, const OmConversion& conversion, TriangleMesh& mesh) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  const bool has_status = om.has_vertex_status();
  std::vector<std::uint32_t> new_index(om.n_vertices(), kNone), old_index;
  old_index.reserve(om.n_vertices());
  std::vector<Vec3f> positions;
  positions.reserve(om.n_vertices());
  for (const auto vh : om.all_vertices()) {
    if (has_status && om.status(vh).deleted()) continue;
    new_index[static_cast<std::size_t>(vh.idx())] = static_cast<std::uint32_t>(old_index.size());
    old_index.push_back(conversion.source_vertex[static_cast<std::size_t>(vh.idx())]);
    const auto& p = om.point(vh);
    positions.push_back({p[0], p[1], p[2]});
  }
  const bool face_status = om.has_face_status();
  mesh.triangles.clear();
  mesh.triangles.reserve(om.n_faces());
  for (const auto fh : om.all_faces()) {
    if (face_status && om.status(fh).deleted()) continue;
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (const auto vh : om.fv_range(fh)) t[static_cast<std::size_t>(k++)] = new_index[static_cast<std::size_t>(vh.idx())];
    mesh.triangles.push_back(t);
  }
  gather_vertices(mesh, old_index);
  mesh.vertices = std::move(positions);
}

}  // namespace surfrec::post::detail
