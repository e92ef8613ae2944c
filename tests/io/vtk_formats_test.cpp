// Tests of the VTK IO adapter: legacy .vtk and XML .vtu/.vtp particles, .vtk/.vtp meshes, errors.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>
#define SURFREC_TEST_CAN_CAPTURE_STDERR 1
#endif

#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/io/vtk_formats.hpp"
#include "surfrec/io/vtk_reference_reader.hpp"

namespace {

namespace fs = std::filesystem;
using surfrec::Attribute;
using surfrec::IoError;
using surfrec::ParticleSet;
using surfrec::ScalarType;
using surfrec::TriangleMesh;
using surfrec::Vec3f;

/// The process-wide registries, with the VTK formats added once.
void ensure_registered() {
  static const bool done = [] {
    surfrec::io::register_vtk_formats(surfrec::io::particle_formats(), surfrec::io::mesh_formats());
    return true;
  }();
  (void)done;
}

/// Registries holding nothing but the VTK formats, so a test is sure to exercise them.
struct VtkOnly {
  surfrec::io::ParticleFormatRegistry particles;
  surfrec::io::MeshFormatRegistry meshes;
  VtkOnly() { surfrec::io::register_vtk_formats(particles, meshes); }
  const surfrec::io::ParticleFormat& particle(const char* name) const {
    const auto* f = particles.find(name);
    REQUIRE(f != nullptr);
    return *f;
  }
};

const VtkOnly& vtk_only() {
  static const VtkOnly registries;
  return registries;
}

ParticleSet read_legacy(const fs::path& path) { return vtk_only().particle("vtk").read(path); }
ParticleSet read_xml(const fs::path& path) { return vtk_only().particle("vtk_xml").read(path); }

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

/// The point count a file's header declares: "POINTS n" (legacy) or NumberOfPoints="n" (XML).
std::uint64_t declared_points(const fs::path& path) {
  const std::string head = read_bytes(path).substr(0, 4096);
  std::smatch m;
  if (std::regex_search(head, m, std::regex("\nPOINTS ([0-9]+) ")) ||
      std::regex_search(head, m, std::regex("NumberOfPoints=\"([0-9]+)\"")))
    return std::stoull(m[1].str());
  FAIL("no point count in the header of " << path);
  return 0;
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

/// Collects what is written to stderr (file descriptor 2) while it lives.
class StderrCapture {
 public:
#ifdef SURFREC_TEST_CAN_CAPTURE_STDERR
  explicit StderrCapture(const fs::path& file) : file_(file) {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    ::close(fd);
  }
  std::string finish() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
      saved_ = -1;
    }
    return read_bytes(file_);
  }
  ~StderrCapture() { finish(); }

 private:
  fs::path file_;
  int saved_ = -1;
#else
  explicit StderrCapture(const fs::path&) {}
  std::string finish() { return {}; }
#endif
};

const Attribute& require_attribute(const std::vector<Attribute>& attributes, const std::string& name,
                                   ScalarType type, int components, std::size_t points) {
  const auto it = std::find_if(attributes.begin(), attributes.end(), [&](const Attribute& a) { return a.name == name; });
  REQUIRE_MESSAGE(it != attributes.end(), "attribute " << name << " is missing");
  CHECK(it->type == type);
  CHECK(it->components == components);
  CHECK(it->size() == points);
  return *it;
}

// ---------------------------------------------------------------------------------------------

TEST_CASE("vtk: sniffing and registration") {
  const auto& legacy = vtk_only().particle("vtk");
  const auto& xml = vtk_only().particle("vtk_xml");
  CHECK(legacy.sniff("# vtk DataFile Version 4.1\nx\nBINARY\n"));
  CHECK_FALSE(legacy.sniff("<?xml version=\"1.0\"?>"));
  CHECK_FALSE(legacy.sniff("ply\nformat ascii 1.0\n"));
  CHECK(xml.sniff("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">"));
  CHECK(xml.sniff("<VTKFile header_type=\"UInt64\" type='PolyData'>"));
  CHECK_FALSE(xml.sniff("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" header_type=\"UInt64\">"));
  CHECK_FALSE(xml.sniff("<?xml version=\"1.0\"?>\n<svg>"));
  CHECK_FALSE(xml.sniff("# vtk DataFile Version 4.1\n"));

  // Registering twice adds nothing.
  surfrec::io::ParticleFormatRegistry particles;
  surfrec::io::MeshFormatRegistry meshes;
  surfrec::io::register_vtk_formats(particles, meshes);
  surfrec::io::register_vtk_formats(particles, meshes);
  CHECK(particles.names() == std::vector<std::string>{"vtk", "vtk_xml"});
  CHECK(meshes.names().size() == 2);
  CHECK(meshes.for_path("a.vtk", false).name() == "vtk_mesh");
  CHECK(meshes.for_path("a.vtp", false).name() == "vtk_mesh");
  CHECK(meshes.for_path("a.vtp", true).name() == "vtp");
  CHECK_THROWS_AS((void)meshes.for_path("a.vtk", true), IoError);  // writing .vtk is the core's job

  // In the process-wide registries the core's own VTK formats come first: these VTK-backed ones
  // add nothing there.
  ensure_registered();
  CHECK(surfrec::io::mesh_formats().for_path("a.vtk", true).name() == "vtk");
  CHECK(surfrec::io::mesh_formats().for_path("a.vtk", false).name() == "vtk");
  CHECK(surfrec::io::mesh_formats().for_path("a.vtp", true).name() == "vtp");
  CHECK(surfrec::io::mesh_formats().for_path("a.vtp", false).name() == "vtp_reader");
}

TEST_CASE("vtk: every damsmall frame reads 27,000 particles with id, velocity and density") {
  const auto data = surfrec::test::require_shared_data("vtk damsmall frames");
  if (!data) return;
  for (int k = 1; k <= 20; ++k) {
    const fs::path path = *data / "sph/damsmall/vtk" / ("ParticleData_Fluid_" + std::to_string(k) + ".vtk");
    CAPTURE(path);
    const ParticleSet set = read_legacy(path);
    REQUIRE(set.size() == 27000);
    CHECK(set.attributes.size() == 3);
    const Attribute& id = require_attribute(set.attributes, "id", ScalarType::Int32, 1, 27000);
    require_attribute(set.attributes, "velocity", ScalarType::Float32, 3, 27000);
    const Attribute& density = require_attribute(set.attributes, "density", ScalarType::Float32, 1, 27000);
    std::vector<std::int32_t> ids = id.ints;
    std::sort(ids.begin(), ids.end());
    bool ids_are_0_to_26999 = true;
    for (std::size_t i = 0; i < ids.size(); ++i) ids_are_0_to_26999 = ids_are_0_to_26999 && ids[i] == static_cast<std::int32_t>(i);
    CHECK(ids_are_0_to_26999);
    for (const Vec3f& p : set.positions) {
      if (!(p.x >= -2.01f && p.x <= 2.01f && p.y >= -0.01f && p.y <= 3.01f && p.z >= -0.76f && p.z <= 0.76f)) {
        FAIL_CHECK("particle outside the tank: " << p.x << " " << p.y << " " << p.z);
        break;
      }
    }
    if (k == 1) {
      // SOURCE.txt: frame 1 bbox (-1.918 0.082 -0.468)..(-0.990 1.010 0.460), density 485..800.
      Vec3f lo{1e9f, 1e9f, 1e9f}, hi{-1e9f, -1e9f, -1e9f};
      for (const Vec3f& p : set.positions)
        for (int c = 0; c < 3; ++c) {
          lo[c] = std::min(lo[c], p[c]);
          hi[c] = std::max(hi[c], p[c]);
        }
      CHECK(lo.x == doctest::Approx(-1.918).epsilon(1e-3));
      CHECK(lo.y == doctest::Approx(0.082).epsilon(1e-2));
      CHECK(hi.x == doctest::Approx(-0.990).epsilon(1e-3));
      CHECK(hi.z == doctest::Approx(0.460).epsilon(1e-3));
      const auto [dmin, dmax] = std::minmax_element(density.floats.begin(), density.floats.end());
      CHECK(*dmin >= 480.0f);
      CHECK(*dmax <= 805.0f);
    }
  }
}

TEST_CASE("vtk: every damsmall frame agrees bit for bit with its .bgeo twin (positions, order, attributes)") {
  const auto data = surfrec::test::require_shared_data("vtk vs bgeo");
  if (!data) return;
  ensure_registered();
  for (int frame = 1; frame <= 20; ++frame) {
    CAPTURE(frame);
    const std::string name = "ParticleData_Fluid_" + std::to_string(frame);
    const ParticleSet vtk = surfrec::io::read_particles(*data / "sph/damsmall/vtk" / (name + ".vtk"));
    const ParticleSet bgeo = surfrec::io::read_particles(*data / "sph/damsmall/bgeo" / (name + ".bgeo"));
    REQUIRE(vtk.size() == 27000);
    REQUIRE(bgeo.size() == vtk.size());
    CHECK(vtk.positions == bgeo.positions);
    for (const char* attribute : {"id", "velocity", "density"}) {
      CAPTURE(attribute);
      const Attribute* v = vtk.attribute(attribute);
      const Attribute* b = bgeo.attribute(attribute);
      REQUIRE(v != nullptr);
      REQUIRE(b != nullptr);
      CHECK(v->components == b->components);
      CHECK(v->ints == b->ints);
      CHECK(v->floats == b->floats);
    }
  }
}

TEST_CASE("vtk: splashsurf legacy and XML files read with their particle counts") {
  const auto data = surfrec::test::require_shared_data("vtk splashsurf files");
  if (!data) return;
  ensure_registered();
  int files = 0;
  for (const auto& entry : fs::directory_iterator(*data / "splashsurf")) {
    const fs::path path = entry.path();
    const std::string ext = path.extension().string();
    if (ext != ".vtk" && ext != ".vtu") continue;
    CAPTURE(path);
    ++files;
    const ParticleSet set = ext == ".vtk" ? read_legacy(path) : read_xml(path);
    CHECK(set.size() > 0);
    CHECK(set.size() == declared_points(path));
    std::smatch m;
    const std::string name = path.filename().string();
    if (std::regex_search(name, m, std::regex("_([0-9]+)_particles"))) {
      std::size_t expected = std::stoul(m[1].str());
      // LICENSE-NOTE.txt: "name says 7705; the file has 7706".
      if (name == "bunny_frame_14_7705_particles.vtk") expected = 7706;
      CHECK(set.size() == expected);
    }
    if (ext == ".vtk") {
      require_attribute(set.attributes, "id", ScalarType::Int32, 1, set.size());
    } else {
      require_attribute(set.attributes, "velocity", ScalarType::Float32, 3, 250);
      require_attribute(set.attributes, "pressure", ScalarType::Float32, 1, 250);
      require_attribute(set.attributes, "density", ScalarType::Float32, 1, 250);
      const Attribute& index = require_attribute(set.attributes, "index", ScalarType::Int32, 1, 250);
      CHECK(*std::min_element(index.ints.begin(), index.ints.end()) == 1);
      CHECK(*std::max_element(index.ints.begin(), index.ints.end()) == 250);
    }
    // Detection through the process-wide registry picks the same reader.
    CHECK(surfrec::io::read_particles(path).positions == set.positions);
  }
  CHECK(files == 9);

  // The raw-appended and the base64 VTU hold the same particles.
  const ParticleSet raw = read_xml(*data / "splashsurf/fluid_250_particles.vtu");
  const ParticleSet encoded = read_xml(*data / "splashsurf/fluid_encoded_250_particles.vtu");
  CHECK(raw.positions == encoded.positions);
  CHECK(raw.attribute("density")->floats == encoded.attribute("density")->floats);
}

TEST_CASE("vtk: hand-written ASCII legacy and XML files") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_ascii");

  SUBCASE("UNSTRUCTURED_GRID with the old CELLS layout, two SCALARS sections") {
    const fs::path path = dir / "old_cells.vtk";
    write_text(path,
               "# vtk DataFile Version 3.0\nthree particles\nASCII\nDATASET UNSTRUCTURED_GRID\n"
               "POINTS 3 double\n0 0 0\n1.5 0 0\n0 2.5 -1\n"
               "CELLS 3 6\n1 0\n1 1\n1 2\nCELL_TYPES 3\n1\n1\n1\n"
               "POINT_DATA 3\nSCALARS id unsigned_int 1\nLOOKUP_TABLE default\n7 8 4000000000\n");
    // 4,000,000,000 does not fit an Int32: an error naming the array.
    const std::string message = io_error_of([&] { read_legacy(path); });
    CHECK(message.find("old_cells.vtk") != std::string::npos);
    CHECK(message.find("\"id\"") != std::string::npos);

    write_text(path,
               "# vtk DataFile Version 3.0\nthree particles\nASCII\nDATASET UNSTRUCTURED_GRID\n"
               "POINTS 3 double\n0 0 0\n1.5 0 0\n0 2.5 -1\n"
               "CELLS 3 6\n1 0\n1 1\n1 2\nCELL_TYPES 3\n1\n1\n1\n"
               "POINT_DATA 3\nSCALARS id unsigned_int 1\nLOOKUP_TABLE default\n7 8 9\n"
               "SCALARS mass float 1\nLOOKUP_TABLE default\n0.5 0.25 0.125\n");
    const ParticleSet set = read_legacy(path);
    REQUIRE(set.size() == 3);
    CHECK(set.positions[1] == Vec3f{1.5f, 0, 0});
    CHECK(set.positions[2] == Vec3f{0, 2.5f, -1});
    CHECK(require_attribute(set.attributes, "id", ScalarType::Int32, 1, 3).ints == std::vector<std::int32_t>{7, 8, 9});
    CHECK(require_attribute(set.attributes, "mass", ScalarType::Float32, 1, 3).floats ==
          std::vector<float>{0.5f, 0.25f, 0.125f});

    // A non-ASCII file name reaches VTK intact.
    const fs::path unicode = dir / fs::path(u8"partikel_\u00e4\u00df.vtk");
    fs::copy_file(path, unicode);
    CHECK(read_legacy(unicode).positions == set.positions);
  }

  SUBCASE("POLYDATA with VERTICES, VECTORS and a FIELD block") {
    const fs::path path = dir / "polydata.vtk";
    write_text(path,
               "# vtk DataFile Version 2.0\npolydata particles\nASCII\nDATASET POLYDATA\n"
               "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
               "VERTICES 4 8\n1 0\n1 1\n1 2\n1 3\n"
               "POINT_DATA 4\nVECTORS velocity float\n1 2 3 4 5 6 7 8 9 10 11 12\n"
               "FIELD FieldData 3\n"
               "phase 1 4 int\n-1 0 1 2\n"
               "rgba 4 4 float\n0 0 0 1 0 0 1 1 0 1 0 1 1 0 0 1\n"
               "stress 6 4 float\n1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\n");
    const ParticleSet set = read_legacy(path);
    REQUIRE(set.size() == 4);
    CHECK(set.positions[3] == Vec3f{0, 0, 1});
    const Attribute& v = require_attribute(set.attributes, "velocity", ScalarType::Float32, 3, 4);
    CHECK(v.value(3, 2) == 12.0);
    CHECK(require_attribute(set.attributes, "phase", ScalarType::Int32, 1, 4).ints ==
          std::vector<std::int32_t>{-1, 0, 1, 2});
    CHECK(require_attribute(set.attributes, "rgba", ScalarType::Float32, 4, 4).value(1, 2) == 1.0);
    CHECK(set.attribute("stress") == nullptr);  // 6 components: skipped
  }

  SUBCASE("5.1 layout with OFFSETS and CONNECTIVITY") {
    const fs::path path = dir / "offsets.vtk";
    write_text(path,
               "# vtk DataFile Version 5.1\nvtk output\nASCII\nDATASET UNSTRUCTURED_GRID\n"
               "POINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
               "CELLS 4 3\nOFFSETS vtktypeint64\n0 1 2 3\nCONNECTIVITY vtktypeint64\n0 1 2\n"
               "CELL_TYPES 3\n1\n1\n1\n"
               "POINT_DATA 3\nSCALARS temperature double 1\nLOOKUP_TABLE default\n300 301.5 302\n");
    const ParticleSet set = read_legacy(path);
    REQUIRE(set.size() == 3);
    CHECK(set.positions[2] == Vec3f{0, 1, 0});
    CHECK(require_attribute(set.attributes, "temperature", ScalarType::Float32, 1, 3).floats ==
          std::vector<float>{300.0f, 301.5f, 302.0f});
  }

  SUBCASE("XML PolyData, ASCII arrays") {
    const fs::path path = dir / "points.vtp";
    write_text(path,
               "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
               "<PolyData><Piece NumberOfPoints=\"3\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
               "NumberOfPolys=\"0\">\n"
               "<PointData><DataArray type=\"UInt64\" Name=\"id\" format=\"ascii\">5 6 7</DataArray>"
               "<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"2\" format=\"ascii\">1 2 3 4 5 6"
               "</DataArray></PointData>\n"
               "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0"
               "</DataArray></Points>\n</Piece></PolyData>\n</VTKFile>\n");
    const ParticleSet set = read_xml(path);
    REQUIRE(set.size() == 3);
    CHECK(set.positions[1] == Vec3f{1, 0, 0});
    CHECK(require_attribute(set.attributes, "id", ScalarType::Int32, 1, 3).ints == std::vector<std::int32_t>{5, 6, 7});
    CHECK(require_attribute(set.attributes, "velocity", ScalarType::Float32, 2, 3).value(2, 1) == 6.0);
  }

  SUBCASE("zero points is an error") {
    const fs::path path = dir / "empty.vtk";
    write_text(path, "# vtk DataFile Version 3.0\nnothing\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n");
    const std::string message = io_error_of([&] { read_legacy(path); });
    CHECK(message.find("empty.vtk") != std::string::npos);
    CHECK(message.find("no points") != std::string::npos);
  }

  SUBCASE("an unsupported dataset type is an error") {
    const fs::path path = dir / "image.vtk";
    write_text(path, "# vtk DataFile Version 3.0\nimage\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n");
    CHECK(io_error_of([&] { read_legacy(path); }).find("STRUCTURED_POINTS") != std::string::npos);
  }
}

TEST_CASE("vtk: truncated, corrupted, missing and directory inputs are IoErrors naming the file") {
  const auto data = surfrec::test::require_shared_data("vtk broken inputs");
  if (!data) return;
  ensure_registered();
  const fs::path dir = surfrec::test::scratch_dir("vtk_broken");
  const std::string frame = read_bytes(*data / "sph/damsmall/vtk/ParticleData_Fluid_3.vtk");
  REQUIRE(frame.size() == 1188275);
  StderrCapture stderr_capture(dir / "stderr.txt");

  SUBCASE("cut to half its size") {
    const fs::path path = dir / "half_frame.vtk";
    write_text(path, frame.substr(0, frame.size() / 2));
    const std::string direct = io_error_of([&] { read_legacy(path); });
    CHECK(direct.find("half_frame.vtk") != std::string::npos);
    const std::string detected = io_error_of([&] { surfrec::io::read_particles(path); });
    CHECK(detected.find("half_frame.vtk") != std::string::npos);
  }

  SUBCASE("cut anywhere") {
    // In the POINTS block, in CELLS, in CELL_TYPES, in the id SCALARS, in the velocity and
    // density FIELD arrays, one byte short.
    for (const std::size_t size : {100u, 150000u, 400000u, 600000u, 700000u, 900000u, 1100000u, 1188273u}) {
      CAPTURE(size);
      const fs::path path = dir / ("cut_" + std::to_string(size) + ".vtk");
      write_text(path, frame.substr(0, size));
      CHECK(io_error_of([&] { read_legacy(path); }).find(path.filename().string()) != std::string::npos);
    }
  }

  SUBCASE("magic overwritten") {
    const fs::path path = dir / "bad_magic.vtk";
    std::string bytes = frame;
    bytes.replace(0, 5, "XXXXX");
    write_text(path, bytes);
    const std::string direct = io_error_of([&] { read_legacy(path); });
    CHECK(direct.find("bad_magic.vtk") != std::string::npos);
    CHECK(direct.find("# vtk DataFile") != std::string::npos);
    CHECK(io_error_of([&] { surfrec::io::read_particles(path); }).find("bad_magic.vtk") != std::string::npos);
  }

  SUBCASE("a header declaring more points than the file holds") {
    // A header declaring more points than the file holds is caught before VTK allocates.
    const fs::path path = dir / "huge.vtk";
    std::string bytes = frame;
    const std::size_t at = bytes.find("POINTS 27000 float");
    REQUIRE(at != std::string::npos);
    bytes.replace(at, 18, "POINTS 99999999999 float");
    write_text(path, bytes);
    const std::string message = io_error_of([&] { read_legacy(path); });
    CHECK(message.find("huge.vtk") != std::string::npos);
    CHECK(message.find("truncated") != std::string::npos);
  }

  SUBCASE("truncated and corrupted XML") {
    const std::string vtu = read_bytes(*data / "splashsurf/fluid_250_particles.vtu");
    const std::string encoded = read_bytes(*data / "splashsurf/fluid_encoded_250_particles.vtu");
    for (const double fraction : {0.1, 0.5, 0.9, 0.999}) {
      CAPTURE(fraction);
      const fs::path a = dir / "half_raw.vtu";
      write_text(a, vtu.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(vtu.size()))));
      CHECK(io_error_of([&] { read_xml(a); }).find("half_raw.vtu") != std::string::npos);
      const fs::path b = dir / "half_encoded.vtu";
      write_text(b, encoded.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(encoded.size()))));
      CHECK(io_error_of([&] { read_xml(b); }).find("half_encoded.vtu") != std::string::npos);
    }
    const fs::path c = dir / "not_vtk.vtu";
    write_text(c, "<?xml version=\"1.0\"?>\n<html></html>\n");
    CHECK(io_error_of([&] { read_xml(c); }).find("not_vtk.vtu") != std::string::npos);
  }

  SUBCASE("missing file and directory") {
    const std::string missing = io_error_of([&] { read_legacy(dir / "no_such_file.vtk"); });
    CHECK(missing.find("no_such_file.vtk") != std::string::npos);
    CHECK(missing.find("not found") != std::string::npos);
    CHECK(io_error_of([&] { read_xml(dir / "no_such_file.vtu"); }).find("no_such_file.vtu") != std::string::npos);
    const fs::path folder = dir / "folder.vtk";
    fs::create_directories(folder);
    const std::string directory = io_error_of([&] { read_legacy(folder); });
    CHECK(directory.find("folder.vtk") != std::string::npos);
    CHECK(directory.find("directory") != std::string::npos);
    CHECK(io_error_of([&] { vtk_only().meshes.for_path(folder, false).read(folder); }).find("folder.vtk") !=
          std::string::npos);
  }

  // VTK complained about all of it, but not on the terminal.
  CHECK(stderr_capture.finish().empty());
}

TEST_CASE("vtk: concurrent reads keep their results and their errors apart") {
  const auto data = surfrec::test::require_shared_data("vtk concurrent reads");
  if (!data) return;
  const fs::path dir = surfrec::test::scratch_dir("vtk_threads");
  const std::string frame = read_bytes(*data / "sph/damsmall/vtk/ParticleData_Fluid_7.vtk");
  std::vector<fs::path> broken;
  for (int t = 0; t < 2; ++t) {
    broken.push_back(dir / ("broken_" + std::to_string(t) + ".vtk"));
    write_text(broken.back(), frame.substr(0, 700000 + 100000 * static_cast<std::size_t>(t)));
  }
  const auto& format = vtk_only().particle("vtk");
  std::vector<std::vector<std::size_t>> sizes(2);
  std::vector<std::vector<std::string>> errors(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 1 + t; k <= 20; k += 2) {
        try {
          sizes[t].push_back(format.read(*data / "sph/damsmall/vtk" / ("ParticleData_Fluid_" + std::to_string(k) + ".vtk")).size());
        } catch (const std::exception& e) {
          errors[t].push_back(std::string("unexpected: ") + e.what());
        }
        try {
          format.read(broken[t]);
          errors[t].push_back("no error");
        } catch (const IoError& e) {
          errors[t].push_back(e.what());
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  for (int t = 0; t < 2; ++t) {
    CAPTURE(t);
    CHECK(sizes[t] == std::vector<std::size_t>(10, 27000));
    REQUIRE(errors[t].size() == 10);
    for (const std::string& e : errors[t]) {
      CHECK_MESSAGE(e.find(broken[t].filename().string()) != std::string::npos, e);
      CHECK_MESSAGE(e.find("Error reading binary data") != std::string::npos, e);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Meshes

/// A closed, outward-oriented octahedron with unit normals and two attributes.
TriangleMesh octahedron() {
  TriangleMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  mesh.normals = mesh.vertices;
  Attribute curvature;
  curvature.name = "curvature";
  curvature.floats = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 5.25f};
  Attribute label;
  label.name = "label";
  label.type = ScalarType::Int32;
  label.components = 2;
  label.ints = {0, -1, 1, -2, 2, -3, 3, -4, 4, -5, 5, 2147483647};
  mesh.attributes = {curvature, label};
  return mesh;
}

void check_same_mesh(const TriangleMesh& a, const TriangleMesh& b, bool exact_normals) {
  CHECK(a.vertices == b.vertices);
  CHECK(a.triangles == b.triangles);
  CHECK(a.quads == b.quads);
  REQUIRE(a.normals.size() == b.normals.size());
  for (std::size_t i = 0; i < a.normals.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      if (exact_normals) CHECK(a.normals[i][c] == b.normals[i][c]);
      else CHECK(a.normals[i][c] == doctest::Approx(b.normals[i][c]).epsilon(1e-6));
    }
  REQUIRE(a.attributes.size() == b.attributes.size());
  for (const Attribute& expected : b.attributes) {
    const Attribute& got = require_attribute(a.attributes, expected.name, expected.type, expected.components,
                                             b.vertices.size());
    CHECK(got.floats == expected.floats);
    CHECK(got.ints == expected.ints);
  }
}

double signed_volume_of(const std::vector<Vec3f>& v, const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  double volume = 0;
  for (const auto& t : triangles) volume += surfrec::dot(v[t[0]], surfrec::cross(v[t[1]], v[t[2]])) / 6.0;
  return volume;
}

TEST_CASE("vtk: .vtp mesh round trip through the vtp writer and the vtk_mesh reader") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_vtp");
  const TriangleMesh mesh = octahedron();
  const auto& meshes = vtk_only().meshes;

  SUBCASE("binary, appended, zlib") {
    const fs::path path = dir / "octahedron.vtp";
    meshes.for_path(path, true).write(mesh, path, {});
    const std::string bytes = read_bytes(path);
    CHECK(bytes.find("type=\"PolyData\"") != std::string::npos);
    CHECK(bytes.find("compressor=\"vtkZLibDataCompressor\"") != std::string::npos);
    CHECK(bytes.find("format=\"appended\"") != std::string::npos);
    CHECK(bytes.find("<AppendedData encoding=\"raw\">") != std::string::npos);
    check_same_mesh(meshes.for_path(path, false).read(path), mesh, true);
    const fs::path unicode = dir / fs::path(u8"netz_\u00f6.vtp");
    meshes.for_path(unicode, true).write(mesh, unicode, {});
    check_same_mesh(meshes.for_path(unicode, false).read(unicode), mesh, true);

    const auto reference = surfrec::io::detail::read_with_vtk_reference_reader(path);
    CHECK(reference.points == mesh.vertices);
    CHECK(reference.triangles == mesh.triangles);
    CHECK(reference.other_cells == 0);
    CHECK(reference.has_normals);
    CHECK(signed_volume_of(reference.points, reference.triangles) == doctest::Approx(4.0 / 3.0));
  }

  SUBCASE("ASCII") {
    const fs::path path = dir / "octahedron_ascii.vtp";
    surfrec::io::MeshWriteOptions options;
    options.binary = false;
    meshes.for_path(path, true).write(mesh, path, options);
    CHECK(read_bytes(path).find("format=\"ascii\"") != std::string::npos);
    check_same_mesh(meshes.for_path(path, false).read(path), mesh, false);
  }

  SUBCASE("through write_mesh / read_mesh of the process-wide registry") {
    ensure_registered();
    const fs::path path = dir / "atomic.vtp";
    surfrec::io::write_mesh(mesh, path);
    check_same_mesh(surfrec::io::read_mesh(path), mesh, true);
    for (const auto& entry : fs::directory_iterator(dir))
      CHECK_MESSAGE(entry.path().filename().string().find(".tmp") == std::string::npos, entry.path());
  }

  SUBCASE("a mesh without normals or attributes, and an empty mesh") {
    TriangleMesh bare;
    bare.vertices = mesh.vertices;
    bare.triangles = mesh.triangles;
    const fs::path path = dir / "bare.vtp";
    meshes.for_path(path, true).write(bare, path, {});
    check_same_mesh(meshes.for_path(path, false).read(path), bare, true);
    const fs::path empty = dir / "empty.vtp";
    meshes.for_path(empty, true).write(TriangleMesh{}, empty, {});
    const TriangleMesh back = meshes.for_path(empty, false).read(empty);
    CHECK(back.vertices.empty());
    CHECK(back.triangles.empty());
  }

  SUBCASE("inconsistent meshes are refused") {
    const fs::path path = dir / "bad.vtp";
    TriangleMesh bad = mesh;
    bad.triangles.push_back({0, 1, 6});
    CHECK(io_error_of([&] { meshes.for_path(path, true).write(bad, path, {}); }).find("vertex 6") != std::string::npos);
    bad = mesh;
    bad.normals.pop_back();
    CHECK(io_error_of([&] { meshes.for_path(path, true).write(bad, path, {}); }).find("normals") != std::string::npos);
    bad = mesh;
    bad.attributes[0].floats.pop_back();
    CHECK(io_error_of([&] { meshes.for_path(path, true).write(bad, path, {}); }).find("curvature") != std::string::npos);
    CHECK_FALSE(fs::exists(path));
  }
}

TEST_CASE("vtk: legacy .vtk meshes, quads kept, other polygons fan-triangulated") {
  const fs::path dir = surfrec::test::scratch_dir("vtk_legacy_mesh");
  const auto& meshes = vtk_only().meshes;

  SUBCASE("a quad, a pentagon and a strip") {
    const fs::path path = dir / "polygons.vtk";
    write_text(path,
               "# vtk DataFile Version 3.0\npolygons\nASCII\nDATASET POLYDATA\n"
               "POINTS 9 float\n0 0 0 1 0 0 1 1 0 0 1 0 2 0 0 3 0 0 3 1 0 2.5 2 0 2 1 0\n"
               "POLYGONS 2 11\n4 0 1 2 3\n5 4 5 6 7 8\n"
               "TRIANGLE_STRIPS 1 5\n4 0 1 3 2\n"
               "POINT_DATA 9\nNORMALS n float\n" + [] {
                 std::string s;
                 for (int i = 0; i < 9; ++i) s += "0 0 1\n";
                 return s;
               }() +
               "SCALARS level int 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7 8\n");
    const TriangleMesh mesh = meshes.for_path(path, false).read(path);
    CHECK(mesh.vertex_count() == 9);
    const std::vector<std::array<std::uint32_t, 3>> expected = {{4, 5, 6}, {4, 6, 7}, {4, 7, 8}, {0, 1, 3}, {3, 1, 2}};
    // The quad stays a quad, other polygons are fans from their first point; strip triangles
    // alternate orientation.
    CHECK(mesh.triangles == expected);
    CHECK(mesh.quads == std::vector<std::array<std::uint32_t, 4>>{{0, 1, 2, 3}});
    REQUIRE(mesh.normals.size() == 9);
    CHECK(mesh.normals[4] == Vec3f{0, 0, 1});
    CHECK(mesh.attributes.size() == 1);
    CHECK(require_attribute(mesh.attributes, "level", ScalarType::Int32, 1, 9).ints[8] == 8);
  }

  SUBCASE("an index out of range is an error") {
    const fs::path path = dir / "bad_index.vtk";
    write_text(path,
               "# vtk DataFile Version 3.0\nbad\nASCII\nDATASET POLYDATA\n"
               "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 7\n");
    const std::string message = io_error_of([&] { meshes.for_path(path, false).read(path); });
    CHECK(message.find("bad_index.vtk") != std::string::npos);
    CHECK(message.find("point 7") != std::string::npos);
  }
}

TEST_CASE("vtk: meshes written by the core's .vtk and .ply writers read back through VTK") {
  ensure_registered();
  const fs::path dir = surfrec::test::scratch_dir("vtk_core_meshes");
  const TriangleMesh mesh = octahedron();
  for (const bool binary : {true, false}) {
    CAPTURE(binary);
    surfrec::io::MeshWriteOptions options;
    options.binary = binary;
    const std::string suffix = binary ? "_binary" : "_ascii";

    const fs::path vtk = dir / ("core" + suffix + ".vtk");
    surfrec::io::write_mesh(mesh, vtk, options);
    // Our reader (the only .vtk reader in the registries).
    check_same_mesh(surfrec::io::read_mesh(vtk), mesh, binary);
    check_same_mesh(vtk_only().meshes.for_path(vtk, false).read(vtk), mesh, binary);
    // VTK's own legacy reader.
    const auto reference_vtk = surfrec::io::detail::read_with_vtk_reference_reader(vtk);
    CHECK(reference_vtk.points.size() == mesh.vertex_count());
    CHECK(reference_vtk.triangles == mesh.triangles);
    CHECK(reference_vtk.other_cells == 0);
    CHECK(reference_vtk.has_normals);
    CHECK(signed_volume_of(reference_vtk.points, reference_vtk.triangles) == doctest::Approx(4.0 / 3.0));

    const fs::path ply = dir / ("core" + suffix + ".ply");
    surfrec::io::write_mesh(mesh, ply, options);
    const auto reference_ply = surfrec::io::detail::read_with_vtk_reference_reader(ply);
    CHECK(reference_ply.points.size() == mesh.vertex_count());
    for (std::size_t i = 0; i < std::min(reference_ply.points.size(), mesh.vertices.size()); ++i)
      for (int c = 0; c < 3; ++c) CHECK(reference_ply.points[i][c] == doctest::Approx(mesh.vertices[i][c]));
    CHECK(reference_ply.triangles == mesh.triangles);
    CHECK(reference_ply.other_cells == 0);
    CHECK(reference_ply.has_normals);
  }
  CHECK_THROWS_AS(surfrec::io::detail::read_with_vtk_reference_reader(dir / "x.obj"), IoError);
}

}  // namespace
