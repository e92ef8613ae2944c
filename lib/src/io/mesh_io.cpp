#include "surfrec/io/mesh_io.hpp"

#include <cstdint>
#include <limits>
#include <string>

#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/volume_io.hpp"

namespace surfrec::io {

void MeshFormatRegistry::add(std::unique_ptr<MeshFormat> format) {
  for (auto& existing : formats_)
    if (existing->name() == format->name()) {
      existing = std::move(format);
      return;
    }
  formats_.push_back(std::move(format));
}

std::vector<std::string> MeshFormatRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& f : formats_) out.push_back(f->name());
  return out;
}

std::vector<std::string> MeshFormatRegistry::writable_extensions() const {
  std::vector<std::string> out;
  for (const auto& f : formats_)
    if (f->can_write())
      for (const auto& e : f->extensions()) out.push_back(e);
  return out;
}

const MeshFormat& MeshFormatRegistry::for_path(const std::filesystem::path& path, bool for_write) const {
  const std::string ext = lower_extension(path);
  std::vector<std::string> known;
  for (const auto& f : formats_) {
    if (for_write ? !f->can_write() : !f->can_read()) continue;
    for (const auto& e : f->extensions()) {
      if (e == ext) return *f;
      known.push_back(e);
    }
  }
  throw IoError(path, std::string("cannot ") + (for_write ? "write" : "read") + " meshes with extension \"" + ext +
                          "\"; supported: " + join_names(known));
}

void check_mesh_for_writing(const TriangleMesh& mesh, const std::filesystem::path& path) {
  const std::size_t n = mesh.vertices.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw IoError(path, "cannot write a mesh with more than 2^31 - 1 vertices");
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const std::uint32_t v : mesh.triangles[t]) {
      if (v >= n)
        throw IoError(path, "cannot write the mesh: triangle " + std::to_string(t) + " refers to vertex " +
                                std::to_string(v) + " of " + std::to_string(n));
    }
  }
  for (std::size_t q = 0; q < mesh.quads.size(); ++q) {
    for (const std::uint32_t v : mesh.quads[q]) {
      if (v >= n)
        throw IoError(path, "cannot write the mesh: quad " + std::to_string(q) + " refers to vertex " +
                                std::to_string(v) + " of " + std::to_string(n));
    }
  }
  if (!mesh.normals.empty() && mesh.normals.size() != n)
    throw IoError(path, "cannot write the mesh: it has " + std::to_string(mesh.normals.size()) + " normals for " +
                            std::to_string(n) + " vertices");
  for (const Attribute& a : mesh.attributes) {
    const std::size_t values = a.type == ScalarType::Float32 ? a.floats.size() : a.ints.size();
    if (a.name.empty()) throw IoError(path, "cannot write the mesh: an attribute has no name");
    if (a.components < 1 || a.components > 4 || values != n * static_cast<std::size_t>(a.components))
      throw IoError(path, "cannot write the mesh: attribute \"" + a.name + "\" has " + std::to_string(values) +
                              " values, expected " + std::to_string(a.components) + " per vertex for " +
                              std::to_string(n) + " vertices");
    if (a.name == "Normals" && !mesh.normals.empty())
      throw IoError(path, "cannot write the mesh: attribute name \"Normals\" clashes with the vertex normals");
  }
}

void write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) {
  if (is_volume_path(path))
    throw IoError(path, "a " + lower_extension(path) + " file holds the level set, not a mesh: reconstruct with "
                        "output.format \"" + lower_extension(path).substr(1) + "\" (surfrec frame --output, surfrec batch)");
  const MeshFormat& format = mesh_formats().for_path(path, true);
  write_atomically(path, [&](const std::filesystem::path& temp) { format.write(mesh, temp, options); });
}

TriangleMesh read_mesh(const std::filesystem::path& path) { return mesh_formats().for_path(path, false).read(path); }

TriangleMesh MeshFormat::parse(std::span<const std::uint8_t>, const std::filesystem::path& name) const {
  throw IoError(name, "the " + this->name() + " format reads only from files, not from memory");
}

TriangleMesh read_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::filesystem::path& name) {
  return mesh_formats().for_path(name, false).parse(bytes, name);
}

}  // namespace surfrec::io
