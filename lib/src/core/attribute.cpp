#include "surfrec/core/attribute.hpp"

#include "surfrec/core/particle_set.hpp"

namespace surfrec {

const Attribute* find_attribute(const std::vector<Attribute>& attributes, const std::string& name) {
  for (const auto& a : attributes)
    if (a.name == name) return &a;
  return nullptr;
}

Aabb ParticleSet::bounds() const {
  Aabb box;
  for (const Vec3f& p : positions) box.extend(p);
  return box;
}

}  // namespace surfrec
