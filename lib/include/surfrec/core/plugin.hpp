#pragma once
/// \file
/// \brief Plugin modules: parts of surfrec linked with a large third-party library (OpenVDB,
/// OpenMesh) that a process loads only when it first uses them.
///
/// A plugin is a shared library exporting one C function. Its loader in the main library looks for
/// the file, loads it and looks the function up once; a process that never needs the plugin never
/// maps the third-party library, which costs start-up time and resident memory otherwise.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

/// \brief Marks a plugin's entry point, an exported C function:
/// `SURFREC_PLUGIN_EXPORT const char* surfrec_example_v1(...)`. Nothing may be thrown across it.
#if defined(_WIN32)
#define SURFREC_PLUGIN_EXPORT extern "C" __declspec(dllexport)
#else
#define SURFREC_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))
#endif

namespace surfrec {

/// \brief Where a plugin is looked for, in order: the file named by the environment variable
/// `env_var` (if set and not empty), `built_file` (the path the build made), and a file of the same
/// name beside the running executable (where an installed surfrec keeps its plugins). An empty
/// `built_file` (a build that made no such plugin) leaves only the variable's file.
std::vector<std::filesystem::path> plugin_candidates(const char* env_var, const std::filesystem::path& built_file);

/// \brief An exported function of a loaded plugin, or why it could not be had.
struct PluginFunction {
  void* address = nullptr;  ///< the function, or nullptr
  std::string error;        ///< set when `address` is nullptr: what failed, for the user
};

/// \brief Loads the first of `candidates` that is a file and looks up `symbol` in it.
///
/// `what` names the plugin in messages ("the OpenVDB plugin"); `env_var` is the variable the
/// message suggests for pointing at it. The first existing candidate is the one used: if it cannot
/// be loaded, the message says why (the system's reason) rather than trying the next.
PluginFunction load_plugin_function(std::string_view what, const std::vector<std::filesystem::path>& candidates,
                                    const char* symbol, const char* env_var);

}  // namespace surfrec
