#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "surfrec/core/error.hpp"
#include "view/color_map.hpp"

using namespace surfrec::viewer;

namespace {

std::string message_of_unknown_map() {
  try {
    color_map_value("viridiss", 0.5f);
  } catch (const surfrec::ConfigError& e) {
    return e.what();
  }
  return "";
}

surfrec::Attribute float_attribute(const std::string& name, int components, std::vector<float> values) {
  surfrec::Attribute a;
  a.name = name;
  a.components = components;
  a.floats = std::move(values);
  return a;
}

}  // namespace

TEST_CASE("colour maps have distinct endpoints inside the unit cube") {
  const auto names = color_map_names();
  REQUIRE(names.size() >= 4);
  for (const std::string& name : names) {
    CAPTURE(name);
    const glm::vec3 lo = color_map_value(name, 0.f), hi = color_map_value(name, 1.f);
    CHECK(glm::length(hi - lo) > 0.3f);
    for (int i = 0; i <= 100; ++i) {
      const glm::vec3 c = color_map_value(name, float(i) / 100.f);
      for (int k = 0; k < 3; ++k) {
        CHECK(c[k] >= 0.f);
        CHECK(c[k] <= 1.f);
      }
    }
  }
  CHECK(color_map_value("gray", 0.f) == glm::vec3(0.f));
  CHECK(color_map_value("gray", 1.f) == glm::vec3(1.f));
  CHECK(color_map_value("gray", 0.25f).g == doctest::Approx(0.25f));
  // Diverging: blue at the low end, red at the high end, neutral (r ≈ g ≈ b) in the middle.
  const glm::vec3 cold = color_map_value("cool_warm", 0.f), warm = color_map_value("cool_warm", 1.f);
  CHECK(cold.b > cold.r);
  CHECK(warm.r > warm.b);
  const glm::vec3 middle = color_map_value("cool_warm", 0.5f);
  CHECK(std::abs(middle.r - middle.b) < 0.05f);
}

TEST_CASE("sequential maps have monotonically rising luminance") {
  for (const std::string name : {"heat", "blue_green_yellow", "gray"}) {
    CAPTURE(name);
    float previous = -1.f;
    for (int i = 0; i <= 512; ++i) {
      const float l = luminance(color_map_value(name, float(i) / 512.f));
      CHECK(l > previous);
      previous = l;
    }
  }
}

TEST_CASE("t is clamped to [0, 1], NaN counts as 0") {
  for (const std::string& name : color_map_names()) {
    CHECK(color_map_value(name, -3.f) == color_map_value(name, 0.f));
    CHECK(color_map_value(name, 7.f) == color_map_value(name, 1.f));
    CHECK(color_map_value(name, std::numeric_limits<float>::infinity()) == color_map_value(name, 1.f));
    CHECK(color_map_value(name, std::numeric_limits<float>::quiet_NaN()) == color_map_value(name, 0.f));
  }
}

TEST_CASE("an unknown map name is an error listing the valid ones") {
  const std::string message = message_of_unknown_map();
  CHECK(message.find("viridiss") != std::string::npos);
  for (const std::string& name : color_map_names()) CHECK(message.find(name) != std::string::npos);
  CHECK_THROWS_AS(color_map_table("nope"), surfrec::ConfigError);
}

TEST_CASE("the 256-entry table samples the map") {
  for (const std::string& name : color_map_names()) {
    const auto table = color_map_table(name);
    REQUIRE(table.size() == std::size_t(color_map_table_size));
    for (int i : {0, 17, 128, 255}) {
      const glm::vec3 c = color_map_value(name, float(i) / 255.f);
      for (int k = 0; k < 3; ++k)
        CHECK(std::abs(int(table[std::size_t(i)][std::size_t(k)]) - int(std::lround(c[k] * 255.f))) <= 1);
    }
  }
}

TEST_CASE("particle_scalar: scalars as they are, vectors as lengths, missing attributes listed") {
  surfrec::ParticleSet particles;
  particles.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  particles.attributes.push_back(float_attribute("density", 1, {1000.f, 998.5f, 1002.f}));
  particles.attributes.push_back(float_attribute("velocity", 3, {3, 4, 0, 0, 0, 0, -1, 2, 2}));
  surfrec::Attribute ids;
  ids.name = "id";
  ids.type = surfrec::ScalarType::Int32;
  ids.ints = {7, 8, 9};
  particles.attributes.push_back(ids);
  particles.attributes.push_back(float_attribute("broken", 1, {1.f}));  // wrong length

  const auto density = particle_scalar(particles, "density");
  CHECK(density == std::vector<float>{1000.f, 998.5f, 1002.f});
  const auto speed = particle_scalar(particles, "velocity");
  REQUIRE(speed.size() == 3);
  CHECK(speed[0] == doctest::Approx(5.f));
  CHECK(speed[1] == 0.f);
  CHECK(speed[2] == doctest::Approx(3.f));
  CHECK(particle_scalar(particles, "id") == std::vector<float>{7.f, 8.f, 9.f});

  CHECK(colorable_attributes(particles) == std::vector<std::string>{"density", "velocity", "id"});

  try {
    particle_scalar(particles, "pressure");
    FAIL("no error for a missing attribute");
  } catch (const surfrec::InvalidInput& e) {
    const std::string message = e.what();
    CHECK(message.find("pressure") != std::string::npos);
    CHECK(message.find("density") != std::string::npos);
    CHECK(message.find("velocity") != std::string::npos);
  }
  CHECK_THROWS_AS(particle_scalar(particles, "broken"), surfrec::InvalidInput);
}

TEST_CASE("finite_range skips NaN and infinities") {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  CHECK(finite_range({3.f, nan, -1.f, inf, 2.f}) == std::pair<float, float>{-1.f, 3.f});
  CHECK(finite_range({}) == std::pair<float, float>{0.f, 1.f});
  CHECK(finite_range({nan}) == std::pair<float, float>{0.f, 1.f});
}
