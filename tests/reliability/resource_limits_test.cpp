// Resource limits: sizes read from a file or a parameter are checked against what the input can
// hold before anything is allocated for them, decompression is bounded, and oversized or deeply
// nested JSON is rejected with a message.
#include <doctest/doctest.h>

#include <fstream>
#include <string>
#include <vector>

#include "helpers/bgeo_writer.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;

namespace {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::span<const std::uint8_t> bytes_of(const std::string& text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// A BGEO header with `points` claimed points, then `actual` real ones.
std::vector<std::uint8_t> bgeo_claiming(std::uint32_t points, std::size_t actual) {
  std::vector<std::uint8_t> b = {'B', 'g', 'e', 'o', 'V'};
  test::put_be(b, 5);
  const std::uint32_t header[8] = {points, 0, 0, 0, 0, 0, 0, 0};
  for (auto h : header) test::put_be(b, h);
  for (std::size_t i = 0; i < actual; ++i)
    for (float f : {0.f, 1.f, 2.f, 1.f}) test::put_bef(b, f);
  return b;
}

}  // namespace

TEST_CASE("limits: a BGEO header claiming 2 billion points in a small file is an error, not an allocation") {
  const auto plain = bgeo_claiming(2'000'000'000u, 100);
  const std::string what = error_of([&] { io::read_particles_from_memory(plain, "bgeo", "claims.bgeo"); });
  CHECK(what.find("claims.bgeo") != std::string::npos);
  CHECK(what.find("2000000000 points") != std::string::npos);
  CHECK(what.find("only 1600 bytes follow") != std::string::npos);
  // The same inside gzip: the check runs on the decompressed size.
  const auto packed = test::gzip_bytes(plain);
  CHECK(error_of([&] { io::read_particles_from_memory(packed, "bgeo", "claims.bgeo"); }).find("2000000000 points") !=
        std::string::npos);
  // The exact count reads.
  CHECK(io::read_particles_from_memory(bgeo_claiming(100, 100), "bgeo", "exact.bgeo").size() == 100);
}

TEST_CASE("limits: decompression stops at its bound") {
  const std::vector<std::uint8_t> zeros(1 << 20, 0);
  const auto packed = test::gzip_bytes(zeros);
  CHECK(packed.size() < 10000);
  CHECK(io::gunzip(packed, "z.gz", 1 << 20).size() == zeros.size());  // exactly at the bound
  const std::string what = error_of([&] { io::gunzip(packed, "z.gz", 100000); });
  CHECK(what.find("z.gz") != std::string::npos);
  CHECK(what.find("exceeds the limit of 100000 bytes") != std::string::npos);
}

TEST_CASE("limits: PLY element counts beyond what the file can hold are rejected before allocating") {
  for (const char* encoding : {"ascii", "binary_little_endian"}) {
    CAPTURE(encoding);
    const std::string ply = std::string("ply\nformat ") + encoding +
                            " 1.0\nelement vertex 3000000000\nproperty float x\nproperty float y\nproperty float z\n"
                            "end_header\n0 0 0\n";
    const std::string what = error_of([&] { io::read_particles_from_memory(bytes_of(ply), "ply", "huge.ply"); });
    CHECK(what.find("huge.ply") != std::string::npos);
    CHECK(what.find("claims 3000000000 entries") != std::string::npos);
  }
  const std::string faces = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 4000000000\nproperty list uchar int vertex_indices\nend_header\n";
  CHECK(error_of([&] { io::read_mesh_from_memory(bytes_of(faces), "faces.ply"); }).find("claims 4000000000") !=
        std::string::npos);
}

TEST_CASE("limits: deeply nested JSON is rejected cleanly, brackets inside strings do not count") {
  const fs::path dir = test::scratch_dir("limits_json");
  write_text(dir / "deep.json", std::string(100000, '[') + std::string(100000, ']'));
  const std::string what = error_of([&] { config::load_json_file(dir / "deep.json"); });
  CHECK(what.find("deep.json") != std::string::npos);
  CHECK(what.find("nested") != std::string::npos);
  write_text(dir / "strings.json", "{\"comment\": \"" + std::string(200, '[') + "\"}");
  CHECK(config::load_json_file(dir / "strings.json")["comment"].get<std::string>().size() == 200);
  // An override value is JSON too.
  nlohmann::json config = config::default_config();
  const std::string override_error =
      error_of([&] { config::apply_override(config, "comment=" + std::string(5000, '[') + std::string(5000, ']')); });
  CHECK(override_error.find("nested") != std::string::npos);
}

TEST_CASE("limits: a huge JSON file is rejected before it is read") {
  const fs::path dir = test::scratch_dir("limits_json_size");
  {
    std::ofstream out(dir / "huge.json", std::ios::binary);
    out << "{\"comment\": \"";
    const std::string chunk(1 << 20, 'x');
    for (int i = 0; i < 17; ++i) out << chunk;
    out << "\"}";
  }
  const std::string what = error_of([&] { config::load_json_file(dir / "huge.json"); });
  CHECK(what.find("huge.json") != std::string::npos);
  CHECK(what.find("MB") != std::string::npos);
}

TEST_CASE("limits: a grid over the budget fails before allocating, naming both sizes and the two remedies") {
  nlohmann::json config = config::default_config();
  config["particle_radius"] = 0.01;
  config["cube_size"] = 0.1;
  config["memory_budget_mb"] = 1;
  const config::Settings s = config::build_settings(config);
  ParticleSet particles;
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) particles.positions.push_back({0.02f * x, 0.02f * y, 0.02f * z});
  const std::string what = error_of([&] { recon::reconstruct_surface(particles, s.pipeline); });
  CHECK(what.find("would need") != std::string::npos);
  CHECK(what.find("memory budget of 1.0 MB") != std::string::npos);
  CHECK(what.find("larger cube_size") != std::string::npos);
  CHECK(what.find("memory_budget_mb") != std::string::npos);
}
