#pragma once
/// \file
/// \brief surfrec's own reader of legacy VTK files (`# vtk DataFile Version x.y`), without the VTK
/// library. Private to the library; the formats are registered in register_builtin_formats.cpp.
///
/// Supported: versions 2.0 to 5.1 (any x.y is accepted), ASCII and BINARY (big-endian), datasets
/// POLYDATA and UNSTRUCTURED_GRID, cell blocks in both layouts (count-prefixed records and the
/// 5.x OFFSETS / CONNECTIVITY arrays), POINT_DATA and CELL_DATA with SCALARS, COLOR_SCALARS,
/// LOOKUP_TABLE, VECTORS, NORMALS, TEXTURE_COORDINATES, TENSORS, TENSORS6, GLOBAL_IDS,
/// PEDIGREE_IDS, EDGE_FLAGS, FIELD and METADATA blocks. The result equals what VTK's readers plus
/// surfrec's conversion give (tests/vtk_reference/src/vtk_formats.cpp). Files are parsed from
/// memory and every count in them is checked against the bytes that follow before anything is
/// allocated from it.
#include <memory>

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io::detail {

/// \brief Particles from legacy `.vtk` files: name "vtk", extension ".vtk", sniffs "# vtk DataFile".
/// Positions are the points; every numeric point array with 1–4 components becomes an attribute
/// (floating types as Float32, integer types as Int32); cells are checked and skipped.
std::unique_ptr<ParticleFormat> make_vtk_legacy_particle_format();

/// \brief Triangle meshes from and to legacy `.vtk` files: name "vtk", extension ".vtk". Reading
/// keeps 4-point polygons (and VTK_QUAD cells) as quads, fans other polygons, splits triangle
/// strips and rejects volume cells; writing is the legacy writer of
/// make_vtk_legacy_mesh_writer() (POLYDATA, binary or ASCII).
std::unique_ptr<MeshFormat> make_vtk_legacy_mesh_format();

}  // namespace surfrec::io::detail
