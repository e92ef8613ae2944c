#pragma once
/// \file
/// \brief Colour maps for scalar particle attributes, and the scalars themselves. No OpenGL here.

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "surfrec/core/particle_set.hpp"

namespace surfrec::viewer {

/// \brief Names accepted by color_map_value(), in display order:
/// `cool_warm` (diverging blue–grey–red), `heat` (black–red–yellow–white),
/// `blue_green_yellow` (sequential, luminance rising), `gray`.
std::vector<std::string> color_map_names();

/// \brief Colour of map `name` at `t` (clamped to [0, 1]; NaN counts as 0), RGB in [0, 1].
/// \throw surfrec::ConfigError naming the valid maps if `name` is unknown.
glm::vec3 color_map_value(const std::string& name, float t);

/// \brief Number of entries of color_map_table().
inline constexpr int color_map_table_size = 256;

/// \brief The map sampled at `i / 255` for i = 0..255, 8 bits per channel (for a texture or a legend).
/// \throw surfrec::ConfigError if `name` is unknown.
std::vector<std::array<std::uint8_t, 3>> color_map_table(const std::string& name);

/// \brief Linear luminance (Rec. 709 weights) of an RGB colour, used to check sequential maps.
float luminance(const glm::vec3& rgb);

/// \brief Names of the attributes of `particles` that particle_scalar() accepts (all attributes
/// with one value set per particle), in file order.
std::vector<std::string> colorable_attributes(const surfrec::ParticleSet& particles);

/// \brief One float per particle from attribute `attribute`: the value itself for one component,
/// the Euclidean length for vectors (e.g. velocity → speed).
/// \throw surfrec::InvalidInput naming the available attributes if there is no such attribute,
/// or if it does not hold one value set per particle.
std::vector<float> particle_scalar(const surfrec::ParticleSet& particles, const std::string& attribute);

/// \brief Smallest and largest finite value, or {0, 1} if there is none (for a default colour range).
std::pair<float, float> finite_range(const std::vector<float>& values);

}  // namespace surfrec::viewer
