// VTK XML PolyData writer (.vtp) of our own: triangles and quads (as 3- and 4-vertex Polys),
// point normals and point attributes.
// Binary meshes go into one appended raw section, each array zlib-compressed in independent blocks
// (compressed in parallel); `binary = false` writes every array inline as ASCII. Files follow the
// VTK XML format (version 1.0, UInt64 headers) that ParaView and VTK's readers open.
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "formats.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::io::detail {
namespace {

constexpr std::size_t kBlockBytes = 1u << 18;  // uncompressed bytes per zlib block
constexpr int kZlibLevel = 1;                  // fast: output size within ~10 % of the default level

/// One array of the file: its XML attributes and its raw little-endian bytes.
struct Array {
  std::string name;
  std::string type;  // "Float32", "Int32", "Int64"
  int components = 1;
  std::vector<unsigned char> bytes;
  std::vector<unsigned char> encoded;  // header + compressed blocks (binary files)
};

bool little_endian_host() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

template <class T>
void append_le(std::vector<unsigned char>& out, T value) {
  unsigned char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (!little_endian_host()) std::reverse(raw, raw + sizeof(T));
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, raw, sizeof(T));
}

template <class T>
std::vector<unsigned char> to_bytes(const T* values, std::size_t count) {
  std::vector<unsigned char> out(count * sizeof(T));
  if (count > 0) std::memcpy(out.data(), values, out.size());
  if (!little_endian_host())
    for (std::size_t k = 0; k < count; ++k) std::reverse(out.data() + k * sizeof(T), out.data() + (k + 1) * sizeof(T));
  return out;
}

/// The compressed form VTK's zlib compressor defines: header words [blocks, block size, size of the
/// last block, compressed size of each block], then the compressed blocks.
std::vector<unsigned char> compress_blocks(const std::vector<unsigned char>& raw, const std::filesystem::path& path) {
  const std::size_t blocks = (raw.size() + kBlockBytes - 1) / kBlockBytes;
  std::vector<std::vector<unsigned char>> compressed(blocks);
  bool failed = false;
#pragma omp parallel for schedule(dynamic) if (blocks > 1)
  for (std::int64_t b = 0; b < static_cast<std::int64_t>(blocks); ++b) {
    const std::size_t first = static_cast<std::size_t>(b) * kBlockBytes;
    const std::size_t size = std::min(kBlockBytes, raw.size() - first);
    auto& out = compressed[static_cast<std::size_t>(b)];
    uLongf capacity = compressBound(static_cast<uLong>(size));
    out.resize(capacity);
    if (compress2(out.data(), &capacity, raw.data() + first, static_cast<uLong>(size), kZlibLevel) != Z_OK) {
#pragma omp atomic write
      failed = true;
    }
    out.resize(capacity);
  }
  if (failed) throw IoError(path, "zlib could not compress the mesh data (out of memory?)");
  std::vector<unsigned char> out;
  const std::size_t last = raw.empty() ? 0 : raw.size() - (blocks - 1) * kBlockBytes;
  append_le<std::uint64_t>(out, blocks);
  append_le<std::uint64_t>(out, kBlockBytes);
  append_le<std::uint64_t>(out, last == kBlockBytes ? 0 : last);  // 0: the last block is full
  for (const auto& c : compressed) append_le<std::uint64_t>(out, c.size());
  for (const auto& c : compressed) out.insert(out.end(), c.begin(), c.end());
  return out;
}

std::string xml_escaped(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

/// The values of an array as ASCII text, shortest round-trip form, six values per line.
template <class T>
void append_ascii(std::string& out, const std::vector<unsigned char>& bytes) {
  const std::size_t count = bytes.size() / sizeof(T);
  char number[64];
  for (std::size_t k = 0; k < count; ++k) {
    T value;
    std::memcpy(&value, bytes.data() + k * sizeof(T), sizeof(T));
    if (!little_endian_host()) {
      unsigned char raw[sizeof(T)];
      std::memcpy(raw, &value, sizeof(T));
      std::reverse(raw, raw + sizeof(T));
      std::memcpy(&value, raw, sizeof(T));
    }
    const auto end = std::to_chars(number, number + sizeof number, value).ptr;
    out.append(number, end);
    out += (k + 1) % 6 == 0 || k + 1 == count ? '\n' : ' ';
  }
}

class VtpMeshWriter final : public MeshFormat {
 public:
  std::string name() const override { return "vtp"; }
  std::vector<std::string> extensions() const override { return {".vtp"}; }
  bool can_read() const override { return false; }
  bool can_write() const override { return true; }
  TriangleMesh read(const std::filesystem::path& path) const override {
    throw IoError(path, "the vtp writer does not read; .vtp meshes are read by the VTK XML reader");
  }

  void write(const TriangleMesh& mesh, const std::filesystem::path& path,
             const MeshWriteOptions& options) const override {
    check_mesh_for_writing(mesh, path);
    const std::size_t nv = mesh.vertices.size(), nt = mesh.triangles.size() + mesh.quads.size();
    static_assert(sizeof(Vec3f) == 12, "Vec3f must be three packed floats");
    Array points{"Points", "Float32", 3, to_bytes(reinterpret_cast<const float*>(mesh.vertices.data()), 3 * nv), {}};
    std::vector<Array> point_data;
    if (!mesh.normals.empty())
      point_data.push_back(
          {"Normals", "Float32", 3, to_bytes(reinterpret_cast<const float*>(mesh.normals.data()), 3 * nv), {}});
    for (const Attribute& a : mesh.attributes) {
      if (a.type == ScalarType::Float32)
        point_data.push_back({a.name, "Float32", a.components, to_bytes(a.floats.data(), a.floats.size()), {}});
      else
        point_data.push_back({a.name, "Int32", a.components, to_bytes(a.ints.data(), a.ints.size()), {}});
    }
    Array connectivity{"connectivity", "", 1, {}, {}}, offsets{"offsets", "", 1, {}, {}};
    const std::size_t ids = 3 * mesh.triangles.size() + 4 * mesh.quads.size();
    if (ids <= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      fill_cells<std::int32_t>(mesh, connectivity, offsets, "Int32");
    } else {
      fill_cells<std::int64_t>(mesh, connectivity, offsets, "Int64");
    }

    std::vector<Array*> arrays{&points};
    for (auto& a : point_data) arrays.push_back(&a);
    arrays.push_back(&connectivity);
    arrays.push_back(&offsets);
    const bool binary = options.binary;
    std::vector<std::uint64_t> offset_of(arrays.size(), 0);
    if (binary) {
      std::uint64_t at = 0;
      for (std::size_t k = 0; k < arrays.size(); ++k) {
        arrays[k]->encoded = compress_blocks(arrays[k]->bytes, path);
        std::vector<unsigned char>().swap(arrays[k]->bytes);
        offset_of[k] = at;
        at += arrays[k]->encoded.size();
      }
    }

    std::string xml =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\"";
    if (binary) xml += " compressor=\"vtkZLibDataCompressor\"";
    xml += ">\n  <PolyData>\n    <Piece NumberOfPoints=\"" + std::to_string(nv) +
           "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" + std::to_string(nt) +
           "\">\n";
    // arrays[k]: 0 the points, 1 .. point_data.size() the point data, then connectivity and offsets.
    auto data_array = [&](std::size_t k) {
      const Array& a = *arrays[k];
      xml += "        <DataArray type=\"" + a.type + "\" Name=\"" + xml_escaped(a.name) + "\"";
      if (a.components != 1) xml += " NumberOfComponents=\"" + std::to_string(a.components) + "\"";
      if (binary) {
        xml += " format=\"appended\" offset=\"" + std::to_string(offset_of[k]) + "\"/>\n";
        return;
      }
      xml += " format=\"ascii\">\n";
      if (a.type == "Float32")
        append_ascii<float>(xml, a.bytes);
      else if (a.type == "Int32")
        append_ascii<std::int32_t>(xml, a.bytes);
      else
        append_ascii<std::int64_t>(xml, a.bytes);
      xml += "        </DataArray>\n";
    };
    xml += mesh.normals.empty() ? "      <PointData>\n" : "      <PointData Normals=\"Normals\">\n";
    for (std::size_t k = 1; k <= point_data.size(); ++k) data_array(k);
    xml += "      </PointData>\n      <Points>\n";
    data_array(0);
    xml += "      </Points>\n      <Polys>\n";
    data_array(arrays.size() - 2);
    data_array(arrays.size() - 1);
    xml += "      </Polys>\n    </Piece>\n  </PolyData>\n";

    std::ofstream out(path, std::ios::binary);
    if (!out) throw IoError(path, "cannot be opened for writing");
    out.write(xml.data(), static_cast<std::streamsize>(xml.size()));
    if (binary) {
      static const char open[] = "  <AppendedData encoding=\"raw\">\n   _";
      out.write(open, sizeof open - 1);
      for (const Array* a : arrays)
        out.write(reinterpret_cast<const char*>(a->encoded.data()), static_cast<std::streamsize>(a->encoded.size()));
      static const char close[] = "\n  </AppendedData>\n";
      out.write(close, sizeof close - 1);
    }
    out << "</VTKFile>\n";
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  }

 private:
  template <class Index>
  static void fill_cells(const TriangleMesh& mesh, Array& connectivity, Array& offsets, const char* type) {
    std::vector<Index> ids, ends;
    ids.reserve(3 * mesh.triangles.size() + 4 * mesh.quads.size());
    ends.reserve(mesh.triangles.size() + mesh.quads.size());
    auto add = [&](const auto& cells) {
      for (const auto& cell : cells) {
        for (std::uint32_t v : cell) ids.push_back(static_cast<Index>(v));
        ends.push_back(static_cast<Index>(ids.size()));
      }
    };
    add(mesh.triangles);
    add(mesh.quads);
    connectivity.type = offsets.type = type;
    connectivity.bytes = to_bytes(ids.data(), ids.size());
    offsets.bytes = to_bytes(ends.data(), ends.size());
  }
};

}  // namespace

std::unique_ptr<MeshFormat> make_vtp_mesh_writer() {
  return std::make_unique<VtpMeshWriter>();
}

}  // namespace surfrec::io::detail
