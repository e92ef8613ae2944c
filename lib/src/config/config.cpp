#include "surfrec/config/config.hpp"
#include "surfrec/core/platform.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/volume_io.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec::config {

using nlohmann::json;

TopLevelSettings read_top_level(ParamReader& reader) {
  TopLevelSettings t;
  t.particle_radius = reader.number("particle_radius", 0.025, 0, 1e30,
                                    "r, the particle radius, absolute (world units); every other length is a multiple of it",
                                    true);
  t.smoothing_length = reader.number("smoothing_length", 2.0, 0, 100,
                                     "l in multiples of r: h = l·r, kernel support 2h (2.0 is usual)", true);
  t.cube_size = reader.number("cube_size", 1.0, 0, 100,
                              "grid spacing in multiples of r (0.5–1.0 typical; smaller keeps thin sheets and spray); "
                              "the kernel support 2h may span at most 64 cubes",
                              true);
  t.iso_value = reader.number("iso_value", 0.6, 0, 1, "c of the level set Φ = Σ_j W/ρ_j − c (0.6 is usual)", true, true);
  t.memory_budget_mb = reader.number(
      "memory_budget_mb", 0, 0, 1e9,
      "largest working set of one frame, in MB (0: 80 % of physical memory, or of the Slurm job's); a frame that "
      "would need more fails before allocating, naming what and the parameter to change");
  reader.mark_output_neutral("memory_budget_mb");
  const double support_cubes = 2 * t.smoothing_length / t.cube_size;
  if (support_cubes > levelset::max_support_cubes)
    throw ConfigError(reader.pointer_of("cube_size"),
                      "cube_size " + json(t.cube_size).dump() + " is too small for smoothing_length " +
                          json(t.smoothing_length).dump() + ": the kernel support 2h would span " +
                          json(support_cubes).dump() + " cubes, at most " +
                          std::to_string(static_cast<int>(levelset::max_support_cubes)) + " are supported");
  return t;
}

std::vector<ParamInfo> top_level_params() {
  ParamReader reader(json::object(), "");
  (void)read_top_level(reader);
  return reader.infos();
}

json default_config() {
  json config = json::object();
  for (const ParamInfo& info : top_level_params()) config[info.key] = info.default_value;
  config.update(json{
      {"kernel", {{"type", "cubic_spline"}, {"params", json::object()}}},
      {"neighbor_search", {{"type", "sorted_grid"}, {"params", json::object()}}},
      {"level_set", {{"type", "sph"}, {"params", json::object()}}},
      {"extractor", {{"type", "marching_cubes"}, {"params", json::object()}}},
      {"postprocess", json::array()},
      {"output", {{"format", "vtk"}, {"binary", true}}},
      {"particle_filter", {{"aabb_min", nullptr}, {"aabb_max", nullptr}, {"min_neighbors", 0}, {"droplets", "drop"}}},
  });
  return config;
}

recon::ParticleFilterSettings read_particle_filter(ParamReader& reader) {
  constexpr double kFar = 1e30;  // world units; beyond any simulation, within float
  const auto corner = [](const std::array<double, 3>& c) {
    return Vec3f{static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
  };
  recon::ParticleFilterSettings s;
  const auto low = reader.vector3("aabb_min", -kFar, kFar,
                                  "lower corner [x, y, z] of the particle box, world units: particles outside the box "
                                  "are dropped before the reconstruction; null or []: unbounded below");
  const auto high = reader.vector3("aabb_max", -kFar, kFar,
                                   "upper corner [x, y, z] of the particle box, world units; null or []: unbounded above");
  if (low && high)
    for (std::size_t k = 0; k < 3; ++k)
      if ((*high)[k] < (*low)[k])
        throw ConfigError(reader.pointer_of("aabb_max"),
                          std::string("lies below aabb_min on the ") + "xyz"[k] + " axis (" + json((*high)[k]).dump() +
                              " < " + json((*low)[k]).dump() + ")");
  if (low) s.box_min = corner(*low);
  if (high) s.box_max = corner(*high);
  s.min_neighbors = static_cast<std::uint32_t>(reader.integer(
      "min_neighbors", 0, 0, 100000,
      "particles with fewer other particles than this within the kernel support 2h (among those in the box) are "
      "droplets, left out of the level set; 0: off"));
  const std::string mode = reader.choice("droplets", "drop", {"drop", "spray"},
                                         "\"drop\": droplets are left out; \"spray\": left out as well, and listed as "
                                         "spray points in the frame metrics (count, input indices and positions of the "
                                         "first 10000)");
  s.droplets = mode == "spray" ? recon::DropletMode::spray : recon::DropletMode::drop;
  return s;
}

std::vector<ParamInfo> particle_filter_params() {
  ParamReader reader(json::object(), "/particle_filter");
  (void)read_particle_filter(reader);
  return reader.infos();
}

namespace {

constexpr int kMaxJsonDepth = 64;
constexpr std::uintmax_t kMaxConfigBytes = 16u << 20;

// The deepest nesting of objects and arrays in JSON text (brackets inside strings do not count).
// The parsed values are later copied, compared and printed recursively, so depth is bounded first.
int json_depth(std::string_view text) {
  int depth = 0, max_depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (in_string) {
      if (ch == '\\') ++i;
      else if (ch == '"') in_string = false;
    } else if (ch == '"') {
      in_string = true;
    } else if (ch == '{' || ch == '[') {
      max_depth = std::max(max_depth, ++depth);
    } else if (ch == '}' || ch == ']') {
      --depth;
    }
  }
  return max_depth;
}

}  // namespace

json load_json_file(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxConfigBytes)
    throw IoError(path, "is " + std::to_string(size >> 20) + " MB; a configuration file may have at most " +
                            std::to_string(kMaxConfigBytes >> 20) + " MB");
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(path);
  return parse_json_text(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path);
}

json parse_json_text(std::string_view text, const std::filesystem::path& path) {
  if (text.size() > kMaxConfigBytes)
    throw IoError(path, "is " + std::to_string(text.size() >> 20) + " MB; a configuration file may have at most " +
                            std::to_string(kMaxConfigBytes >> 20) + " MB");
  try {
    const int depth = json_depth(text);
    if (depth > kMaxJsonDepth)
      throw IoError(path, "JSON is nested " + std::to_string(depth) + " levels deep (at most " +
                              std::to_string(kMaxJsonDepth) + ")");
    return json::parse(text);
  } catch (const json::out_of_range& e) {
    // Numbers beyond double ("1e309") are the parser's out_of_range 406, not a parse_error.
    const std::string what = e.what();
    const auto at = what.find("number overflow");
    throw IoError(path, "invalid JSON: " + (at == std::string::npos ? what : what.substr(at)));
  } catch (const json::parse_error& e) {
    // Turn the byte position into a line and column.
    const std::size_t at = std::min<std::size_t>(e.byte, text.size());
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < at; ++i) {
      if (text[i] == '\n') ++line, column = 1;
      else ++column;
    }
    std::string what = e.what();
    const auto colon = what.find("syntax error");
    throw IoError::at_line(path, "invalid JSON at column " + std::to_string(column) + ": " +
                                     (colon == std::string::npos ? what : what.substr(colon)),
                           line);
  }
}

void apply_override(json& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("", "override \"" + assignment + "\" is not of the form path=value (e.g. kernel.type=poly6)");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  try {
    (void)json(assignment).dump();  // JSON text must be UTF-8; the file parser checks that, here we must
  } catch (const json::type_error&) {
    throw ConfigError("", "override " + json(assignment).dump(-1, ' ', false, json::error_handler_t::replace) +
                              " is not valid UTF-8 text");
  }
  const int depth = json_depth(text);
  if (depth > kMaxJsonDepth) {
    std::string where = "/" + path;
    std::replace(where.begin(), where.end(), '.', '/');
    throw ConfigError(where, "the value is nested " + std::to_string(depth) + " levels deep (at most " +
                                 std::to_string(kMaxJsonDepth) + ")");
  }
  json value;
  try {
    value = json::parse(text);
  } catch (const json::exception&) {  // not JSON (parse_error) or a number beyond double (out_of_range)
    value = text;
  }
  std::string pointer;
  std::stringstream parts(path);
  std::string part;
  json* node = &config;
  std::vector<std::string> segments;
  while (std::getline(parts, part, '.')) segments.push_back(part);
  for (std::size_t s = 0; s < segments.size(); ++s) {
    pointer += "/" + segments[s];
    if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(segments[s]);
      } catch (...) {
        throw ConfigError(pointer, "is a list; use a number to pick an element");
      }
      if (index >= node->size()) throw ConfigError(pointer, "no such list element");
      node = &(*node)[index];
      continue;
    }
    if (node->is_null()) *node = json::object();  // a block the file leaves to its defaults
    if (!node->is_object()) throw ConfigError(pointer, "cannot set a key inside a non-object value");
    node = &(*node)[segments[s]];
  }
  *node = value;
}

namespace {

// Copies `config` over the defaults, reporting unknown top-level keys.
json merged_with_defaults(const json& config) {
  if (!config.is_object()) throw ConfigError("", "the configuration must be a JSON object");
  json out = default_config();
  std::vector<std::string> valid;
  for (auto it = out.begin(); it != out.end(); ++it) valid.push_back(it.key());
  for (auto it = config.begin(); it != config.end(); ++it) {
    if (it.key() == "cluster" || it.key() == "$schema" || it.key() == "comment") {
      out[it.key()] = it.value();
      continue;
    }
    if (!out.contains(it.key())) throw ConfigError("/" + it.key(), "unknown key; valid: " + join_names(valid));
    json value = it.value();
    // A component block without "type" (e.g. made by --set extractor.params.ambiguity=...) sets
    // parameters of the default component.
    if (value.is_object() && !value.contains("type") && out[it.key()].is_object() && out[it.key()].contains("type"))
      value["type"] = out[it.key()]["type"];
    out[it.key()] = std::move(value);
  }
  return out;
}

// The top-level scalar keys of `config` (the ones read_top_level() reads) as their own object.
json top_level_of(const json& config) {
  json values = json::object();
  for (const ParamInfo& info : top_level_params())
    if (const auto it = config.find(info.key); it != config.end()) values[info.key] = *it;
  return values;
}

template <class I>
std::unique_ptr<I> build_component(const Registry<I>& registry, json& block, const std::string& key) {
  const std::string pointer = "/" + key;
  if (block.is_string()) block = json{{"type", block}, {"params", json::object()}};
  if (!block.is_object()) throw ConfigError(pointer, "must be an object {\"type\": ..., \"params\": {...}}");
  for (auto it = block.begin(); it != block.end(); ++it)
    if (it.key() != "type" && it.key() != "params")
      throw ConfigError(pointer + "/" + it.key(), "unknown key; valid: type, params");
  if (!block.contains("type") || !block["type"].is_string())
    throw ConfigError(pointer + "/type", "missing; one of " + join_names(registry.names()));
  const std::string type = block["type"].get<std::string>();
  const auto* entry = registry.find(type);
  if (!entry) throw ConfigError(pointer + "/type", "unknown type \"" + type + "\"; valid: " + join_names(registry.names()));
  ParamReader reader(block.value("params", json::object()), pointer + "/params");
  auto component = entry->factory(reader);
  reader.finish();
  block["params"] = reader.effective();
  return component;
}

}  // namespace

Settings build_settings(const json& config) {
  Settings s;
  s.effective = merged_with_defaults(config);
  json& e = s.effective;
  ParamReader top_reader(top_level_of(e), "");
  const TopLevelSettings top = read_top_level(top_reader);
  e.update(top_reader.effective());  // the five keys with their defaults filled in
  const double r = top.particle_radius, l = top.smoothing_length, cube = top.cube_size, iso = top.iso_value;
  const double budget = top.memory_budget_mb;

  recon::Pipeline& p = s.pipeline;
  p.params.particle_radius = static_cast<float>(r);
  p.params.smoothing_length = static_cast<float>(l * r);
  p.params.cube_size = static_cast<float>(cube * r);
  p.params.iso_value = static_cast<float>(iso);
  p.params.memory_budget_bytes =
      budget > 0 ? static_cast<std::uint64_t>(budget * 1024.0 * 1024.0) : platform::default_memory_budget_bytes();
  p.kernel = build_component(kernels::kernel_registry(), e["kernel"], "kernel");
  p.neighbor_search = build_component(neighbors::neighbor_search_registry(), e["neighbor_search"], "neighbor_search");
  p.level_set = build_component(levelset::level_set_registry(), e["level_set"], "level_set");
  p.extractor = build_component(recon::extractor_registry(), e["extractor"], "extractor");

  json& filter = e["particle_filter"];
  ParamReader filter_reader(filter, "/particle_filter");
  p.particle_filter = read_particle_filter(filter_reader);
  filter_reader.finish();
  filter = filter_reader.effective();

  json& steps = e["postprocess"];
  if (!steps.is_array()) throw ConfigError("/postprocess", "must be a list of {\"type\", \"params\"} steps");
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (post::post_step_registry().names().empty())
      throw ConfigError("/postprocess/" + std::to_string(k) + "/type",
                        "post-processing steps are not available in this build (built without the surfrec_post module)");
    p.post_steps.push_back(build_component(post::post_step_registry(), steps[k], "postprocess/" + std::to_string(k)));
  }

  json& out = e["output"];
  if (!out.is_object()) throw ConfigError("/output", "must be an object");
  for (auto it = out.begin(); it != out.end(); ++it)
    if (it.key() != "format" && it.key() != "binary") throw ConfigError("/output/" + it.key(), "unknown key; valid: format, binary");
  if (out.contains("format")) {
    if (!out["format"].is_string()) throw ConfigError("/output/format", "must be a string such as \"vtk\" or \"ply\"");
    s.output.format = out["format"].get<std::string>();
    if (!s.output.format.empty() && s.output.format[0] == '.') s.output.format.erase(0, 1);
    auto writable = io::mesh_formats().writable_extensions();
    for (const auto& volume : io::volume_formats().extensions()) writable.push_back(volume);
    bool known = false;
    for (const auto& w : writable) known = known || w == "." + s.output.format;
    if (!known) throw ConfigError("/output/format", "cannot write \"" + s.output.format + "\"; valid: " + join_names(writable));
  }
  if (out.contains("binary")) {
    if (!out["binary"].is_boolean()) throw ConfigError("/output/binary", "must be true or false");
    s.output.binary = out["binary"].get<bool>();
  }
  out = {{"format", s.output.format}, {"binary", s.output.binary}};
  p.keep_level_set = io::is_volume_path("volume." + s.output.format);
  return s;
}

namespace {
// Without a droplet filter (min_neighbors 0) its mode changes nothing and is not hashed; a section
// that then filters nothing is erased, leaving the hash as it was before the section existed.
void erase_inactive_particle_filter(json& relevant) {
  const auto filter = relevant.find("particle_filter");
  if (filter == relevant.end() || !filter->is_object()) return;
  const auto min_neighbors = filter->find("min_neighbors");
  if (min_neighbors == filter->end() || *min_neighbors == json(0)) filter->erase("droplets");
  json defaults = default_config()["particle_filter"];
  defaults.erase("droplets");
  if (*filter == defaults) relevant.erase(filter);
}
}  // namespace

namespace {
// Removes from `params` the keys the schema marks as not changing the output.
void erase_output_neutral(json& params, const std::vector<ParamInfo>& infos) {
  if (!params.is_object()) return;
  for (const ParamInfo& info : infos)
    if (!info.affects_output) params.erase(info.key);
}

void erase_output_neutral_component(json& block, std::string_view slot) {
  if (!block.is_object() || !block.contains("type") || !block["type"].is_string()) return;
  if (const auto params = block.find("params"); params != block.end())
    erase_output_neutral(*params, component_params(slot, block["type"].get<std::string>()));
}
}  // namespace

std::vector<ParamInfo> component_params(std::string_view slot, const std::string& type) {
  const auto describe = [&](const auto& registry) {
    const auto* entry = registry.find(type);
    if (!entry) return std::vector<ParamInfo>{};
    ParamReader reader(json::object(), "/" + std::string(slot) + "/params");
    (void)entry->factory(reader);
    return reader.infos();
  };
  if (slot == "kernel") return describe(kernels::kernel_registry());
  if (slot == "neighbor_search") return describe(neighbors::neighbor_search_registry());
  if (slot == "level_set") return describe(levelset::level_set_registry());
  if (slot == "extractor") return describe(recon::extractor_registry());
  if (slot == "postprocess") return describe(post::post_step_registry());
  return {};
}

std::string config_hash(const json& effective) {
  json relevant = effective;
  erase_inactive_particle_filter(relevant);
  // Sections about running and naming, not about the mesh.
  for (const char* key : {"output", "cluster", "comment", "$schema"}) relevant.erase(key);
  // Whatever the schema marks as changing the speed only (memory_budget_mb, a level set's simd …).
  erase_output_neutral(relevant, top_level_params());
  for (const char* slot : {"kernel", "neighbor_search", "level_set", "extractor"})
    if (const auto block = relevant.find(slot); block != relevant.end()) erase_output_neutral_component(*block, slot);
  if (const auto steps = relevant.find("postprocess"); steps != relevant.end() && steps->is_array())
    for (json& step : *steps) erase_output_neutral_component(step, "postprocess");
  const std::string text = relevant.dump();
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%08x", static_cast<unsigned>((h >> 32) ^ h));
  return buffer;
}

}  // namespace surfrec::config
