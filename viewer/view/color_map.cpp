#include "color_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "surfrec/core/error.hpp"

namespace surfrec::viewer {
namespace {

// A map is a list of colours at evenly spaced positions, linearly interpolated in RGB.
struct ColorMap {
  const char* name;
  std::vector<glm::vec3> control_points;
};

const std::vector<ColorMap>& all_maps() {
  static const std::vector<ColorMap> maps = {
      // Diverging: saturated blue, a light neutral grey in the middle, saturated red.
      {"cool_warm",
       {{0.24f, 0.32f, 0.78f},
        {0.52f, 0.63f, 0.93f},
        {0.87f, 0.87f, 0.87f},
        {0.94f, 0.58f, 0.46f},
        {0.72f, 0.06f, 0.16f}}},
      // Black body like: black, dark red, orange, yellow, white.
      {"heat",
       {{0.00f, 0.00f, 0.00f},
        {0.55f, 0.05f, 0.00f},
        {0.90f, 0.35f, 0.00f},
        {1.00f, 0.80f, 0.15f},
        {1.00f, 1.00f, 1.00f}}},
      // Sequential with steadily rising luminance: deep blue, blue, teal, green, yellow.
      {"blue_green_yellow",
       {{0.15f, 0.10f, 0.35f},
        {0.15f, 0.35f, 0.60f},
        {0.10f, 0.58f, 0.55f},
        {0.40f, 0.75f, 0.35f},
        {0.98f, 0.90f, 0.20f}}},
      {"gray", {{0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}}},
  };
  return maps;
}

std::string joined_names() {
  std::string list;
  for (const ColorMap& map : all_maps()) list += (list.empty() ? "" : ", ") + std::string(map.name);
  return list;
}

const ColorMap& find_map(const std::string& name) {
  for (const ColorMap& map : all_maps())
    if (name == map.name) return map;
  throw ConfigError("/color_map", "unknown colour map \"" + name + "\"; the colour maps are " + joined_names());
}

glm::vec3 sample(const ColorMap& map, float t) {
  if (!(t >= 0.f)) t = 0.f;  // also NaN
  if (t > 1.f) t = 1.f;
  const std::size_t segments = map.control_points.size() - 1;
  const float x = t * static_cast<float>(segments);
  const std::size_t i = std::min(static_cast<std::size_t>(x), segments - 1);
  const float f = x - static_cast<float>(i);
  return glm::mix(map.control_points[i], map.control_points[i + 1], f);
}

std::string joined(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return list.empty() ? "none" : list;
}

bool holds_one_set_per_particle(const Attribute& a, std::size_t particles) {
  if (a.components < 1) return false;
  const std::size_t stored = a.type == ScalarType::Float32 ? a.floats.size() : a.ints.size();
  return stored == particles * static_cast<std::size_t>(a.components);
}

}  // namespace

std::vector<std::string> color_map_names() {
  std::vector<std::string> names;
  for (const ColorMap& map : all_maps()) names.emplace_back(map.name);
  return names;
}

glm::vec3 color_map_value(const std::string& name, float t) {
  return sample(find_map(name), t);
}

std::vector<std::array<std::uint8_t, 3>> color_map_table(const std::string& name) {
  const ColorMap& map = find_map(name);
  std::vector<std::array<std::uint8_t, 3>> table(color_map_table_size);
  for (int i = 0; i < color_map_table_size; ++i) {
    const glm::vec3 c = sample(map, static_cast<float>(i) / static_cast<float>(color_map_table_size - 1));
    for (int k = 0; k < 3; ++k)
      table[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] =
          static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.f, 1.f) * 255.f));
  }
  return table;
}

float luminance(const glm::vec3& rgb) {
  return 0.2126f * rgb.r + 0.7152f * rgb.g + 0.0722f * rgb.b;
}

std::vector<std::string> colorable_attributes(const surfrec::ParticleSet& particles) {
  std::vector<std::string> names;
  for (const Attribute& a : particles.attributes)
    if (holds_one_set_per_particle(a, particles.size())) names.push_back(a.name);
  return names;
}

std::vector<float> particle_scalar(const surfrec::ParticleSet& particles, const std::string& attribute) {
  const Attribute* a = particles.attribute(attribute);
  if (a == nullptr)
    throw InvalidInput("the particles have no attribute \"" + attribute +
                       "\"; the attributes that can colour them are " + joined(colorable_attributes(particles)));
  const std::size_t n = particles.size();
  if (!holds_one_set_per_particle(*a, n))
    throw InvalidInput("attribute \"" + attribute + "\" does not hold one value set per particle (" +
                       std::to_string(n) + " particles); the attributes that can colour them are " +
                       joined(colorable_attributes(particles)));
  std::vector<float> values(n);
  const int components = a->components;
  if (components == 1) {
    for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<float>(a->value(i));
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0;
      for (int c = 0; c < components; ++c) {
        const double v = a->value(i, c);
        sum += v * v;
      }
      values[i] = static_cast<float>(std::sqrt(sum));
    }
  }
  return values;
}

std::pair<float, float> finite_range(const std::vector<float>& values) {
  float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (lo > hi) return {0.f, 1.f};
  return {lo, hi};
}

}  // namespace surfrec::viewer
