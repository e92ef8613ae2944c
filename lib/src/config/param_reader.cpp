#include "surfrec/config/param_reader.hpp"

#include <algorithm>
#include <cmath>

#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"

namespace surfrec::config {

namespace {
std::string format_number(double v) {
  std::string s = nlohmann::json(v).dump();
  return s;
}
}  // namespace

ParamReader::ParamReader(const nlohmann::json& params, std::string pointer)
    : params_(params.is_null() ? nlohmann::json::object() : params), pointer_(std::move(pointer)) {
  if (!params_.is_object()) throw ConfigError(pointer_, "must be an object, got " + params_.dump());
}

const nlohmann::json* ParamReader::find(const std::string& key) {
  auto it = params_.find(key);
  return it == params_.end() ? nullptr : &*it;
}

double ParamReader::number(const std::string& key, double default_value, double min, double max,
                           const std::string& description, bool min_exclusive, bool max_exclusive) {
  infos_.push_back({key, "number", default_value, min, max, {}, description, min_exclusive, {}, max_exclusive});
  const nlohmann::json* v = find(key);
  if (!v) return default_value;
  if (!v->is_number()) throw ConfigError(pointer_ + "/" + key, "must be a number, got " + v->dump());
  const double x = v->get<double>();
  const bool low = min_exclusive ? !(x > min) : !(x >= min);
  const bool high = max_exclusive ? !(x < max) : !(x <= max);
  if (!std::isfinite(x) || low || high)
    throw ConfigError(pointer_ + "/" + key, "value " + v->dump() + " is outside " +
                                                (min_exclusive ? "(" : "[") + format_number(min) + ", " +
                                                format_number(max) + (max_exclusive ? ")" : "]"));
  return x;
}

long long ParamReader::integer(const std::string& key, long long default_value, long long min, long long max,
                               const std::string& description) {
  infos_.push_back({key, "integer", default_value, static_cast<double>(min), static_cast<double>(max), {}, description, false, {}});
  const nlohmann::json* v = find(key);
  if (!v) return default_value;
  if (!v->is_number_integer()) throw ConfigError(pointer_ + "/" + key, "must be an integer, got " + v->dump());
  const long long x = v->get<long long>();
  if (x < min || x > max)
    throw ConfigError(pointer_ + "/" + key,
                      "value " + std::to_string(x) + " is outside [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return x;
}

bool ParamReader::boolean(const std::string& key, bool default_value, const std::string& description) {
  infos_.push_back({key, "boolean", default_value, 0, 1, {}, description, false, {}});
  const nlohmann::json* v = find(key);
  if (!v) return default_value;
  if (!v->is_boolean()) throw ConfigError(pointer_ + "/" + key, "must be true or false, got " + v->dump());
  return v->get<bool>();
}

std::string ParamReader::choice(const std::string& key, const std::string& default_value,
                                const std::vector<std::string>& choices, const std::string& description) {
  infos_.push_back({key, "choice", default_value, 0, 0, choices, description, false, {}});
  const nlohmann::json* v = find(key);
  if (!v) return default_value;
  if (v->is_string())
    for (const auto& c : choices)
      if (c == v->get<std::string>()) return c;
  throw ConfigError(pointer_ + "/" + key, "must be one of " + join_names(choices) + ", got " + v->dump());
}

std::vector<std::string> ParamReader::string_list(const std::string& key, const std::vector<std::string>& default_value,
                                                 const std::string& all_value, const std::vector<std::string>& allowed,
                                                 const std::string& description) {
  const nlohmann::json default_json =
      default_value.size() == 1 && default_value[0] == all_value ? nlohmann::json(all_value) : nlohmann::json(default_value);
  infos_.push_back({key, "string_list", default_json, 0, 0, allowed, description, false, all_value});
  const nlohmann::json* v = find(key);
  if (!v) return default_value;
  const std::string expected = "must be " + (all_value.empty() ? std::string() : "\"" + all_value + "\" or ") +
                               "a non-empty list of names";
  if (!all_value.empty() && v->is_string() && v->get<std::string>() == all_value) return {all_value};
  if (!v->is_array() || v->empty()) throw ConfigError(pointer_ + "/" + key, expected + ", got " + v->dump());
  std::vector<std::string> names;
  for (const auto& item : *v) {
    if (!item.is_string() || item.get<std::string>().empty())
      throw ConfigError(pointer_ + "/" + key, expected + ", got " + v->dump());
    const std::string name = item.get<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), name) == allowed.end())
      throw ConfigError(pointer_ + "/" + key, "\"" + name + "\" is not one of " + join_names(allowed));
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  return names;
}

std::optional<std::array<double, 3>> ParamReader::vector3(const std::string& key, double min, double max,
                                                         const std::string& description) {
  infos_.push_back({key, "vector3", nullptr, min, max, {}, description, false, {}});
  const nlohmann::json* v = find(key);
  if (!v || v->is_null() || (v->is_array() && v->empty())) return std::nullopt;
  if (!v->is_array() || v->size() != 3)
    throw ConfigError(pointer_ + "/" + key, "must be a point [x, y, z], null or [], got " + v->dump());
  std::array<double, 3> point{};
  for (std::size_t k = 0; k < 3; ++k) {
    const nlohmann::json& c = (*v)[k];
    if (!c.is_number()) throw ConfigError(pointer_ + "/" + key, "must be a point [x, y, z] of numbers, got " + v->dump());
    point[k] = c.get<double>();
    if (!std::isfinite(point[k]) || point[k] < min || point[k] > max)
      throw ConfigError(pointer_ + "/" + key, "component " + std::to_string(k) + " = " + format_number(point[k]) +
                                                  " is outside [" + format_number(min) + ", " + format_number(max) + "]");
  }
  return point;
}

nlohmann::json ParamReader::effective() const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& info : infos_) {
    auto it = params_.find(info.key);
    out[info.key] = it == params_.end() ? info.default_value : *it;
    // "Not set" has one spelling in the effective configuration (and its hash): null.
    if (info.kind == "vector3" && out[info.key].is_array() && out[info.key].empty()) out[info.key] = nullptr;
  }
  return out;
}

void ParamReader::mark_output_neutral(const std::string& key) {
  for (auto& info : infos_)
    if (info.key == key) info.affects_output = false;
}

void ParamReader::finish() const {
  for (auto it = params_.begin(); it != params_.end(); ++it) {
    bool known = false;
    for (const auto& info : infos_) known = known || info.key == it.key();
    if (!known) {
      std::vector<std::string> valid;
      for (const auto& info : infos_) valid.push_back(info.key);
      throw ConfigError(pointer_ + "/" + it.key(),
                        "unknown parameter; valid: " + (valid.empty() ? std::string("none") : join_names(valid)));
    }
  }
}

}  // namespace surfrec::config
