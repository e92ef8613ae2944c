// Tests of surfrec's own legacy VTK reader (lib/src/io/vtk_legacy_format.cpp). Where VTK is built
// (SURFREC_TEST_WITH_VTK), every file is also read through VTK's readers plus surfrec's conversion
// (read_particles_with_vtk / read_mesh_with_vtk), and the results must agree bit for bit.
#include <doctest/doctest.h>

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
#include "io/formats.hpp"
#include "io/vtk_legacy_format.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#if SURFREC_TEST_WITH_VTK
#include "surfrec/io/vtk_reference_reader.hpp"
#endif
#if defined(__unix__)
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#endif

namespace {

namespace fs = std::filesystem;
using surfrec::Attribute;
using surfrec::IoError;
using surfrec::ParticleSet;
using surfrec::ScalarType;
using surfrec::TriangleMesh;
using surfrec::Vec3f;

const surfrec::io::ParticleFormat& particle_format() {
  static const auto format = surfrec::io::detail::make_vtk_legacy_particle_format();
  return *format;
}
const surfrec::io::MeshFormat& mesh_format() {
  static const auto format = surfrec::io::detail::make_vtk_legacy_mesh_format();
  return *format;
}

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}
ParticleSet parse_particles(const std::string& bytes, const fs::path& name = "memory.vtk") {
  return particle_format().parse(as_bytes(bytes), name);
}
TriangleMesh parse_mesh(const std::string& bytes, const fs::path& name = "memory.vtk") {
  return mesh_format().parse(as_bytes(bytes), name);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

std::string read_bytes(const fs::path& path) {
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

/// True if `part` occurs in `text`; otherwise says what the text was.
bool contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return true;
  MESSAGE("\"" << part << "\" is not in: " << text);
  return false;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// Same names, types, components, order and bit-identical values.
void check_same_attributes(const std::vector<Attribute>& got, const std::vector<Attribute>& expected) {
  REQUIRE(got.size() == expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    CAPTURE(expected[i].name);
    CHECK(got[i].name == expected[i].name);
    CHECK(got[i].type == expected[i].type);
    CHECK(got[i].components == expected[i].components);
    CHECK(same_bits(got[i].floats, expected[i].floats));
    CHECK(got[i].ints == expected[i].ints);
  }
}

void check_same_particles(const ParticleSet& got, const ParticleSet& expected) {
  REQUIRE(got.size() == expected.size());
  CHECK(same_bits(got.positions, expected.positions));
  check_same_attributes(got.attributes, expected.attributes);
}

void check_same_mesh(const TriangleMesh& got, const TriangleMesh& expected) {
  CHECK(same_bits(got.vertices, expected.vertices));
  CHECK(got.triangles == expected.triangles);
  CHECK(got.quads == expected.quads);
  CHECK(same_bits(got.normals, expected.normals));
  check_same_attributes(got.attributes, expected.attributes);
}

/// The outcome of reading a file: the data, or the fact that it failed.
template <class T>
struct Outcome {
  bool ok = false;
  T value;
  std::string error;
};
template <class T, class F>
Outcome<T> outcome_of(F&& f) {
  Outcome<T> o;
  try {
    o.value = f();
    o.ok = true;
  } catch (const IoError& e) {
    o.error = e.what();
  }
  return o;
}

#if SURFREC_TEST_WITH_VTK
/// Reads `path` with both readers and checks they agree (both succeed with equal data, or both fail).
void check_against_vtk(const fs::path& path, bool mesh_too) {
  CAPTURE(path);
  const auto vtk = outcome_of<ParticleSet>([&] { return surfrec::io::detail::read_particles_with_vtk(path); });
  const auto ours = outcome_of<ParticleSet>([&] { return particle_format().read(path); });
  CHECK_MESSAGE(vtk.ok == ours.ok,
                "VTK: " << (vtk.ok ? "ok" : vtk.error) << " | ours: " << (ours.ok ? "ok" : ours.error));
  if (vtk.ok && ours.ok) check_same_particles(ours.value, vtk.value);
  if (!mesh_too) return;
  const auto vtk_mesh = outcome_of<TriangleMesh>([&] { return surfrec::io::detail::read_mesh_with_vtk(path); });
  const auto our_mesh = outcome_of<TriangleMesh>([&] { return mesh_format().read(path); });
  CHECK_MESSAGE(vtk_mesh.ok == our_mesh.ok, "VTK: " << (vtk_mesh.ok ? "ok" : vtk_mesh.error)
                                                    << " | ours: " << (our_mesh.ok ? "ok" : our_mesh.error));
  if (vtk_mesh.ok && our_mesh.ok) check_same_mesh(our_mesh.value, vtk_mesh.value);
}
#endif

// ---------------------------------------------------------------------------------------------
// Writing legacy files in every layout

/// Builds legacy VTK files: header, keyword lines and value blocks, ASCII or big-endian binary.
class LegacyFile {
 public:
  LegacyFile(bool binary, const std::string& version, const std::string& dataset) : binary_(binary) {
    out_ = "# vtk DataFile Version " + version + "\ngenerated by the surfrec test\n" + (binary ? "BINARY" : "ASCII") +
           "\nDATASET " + dataset + "\n";
  }
  bool binary() const { return binary_; }
  void line(const std::string& text) { out_ += text + "\n"; }

  /// Values of a legacy type; integers given exactly, floats as doubles (rounded to float for "float").
  void values(const std::string& type, const std::vector<double>& v, std::size_t per_line = 3) {
    if (binary_) {
      for (double x : v) put_binary(type, x);
      out_ += "\n";
      return;
    }
    for (std::size_t k = 0; k < v.size(); ++k) {
      char buffer[64];
      std::to_chars_result r{};
      if (type == "float") {
        r = std::to_chars(buffer, buffer + sizeof buffer, static_cast<float>(v[k]));
      } else if (type == "double") {
        r = std::to_chars(buffer, buffer + sizeof buffer, v[k]);
      } else {
        r = std::to_chars(buffer, buffer + sizeof buffer, static_cast<long long>(v[k]));
      }
      out_.append(buffer, r.ptr);
      out_ += (k + 1) % per_line == 0 || k + 1 == v.size() ? "\n" : " ";
    }
  }
  /// 64-bit integers that doubles cannot hold exactly.
  void values_u64(const std::vector<std::uint64_t>& v) {
    if (binary_) {
      for (std::uint64_t x : v) put_be(x, 8);
      out_ += "\n";
      return;
    }
    for (std::uint64_t x : v) out_ += std::to_string(x) + "\n";
  }
  /// A string array's values: length-prefixed in binary files, one per line in ASCII ones.
  void strings(const std::vector<std::string>& v) {
    for (const std::string& s : v) {
      if (!binary_) {
        out_ += s + "\n";
        continue;
      }
      if (s.size() < 64) {
        out_ += static_cast<char>(0xC0 | s.size());
      } else {
        put_be(0x8000u | s.size(), 2);
      }
      out_ += s;
    }
    if (binary_) out_ += "\n";
  }
  /// Cells given as point lists, in the layout of the file version (count-prefixed before 5.0).
  void cells(const std::string& keyword, const std::vector<std::vector<int>>& cells, bool offsets_layout) {
    std::vector<double> offsets{0}, connectivity, records;
    for (const auto& c : cells) {
      records.push_back(static_cast<double>(c.size()));
      for (int i : c) {
        records.push_back(i);
        connectivity.push_back(i);
      }
      offsets.push_back(static_cast<double>(connectivity.size()));
    }
    if (offsets_layout) {
      line(keyword + " " + std::to_string(offsets.size()) + " " + std::to_string(connectivity.size()));
      line("OFFSETS vtktypeint64");
      values("vtktypeint64", offsets, 9);
      line("CONNECTIVITY vtktypeint64");
      values("vtktypeint64", connectivity, 9);
    } else {
      line(keyword + " " + std::to_string(cells.size()) + " " + std::to_string(records.size()));
      values("int", records, 1000000);
    }
  }
  const std::string& text() const { return out_; }

 private:
  void put_be(std::uint64_t u, int bytes) {
    for (int k = bytes - 1; k >= 0; --k) out_ += static_cast<char>((u >> (8 * k)) & 0xff);
  }
  void put_binary(const std::string& type, double x) {
    if (type == "float") {
      const float f = static_cast<float>(x);
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put_be(u, 4);
    } else if (type == "double") {
      std::uint64_t u;
      std::memcpy(&u, &x, 8);
      put_be(u, 8);
    } else {
      const auto i = static_cast<std::int64_t>(x);
      const int bytes = type == "char" || type == "unsigned_char" || type == "signed_char" ? 1
                        : type == "short" || type == "unsigned_short"                      ? 2
                        : type == "long" || type == "unsigned_long" || type == "vtktypeint64" || type == "vtktypeuint64"
                            ? 8
                            : 4;  // int, unsigned_int, vtkIdType
      put_be(static_cast<std::uint64_t>(i), bytes);
    }
  }
  bool binary_;
  std::string out_;
};

std::vector<double> ramp(std::size_t n, double start, double step) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = start + step * static_cast<double>(i);
  return v;
}

/// A particle file using every data section kind the reader knows, in one layout.
std::string particle_file(bool binary, bool offsets_layout, bool unstructured) {
  constexpr std::size_t n = 7;
  LegacyFile f(binary, offsets_layout ? "5.1" : (unstructured ? "4.2" : "3.0"),
               unstructured ? "UNSTRUCTURED_GRID" : "POLYDATA");
  // Field data of the dataset itself: not point attributes.
  f.line("FIELD FieldData 2");
  f.line("TIME 1 1 double");
  f.values("double", {0.125});
  f.line("CYCLE 1 1 int");
  f.values("int", {12});
  f.line("POINTS " + std::to_string(n) + " float");
  f.values("float",
           {0.1, -2.5, 3e-5, 1e20, 7, -0.0, 1.0 / 3.0, 2.0 / 3.0, 1e-38, -1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  std::vector<std::vector<int>> vertex_cells;
  for (int i = 0; i < static_cast<int>(n); ++i) vertex_cells.push_back({i});
  f.cells(unstructured ? "CELLS" : "VERTICES", vertex_cells, offsets_layout);
  if (unstructured) {
    f.line("CELL_TYPES " + std::to_string(n));
    f.values("int", std::vector<double>(n, 1), 1);
  }
  f.line("CELL_DATA " + std::to_string(n));
  f.line("SCALARS cell_id int 1");
  f.line("LOOKUP_TABLE default");
  f.values("int", ramp(n, 100, 1));
  f.line("VECTORS cell_vector double");
  f.values("double", ramp(3 * n, -1, 0.5));
  f.line("FIELD cell_field 1");
  f.line("cell_names 1 " + std::to_string(n) + " string");
  f.strings({"a", "b", "c d", "e", "f", "g", "h"});

  f.line("POINT_DATA " + std::to_string(n));
  f.line("SCALARS id unsigned_int");
  f.line("LOOKUP_TABLE default");
  f.values("unsigned_int", ramp(n, 0, 1));
  f.line("SCALARS temperature%20K double 2");
  f.line("LOOKUP_TABLE my_table");
  f.values("double", ramp(2 * n, 273.15, 0.1));
  f.line("LOOKUP_TABLE my_table 2");
  if (binary) {
    f.values("unsigned_char", {0, 0, 0, 255, 255, 255, 255, 255}, 4);
  } else {
    f.values("float", {0, 0, 0, 1, 1, 1, 1, 1}, 4);
  }
  f.line("COLOR_SCALARS rgba 4");
  if (binary) {
    f.values("unsigned_char", ramp(4 * n, 10, 3), 4);
  } else {
    f.values("float", ramp(4 * n, 0, 0.03), 4);
  }
  f.line("VECTORS velocity float");
  f.values("float", ramp(3 * n, -3, 0.37));
  f.line("NORMALS normals float");
  f.values("float", ramp(3 * n, 0, 0.1));
  f.line("TEXTURE_COORDINATES uv 2 float");
  f.values("float", ramp(2 * n, 0, 0.25), 2);
  f.line("TENSORS stress double");
  f.values("double", ramp(9 * n, 1, 1), 9);
  f.line("TENSORS6 strain float");
  f.values("float", ramp(6 * n, 1, 1), 6);
  f.line("GLOBAL_IDS global vtkIdType");
  f.values("vtkIdType", ramp(n, 1000, 1), 1);
  f.line("PEDIGREE_IDS pedigree int");
  f.values("int", ramp(n, 2000, 1), 1);
  for (const std::string type : {"char", "unsigned_char", "short", "unsigned_short", "long", "unsigned_long",
                                 "vtktypeint64", "vtktypeuint64", "signed_char"}) {
    f.line("SCALARS s_" + type + " " + type + " 1");
    f.line("LOOKUP_TABLE default");
    f.values(type, ramp(n, type.find("unsigned") != std::string::npos || type == "vtktypeuint64" ? 120 : -3, 1));
  }
  f.line("FIELD FieldData 7");
  f.line("density 1 " + std::to_string(n) + " float");
  f.values("float", ramp(n, 998.5, 0.25));
  f.line("METADATA");
  f.line("INFORMATION 1");
  f.line("NAME L2_NORM_RANGE LOCATION vtkDataArray");
  f.line("DATA 2 998.5 1000");
  f.line("");
  f.line("quaternion 4 " + std::to_string(n) + " double");
  f.values("double", ramp(4 * n, -1, 0.01), 4);
  f.line("names 1 " + std::to_string(n) + " string");
  f.strings({"one", "two", "three", "four", "five", "six", "seven"});
  f.line("NULL_ARRAY");
  f.line("five 5 " + std::to_string(n) + " float");
  f.values("float", ramp(5 * n, 0, 1), 5);
  f.line("flags 1 " + std::to_string(n) + " unsigned_char");
  f.values("unsigned_char", ramp(n, 250, 0), 1);
  // Replaces the SCALARS "id" above, at its position.
  f.line("id 1 " + std::to_string(n) + " int");
  f.values("int", ramp(n, -3, 1), 1);
  f.line("METADATA");
  f.line("COMPONENT_NAMES");
  f.line("X");
  f.line("");
  return f.text();
}

/// A mesh with triangles, quads, polygons, strips, lines and vertices in one layout.
std::string mesh_file(bool binary, bool offsets_layout, bool unstructured, bool double_normals) {
  LegacyFile f(binary, offsets_layout ? "5.1" : "4.2", unstructured ? "UNSTRUCTURED_GRID" : "POLYDATA");
  constexpr std::size_t n = 12;
  std::vector<double> points;
  for (std::size_t i = 0; i < n; ++i) {
    points.push_back(std::cos(0.5 * static_cast<double>(i)));
    points.push_back(std::sin(0.5 * static_cast<double>(i)));
    points.push_back(0.1 * static_cast<double>(i));
  }
  f.line("POINTS " + std::to_string(n) + " double");
  f.values("double", points);
  const std::vector<std::vector<int>> polygons = {{0, 1, 2}, {2, 3, 4, 5}, {5, 6, 7, 8, 9}, {10, 11}, {3, 2, 1}};
  const std::vector<std::vector<int>> strips = {{0, 1, 2, 3}, {4, 5, 6, 7, 8}};
  const std::vector<std::vector<int>> lines = {{0, 11}, {1, 2, 3}};
  const std::vector<std::vector<int>> vertices = {{4}, {5, 6}};
  std::size_t cells = 0;
  if (unstructured) {
    std::vector<std::vector<int>> all = {
        {0, 1, 2}, {2, 3, 4, 5}, {5, 6, 7, 8, 9}, {0, 1, 2, 3, 4}, {0, 11}, {1, 2, 3}, {4}, {5, 6}, {}, {10, 11, 9}};
    f.cells("CELLS", all, offsets_layout);
    f.line("CELL_TYPES " + std::to_string(all.size()));
    f.values("int", {5, 9, 7, 6, 3, 4, 1, 2, 0, 5}, 1);
    cells = all.size();
  } else {
    f.cells("VERTICES", vertices, offsets_layout);
    f.cells("LINES", lines, offsets_layout);
    f.cells("POLYGONS", polygons, offsets_layout);
    f.cells("TRIANGLE_STRIPS", strips, offsets_layout);
    cells = vertices.size() + lines.size() + polygons.size() + strips.size();
  }
  f.line("CELL_DATA " + std::to_string(cells));
  f.line("NORMALS cell_normals float");
  f.values("float", std::vector<double>(3 * cells, 0.5));
  f.line("POINT_DATA " + std::to_string(n));
  f.line("SCALARS curvature float 1");
  f.line("LOOKUP_TABLE default");
  f.values("float", ramp(n, -1, 0.125));
  const std::string normal_type = double_normals ? "double" : "float";
  f.line("NORMALS Normals " + normal_type);
  f.values(normal_type, ramp(3 * n, -1, 1.0 / 7.0));
  f.line("FIELD FieldData 1");
  f.line("label 2 " + std::to_string(n) + " short");
  f.values("short", ramp(2 * n, -12, 1), 2);
  return f.text();
}

// ---------------------------------------------------------------------------------------------

TEST_CASE("vtk_legacy: format names, extensions and sniffing") {
  const auto& p = particle_format();
  CHECK(p.name() == "vtk");
  CHECK(p.extensions() == std::vector<std::string>{".vtk"});
  CHECK(p.can_parse_memory());
  CHECK(p.sniff("# vtk DataFile Version 4.1\nx\nBINARY\n"));
  CHECK(p.sniff("# vtk DataFile"));
  CHECK_FALSE(p.sniff("<?xml version=\"1.0\"?>"));
  CHECK_FALSE(p.sniff("ply\nformat ascii 1.0\n"));
  CHECK_FALSE(p.sniff(""));
  const auto& m = mesh_format();
  CHECK(m.name() == "vtk");
  CHECK(m.extensions() == std::vector<std::string>{".vtk"});
  CHECK(m.can_read());
  CHECK(m.can_write());
  CHECK(m.can_parse_memory());
}

TEST_CASE("vtk_legacy: every shared .vtk file reads as VTK reads it") {
  const auto data = surfrec::test::require_shared_data("vtk_legacy shared files");
  if (!data) return;
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(*data)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".vtk") continue;
    const fs::path path = entry.path();
    CAPTURE(path);
    ++files;
    const ParticleSet set = particle_format().read(path);
    CHECK(set.size() > 0);
    CHECK(set.attribute("id") != nullptr);
    // The same bytes parsed from memory give the same particles.
    check_same_particles(parse_particles(read_bytes(path), path), set);
    const TriangleMesh mesh = mesh_format().read(path);
    CHECK(mesh.vertices == set.positions);
    CHECK(mesh.triangles.empty());  // particles are vertex cells
#if SURFREC_TEST_WITH_VTK
    check_against_vtk(path, true);
#endif
    if (path.parent_path().filename() == "vtk") {
      CHECK(set.size() == 27000);
      CHECK(set.attributes.size() == 3);
    }
  }
  CHECK(files == 27);
}

TEST_CASE("vtk_legacy: a damsmall frame equals its .bgeo twin") {
  const auto data = surfrec::test::require_shared_data("vtk_legacy vs bgeo");
  if (!data) return;
  const ParticleSet vtk = particle_format().read(*data / "sph/damsmall/vtk/ParticleData_Fluid_5.vtk");
  const ParticleSet bgeo = surfrec::io::read_particles(*data / "sph/damsmall/bgeo/ParticleData_Fluid_5.bgeo");
  REQUIRE(vtk.size() == 27000);
  CHECK(vtk.positions == bgeo.positions);
  for (const char* name : {"id", "velocity", "density"}) {
    CAPTURE(name);
    REQUIRE(vtk.attribute(name) != nullptr);
    REQUIRE(bgeo.attribute(name) != nullptr);
    CHECK(vtk.attribute(name)->ints == bgeo.attribute(name)->ints);
    CHECK(vtk.attribute(name)->floats == bgeo.attribute(name)->floats);
  }
  CHECK(vtk.attribute("id")->type == ScalarType::Int32);
  CHECK(vtk.attribute("velocity")->components == 3);
}

TEST_CASE("vtk_legacy: generated particle files in every layout") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_particles");
  for (const bool binary : {false, true})
    for (const bool offsets_layout : {false, true})
      for (const bool unstructured : {false, true}) {
        CAPTURE(binary);
        CAPTURE(offsets_layout);
        CAPTURE(unstructured);
        const std::string text = particle_file(binary, offsets_layout, unstructured);
        const ParticleSet set = parse_particles(text);
        REQUIRE(set.size() == 7);
        CHECK(set.positions[0] == Vec3f{0.1f, -2.5f, 3e-5f});
        CHECK(set.positions[1] == Vec3f{1e20f, 7.0f, -0.0f});
        CHECK(std::signbit(set.positions[1].z));
        std::vector<std::string> names;
        for (const Attribute& a : set.attributes) names.push_back(a.name);
        // In file order; "id" replaced in place by the FIELD array of that name; tensors (9 and 6
        // components), strings and the 5-component array skipped; "%20" decoded.
        const std::vector<std::string> expected = {"id",
                                                   "temperature K",
                                                   "rgba",
                                                   "velocity",
                                                   "normals",
                                                   "uv",
                                                   "global",
                                                   "pedigree",
                                                   "s_char",
                                                   "s_unsigned_char",
                                                   "s_short",
                                                   "s_unsigned_short",
                                                   "s_long",
                                                   "s_unsigned_long",
                                                   "s_vtktypeint64",
                                                   "s_vtktypeuint64",
                                                   "s_signed_char",
                                                   "density",
                                                   "quaternion",
                                                   "flags"};
        CHECK(names == expected);
        const Attribute* id = set.attribute("id");
        REQUIRE(id != nullptr);
        CHECK(id->type == ScalarType::Int32);
        CHECK(id->ints == std::vector<std::int32_t>{-3, -2, -1, 0, 1, 2, 3});
        CHECK(set.attribute("temperature K")->components == 2);
        CHECK(set.attribute("temperature K")->type == ScalarType::Float32);
        CHECK(set.attribute("temperature K")->floats[1] == static_cast<float>(273.15 + 0.1));
        CHECK(set.attribute("rgba")->type == ScalarType::Int32);
        CHECK(set.attribute("rgba")->components == 4);
        if (binary) {
          CHECK(set.attribute("rgba")->ints[2] == 16);
        } else {
          CHECK(set.attribute("rgba")->ints[2] == 15);  // 0.06 * 255 + 0.5, truncated
        }
        CHECK(set.attribute("uv")->components == 2);
        CHECK(set.attribute("global")->ints[6] == 1006);
        CHECK(set.attribute("s_unsigned_long")->ints[0] == 120);
        CHECK(set.attribute("quaternion")->components == 4);
        CHECK(set.attribute("flags")->ints == std::vector<std::int32_t>(7, 250));
        CHECK(set.attribute("velocity")->floats[0] == -3.0f);
#if SURFREC_TEST_WITH_VTK
        const fs::path path = dir / ("particles_" + std::to_string(binary) + std::to_string(offsets_layout) +
                                     std::to_string(unstructured) + ".vtk");
        write_text(path, text);
        check_against_vtk(path, true);
#endif
      }
}

TEST_CASE("vtk_legacy: positions only: the same positions, no attributes, the same errors") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_positions_only");
  for (const bool binary : {false, true})
    for (const bool unstructured : {false, true}) {
      CAPTURE(binary);
      CAPTURE(unstructured);
      const std::string text = particle_file(binary, false, unstructured);
      const fs::path path = dir / ("particles_" + std::to_string(binary) + std::to_string(unstructured) + ".vtk");
      write_text(path, text);
      const ParticleSet all = surfrec::io::read_particles(path);
      const ParticleSet positions = surfrec::io::read_particles(path, {.attributes = false});
      CHECK(positions.positions == all.positions);
      CHECK(positions.attributes.empty());
      CHECK_FALSE(all.attributes.empty());
      // A truncated file is refused the same way with or without the attributes.
      const fs::path cut = dir / ("cut_" + std::to_string(binary) + std::to_string(unstructured) + ".vtk");
      write_text(cut, text.substr(0, text.size() - 40));
      std::string with, without;
      try {
        (void)surfrec::io::read_particles(cut);
      } catch (const surfrec::IoError& e) {
        with = e.what();
      }
      try {
        (void)surfrec::io::read_particles(cut, {.attributes = false});
      } catch (const surfrec::IoError& e) {
        without = e.what();
      }
      CHECK_FALSE(with.empty());
      CHECK(without == with);
    }
}

// A particle file of n particles larger than the reader's 1 MB window: positions, a VECTORS
// velocity, an int id and a FIELD with a double array and a string array, in ASCII or binary.
std::string large_particle_file(std::size_t n, bool binary) {
  std::string out = "# vtk DataFile Version 4.1\nlarge\n" + std::string(binary ? "BINARY" : "ASCII") +
                    "\nDATASET POLYDATA\nPOINTS " + std::to_string(n) + " float\n";
  auto be32 = [&](std::uint32_t u) {
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((u >> shift) & 0xff));
  };
  auto put_float = [&](float f) {
    if (!binary) {
      out += std::to_string(f) + ((out.size() % 7) ? " " : "\n");
      return;
    }
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    be32(u);
  };
  auto put_double = [&](double d) {
    if (!binary) {
      out += std::to_string(d) + " ";
      return;
    }
    std::uint64_t u;
    std::memcpy(&u, &d, 8);
    be32(static_cast<std::uint32_t>(u >> 32));
    be32(static_cast<std::uint32_t>(u));
  };
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) put_float(static_cast<float>(i % 97) * 0.125f + static_cast<float>(a) - 0.5f);
  out += "\nPOINT_DATA " + std::to_string(n) + "\nVECTORS velocity float\n";
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) put_float(static_cast<float>(i % 13) - static_cast<float>(a) * 0.25f);
  out += "\nSCALARS id int 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) {
    if (binary) {
      be32(static_cast<std::uint32_t>(i));
    } else {
      out += std::to_string(i) + "\n";
    }
  }
  out += "\nFIELD extra 2\npressure 1 " + std::to_string(n) + " double\n";
  for (std::size_t i = 0; i < n; ++i) put_double(static_cast<double>(i) * 1e-3);
  out += "\nlabel 1 " + std::to_string(n) + " string\n";
  for (std::size_t i = 0; i < n; ++i) {
    std::string label = std::to_string(i % 1000);
    label.insert(label.begin(), 'p');
    if (binary) out.push_back(static_cast<char>(0xC0 | label.size()));
    out += label + (binary ? "" : "\n");
  }
  return out + "\n";
}

TEST_CASE("vtk_legacy: a file read in pieces gives what parsing it whole gives") {
  // The reader holds a 1 MB window of a file: every value, token and line that crosses a window
  // boundary, arrays skipped unread and files cut anywhere must come out as from memory.
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_pieces");
  for (const bool binary : {false, true}) {
    CAPTURE(binary);
    const std::string text = large_particle_file(binary ? 150000 : 60000, binary);
    REQUIRE(text.size() > 3u << 20);
    const fs::path path = dir / (std::string(binary ? "binary" : "ascii") + ".vtk");
    write_text(path, text);
    const ParticleSet whole = parse_particles(text, path);
    CHECK(whole.attributes.size() == 3);  // velocity, id, pressure (strings are skipped)
    check_same_particles(particle_format().read(path), whole);
    const ParticleSet positions = surfrec::io::read_particles(path, {.attributes = false});
    CHECK(same_bits(positions.positions, whole.positions));
    CHECK(positions.attributes.empty());
    // Cut anywhere: the same data or the same message as from memory.
    for (std::size_t size : {std::size_t{10}, std::size_t{1} << 20, (std::size_t{1} << 20) + 3, text.size() / 3,
                             text.size() / 2 + 1, text.size() - 9, text.size() - 1}) {
      CAPTURE(size);
      const fs::path cut = dir / "cut.vtk";
      write_text(cut, text.substr(0, size));
      const auto from_memory = outcome_of<ParticleSet>([&] { return parse_particles(text.substr(0, size), cut); });
      const auto from_file = outcome_of<ParticleSet>([&] { return particle_format().read(cut); });
      CHECK(from_file.ok == from_memory.ok);
      CHECK(from_file.error == from_memory.error);
      if (from_file.ok && from_memory.ok) check_same_particles(from_file.value, from_memory.value);
    }
  }
  // A mesh too: the shared frames' own meshes are small, so one of 300k triangles.
  TriangleMesh mesh;
  for (std::uint32_t i = 0; i < 100000; ++i) {
    const auto f = static_cast<float>(i);
    mesh.vertices.push_back({static_cast<float>(i % 311), static_cast<float>(i % 17) * 0.5f, f * 1e-4f});
    if (i >= 2) mesh.triangles.push_back({i - 2, i - 1, i});
  }
  for (const bool binary : {false, true}) {
    CAPTURE(binary);
    const fs::path path = dir / (std::string("mesh_") + (binary ? "binary" : "ascii") + ".vtk");
    mesh_format().write(mesh, path, {binary});
    check_same_mesh(mesh_format().read(path), parse_mesh(read_bytes(path), path));
  }
}

TEST_CASE("vtk_legacy: generated meshes in every layout") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_meshes");
  for (const bool binary : {false, true})
    for (const bool offsets_layout : {false, true})
      for (const bool unstructured : {false, true})
        for (const bool double_normals : {false, true}) {
          CAPTURE(binary);
          CAPTURE(offsets_layout);
          CAPTURE(unstructured);
          CAPTURE(double_normals);
          const std::string text = mesh_file(binary, offsets_layout, unstructured, double_normals);
          const TriangleMesh mesh = parse_mesh(text);
          CHECK(mesh.vertex_count() == 12);
          // Quads kept, other polygons fanned from their first point, strips with alternating
          // orientation.
          std::vector<std::array<std::uint32_t, 3>> expected;
          if (unstructured) {
            expected = {{0, 1, 2}, {5, 6, 7}, {5, 7, 8}, {5, 8, 9}, {0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {10, 11, 9}};
          } else {
            expected = {{0, 1, 2}, {5, 6, 7}, {5, 7, 8}, {5, 8, 9}, {3, 2, 1},
                        {0, 1, 2}, {2, 1, 3}, {4, 5, 6}, {6, 5, 7}, {6, 7, 8}};
          }
          CHECK(mesh.triangles == expected);
          CHECK(mesh.quads == std::vector<std::array<std::uint32_t, 4>>{{2, 3, 4, 5}});
          REQUIRE(mesh.normals.size() == 12);
          CHECK(mesh.normals[0] ==
                Vec3f{-1.0f, static_cast<float>(-1 + 1.0 / 7.0), static_cast<float>(-1 + 2.0 / 7.0)});
          REQUIRE(mesh.attributes.size() == 2);
          CHECK(mesh.attributes[0].name == "curvature");
          CHECK(mesh.attributes[1].name == "label");
          CHECK(mesh.attributes[1].components == 2);
          CHECK(mesh.attributes[1].ints[23] == 11);
          // As particles, the normals are an attribute like any other.
          CHECK(parse_particles(text).attributes.size() == 3);
#if SURFREC_TEST_WITH_VTK
          const fs::path path = dir / ("mesh_" + std::to_string(binary) + std::to_string(offsets_layout) +
                                       std::to_string(unstructured) + std::to_string(double_normals) + ".vtk");
          write_text(path, text);
          check_against_vtk(path, true);
#endif
        }
}

TEST_CASE("vtk_legacy: hand-written files agree with VTK") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_hand");
  const std::string h = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0 0 1 1 1\n";
  struct Case {
    const char* name;
    std::string text;
  };
  const std::vector<Case> cases = {
      {"lower_case",
       "# vtk DataFile Version 2.0\n\nascii\ndataset polydata\npoints 2 FLOAT\n0 0 0 1 1 1\n"
       "point_data 2\nscalars a FLOAT\nlookup_table default\n1 2\n"},
      {"plus_and_point", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n+1.5 .5\n"},
      {"tiny_and_subnormal", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1e-50 1e-42\n"
                                 "SCALARS b double\nLOOKUP_TABLE default\n1e300 -1e-320\n"},
      {"crlf",
       "# vtk DataFile Version 3.0\r\nt\r\nASCII\r\nDATASET POLYDATA\r\nPOINTS 2 float\r\n0 0 0 1 1 1\r\n"
       "POINT_DATA 2\r\nSCALARS a int 1\r\nLOOKUP_TABLE default\r\n1 2\r\n"},
      {"no_cells_double_points",
       "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n"
       "POINTS 2 double\n0.1 0.2 0.3 1e-7 1e7 3.14159265358979\n"},
      {"int_points", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 int\n1 2 3 -4 5 16777217\n"},
      {"color_out_of_range", h + "POINT_DATA 2\nCOLOR_SCALARS c 1\n1.5 -0.2\n"},
      {"duplicate_names", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 2\nSCALARS b float\n"
                              "LOOKUP_TABLE default\n3 4\nSCALARS a int\nLOOKUP_TABLE default\n5 6\n"},
      {"replaced_by_wide", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 2\nFIELD f 1\n"
                               "a 6 2 float\n1 2 3 4 5 6 1 2 3 4 5 6\n"},
      {"five_components", h + "POINT_DATA 2\nSCALARS s float 5\nLOOKUP_TABLE default\n1 2 3 4 5 6 7 8 9 10\n"},
      {"normals_from_field",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
       "0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\nPOINT_DATA 3\nFIELD f 2\n"
       "Normals 3 3 float\n0 0 1 0 0 1 0 0 1\nq 1 3 int\n1 2 3\n"},
      {"int_normals",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n"
       "POINT_DATA 1\nNORMALS n int\n0 0 1\nFIELD f 1\nNormals 3 1 float\n0 1 0\n"},
      {"two_normals",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n"
       "POINT_DATA 1\nNORMALS a float\n0 0 1\nNORMALS b double\n0 1 0\n"},
      {"lines_not_checked",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
       "0 0 0 1 0 0 0 1 0\nLINES 1 3\n2 0 9\nPOLYGONS 1 4\n3 0 1 2\n"},
      {"ug_without_types",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 float\n"
       "0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\n"},
      {"offsets_int",
       "# vtk DataFile Version 5.1\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
       "POLYGONS 2 3\nOFFSETS int\n0 3\nCONNECTIVITY int\n0 1 2\n"},
      {"lookup_and_metadata", h + "METADATA\nINFORMATION 0\n\nPOINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE mine\n1 2\n"
                                  "METADATA\nCOMPONENT_NAMES\nfoo\n\nLOOKUP_TABLE mine 2\n0 0 0 1 1 1 1 1\n"},
      {"string_lines", h + "POINT_DATA 2\nFIELD f 2\nnames 1 2 string\nhello world\nsecond line\nx 1 2 float\n1 2\n"},
      {"cell_data_first",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0 0 1 1 1\n"
       "VERTICES 2 4\n1 0\n1 1\nCELL_DATA 2\nSCALARS c float\nLOOKUP_TABLE default\n1 2\n"
       "POINT_DATA 2\nSCALARS p float\nLOOKUP_TABLE default\n3 4\n"},
      {"names_escaped", h + "POINT_DATA 2\nSCALARS my%20name float\nLOOKUP_TABLE default\n1 2\n"
                            "FIELD f 1\nx%41y 1 2 int\n3 4\n"},
      {"empty_mesh", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n"},
      // Rejected by both:
      {"nan_ascii", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\nnan inf\n"},
      {"overflow_float", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1e39 1\n"},
      {"point_data_count", h + "POINT_DATA 3\nSCALARS a float\nLOOKUP_TABLE default\n1 2 3\n"},
      {"field_tuples", h + "POINT_DATA 2\nFIELD f 1\nx 1 3 float\n1 2 3\n"},
      {"no_lookup_table", h + "POINT_DATA 2\nSCALARS s int\n1 2\n"},
      {"zero_components", h + "POINT_DATA 2\nSCALARS s float 0\nLOOKUP_TABLE default\n1 2\n"},
      {"trailing_word", h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 2\nfoo\n"},
      {"short_overflow", h + "POINT_DATA 2\nFIELD f 1\na 1 2 short\n40000 2\n"},
      {"int_as_float", h + "POINT_DATA 2\nSCALARS a int\nLOOKUP_TABLE default\n1.0 2\n"},
      {"too_big_for_int32", h + "POINT_DATA 2\nSCALARS id unsigned_int 1\nLOOKUP_TABLE default\n7 4000000000\n"},
      {"cell_data_count",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
       "0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\nCELL_DATA 2\nSCALARS c float\n"
       "LOOKUP_TABLE default\n1 2\n"},
      {"structured_grid",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 2 1 1\n"
       "POINTS 2 float\n0 0 0 1 1 1\n"},
      {"point_data_at_end", h + "POINT_DATA 2\n"},
      {"pixel_cells",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n"
       "0 0 0 1 0 0 0 1 0 1 1 0\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n8\n"},
      {"polygon_index",
       "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
       "POLYGONS 1 4\n3 0 1 7\n"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const fs::path path = dir / (std::string(c.name) + ".vtk");
    write_text(path, c.text);
    // Never anything but data or an IoError naming the file.
    const auto ours = outcome_of<ParticleSet>([&] { return particle_format().read(path); });
    if (!ours.ok) CHECK_MESSAGE(contains(ours.error, path.filename().string()), ours.error);
    const auto mesh = outcome_of<TriangleMesh>([&] { return mesh_format().read(path); });
    if (!mesh.ok) CHECK_MESSAGE(contains(mesh.error, path.filename().string()), mesh.error);
#if SURFREC_TEST_WITH_VTK
    check_against_vtk(path, true);
#endif
  }

  // A few results spelled out (they hold without VTK too).
  auto read = [&](const char* name) { return particle_format().read(dir / (std::string(name) + ".vtk")); };
  CHECK(read("tiny_and_subnormal").attribute("a")->floats == std::vector<float>{0.0f, 1e-42f});
  CHECK(read("tiny_and_subnormal").attribute("b")->floats[0] == std::numeric_limits<float>::infinity());
  CHECK(read("color_out_of_range").attribute("c")->ints == std::vector<std::int32_t>{127, 206});
  CHECK(read("duplicate_names").attributes.size() == 2);
  CHECK(read("duplicate_names").attributes[0].ints == std::vector<std::int32_t>{5, 6});
  CHECK(read("replaced_by_wide").attributes.empty());
  CHECK(read("names_escaped").attributes[0].name == "my name");
  CHECK(read("names_escaped").attributes[1].name == "xAy");
  CHECK(read("int_points").positions[1] == Vec3f{-4, 5, 16777216.0f});
  const TriangleMesh from_field = mesh_format().read(dir / "normals_from_field.vtk");
  CHECK(from_field.normals.size() == 3);
  REQUIRE(from_field.attributes.size() == 1);
  CHECK(from_field.attributes[0].name == "q");
  const TriangleMesh int_normals = mesh_format().read(dir / "int_normals.vtk");
  CHECK(int_normals.normals.empty());  // the active normals are integers: no normals, not "Normals" either
  CHECK(int_normals.attributes.size() == 2);
  const TriangleMesh two = mesh_format().read(dir / "two_normals.vtk");
  CHECK(two.normals == std::vector<Vec3f>{{0, 0, 1}});
  REQUIRE(two.attributes.size() == 1);
  CHECK(two.attributes[0].name == "b");
  CHECK(mesh_format().read(dir / "empty_mesh.vtk").vertices.empty());
}

namespace {
// Big-endian bytes of a 32-bit integer and of a float, for hand-made binary files.
std::string be32(std::uint32_t u) {
  std::string s;
  for (int k = 3; k >= 0; --k) s += static_cast<char>((u >> (8 * k)) & 0xff);
  return s;
}
std::string bef(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return be32(u);
}
}  // namespace

TEST_CASE("vtk_legacy: binary details (NaN, string arrays, missing newlines, 64-bit types)") {
  const std::string head =
      "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 1 float\n" + bef(1) + bef(2) + bef(3);
  // NaN is data (read_particles rejects NaN positions later, not the reader).
  const ParticleSet nan =
      parse_particles(head + "\nPOINT_DATA 1\nSCALARS s float\nLOOKUP_TABLE default\n" + be32(0x7fc00001u) + "\n");
  REQUIRE(nan.attributes.size() == 1);
  std::uint32_t bits;
  std::memcpy(&bits, nan.attributes[0].floats.data(), 4);
  CHECK(bits == 0x7fc00001u);
  // No newline between a binary block and the next keyword.
  const ParticleSet tight = parse_particles(head + "POINT_DATA 1\nSCALARS s float\nLOOKUP_TABLE default\n" + bef(5));
  CHECK(tight.attributes[0].floats == std::vector<float>{5});
  // String lengths with one- and two-byte prefixes.
  std::string strings;
  strings += static_cast<char>(0xC5);
  strings += "hello";
  strings += static_cast<char>(0xC0);
  strings +=
      "\x80\x03"
      "abc";
  const ParticleSet named = parse_particles(
      "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 3 float\n" + bef(1) + bef(2) + bef(3) + bef(4) +
      bef(5) + bef(6) + bef(7) + bef(8) + bef(9) + "\nPOINT_DATA 3\nFIELD f 2\nnames 1 3 string\n" + strings +
      "\nx 1 3 float\n" + bef(1) + bef(2) + bef(3) + "\n");
  REQUIRE(named.attributes.size() == 1);
  CHECK(named.attributes[0].floats == std::vector<float>{1, 2, 3});
  // vtkIdType is 32-bit in binary files, long is 64-bit.
  const ParticleSet ids = parse_particles(head + "\nPOINT_DATA 1\nGLOBAL_IDS g vtkIdType\n" + be32(7) +
                                          "\nFIELD f 1\nl 1 1 long\n" + be32(0) + be32(9) + "\n");
  REQUIRE(ids.attributes.size() == 2);
  CHECK(ids.attributes[0].ints == std::vector<std::int32_t>{7});
  CHECK(ids.attributes[1].ints == std::vector<std::int32_t>{9});
  // An unsigned 64-bit value beyond int64 is an error naming the array and point.
  const std::string message = io_error_of([&] {
    parse_particles(head + "\nPOINT_DATA 1\nFIELD f 1\nbig 1 1 vtktypeuint64\n" + be32(0xffffffffu) +
                    be32(0xffffffffu) + "\n");
  });
  CHECK(contains(message, "\"big\" holds 18446744073709551615 at point 0"));
}

TEST_CASE("vtk_legacy: a binary particle file's cells are skipped unread; a mesh still checks them") {
  const std::string points = "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 float\n" +
                             bef(1) + bef(2) + bef(3) + bef(4) + bef(5) + bef(6);
  // Two vertex cells whose counts are wrong (9 points each in a block of 4 integers), and cell
  // types out of range: nothing a particle reads, so a particle read goes past them.
  const std::string cells = "\nCELLS 2 4\n" + be32(9) + be32(0) + be32(9) + be32(1) + "\nCELL_TYPES 2\n" + be32(999) +
                            be32(999) + "\nPOINT_DATA 2\nSCALARS s float\nLOOKUP_TABLE default\n" + bef(7) + bef(8) + "\n";
  const ParticleSet read = parse_particles(points + cells);
  REQUIRE(read.positions.size() == 2);
  CHECK(read.positions[1] == Vec3f{4, 5, 6});
  REQUIRE(read.attributes.size() == 1);
  CHECK(read.attributes[0].floats[1] == 8.0f);
  CHECK_THROWS_AS(parse_mesh(points + cells), IoError);  // a mesh reads its cells, and they are wrong
}

TEST_CASE("vtk_legacy: meshes written by the legacy writer read back") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_roundtrip");
  TriangleMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  mesh.normals = mesh.vertices;
  Attribute curvature{"curvature", ScalarType::Float32, 1, {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 0.1f}, {}};
  Attribute label{"label", ScalarType::Int32, 2, {}, {0, -1, 1, -2, 2, -3, 3, -4, 4, -5, 5, 2147483647}};
  mesh.attributes = {curvature, label};
  for (const bool binary : {true, false}) {
    CAPTURE(binary);
    const fs::path path = dir / (binary ? "binary.vtk" : "ascii.vtk");
    surfrec::io::MeshWriteOptions options;
    options.binary = binary;
    mesh_format().write(mesh, path, options);
    const TriangleMesh back = mesh_format().read(path);
    CHECK(back.vertices == mesh.vertices);
    CHECK(back.triangles == mesh.triangles);
    CHECK(back.normals == mesh.normals);
    check_same_attributes(back.attributes, mesh.attributes);
    // The old writer factory still works on its own.
    const fs::path old = dir / (binary ? "old_binary.vtk" : "old_ascii.vtk");
    surfrec::io::detail::make_vtk_legacy_mesh_writer()->write(mesh, old, options);
    CHECK(read_bytes(old) == read_bytes(path));
#if SURFREC_TEST_WITH_VTK
    check_against_vtk(path, true);
#endif
  }
}

TEST_CASE("vtk_legacy: errors name the file and say what is wrong") {
  const std::string h = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0 0 1 1 1\n";
  auto particle_error = [](const std::string& text) { return io_error_of([&] { parse_particles(text, "bad.vtk"); }); };
  auto mesh_error = [](const std::string& text) { return io_error_of([&] { parse_mesh(text, "bad.vtk"); }); };

  SUBCASE("header") {
    CHECK(contains(particle_error("ply\n"), "does not start with \"# vtk DataFile\""));
    CHECK(contains(particle_error(""), "bad.vtk"));
    CHECK(contains(particle_error("# vtk DataFile Version 5.LINES 1\nt\nASCII\n"), "bad.vtk (line 1)"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\n"), "ends after its first line"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nTEXT\nDATASET POLYDATA\n"),
                   "line 3): the third line must be ASCII or BINARY"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nASCII\n"), "before its DATASET line"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nASCII\nPOINTS 1 float\n"),
                   "expected \"DATASET <type>\""));
    const std::string image =
        particle_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET structured_points\nDIMENSIONS 2 2 2\n");
    CHECK(contains(image, "line 4): legacy VTK dataset type \"STRUCTURED_POINTS\" is not supported"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"), "no POINTS block"));
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n"),
                   "contains no points"));
  }

  SUBCASE("huge counts are refused before allocating") {
    const std::string binary = "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\n";
    std::string tail(1048000, 'x');
    CHECK(contains(particle_error(binary + "POINTS 2000000000 float\n" + tail),
                   "POINTS claims 2000000000 points of float (24000000000 bytes) but only 1048000 bytes follow"));
    CHECK(contains(particle_error(binary + "POINTS 6148914691236517206 double\n"), "far more than any file holds"));
    CHECK(contains(particle_error(h + "POINTS 99999999999 double\n1 2 3\n"),
                   "POINTS claims 99999999999 points of double (299999999997 values) but only"));
    CHECK(contains(particle_error(h + "POLYGONS 5 4000000000\n3 0 1 2\n"), "claims 4000000000 integers"));
    CHECK(contains(particle_error(h + "POLYGONS 4000000000 3\nOFFSETS vtktypeint64\n0 3\n"),
                   "POLYGONS OFFSETS claims 4000000000 values of vtktypeint64"));
    CHECK(contains(
        particle_error(h + "POLYGONS 2 4000000000\nOFFSETS vtktypeint64\n0 4000000000\nCONNECTIVITY int\n0 1 2\n"),
        "POLYGONS CONNECTIVITY claims 4000000000 values of int"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nFIELD f 1\nx 3000000000 3000000000 float\n"),
                   "array \"x\" claims 9000000000000000000 values"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nFIELD f 1\nx 4294967296 4294967296 float\n"),
                   "far more than any file holds"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nLOOKUP_TABLE t 1000000000\n"), "claims 1000000000 colours"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nCOLOR_SCALARS c 1000000000\n"), "COLOR_SCALARS \"c\" claims"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nFIELD f 1\ns 1 900000000 string\n"), "900000000 strings"));
    CHECK(contains(particle_error(binary + "POINTS 1 float\n" + std::string(12, '\0') +
                                  "\nPOINT_DATA 1\nFIELD f 1\n"
                                  "s 1 1 string\n\x3f\xff\xff\xff\xff\xff\xff\xff\n"),
                   "string 0 of array \"s\" claims"));
  }

  SUBCASE("truncated blocks") {
    CHECK(contains(particle_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 100 float\n" +
                                  std::string("1 2 3\n") + std::string(700, ' ')),
                   "the file ends inside the POINTS block (expected 300 values, found 3)"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1\n\n\n\n"),
                   "the file ends inside array \"a\" (expected 2 values, found 1)"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\n"), "the data of that section is missing"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nFIELD f 2\nx 1 2 float\n1 2\n"), "after 1 of its 2 arrays"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a"), "the data type of SCALARS \"a\""));
    CHECK(contains(particle_error(h + "VERTICES 2 4\n1 0\n2 1\n\n\n\n"),
                   "has cell 1 with 2 points, more than the block holds"));
    CHECK(contains(particle_error(h + "VERTICES 2 5\n1 0\n1 1\n0\n"), "holds more than its 2 cells"));
    CHECK(contains(particle_error(h + "VERTICES 3 4\n1 0\n1 1\n"), "holds 2 cells in its 4 integers, not 3"));
    CHECK(contains(particle_error(h + "VERTICES 3 2\nOFFSETS vtktypeint64\n0 1 3\nCONNECTIVITY vtktypeint64\n0 1\n"),
                   "has offset 3 at 2"));
    CHECK(contains(particle_error(h + "VERTICES 3 2\nOFFSETS vtktypeint64\n0 1 1\nCONNECTIVITY vtktypeint64\n0 1\n"),
                   "has a last offset of 1, not 2"));
    CHECK(contains(particle_error(h + "VERTICES 2 1\nOFFSETS vtktypeint64\n0 1\nPOINT_DATA 2\n"),
                   "instead of CONNECTIVITY"));
  }

  SUBCASE("bad keywords, types and values") {
    const std::string unknown_type = particle_error(h + "POINT_DATA 2\nSCALARS a flaot\nLOOKUP_TABLE default\n1 2\n");
    CHECK(contains(unknown_type,
                   "bad.vtk (line 8): unknown data type \"flaot\" for SCALARS \"a\" (expected one of "
                   "unsigned_char, char"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a bit\nLOOKUP_TABLE default\n1 0\n"),
                   "uses the data type \"bit\", which is not supported"));
    CHECK(contains(particle_error(h + "POINTS 1 string\n"), "POINTS cannot hold strings"));
    CHECK(contains(particle_error(h + "POLYGONS 2 3\nOFFSETS float\n"), "OFFSETS of POLYGONS must be integers"));
    CHECK(contains(particle_error(h + "CELLS 1 2\n1 0\n"), "unknown keyword \"CELLS\" in the POLYDATA geometry"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nPOINTS 1 float\n0 0 0\n"),
                   "unknown keyword \"POINTS\" in a data section"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 x\n"),
                   "line 10): expected a number in array \"a\" (value 2), found \"x\""));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 NaN\n"),
                   "NaN and infinity cannot be read from ASCII legacy VTK files"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a unsigned_char\nLOOKUP_TABLE default\n1 -1\n"),
                   "the value \"-1\" in array \"a\" is out of range for unsigned_char"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a int\nLOOKUP_TABLE default\n1 99999999999999999999\n"),
                   "out of range for int"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float\nLOOKUP_TABLE default\n1 1e39\n"),
                   "too large for float"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float x\nLOOKUP_TABLE default\n1 2\n"),
                   "malformed component count \"x\""));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS a float\n1 2\n"),
                   "must be followed by \"LOOKUP_TABLE <name>\""));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nTEXTURE_COORDINATES t 4 float\n"), "has dimension 4"));
    CHECK(contains(particle_error(h + "POINT_DATA -2\n"), "a non-negative integer"));
    CHECK(contains(particle_error(h + "POINT_DATA 3\n"), "POINT_DATA declares 3 values but there are 2 points"));
    CHECK(contains(particle_error(h + "CELL_DATA 1\n"), "CELL_DATA declares 1 values but there are 0 cells"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nSCALARS id unsigned_int 1\nLOOKUP_TABLE default\n7 4000000000\n"),
                   "point array \"id\" holds 4000000000 at point 1, which does not fit a 32-bit signed integer"));
    CHECK(contains(particle_error(h + "POINT_DATA 2\nFIELD f 1\nx 1 3 float\n1 2 3\n"),
                   "point array \"x\" has 3 values but there are 2 points"));
  }

  SUBCASE("mesh problems") {
    std::string points = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 100 float\n";
    for (int i = 0; i < 100; ++i) points += "0 0 0\n";
    std::string polygons = "POLYGONS 13 52\n";
    for (int c = 0; c < 12; ++c) polygons += "3 0 1 2\n";
    polygons += "3 0 900 2\n";
    CHECK(
        contains(mesh_error(points + polygons), "bad.vtk: cell 12 refers to point 900 but there are only 100 points"));
    CHECK(contains(mesh_error(points + "TRIANGLE_STRIPS 1 4\n3 0 1 -1\n"), "cell 0 refers to point -1"));
    const std::string ug =
        "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n"
        "0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 2 9\n4 0 1 2 3\n3 0 1 2\nCELL_TYPES 2\n10\n5\n";
    CHECK(contains(mesh_error(ug), "holds 1 cells that are neither surface polygons, lines nor vertices"));
    CHECK(parse_particles(ug).size() == 4);  // particles ignore the cells
    CHECK(contains(mesh_error("# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 float\n"
                              "0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 2\n5\n5\n"),
                   "CELL_TYPES lists 2 types but CELLS holds 1 cells"));
    CHECK(contains(mesh_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n"
                              "0 0 0 1 0 0 0 1 0\nPOINT_DATA 3\nFIELD f 1\nNormals 3 2 float\n0 0 1 0 0 1\n"),
                   "the normals array has 2 values but there are 3 points"));
  }

  SUBCASE("missing files, folders and a FIELD cut before POINTS") {
    const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_missing");
    const std::string missing = io_error_of([&] { particle_format().read(dir / "no_such_file.vtk"); });
    CHECK(contains(missing, "no_such_file.vtk"));
    fs::create_directories(dir / "folder.vtk");
    CHECK(contains(io_error_of([&] { mesh_format().read(dir / "folder.vtk"); }), "folder.vtk"));
    // VTK 9.1's legacy reader crashes on this one.
    CHECK(contains(
        particle_error("# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nFIELD FieldData 2\nT"),
        "the number of components of FIELD array \"T\""));
  }

  SUBCASE("binary errors give byte offsets") {
    const std::string binary = "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 2 float\n";
    const std::string message = particle_error(binary + std::string(20, '\0'));
    CHECK(contains(message, "bad.vtk (byte 68): POINTS claims 2 points of float (24 bytes) but only 20 bytes follow"));
  }
}

#if SURFREC_TEST_WITH_VTK && defined(__unix__)
#define SURFREC_TEST_FORK_VTK 1
/// Whether VTK reads `path` (and what), asked in a child process because VTK's legacy reader
/// crashes on some truncated files (e.g. one cut inside a FIELD block before POINTS).
struct VtkVerdict {
  bool crashed = false;
  bool ok = false;
};
VtkVerdict vtk_verdict(const fs::path& path) {
  std::fflush(nullptr);
  const pid_t child = fork();
  if (child == 0) {
    for (int s : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL}) std::signal(s, SIG_DFL);  // not doctest's handlers
    try {
      surfrec::io::detail::read_particles_with_vtk(path);
      _exit(0);
    } catch (...) {
      _exit(1);
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  return {!WIFEXITED(status), WIFEXITED(status) && WEXITSTATUS(status) == 0};
}
#endif

/// Every `step`-th prefix of `text` either parses or throws an IoError naming the file. Where VTK
/// is available, the prefixes we read and a sample of the others are also read by VTK (in a child
/// process); where both read a prefix, the data must be the same.
void check_prefixes(const std::string& text, const fs::path& dir, const std::string& label, std::size_t step) {
  std::size_t ours_read = 0, asked = 0, both = 0, only_vtk = 0, only_ours = 0, vtk_crashed = 0;
  const fs::path name = dir / (label + ".vtk");
  for (std::size_t size = 0; size < text.size(); size += step) {
    CAPTURE(size);
    const std::string cut = text.substr(0, size);
    const auto ours = outcome_of<ParticleSet>([&] { return parse_particles(cut, name); });
    const auto mesh = outcome_of<TriangleMesh>([&] { return parse_mesh(cut, name); });
    if (!ours.ok) CHECK_MESSAGE(contains(ours.error, label), ours.error);
    if (!mesh.ok) CHECK_MESSAGE(contains(mesh.error, label), mesh.error);
    if (ours.ok) ++ours_read;
#ifdef SURFREC_TEST_FORK_VTK
    // Each question costs a process and VTK's start: ask about a sample, one in 5 of the prefixes
    // we read and one in 61 of the others (the sanitizer builds fork slowly).
    if ((size / step) % (ours.ok ? 5 : 61) != 0) continue;
    ++asked;
    write_text(name, cut);
    const VtkVerdict vtk = vtk_verdict(name);
    vtk_crashed += vtk.crashed ? 1 : 0;
    if (vtk.ok && ours.ok) {
      ++both;
      check_same_particles(ours.value, surfrec::io::detail::read_particles_with_vtk(name));
    }
    only_vtk += vtk.ok && !ours.ok ? 1 : 0;
    only_ours += !vtk.ok && ours.ok ? 1 : 0;
#endif
  }
  MESSAGE(label << ": " << (text.size() + step - 1) / step << " prefixes, " << ours_read
                << " read by us; VTK, asked about " << asked << ": read " << both
                << " of those with equal data, refused " << only_ours << ", crashed on " << vtk_crashed << ", read "
                << only_vtk << " that we refuse");
}

TEST_CASE("vtk_legacy: truncated files") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_cut");
  for (const bool binary : {false, true})
    for (const bool offsets_layout : {false, true}) {
      const std::string label = std::string("cut_") + (binary ? "binary" : "ascii") + (offsets_layout ? "_51" : "_42");
      check_prefixes(particle_file(binary, offsets_layout, true), dir, label, 1);
      check_prefixes(mesh_file(binary, offsets_layout, false, false), dir, label + "_mesh", 1);
    }

  const auto data = surfrec::test::require_shared_data("vtk_legacy truncated frames");
  if (!data) return;
  const std::string frame = read_bytes(*data / "sph/damsmall/vtk/ParticleData_Fluid_3.vtk");
  REQUIRE(frame.size() == 1188275);
  // In the POINTS block, in CELLS, in CELL_TYPES, in the id SCALARS, in the FIELD arrays, one byte short.
  for (const std::size_t size : {100u, 150000u, 400000u, 600000u, 700000u, 900000u, 1100000u, 1188273u}) {
    CAPTURE(size);
    const std::string message = io_error_of([&] { parse_particles(frame.substr(0, size), "cut_frame.vtk"); });
    CHECK(contains(message, "cut_frame.vtk"));
  }
  CHECK(contains(io_error_of([&] { parse_particles(frame.substr(0, 700000), "f.vtk"); }),
                 "f.vtk (byte 648209): array \"id\" claims 27000 values of unsigned_int (108000 bytes) but only 51791 "
                 "bytes follow"));
  // Cut at the start of each line in the text parts, and anywhere in between.
  std::size_t cuts = 0;
  for (std::size_t size = 0; size < frame.size(); size += 4999) {
    CAPTURE(size);
    const auto ours = outcome_of<ParticleSet>([&] { return parse_particles(frame.substr(0, size), "cut_frame.vtk"); });
    if (!ours.ok) CHECK(contains(ours.error, "cut_frame.vtk"));
    ++cuts;
  }
  CHECK(cuts > 200);
}

TEST_CASE("vtk_legacy: corrupted bytes never crash") {
  // A small in-process fuzz run (libFuzzer does the long one): random byte changes, insertions and
  // deletions in files of every layout must give data or an IoError, nothing else.
  std::mt19937_64 random(20240611);
  std::vector<std::string> seeds;
  for (const bool binary : {false, true})
    for (const bool offsets_layout : {false, true}) {
      seeds.push_back(particle_file(binary, offsets_layout, !offsets_layout));
      seeds.push_back(mesh_file(binary, offsets_layout, offsets_layout, binary));
    }
  const std::string digits = "0123456789 \n-.eE%";
  std::size_t runs = 0, ok = 0;
  for (int iteration = 0; iteration < 6000; ++iteration) {
    std::string bytes = seeds[static_cast<std::size_t>(iteration) % seeds.size()];
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits && !bytes.empty(); ++e) {
      const std::size_t at = random() % bytes.size();
      switch (random() % 5) {
        case 0:
          bytes[at] = static_cast<char>(random() & 0xff);
          break;
        case 1:
          bytes[at] = digits[random() % digits.size()];
          break;
        case 2:
          bytes.insert(at, 1, digits[random() % digits.size()]);
          break;
        case 3:
          bytes.erase(at, 1 + random() % 8);
          break;
        default:
          bytes.insert(at, std::to_string(random() % 5000000000ull));
          break;
      }
    }
    ++runs;
    try {
      parse_particles(bytes);
      ++ok;
    } catch (const IoError&) {
    }
    try {
      parse_mesh(bytes);
    } catch (const IoError&) {
    }
  }
  MESSAGE(runs << " corrupted files, " << ok << " still read as particles");
  CHECK(runs == 6000);
}

}  // namespace
