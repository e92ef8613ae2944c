#pragma once
/// \file
/// \brief Particle and mesh formats read and written through the VTK library: legacy `.vtk`,
/// XML `.vtu` and `.vtp`.
///
/// Only the `surfrec_vtk` target links VTK; this header does not include any VTK header.

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io {

/// \brief Adds the VTK-backed formats to the two registries.
///
/// Particle formats:
/// - `"vtk"`: legacy `.vtk` (ASCII or big-endian BINARY, UNSTRUCTURED_GRID or POLYDATA, the old
///   CELLS layout and the 5.x OFFSETS/CONNECTIVITY layout);
/// - `"vtk_xml"`: XML `.vtu` (UnstructuredGrid) and `.vtp` (PolyData), any encoding and compression
///   VTK understands.
///
/// Positions become `float`. Every point array with 1–4 components becomes an Attribute: integer
/// arrays as ScalarType::Int32 (an IoError if a value does not fit), floating arrays as
/// ScalarType::Float32. Point arrays with other component counts (tensors) and non-numeric arrays
/// are skipped without notice.
///
/// Mesh formats:
/// - `"vtk_mesh"` reads `.vtk` and `.vtp` (polygons are fan-triangulated, triangle strips split;
///   vertex and line cells are ignored); point normals go into TriangleMesh::normals, the other
///   point arrays into TriangleMesh::attributes;
/// - `"vtp"` writes `.vtp` (XML PolyData, appended raw binary, zlib-compressed; ASCII when
///   MeshWriteOptions::binary is false) with normals and attributes. It does not write `.vtk`.
///
/// VTK's own diagnostics never reach the terminal: the first call replaces VTK's process-wide
/// output window with one that hands messages to the surfrec reader that caused them (which puts
/// them into its IoError) and drops all others, and sets VTK's logger to write nothing to stderr.
///
/// Calling it again with registries that already hold these formats adds nothing.
void register_vtk_formats(ParticleFormatRegistry& particles, MeshFormatRegistry& meshes);

}  // namespace surfrec::io
