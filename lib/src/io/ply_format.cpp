// Stanford PLY: point clouds (vertex element only) and triangle meshes (vertex + face),
// ASCII, binary little-endian and binary big-endian. Faces of 4 indices are read and written as
// quads, other polygons are fan-triangulated on reading. Multi-component attributes are stored as
// properties "<name>_x", "<name>_y", "<name>_z", "<name>_w" and regrouped on reading.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>

#include "formats.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {
namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
enum class PlyEncoding { Ascii, BinaryLittle, BinaryBig };

std::size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8: case PlyType::UInt8: return 1;
    case PlyType::Int16: case PlyType::UInt16: return 2;
    case PlyType::Int32: case PlyType::UInt32: case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 0;
}
bool is_integer(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

bool parse_type(const std::string& s, PlyType& t) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::Int8},     {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},   {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},   {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (const auto& [name, type] : names)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
  std::vector<std::vector<double>> columns;  // scalar properties, one column each
  std::vector<std::uint32_t> list_offsets;   // first list property only (faces), CSR
  std::vector<std::int64_t> list_values;
  int list_property = -1;

  int column(const std::string& n) const {
    for (std::size_t k = 0; k < properties.size(); ++k)
      if (properties[k].name == n && !properties[k].is_list) return static_cast<int>(k);
    return -1;
  }
};

struct PlyData {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  PlyElement* find(const std::string& n) {
    for (auto& e : elements)
      if (e.name == n) return &e;
    return nullptr;
  }
};

double decode(const std::uint8_t* p, PlyType t, bool big) {
  std::uint8_t b[8];
  const std::size_t n = type_size(t);
  for (std::size_t k = 0; k < n; ++k) b[k] = big ? p[n - 1 - k] : p[k];
  switch (t) {
    case PlyType::Int8: return static_cast<std::int8_t>(b[0]);
    case PlyType::UInt8: return b[0];
    case PlyType::Int16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyType::UInt16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyType::Int32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyType::UInt32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyType::Float32: { float v; std::memcpy(&v, b, 4); return v; }
    case PlyType::Float64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0;
}

// Cursor over ASCII body tokens with line numbers for messages.
class AsciiTokens {
 public:
  AsciiTokens(std::span<const std::uint8_t> bytes, std::size_t start, std::size_t line, std::filesystem::path path)
      : bytes_(bytes), pos_(start), line_(line), path_(std::move(path)) {}
  double number(const char* what) {
    while (pos_ < bytes_.size() && std::isspace(bytes_[pos_])) {
      if (bytes_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= bytes_.size()) throw IoError::at_line(path_, std::string("file ends early, expected ") + what, line_);
    const char* begin = reinterpret_cast<const char*>(bytes_.data()) + pos_;
    const char* end = reinterpret_cast<const char*>(bytes_.data()) + bytes_.size();
    double v = 0;
    auto [ptr, ec] = std::from_chars(begin, end, v);
    if (ec != std::errc() || (ptr < end && !std::isspace(static_cast<unsigned char>(*ptr)))) {
      std::size_t len = 0;
      while (begin + len < end && !std::isspace(static_cast<unsigned char>(begin[len])) && len < 20) ++len;
      throw IoError::at_line(path_, std::string("expected a number for ") + what + ", found \"" +
                                        std::string(begin, len) + "\"", line_);
    }
    pos_ += static_cast<std::size_t>(ptr - begin);
    return v;
  }
  std::size_t line() const { return line_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_;
  std::size_t line_;
  std::filesystem::path path_;
};

PlyData parse_ply(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) {
  PlyData data;
  // Header: text lines up to "end_header".
  std::size_t pos = 0, line_no = 0;
  auto next_line = [&]() -> std::string {
    const std::size_t start = pos;
    while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
    if (pos >= bytes.size()) throw IoError(path, "PLY header is not terminated by \"end_header\"", start);
    std::string line(reinterpret_cast<const char*>(bytes.data()) + start, pos - start);
    ++pos;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  if (bytes.size() < 3 || std::memcmp(bytes.data(), "ply", 3) != 0)
    throw IoError(path, "not a PLY file: magic \"ply\" not found", 0);
  next_line();
  bool have_format = false;
  while (true) {
    const std::string line = next_line();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      std::string enc, version;
      words >> enc >> version;
      if (enc == "ascii") data.encoding = PlyEncoding::Ascii;
      else if (enc == "binary_little_endian") data.encoding = PlyEncoding::BinaryLittle;
      else if (enc == "binary_big_endian") data.encoding = PlyEncoding::BinaryBig;
      else throw IoError::at_line(path, "unknown PLY format \"" + enc + "\"", line_no);
      have_format = true;
    } else if (keyword == "element") {
      PlyElement e;
      long long count = -1;
      words >> e.name >> count;
      if (e.name.empty() || count < 0 || words.fail())
        throw IoError::at_line(path, "malformed element line \"" + line + "\"", line_no);
      e.count = static_cast<std::size_t>(count);
      data.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (data.elements.empty()) throw IoError::at_line(path, "property before any element", line_no);
      PlyProperty prop;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> prop.name;
        prop.is_list = true;
        if (!parse_type(count_type, prop.count_type) || !parse_type(item_type, prop.type) ||
            !is_integer(prop.count_type))
          throw IoError::at_line(path, "unknown list property types in \"" + line + "\"", line_no);
      } else {
        words >> prop.name;
        if (!parse_type(type, prop.type))
          throw IoError::at_line(path, "unknown property type \"" + type + "\"", line_no);
      }
      if (prop.name.empty()) throw IoError::at_line(path, "property without a name", line_no);
      data.elements.back().properties.push_back(prop);
    } else {
      throw IoError::at_line(path, "unknown PLY header keyword \"" + keyword + "\"", line_no);
    }
  }
  if (!have_format) throw IoError(path, "PLY header has no format line");

  const bool big = data.encoding == PlyEncoding::BinaryBig;
  AsciiTokens tokens(bytes, pos, line_no + 1, path);
  for (auto& e : data.elements) {
    std::size_t record_min = 0;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const auto& p = e.properties[k];
      record_min += p.is_list ? type_size(p.count_type) : type_size(p.type);
      if (p.is_list && e.list_property < 0) e.list_property = static_cast<int>(k);
    }
    // ASCII needs at least two bytes ("0 ") per value, binary at least record_min bytes per element.
    const std::size_t per_element = data.encoding == PlyEncoding::Ascii ? 2 * std::max<std::size_t>(1, e.properties.size())
                                                                         : std::max<std::size_t>(1, record_min);
    if (e.count > (bytes.size() - std::min(pos, bytes.size())) / per_element)
      throw IoError(path, "element \"" + e.name + "\" claims " + std::to_string(e.count) +
                              " entries, more than the remaining " + std::to_string(bytes.size() - pos) +
                              " bytes can hold", pos);
    e.columns.assign(e.properties.size(), {});
    for (std::size_t k = 0; k < e.properties.size(); ++k)
      if (!e.properties[k].is_list) e.columns[k].resize(e.count);
    if (e.list_property >= 0) {
      e.list_offsets.assign(1, 0);
      e.list_offsets.reserve(e.count + 1);
      // Triangles, most likely: three values a list, but never more than the bytes left can hold
      // (as 4-byte indices: a reservation, not a limit).
      const auto& p = e.properties[static_cast<std::size_t>(e.list_property)];
      const std::size_t left = bytes.size() - std::min(pos, bytes.size());
      const std::size_t per_value = data.encoding == PlyEncoding::Ascii ? 2 : type_size(p.type);
      e.list_values.reserve(std::min(3 * e.count, left / std::max<std::size_t>(per_value, 4)));
    }

    for (std::size_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const auto& p = e.properties[k];
        if (data.encoding == PlyEncoding::Ascii) {
          if (!p.is_list) {
            e.columns[k][i] = tokens.number(p.name.c_str());
            continue;
          }
          const double n = tokens.number("list length");
          if (n < 0 || n > 1000 || n != std::floor(n))
            throw IoError::at_line(path, "invalid list length " + std::to_string(n), tokens.line());
          for (int j = 0; j < static_cast<int>(n); ++j) {
            const double v = tokens.number(p.name.c_str());
            if (static_cast<int>(k) != e.list_property) continue;
            if (!(std::abs(v) < 1e18))
              throw IoError::at_line(path, "list value " + std::to_string(v) + " of \"" + p.name + "\" is not an index",
                                     tokens.line());
            e.list_values.push_back(static_cast<std::int64_t>(v));
          }
        } else {
          if (!p.is_list) {
            if (pos + type_size(p.type) > bytes.size())
              throw IoError(path, "file ends early in element \"" + e.name + "\" " + std::to_string(i), pos);
            e.columns[k][i] = decode(bytes.data() + pos, p.type, big);
            pos += type_size(p.type);
            continue;
          }
          if (pos + type_size(p.count_type) > bytes.size())
            throw IoError(path, "file ends early in element \"" + e.name + "\" " + std::to_string(i), pos);
          const double n = decode(bytes.data() + pos, p.count_type, big);
          pos += type_size(p.count_type);
          if (n < 0 || n > 1000) throw IoError(path, "invalid list length " + std::to_string(n), pos);
          const std::size_t len = static_cast<std::size_t>(n);
          if (pos + len * type_size(p.type) > bytes.size())
            throw IoError(path, "file ends early in a list of element \"" + e.name + "\" " + std::to_string(i), pos);
          for (std::size_t j = 0; j < len; ++j, pos += type_size(p.type)) {
            if (static_cast<int>(k) != e.list_property) continue;
            const double v = decode(bytes.data() + pos, p.type, big);
            if (!(std::abs(v) < 1e18))
              throw IoError(path, "list value " + std::to_string(v) + " of \"" + p.name + "\" is not an index", pos);
            e.list_values.push_back(static_cast<std::int64_t>(v));
          }
        }
      }
      if (e.list_property >= 0) e.list_offsets.push_back(static_cast<std::uint32_t>(e.list_values.size()));
    }
  }
  return data;
}

// Turns the vertex element's scalar columns into positions, normals and grouped attributes.
void vertex_columns(PlyElement& v, const std::filesystem::path& path, std::vector<Vec3f>& positions,
                    std::vector<Vec3f>* normals, std::vector<Attribute>& attributes) {
  const int cx = v.column("x"), cy = v.column("y"), cz = v.column("z");
  if (cx < 0 || cy < 0 || cz < 0) throw IoError(path, "vertex element lacks x, y or z");
  positions.resize(v.count);
  for (std::size_t i = 0; i < v.count; ++i)
    positions[i] = {static_cast<float>(v.columns[cx][i]), static_cast<float>(v.columns[cy][i]),
                    static_cast<float>(v.columns[cz][i])};
  std::vector<bool> used(v.properties.size(), false);
  used[cx] = used[cy] = used[cz] = true;
  const int nx = v.column("nx"), ny = v.column("ny"), nz = v.column("nz");
  if (normals && nx >= 0 && ny >= 0 && nz >= 0) {
    normals->resize(v.count);
    for (std::size_t i = 0; i < v.count; ++i)
      (*normals)[i] = {static_cast<float>(v.columns[nx][i]), static_cast<float>(v.columns[ny][i]),
                       static_cast<float>(v.columns[nz][i])};
    used[nx] = used[ny] = used[nz] = true;
  }
  static const char* suffixes[] = {"_x", "_y", "_z", "_w"};
  for (std::size_t k = 0; k < v.properties.size(); ++k) {
    if (used[k] || v.properties[k].is_list) continue;
    const std::string& name = v.properties[k].name;
    std::vector<int> cols{static_cast<int>(k)};
    std::string base = name;
    if (name.size() > 2 && name.compare(name.size() - 2, 2, "_x") == 0) {
      base = name.substr(0, name.size() - 2);
      for (int c = 1; c < 4; ++c) {
        const int col = v.column(base + suffixes[c]);
        if (col < 0 || used[col]) break;
        cols.push_back(col);
      }
      if (cols.size() == 1) base = name;
    }
    Attribute a;
    a.name = base;
    a.components = static_cast<int>(cols.size());
    a.type = is_integer(v.properties[k].type) ? ScalarType::Int32 : ScalarType::Float32;
    for (int col : cols) used[col] = true;
    if (a.type == ScalarType::Int32) a.ints.resize(v.count * cols.size());
    else a.floats.resize(v.count * cols.size());
    for (std::size_t i = 0; i < v.count; ++i)
      for (std::size_t c = 0; c < cols.size(); ++c) {
        const double value = v.columns[cols[c]][i];
        if (a.type == ScalarType::Int32 && !(value >= INT32_MIN && value <= INT32_MAX))
          throw IoError(path, "vertex " + std::to_string(i) + ": integer property \"" + v.properties[cols[c]].name +
                                  "\" has the value " + std::to_string(value) + ", outside the 32-bit range");
        if (a.type == ScalarType::Int32) a.ints[i * cols.size() + c] = static_cast<std::int32_t>(value);
        else a.floats[i * cols.size() + c] = static_cast<float>(value);
      }
    attributes.push_back(std::move(a));
  }
}

class PlyParticleFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "ply"; }
  std::vector<std::string> extensions() const override { return {".ply"}; }
  bool sniff(std::string_view head) const override { return head.substr(0, 4) == "ply\n" || head.substr(0, 5) == "ply\r\n"; }
  ParticleSet read(const std::filesystem::path& path) const override { return parse(read_file_bytes(path), path); }
  bool can_parse_memory() const override { return true; }
  ParticleSet parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) const override {
    PlyData data = parse_ply(bytes, path);
    PlyElement* v = data.find("vertex");
    if (!v) throw IoError(path, "PLY file has no vertex element");
    ParticleSet set;
    vertex_columns(*v, path, set.positions, nullptr, set.attributes);
    return set;
  }
};

// Writes one value in the file's encoding.
template <class T>
char* put_binary(char* at, T value) {
  std::memcpy(at, &value, sizeof(T));  // little-endian hosts only (x86, ARM)
  return at + sizeof(T);
}

class PlyMeshFormat final : public MeshFormat {
 public:
  std::string name() const override { return "ply"; }
  std::vector<std::string> extensions() const override { return {".ply"}; }
  bool can_read() const override { return true; }
  bool can_write() const override { return true; }

  TriangleMesh read(const std::filesystem::path& path) const override { return parse(read_file_bytes(path), path); }
  bool can_parse_memory() const override { return true; }
  TriangleMesh parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) const override {
    PlyData data = parse_ply(bytes, path);
    PlyElement* v = data.find("vertex");
    if (!v) throw IoError(path, "PLY file has no vertex element");
    TriangleMesh mesh;
    vertex_columns(*v, path, mesh.vertices, &mesh.normals, mesh.attributes);
    PlyElement* f = data.find("face");
    if (!f) return mesh;
    if (f->list_property < 0) throw IoError(path, "face element has no vertex index list");
    mesh.triangles.reserve(f->count);
    for (std::size_t i = 0; i < f->count; ++i) {
      const std::uint32_t begin = f->list_offsets[i], end = f->list_offsets[i + 1];
      for (std::uint32_t j = begin; j < end; ++j)
        if (f->list_values[j] < 0 || static_cast<std::size_t>(f->list_values[j]) >= mesh.vertices.size())
          throw IoError(path, "face " + std::to_string(i) + " refers to vertex " + std::to_string(f->list_values[j]) +
                                  " of " + std::to_string(mesh.vertices.size()));
      if (end - begin == 4) {  // quads stay quads
        mesh.quads.push_back({static_cast<std::uint32_t>(f->list_values[begin]),
                              static_cast<std::uint32_t>(f->list_values[begin + 1]),
                              static_cast<std::uint32_t>(f->list_values[begin + 2]),
                              static_cast<std::uint32_t>(f->list_values[begin + 3])});
        continue;
      }
      for (std::uint32_t j = begin + 1; j + 1 < end; ++j)  // fan-triangulate other polygons
        mesh.triangles.push_back({static_cast<std::uint32_t>(f->list_values[begin]),
                                  static_cast<std::uint32_t>(f->list_values[j]),
                                  static_cast<std::uint32_t>(f->list_values[j + 1])});
    }
    return mesh;
  }

  void write(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) const override {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw IoError(path, "cannot be opened for writing");
    static const char* suffixes[] = {"_x", "_y", "_z", "_w"};
    const bool normals = mesh.normals.size() == mesh.vertices.size() && !mesh.vertices.empty();
    out << "ply\nformat " << (options.binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment surfrec\n";
    out << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
    for (const auto& a : mesh.attributes) {
      for (int c = 0; c < a.components; ++c)
        out << "property " << (a.type == ScalarType::Int32 ? "int " : "float ") << a.name
            << (a.components > 1 ? suffixes[c] : "") << "\n";
    }
    out << "element face " << mesh.triangles.size() + mesh.quads.size()
        << "\nproperty list uchar uint vertex_indices\nend_header\n";
    if (options.binary) {
      // The body goes out in chunks of 256 KB built in memory: one stream call per value costs more
      // than the rest of the writing, and a buffer of the whole file would double the mesh's memory.
      // The chunk is left uninitialised, so a small mesh touches only the pages it fills.
      std::size_t vertex_bytes = normals ? 24 : 12;
      for (const auto& a : mesh.attributes) vertex_bytes += 4 * static_cast<std::size_t>(a.components);
      constexpr std::size_t kChunk = kWriteChunkBytes;
      const std::unique_ptr<char[]> chunk(new char[kChunk + std::max<std::size_t>(vertex_bytes, 17)]);
      char* at = chunk.get();
      auto flush_if_full = [&] {
        if (static_cast<std::size_t>(at - chunk.get()) < kChunk) return;
        out.write(chunk.get(), at - chunk.get());
        at = chunk.get();
      };
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        at = put_binary(at, mesh.vertices[i].x); at = put_binary(at, mesh.vertices[i].y); at = put_binary(at, mesh.vertices[i].z);
        if (normals) { at = put_binary(at, mesh.normals[i].x); at = put_binary(at, mesh.normals[i].y); at = put_binary(at, mesh.normals[i].z); }
        for (const auto& a : mesh.attributes)
          for (int c = 0; c < a.components; ++c) {
            const std::size_t k = i * a.components + c;
            if (a.type == ScalarType::Int32) at = put_binary(at, a.ints[k]);
            else at = put_binary(at, a.floats[k]);
          }
        flush_if_full();
      }
      for (const auto& t : mesh.triangles) {
        at = put_binary(at, std::uint8_t{3});
        at = put_binary(at, t[0]); at = put_binary(at, t[1]); at = put_binary(at, t[2]);
        flush_if_full();
      }
      for (const auto& q : mesh.quads) {
        at = put_binary(at, std::uint8_t{4});
        for (std::uint32_t v : q) at = put_binary(at, v);
        flush_if_full();
      }
      out.write(chunk.get(), at - chunk.get());
    } else {
      out.precision(9);
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        out << mesh.vertices[i].x << ' ' << mesh.vertices[i].y << ' ' << mesh.vertices[i].z;
        if (normals) out << ' ' << mesh.normals[i].x << ' ' << mesh.normals[i].y << ' ' << mesh.normals[i].z;
        for (const auto& a : mesh.attributes)
          for (int c = 0; c < a.components; ++c) out << ' ' << a.value(i, c);
        out << '\n';
      }
      for (const auto& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
      for (const auto& q : mesh.quads) out << "4 " << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << q[3] << '\n';
    }
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  }
};

}  // namespace

std::unique_ptr<ParticleFormat> make_ply_particle_format() { return std::make_unique<PlyParticleFormat>(); }
std::unique_ptr<MeshFormat> make_ply_mesh_format() { return std::make_unique<PlyMeshFormat>(); }

}  // namespace surfrec::io::detail
