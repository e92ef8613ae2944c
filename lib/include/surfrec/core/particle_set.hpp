#pragma once
/// \file
/// \brief Particles as read from a simulator's output.

#include <span>
#include <string>
#include <vector>

#include "surfrec/core/attribute.hpp"
#include "surfrec/core/types.hpp"

namespace surfrec {

/// \brief Positions plus every point attribute a file carried, by name.
/// \ingroup core
struct ParticleSet {
  std::vector<Vec3f> positions;
  std::vector<Attribute> attributes;  ///< each with positions.size() points

  std::size_t size() const { return positions.size(); }
  const Attribute* attribute(const std::string& name) const { return find_attribute(attributes, name); }
  /// \brief Bounding box of the positions.
  Aabb bounds() const;
};

/// \brief A named per-point array owned elsewhere (an Attribute, or memory a caller such as the
/// Python module lends): the same fields as Attribute, with spans instead of vectors.
/// \ingroup core
struct AttributeView {
  std::string name;
  ScalarType type = ScalarType::Float32;
  int components = 1;
  std::span<const float> floats;        ///< used if type is Float32
  std::span<const std::int32_t> ints;   ///< used if type is Int32
  /// \brief A view of all of `attribute`.
  static AttributeView of(const Attribute& attribute);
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

/// \brief Particles whose memory is owned elsewhere: what the reconstruction reads, so that
/// positions handed over by a caller (a ParticleSet, a simulator's array) are used without a copy.
/// The memory must outlive the view.
/// \ingroup core
struct ParticleView {
  std::span<const Vec3f> positions;
  std::vector<AttributeView> attributes;  ///< each with positions.size() points

  ParticleView() = default;
  /// \brief Views all of `particles` (implicit, so a ParticleSet can be passed where a view is read).
  ParticleView(const ParticleSet& particles);  // NOLINT(google-explicit-constructor)
  /// \brief Views `positions` and `attributes` as given.
  ParticleView(std::span<const Vec3f> positions, std::vector<AttributeView> attributes = {});

  std::size_t size() const { return positions.size(); }
  /// \brief The attribute called `name`, or nullptr.
  const AttributeView* attribute(const std::string& name) const;
  /// \brief Bounding box of the positions.
  Aabb bounds() const;
};

}  // namespace surfrec
