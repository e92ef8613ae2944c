#pragma once
// Direct O(N) per point evaluation of the spec's equations, the oracle for the fast paths.

#include <span>
#include <vector>

#include "surfrec/core/types.hpp"
#include "surfrec/kernels/kernel.hpp"

namespace surfrec::test {

/// ρ_i = Σ_j W(x_i − x_j) over all j (eq. 14), analytic kernel, double precision.
inline std::vector<double> brute_densities(std::span<const Vec3f> x, const kernels::Kernel& kernel, double h) {
  std::vector<double> rho(x.size(), 0.0);
  const double H = kernel.support(h);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(x.size()); ++i)
    for (const Vec3f& y : x) {
      const double r = norm(x[static_cast<std::size_t>(i)] - y);
      if (r < H) rho[static_cast<std::size_t>(i)] += kernel.value(r, h);
    }
  return rho;
}

/// Φ(p) = Σ_j W(p − x_j)/ρ_j − c (eq. 12).
inline double brute_phi(Vec3f p, std::span<const Vec3f> x, const std::vector<double>& rho, const kernels::Kernel& kernel,
                        double h, double c) {
  double s = 0;
  const double H = kernel.support(h);
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double r = std::sqrt(std::pow(double(p.x) - x[j].x, 2) + std::pow(double(p.y) - x[j].y, 2) +
                               std::pow(double(p.z) - x[j].z, 2));
    if (r < H) s += kernel.value(r, h) / rho[j];
  }
  return s - c;
}

}  // namespace surfrec::test
