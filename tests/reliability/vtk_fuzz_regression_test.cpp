// Inputs the VTK fuzz targets found (tests/fuzz/vtk_fuzz.cpp), each with the behaviour fixed beside
// it; the inputs are committed under tests/reliability/fuzz_findings/vtk_*/.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/io/vtk_formats.hpp"

using namespace surfrec;

TEST_CASE("fuzz finding (vtk_legacy): a CELLS block whose cells overrun its size is rejected before VTK reads it") {
  io::register_vtk_formats(io::particle_formats(), io::mesh_formats());
  // Version 4.1 header with "CELLS 7 6" followed by a 5.x OFFSETS block: VTK 9.1's legacy reader
  // took the offsets for cell sizes and read far past its buffer (SEGV in vtkCellArray::AppendLegacyFormat).
  const std::filesystem::path input =
      std::filesystem::path(SURFREC_FUZZ_FINDINGS) / "vtk_legacy" / "cells_size_disagrees.vtk";
  std::string what;
  try {
    io::read_particles(input);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK(what.find("cells_size_disagrees.vtk") != std::string::npos);
  CHECK(what.find("the block \"CELLS 7 6\"") != std::string::npos);
  std::string mesh_error;
  try {
    io::read_mesh(input);
  } catch (const IoError& e) {
    mesh_error = e.what();
  }
  CHECK(mesh_error.find("CELLS 7 6") != std::string::npos);
}

TEST_CASE("fuzz finding (vtk_legacy): a garbled version line is rejected before VTK reads the file") {
  io::register_vtk_formats(io::particle_formats(), io::mesh_formats());
  // "# vtk DataFile Version 5.LINES 1": VTK 9.1's reader crashed (null read in vtkDataReader::ReadString).
  const std::filesystem::path input =
      std::filesystem::path(SURFREC_FUZZ_FINDINGS) / "vtk_legacy" / "garbled_version_line.vtk";
  for (bool as_mesh : {false, true}) {
    CAPTURE(as_mesh);
    std::string what;
    try {
      if (as_mesh) io::read_mesh(input);
      else io::read_particles(input);
    } catch (const IoError& e) {
      what = e.what();
    }
    CHECK(what.find("line 1") != std::string::npos);
    CHECK(what.find("Version 5.LINES 1") != std::string::npos);
  }
}

TEST_CASE("fuzz finding (vtk_xml): a compression header claiming huge blocks is rejected before VTK allocates") {
  io::register_vtk_formats(io::particle_formats(), io::mesh_formats());
  // A 16 KB .vtu whose appended, zlib-compressed points array starts with a block count and block
  // size of hundreds of GB: VTK 9.1's vtkXMLDataParser::ReadCompressionHeader allocated what it says.
  const std::filesystem::path input =
      std::filesystem::path(SURFREC_FUZZ_FINDINGS) / "vtk_xml" / "compression_header_claims_huge_blocks.vtu";
  std::string what;
  try {
    io::read_particles(input);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK(what.find("compression_header_claims_huge_blocks.vtu") != std::string::npos);
  CHECK(what.find("compressed blocks of") != std::string::npos);
  CHECK(what.find("more than a file of 16525 bytes can hold") != std::string::npos);
}

TEST_CASE("vtk_xml: the size checks accept every valid file of the shared data and the seeds") {
  io::register_vtk_formats(io::particle_formats(), io::mesh_formats());
  // Compressed appended (raw), base64 inline and ASCII arrays, UInt64 headers.
  for (const char* name : {"fluid_250_particles.vtu", "fluid_encoded_250_particles.vtu", "ascii_grid.vtu"}) {
    const std::filesystem::path input = std::filesystem::path(SURFREC_FUZZ_FINDINGS) / ".." / ".." / "fuzz" /
                                        "corpus" / "vtk_xml" / name;
    CAPTURE(name);
    CHECK(io::read_particles(input).size() > 0);
  }
}
