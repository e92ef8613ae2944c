// The Wavefront OBJ mesh format: exact round trips (positions, normals, triangles, quads), what
// other exporters write, and errors with the line.
#include <doctest/doctest.h>

#include <fstream>
#include <string>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"

using namespace surfrec;

namespace {
TriangleMesh parse(const std::string& text) {
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  return io::read_mesh_from_memory(bytes, "test.obj");
}

std::string parse_error(const std::string& text) {
  try {
    (void)parse(text);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("obj: a mesh with normals and quads reads back exactly") {
  TriangleMesh mesh = test::octahedron();
  mesh.vertices.push_back({0.1f, 1e-7f, -3.25f});  // values that need every digit
  mesh.normals.push_back(normalized(Vec3f{1, 2, 3}));
  mesh.quads.push_back({0, 1, 6, 2});
  const auto path = test::scratch_dir("obj") / "mesh.obj";
  io::write_mesh(mesh, path);
  const TriangleMesh back = io::read_mesh(path);
  CHECK(back.vertices == mesh.vertices);
  CHECK(back.normals == mesh.normals);
  CHECK(back.triangles == mesh.triangles);
  CHECK(back.quads == mesh.quads);

  mesh.normals.clear();  // without normals: plain "f a b c"
  io::write_mesh(mesh, path);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(text.find("vn") == std::string::npos);
  const auto& t = mesh.triangles[0];
  CHECK(text.find("\nf " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) +
                  "\n") != std::string::npos);
  CHECK(io::read_mesh(path).normals.empty());
}

TEST_CASE("obj: what other exporters write") {
  const TriangleMesh m = parse(
      "# a comment\r\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nvt 0 0\n"
      "vn 0 0 1\ns off\nusemtl m\nf 1/1 2/1 3/1\nf -5//1 -4//1 -3//1 -2//1\nf 1 2 3 4 5\n");
  CHECK(m.vertices.size() == 5);
  CHECK(m.quads.size() == 1);
  CHECK(m.triangles.size() == 1 + 3);  // the triangle, and the pentagon fanned into three
  CHECK(m.quads[0] == std::array<std::uint32_t, 4>{0, 1, 2, 3});
  CHECK(m.normals.empty());  // the fifth vertex has no normal: partial normals are left out
}

TEST_CASE("obj: errors name the file and the line") {
  CHECK(parse_error("v 0 0 0\nv 1 0\n") == "test.obj (line 2): vertex needs three finite numbers");
  CHECK(parse_error("v 0 0 0\nv 1 0 0\nf 1 2 3\n").find("test.obj (line 3): vertex index 3 is out of range (2 so far)") == 0);
  CHECK(parse_error("v 0 0 0\nf 1 1\n") == "test.obj (line 2): a face needs at least three corners");
  CHECK(parse_error("f a b c\n").find("test.obj (line 1): face corner \"a\" is not a vertex index") == 0);
}

TEST_CASE("obj: a configuration may write it") {
  nlohmann::json cfg = config::default_config();
  cfg["output"]["format"] = "obj";
  CHECK(config::build_settings(cfg).output.format == "obj");
}
