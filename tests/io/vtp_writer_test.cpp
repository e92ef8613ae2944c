// Tests of surfrec's own .vtp writer: what VTK's XML reader (the reader ParaView uses) finds in
// the files it writes, binary (appended, zlib blocks) and ASCII, and its refusals.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#if SURFREC_TEST_WITH_VTK
#include "surfrec/io/vtk_reference_reader.hpp"
#endif

namespace {

namespace fs = std::filesystem;
using surfrec::Attribute;
using surfrec::ScalarType;
using surfrec::TriangleMesh;
using surfrec::Vec3f;

/// A strip of `n` quads (2n triangles) in the plane z = sin(x), with normals and two attributes.
TriangleMesh strip_mesh(std::size_t n) {
  TriangleMesh mesh;
  for (std::size_t i = 0; i <= n; ++i)
    for (int j = 0; j < 2; ++j) {
      const float x = 0.001f * static_cast<float>(i);
      mesh.vertices.push_back({x, static_cast<float>(j), std::sin(x)});
      mesh.normals.push_back({-std::cos(x), 0.0f, 1.0f});
    }
  for (std::uint32_t i = 0; i < n; ++i) {
    mesh.triangles.push_back({2 * i, 2 * i + 2, 2 * i + 1});
    mesh.triangles.push_back({2 * i + 1, 2 * i + 2, 2 * i + 3});
  }
  Attribute velocity{"velocity", ScalarType::Float32, 3, {}, {}};
  Attribute id{"id", ScalarType::Int32, 1, {}, {}};
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    velocity.floats.insert(velocity.floats.end(), {1.5f * v, -0.25f, 1e-7f * v});
    id.ints.push_back(static_cast<std::int32_t>(v) - 7);
  }
  mesh.attributes = {velocity, id};
  return mesh;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("the vtp writer is registered for .vtp and writes binary and ASCII files") {
  const fs::path dir = surfrec::test::scratch_dir("vtp_writer");
  const TriangleMesh mesh = strip_mesh(200000);  // 4.8 MB of points: several zlib blocks per array
  for (const bool binary : {true, false}) {
    CAPTURE(binary);
    const fs::path path = dir / (binary ? "binary.vtp" : "ascii.vtp");
    surfrec::io::write_mesh(mesh, path, {.binary = binary});
    const std::string text = read_text(path);
    CHECK(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\""));
    CHECK(text.ends_with("</VTKFile>\n"));
    CHECK((text.find("<AppendedData encoding=\"raw\">") != std::string::npos) == binary);
    CHECK((text.find("vtkZLibDataCompressor") != std::string::npos) == binary);
    // Compressed: the raw arrays hold 40 bytes per vertex and 16 per triangle (22.4 MB).
    if (binary) CHECK(fs::file_size(path) < (40 * mesh.vertices.size() + 16 * mesh.triangles.size()) / 2);
#if SURFREC_TEST_WITH_VTK
    // VTK's own XML reader, with surfrec's conversion (positions, normals, attributes, triangles).
    const TriangleMesh back = surfrec::io::detail::read_mesh_with_vtk(path);
    REQUIRE(back.vertices.size() == mesh.vertices.size());
    REQUIRE(back.triangles.size() == mesh.triangles.size());
    CHECK(back.vertices == mesh.vertices);  // binary is exact; ASCII uses the shortest round-trip form
    CHECK(back.normals == mesh.normals);
    CHECK(back.triangles == mesh.triangles);
    REQUIRE(back.attributes.size() == 2);
    CHECK(back.attributes[0].name == "velocity");
    CHECK(back.attributes[0].components == 3);
    CHECK(back.attributes[0].floats == mesh.attributes[0].floats);
    CHECK(back.attributes[1].name == "id");
    CHECK(back.attributes[1].type == ScalarType::Int32);
    CHECK(back.attributes[1].ints == mesh.attributes[1].ints);
    const auto reference = surfrec::io::detail::read_with_vtk_reference_reader(path);
    CHECK(reference.has_normals);
    CHECK(reference.other_cells == 0);
#endif
  }
}

TEST_CASE("the vtp writer writes empty meshes, meshes without normals and names that need escaping") {
  const fs::path dir = surfrec::test::scratch_dir("vtp_writer_small");
  TriangleMesh empty;
  surfrec::io::write_mesh(empty, dir / "empty.vtp");
  CHECK(read_text(dir / "empty.vtp").find("NumberOfPoints=\"0\"") != std::string::npos);

  TriangleMesh mesh = strip_mesh(3);
  mesh.normals.clear();
  mesh.attributes[0].name = "a<b>&\"c\"";
  surfrec::io::write_mesh(mesh, dir / "plain.vtp");
  const std::string text = read_text(dir / "plain.vtp");
  CHECK(text.find("Name=\"a&lt;b&gt;&amp;&quot;c&quot;\"") != std::string::npos);
  CHECK(text.find("Normals=") == std::string::npos);
#if SURFREC_TEST_WITH_VTK
  const TriangleMesh back = surfrec::io::detail::read_mesh_with_vtk(dir / "plain.vtp");
  CHECK(back.vertices == mesh.vertices);
  CHECK(back.normals.empty());
  REQUIRE(back.attributes.size() == 2);
  CHECK(back.attributes[0].name == "a<b>&\"c\"");
  const TriangleMesh none = surfrec::io::detail::read_mesh_with_vtk(dir / "empty.vtp");
  CHECK(none.vertices.empty());
  CHECK(none.triangles.empty());
#endif
}

TEST_CASE("the vtp writer refuses inconsistent meshes and leaves no file") {
  const fs::path dir = surfrec::test::scratch_dir("vtp_writer_bad");
  TriangleMesh mesh = strip_mesh(2);
  mesh.triangles.push_back({0, 1, 99});
  CHECK_THROWS_WITH_AS(surfrec::io::write_mesh(mesh, dir / "bad.vtp"),
                       doctest::Contains("triangle 4 refers to vertex 99 of 6"), surfrec::IoError);
  mesh = strip_mesh(2);
  mesh.attributes[1].ints.pop_back();
  CHECK_THROWS_WITH_AS(surfrec::io::write_mesh(mesh, dir / "bad.vtp"),
                       doctest::Contains("attribute \"id\" has 5 values, expected 1 per vertex for 6 vertices"),
                       surfrec::IoError);
  CHECK_FALSE(fs::exists(dir / "bad.vtp"));
  CHECK(fs::is_empty(dir));  // no temporary left behind either
}

TEST_CASE("quads: .vtk, .vtp and .ply files with quads open in VTK's own readers, cell for cell") {
  // A strip of 8 unit cells: the first 5 as quads, the other 3 as triangle pairs.
  TriangleMesh mesh = strip_mesh(8);
  mesh.attributes.clear();
  for (std::uint32_t i = 0; i < 5; ++i) mesh.quads.push_back({2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1});
  mesh.triangles.erase(mesh.triangles.begin(), mesh.triangles.begin() + 10);
  const fs::path dir = surfrec::test::scratch_dir("quad_files");
  for (const char* ext : {".vtk", ".vtp", ".ply"})
    for (const bool binary : {true, false}) {
      CAPTURE(ext);
      CAPTURE(binary);
      const fs::path path = dir / (std::string(binary ? "binary" : "ascii") + ext);
      surfrec::io::write_mesh(mesh, path, {.binary = binary});
      const TriangleMesh back = surfrec::io::read_mesh(path);
      CHECK(back.triangles == mesh.triangles);
      CHECK(back.quads == mesh.quads);
#if SURFREC_TEST_WITH_VTK
      // VTK's stock reader: 3-point polygons are triangles, the 4-point ones "other cells".
      const auto reference = surfrec::io::detail::read_with_vtk_reference_reader(path);
      CHECK(reference.points.size() == mesh.vertices.size());
      CHECK(reference.triangles == mesh.triangles);
      CHECK(reference.other_cells == mesh.quads.size());
      if (std::string(ext) != ".ply") {  // surfrec's conversion of VTK's data keeps the quads
        const TriangleMesh converted = surfrec::io::detail::read_mesh_with_vtk(path);
        CHECK(converted.triangles == mesh.triangles);
        CHECK(converted.quads == mesh.quads);
      }
#endif
    }
}
