#pragma once
/// \file
/// \brief surfrec's own reader of VTK XML serial files, `.vtu` (UnstructuredGrid) and `.vtp`
/// (PolyData), without the VTK library. Private to the library.
///
/// Reads from memory (so it can be fuzzed in-process): `<?xml ...?>`, comments, one `<VTKFile>`
/// with `byte_order` LittleEndian or BigEndian, `header_type` UInt32 (the default) or UInt64, no
/// compressor or `vtkZLibDataCompressor`; one or more `<Piece>` elements, concatenated in file
/// order; DataArrays of type Int8 … UInt64, Float32 and Float64 in the formats `ascii`, `binary`
/// (inline base64, the compression header and the blocks encoded together or separately) and
/// `appended` (`<AppendedData encoding="raw">` or `"base64"`). String arrays, `<CellData>` and
/// `<FieldData>` are skipped.
///
/// The result is what the VTK-backed readers of `tests/vtk_reference` return for the same file:
/// positions as `float`; every numeric point array with 1–4 components an Attribute (floating
/// types as Float32, integer types as Int32, an IoError if a value does not fit), unnamed arrays
/// called `unnamed_<index>`, in file order; every piece must carry the same point arrays as the
/// first.
/// Meshes: polygons of 4 points (and `.vtu` quad cells) read as quads, other polygons fanned (0, j, j+1), strips split with alternating orientation, polygons of
/// all pieces before their strips (`.vtp`), cells in file order (`.vtu`, volume cells refused);
/// normals are the PointData's active `Normals` or else an array named "Normals" with 3 floating
/// components, and then not also an attribute.
///
/// Every count in the file is checked against the bytes that can hold it before anything is
/// allocated; compressed blocks inflate into buffers of their declared size only.

#include <memory>

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io::detail {

/// \brief Particles from `.vtu` and `.vtp` files: name "vtk_xml", extensions {".vtu", ".vtp"};
/// sniff accepts XML whose `<VTKFile type>` is UnstructuredGrid or PolyData.
/// \throw IoError (from read/parse) naming the file and what is wrong; zero points is an error.
std::unique_ptr<ParticleFormat> make_vtk_xml_particle_format();

/// \brief Triangle meshes from `.vtp` files (a `.vtu` holding surface cells is read as well):
/// name "vtp_reader", extension ".vtp". Reads only; `.vtp` files are written by the VTK module.
std::unique_ptr<MeshFormat> make_vtp_mesh_reader();

}  // namespace surfrec::io::detail
