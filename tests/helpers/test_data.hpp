#pragma once
// Locating test inputs: the shared simulator data and a scratch folder.

#include <filesystem>
#include <optional>
#include <string>

namespace surfrec::test {

/// The shared data folder (`../shared/data` beside the checkout), or nullopt when it is missing.
/// When missing, a test that needs it calls `require_shared_data()` which fails under CI=true and
/// otherwise reports a skip.
std::optional<std::filesystem::path> shared_data();

/// The shared data folder; if missing, fails the current test when CI=true, else prints a skip
/// message and returns nullopt (the test should then return).
std::optional<std::filesystem::path> require_shared_data(const char* test_name);

/// A fresh, empty scratch folder for one test.
std::filesystem::path scratch_dir(const std::string& name);

}  // namespace surfrec::test
