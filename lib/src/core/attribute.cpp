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

AttributeView AttributeView::of(const Attribute& a) { return {a.name, a.type, a.components, a.floats, a.ints}; }

ParticleView::ParticleView(const ParticleSet& particles) : positions(particles.positions) {
  attributes.reserve(particles.attributes.size());
  for (const Attribute& a : particles.attributes) attributes.push_back(AttributeView::of(a));
}

ParticleView::ParticleView(std::span<const Vec3f> positions_, std::vector<AttributeView> attributes_)
    : positions(positions_), attributes(std::move(attributes_)) {}

const AttributeView* ParticleView::attribute(const std::string& name) const {
  for (const auto& a : attributes)
    if (a.name == name) return &a;
  return nullptr;
}

Aabb ParticleView::bounds() const {
  Aabb box;
  for (const Vec3f& p : positions) box.extend(p);
  return box;
}

}  // namespace surfrec
