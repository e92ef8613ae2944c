#include "core/config_model.hpp"

#include <algorithm>
#include <exception>
#include <fstream>
#include <sstream>

#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"
#include "surfrec/post/post_step.hpp"
#include "surfrec/recon/surface_extractor.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

template <class I>
std::vector<config::ParamInfo> describe(const Registry<I>& registry, const std::string& type, const std::string& pointer) {
  const auto* entry = registry.find(type);
  if (!entry) return {};
  config::ParamReader reader(json::object(), pointer);
  try {
    (void)entry->factory(reader);
  } catch (const std::exception&) {
    // A factory that rejects empty params still recorded what it read up to then.
  }
  return reader.infos();
}

template <class I>
json default_params(const Registry<I>& registry, const std::string& type) {
  const auto* entry = registry.find(type);
  if (!entry) return json::object();
  config::ParamReader reader(json::object(), "/params");
  try {
    (void)entry->factory(reader);
  } catch (const std::exception&) {
  }
  json params = reader.effective();
  return params.is_null() ? json::object() : params;
}

template <class F>
auto with_registry(ComponentSlot slot, F&& f) {
  switch (slot) {
    case ComponentSlot::kernel: return f(kernels::kernel_registry());
    case ComponentSlot::neighbor_search: return f(neighbors::neighbor_search_registry());
    case ComponentSlot::level_set: return f(levelset::level_set_registry());
    case ComponentSlot::extractor: break;
  }
  return f(recon::extractor_registry());
}

std::vector<std::string> split_path(const std::string& dotted) {
  std::vector<std::string> parts;
  std::stringstream in(dotted);
  std::string part;
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

}  // namespace

const char* slot_key(ComponentSlot slot) {
  switch (slot) {
    case ComponentSlot::kernel: return "kernel";
    case ComponentSlot::neighbor_search: return "neighbor_search";
    case ComponentSlot::level_set: return "level_set";
    case ComponentSlot::extractor: return "extractor";
  }
  return "";
}

std::vector<std::string> component_types(ComponentSlot slot) {
  return with_registry(slot, [](const auto& r) { return r.names(); });
}

std::vector<std::string> post_step_types() { return post::post_step_registry().names(); }

std::string component_description(ComponentSlot slot, const std::string& type) {
  return with_registry(slot, [&](const auto& r) {
    const auto* e = r.find(type);
    return e ? e->description : std::string();
  });
}

std::string post_step_description(const std::string& type) {
  const auto* e = post::post_step_registry().find(type);
  return e ? e->description : std::string();
}

std::vector<config::ParamInfo> component_params(ComponentSlot slot, const std::string& type) {
  const std::string pointer = std::string("/") + slot_key(slot) + "/params";
  return with_registry(slot, [&](const auto& r) { return describe(r, type, pointer); });
}

std::vector<config::ParamInfo> post_step_params(const std::string& type) {
  return describe(post::post_step_registry(), type, "/postprocess/params");
}

ConfigModel::ConfigModel() { reset_to_defaults(); }

void ConfigModel::changed() {
  ++revision_;
  error_.clear();
}

void ConfigModel::reset_to_defaults() {
  config_ = config::build_settings(config::default_config()).effective;
  changed();
}

bool ConfigModel::assign(const json& config) {
  if (!config.is_object()) {
    error_ = "the configuration must be a JSON object";
    return false;
  }
  // Normalise a valid configuration to its effective form, so every parameter is editable;
  // an invalid one is kept as it is and validation() says what is wrong.
  try {
    config_ = config::build_settings(config).effective;
  } catch (const std::exception&) {
    config_ = config;
  }
  changed();
  return true;
}

bool ConfigModel::load(const fs::path& path) {
  json loaded;
  try {
    loaded = config::load_json_file(path);
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
  if (!loaded.is_object()) {
    error_ = io::display(path) + ": the configuration must be a JSON object";
    return false;
  }
  try {
    (void)config::build_settings(loaded);
  } catch (const std::exception& e) {
    error_ = std::string(e.what()) + " (in " + io::display(path) + ")";
    return false;
  }
  assign(loaded);
  path_ = path;
  return true;
}

bool ConfigModel::save(const fs::path& path) {
  const Validation& v = validation();
  if (!v.ok) {
    error_ = "cannot save an invalid configuration: " + v.message;
    return false;
  }
  json out = v.effective;
  if (config_.contains("cluster")) out["cluster"] = config_["cluster"];
  try {
    io::write_atomically(path, [&](const fs::path& temp) {
      std::ofstream file(temp, std::ios::binary);
      file << out.dump(2) << '\n';
      file.flush();
      if (!file) throw IoError(path, "write failed (disk full or no permission?)");
    });
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
  path_ = path;
  error_.clear();
  return true;
}

json ConfigModel::get(const std::string& dotted_path) const {
  const json* node = &config_;
  for (const auto& part : split_path(dotted_path)) {
    if (node->is_object()) {
      const auto it = node->find(part);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(part);
      } catch (const std::exception&) {
        return nullptr;
      }
      if (index >= node->size()) return nullptr;
      node = &(*node)[index];
    } else {
      return nullptr;
    }
  }
  return *node;
}

bool ConfigModel::set(const std::string& dotted_path, const json& value) {
  if (get(dotted_path) == value) return true;
  json copy = config_;
  try {
    config::apply_override(copy, dotted_path + "=" + value.dump());
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
  config_ = std::move(copy);
  changed();
  return true;
}

std::string ConfigModel::component_type(ComponentSlot slot) const {
  const json block = config_.value(slot_key(slot), json());
  if (block.is_string()) return block.get<std::string>();
  if (block.is_object() && block.contains("type") && block["type"].is_string()) return block["type"].get<std::string>();
  return "";
}

bool ConfigModel::set_component_type(ComponentSlot slot, const std::string& type) {
  const auto types = component_types(slot);
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    error_ = std::string("/") + slot_key(slot) + "/type: unknown type \"" + type + "\"; valid: " + join_names(types);
    return false;
  }
  if (component_type(slot) == type) return true;
  const json params = with_registry(slot, [&](const auto& r) { return default_params(r, type); });
  config_[slot_key(slot)] = json{{"type", type}, {"params", params}};
  changed();
  return true;
}

std::vector<config::ParamInfo> ConfigModel::params(ComponentSlot slot) const {
  return component_params(slot, component_type(slot));
}

std::size_t ConfigModel::post_step_count() const {
  const auto it = config_.find("postprocess");
  return it != config_.end() && it->is_array() ? it->size() : 0;
}

std::string ConfigModel::post_step_type(std::size_t index) const {
  if (index >= post_step_count()) return "";
  const json& step = config_["postprocess"][index];
  if (step.is_string()) return step.get<std::string>();
  if (step.is_object() && step.contains("type") && step["type"].is_string()) return step["type"].get<std::string>();
  return "";
}

bool ConfigModel::add_post_step(const std::string& type) {
  const auto types = post_step_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    error_ = "/postprocess: unknown step \"" + type + "\"; valid: " + (types.empty() ? "none in this build" : join_names(types));
    return false;
  }
  if (!config_.contains("postprocess") || !config_["postprocess"].is_array()) config_["postprocess"] = json::array();
  config_["postprocess"].push_back(json{{"type", type}, {"params", default_params(post::post_step_registry(), type)}});
  changed();
  return true;
}

bool ConfigModel::remove_post_step(std::size_t index) {
  if (index >= post_step_count()) {
    error_ = "/postprocess/" + std::to_string(index) + ": no such step";
    return false;
  }
  config_["postprocess"].erase(index);
  changed();
  return true;
}

bool ConfigModel::move_post_step(std::size_t index, bool earlier) {
  const std::size_t n = post_step_count();
  if (index >= n || (earlier && index == 0) || (!earlier && index + 1 >= n)) {
    error_ = "/postprocess/" + std::to_string(index) + ": cannot move this step";
    return false;
  }
  const std::size_t other = earlier ? index - 1 : index + 1;
  std::swap(config_["postprocess"][index], config_["postprocess"][other]);
  changed();
  return true;
}

bool ConfigModel::set_post_step_type(std::size_t index, const std::string& type) {
  if (index >= post_step_count()) {
    error_ = "/postprocess/" + std::to_string(index) + ": no such step";
    return false;
  }
  const auto types = post_step_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    error_ = "/postprocess/" + std::to_string(index) + "/type: unknown step \"" + type + "\"";
    return false;
  }
  if (post_step_type(index) == type) return true;
  config_["postprocess"][index] = json{{"type", type}, {"params", default_params(post::post_step_registry(), type)}};
  changed();
  return true;
}

std::vector<config::ParamInfo> ConfigModel::post_step_params_at(std::size_t index) const {
  return post_step_params(post_step_type(index));
}

const Validation& ConfigModel::validation() const {
  if (validated_revision_ == revision_) return validation_;
  Validation v;
  try {
    const config::Settings settings = config::build_settings(config_);
    v.ok = true;
    v.effective = settings.effective;
    v.hash = config::config_hash(settings.effective);
    v.format = settings.output.format;
  } catch (const std::exception& e) {
    v.ok = false;
    v.message = e.what();
  }
  validation_ = std::move(v);
  validated_revision_ = revision_;
  return validation_;
}

}  // namespace surfrec::viewer
