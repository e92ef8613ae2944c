#pragma once
/// \file
/// \brief Named per-point attribute arrays (velocity, density, id, …) kept with particles and meshes.

#include <cstdint>
#include <string>
#include <vector>

namespace surfrec {

/// \brief Element type of an attribute as stored in files.
enum class ScalarType { Float32, Int32 };

/// \brief One named array with `components` values per point (1–4), stored interleaved.
///
/// Exactly one of `floats` / `ints` is used, according to `type`.
/// \ingroup core
struct Attribute {
  std::string name;
  ScalarType type = ScalarType::Float32;
  int components = 1;
  std::vector<float> floats;
  std::vector<std::int32_t> ints;

  /// \brief Number of points this attribute holds values for.
  std::size_t size() const {
    return (type == ScalarType::Float32 ? floats.size() : ints.size()) / static_cast<std::size_t>(components);
  }
  /// \brief Component `c` of point `i`, widened to double.
  double value(std::size_t i, int c = 0) const {
    const std::size_t k = i * static_cast<std::size_t>(components) + static_cast<std::size_t>(c);
    return type == ScalarType::Float32 ? static_cast<double>(floats[k]) : static_cast<double>(ints[k]);
  }
};

/// \brief Finds an attribute by name, or nullptr.
const Attribute* find_attribute(const std::vector<Attribute>& attributes, const std::string& name);

}  // namespace surfrec
