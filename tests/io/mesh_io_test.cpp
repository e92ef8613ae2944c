#include <doctest/doctest.h>

#include <fstream>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;

TEST_CASE("write_mesh: a failing writer leaves neither the target nor a temporary file") {
  const fs::path dir = test::scratch_dir("atomic");
  {
    std::ofstream(dir / "keep.vtk") << "old content";
  }
  CHECK_THROWS_AS(io::write_atomically(dir / "keep.vtk",
                                       [](const fs::path& temp) {
                                         std::ofstream(temp) << "partial";
                                         throw IoError(temp, "simulated failure");
                                       }),
                  IoError);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    CHECK(e.path().filename() == "keep.vtk");
  }
  CHECK(files == 1);
  std::ifstream in(dir / "keep.vtk");
  std::string content;
  std::getline(in, content);
  CHECK(content == "old content");
}

TEST_CASE("write_mesh: unknown extension and missing folder are reported") {
  const fs::path dir = test::scratch_dir("mesh_errors");
  CHECK_THROWS_WITH_AS(io::write_mesh(test::octahedron(), dir / "m.stl"), doctest::Contains("supported: "), IoError);
  CHECK_THROWS_WITH_AS(io::write_mesh(test::octahedron(), dir / "no" / "m.ply"),
                       doctest::Contains("output folder does not exist"), IoError);
}

TEST_CASE("vtk legacy writer: binary big-endian POLYDATA with normals and attributes") {
  const fs::path dir = test::scratch_dir("vtk_writer");
  TriangleMesh m = test::octahedron();
  m.attributes.push_back({"speed", ScalarType::Float32, 1, {0, 1, 2, 3, 4, 5}, {}});
  io::write_mesh(m, dir / "m.vtk");
  std::ifstream in(dir / "m.vtk", std::ios::binary);
  std::string line;
  std::vector<std::string> header;
  for (int i = 0; i < 5 && std::getline(in, line); ++i) header.push_back(line);
  CHECK(header[0] == "# vtk DataFile Version 3.0");
  CHECK(header[2] == "BINARY");
  CHECK(header[3] == "DATASET POLYDATA");
  CHECK(header[4] == "POINTS 6 float");
  unsigned char first[4];
  in.read(reinterpret_cast<char*>(first), 4);  // x of vertex 0 = 1.0f big-endian
  CHECK(first[0] == 0x3f);
  CHECK(first[1] == 0x80);
}
