#include <doctest/doctest.h>

#include <fstream>

#include "core/application.hpp"
#include "core/config_model.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using surfrec::viewer::ComponentSlot;
using surfrec::viewer::ConfigModel;

TEST_CASE("config model: defaults are valid; edits bump the revision; bad values fail validation") {
  surfrec::viewer::register_optional_components();
  ConfigModel model;
  REQUIRE(model.validation().ok);
  CHECK(model.validation().hash == surfrec::config::config_hash(model.validation().effective));

  const auto revision = model.revision();
  CHECK(model.set("cube_size", 0.8));
  CHECK(model.revision() == revision + 1);
  CHECK(model.get("cube_size") == json(0.8));
  CHECK(model.set("cube_size", 0.8));  // unchanged: no new revision
  CHECK(model.revision() == revision + 1);
  CHECK(model.validation().ok);

  CHECK(model.set("cube_size", -1.0));
  CHECK_FALSE(model.validation().ok);
  CHECK(model.validation().message.find("/cube_size") != std::string::npos);

  CHECK_FALSE(model.set("cube_size.deeper", 1));  // cannot set inside a number
  CHECK_FALSE(model.error().empty());
  CHECK(model.set("cube_size", 1.0));
  CHECK(model.validation().ok);

  CHECK(model.set("no_such_key", 3));
  CHECK_FALSE(model.validation().ok);
  CHECK(model.validation().message.find("/no_such_key") != std::string::npos);
}

TEST_CASE("config model: component types come from the registries; switching resets params to the type's defaults") {
  surfrec::viewer::register_optional_components();
  ConfigModel model;
  const auto kernels = surfrec::viewer::component_types(ComponentSlot::kernel);
  CHECK(kernels == surfrec::kernels::kernel_registry().names());
  REQUIRE(kernels.size() >= 2);
  for (const auto slot : surfrec::viewer::all_component_slots) {
    CHECK_FALSE(surfrec::viewer::component_types(slot).empty());
    CHECK_FALSE(model.component_type(slot).empty());
  }

  // Every type of every slot builds a valid configuration with its defaults.
  for (const auto slot : surfrec::viewer::all_component_slots) {
    for (const auto& type : surfrec::viewer::component_types(slot)) {
      ConfigModel m;
      REQUIRE(m.set_component_type(slot, type));
      CHECK(m.component_type(slot) == type);
      INFO(surfrec::viewer::slot_key(slot), " ", type, ": ", m.validation().message);
      CHECK(m.validation().ok);
      // The params written are exactly the type's parameter defaults.
      json expected = json::object();
      for (const auto& info : m.params(slot)) expected[info.key] = info.default_value;
      CHECK(m.get(std::string(surfrec::viewer::slot_key(slot)) + ".params") == expected);
    }
  }

  // A changed parameter is reset when the type changes and back.
  const std::string original = model.component_type(ComponentSlot::neighbor_search);
  const auto infos = model.params(ComponentSlot::neighbor_search);
  for (const auto& info : infos) {
    if (info.kind != "number" && info.kind != "integer") continue;
    const std::string key = std::string("neighbor_search.params.") + info.key;
    const double changed = info.kind == "integer" ? info.min + 1 : (info.min + info.max) / 2;
    REQUIRE(model.set(key, info.kind == "integer" ? json(static_cast<long long>(changed)) : json(changed)));
    std::string other;
    for (const auto& t : surfrec::viewer::component_types(ComponentSlot::neighbor_search))
      if (t != original) other = t;
    REQUIRE(model.set_component_type(ComponentSlot::neighbor_search, other));
    REQUIRE(model.set_component_type(ComponentSlot::neighbor_search, original));
    CHECK(model.get(key) == info.default_value);
    break;
  }

  CHECK_FALSE(model.set_component_type(ComponentSlot::kernel, "no_such_kernel"));
  CHECK(model.error().find("no_such_kernel") != std::string::npos);
}

TEST_CASE("config model: post-processing steps can be added, moved and removed") {
  surfrec::viewer::register_optional_components();
  const auto types = surfrec::viewer::post_step_types();
  ConfigModel model;
  if (types.empty()) {
    CHECK_FALSE(model.add_post_step("taubin"));
    return;
  }
  REQUIRE(model.add_post_step(types.front()));
  REQUIRE(model.add_post_step(types.back()));
  CHECK(model.post_step_count() == 2);
  CHECK(model.validation().ok);
  CHECK(model.move_post_step(1, true));
  CHECK(model.post_step_type(0) == types.back());
  CHECK_FALSE(model.move_post_step(0, true));
  CHECK(model.remove_post_step(0));
  CHECK(model.post_step_count() == 1);
  CHECK(model.post_step_type(0) == types.front());
  CHECK_FALSE(model.remove_post_step(5));
  CHECK_FALSE(model.add_post_step("no_such_step"));

  // Every step type with its defaults is a valid configuration, and its params are its metadata's defaults.
  for (const auto& type : types) {
    ConfigModel m;
    REQUIRE(m.add_post_step(type));
    INFO(type, ": ", m.validation().message);
    CHECK(m.validation().ok);
    nlohmann::json expected = nlohmann::json::object();
    for (const auto& info : m.post_step_params_at(0)) expected[info.key] = info.default_value;
    CHECK(m.get("postprocess.0.params") == expected);
  }
}

TEST_CASE("config model: save and load round trip") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::scratch_dir("viewer_config_roundtrip");
  ConfigModel model;
  REQUIRE(model.assign(surfrec::test::small_config()));
  REQUIRE(model.set("iso_value", 0.55));
  const auto kernels = surfrec::viewer::component_types(ComponentSlot::kernel);
  REQUIRE(model.set_component_type(ComponentSlot::kernel, kernels.back()));
  REQUIRE(model.validation().ok);
  REQUIRE(model.save(dir / "saved.json"));
  CHECK(model.path() == dir / "saved.json");

  ConfigModel loaded;
  REQUIRE(loaded.load(dir / "saved.json"));
  CHECK(loaded.document() == model.validation().effective);
  CHECK(loaded.validation().hash == model.validation().hash);
  // What the CLI does with the file gives the same hash.
  CHECK(surfrec::config::config_hash(surfrec::config::build_settings(surfrec::config::load_json_file(dir / "saved.json")).effective) ==
        model.validation().hash);

  // An invalid configuration is not saved.
  REQUIRE(model.set("iso_value", 2.0));
  CHECK_FALSE(model.save(dir / "invalid.json"));
  CHECK(model.error().find("/iso_value") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "invalid.json"));
}

TEST_CASE("config model: unreadable or invalid files are errors and keep the current configuration") {
  const fs::path dir = surfrec::test::scratch_dir("viewer_config_bad");
  ConfigModel model;
  REQUIRE(model.set("iso_value", 0.5));
  const json before = model.document();

  CHECK_FALSE(model.load(dir / "missing.json"));
  CHECK(model.error().find("missing.json") != std::string::npos);
  std::ofstream(dir / "broken.json") << "{ \"iso_value\": 0.5,";
  CHECK_FALSE(model.load(dir / "broken.json"));
  CHECK(model.error().find("broken.json") != std::string::npos);
  std::ofstream(dir / "invalid.json") << R"({"kernel": {"type": "nonsense"}})";
  CHECK_FALSE(model.load(dir / "invalid.json"));
  CHECK(model.error().find("/kernel/type") != std::string::npos);
  CHECK(model.error().find("invalid.json") != std::string::npos);
  CHECK(model.document() == before);
}
