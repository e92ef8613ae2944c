#include "surfrec/io/mesh_io.hpp"

#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"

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

void write_mesh(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) {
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
