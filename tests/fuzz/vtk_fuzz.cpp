// The VTK adapter: our legacy/XML header checks, VTK's readers behind them, and the conversion of
// what they return. VTK reads only from files, so the input goes into a scratch file whose
// extension the build selects (SURFREC_FUZZ_EXTENSION: ".vtk" legacy, ".vtu" XML).
#include <cstdint>

#include "fuzz_common.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/io/vtk_formats.hpp"

namespace {
const std::filesystem::path& scratch() {
  static const std::filesystem::path path = [] {
    surfrec::io::register_vtk_formats(surfrec::io::particle_formats(), surfrec::io::mesh_formats());
    return surfrec::fuzz::scratch_file(SURFREC_FUZZ_EXTENSION);
  }();
  return path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& path = scratch();
  surfrec::fuzz::write_bytes(path, {data, size});
  try {
    surfrec::io::read_particles(path);
  } catch (const surfrec::Error&) {
  }
  if (path.extension() == ".vtk") {
    try {
      const surfrec::TriangleMesh mesh = surfrec::io::read_mesh(path);
      for (const auto& t : mesh.triangles)
        for (std::uint32_t v : t)
          if (v >= mesh.vertices.size()) __builtin_trap();
    } catch (const surfrec::Error&) {
    }
  }
  return 0;
}
