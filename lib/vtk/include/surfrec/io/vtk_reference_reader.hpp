#pragma once
/// \file
/// \brief VTK's own mesh readers, unwrapped, for checking surfrec's writers in tests.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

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

}  // namespace surfrec::io::detail
