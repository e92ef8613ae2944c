// The configuration's top-level schema (one description per key, read through ParamReader) and the
// config hash, which follows the schema's affects_output flags.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>

#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"

using nlohmann::json;
using namespace surfrec;

namespace {
std::string config_error(const json& cfg) {
  try {
    (void)config::build_settings(cfg);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const config::ParamInfo& info_of(const std::vector<config::ParamInfo>& infos, const std::string& key) {
  const auto it = std::find_if(infos.begin(), infos.end(), [&](const auto& i) { return i.key == key; });
  REQUIRE(it != infos.end());
  return *it;
}

std::string hash_of(const json& cfg) { return config::config_hash(config::build_settings(cfg).effective); }
}  // namespace

TEST_CASE("config schema: the top-level numbers are described once, defaults included") {
  const auto infos = config::top_level_params();
  REQUIRE(infos.size() == 5);
  const json defaults = config::default_config();
  for (const auto& info : infos) {
    CHECK_MESSAGE(!info.description.empty(), info.key);
    CHECK(defaults.at(info.key) == info.default_value);
  }
  CHECK(info_of(infos, "iso_value").min_exclusive);
  CHECK(info_of(infos, "iso_value").max_exclusive);
  CHECK(info_of(infos, "particle_radius").affects_output);
  CHECK_FALSE(info_of(infos, "memory_budget_mb").affects_output);
  const auto sph = config::component_params("level_set", "sph");
  CHECK_FALSE(info_of(sph, "simd").affects_output);
  CHECK_FALSE(info_of(sph, "skip_interior").affects_output);
  CHECK(config::component_params("kernel", "poly6").at(0).affects_output);
  CHECK(config::component_params("kernel", "no_such_kernel").empty());
  CHECK(config::component_params("no_such_slot", "sph").empty());
}

TEST_CASE("config schema: the kernel support 2h may span at most 64 cubes, as the level set allows") {
  CHECK(config_error({{"smoothing_length", 2.0}, {"cube_size", 0.0625}}).empty());  // 2h = 64 cubes
  const std::string e = config_error({{"smoothing_length", 2.0}, {"cube_size", 0.0624}});
  CHECK(e.find("/cube_size: cube_size 0.0624 is too small for smoothing_length 2.0") == 0);
  CHECK(e.find("at most 64") != std::string::npos);
  CHECK(config_error({{"smoothing_length", 40.0}, {"cube_size", 1.0}}).find("/cube_size") == 0);
}

TEST_CASE("config hash: what the schema marks as speed-only is left out, everything else counts") {
  json base = config::default_config();
  base["particle_radius"] = 0.016;  // configs/damsmall.json: its meshes are named with this hash
  const std::string h = hash_of(base);
  CHECK(h == "4b6d169c");
  const auto with = [&](const std::string& assignment) {
    json cfg = base;
    config::apply_override(cfg, assignment);
    return hash_of(cfg);
  };
  CHECK(with("memory_budget_mb=512") == h);
  CHECK(with("level_set.params.simd=false") == h);
  CHECK(with("level_set.params.skip_interior=false") == h);
  CHECK(with("level_set.params.densities=neighbor_search") == h);
  CHECK(with("output.format=ply") == h);
  CHECK(with("comment=\"a note\"") == h);
  CHECK(with("iso_value=0.55") != h);
  CHECK(with("kernel.params.table_size=128") != h);
  CHECK(with("extractor.params.ambiguity=asymptotic_decider") != h);
}
