#pragma once
// Factories of the built-in formats; each lives in its own .cpp. Private to the library.

#include <cstddef>
#include <cstdint>
#include <memory>

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io::detail {

std::unique_ptr<ParticleFormat> make_bgeo_particle_format();
std::unique_ptr<ParticleFormat> make_ply_particle_format();
std::unique_ptr<ParticleFormat> make_xyz_particle_format();
std::unique_ptr<MeshFormat> make_ply_mesh_format();
std::unique_ptr<MeshFormat> make_vtk_legacy_mesh_writer();
std::unique_ptr<MeshFormat> make_vtp_mesh_writer();
std::unique_ptr<MeshFormat> make_obj_mesh_format();

/// Largest decompressed size a gzip stream of `compressed_size` bytes can legitimately have
/// (deflate's maximum ratio is about 1032:1), plus slack.
inline std::uint64_t gzip_output_limit(std::uint64_t compressed_size) { return compressed_size * 1040 + (1u << 20); }

/// The mesh writers build their output in chunks of about this many bytes and write each at once:
/// one stream call per value costs more than the rest of the writing, a buffer of the whole file
/// would double the mesh's memory, and a small mesh touches only the pages it fills.
inline constexpr std::size_t kWriteChunkBytes = std::size_t{1} << 18;

}  // namespace surfrec::io::detail
