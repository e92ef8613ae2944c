// PLY from memory, read both as a particle file and as a triangle mesh.
#include <cstdint>

#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    surfrec::io::read_particles_from_memory({data, size}, "ply", "fuzz.ply");
  } catch (const surfrec::Error&) {
  }
  try {
    const surfrec::TriangleMesh mesh = surfrec::io::read_mesh_from_memory({data, size}, "fuzz.ply");
    for (const auto& t : mesh.triangles)
      for (std::uint32_t v : t)
        if (v >= mesh.vertices.size()) __builtin_trap();  // the reader promises valid indices
    for (const auto& q : mesh.quads)
      for (std::uint32_t v : q)
        if (v >= mesh.vertices.size()) __builtin_trap();
  } catch (const surfrec::Error&) {
  }
  return 0;
}
