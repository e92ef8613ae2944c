#include "cli_common.hpp"

#include <cstdio>

#include "surfrec/core/error.hpp"

namespace surfrec::cli {

config::Settings load_settings(const std::string& config_path, const std::vector<std::string>& overrides,
                               nlohmann::json* raw) {
  nlohmann::json config = config_path.empty() ? config::default_config() : config::load_json_file(config_path);
  for (const auto& assignment : overrides) config::apply_override(config, assignment);
  if (raw) *raw = config;
  try {
    return config::build_settings(config);
  } catch (const ConfigError& e) {
    if (config_path.empty()) throw;
    const std::string what = e.what();
    throw ConfigError(e.pointer(), what.substr(what.find(": ") + 2) + " (in " + config_path + ")");
  }
}

std::string megabytes(std::uint64_t bytes) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f MB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return buffer;
}

}  // namespace surfrec::cli
