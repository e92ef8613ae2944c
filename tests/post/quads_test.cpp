// The "quads" post step (splashsurf's --generate-quads), quad-aware mesh helpers, the steps that
// refuse quads, and quads through the .vtk, .vtp and .ply writers and readers.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <string>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "mesh_util.hpp"
#include "post/post_fixtures.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/post/openmesh_steps.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {


/// The steps of a postprocess list, built by build_settings (so the configuration is validated).
config::Settings settings_with(json steps, float r = 0.025f, double cube = 1.0) {
  return test::post_settings(r, cube, std::move(steps));
}

void run(TriangleMesh& mesh, const json& steps, const post::PostInput& input = {}) {
  const config::Settings s = settings_with(steps);
  for (const auto& step : s.pipeline.post_steps) step->apply(mesh, input, null_context());
}

void make_quads(TriangleMesh& mesh, json params = json::object()) {
  run(mesh, json::array({{{"type", "quads"}, {"params", std::move(params)}}}));
}

/// An n x n grid of unit squares in the plane z = 0, each split into two triangles along a
/// diagonal (alternating), counter-clockwise seen from +z.
TriangleMesh flat_grid(int n) {
  TriangleMesh mesh;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) mesh.vertices.push_back({static_cast<float>(x), static_cast<float>(y), 0.0f});
  const auto at = [n](int x, int y) { return static_cast<std::uint32_t>(y * (n + 1) + x); };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const std::uint32_t a = at(x, y), b = at(x + 1, y), c = at(x + 1, y + 1), d = at(x, y + 1);
      if ((x + y) % 2 == 0) {
        mesh.triangles.push_back({a, b, c});
        mesh.triangles.push_back({a, c, d});
      } else {
        mesh.triangles.push_back({a, b, d});
        mesh.triangles.push_back({b, c, d});
      }
    }
  return mesh;
}

/// Two triangles over the unit square with the shared edge (0,0)-(1,1), the second one turned
/// about that edge by `fold_degrees` (0: flat).
TriangleMesh folded_pair(double fold_degrees) {
  const double a = fold_degrees * std::numbers::pi / 180;
  // The corner (0, 1, 0) rotated about the axis (1, 1, 0)/sqrt 2 through the origin.
  const double h = std::sqrt(0.5);  // its distance from the axis
  const Vec3f mid{0.5f, 0.5f, 0.0f};
  const Vec3f out{static_cast<float>(-0.5 * std::cos(a)), static_cast<float>(0.5 * std::cos(a)),
                  static_cast<float>(h * std::sin(a))};
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, mid + out};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

/// A Marching Cubes sphere of radius R from jittered particles.
TriangleMesh mc_sphere(float R = 0.3f, float r = 0.025f, double cube = 1.0) {
  const config::Settings s = settings_with(json::array(), r, cube);
  const ParticleSet particles = test::jittered_sphere(R, r, {0.31f, -0.12f, 0.57f}, 0.1f, 11);
  return recon::reconstruct_surface(particles, s.pipeline).mesh;
}

double area(const TriangleMesh& mesh) {
  TriangleMesh split = mesh;
  split_quads(split);
  double sum = 0;
  for (const auto& t : split.triangles)
    sum += 0.5 * norm(cross(split.vertices[t[1]] - split.vertices[t[0]], split.vertices[t[2]] - split.vertices[t[0]]));
  return sum;
}

std::string step_error(TriangleMesh mesh, const json& step) {
  try {
    run(mesh, json::array({step}), post::PostInput{nullptr, {}, nullptr, 0.025f, 0.025f});
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("quads: a flat grid of triangle pairs becomes all quads, the same surface") {
  TriangleMesh mesh = flat_grid(10);
  const double before = area(mesh);
  make_quads(mesh);
  CHECK(mesh.triangles.empty());
  CHECK(mesh.quads.size() == 100);
  CHECK(area(mesh) == doctest::Approx(before).epsilon(1e-9));
  const MeshTopology topo = analyze_topology(mesh);
  CHECK(topo.edges == 2 * 10 * 11);  // the grid lines, no diagonals
  CHECK(topo.boundary_edges == 40);
  CHECK(topo.nonmanifold_edges == 0);
  CHECK(topo.misoriented_edges == 0);
  CHECK(topo.components == 1);
  for (const auto& q : mesh.quads) {  // counter-clockwise seen from +z: positive signed area
    const Vec3f n = cross(mesh.vertices[q[1]] - mesh.vertices[q[0]], mesh.vertices[q[2]] - mesh.vertices[q[0]]);
    CHECK(n.z > 0);
  }
}

TEST_CASE("quads: a Marching Cubes sphere gets mostly quads and stays closed with the same volume") {
  TriangleMesh mesh = mc_sphere();
  REQUIRE(analyze_topology(mesh).closed_manifold());
  const std::size_t triangles = mesh.triangles.size();
  const double volume = signed_volume(mesh);
  make_quads(mesh);
  const double merged = 2.0 * static_cast<double>(mesh.quads.size()) / static_cast<double>(triangles);
  MESSAGE("Marching Cubes sphere: " << triangles << " triangles -> " << mesh.quads.size() << " quads + "
                                    << mesh.triangles.size() << " triangles; " << 100 * merged
                                    << " % of the triangles merged");
  CHECK(mesh.triangles.size() + 2 * mesh.quads.size() == triangles);
  CHECK(merged > 0.4);
  const MeshTopology topo = analyze_topology(mesh);
  CHECK(topo.closed_manifold());
  CHECK(topo.components == 1);
  CHECK(std::abs(signed_volume(mesh) - volume) <= 1e-6 * std::abs(volume));
}

TEST_CASE("quads: the result is the same on 1 and 2 threads") {
  const TriangleMesh raw = mc_sphere(0.25f);
  const int threads = omp_get_max_threads();
  TriangleMesh one = raw, two = raw;
  omp_set_num_threads(1);
  make_quads(one);
  omp_set_num_threads(2);
  make_quads(two);
  omp_set_num_threads(threads);
  CHECK(one.quads == two.quads);
  CHECK(one.triangles == two.triangles);
}

TEST_CASE("quads: a pair folded by more than max_normal_angle stays two triangles") {
  TriangleMesh flat = folded_pair(5);
  make_quads(flat);
  CHECK(flat.quads.size() == 1);
  TriangleMesh folded = folded_pair(20);
  make_quads(folded);
  CHECK(folded.quads.empty());
  CHECK(folded.triangles.size() == 2);
  TriangleMesh allowed = folded_pair(20);
  make_quads(allowed, {{"max_normal_angle", 25}});
  CHECK(allowed.quads.size() == 1);
}

TEST_CASE("quads: non-square and non-convex pairs are not merged") {
  // A rhombus of sides 1 with a short shared diagonal of length 0.4: sides are 3.5 times the side
  // of the square over that diagonal (0.28), far beyond 1.75.
  TriangleMesh thin;
  thin.vertices = {{0, -0.2f, 0}, {0.9165f, 0, 0}, {0, 0.2f, 0}, {-0.9165f, 0, 0}};
  thin.triangles = {{0, 1, 2}, {0, 2, 3}};
  make_quads(thin);
  CHECK(thin.quads.empty());
  make_quads(thin, {{"max_edge_diagonal_ratio", 4}});  // its corners at the short diagonal have 155 degrees
  CHECK(thin.quads.empty());
  make_quads(thin, {{"max_edge_diagonal_ratio", 4}, {"max_interior_angle", 170}});
  CHECK(thin.quads.size() == 1);
  // A dart (arrowhead): the corner (0.5, 0.5) is reflex (208 degrees), so the quad is not convex.
  TriangleMesh dart;
  dart.vertices = {{0, 0, 0}, {1, 0.2f, 0}, {0.5f, 0.5f, 0}, {0.2f, 1, 0}};
  dart.triangles = {{0, 1, 2}, {0, 2, 3}};
  make_quads(dart, {{"max_edge_diagonal_ratio", 10}, {"max_interior_angle", 179}});
  CHECK(dart.quads.empty());
}

TEST_CASE("quads: each triangle joins one quad at most, the best pairs first") {
  // Three triangles in a row: the middle one pairs with either neighbour; the square pair wins.
  TriangleMesh row;
  row.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {1.6f, 1, 0}};
  row.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 2}};
  make_quads(row);
  REQUIRE(row.quads.size() == 1);
  CHECK(row.triangles.size() == 1);
  CHECK(row.triangles[0] == std::array<std::uint32_t, 3>{1, 4, 2});
}

TEST_CASE("quads: steps that edit triangles refuse quads; smoothing, normals work on them") {
  TriangleMesh mesh = flat_grid(4);
  make_quads(mesh);
  REQUIRE(!mesh.quads.empty());
  for (const char* step : {"cleanup", "decimate", "mc_cleanup", "barnacles"}) {
    CAPTURE(step);
    CHECK(step_error(mesh, {{"type", step}}) ==
          std::string(step) + ": the mesh has quads; run \"quads\" as the last step");
  }
  CHECK(step_error(mesh, {{"type", "clip_box"}, {"params", {{"min", {0, 0, -1}}, {"max", {2, 2, 1}}}}}) ==
        "clip_box: the mesh has quads; run \"quads\" as the last step");
  // Taubin on the flat quad grid keeps it flat; a quad-only mesh gets face normals (0, 0, 1).
  TriangleMesh smoothed = mesh;
  run(smoothed, json::array({{{"type", "taubin"}, {"params", {{"iterations", 3}}}}}));
  REQUIRE(smoothed.normals.size() == smoothed.vertices.size());
  for (std::size_t v = 0; v < smoothed.vertices.size(); ++v) {
    CHECK(smoothed.vertices[v].z == 0.0f);
    CHECK(smoothed.normals[v].z == doctest::Approx(1.0));
  }
  CHECK(smoothed.vertices != mesh.vertices);  // the boundary corners moved inwards
  run(smoothed, json::array({{{"type", "normals"}, {"params", {{"smoothing_iterations", 2}}}}}));
  CHECK(smoothed.normals[7].z == doctest::Approx(1.0));
  // Another "quads" keeps the existing quads and merges nothing more.
  TriangleMesh again = mesh;
  make_quads(again);
  CHECK(again.quads == mesh.quads);
}

TEST_CASE("quads: the vertex graph and vertex compaction know quads") {
  TriangleMesh mesh;
  mesh.vertices = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.normals = {{1, 0, 0}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  mesh.quads = {{1, 2, 3, 4}};
  const post::detail::VertexGraph g = post::detail::build_vertex_graph(mesh, null_context());
  CHECK(g.offsets[2] - g.offsets[1] == 2);  // corner 1: its two sides, not the diagonal to 3
  CHECK(g.neighbors[g.offsets[1]] == 2);
  CHECK(g.neighbors[g.offsets[1] + 1] == 4);
  post::detail::remove_unreferenced_vertices(mesh);
  CHECK(mesh.vertices.size() == 4);
  CHECK(mesh.normals.size() == 4);
  CHECK(mesh.quads[0] == std::array<std::uint32_t, 4>{0, 1, 2, 3});
  mesh.quads[0][3] = 7;
  CHECK_THROWS_AS(post::detail::check_indices(mesh, "x"), InvalidInput);
}

TEST_CASE("quads: .vtk, .vtp and .ply files keep the quads, binary and ASCII") {
  TriangleMesh mesh = mc_sphere(0.2f);
  make_quads(mesh);
  compute_face_weighted_normals(mesh);
  REQUIRE(!mesh.quads.empty());
  REQUIRE(!mesh.triangles.empty());
  const auto dir = test::scratch_dir("quads_io");
  for (const char* ext : {".vtk", ".vtp", ".ply"})
    for (const bool binary : {true, false}) {
      CAPTURE(ext);
      CAPTURE(binary);
      const auto path = dir / (std::string(binary ? "binary" : "ascii") + ext);
      io::write_mesh(mesh, path, {binary});
      const TriangleMesh back = io::read_mesh(path);
      CHECK(back.vertices.size() == mesh.vertices.size());
      CHECK(back.triangles == mesh.triangles);
      CHECK(back.quads == mesh.quads);
      CHECK(back.normals.size() == mesh.normals.size());
      CHECK(analyze_topology(back).closed_manifold());
    }
}

TEST_CASE("quads: split_quads gives the triangles (v0, v1, v2), (v0, v2, v3)") {
  TriangleMesh mesh = flat_grid(2);
  const double volume = signed_volume(mesh);
  make_quads(mesh);
  const auto q = mesh.quads[0];
  split_quads(mesh);
  CHECK(mesh.quads.empty());
  CHECK(mesh.triangles.size() == 8);
  CHECK(mesh.triangles[0] == std::array<std::uint32_t, 3>{q[0], q[1], q[2]});
  CHECK(mesh.triangles[1] == std::array<std::uint32_t, 3>{q[0], q[2], q[3]});
  CHECK(signed_volume(mesh) == doctest::Approx(volume));
}
