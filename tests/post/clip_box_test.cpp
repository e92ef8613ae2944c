// The clip_box post step on a generated height-field mesh with known vertices.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "post/post_fixtures.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/post/openmesh_steps.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {


constexpr int kSide = 11;  // vertices per row: x, y = 0 … 10

/// The height field z = 0.1·x over the integer grid [0, 10]², two triangles per unit square, with
/// face-weighted normals and a vertex attribute "tag" = 100·x + y.
TriangleMesh ramp() {
  TriangleMesh mesh;
  Attribute tag{"tag", ScalarType::Float32, 1, {}, {}};
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      mesh.vertices.push_back({static_cast<float>(x), static_cast<float>(y), 0.1f * static_cast<float>(x)});
      tag.floats.push_back(static_cast<float>(100 * x + y));
    }
  const auto at = [](int x, int y) { return static_cast<std::uint32_t>(y * kSide + x); };
  for (int y = 0; y + 1 < kSide; ++y)
    for (int x = 0; x + 1 < kSide; ++x) {
      mesh.triangles.push_back({at(x, y), at(x + 1, y), at(x + 1, y + 1)});
      mesh.triangles.push_back({at(x, y), at(x + 1, y + 1), at(x, y + 1)});
    }
  mesh.attributes.push_back(tag);
  compute_face_weighted_normals(mesh);
  return mesh;
}

/// Runs one clip_box step with `params` (validated by build_settings) on `mesh`.
void clip(TriangleMesh& mesh, const json& params) {
  const config::Settings s = test::post_settings(0.025f, 1.0, {{{"type", "clip_box"}, {"params", params}}});
  REQUIRE(s.pipeline.post_steps.size() == 1);
  s.pipeline.post_steps[0]->apply(mesh, post::PostInput{}, null_context());
}

bool inside(Vec3f p, Vec3f min, Vec3f max) {
  return p.x >= min.x && p.y >= min.y && p.z >= min.z && p.x <= max.x && p.y <= max.y && p.z <= max.z;
}

using Corners = std::set<std::array<float, 9>>;

/// Each triangle as the positions of its corners.
Corners corners(const TriangleMesh& mesh) {
  Corners out;
  for (const auto& t : mesh.triangles) {
    const Vec3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    out.insert({a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z});
  }
  return out;
}

std::string clip_error(const json& params) {
  try {
    TriangleMesh mesh = ramp();
    clip(mesh, params);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const Vec3f kMin{2, 3, -1}, kMax{6, 8, 0.45f};  // x ≤ 6 and z = 0.1·x ≤ 0.45: x in [2, 4], y in [3, 8]

}  // namespace

TEST_CASE("clip_box: removes exactly the triangles with a vertex outside the box") {
  const TriangleMesh original = ramp();
  Corners expected;
  for (const auto& t : original.triangles)
    if (inside(original.vertices[t[0]], kMin, kMax) && inside(original.vertices[t[1]], kMin, kMax) &&
        inside(original.vertices[t[2]], kMin, kMax)) {
      const Vec3f a = original.vertices[t[0]], b = original.vertices[t[1]], c = original.vertices[t[2]];
      expected.insert({a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z});
    }
  REQUIRE(expected.size() == 2 * 2 * 5);  // unit squares x in {2, 3}, y in {3, …, 7}

  TriangleMesh mesh = original;
  clip(mesh, {{"min", {2, 3, -1}}, {"max", {6, 8, 0.45}}});
  CHECK(mesh.triangle_count() == 20);
  CHECK(corners(mesh) == expected);
  CHECK(mesh.vertex_count() == 3 * 6);  // unreferenced vertices are removed
  REQUIRE(mesh.normals.size() == mesh.vertex_count());
  REQUIRE(mesh.attribute("tag") != nullptr);
  REQUIRE(mesh.attribute("tag")->size() == mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Vec3f p = mesh.vertices[v];
    CHECK(inside(p, kMin, kMax));
    CHECK(mesh.attribute("tag")->value(v) == 100.0 * p.x + p.y);  // attributes follow their vertices
    const auto old = static_cast<std::size_t>(p.y) * kSide + static_cast<std::size_t>(p.x);
    CHECK(mesh.normals[v] == original.normals[old]);
  }
}

TEST_CASE("clip_box: clamp_vertices keeps every triangle and moves every vertex into the box") {
  const TriangleMesh original = ramp();
  TriangleMesh mesh = original;
  clip(mesh, {{"min", {2, 3, -1}}, {"max", {6, 8, 0.45}}, {"clamp_vertices", true}});
  CHECK(mesh.triangles == original.triangles);
  REQUIRE(mesh.vertex_count() == original.vertex_count());
  std::size_t moved = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    CHECK(inside(mesh.vertices[v], kMin, kMax));
    const Vec3f o = original.vertices[v];
    if (inside(o, kMin, kMax)) CHECK(mesh.vertices[v] == o);
    else ++moved;
    const Vec3f expected{std::clamp(o.x, kMin.x, kMax.x), std::clamp(o.y, kMin.y, kMax.y), std::clamp(o.z, kMin.z, kMax.z)};
    CHECK(mesh.vertices[v] == expected);
    CHECK(std::abs(norm(mesh.normals[v]) - 1.0f) < 1e-5f);
  }
  CHECK(moved == original.vertex_count() - 18);
  CHECK(mesh.attribute("tag")->floats == original.attribute("tag")->floats);
}

TEST_CASE("clip_box: parameters are validated; without corners the mesh is unchanged") {
  CHECK(clip_error({{"min", {0, 0, 1}}, {"max", {1, 1, 0}}}) ==
        "/postprocess/0/params/max: lies below min on the z axis (0.0 < 1.0)");
  CHECK(clip_error({{"min", {0, 0}}}).find("/postprocess/0/params/min: must be a point") == 0);
  CHECK(clip_error({{"clamp", true}}) == "/postprocess/0/params/clamp: unknown parameter; valid: min, max, clamp_vertices");
  const TriangleMesh original = ramp();
  TriangleMesh mesh = original;
  clip(mesh, json::object());
  CHECK(mesh.vertices == original.vertices);
  CHECK(mesh.triangles == original.triangles);
  clip(mesh, {{"max", {100, 100, 0.25}}});  // one corner: x ≤ 2 (z = 0.1·x ≤ 0.25)
  CHECK(mesh.triangle_count() == 2 * 2 * 10);
}
