#include <doctest/doctest.h>

#include "helpers/synthetic.hpp"
#include "surfrec/core/triangle_mesh.hpp"

using namespace surfrec;

TEST_CASE("analyze_topology: a closed octahedron is a closed manifold with one component") {
  const TriangleMesh m = test::octahedron();
  const MeshTopology t = analyze_topology(m);
  CHECK(t.edges == 12);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  CHECK(signed_volume(m) == doctest::Approx(4.0 / 3.0));
}

TEST_CASE("analyze_topology: detects boundary, flipped and non-manifold edges") {
  TriangleMesh m = test::octahedron();
  m.triangles.pop_back();
  CHECK(analyze_topology(m).boundary_edges == 3);
  m = test::octahedron();
  std::swap(m.triangles[0][1], m.triangles[0][2]);
  CHECK(analyze_topology(m).misoriented_edges == 3);
  m = test::octahedron();
  m.vertices.push_back({0, 0, 2});
  m.triangles.push_back({0, 2, 6});
  CHECK(analyze_topology(m).nonmanifold_edges == 1);
  m.triangles.push_back({1, 1, 2});
  CHECK(analyze_topology(m).degenerate_triangles == 1);
}

TEST_CASE("compute_face_weighted_normals points outward on the octahedron") {
  TriangleMesh m = test::octahedron();
  m.normals.clear();
  compute_face_weighted_normals(m);
  REQUIRE(m.normals.size() == m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) CHECK(dot(m.normals[i], m.vertices[i]) == doctest::Approx(1.0f));
}

TEST_CASE("edge_table: the unique edges and every corner's edge, triangles then quads") {
  TriangleMesh mesh = test::octahedron();
  const EdgeTable table = edge_table(mesh);
  CHECK(table.edges.size() == 12);
  REQUIRE(table.loop_edges.size() == 24);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
      const auto& e = table.edges[table.loop_edges[3 * t + k]];
      CHECK(e[0] == std::min(a, b));
      CHECK(e[1] == std::max(a, b));
    }
  for (std::size_t e = 1; e < table.edges.size(); ++e) CHECK(table.edges[e - 1][0] <= table.edges[e][0]);
  // A quad after the triangles: its four sides, its diagonal not among them.
  mesh.vertices.push_back({2, 2, 2});
  mesh.quads.push_back({0, 2, 1, 6});
  const EdgeTable with_quad = edge_table(mesh);
  CHECK(with_quad.loop_edges.size() == 28);
  CHECK(with_quad.edges.size() == 14);  // (1, 6) and (0, 6) are new; (0, 2) and (1, 2) exist
  const auto& last = with_quad.edges[with_quad.loop_edges[27]];
  CHECK(last == std::array<std::uint32_t, 2>{0, 6});
}
