#pragma once
/// \file
/// \brief VTK's own mesh readers, unwrapped, for checking surfrec's writers in tests.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/core/types.hpp"

namespace surfrec::io::detail {

/// \brief What one of VTK's reference readers found in a mesh file.
struct ReferenceMesh {
  std::vector<Vec3f> points;                            ///< all points, in file order
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< polygon cells with exactly 3 points
  std::size_t other_cells = 0;           ///< all other cells: larger polygons, strips, lines, vertices
  bool has_normals = false;              ///< the reader found point normals
  std::vector<std::string> point_arrays;  ///< names of all point arrays, normals included
};

/// \brief Reads a mesh file with VTK's stock reader for its extension and no surfrec conversion:
/// vtkPolyDataReader for `.vtk`, vtkPLYReader for `.ply`, vtkXMLPolyDataReader for `.vtp`.
/// \throw IoError naming the file if it is missing, VTK reports an error, or a cell index is out
/// of range.
ReferenceMesh read_with_vtk_reference_reader(const std::filesystem::path& path);

/// \brief Reads particles from a legacy (`.vtk`) or XML (`.vtu`, `.vtp`) VTK file through VTK's
/// readers, converted as surfrec converts them (points, every numeric point array with 1-4
/// components, floating types as Float32, integer types as Int32): the oracle that surfrec's own
/// VTK readers are tested against.
/// \throw IoError naming the file if VTK cannot read it or a value does not convert.
ParticleSet read_particles_with_vtk(const std::filesystem::path& path);

/// \brief Reads a triangle mesh from a `.vtk` or `.vtp` file through VTK's readers, converted as
/// surfrec converts meshes (polygons fanned, strips split, normals, point arrays).
/// \throw IoError naming the file if VTK cannot read it or it holds volume cells.
TriangleMesh read_mesh_with_vtk(const std::filesystem::path& path);

}  // namespace surfrec::io::detail
