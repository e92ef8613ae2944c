#pragma once
// Geometric measurements used as test oracles for the post-processing steps: discrete mean
// curvature, sampled two-sided Hausdorff distance, connected components.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <unordered_map>
#include <numeric>
#include <vector>

#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::test {

struct Stats {
  double mean = 0, variance = 0;
  std::size_t count = 0;
};

/// Mean and variance of `values`, weighted by `weights` (all 1 when empty).
inline Stats stats_of(const std::vector<double>& values, const std::vector<double>& weights = {}) {
  Stats s;
  s.count = values.size();
  if (values.empty()) return s;
  auto w = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  double total = 0;
  for (std::size_t i = 0; i < values.size(); ++i) s.mean += w(i) * values[i], total += w(i);
  s.mean /= total;
  for (std::size_t i = 0; i < values.size(); ++i) s.variance += w(i) * (values[i] - s.mean) * (values[i] - s.mean);
  s.variance /= total;
  return s;
}

/// One third of the incident triangle areas of each vertex (the barycentric vertex area).
inline std::vector<double> vertex_areas(const TriangleMesh& mesh) {
  std::vector<double> area(mesh.vertices.size(), 0);
  for (const auto& t : mesh.triangles) {
    const double a = 0.5 * norm(cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]));
    for (std::uint32_t v : t) area[v] += a / 3.0;
  }
  return area;
}

/// Per-vertex mean curvature H from the cotangent Laplace–Beltrami operator (Meyer et al. 2003):
/// K(x_i) = 1/(2A_i) Σ_j (cot α_ij + cot β_ij)(x_i − x_j) = 2 H_i n_i, with A_i one third of the
/// incident triangle areas. H = 1/R on a sphere of radius R. Signed by the vertex normal when the
/// mesh has normals (positive for convex, outward-oriented surfaces).
inline std::vector<double> mean_curvature(const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  std::vector<std::array<double, 3>> k(n, {0, 0, 0});
  std::vector<double> area(n, 0);
  for (const auto& t : mesh.triangles) {
    std::array<std::array<double, 3>, 3> p{};
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d) p[c][d] = mesh.vertices[t[c]][d];
    auto sub = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    };
    auto dotp = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    };
    auto crossn = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
      const std::array<double, 3> c{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
      return std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    };
    const double twice_area = crossn(sub(p[1], p[0]), sub(p[2], p[0]));
    for (int c = 0; c < 3; ++c) area[t[c]] += twice_area / 6.0;
    if (!(twice_area > 0)) continue;
    for (int c = 0; c < 3; ++c) {
      // The angle at corner c is opposite the edge (i, j).
      const int i = (c + 1) % 3, j = (c + 2) % 3;
      const auto e1 = sub(p[i], p[c]), e2 = sub(p[j], p[c]);
      const double cot = dotp(e1, e2) / twice_area;
      const auto d = sub(p[i], p[j]);
      for (int a = 0; a < 3; ++a) {
        k[t[i]][a] += cot * d[a];
        k[t[j]][a] -= cot * d[a];
      }
    }
  }
  std::vector<double> h(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    if (!(area[v] > 0)) continue;
    const double len = std::sqrt(k[v][0] * k[v][0] + k[v][1] * k[v][1] + k[v][2] * k[v][2]);
    double value = len / (4.0 * area[v]);
    if (mesh.normals.size() == n) {
      const double s = k[v][0] * mesh.normals[v].x + k[v][1] * mesh.normals[v].y + k[v][2] * mesh.normals[v].z;
      if (s < 0) value = -value;
    }
    h[v] = value;
  }
  return h;
}

/// Distance from p to triangle (a, b, c): the plane distance when p projects inside, otherwise the
/// distance to the nearest edge.
inline double point_triangle_distance(Vec3f p, Vec3f a, Vec3f b, Vec3f c) {
  auto seg = [](Vec3f q, Vec3f s0, Vec3f s1) {
    const Vec3f d = s1 - s0;
    const double len2 = squared_norm(d);
    double t = len2 > 0 ? dot(q - s0, d) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const Vec3f closest = s0 + d * static_cast<float>(t);
    return static_cast<double>(norm(q - closest));
  };
  const Vec3f n = cross(b - a, c - a);
  const double n2 = squared_norm(n);
  if (n2 > 0) {
    // Barycentric coordinates of the projection from signed sub-areas.
    const double u = dot(cross(c - b, p - b), n) / n2, v = dot(cross(a - c, p - c), n) / n2;
    const double w = 1 - u - v;
    if (u >= 0 && v >= 0 && w >= 0) return std::abs(dot(p - a, n)) / std::sqrt(n2);
  }
  return std::min({seg(p, a, b), seg(p, b, c), seg(p, c, a)});
}

/// Largest distance from points sampled on `from` (barycentric grid of `k` steps per triangle,
/// vertices included) to the surface `to`, found through a uniform grid of `to`'s triangles with
/// cells of `cell`; beyond one cell it falls back to all triangles.
inline double one_sided_hausdorff(const TriangleMesh& from, const TriangleMesh& to, float cell, int k = 4) {
  Aabb box;
  for (const Vec3f& v : to.vertices) box.extend(v);
  auto key = [&](Vec3f p) {
    return std::array<long, 3>{static_cast<long>(std::floor((p.x - box.min.x) / cell)),
                               static_cast<long>(std::floor((p.y - box.min.y) / cell)),
                               static_cast<long>(std::floor((p.z - box.min.z) / cell))};
  };
  struct KeyHash {
    std::size_t operator()(const std::array<long, 3>& k) const {
      return static_cast<std::size_t>((k[0] * 73856093L) ^ (k[1] * 19349663L) ^ (k[2] * 83492791L));
    }
  };
  std::unordered_map<std::array<long, 3>, std::vector<std::uint32_t>, KeyHash> bins;
  for (std::uint32_t t = 0; t < to.triangles.size(); ++t) {
    Aabb tb;
    for (std::uint32_t v : to.triangles[t]) tb.extend(to.vertices[v]);
    const auto lo = key(tb.min), hi = key(tb.max);
    for (long x = lo[0]; x <= hi[0]; ++x)
      for (long y = lo[1]; y <= hi[1]; ++y)
        for (long z = lo[2]; z <= hi[2]; ++z) bins[{x, y, z}].push_back(t);
  }
  auto distance = [&](Vec3f p) {
    double best = std::numeric_limits<double>::max();
    const auto c = key(p);
    for (long x = c[0] - 1; x <= c[0] + 1; ++x)
      for (long y = c[1] - 1; y <= c[1] + 1; ++y)
        for (long z = c[2] - 1; z <= c[2] + 1; ++z) {
          auto it = bins.find({x, y, z});
          if (it == bins.end()) continue;
          for (std::uint32_t t : it->second) {
            const auto& tri = to.triangles[t];
            best = std::min(best, point_triangle_distance(p, to.vertices[tri[0]], to.vertices[tri[1]], to.vertices[tri[2]]));
          }
        }
    if (best <= cell) return best;  // anything outside the 27 cells is farther than one cell
    for (const auto& tri : to.triangles)
      best = std::min(best, point_triangle_distance(p, to.vertices[tri[0]], to.vertices[tri[1]], to.vertices[tri[2]]));
    return best;
  };
  double worst = 0;
  for (const auto& tri : from.triangles)
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        const float u = static_cast<float>(i) / k, v = static_cast<float>(j) / k;
        const Vec3f p = from.vertices[tri[0]] * (1 - u - v) + from.vertices[tri[1]] * u + from.vertices[tri[2]] * v;
        worst = std::max(worst, distance(p));
      }
  return worst;
}

/// Two-sided sampled Hausdorff distance.
inline double hausdorff(const TriangleMesh& a, const TriangleMesh& b, float cell) {
  return std::max(one_sided_hausdorff(a, b, cell), one_sided_hausdorff(b, a, cell));
}

/// Triangle count and enclosed volume of each vertex-connected component, sorted by count.
struct Component {
  std::size_t triangles = 0;
  double volume = 0;
  bool operator<(const Component& o) const { return triangles < o.triangles; }
};

inline std::vector<Component> components_of(const TriangleMesh& mesh) {
  std::vector<std::uint32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::map<std::uint32_t, Component> by_root;
  for (const auto& t : mesh.triangles) {
    Component& c = by_root[find(t[0])];
    ++c.triangles;
    const Vec3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], d = mesh.vertices[t[2]];
    c.volume += dot(a, cross(b, d)) / 6.0;
  }
  std::vector<Component> out;
  for (const auto& [root, c] : by_root) out.push_back(c);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace surfrec::test
