#include "helpers/test_data.hpp"

#include <cstdlib>
#include <iostream>

#include <doctest/doctest.h>

namespace surfrec::test {

std::optional<std::filesystem::path> shared_data() {
  std::filesystem::path dir = SURFREC_SHARED_DATA;
  if (const char* env = std::getenv("SURFREC_SHARED_DATA")) dir = env;
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) return std::filesystem::weakly_canonical(dir);
  return std::nullopt;
}

std::optional<std::filesystem::path> require_shared_data(const char* test_name) {
  auto dir = shared_data();
  if (dir) return dir;
  const char* ci = std::getenv("CI");
  if (ci && std::string(ci) == "true") {
    FAIL("shared data folder " << SURFREC_SHARED_DATA << " is missing, and CI=true requires it (" << test_name << ")");
  } else {
    std::cerr << "SKIPPED " << test_name << ": shared data folder " << SURFREC_SHARED_DATA << " not found\n";
  }
  return std::nullopt;
}

std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SURFREC_TEST_TMP) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace surfrec::test
