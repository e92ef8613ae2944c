// Plugin loading: where plugins are looked for, and the messages when one cannot be had.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "surfrec/core/plugin.hpp"

using namespace surfrec;

namespace {

void set_variable(const char* name, const char* value) {
#if defined(_WIN32)
  _putenv_s(name, value ? value : "");
#else
  if (value) setenv(name, value, 1);
  else unsetenv(name);
#endif
}

}  // namespace

TEST_CASE("plugin_candidates: the variable's file, then the built file, then beside the executable") {
  const std::filesystem::path built = "/somewhere/build/libsurfrec_example.so";
  set_variable("SURFREC_EXAMPLE_PLUGIN", nullptr);
  auto candidates = plugin_candidates("SURFREC_EXAMPLE_PLUGIN", built);
  REQUIRE(candidates.size() >= 1);
  CHECK(candidates[0] == built);
  if (candidates.size() == 2) CHECK(candidates[1].filename() == built.filename());
  CHECK(candidates.size() <= 2);

  set_variable("SURFREC_EXAMPLE_PLUGIN", "/chosen/libexample.so");
  candidates = plugin_candidates("SURFREC_EXAMPLE_PLUGIN", built);
  REQUIRE(candidates.size() >= 2);
  CHECK(candidates[0] == std::filesystem::path("/chosen/libexample.so"));
  CHECK(candidates[1] == built);

  // No built file (the build made no such plugin): only the variable's file.
  CHECK(plugin_candidates("SURFREC_EXAMPLE_PLUGIN", {}) ==
        std::vector<std::filesystem::path>{std::filesystem::path("/chosen/libexample.so")});

  set_variable("SURFREC_EXAMPLE_PLUGIN", "");  // empty: as if unset
  CHECK(plugin_candidates("SURFREC_EXAMPLE_PLUGIN", built)[0] == built);
  CHECK(plugin_candidates("SURFREC_EXAMPLE_PLUGIN", {}).empty());
  set_variable("SURFREC_EXAMPLE_PLUGIN", nullptr);
}

TEST_CASE("load_plugin_function: a missing plugin names every place tried and the variable to set") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "surfrec_plugin_test_missing";
  const PluginFunction f = load_plugin_function("the example plugin", {dir / "a.so", dir / "b.so"}, "example_entry",
                                                "SURFREC_EXAMPLE_PLUGIN");
  CHECK(f.address == nullptr);
  CHECK(f.error == "the example plugin was not found (looked for " + (dir / "a.so").string() + ", " +
                       (dir / "b.so").string() + "); set SURFREC_EXAMPLE_PLUGIN to its path");
}

TEST_CASE("load_plugin_function: a file that is no library is reported with the system's reason, not skipped") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "surfrec_plugin_test_bad";
  std::filesystem::create_directories(dir);
  const auto bad = dir / "not_a_library.so";
  std::ofstream(bad) << "this is text, not a shared library\n";
  const PluginFunction f =
      load_plugin_function("the example plugin", {dir / "absent.so", bad, dir / "later.so"}, "example_entry",
                           "SURFREC_EXAMPLE_PLUGIN");
  CHECK(f.address == nullptr);
  const std::string start = "the example plugin " + bad.string() + " could not be loaded: ";
  CHECK(f.error.substr(0, start.size()) == start);
  CHECK(f.error.size() > start.size());  // the system's reason follows
  std::filesystem::remove_all(dir);
}
