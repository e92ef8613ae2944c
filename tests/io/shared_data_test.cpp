// Every BGEO file in the shared data reads with the documented counts and attributes.
#include <doctest/doctest.h>

#include <regex>
#include <set>

#include "helpers/test_data.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;

TEST_CASE("shared data: all 20 damsmall BGEO frames hold 27,000 particles with id, velocity, density") {
  const auto data = test::require_shared_data("damsmall bgeo");
  if (!data) return;
  const auto frames = io::find_frames(*data / "sph/damsmall/bgeo");
  REQUIRE(frames.size() == 20);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    CAPTURE(frames[k].path);
    CHECK(frames[k].number == static_cast<long long>(k + 1));
    const ParticleSet s = io::read_particles(frames[k].path);
    CHECK(s.size() == 27000);
    REQUIRE(s.attributes.size() == 3);
    const Attribute* id = s.attribute("id");
    REQUIRE(id);
    CHECK(id->type == ScalarType::Int32);
    std::set<std::int32_t> ids(id->ints.begin(), id->ints.end());
    CHECK(ids.size() == 27000);
    CHECK(*ids.begin() == 0);
    CHECK(*ids.rbegin() == 26999);
    CHECK(s.attribute("velocity")->components == 3);
    CHECK(s.attribute("density")->type == ScalarType::Float32);
    const Aabb box = s.bounds();
    CHECK(box.min.x > -2.0f);
    CHECK(box.max.x < 2.0f);
  }
}

TEST_CASE("shared data: splashsurf BGEO files hold the particle counts in their names") {
  const auto data = test::require_shared_data("splashsurf bgeo");
  if (!data) return;
  const std::regex count_in_name(".*_(\\d+)_particles\\.bgeo");
  int checked = 0;
  for (const auto& e : fs::directory_iterator(*data / "splashsurf")) {
    if (e.path().extension() != ".bgeo") continue;
    CAPTURE(e.path());
    const ParticleSet s = io::read_particles(e.path());
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, count_in_name)) {
      CHECK(s.size() == std::stoul(m[1]));
    } else {
      CHECK(s.size() > 0);
    }
    ++checked;
  }
  CHECK(checked == 6);
}
