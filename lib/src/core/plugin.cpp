#include "surfrec/core/plugin.hpp"

#include <cstdlib>

#include "surfrec/core/platform.hpp"

namespace surfrec {

std::vector<std::filesystem::path> plugin_candidates(const char* env_var, const std::filesystem::path& built_file) {
  std::vector<std::filesystem::path> out;
  if (const char* env = std::getenv(env_var); env && *env) out.emplace_back(env);
  if (built_file.empty()) return out;  // the build made none: only the one the variable names
  out.push_back(built_file);
  const auto exe = platform::executable_path();
  if (!exe.empty()) out.push_back(exe.parent_path() / built_file.filename());
  return out;
}

PluginFunction load_plugin_function(std::string_view what, const std::vector<std::filesystem::path>& candidates,
                                    const char* symbol, const char* env_var) {
  PluginFunction found;
  std::string tried;
  for (const auto& candidate : candidates) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(candidate, ec)) {
      tried += (tried.empty() ? "" : ", ") + candidate.string();
      continue;
    }
    std::string reason;
    void* library = platform::load_library(candidate, reason);
    if (!library) {
      found.error = std::string(what) + " " + candidate.string() + " could not be loaded: " + reason;
      return found;
    }
    found.address = platform::library_symbol(library, symbol);
    if (!found.address) found.error = std::string(what) + " " + candidate.string() + " has no " + symbol;
    return found;
  }
  found.error = std::string(what) + " was not found (looked for " + tried + "); set " + env_var + " to its path";
  return found;
}

}  // namespace surfrec
