#pragma once
/// \file
/// \brief Particles as read from a simulator's output.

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

}  // namespace surfrec
