// Legacy VTK writer ("# vtk DataFile Version 3.0", POLYDATA, binary big-endian or ASCII) with point
// normals and point attributes. POLYGONS holds the triangles, then the quads (4-vertex polygons). Self-contained, so meshes can be written without the VTK library.
#include <cstring>
#include <fstream>

#include "formats.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {
namespace {

void put_be32(std::vector<char>& buffer, std::uint32_t u) {
  buffer.push_back(static_cast<char>(u >> 24));
  buffer.push_back(static_cast<char>(u >> 16));
  buffer.push_back(static_cast<char>(u >> 8));
  buffer.push_back(static_cast<char>(u));
}
void put_be32(std::vector<char>& buffer, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  put_be32(buffer, u);
}

class VtkLegacyMeshWriter final : public MeshFormat {
 public:
  std::string name() const override { return "vtk_legacy"; }
  std::vector<std::string> extensions() const override { return {".vtk"}; }
  bool can_read() const override { return false; }
  bool can_write() const override { return true; }
  TriangleMesh read(const std::filesystem::path& path) const override {
    throw IoError(path, "the legacy VTK writer cannot read; build with the VTK adapter");
  }

  void write(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) const override {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw IoError(path, "cannot be opened for writing");
    const bool binary = options.binary;
    const std::size_t nv = mesh.vertices.size(), nt = mesh.triangles.size(), nq = mesh.quads.size();
    out << "# vtk DataFile Version 3.0\nsurfrec surface mesh\n" << (binary ? "BINARY" : "ASCII")
        << "\nDATASET POLYDATA\nPOINTS " << nv << " float\n";
    // Binary sections go out through a buffer of about 256 KB (not a copy of the whole section).
    constexpr std::size_t kChunk = kWriteChunkBytes;
    std::vector<char> buffer;
    buffer.reserve(kChunk + 16);
    auto flush_if_full = [&] {
      if (buffer.size() < kChunk) return;
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    };
    auto flush_block = [&] {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
      out << '\n';
    };
    auto floats = [&](const float* values, std::size_t count, std::size_t per_line) {
      if (binary) {
        for (std::size_t k = 0; k < count; ++k) {
          put_be32(buffer, values[k]);
          flush_if_full();
        }
        flush_block();
      } else {
        out.precision(9);
        for (std::size_t k = 0; k < count; ++k) out << values[k] << ((k + 1) % per_line == 0 ? '\n' : ' ');
      }
    };
    static_assert(sizeof(Vec3f) == 12, "Vec3f must be three packed floats");
    floats(reinterpret_cast<const float*>(mesh.vertices.data()), nv * 3, 3);
    out << "POLYGONS " << nt + nq << ' ' << nt * 4 + nq * 5 << '\n';
    auto cells = [&](const auto& list) {
      for (const auto& cell : list) {
        if (binary) {
          put_be32(buffer, static_cast<std::uint32_t>(cell.size()));
          for (std::uint32_t v : cell) put_be32(buffer, v);
          flush_if_full();
        } else {
          out << cell.size();
          for (std::uint32_t v : cell) out << ' ' << v;
          out << '\n';
        }
      }
    };
    cells(mesh.triangles);
    cells(mesh.quads);
    if (binary) flush_block();
    const bool normals = nv > 0 && mesh.normals.size() == nv;
    if (normals || !mesh.attributes.empty()) out << "POINT_DATA " << nv << '\n';
    if (normals) {
      out << "NORMALS Normals float\n";
      floats(reinterpret_cast<const float*>(mesh.normals.data()), nv * 3, 3);
    }
    if (!mesh.attributes.empty()) {
      out << "FIELD FieldData " << mesh.attributes.size() << '\n';
      for (const auto& a : mesh.attributes) {
        out << a.name << ' ' << a.components << ' ' << nv << (a.type == ScalarType::Int32 ? " int\n" : " float\n");
        const std::size_t count = nv * static_cast<std::size_t>(a.components);
        if (a.type == ScalarType::Float32) {
          floats(a.floats.data(), count, static_cast<std::size_t>(a.components));
        } else if (binary) {
          for (std::size_t k = 0; k < count; ++k) {
            put_be32(buffer, static_cast<std::uint32_t>(a.ints[k]));
            flush_if_full();
          }
          flush_block();
        } else {
          for (std::size_t k = 0; k < count; ++k) out << a.ints[k] << ((k + 1) % a.components == 0 ? '\n' : ' ');
        }
      }
    }
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  }
};

}  // namespace

std::unique_ptr<MeshFormat> make_vtk_legacy_mesh_writer() { return std::make_unique<VtkLegacyMeshWriter>(); }

}  // namespace surfrec::io::detail
