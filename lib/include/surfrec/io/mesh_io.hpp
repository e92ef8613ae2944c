#pragma once
/// \file
/// \brief Reading and writing triangle meshes; the format is chosen by the file extension.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::io {

/// \brief Options that writers honour where their format allows.
struct MeshWriteOptions {
  bool binary = true;  ///< false: ASCII variant of the format (PLY, legacy VTK)
};

/// \brief A mesh file format (reader, writer or both). Implementations are stateless.
/// \ingroup io
class MeshFormat {
 public:
  virtual ~MeshFormat() = default;
  virtual std::string name() const = 0;
  /// \brief Lower-case extensions including the dot.
  virtual std::vector<std::string> extensions() const = 0;
  virtual bool can_read() const = 0;
  virtual bool can_write() const = 0;
  /// \throw IoError naming the file and the problem.
  virtual TriangleMesh read(const std::filesystem::path& path) const = 0;
  /// \brief True if parse() reads file contents already in memory.
  virtual bool can_parse_memory() const { return false; }
  /// \brief Reads a mesh from the bytes of a file; `name` only appears in error messages.
  /// \throw IoError naming `name` on any problem, or if the format reads only from files.
  virtual TriangleMesh parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& name) const;
  /// \brief Writes `mesh` into `path` (the caller handles the temporary name; see write_mesh()).
  virtual void write(const TriangleMesh& mesh, const std::filesystem::path& path,
                     const MeshWriteOptions& options) const = 0;
};

/// \brief The registered mesh formats.
/// \ingroup io
class MeshFormatRegistry {
 public:
  void add(std::unique_ptr<MeshFormat> format);
  /// \brief The format handling the extension of `path` for reading (`for_write` false) or writing.
  /// \throw IoError listing the supported extensions if none does.
  const MeshFormat& for_path(const std::filesystem::path& path, bool for_write) const;
  std::vector<std::string> names() const;
  /// \brief Extensions that can be written, e.g. {".ply", ".vtk"}.
  std::vector<std::string> writable_extensions() const;

 private:
  std::vector<std::unique_ptr<MeshFormat>> formats_;
};

/// \brief The process-wide mesh format registry, with the built-in formats registered.
MeshFormatRegistry& mesh_formats();

/// \brief Checks that `mesh` can be written: at most 2^31 - 1 vertices, every triangle and quad
/// index in range, one normal per vertex (or none), every attribute named, with 1-4 components per vertex,
/// and none called "Normals" beside vertex normals.
/// \throw IoError naming `path` and the first problem.
void check_mesh_for_writing(const TriangleMesh& mesh, const std::filesystem::path& path);

/// \brief Writes a mesh atomically: into a temporary file in the target folder, then renamed.
/// A failure (full disk, crash) never leaves a half-written file under `path`.
/// \throw IoError naming the file.
void write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options = {});

/// \brief Reads a triangle mesh; format by extension. Quads: every built-in mesh format (legacy
/// `.vtk`, `.vtp`, `.ply`) writes `mesh.quads` as 4-vertex polygons and reads 4-vertex polygons
/// (and VTK_QUAD cells) back into `quads`; other polygons are fan-triangulated.
TriangleMesh read_mesh(const std::filesystem::path& path);

/// \brief Reads a mesh from file contents in memory, the format chosen by the extension of `name`.
/// \throw IoError naming `name` on any problem, or if that format reads only from files.
TriangleMesh read_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::filesystem::path& name);

}  // namespace surfrec::io
