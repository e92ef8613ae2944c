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
