// Tests of surfrec's own VTK XML reader (.vtu / .vtp particles, .vtp meshes): every layout against
// the values written and, when VTK is built, against VTK's readers (the oracle); broken files.
#include <doctest/doctest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "helpers/test_data.hpp"
#include "io/vtk_xml_format.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

#ifdef SURFREC_TEST_WITH_VTK
#include "surfrec/io/vtk_formats.hpp"
#include "surfrec/io/vtk_reference_reader.hpp"
#endif

namespace {

namespace fs = std::filesystem;
using surfrec::Attribute;
using surfrec::IoError;
using surfrec::ParticleSet;
using surfrec::ScalarType;
using surfrec::TriangleMesh;
using surfrec::Vec3f;

const surfrec::io::ParticleFormat& xml_particles() {
  static const auto format = surfrec::io::detail::make_vtk_xml_particle_format();
  return *format;
}

const surfrec::io::MeshFormat& vtp_meshes() {
  static const auto format = surfrec::io::detail::make_vtp_mesh_reader();
  return *format;
}

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

ParticleSet parse_particles(const std::string& bytes, const fs::path& name = "memory.vtu") {
  return xml_particles().parse(as_bytes(bytes), name);
}

TriangleMesh parse_mesh(const std::string& bytes, const fs::path& name = "memory.vtp") {
  return vtp_meshes().parse(as_bytes(bytes), name);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `f`, which must throw an IoError; returns its message.
std::string io_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("expected an IoError, got: " << e.what());
  }
  FAIL("expected an IoError, nothing was thrown");
  return {};
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Bitwise equality of positions and attributes (NaN equals NaN of the same bits), same order.
void check_same_particles(const ParticleSet& got, const ParticleSet& expected) {
  REQUIRE(got.size() == expected.size());
  std::size_t mismatches = 0, first = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!same_bits(got.positions[i][c], expected.positions[i][c]) && mismatches++ == 0) first = i;
  CHECK_MESSAGE(mismatches == 0, mismatches << " position values differ, the first at point " << first << ": "
                                            << got.positions[first].x << " " << got.positions[first].y << " "
                                            << got.positions[first].z << " instead of " << expected.positions[first].x
                                            << " " << expected.positions[first].y << " "
                                            << expected.positions[first].z);
  REQUIRE(got.attributes.size() == expected.attributes.size());
  for (std::size_t k = 0; k < got.attributes.size(); ++k) {
    const Attribute& a = got.attributes[k];
    const Attribute& b = expected.attributes[k];
    CAPTURE(b.name);
    CHECK(a.name == b.name);
    CHECK(a.type == b.type);
    CHECK(a.components == b.components);
    CHECK(a.ints == b.ints);
    REQUIRE(a.floats.size() == b.floats.size());
    bool floats_equal = true;
    for (std::size_t i = 0; i < a.floats.size(); ++i)
      floats_equal = floats_equal && same_bits(a.floats[i], b.floats[i]);
    CHECK(floats_equal);
  }
}

void check_same_mesh(const TriangleMesh& got, const TriangleMesh& expected) {
  CHECK(got.vertices == expected.vertices);
  CHECK(got.triangles == expected.triangles);
  CHECK(got.quads == expected.quads);
  CHECK(got.normals == expected.normals);
  ParticleSet a, b;
  a.positions = got.vertices;
  a.attributes = got.attributes;
  b.positions = expected.vertices;
  b.attributes = expected.attributes;
  check_same_particles(a, b);
}

#ifdef SURFREC_TEST_WITH_VTK
/// Registries with the VTK formats only (for the .vtp writer).
struct VtkOnly {
  surfrec::io::ParticleFormatRegistry particles;
  surfrec::io::MeshFormatRegistry meshes;
  VtkOnly() { surfrec::io::register_vtk_formats(particles, meshes); }
};
const VtkOnly& vtk_only() {
  static const VtkOnly registries;
  return registries;
}
void write_vtp_with_vtk(const TriangleMesh& mesh, const fs::path& path, bool binary) {
  surfrec::io::MeshWriteOptions options;
  options.binary = binary;
  vtk_only().meshes.for_path(path, true).write(mesh, path, options);
}
#endif

/// Checks the file at `path` against VTK's reading (when built with VTK) and our own file read
/// against our own memory parse.
void check_particles_against_oracle(const fs::path& path, const ParticleSet& ours) {
  check_same_particles(xml_particles().read(path), ours);
#ifdef SURFREC_TEST_WITH_VTK
  check_same_particles(ours, surfrec::io::detail::read_particles_with_vtk(path));
#endif
}

void check_mesh_against_oracle(const fs::path& path, const TriangleMesh& ours) {
  check_same_mesh(vtp_meshes().read(path), ours);
#ifdef SURFREC_TEST_WITH_VTK
  check_same_mesh(ours, surfrec::io::detail::read_mesh_with_vtk(path));
#endif
}

// ---------------------------------------------------------------------------------------------
// Writing test files byte by byte

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* const digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i];
    const std::uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0;
    const std::uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out.push_back(digits[(v >> 18) & 63]);
    out.push_back(digits[(v >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? digits[v & 63] : '=');
  }
  return out;
}

std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t size) {
  uLongf length = compressBound(static_cast<uLong>(size));
  std::vector<std::uint8_t> out(length);
  REQUIRE(compress2(out.data(), &length, data, static_cast<uLong>(size), 6) == Z_OK);
  out.resize(length);
  return out;
}

enum class Layout {
  ascii,
  binary,
  binary_zlib,
  appended_raw,
  appended_raw_zlib,
  appended_base64,
  appended_base64_zlib
};

const char* layout_name(Layout l) {
  switch (l) {
    case Layout::ascii:
      return "ascii";
    case Layout::binary:
      return "binary";
    case Layout::binary_zlib:
      return "binary+zlib";
    case Layout::appended_raw:
      return "appended raw";
    case Layout::appended_raw_zlib:
      return "appended raw+zlib";
    case Layout::appended_base64:
      return "appended base64";
    case Layout::appended_base64_zlib:
      return "appended base64+zlib";
  }
  return "?";
}

bool compressed(Layout l) {
  return l == Layout::binary_zlib || l == Layout::appended_raw_zlib || l == Layout::appended_base64_zlib;
}

struct WriteOptions {
  Layout layout = Layout::ascii;
  bool big_endian = false;
  bool header64 = false;
  std::size_t block_size = 32768;  ///< uncompressed bytes per zlib block
  bool separate_header = false;    ///< uncompressed base64: header encoded apart from the data
};

/// One DataArray: values are given as doubles and stored in `type`.
struct TestArray {
  std::string name;  ///< empty: no Name attribute
  std::string type = "Float32";
  int components = 1;
  std::vector<double> values;
};

struct TestPiece {
  TestArray points{"Points", "Float32", 3, {}};
  std::vector<TestArray> point_data;
  std::string normals;  ///< the PointData's Normals attribute
  /// e.g. {"Polys", {connectivity, offsets}}; for .vtu {"Cells", {connectivity, offsets, types}}
  std::vector<std::pair<std::string, std::vector<TestArray>>> cells;
  std::string counts;  ///< extra Piece attributes, e.g. NumberOfPolys="2"
};

std::size_t type_size(const std::string& t) {
  if (t == "Int8" || t == "UInt8") return 1;
  if (t == "Int16" || t == "UInt16") return 2;
  if (t == "Int32" || t == "UInt32" || t == "Float32") return 4;
  return 8;
}

std::vector<std::uint8_t> value_bytes(const TestArray& a, bool big_endian) {
  std::vector<std::uint8_t> out;
  const std::size_t w = type_size(a.type);
  for (const double v : a.values) {
    std::uint8_t b[8] = {};
    if (a.type == "Float32") {
      const float f = static_cast<float>(v);
      std::memcpy(b, &f, 4);
    } else if (a.type == "Float64") {
      std::memcpy(b, &v, 8);
    } else if (a.type[0] == 'U') {
      const auto u = static_cast<std::uint64_t>(v);
      std::memcpy(b, &u, 8);
    } else {
      const auto s = static_cast<std::int64_t>(v);
      std::memcpy(b, &s, 8);
    }
    // b holds the little-endian form (x86); keep the low w bytes.
    for (std::size_t i = 0; i < w; ++i) out.push_back(b[big_endian ? w - 1 - i : i]);
  }
  return out;
}

void put_word(std::vector<std::uint8_t>& out, std::uint64_t v, const WriteOptions& o) {
  const std::size_t w = o.header64 ? 8 : 4;
  for (std::size_t i = 0; i < w; ++i) {
    const std::size_t shift = 8 * (o.big_endian ? w - 1 - i : i);
    out.push_back(static_cast<std::uint8_t>(v >> shift));
  }
}

/// The header and the data of one array as the layout stores them (before base64).
std::pair<std::vector<std::uint8_t>, std::vector<std::uint8_t>> blocks_of(const TestArray& a, const WriteOptions& o) {
  const std::vector<std::uint8_t> data = value_bytes(a, o.big_endian);
  std::vector<std::uint8_t> header;
  if (!compressed(o.layout)) {
    put_word(header, data.size(), o);
    return {header, data};
  }
  std::vector<std::uint8_t> packed;
  std::vector<std::uint64_t> sizes;
  for (std::size_t start = 0; start < data.size(); start += o.block_size) {
    const std::size_t n = std::min(o.block_size, data.size() - start);
    const std::vector<std::uint8_t> block = zlib_compress(data.data() + start, n);
    sizes.push_back(block.size());
    packed.insert(packed.end(), block.begin(), block.end());
  }
  put_word(header, sizes.size(), o);
  put_word(header, o.block_size, o);
  put_word(header, data.size() % o.block_size, o);
  for (const std::uint64_t s : sizes) put_word(header, s, o);
  return {header, packed};
}

std::string ascii_values(const TestArray& a) {
  std::string out;
  for (const double v : a.values) {
    char buffer[64];
    const auto r = a.type == "Float32"   ? std::to_chars(buffer, buffer + 64, static_cast<float>(v))
                   : a.type == "Float64" ? std::to_chars(buffer, buffer + 64, v)
                                         : std::to_chars(buffer, buffer + 64, static_cast<long long>(v));
    out.append(buffer, r.ptr);
    out.push_back(' ');
  }
  return out;
}

/// Writes a whole .vtu ("UnstructuredGrid") or .vtp ("PolyData") file.
std::string vtk_xml(const std::string& type, const std::vector<TestPiece>& pieces, const WriteOptions& o) {
  std::string appended;
  const bool appended_layout = o.layout == Layout::appended_raw || o.layout == Layout::appended_raw_zlib ||
                               o.layout == Layout::appended_base64 || o.layout == Layout::appended_base64_zlib;
  const bool appended_base64 = o.layout == Layout::appended_base64 || o.layout == Layout::appended_base64_zlib;
  auto encoded = [&](const TestArray& a) {
    const auto [header, data] = blocks_of(a, o);
    if (compressed(o.layout) || o.separate_header) return base64(header) + base64(data);
    std::vector<std::uint8_t> all = header;
    all.insert(all.end(), data.begin(), data.end());
    return base64(all);
  };
  auto array_xml = [&](const TestArray& a) {
    std::string s = "<DataArray type=\"" + a.type + "\"";
    if (!a.name.empty()) s += " Name=\"" + a.name + "\"";
    if (a.components != 1) s += " NumberOfComponents=\"" + std::to_string(a.components) + "\"";
    switch (o.layout) {
      case Layout::ascii:
        return s + " format=\"ascii\">\n" + ascii_values(a) + "\n</DataArray>\n";
      case Layout::binary:
      case Layout::binary_zlib:
        return s + " format=\"binary\">\n" + encoded(a) + "\n</DataArray>\n";
      default:
        break;
    }
    s += " format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
    if (appended_base64) {
      appended += encoded(a);
    } else {
      const auto [header, data] = blocks_of(a, o);
      appended.append(header.begin(), header.end());
      appended.append(data.begin(), data.end());
    }
    return s;
  };
  std::string s = "<?xml version=\"1.0\"?>\n<!-- written by surfrec's tests -->\n<VTKFile type=\"" + type +
                  "\" version=\"1.0\" byte_order=\"" + (o.big_endian ? "BigEndian" : "LittleEndian") +
                  "\" header_type=\"" + (o.header64 ? "UInt64" : "UInt32") + "\"" +
                  (compressed(o.layout) ? " compressor=\"vtkZLibDataCompressor\"" : "") + ">\n  <" + type + ">\n";
  for (const TestPiece& p : pieces) {
    std::string counts = p.counts;
    if (type == "UnstructuredGrid" && counts.find("NumberOfCells") == std::string::npos)
      counts += " NumberOfCells=\"0\"";
    s += "    <Piece NumberOfPoints=\"" + std::to_string(p.points.values.size() / 3) + "\" " + counts + ">\n";
    s += "      <PointData" + (p.normals.empty() ? std::string() : " Normals=\"" + p.normals + "\"") + ">\n";
    for (const TestArray& a : p.point_data) s += array_xml(a);
    s += "      </PointData>\n      <CellData/>\n      <Points>\n" + array_xml(p.points) + "      </Points>\n";
    auto cells = p.cells;
    if (type == "UnstructuredGrid" && cells.empty())  // VTK wants <Cells> even without cells
      cells = {{"Cells", {{"connectivity", "Int32", 1, {}}, {"offsets", "Int32", 1, {}}, {"types", "UInt8", 1, {}}}}};
    for (const auto& [name, arrays] : cells) {
      s += "      <" + name + ">\n";
      for (const TestArray& a : arrays) s += array_xml(a);
      s += "      </" + name + ">\n";
    }
    s += "    </Piece>\n";
  }
  s += "  </" + type + ">\n";
  if (appended_layout)
    s += std::string("  <AppendedData encoding=\"") + (appended_base64 ? "base64" : "raw") + "\">\n   _" + appended +
         "\n  </AppendedData>\n";
  return s + "</VTKFile>\n";
}

/// A piece of `n` particles with arrays of every type; `seed` varies the values.
TestPiece particle_piece(std::size_t n, unsigned seed, const std::string& points_type = "Float32") {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  TestPiece p;
  p.points.type = points_type;
  TestArray velocity{"velocity", "Float32", 3, {}}, density{"density", "Float64", 1, {}}, id{"id", "Int64", 1, {}},
      phase{"phase", "UInt8", 1, {}}, flags{"flags", "Int16", 2, {}}, rgba{"rgba", "Float32", 4, {}},
      stress{"stress", "Float64", 9, {}}, big{"big", "UInt32", 1, {}}, small{"small", "Int8", 1, {}},
      wide{"wide", "UInt16", 1, {}}, count{"count", "Int32", 1, {}}, serial{"serial", "UInt64", 1, {}};
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) p.points.values.push_back(u(rng));
    for (int c = 0; c < 3; ++c) velocity.values.push_back(static_cast<float>(u(rng)));
    density.values.push_back(1000.0 + u(rng) * 1e-3);
    id.values.push_back(static_cast<double>(seed * 100000 + i));
    phase.values.push_back(static_cast<double>(i % 256));
    flags.values.push_back(-32768.0 + static_cast<double>(i % 7));
    flags.values.push_back(32767.0 - static_cast<double>(i % 5));
    for (int c = 0; c < 4; ++c) rgba.values.push_back(static_cast<float>(0.25 * c));
    for (int c = 0; c < 9; ++c) stress.values.push_back(c);
    big.values.push_back(2147483647.0 - static_cast<double>(i));
    small.values.push_back(-128.0 + static_cast<double>(i % 256));
    wide.values.push_back(65535.0 - static_cast<double>(i));
    count.values.push_back(-2147483648.0 + static_cast<double>(i));
    serial.values.push_back(static_cast<double>(i) * 3.0);
  }
  p.point_data = {velocity, density, id, phase, flags, rgba, stress, big, small, wide, count, serial};
  return p;
}

/// What the reader should return for `pieces` (concatenated), computed from the written values.
ParticleSet expected_particles(const std::vector<TestPiece>& pieces) {
  ParticleSet out;
  for (const TestPiece& p : pieces)
    for (std::size_t i = 0; i + 2 < p.points.values.size(); i += 3)
      out.positions.push_back({static_cast<float>(p.points.values[i]), static_cast<float>(p.points.values[i + 1]),
                               static_cast<float>(p.points.values[i + 2])});
  for (std::size_t k = 0; k < pieces[0].point_data.size(); ++k) {
    const TestArray& first = pieces[0].point_data[k];
    if (first.components > 4 || first.type == "String") continue;
    Attribute a;
    a.name = first.name.empty() ? "unnamed_" + std::to_string(k) : first.name;
    a.components = first.components;
    a.type = first.type.starts_with("Float") ? ScalarType::Float32 : ScalarType::Int32;
    for (const TestPiece& p : pieces)
      for (const double v : p.point_data[k].values) {
        if (a.type == ScalarType::Float32) {
          a.floats.push_back(first.type == "Float32" ? static_cast<float>(v) : static_cast<float>(v));
        } else {
          a.ints.push_back(static_cast<std::int32_t>(v));
        }
      }
    out.attributes.push_back(a);
  }
  return out;
}

constexpr Layout kLayouts[] = {Layout::ascii,
                               Layout::binary,
                               Layout::binary_zlib,
                               Layout::appended_raw,
                               Layout::appended_raw_zlib,
                               Layout::appended_base64,
                               Layout::appended_base64_zlib};

/// A small triangle mesh piece: a quad and a pentagon (polygons), a strip, vertices and lines.
TestPiece mesh_piece(float shift, bool with_normals) {
  TestPiece p;
  for (int i = 0; i < 8; ++i) {
    p.points.values.push_back(shift + static_cast<float>(i % 4));
    p.points.values.push_back(static_cast<float>(i / 4));
    p.points.values.push_back(0.5f * static_cast<float>(i));
  }
  TestArray temperature{"temperature", "Float64", 1, {}};
  TestArray label{"label", "Int32", 2, {}};
  TestArray normals{"Normals", "Float32", 3, {}};
  for (int i = 0; i < 8; ++i) {
    temperature.values.push_back(300.0 + i);
    label.values.push_back(i);
    label.values.push_back(-i);
    normals.values.insert(normals.values.end(), {0.0, 0.0, 1.0});
  }
  p.point_data = {temperature, label};
  if (with_normals) p.point_data.push_back(normals);
  p.cells = {{"Verts", {{"connectivity", "Int64", 1, {0, 1}}, {"offsets", "Int64", 1, {1, 2}}}},
             {"Lines", {{"connectivity", "Int64", 1, {0, 1, 2}}, {"offsets", "Int64", 1, {3}}}},
             {"Polys", {{"connectivity", "Int32", 1, {0, 1, 5, 4, 1, 2, 6, 7, 5}}, {"offsets", "Int32", 1, {4, 9}}}},
             {"Strips", {{"connectivity", "Int64", 1, {2, 3, 6, 7, 5}}, {"offsets", "Int64", 1, {5}}}}};
  p.counts = "NumberOfVerts=\"2\" NumberOfLines=\"1\" NumberOfStrips=\"1\" NumberOfPolys=\"2\"";
  return p;
}

// ---------------------------------------------------------------------------------------------

TEST_CASE("vtk_xml: names, extensions and sniffing") {
  const auto& f = xml_particles();
  CHECK(f.name() == "vtk_xml");
  CHECK(f.extensions() == std::vector<std::string>{".vtu", ".vtp"});
  CHECK(f.can_parse_memory());
  CHECK(f.sniff("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">"));
  CHECK(f.sniff("\xEF\xBB\xBF  <VTKFile header_type=\"UInt64\" type='PolyData'>"));
  CHECK(f.sniff("<?xml version=\"1.0\"?>\n<!-- a comment -->\n<VTKFile type = \"PolyData\">"));
  CHECK_FALSE(f.sniff("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" header_type=\"UInt64\">"));
  CHECK_FALSE(f.sniff("<?xml version=\"1.0\"?>\n<VTKFile subtype=\"PolyData\">"));
  CHECK_FALSE(f.sniff("<?xml version=\"1.0\"?>\n<svg>"));
  CHECK_FALSE(f.sniff("<?xml version=\"1.0\"?>\n<VTKFile ty"));
  CHECK_FALSE(f.sniff("# vtk DataFile Version 4.1\n"));
  CHECK_FALSE(f.sniff(""));

  const auto& m = vtp_meshes();
  CHECK(m.name() == "vtp_reader");
  CHECK(m.extensions() == std::vector<std::string>{".vtp"});
  CHECK(m.can_read());
  CHECK_FALSE(m.can_write());
  CHECK(m.can_parse_memory());
  CHECK(contains(io_error_of([&] { m.write(TriangleMesh{}, "x.vtp", {}); }), "only reads"));
}

TEST_CASE("vtk_xml: the shared splashsurf .vtu files equal VTK's reading, bit for bit") {
  const auto data = surfrec::test::require_shared_data("vtk_xml shared files");
  if (!data) return;
  for (const char* name : {"fluid_250_particles.vtu", "fluid_encoded_250_particles.vtu"}) {
    const fs::path path = *data / "splashsurf" / name;
    CAPTURE(path);
    const ParticleSet set = xml_particles().read(path);
    REQUIRE(set.size() == 250);
    std::vector<std::string> names;
    for (const Attribute& a : set.attributes) names.push_back(a.name);
    CHECK(names == std::vector<std::string>{"velocity", "pressure", "density", "index"});
    check_particles_against_oracle(path, set);
    check_same_particles(parse_particles(read_text(path), path), set);
  }
  // The two files hold the same particles in different encodings.
  check_same_particles(xml_particles().read(*data / "splashsurf/fluid_250_particles.vtu"),
                       xml_particles().read(*data / "splashsurf/fluid_encoded_250_particles.vtu"));

}

TEST_CASE("vtk_xml: every layout, byte order and header type reads the values written, as VTK does") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_xml_layouts");
  // Pieces whose points differ in type read right here; VTK 9.1 reads garbage for them in binary
  // layouts, so the comparison with VTK uses one point type per file.
  const std::vector<TestPiece> mixed = {particle_piece(30, 1), particle_piece(1, 2, "Float64"), particle_piece(7, 3)};
  for (const Layout layout : kLayouts)
    check_same_particles(parse_particles(vtk_xml("PolyData", mixed, {layout, true, false, 100, false})),
                         expected_particles(mixed));

  int files = 0;
  for (const char* points_type : {"Float32", "Float64"}) {
    const std::vector<TestPiece> pieces = {particle_piece(300, 1, points_type), particle_piece(1, 2, points_type),
                                           particle_piece(77, 3, points_type)};
    const ParticleSet expected = expected_particles(pieces);
    REQUIRE(expected.size() == 378);
    REQUIRE(expected.attributes.size() == 11);  // "stress" (9 components) is skipped
    for (const Layout layout : kLayouts)
      for (const bool big_endian : {false, true})
        for (const bool header64 : {false, true})
          for (const std::size_t block_size : {std::size_t{32768}, std::size_t{1000}, std::size_t{8}}) {
            if (!compressed(layout) && block_size != 32768) continue;
            for (const bool separate : {false, true}) {
              if (separate && (compressed(layout) || layout == Layout::ascii || layout == Layout::appended_raw))
                continue;
              WriteOptions o{layout, big_endian, header64, block_size, separate};
              const std::string layout_label = layout_name(layout);
              CAPTURE(layout_label);
              CAPTURE(big_endian);
              CAPTURE(header64);
              CAPTURE(block_size);
              CAPTURE(separate);
              for (const char* type : {"UnstructuredGrid", "PolyData"}) {
                const std::string text = vtk_xml(type, pieces, o);
                const ParticleSet set = parse_particles(text);
                check_same_particles(set, expected);
                std::string file_name(1, 'f');
                file_name += std::to_string(files++);
                file_name += type[0] == 'U' ? ".vtu" : ".vtp";
                const fs::path path = dir / file_name;
                write_text(path, text);
                check_particles_against_oracle(path, set);
              }
            }
          }
  }
  MESSAGE(files << " generated files compared");
}

TEST_CASE("vtk_xml: meshes in every layout: polygons fanned, strips split, normals, pieces offset") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_xml_meshes");
  const std::vector<TestPiece> pieces = {mesh_piece(0, true), mesh_piece(10, true)};
  TriangleMesh expected;
  for (const TestPiece& p : pieces)
    for (std::size_t i = 0; i < p.points.values.size(); i += 3)
      expected.vertices.push_back({static_cast<float>(p.points.values[i]), static_cast<float>(p.points.values[i + 1]),
                                   static_cast<float>(p.points.values[i + 2])});
  // Polygons of both pieces first, then the strips; piece 1's indices are shifted by 8. The quads
  // stay quads.
  expected.triangles = {{1, 2, 6},  {1, 6, 7},  {1, 7, 5},  {9, 10, 14},  {9, 14, 15},  {9, 15, 13},
                        {2, 3, 6},  {6, 3, 7},  {6, 7, 5},  {10, 11, 14}, {14, 11, 15}, {14, 15, 13}};
  expected.quads = {{0, 1, 5, 4}, {8, 9, 13, 12}};
  expected.normals.assign(16, Vec3f{0, 0, 1});
  Attribute temperature{"temperature", ScalarType::Float32, 1, {}, {}};
  Attribute label{"label", ScalarType::Int32, 2, {}, {}};
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 8; ++i) {
      temperature.floats.push_back(300.0f + static_cast<float>(i));
      label.ints.insert(label.ints.end(), {i, -i});
    }
  expected.attributes = {temperature, label};
  int files = 0;
  for (const Layout layout : kLayouts)
    for (const bool big_endian : {false, true}) {
      const std::string layout_label = layout_name(layout);
      CAPTURE(layout_label);
      CAPTURE(big_endian);
      const std::string text = vtk_xml("PolyData", pieces, {layout, big_endian, true, 16, false});
      const TriangleMesh mesh = parse_mesh(text);
      check_same_mesh(mesh, expected);
      const fs::path path = dir / ("m" + std::to_string(files++) + ".vtp");
      write_text(path, text);
      check_mesh_against_oracle(path, mesh);
    }

  SUBCASE("the active Normals of the PointData win over an array called Normals") {
    std::vector<TestPiece> p = {mesh_piece(0, true)};
    p[0].point_data.push_back({"nn", "Float64", 3, std::vector<double>(24, 0.5)});
    p[0].normals = "nn";
    const std::string text = vtk_xml("PolyData", p, {});
    const TriangleMesh mesh = parse_mesh(text);
    CHECK(mesh.normals == std::vector<Vec3f>(8, Vec3f{0.5f, 0.5f, 0.5f}));
    REQUIRE(mesh.attributes.size() == 3);
    CHECK(mesh.attributes[2].name == "Normals");  // not the normals: stays an attribute
    write_text(dir / "active.vtp", text);
    check_mesh_against_oracle(dir / "active.vtp", mesh);

    // Active normals of an integer type are no normals, and the "Normals" array is not used then.
    p[0].point_data.back().type = "Int32";
    write_text(dir / "active_int.vtp", vtk_xml("PolyData", p, {}));
    const TriangleMesh ints = vtp_meshes().read(dir / "active_int.vtp");
    CHECK(ints.normals.empty());
    CHECK(ints.attributes.size() == 4);
    check_mesh_against_oracle(dir / "active_int.vtp", ints);

    // Active normals with 2 components: VTK refuses the file, so do we.
    p[0].point_data.back() = {"nn", "Float32", 2, std::vector<double>(16, 0.5)};
    CHECK(contains(io_error_of([&] { parse_mesh(vtk_xml("PolyData", p, {})); }), "2 components, not 3"));
  }

  SUBCASE(".vtu surface cells: quads, strips, vertices, lines; volume cells are refused") {
    TestPiece p;
    p.points.values = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 2, 0};
    p.cells = {{"Cells",
                {{"connectivity", "Int64", 1, {0, 1, 2, 3, 0, 1, 2, 3, 4, 4, 0, 1, 0, 1, 2}},
                 {"offsets", "Int64", 1, {4, 9, 10, 12, 15}},
                 {"types", "UInt8", 1, {9, 6, 1, 3, 5}}}}};
    p.counts = "NumberOfCells=\"5\"";
    for (const Layout layout : kLayouts) {
      const std::string layout_label = layout_name(layout);
      CAPTURE(layout_label);
      const std::string text = vtk_xml("UnstructuredGrid", {p}, {layout, false, false, 32768, false});
      const TriangleMesh mesh = parse_mesh(text, "cells.vtu");
      CHECK(mesh.triangles ==
            std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {0, 1, 2}});
      CHECK(mesh.quads == std::vector<std::array<std::uint32_t, 4>>{{0, 1, 2, 3}});
      write_text(dir / "cells.vtu", text);
      check_mesh_against_oracle(dir / "cells.vtu", mesh);
    }
    p.cells[0].second[2].values[1] = 10;  // a tetrahedron
    const std::string message = io_error_of([&] { parse_mesh(vtk_xml("UnstructuredGrid", {p}, {}), "tet.vtu"); });
    CHECK(contains(message, "tet.vtu"));
    CHECK(contains(message, "only surface meshes"));
  }
}

#ifdef SURFREC_TEST_WITH_VTK
TEST_CASE("vtk_xml: .vtp files written by surfrec's VTK writer (appended raw zlib UInt64, and ascii)") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_xml_writer");
  TriangleMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  mesh.normals = mesh.vertices;
  mesh.attributes = {{"curvature", ScalarType::Float32, 1, {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, std::nanf("")}, {}},
                     {"label", ScalarType::Int32, 2, {}, {0, -1, 1, -2, 2, -3, 3, -4, 4, -5, 5, 2147483647}}};
  for (const bool binary : {true, false}) {
    CAPTURE(binary);
    const fs::path path = dir / (binary ? "octahedron.vtp" : "octahedron_ascii.vtp");
    write_vtp_with_vtk(mesh, path, binary);
    const TriangleMesh back = vtp_meshes().read(path);
    CHECK(back.vertices == mesh.vertices);
    CHECK(back.triangles == mesh.triangles);
    CHECK(back.normals == mesh.normals);
    check_mesh_against_oracle(path, back);
    const ParticleSet particles = xml_particles().read(path);
    CHECK(particles.positions == mesh.vertices);
    check_particles_against_oracle(path, particles);
  }

  // A larger mesh (90,000 vertices, 178,802 triangles): several zlib blocks per array.
  TriangleMesh big;
  constexpr int kSide = 300;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Attribute density{"density", ScalarType::Float32, 1, {}, {}};
  for (int j = 0; j < kSide; ++j)
    for (int i = 0; i < kSide; ++i) {
      big.vertices.push_back({static_cast<float>(i) + u(rng), static_cast<float>(j) + u(rng), u(rng)});
      big.normals.push_back(surfrec::normalized(Vec3f{u(rng), u(rng), 1.0f}));
      density.floats.push_back(1000.0f * u(rng));
    }
  big.attributes = {density};
  for (int j = 0; j + 1 < kSide; ++j)
    for (int i = 0; i + 1 < kSide; ++i) {
      const auto v = static_cast<std::uint32_t>(j * kSide + i);
      big.triangles.push_back({v, v + 1, v + kSide});
      big.triangles.push_back({v + 1, v + kSide + 1, v + kSide});
    }
  const fs::path path = dir / "big.vtp";
  write_vtp_with_vtk(big, path, true);
  const TriangleMesh ours = vtp_meshes().read(path);
  const TriangleMesh theirs = surfrec::io::detail::read_mesh_with_vtk(path);
  const ParticleSet our_particles = xml_particles().read(path);
  const ParticleSet their_particles = surfrec::io::detail::read_particles_with_vtk(path);
  check_same_mesh(ours, theirs);
  check_same_mesh(ours, big);
  check_same_particles(our_particles, their_particles);
}
#endif

TEST_CASE("vtk_xml: hand-written details of the XML") {
  const std::string head = "<?xml version=\"1.0\"?>\n<VTKFile type='PolyData' version=\"0.1\">\n<PolyData>\n";
  SUBCASE("comments, single quotes, entities, no byte_order or header_type, default format ascii") {
    const std::string text = head +
                             "<!-- <Piece NumberOfPoints=\"99\"> in a comment -->\n"
                             "<Piece NumberOfPoints=\" 2 \">\n"
                             "<PointData><DataArray type='Float32' Name='a&amp;b &lt;&#x3A9;&gt;' >\n 1.5 \n -2e3 "
                             "</DataArray>"
                             "<DataArray type=\"Int32\" Name=\"n\"><InformationKey name=\"k\"/> 7 <!-- x --> 8 "
                             "</DataArray></PointData>\n"
                             "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 1 2 +3 "
                             "4e-1 5</DataArray></Points>\n"
                             "</Piece>\n</PolyData>\n</VTKFile>\n<!-- trailing comment -->\n";
    const ParticleSet set = parse_particles(text);
    REQUIRE(set.size() == 2);
    CHECK(set.positions[1] == Vec3f{3, 0.4f, 5});
    REQUIRE(set.attributes.size() == 2);
    CHECK(set.attributes[0].name == "a&b <\xCE\xA9>");
    CHECK(set.attributes[0].floats == std::vector<float>{1.5f, -2000.0f});
    CHECK(set.attributes[1].ints == std::vector<std::int32_t>{7, 8});
  }
  SUBCASE("unnamed arrays are called unnamed_<index>; duplicates, strings and tensors are skipped") {
    const std::string text = head +
                             "<Piece NumberOfPoints=\"1\"><PointData>"
                             "<DataArray type=\"Int32\" format=\"ascii\">1</DataArray>"
                             "<DataArray type=\"String\" Name=\"s\" format=\"ascii\">97 0</DataArray>"
                             "<DataArray type=\"Float32\" Name=\"t\" NumberOfComponents=\"5\">1 2 3 4 5</DataArray>"
                             "<DataArray type=\"Float32\" Name=\"d\">4</DataArray>"
                             "<DataArray type=\"Float64\" Name=\"d\">5</DataArray>"
                             "<DataArray type=\"UInt8\" Name=\"c\" NumberOfComponents=\"0\">6</DataArray>"
                             "</PointData><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\">0 0 0"
                             "</DataArray></Points></Piece></PolyData></VTKFile>";
    const ParticleSet set = parse_particles(text);
    REQUIRE(set.attributes.size() == 3);
    CHECK(set.attributes[0].name == "unnamed_0");
    CHECK(set.attributes[1].name == "d");
    CHECK(set.attributes[1].floats == std::vector<float>{4});
    CHECK(set.attributes[2].name == "c");  // 0 components read as 1, as VTK does
    CHECK(set.attributes[2].ints == std::vector<std::int32_t>{6});
  }
  SUBCASE("NaN and Inf are allowed in attributes") {
    const std::string text = head +
                             "<Piece NumberOfPoints=\"2\"><PointData><DataArray type=\"Float32\" Name=\"x\">nan -inf"
                             "</DataArray></PointData><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\">"
                             "0 0 0 1 1 1</DataArray></Points></Piece></PolyData></VTKFile>";
    const ParticleSet set = parse_particles(text);
    CHECK(std::isnan(set.attributes[0].floats[0]));
    CHECK(set.attributes[0].floats[1] == -std::numeric_limits<float>::infinity());
  }
  SUBCASE("a piece without points") {
    const std::string text = head +
                             "<Piece NumberOfPoints=\"0\"/><Piece NumberOfPoints=\"1\"><Points>"
                             "<DataArray type=\"UInt8\" NumberOfComponents=\"3\">1 2 3</DataArray></Points>"
                             "</Piece></PolyData></VTKFile>";
    const ParticleSet set = parse_particles(text);
    REQUIRE(set.size() == 1);
    CHECK(set.positions[0] == Vec3f{1, 2, 3});
  }
}

TEST_CASE("vtk_xml: broken files are IoErrors naming the file and the problem") {
  const std::string ok_head = "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">";
  const std::string ok_piece =
      "<PolyData><Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" "
      "format=\"ascii\">0 0 0</DataArray></Points></Piece></PolyData></VTKFile>";
  auto error_of = [](const std::string& text) {
    const std::string message = io_error_of([&] { parse_particles(text, "broken.vtp"); });
    CHECK(contains(message, "broken.vtp"));
    return message;
  };
  CHECK(parse_particles(ok_head + ok_piece).size() == 1);

  SUBCASE("the VTKFile element") {
    CHECK(contains(error_of(""), "no XML element"));
    CHECK(contains(error_of("hello"), "not a VTK XML file"));
    CHECK(contains(error_of("<svg></svg>"), "<svg>"));
    CHECK(contains(error_of("<VTKFile type=\"ImageData\">" + ok_piece.substr(0, 0) + "</VTKFile>"), "\"ImageData\""));
    CHECK(contains(error_of("<VTKFile>" + ok_piece), "no type attribute"));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\" compressor=\"vtkLZ4DataCompressor\">" + ok_piece),
                   "unsupported compressor \"vtkLZ4DataCompressor\" (surfrec reads uncompressed and "
                   "vtkZLibDataCompressor files)"));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\" compressor=\"vtkLZMADataCompressor\">" + ok_piece),
                   "vtkLZMADataCompressor"));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\" header_type=\"UInt16\">" + ok_piece), "UInt16"));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\" byte_order=\"Middle\">" + ok_piece), "\"Middle\""));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\"></VTKFile>"), "no <PolyData>"));
    CHECK(contains(error_of("<VTKFile type=\"PolyData\"><PolyData/></VTKFile>"), "no <Piece>"));
  }
  SUBCASE("XML syntax") {
    CHECK(contains(error_of(ok_head + "<PolyData></Piece></VTKFile>"), "does not match <PolyData>"));
    CHECK(contains(error_of(ok_head + "<PolyData>"), "ends inside <PolyData>"));
    CHECK(contains(error_of(ok_head + "<PolyData"), "never closed"));
    CHECK(contains(error_of(ok_head + "<PolyData a=b>"), "not in quotes"));
    CHECK(contains(error_of(ok_head + "<PolyData a=\"b>"), "quote"));
    CHECK(contains(error_of(ok_head + "<PolyData a=\"1\" a=\"2\">"), "twice"));
    CHECK(contains(error_of(ok_head + "<PolyData a=\"&nbsp;\">"), "unknown entity"));
    CHECK(contains(error_of(ok_head + "<!-- never closed"), "comment"));
    CHECK(contains(error_of(ok_head + ok_piece + "<Another/>"), "second top-level element"));
    CHECK(contains(error_of(ok_head + ok_piece + "junk"), "text after the end"));
    std::string deep = ok_head;
    for (int i = 0; i < 100; ++i) deep += "<a>";
    CHECK(contains(error_of(deep), "nested more than"));
  }
  SUBCASE("Piece counts and arrays") {
    auto with_piece = [&](const std::string& piece) {
      return ok_head + "<PolyData>" + piece + "</PolyData></VTKFile>";
    };
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"12x\"/>")),
                   "Piece 0: NumberOfPoints is \"12x\", not a number"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"-1\"/>")), "not a number"));
    CHECK(contains(error_of(with_piece("<Piece/>")), "no NumberOfPoints"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"3\"/>")), "no <Points>"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"0\"/>")), "contains no points"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"99999999999999999999\"/>")), "not a number"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"2000000000\"><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"3\">0 0 0</DataArray></Points></Piece>")),
                   "should hold 6000000000 values but its text has only 5 characters"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"2\"><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"2\">0 0 0 0</DataArray></Points></Piece>")),
                   "3 components"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"2\"><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"3\">0 0 0 1.5 1.5</DataArray></Points></Piece>")),
                   "ends after 5 of its 6 values"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float33\" "
                                       "NumberOfComponents=\"3\">0 0 0</DataArray></Points></Piece>")),
                   "\"Float33\""));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"3\" format=\"hex\">0 0 0</DataArray></Points></Piece>")),
                   "\"hex\""));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float32\" Name=\"P\" "
                                       "NumberOfComponents=\"3\">0 zero 0</DataArray></Points></Piece>")),
                   "value 1 of DataArray \"P\" (ascii, line 1) is \"zero\", not a Float32 number"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"1\"><PointData><DataArray type=\"UInt32\" Name=\"id\">"
                                       "4000000000</DataArray></PointData><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"3\">0 0 0</DataArray></Points></Piece>")),
                   "point array \"id\" holds 4000000000 at point 0, which does not fit a 32-bit signed integer"));
    CHECK(contains(error_of(with_piece("<Piece NumberOfPoints=\"1\"><PointData><DataArray type=\"Int8\" Name=\"b\">"
                                       "200</DataArray></PointData><Points><DataArray type=\"Float32\" "
                                       "NumberOfComponents=\"3\">0 0 0</DataArray></Points></Piece>")),
                   "not a Int8 number"));
  }
  SUBCASE("pieces must carry the same point arrays") {
    std::vector<TestPiece> pieces = {particle_piece(3, 1), particle_piece(2, 2)};
    pieces[1].point_data.pop_back();
    CHECK(contains(error_of(vtk_xml("PolyData", pieces, {})), "Piece 1 has 11 point arrays but Piece 0 has 12"));
    pieces = {particle_piece(3, 1), particle_piece(2, 2)};
    std::swap(pieces[1].point_data[0], pieces[1].point_data[1]);
    CHECK(contains(error_of(vtk_xml("PolyData", pieces, {})), "differs in name, type or components"));
  }
}

TEST_CASE("vtk_xml: binary headers claiming more than the file holds never allocate") {
  // Appended raw, UInt32 header: 1 point of 3 Float32 (12 bytes).
  auto appended_file = [](const std::string& header_attrs, const std::string& array_attrs, const std::string& data) {
    return "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" " + header_attrs +
           "><PolyData><Piece NumberOfPoints=\"1\"><Points><DataArray type=\"Float32\" Name=\"Points\" "
           "NumberOfComponents=\"3\" format=\"appended\" " +
           array_attrs + "/></Points></Piece></PolyData><AppendedData encoding=\"raw\">_" + data +
           "</AppendedData></VTKFile>";
  };
  auto le32 = [](std::uint32_t v) {
    std::string s;
    for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>(v >> (8 * i)));
    return s;
  };
  const std::string twelve(12, '\0');
  CHECK(parse_particles(appended_file("", "offset=\"0\"", le32(12) + twelve)).size() == 1);
  CHECK(parse_particles(appended_file("", "offset=\"0\"", le32(20) + twelve + "xxxxxxxx")).size() == 1);

  auto error_of = [](const std::string& text) {
    const std::string message = io_error_of([&] { parse_particles(text, "claims.vtp"); });
    CHECK(contains(message, "claims.vtp"));
    return message;
  };
  CHECK(contains(error_of(appended_file("", "offset=\"0\"", le32(2000000000) + twelve)),
                 "DataArray \"Points\" (appended, offset 0) claims 2000000000 bytes but the appended data holds 12"));
  CHECK(contains(error_of(appended_file("", "offset=\"0\"", le32(8) + twelve)),
                 "holds 8 bytes, but 3 Float32 values need 12"));
  CHECK(contains(error_of(appended_file("", "offset=\"100\"", le32(12) + twelve)),
                 "beyond the end of the appended data"));
  CHECK(contains(error_of(appended_file("", "offset=\"14\"", le32(12) + twelve)), "ends inside its header"));
  CHECK(contains(error_of(appended_file("", "", le32(12) + twelve)), "no offset attribute"));

  // zlib: [blocks][block size][last size][compressed sizes].
  const std::string z = "compressor=\"vtkZLibDataCompressor\"";
  const std::vector<std::uint8_t> raw(12, 0);
  const std::vector<std::uint8_t> packed = zlib_compress(raw.data(), raw.size());
  const std::string packed_text(packed.begin(), packed.end());
  CHECK(parse_particles(
            appended_file(z, "offset=\"0\"",
                          le32(1) + le32(12) + le32(0) + le32(static_cast<std::uint32_t>(packed.size())) + packed_text))
            .size() == 1);
  CHECK(contains(error_of(appended_file(z, "offset=\"0\"", le32(1000000000) + le32(12) + le32(0) + packed_text)),
                 "claims 1000000000 compressed blocks"));
  CHECK(contains(error_of(appended_file(z, "offset=\"0\"",
                                        le32(1) + le32(4000000000u) + le32(0) +
                                            le32(static_cast<std::uint32_t>(packed.size())) + packed_text)),
                 "more than zlib can"));
  CHECK(contains(
      error_of(appended_file(z, "offset=\"0\"", le32(1) + le32(12) + le32(0) + le32(4000000000u) + packed_text)),
      "claims compressed blocks of more bytes than the appended data holds"));
  CHECK(contains(error_of(appended_file(
                     z, "offset=\"0\"",
                     le32(1) + le32(8) + le32(0) + le32(static_cast<std::uint32_t>(packed.size())) + packed_text)),
                 "holds 8 bytes once inflated, but 3 Float32 values need 12"));
  CHECK(contains(error_of(appended_file(
                     z, "offset=\"0\"",
                     le32(1) + le32(16) + le32(0) + le32(static_cast<std::uint32_t>(packed.size())) + packed_text)),
                 "inflates to 12 bytes, not the 16 its header declares"));
  CHECK(contains(error_of(appended_file(
                     z, "offset=\"0\"",
                     le32(1) + le32(12) + le32(20) + le32(static_cast<std::uint32_t>(packed.size())) + packed_text)),
                 "larger than its block size"));
  std::string corrupt = packed_text;
  corrupt[2] = static_cast<char>(corrupt[2] ^ 0x55);
  CHECK(contains(
      error_of(appended_file(z, "offset=\"0\"",
                             le32(1) + le32(12) + le32(0) + le32(static_cast<std::uint32_t>(packed.size())) + corrupt)),
      "the compressed block 1 of 1 of DataArray \"Points\" (appended, offset 0)"));
  CHECK(contains(error_of(appended_file(z, "offset=\"0\"",
                                        le32(1) + le32(12) + le32(0) + le32(static_cast<std::uint32_t>(packed.size())) +
                                            packed_text.substr(0, 6))),
                 "claims compressed blocks of more bytes"));

  // Inline base64: bad characters and a header claiming too much.
  const std::string inline_head =
      "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"1\"><Points>"
      "<DataArray type=\"Float32\" Name=\"P\" NumberOfComponents=\"3\" format=\"binary\">";
  const std::string inline_tail = "</DataArray></Points></Piece></PolyData></VTKFile>";
  std::vector<std::uint8_t> good = {12, 0, 0, 0};
  good.resize(16, 0);
  CHECK(parse_particles(inline_head + base64(good) + inline_tail).size() == 1);
  CHECK(contains(error_of(inline_head + "DAAA*AAAAAAAAAAAAAAAAAAA" + inline_tail), "not base64"));
  std::vector<std::uint8_t> huge = {0, 0, 0, 0x7f};
  huge.resize(16, 0);
  CHECK(contains(error_of(inline_head + base64(huge) + inline_tail), "claims 2130706432 bytes but its text holds"));
  CHECK(
      contains(error_of("<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\"><PolyData><Piece NumberOfPoints=\"1\">"
                        "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" "
                        "offset=\"0\"/></Points></Piece></PolyData></VTKFile>"),
               "no <AppendedData> section"));
  CHECK(contains(error_of("<VTKFile type=\"PolyData\"><PolyData/><AppendedData encoding=\"raw\">_abc"),
                 "never closed with </AppendedData>"));
  CHECK(contains(
      error_of("<VTKFile type=\"PolyData\"><PolyData/><AppendedData encoding=\"hex\">_</AppendedData></VTKFile>"),
      "neither raw nor base64"));
  CHECK(contains(error_of("<VTKFile type=\"PolyData\"><PolyData/><AppendedData>_</AppendedData></VTKFile>"),
                 "no encoding attribute"));
}

TEST_CASE("vtk_xml: mesh cells with bad offsets or indices") {
  std::vector<TestPiece> pieces = {mesh_piece(0, false)};
  auto error_of = [&] {
    const std::string message = io_error_of([&] { parse_mesh(vtk_xml("PolyData", pieces, {}), "cells.vtp"); });
    CHECK(contains(message, "cells.vtp"));
    return message;
  };
  pieces[0].cells[2].second[0].values[3] = 8;  // point 8 of 8
  CHECK(contains(error_of(), "cell 0 refers to point 8 but there are only 8 points"));
  pieces = {mesh_piece(0, false)};
  pieces[0].cells[2].second[0].values[3] = -1;
  CHECK(contains(error_of(), "refers to point -1"));
  pieces = {mesh_piece(0, false)};
  pieces[0].cells[2].second[1].values = {9, 4};
  CHECK(contains(error_of(), "smaller than the one before"));
  pieces = {mesh_piece(0, false)};
  pieces[0].cells[2].second[1].values = {4, 900000};
  CHECK(contains(error_of(), "should hold 900000 values"));
  pieces = {mesh_piece(0, false)};
  pieces[0].cells[2].second.pop_back();
  CHECK(contains(error_of(), "no numeric DataArray named \"offsets\""));
  pieces = {mesh_piece(0, false)};
  pieces[0].cells.erase(pieces[0].cells.begin() + 2);
  CHECK(contains(error_of(), "declares 2 cells in <Polys> but has no such element"));
  pieces = {mesh_piece(0, false)};
  pieces[0].counts = "NumberOfPolys=\"x\"";
  CHECK(contains(error_of(), "NumberOfPolys is \"x\", not a number"));
}

/// Every prefix of `text` (cut before its last closing tag) and many byte mutations: each either
/// reads or throws an IoError naming the file, never anything else (and never crashes under ASan).
void check_robust(const std::string& text, bool mesh, std::size_t mutations, unsigned seed) {
  auto attempt = [&](const std::string& bytes) {
    try {
      if (mesh)
        (void)parse_mesh(bytes, "robust.vtp");
      else
        (void)parse_particles(bytes, "robust.vtu");
      return true;
    } catch (const IoError& e) {
      if (!contains(e.what(), "robust.vt")) FAIL_CHECK("message without the file name: " << e.what());
      return false;
    } catch (const std::exception& e) {
      FAIL_CHECK("not an IoError: " << e.what());
      return false;
    }
  };
  const std::size_t end = text.rfind("</VTKFile>");
  REQUIRE(end != std::string::npos);
  std::size_t step = std::max<std::size_t>(1, end / 400);
  std::size_t read_anyway = 0;
  for (std::size_t cut = 0; cut <= end; cut += step) read_anyway += attempt(text.substr(0, cut)) ? 1 : 0;
  CHECK(read_anyway == 0);  // a cut file never reads
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> at(0, text.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (std::size_t m = 0; m < mutations; ++m) {
    std::string bytes = text;
    const int edits = 1 + static_cast<int>(m % 4);
    for (int e = 0; e < edits; ++e) bytes[at(rng)] = static_cast<char>(byte(rng));
    attempt(bytes);
  }
}

TEST_CASE("vtk_xml: truncated and mutated files in every layout never crash") {
  const std::vector<TestPiece> pieces = {particle_piece(20, 5), particle_piece(3, 6)};
  unsigned seed = 1;
  for (const Layout layout : kLayouts)
    for (const bool header64 : {false, true}) {
      const std::string layout_label = layout_name(layout);
      CAPTURE(layout_label);
      check_robust(vtk_xml("UnstructuredGrid", pieces, {layout, false, header64, 64, false}), false, 300, seed++);
      check_robust(vtk_xml("PolyData", {mesh_piece(0, true), mesh_piece(1, true)}, {layout, true, header64, 16, false}),
                   true, 300, seed++);
    }
  const auto data = surfrec::test::shared_data();
  if (!data) return;
  for (const char* name : {"fluid_250_particles.vtu", "fluid_encoded_250_particles.vtu"})
    check_robust(read_text(*data / "splashsurf" / name), false, 300, seed++);
}

}  // namespace
