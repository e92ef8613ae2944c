#include <doctest/doctest.h>

#include "helpers/bgeo_writer.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;

TEST_CASE("xyz: raw little-endian float triples") {
  const auto dir = test::scratch_dir("xyz");
  std::vector<std::uint8_t> bytes;
  const float values[] = {1.5f, -2.0f, 3.25f, 0.0f, 1e-3f, -7.0f};
  for (float v : values) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    for (int s = 0; s < 32; s += 8) bytes.push_back(static_cast<std::uint8_t>(u >> s));
  }
  test::write_bytes(dir / "p.xyz", bytes);
  const ParticleSet set = io::read_particles(dir / "p.xyz");
  REQUIRE(set.size() == 2);
  CHECK(set.positions[0] == Vec3f{1.5f, -2.0f, 3.25f});
  CHECK(set.positions[1] == Vec3f{0.0f, 1e-3f, -7.0f});

  bytes.pop_back();
  test::write_bytes(dir / "cut.xyz", bytes);
  CHECK_THROWS_WITH_AS(io::read_particles(dir / "cut.xyz"), doctest::Contains("not a multiple of 12"), IoError);
  bytes.resize(13);
  bytes[4] = 0xff;  // corrupted: still a valid size? no: 13 bytes
  test::write_bytes(dir / "bad.xyz", bytes);
  CHECK_THROWS_WITH_AS(io::read_particles(dir / "bad.xyz"), doctest::Contains("bad.xyz"), IoError);
}

TEST_CASE("xyz: a NaN coordinate is reported with the particle index") {
  const auto dir = test::scratch_dir("xyz_nan");
  std::vector<std::uint8_t> bytes(24, 0);
  bytes[16] = 0x00; bytes[17] = 0x00; bytes[18] = 0xc0; bytes[19] = 0x7f;  // NaN as y of particle 1
  test::write_bytes(dir / "nan.xyz", bytes);
  CHECK_THROWS_WITH_AS(io::read_particles(dir / "nan.xyz"), doctest::Contains("particle 1 has a non-finite position"),
                       IoError);
}
