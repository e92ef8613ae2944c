// surfrec's own VTK readers, from memory: legacy `.vtk` (SURFREC_FUZZ_FORMAT "vtk", meshes as
// ".vtk") or XML `.vtu`/`.vtp` (SURFREC_FUZZ_FORMAT "vtk_xml", meshes as ".vtp"). Each input is
// read as particles and as a mesh; a mesh's indices must be in range.
#include <cstdint>
#include <span>

#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    const surfrec::ParticleSet particles =
        surfrec::io::read_particles_from_memory(bytes, SURFREC_FUZZ_FORMAT, "fuzz" SURFREC_FUZZ_MESH_EXTENSION);
    if (particles.size() == 0) __builtin_trap();
    for (const auto& a : particles.attributes)
      if (a.size() != particles.size()) __builtin_trap();
  } catch (const surfrec::Error&) {
  }
  try {
    const surfrec::TriangleMesh mesh = surfrec::io::read_mesh_from_memory(bytes, "fuzz" SURFREC_FUZZ_MESH_EXTENSION);
    for (const auto& t : mesh.triangles)
      for (std::uint32_t v : t)
        if (v >= mesh.vertices.size()) __builtin_trap();
    for (const auto& q : mesh.quads)
      for (std::uint32_t v : q)
        if (v >= mesh.vertices.size()) __builtin_trap();
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size()) __builtin_trap();
  } catch (const surfrec::Error&) {
  }
  return 0;
}
