#pragma once
/// \file
/// \brief The JSON configuration the viewer edits: load/save, edits by dotted path, the component
/// types offered by the registries with their parameter metadata, and validation.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/config/param_reader.hpp"

namespace surfrec::viewer {

/// \brief The configuration blocks that hold one `{"type", "params"}` component.
enum class ComponentSlot { kernel, neighbor_search, level_set, extractor };

/// \brief The four slots in the order the pipeline uses them.
inline constexpr ComponentSlot all_component_slots[] = {ComponentSlot::kernel, ComponentSlot::neighbor_search,
                                                         ComponentSlot::level_set, ComponentSlot::extractor};

/// \brief The configuration key of a slot ("kernel", "neighbor_search", …).
const char* slot_key(ComponentSlot slot);

/// \brief The registered type names of a slot, alphabetical.
std::vector<std::string> component_types(ComponentSlot slot);
/// \brief The registered post-processing step names (empty in builds without them).
std::vector<std::string> post_step_types();
/// \brief The one-line description of a registered type ("" when unknown).
std::string component_description(ComponentSlot slot, const std::string& type);
/// \brief The description of a post-processing step type.
std::string post_step_description(const std::string& type);
/// \brief Parameter metadata of a type, from its factory called with empty params.
std::vector<config::ParamInfo> component_params(ComponentSlot slot, const std::string& type);
/// \brief Parameter metadata of a post-processing step type.
std::vector<config::ParamInfo> post_step_params(const std::string& type);

/// \brief Result of validating the configuration with config::build_settings().
struct Validation {
  bool ok = false;
  std::string message;          ///< the ConfigError text when not ok
  nlohmann::json effective;     ///< all defaults filled in (when ok)
  std::string hash;             ///< config::config_hash of `effective` (when ok)
  std::string format;           ///< mesh file extension (when ok)
};

/// \brief The configuration being edited.
///
/// Holds the JSON as the user has it (possibly invalid while being edited). Every change bumps
/// revision(), which is what triggers a re-run. Methods that can fail return false and set
/// error(); they never throw.
class ConfigModel {
 public:
  /// \brief Starts from the built-in defaults with every component's params filled in.
  ConfigModel();

  /// \brief The configuration as edited.
  const nlohmann::json& document() const { return config_; }
  /// \brief Increases with every change.
  std::uint64_t revision() const { return revision_; }
  /// \brief The file last loaded or saved (empty: none).
  const std::filesystem::path& path() const { return path_; }
  /// \brief The last failure of load/save/set (empty after a success).
  const std::string& error() const { return error_; }

  /// \brief Replaces the configuration (used by load and by tests).
  bool assign(const nlohmann::json& config);
  /// \brief Resets to the defaults.
  void reset_to_defaults();
  /// \brief Reads a JSON file; an unreadable or invalid file leaves the current configuration.
  bool load(const std::filesystem::path& path);
  /// \brief Writes the effective configuration (all defaults filled in) atomically, so that
  /// `surfrec frame FILE` reproduces the viewer's result. Fails when the configuration is invalid.
  bool save(const std::filesystem::path& path);

  /// \brief The value at a dotted path such as "kernel.params.x" (null when absent).
  nlohmann::json get(const std::string& dotted_path) const;
  /// \brief Sets a value by dotted path (as `--set path=value` does); no-op (and no new revision) if unchanged.
  bool set(const std::string& dotted_path, const nlohmann::json& value);

  /// \brief The type selected in a slot ("" if the block is malformed).
  std::string component_type(ComponentSlot slot) const;
  /// \brief Selects another type; its params are reset to that type's defaults.
  bool set_component_type(ComponentSlot slot, const std::string& type);
  /// \brief Parameter metadata of the selected type.
  std::vector<config::ParamInfo> params(ComponentSlot slot) const;

  /// \brief Number of post-processing steps.
  std::size_t post_step_count() const;
  /// \brief Type of step `index`.
  std::string post_step_type(std::size_t index) const;
  /// \brief Appends a step of `type` with default params.
  bool add_post_step(const std::string& type);
  /// \brief Removes step `index`.
  bool remove_post_step(std::size_t index);
  /// \brief Moves step `index` one place earlier (`earlier`) or later.
  bool move_post_step(std::size_t index, bool earlier);
  /// \brief Changes the type of step `index`, resetting its params.
  bool set_post_step_type(std::size_t index, const std::string& type);
  /// \brief Parameter metadata of step `index`.
  std::vector<config::ParamInfo> post_step_params_at(std::size_t index) const;

  /// \brief Validates the current configuration (cached per revision).
  const Validation& validation() const;

 private:
  void changed();
  nlohmann::json config_;
  std::uint64_t revision_ = 1;
  std::filesystem::path path_;
  std::string error_;
  mutable Validation validation_;
  mutable std::uint64_t validated_revision_ = 0;
};

}  // namespace surfrec::viewer
