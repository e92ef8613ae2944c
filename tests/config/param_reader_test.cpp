// ParamReader: typed reads with ranges, the metadata they record, and unknown-key errors.
#include <doctest/doctest.h>

#include <functional>
#include <string>
#include <vector>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"

using surfrec::ConfigError;
using surfrec::config::ParamReader;

namespace {
std::string error_of(const nlohmann::json& params, const std::function<void(ParamReader&)>& read) {
  try {
    ParamReader reader(params, "/step/params");
    read(reader);
    reader.finish();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("param_reader: numbers honour exclusive lower bounds and record them") {
  ParamReader reader({{"a", 0.5}}, "/p");
  CHECK(reader.number("a", 1.0, 0.0, 1.0, "", true) == doctest::Approx(0.5));
  CHECK(reader.number("b", 0.25, 0.0, 1.0, "", false) == doctest::Approx(0.25));
  REQUIRE(reader.infos().size() == 2);
  CHECK(reader.infos()[0].min_exclusive);
  CHECK_FALSE(reader.infos()[1].min_exclusive);
  const auto read_zero = [](ParamReader& r) { r.number("a", 1.0, 0.0, 1.0, "", true); };
  CHECK(std::string(error_of({{"a", 0.0}}, read_zero)).find("outside (0.0, 1.0]") != std::string::npos);
  CHECK(error_of({{"a", 1e-9}}, read_zero).empty());
}

TEST_CASE("param_reader: string lists") {
  const auto read = [](const nlohmann::json& params, std::vector<std::string> allowed = {}) {
    ParamReader reader(params, "/step/params");
    auto names = reader.string_list("names", {"all"}, "all", allowed, "which attributes");
    reader.finish();
    return names;
  };
  CHECK(read(nlohmann::json::object()) == std::vector<std::string>{"all"});
  CHECK(read({{"names", "all"}}) == std::vector<std::string>{"all"});
  CHECK(read({{"names", {"velocity", "density", "velocity"}}}) == std::vector<std::string>{"velocity", "density"});
  CHECK(read({{"names", {"density"}}}, {"density", "velocity"}) == std::vector<std::string>{"density"});

  const auto message = [&](const nlohmann::json& params, std::vector<std::string> allowed = {}) {
    try {
      read(params, allowed);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message({{"names", 5}}) == "/step/params/names: must be \"all\" or a non-empty list of names, got 5");
  CHECK(message({{"names", nlohmann::json::array()}}).find("non-empty list") != std::string::npos);
  CHECK(message({{"names", {"a", 3}}}).find("got [\"a\",3]") != std::string::npos);
  CHECK(message({{"names", {""}}}).find("non-empty list") != std::string::npos);
  CHECK(message({{"names", "some"}}).find("got \"some\"") != std::string::npos);
  CHECK(message({{"names", {"mass"}}}, {"density", "velocity"}) ==
        "/step/params/names: \"mass\" is not one of density, velocity");

  ParamReader reader(nlohmann::json::object(), "/p");
  reader.string_list("names", {"all"}, "all", {}, "which attributes");
  REQUIRE(reader.infos().size() == 1);
  const auto& info = reader.infos()[0];
  CHECK(info.kind == "string_list");
  CHECK(info.all_value == "all");
  CHECK(info.default_value == nlohmann::json("all"));
  CHECK(reader.effective() == nlohmann::json{{"names", "all"}});
}

TEST_CASE("param_reader: an unknown key names the valid ones") {
  const auto read = [](ParamReader& r) {
    r.integer("iterations", 10, 1, 100, "");
    r.boolean("weighted", false, "");
  };
  CHECK(error_of({{"iteration", 3}}, read) == "/step/params/iteration: unknown parameter; valid: iterations, weighted");
  CHECK(error_of({{"iterations", 0}}, read) == "/step/params/iterations: value 0 is outside [1, 100]");
  CHECK(error_of({{"weighted", 1}}, read) == "/step/params/weighted: must be true or false, got 1");
}

TEST_CASE("param_reader: optional points [x, y, z]") {
  const auto read = [](const nlohmann::json& params) {
    ParamReader reader(params, "/step/params");
    auto point = reader.vector3("corner", -10.0, 10.0, "a corner");
    reader.finish();
    return point;
  };
  CHECK_FALSE(read(nlohmann::json::object()).has_value());
  CHECK_FALSE(read({{"corner", nullptr}}).has_value());
  CHECK_FALSE(read({{"corner", nlohmann::json::array()}}).has_value());
  CHECK(read({{"corner", {1, -2.5, 3}}}) == std::array<double, 3>{1, -2.5, 3});

  const auto read_corner = [](ParamReader& r) { r.vector3("corner", -10.0, 10.0, "a corner"); };
  CHECK(error_of({{"corner", {1, 2}}}, read_corner) == "/step/params/corner: must be a point [x, y, z], null or [], got [1,2]");
  CHECK(error_of({{"corner", "origin"}}, read_corner).find("/step/params/corner: must be a point") == 0);
  CHECK(error_of({{"corner", {1, true, 3}}}, read_corner).find("/step/params/corner: must be a point [x, y, z] of numbers") == 0);
  CHECK(error_of({{"corner", {1, 2, 30}}}, read_corner) == "/step/params/corner: component 2 = 30.0 is outside [-10.0, 10.0]");

  // Recorded as kind "vector3" with default null; the effective value spells "not set" as null.
  ParamReader reader({{"corner", nlohmann::json::array()}}, "/p");
  reader.vector3("corner", -1.0, 1.0, "a corner");
  reader.vector3("other", -1.0, 1.0, "another");
  REQUIRE(reader.infos().size() == 2);
  CHECK(reader.infos()[0].kind == "vector3");
  CHECK(reader.infos()[0].default_value.is_null());
  CHECK(reader.infos()[0].min == -1.0);
  CHECK(reader.effective() == nlohmann::json({{"corner", nullptr}, {"other", nullptr}}));
  CHECK(reader.pointer_of("corner") == "/p/corner");
}
