#pragma once
// Synthetic inputs with known answers, shared by the tests.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::test {

/// Jittered cubic lattice (spacing 2r) of particles inside a sphere of radius R around `centre`.
inline ParticleSet jittered_sphere(float R, float r, Vec3f centre = {}, float jitter = 0.1f, unsigned seed = 1) {
  ParticleSet set;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter * r, jitter * r);
  const float d = 2 * r;
  const int n = static_cast<int>(std::ceil(R / d)) + 1;
  for (int k = -n; k <= n; ++k)
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i) {
        const Vec3f p{(i + 0.5f) * d, (j + 0.5f) * d, (k + 0.5f) * d};
        if (squared_norm(p) <= R * R) set.positions.push_back(centre + p + Vec3f{u(rng), u(rng), u(rng)});
      }
  return set;
}

/// Jittered lattice of spacing 2r filling a box of nx × ny × nz particles from the origin, minus
/// those at the lattice indices (i, j, k) where drop(i, j, k) is true.
template <class Drop>
std::vector<Vec3f> jittered_box(int nx, int ny, int nz, float r, float jitter, unsigned seed, Drop drop) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter * r, jitter * r);
  std::vector<Vec3f> out;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (!drop(i, j, k)) out.push_back({(2 * i + 1) * r + u(rng), (2 * j + 1) * r + u(rng), (2 * k + 1) * r + u(rng)});
  return out;
}
inline std::vector<Vec3f> jittered_box(int nx, int ny, int nz, float r, float jitter, unsigned seed) {
  return jittered_box(nx, ny, nz, r, jitter, seed, [](int, int, int) { return false; });
}

/// A regular octahedron of "radius" 1 (closed, outward oriented), with normals.
inline TriangleMesh octahedron() {
  TriangleMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m.normals = m.vertices;
  return m;
}

}  // namespace surfrec::test
