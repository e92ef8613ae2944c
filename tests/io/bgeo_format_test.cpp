#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "helpers/bgeo_writer.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;

namespace {
std::string error_of(const fs::path& p) {
  try {
    io::read_particles(p);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("bgeo: plain and gzip files read back every attribute, detected by content") {
  const fs::path dir = test::scratch_dir("bgeo_roundtrip");
  const ParticleSet set = test::small_particle_set(25);
  const auto raw = test::bgeo_bytes(set);
  test::write_bytes(dir / "plain.bgeo", raw);
  test::write_bytes(dir / "packed.bgeo", test::gzip_bytes(raw));
  test::write_bytes(dir / "packed.bgeo.gz", test::gzip_bytes(raw));
  test::write_bytes(dir / "no_extension", test::gzip_bytes(raw));
  for (const char* name : {"plain.bgeo", "packed.bgeo", "packed.bgeo.gz", "no_extension"}) {
    CAPTURE(name);
    CHECK(io::particle_formats().detect(dir / name).name() == "bgeo");
    const ParticleSet got = io::read_particles(dir / name);
    REQUIRE(got.size() == set.size());
    CHECK(got.positions == set.positions);
    REQUIRE(got.attributes.size() == 3);
    CHECK(got.attribute("id")->type == ScalarType::Int32);
    CHECK(got.attribute("id")->ints == set.attribute("id")->ints);
    CHECK(got.attribute("velocity")->components == 3);
    CHECK(got.attribute("velocity")->floats == set.attribute("velocity")->floats);
    CHECK(got.attribute("density")->floats == set.attribute("density")->floats);
  }
}

TEST_CASE("bgeo: bad files give one error naming the file and what is wrong") {
  const fs::path dir = test::scratch_dir("bgeo_bad");
  const auto raw = test::bgeo_bytes(test::small_particle_set(25));

  SUBCASE("truncated plain") {
    test::write_bytes(dir / "cut.bgeo", {raw.begin(), raw.begin() + static_cast<long>(raw.size() / 2)});
    const std::string e = error_of(dir / "cut.bgeo");
    CHECK(e.find("cut.bgeo") != std::string::npos);
    CHECK(e.find("header claims 25 points") != std::string::npos);
  }
  SUBCASE("truncated gzip") {
    const auto gz = test::gzip_bytes(raw);
    test::write_bytes(dir / "cut.bgeo", {gz.begin(), gz.begin() + static_cast<long>(gz.size() / 2)});
    CHECK(error_of(dir / "cut.bgeo").find("gzip stream is truncated") != std::string::npos);
  }
  SUBCASE("corrupt gzip") {
    auto gz = test::gzip_bytes(raw);
    for (std::size_t i = 12; i < 40 && i < gz.size(); ++i) gz[i] ^= 0x5a;
    test::write_bytes(dir / "bad.bgeo", gz);
    const std::string e = error_of(dir / "bad.bgeo");
    CHECK(e.find("bad.bgeo") != std::string::npos);
    CHECK((e.find("corrupt") != std::string::npos || e.find("magic") != std::string::npos));
  }
  SUBCASE("wrong magic") {
    auto bad = raw;
    bad[0] = 'X';
    test::write_bytes(dir / "magic.bgeo", bad);
    CHECK(error_of(dir / "magic.bgeo").find("not a recognised particle file") != std::string::npos);
  }
  SUBCASE("count larger than the file could hold") {
    auto bad = raw;
    bad[9] = 0x7f;  // point count 0x7f000019
    test::write_bytes(dir / "huge.bgeo", bad);
    const std::string e = error_of(dir / "huge.bgeo");
    CHECK(e.find("header claims 2130706457 points") != std::string::npos);
    CHECK(e.find("(byte ") != std::string::npos);
  }
  SUBCASE("unknown attribute type") {
    auto bad = raw;
    // Header is 41 bytes; attribute "id": name length (2), "id" (2), size (2), then its type (4)
    // at bytes 47..50, big-endian.
    bad[50] = 9;
    test::write_bytes(dir / "type.bgeo", bad);
    CHECK(error_of(dir / "type.bgeo").find("unknown type 9") != std::string::npos);
  }
  SUBCASE("NaN position") {
    ParticleSet s = test::small_particle_set(5);
    s.positions[3].y = std::numeric_limits<float>::quiet_NaN();
    test::write_bytes(dir / "nan.bgeo", test::bgeo_bytes(s));
    CHECK(error_of(dir / "nan.bgeo").find("particle 3 has a non-finite position") != std::string::npos);
  }
  SUBCASE("zero particles") {
    test::write_bytes(dir / "empty.bgeo", test::bgeo_bytes(ParticleSet{}));
    CHECK(error_of(dir / "empty.bgeo").find("contains no particles") != std::string::npos);
  }
  SUBCASE("missing file and directory") {
    CHECK(error_of(dir / "missing.bgeo").find("does not exist") != std::string::npos);
    fs::create_directories(dir / "folder.bgeo");
    CHECK(error_of(dir / "folder.bgeo").find("is a directory") != std::string::npos);
  }
}
