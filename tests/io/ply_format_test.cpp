#include <doctest/doctest.h>

#include <fstream>

#include "helpers/bgeo_writer.hpp"
#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;

namespace {
TriangleMesh mesh_with_attributes() {
  TriangleMesh m = test::octahedron();
  Attribute speed{"speed", ScalarType::Float32, 1, {}, {}}, velocity{"velocity", ScalarType::Float32, 3, {}, {}},
      label{"label", ScalarType::Int32, 1, {}, {}};
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    speed.floats.push_back(0.5f * i);
    velocity.floats.insert(velocity.floats.end(), {1.0f * i, 2.0f, -3.0f});
    label.ints.push_back(static_cast<std::int32_t>(i) - 2);
  }
  m.attributes = {speed, velocity, label};
  return m;
}
}  // namespace

TEST_CASE("ply: mesh round trip, binary and ASCII, with normals and attributes") {
  const fs::path dir = test::scratch_dir("ply_roundtrip");
  const TriangleMesh m = mesh_with_attributes();
  for (bool binary : {true, false}) {
    CAPTURE(binary);
    const fs::path p = dir / (binary ? "b.ply" : "a.ply");
    io::write_mesh(m, p, {binary});
    const TriangleMesh got = io::read_mesh(p);
    CHECK(got.vertices == m.vertices);
    CHECK(got.triangles == m.triangles);
    CHECK(got.normals == m.normals);
    REQUIRE(got.attributes.size() == 3);
    CHECK(got.attribute("speed")->floats == m.attribute("speed")->floats);
    CHECK(got.attribute("velocity")->components == 3);
    CHECK(got.attribute("velocity")->floats == m.attribute("velocity")->floats);
    CHECK(got.attribute("label")->ints == m.attribute("label")->ints);
    // The same file read as a point cloud.
    const ParticleSet points = io::read_particles(p);
    CHECK(points.size() == m.vertices.size());
  }
  // No temporary files are left behind.
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().string().find(".tmp-") == std::string::npos);
}

TEST_CASE("ply: point clouds with other property types and big-endian data") {
  const fs::path dir = test::scratch_dir("ply_points");
  {
    std::ofstream out(dir / "a.ply", std::ios::binary);
    out << "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty double x\nproperty double y\n"
           "property double z\nproperty uchar flag\nproperty float density\nend_header\n"
           "0 0 0 1 1000\n1 2 3 0 990.5\n-1 -2 -3 255 1001\n";
  }
  ParticleSet s = io::read_particles(dir / "a.ply");
  REQUIRE(s.size() == 3);
  CHECK(s.positions[2] == Vec3f{-1, -2, -3});
  CHECK(s.attribute("flag")->ints == std::vector<std::int32_t>{1, 0, 255});
  CHECK(s.attribute("density")->floats[1] == 990.5f);
  {
    std::vector<std::uint8_t> body;
    for (float v : {1.0f, 2.0f, 3.0f}) test::put_bef(body, v);
    std::ofstream out(dir / "be.ply", std::ios::binary);
    out << "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
           "end_header\n";
    out.write(reinterpret_cast<const char*>(body.data()), 12);
  }
  s = io::read_particles(dir / "be.ply");
  REQUIRE(s.size() == 1);
  CHECK(s.positions[0] == Vec3f{1, 2, 3});
}

TEST_CASE("ply: truncated and corrupted files are reported with file and position") {
  const fs::path dir = test::scratch_dir("ply_bad");
  const TriangleMesh m = mesh_with_attributes();
  io::write_mesh(m, dir / "ok.ply");
  const auto bytes = test::read_bytes(dir / "ok.ply");
  test::write_bytes(dir / "cut.ply", {bytes.begin(), bytes.end() - 20});
  CHECK_THROWS_WITH_AS(io::read_mesh(dir / "cut.ply"), doctest::Contains("cut.ply (byte"), IoError);
  auto corrupt = bytes;
  corrupt[1] = 'X';
  test::write_bytes(dir / "magic.ply", corrupt);
  CHECK_THROWS_WITH_AS(io::read_mesh(dir / "magic.ply"), doctest::Contains("magic \"ply\" not found"), IoError);
  {
    std::ofstream out(dir / "huge.ply", std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
           "property float z\nend_header\n";
  }
  CHECK_THROWS_WITH_AS(io::read_particles(dir / "huge.ply"), doctest::Contains("claims 4000000000 entries"), IoError);
  {
    std::ofstream out(dir / "text.ply", std::ios::binary);
    out << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
           "end_header\n1 2 3\n4 oops 6\n";
  }
  CHECK_THROWS_WITH_AS(io::read_particles(dir / "text.ply"), doctest::Contains("text.ply (line 9)"), IoError);
  {
    std::ofstream out(dir / "index.ply", std::ios::binary);
    out << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  }
  CHECK_THROWS_WITH_AS(io::read_mesh(dir / "index.ply"), doctest::Contains("refers to vertex 7"), IoError);
}
