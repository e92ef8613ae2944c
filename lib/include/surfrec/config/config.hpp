#pragma once
/// \file
/// \brief The JSON configuration shared by the CLI and the viewer: loading, overrides,
/// validation, and building the pipeline from it.
///
/// Top-level keys (lengths in multiples of the particle radius, like splashsurf):
/// `particle_radius` (absolute r), `smoothing_length` (l: h = l·r, kernel support 2h),
/// `cube_size` (grid spacing in r), `iso_value` (c of eq. 12), `memory_budget_mb`, then one
/// `{"type", "params"}` block each for `kernel`, `neighbor_search`, `level_set`, `extractor`,
/// a list `postprocess`, `output` settings, and the `particle_filter` section (in world units:
/// `aabb_min`, `aabb_max`, `min_neighbors`, `droplets`; see read_particle_filter()).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/recon/particle_filter.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace surfrec::config {

/// \brief How and where meshes are written.
struct OutputSettings {
  std::string format = "vtk";  ///< file extension without the dot: a registered mesh format ("vtk", "ply", "vtp", "obj") or volume format ("vdb": the level set instead of the mesh)
  bool binary = true;          ///< binary (true) or ASCII files
};

/// \brief A validated configuration: the effective JSON (all defaults filled in) and what it builds.
/// \ingroup config
struct Settings {
  nlohmann::json effective;
  recon::Pipeline pipeline;
  OutputSettings output;
};

/// \brief The top-level numbers of a configuration, as given (lengths in multiples of r).
struct TopLevelSettings {
  double particle_radius = 0;   ///< r, world units
  double smoothing_length = 0;  ///< l: h = l·r
  double cube_size = 0;         ///< grid spacing in multiples of r
  double iso_value = 0;         ///< c of eq. 12
  double memory_budget_mb = 0;  ///< 0: a share of physical memory
};

/// \brief Reads the top-level numbers (`particle_radius`, `smoothing_length`, `cube_size`,
/// `iso_value`, `memory_budget_mb`): their one description, default and range, for validation,
/// default_config(), the configuration reference, the viewer and the Python module alike.
/// \throw ConfigError naming the key, also when the kernel support 2h would span more than
/// levelset::max_support_cubes cubes (`/cube_size`).
TopLevelSettings read_top_level(ParamReader& reader);

/// \brief What the top-level numbers are (read_top_level() of `{}`).
std::vector<ParamInfo> top_level_params();

/// \brief The parameters of component `type` in `slot` ("kernel", "neighbor_search", "level_set",
/// "extractor" or "postprocess"), as its factory reads them; empty for an unknown slot or type.
std::vector<ParamInfo> component_params(std::string_view slot, const std::string& type);

/// \brief The built-in defaults as JSON (what `configs/default.json` holds).
nlohmann::json default_config();

/// \brief Reads a JSON file.
/// \throw IoError naming the file and the line/column of a syntax error.
nlohmann::json load_json_file(const std::filesystem::path& path);

/// \brief Parses JSON text with the same limits and messages as load_json_file; `origin` names
/// the text in errors (the file it came from, or a description such as "the editor").
/// \throw IoError naming `origin`, for text over the size or depth limit or with a syntax error.
nlohmann::json parse_json_text(std::string_view text, const std::filesystem::path& origin);

/// \brief Applies an override `dotted.path=value` (e.g. `kernel.type=wendland_c2`); the value is
/// parsed as JSON when it is valid JSON, otherwise taken as a string.
/// \throw ConfigError if the assignment is malformed or the path does not exist in the defaults.
void apply_override(nlohmann::json& config, const std::string& assignment);

/// \brief Validates `config` (unknown keys, types, ranges) and builds the pipeline, before any
/// large allocation.
/// \throw ConfigError naming the JSON pointer of the first problem.
Settings build_settings(const nlohmann::json& config);

/// \brief Reads the `"particle_filter"` section: `aabb_min`, `aabb_max` (corners [x, y, z] of the
/// particle box in world units; null or [] leave that side unbounded), `min_neighbors` (particles
/// with fewer other particles within the kernel support 2h are droplets; 0: off) and `droplets`
/// (`"drop"`, or `"spray"`: dropped as well and listed in the frame metrics).
/// \throw ConfigError naming the key, e.g. `/particle_filter/aabb_max` when it lies below
/// `aabb_min` on an axis.
recon::ParticleFilterSettings read_particle_filter(ParamReader& reader);

/// \brief What the `"particle_filter"` keys are (read_particle_filter() of `{}`), for the
/// configuration reference and the viewer.
std::vector<ParamInfo> particle_filter_params();

/// \brief Eight hex digits identifying everything in the effective config that changes the mesh;
/// used in output file names. Left out: the sections `output`, `cluster` and `comment`, every
/// parameter the schema marks as not changing the output (ParamInfo::affects_output: e.g.
/// `memory_budget_mb`, the `sph` level set's `simd`), and a `particle_filter` section that filters
/// nothing (so that hashes from before the section existed stay the same).
std::string config_hash(const nlohmann::json& effective);

}  // namespace surfrec::config
