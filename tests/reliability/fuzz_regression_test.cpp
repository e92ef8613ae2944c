// Inputs the fuzz targets found (tests/fuzz), each with the behaviour fixed beside it. The crashing
// inputs themselves are committed under tests/reliability/fuzz_findings/<target>/ and replayed
// through the targets' entry points by the reliability_replay_<target> tests.
#include <doctest/doctest.h>

#include <climits>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;

TEST_CASE("fuzz finding (frame_pattern): a range starting near LLONG_MIN with a step does not overflow") {
  const std::vector<io::FrameFile> frames = {{1, "f_1.ply"}, {999999999999999, "f_999999999999999.ply"}};
  // (number - first) overflowed for first = -9223372036854775807.
  const auto selected = io::select_frames(frames, "-9223372036854775807:3:5");
  CHECK(selected.empty());  // 1 - first = 2^63, not a multiple of 5
  CHECK(io::select_frames(frames, "-9223372036854775807:3:2").size() == 1);  // 2^63 is even
  CHECK(io::select_frames(frames, "-9223372036854775807::1").size() == 2);
}

namespace {
std::vector<std::uint8_t> finding(const std::string& target, const std::string& name) {
  std::ifstream in(std::filesystem::path(SURFREC_FUZZ_FINDINGS) / target / name, std::ios::binary);
  REQUIRE(in);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::string particle_error(const std::vector<std::uint8_t>& bytes, const char* format, const char* name) {
  try {
    io::read_particles_from_memory(bytes, format, name);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("fuzz finding (ply): an integer property outside the 32-bit range is an error, not a wrapped value") {
  const std::string what = particle_error(finding("ply", "int_property_out_of_range.ply"), "ply", "f.ply");
  CHECK(what.find("integer property \"id\"") != std::string::npos);
  CHECK(what.find("outside the 32-bit range") != std::string::npos);
}

TEST_CASE("fuzz finding (ply): a face index of 1e300 is rejected before it is converted") {
  const auto bytes = finding("ply", "list_index_out_of_range.ply");
  std::string what;
  try {
    io::read_mesh_from_memory(bytes, "f.ply");
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK(what.find("is not an index") != std::string::npos);
}

TEST_CASE("fuzz finding (config): an override that is not UTF-8 is a ConfigError, not a JSON type_error later") {
  nlohmann::json config = config::default_config();
  std::string what;
  try {
    config::apply_override(config, "comment=l = 2, c \xbd 0.75");
  } catch (const ConfigError& e) {
    what = e.what();
  }
  CHECK(what.find("not valid UTF-8") != std::string::npos);
  // The configuration is untouched and still builds and hashes.
  CHECK(config::config_hash(config::build_settings(config).effective).size() == 8);
}

TEST_CASE("fuzz finding (config): a number beyond double in the file or in --set is a clean error") {
  std::string what;
  try {
    config::load_json_file(std::filesystem::path(SURFREC_FUZZ_FINDINGS) / "config" / "number_overflow.json");
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK(what.find("number_overflow.json") != std::string::npos);
  CHECK(what.find("number overflow") != std::string::npos);
  // As an override the text is taken as a string, which validation then rejects as not a number.
  nlohmann::json config = config::default_config();
  config::apply_override(config, "cube_size=1e309");
  CHECK(config["cube_size"] == "1e309");
  std::string invalid;
  try {
    config::build_settings(config);
  } catch (const ConfigError& e) {
    invalid = e.what();
  }
  CHECK(invalid.find("/cube_size") != std::string::npos);
}
