#pragma once
// Helpers shared by the subcommands: loading a configuration with overrides.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/config/config.hpp"

namespace surfrec::cli {

/// The configuration file (defaults when empty) with --set overrides applied, validated; config
/// errors name the file.
config::Settings load_settings(const std::string& config_path, const std::vector<std::string>& overrides,
                               nlohmann::json* raw = nullptr);

/// "12.3 MB"
std::string megabytes(std::uint64_t bytes);

}  // namespace surfrec::cli
