// Inputs the VTK fuzz targets found (tests/fuzz/vtk_fuzz.cpp), each with the behaviour fixed beside
// it; the inputs are committed under tests/reliability/fuzz_findings/vtk_*/. They were found when
// surfrec read VTK files through VTK's readers; surfrec now reads them with its own readers (the
// process-wide registries), and the VTK-backed readers of tests/vtk_reference, kept as the
// reference the built-in readers are tested against, still guard VTK from them.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/io/vtk_reference_reader.hpp"

using namespace surfrec;

namespace {

std::filesystem::path finding(const char* target, const char* name) {
  return std::filesystem::path(SURFREC_FUZZ_FINDINGS) / target / name;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("fuzz finding (vtk_legacy): a 4.1 header over 5.x OFFSETS/CONNECTIVITY cells") {
  // Version 4.1 header with "CELLS 7 6" followed by a 5.x OFFSETS block: VTK 9.1's legacy reader
  // took the offsets for cell sizes and read far past its buffer (SEGV in vtkCellArray::AppendLegacyFormat).
  const auto input = finding("vtk_legacy", "cells_size_disagrees.vtk");
  // surfrec's reader recognises the layout by the OFFSETS line and reads the file as written.
  const ParticleSet particles = io::read_particles(input);
  CHECK(particles.size() == 6);
  REQUIRE(particles.attribute("id") != nullptr);
  CHECK(particles.attribute("id")->value(5) == 5);
  const TriangleMesh mesh = io::read_mesh(input);
  CHECK(mesh.vertices.size() == 6);
  CHECK(mesh.triangles.empty());  // vertex cells only
  // The VTK-backed reader refuses it before VTK sees it.
  const std::string what = error_of([&] { io::detail::read_particles_with_vtk(input); });
  CHECK(what.find("cells_size_disagrees.vtk") != std::string::npos);
  CHECK(what.find("the block \"CELLS 7 6\"") != std::string::npos);
}

TEST_CASE("fuzz finding (vtk_legacy): a garbled version line is rejected") {
  // "# vtk DataFile Version 5.LINES 1": VTK 9.1's reader crashed (null read in vtkDataReader::ReadString).
  const auto input = finding("vtk_legacy", "garbled_version_line.vtk");
  for (const bool as_mesh : {false, true}) {
    CAPTURE(as_mesh);
    const std::string what = error_of([&] {
      if (as_mesh)
        io::read_mesh(input);
      else
        io::read_particles(input);
    });
    CHECK(what.find("garbled_version_line.vtk") != std::string::npos);
    CHECK(what.find("line 1") != std::string::npos);
    CHECK(what.find("Version 5.LINES 1") != std::string::npos);
  }
  CHECK(error_of([&] { io::detail::read_particles_with_vtk(input); }).find("Version 5.LINES 1") != std::string::npos);
}

TEST_CASE("fuzz finding (vtk_legacy): POINTS of an unknown type") {
  const auto input = finding("vtk_legacy", "points_of_string_type.vtk");
  const std::string what = error_of([&] { io::read_particles(input); });
  CHECK(what.find("points_of_string_type.vtk (line 5)") != std::string::npos);
  CHECK(what.find("unknown data type \"stringf#loat\" for POINTS") != std::string::npos);
}

TEST_CASE("fuzz finding (vtk_xml): a compression header claiming huge blocks is rejected before allocating") {
  // A 16 KB .vtu whose appended, zlib-compressed points array starts with a block count and block
  // size of hundreds of GB: VTK 9.1's vtkXMLDataParser::ReadCompressionHeader allocated what it says.
  const auto input = finding("vtk_xml", "compression_header_claims_huge_blocks.vtu");
  const std::string what = error_of([&] { io::read_particles(input); });
  CHECK(what.find("compression_header_claims_huge_blocks.vtu") != std::string::npos);
  CHECK(what.find("DataArray \"Points\"") != std::string::npos);
  CHECK(what.find("inflates to more than the 6000 bytes its header declares") != std::string::npos);
  const std::string vtk = error_of([&] { io::detail::read_particles_with_vtk(input); });
  CHECK(vtk.find("compressed blocks of") != std::string::npos);
  CHECK(vtk.find("more than a file of 16525 bytes can hold") != std::string::npos);
}

TEST_CASE("vtk_xml: the shared files and the seeds read through both readers alike") {
  // Compressed appended (raw), base64 inline and ASCII arrays, UInt64 headers.
  for (const char* name : {"fluid_250_particles.vtu", "fluid_encoded_250_particles.vtu", "ascii_grid.vtu"}) {
    const std::filesystem::path input =
        std::filesystem::path(SURFREC_FUZZ_FINDINGS) / ".." / ".." / "fuzz" / "corpus" / "vtk_xml" / name;
    CAPTURE(name);
    const ParticleSet ours = io::read_particles(input);
    const ParticleSet theirs = io::detail::read_particles_with_vtk(input);
    CHECK(ours.size() > 0);
    CHECK(ours.positions == theirs.positions);
    CHECK(ours.attributes.size() == theirs.attributes.size());
  }
}

TEST_CASE("fuzz findings from the VTK-backed reading: surfrec's own readers reject them with the numbers") {
  // Inputs on which VTK 9.1 leaked (a garbled CELL_TYPES count) or allocated from the compression
  // header (blocks counts of 8.5e9 and 9.1e18 in a 16 KB file).
  CHECK(error_of([] {
          io::read_particles(finding("vtk_legacy", "cell_types_count_garbled.vtk"));
        }).find("(byte 368): expected the number of cells after CELL_TYPES") != std::string::npos);
  CHECK(error_of([] { io::read_particles(finding("vtk_xml", "compression_header_claims_8e9_blocks.vtu")); })
            .find("DataArray \"velocity\" (appended, offset 6561) claims 8506083707 compressed blocks but the "
                  "appended data holds only 8730 more bytes") != std::string::npos);
  CHECK(error_of([] {
          io::read_particles(finding("vtk_xml", "compression_header_claims_9e18_blocks.vtu"));
        }).find("claims 9094999099394588183 compressed blocks") != std::string::npos);
}
