#pragma once
/// \file
/// \brief Small value types shared by every module: 3-vectors and axis-aligned boxes.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace surfrec {

/// \brief A 3-component vector of `float`, the precision particle files are stored in.
/// \ingroup core
struct Vec3f {
  float x = 0, y = 0, z = 0;

  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr Vec3f operator+(Vec3f a, Vec3f b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3f operator-(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3f operator*(Vec3f a, float s) { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3f operator*(float s, Vec3f a) { return a * s; }
  friend constexpr bool operator==(Vec3f a, Vec3f b) = default;
  constexpr Vec3f& operator+=(Vec3f b) { x += b.x; y += b.y; z += b.z; return *this; }
};

constexpr float dot(Vec3f a, Vec3f b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr float squared_norm(Vec3f a) { return dot(a, a); }
inline float norm(Vec3f a) { return std::sqrt(squared_norm(a)); }
constexpr Vec3f cross(Vec3f a, Vec3f b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Vec3f normalized(Vec3f a) {
  const float n = norm(a);
  return n > 0 ? a * (1.0f / n) : Vec3f{};
}
inline bool is_finite(Vec3f a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }

/// \brief An axis-aligned bounding box; empty (min > max) until a point is added.
/// \ingroup core
struct Aabb {
  Vec3f min{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
            std::numeric_limits<float>::max()};
  Vec3f max{std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(),
            std::numeric_limits<float>::lowest()};

  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  void extend(Vec3f p) {
    min = {std::min(min.x, p.x), std::min(min.y, p.y), std::min(min.z, p.z)};
    max = {std::max(max.x, p.x), std::max(max.y, p.y), std::max(max.z, p.z)};
  }
  Vec3f extent() const { return empty() ? Vec3f{} : max - min; }
};

}  // namespace surfrec
