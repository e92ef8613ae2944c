// The built-in SPH kernels (all with compact support 2h, normalised in 3-D) and the table they
// are sampled into for the hot loops.
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "../builtins.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/kernels/kernel.hpp"

namespace surfrec::kernels {

KernelTable::KernelTable(float support, std::vector<float> values, std::vector<float> gradient_factors)
    : support_(support), values_(std::move(values)), gradients_(std::move(gradient_factors)) {
  if (!(support > 0.0f) || !std::isfinite(support))
    throw InvalidInput("kernel table: the support radius must be positive and finite, got " + std::to_string(support));
  if (values_.size() < 2 || values_.size() != gradients_.size())
    throw InvalidInput("kernel table: needs at least 2 samples and as many gradient factors as values (got " +
                       std::to_string(values_.size()) + " values and " + std::to_string(gradients_.size()) +
                       " gradient factors)");
  support_squared_ = support_ * support_;
  if (!std::isfinite(support_squared_) || !(support_squared_ > 0.0f))
    throw InvalidInput("kernel table: the squared support radius is not representable as a float");
  const float last = static_cast<float>(values_.size() - 1);
  inverse_step_ = static_cast<float>(static_cast<double>(values_.size() - 1) / static_cast<double>(support_squared_));
  // value() reads samples i and i+1 with i = floor(r²·inverse_step) for r² < H². Rounding could
  // make H²·inverse_step reach n−1 exactly; shrinking the step by a few ulps (a relative shift of
  // the sample positions of ~1e-7) guarantees i ≤ n−2 for every r² < H², as float rounding is monotone.
  while (support_squared_ * inverse_step_ >= last) inverse_step_ = std::nextafter(inverse_step_, 0.0f);
}

KernelTable Kernel::make_table(double h) const {
  if (!(h > 0.0) || !std::isfinite(h))
    throw InvalidInput("kernel " + name() + ": the smoothing length must be positive and finite, got " +
                       std::to_string(h));
  const std::size_t n = table_size_;
  if (n < 2) throw InvalidInput("kernel " + name() + ": the table needs at least 2 samples, got " + std::to_string(n));
  const double support_radius = support(h);
  if (!(support_radius > 0.0) || !std::isfinite(support_radius))
    throw InvalidInput("kernel " + name() + ": the support radius must be positive and finite");
  const double step = support_radius * support_radius / static_cast<double>(n - 1);

  std::vector<float> values(n), gradients(n);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double r = std::sqrt(static_cast<double>(k) * step);
    values[k] = static_cast<float>(value(r, h));
    if (k > 0) gradients[k] = static_cast<float>(derivative(r, h) / r);
  }
  values[n - 1] = 0.0f;
  gradients[n - 1] = 0.0f;

  // (dW/dr)/r at r = 0 is a limit. For smooth radial kernels it is finite; take it by linear
  // extrapolation from two tiny radii (exact when the gradient factor is linear in r near 0, as
  // for the cubic spline; an O(δ²) error otherwise). A kernel whose limit is not finite gets the
  // gradient factor of the first positive sample instead.
  const double delta = 1e-4 * support_radius;
  const double g1 = derivative(delta, h) / delta;
  const double g2 = derivative(2.0 * delta, h) / (2.0 * delta);
  const double g0 = 2.0 * g1 - g2;
  if (std::isfinite(g0) && std::isfinite(static_cast<float>(g0))) {
    gradients[0] = static_cast<float>(g0);
  } else {
    gradients[0] = n > 2 ? gradients[1] : 0.0f;
  }
  return KernelTable(static_cast<float>(support_radius), std::move(values), std::move(gradients));
}

namespace {

constexpr double pi = std::numbers::pi;

/// Monaghan's M4 cubic spline (spec eq. 3–4): s(q) = 3/(2π)·(2/3 − q² + q³/2) for q < 1,
/// (2 − q)³/(4π) for 1 ≤ q < 2, written here as 1/π·(1 − 1.5q² + 0.75q³) and 0.25(2−q)³/π.
class CubicSplineKernel final : public Kernel {
 public:
  std::string name() const override { return "cubic_spline"; }
  double value(double r, double h) const override {
    const double q = r / h;
    const double sigma = 1.0 / (pi * h * h * h);
    if (q < 1.0) return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return sigma * 0.25 * t * t * t;
    }
    return 0.0;
  }
  double derivative(double r, double h) const override {
    const double q = r / h;
    const double sigma = 1.0 / (pi * h * h * h * h);
    if (q < 1.0) return sigma * (-3.0 * q + 2.25 * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -sigma * 0.75 * t * t;
    }
    return 0.0;
  }
};

/// Wendland C2 in 3-D, s = r/H with H = 2h: W = 21/(2π H³)·(1 − s)⁴(1 + 4s).
class WendlandC2Kernel final : public Kernel {
 public:
  std::string name() const override { return "wendland_c2"; }
  double value(double r, double h) const override {
    const double big_h = 2.0 * h;
    const double s = r / big_h;
    if (s >= 1.0) return 0.0;
    const double c = 21.0 / (2.0 * pi * big_h * big_h * big_h);
    const double t = 1.0 - s;
    const double t2 = t * t;
    return c * t2 * t2 * (1.0 + 4.0 * s);
  }
  double derivative(double r, double h) const override {
    const double big_h = 2.0 * h;
    const double s = r / big_h;
    if (s >= 1.0) return 0.0;
    const double c = 21.0 / (2.0 * pi * big_h * big_h * big_h);
    const double t = 1.0 - s;
    // d/ds (1−s)⁴(1+4s) = −20 s (1−s)³
    return -20.0 * c * s * t * t * t / big_h;
  }
};

/// Wendland C4 in 3-D: W = 495/(32π H³)·(1 − s)⁶(1 + 6s + 35/3 s²).
class WendlandC4Kernel final : public Kernel {
 public:
  std::string name() const override { return "wendland_c4"; }
  double value(double r, double h) const override {
    const double big_h = 2.0 * h;
    const double s = r / big_h;
    if (s >= 1.0) return 0.0;
    const double c = 495.0 / (32.0 * pi * big_h * big_h * big_h);
    const double t = 1.0 - s;
    const double t3 = t * t * t;
    return c * t3 * t3 * (1.0 + 6.0 * s + 35.0 / 3.0 * s * s);
  }
  double derivative(double r, double h) const override {
    const double big_h = 2.0 * h;
    const double s = r / big_h;
    if (s >= 1.0) return 0.0;
    const double c = 495.0 / (32.0 * pi * big_h * big_h * big_h);
    const double t = 1.0 - s;
    const double t2 = t * t;
    // d/ds (1−s)⁶(1 + 6s + 35/3 s²) = −56/3 s (1−s)⁵ (1 + 5s)
    return -56.0 / 3.0 * c * s * t2 * t2 * t * (1.0 + 5.0 * s) / big_h;
  }
};

/// Müller et al. 2003 poly6 with support H = 2h: W = 315/(64π H⁹)·(H² − r²)³.
class Poly6Kernel final : public Kernel {
 public:
  std::string name() const override { return "poly6"; }
  double value(double r, double h) const override {
    const double big_h = 2.0 * h;
    if (r >= big_h) return 0.0;
    const double d = big_h * big_h - r * r;
    return coefficient(big_h) * d * d * d;
  }
  double derivative(double r, double h) const override {
    const double big_h = 2.0 * h;
    if (r >= big_h) return 0.0;
    const double d = big_h * big_h - r * r;
    return -6.0 * coefficient(big_h) * r * d * d;
  }

 private:
  static double coefficient(double big_h) {
    const double h3 = big_h * big_h * big_h;
    return 315.0 / (64.0 * pi * h3 * h3 * h3);
  }
};

/// Reads the kernels' one parameter; the caller of the factory calls finish() on the reader.
template <class K>
std::unique_ptr<Kernel> make_kernel(config::ParamReader& reader) {
  const long long table_size = reader.integer("table_size", 4096, 16, 1 << 20, "samples of the kernel table over r²");
  auto kernel = std::make_unique<K>();
  kernel->set_table_size(static_cast<std::size_t>(table_size));
  return kernel;
}

}  // namespace
}  // namespace surfrec::kernels

namespace surfrec::detail {

std::unique_ptr<kernels::Kernel> make_cubic_spline_kernel(config::ParamReader& params) {
  return kernels::make_kernel<kernels::CubicSplineKernel>(params);
}
std::unique_ptr<kernels::Kernel> make_wendland_c2_kernel(config::ParamReader& params) {
  return kernels::make_kernel<kernels::WendlandC2Kernel>(params);
}
std::unique_ptr<kernels::Kernel> make_wendland_c4_kernel(config::ParamReader& params) {
  return kernels::make_kernel<kernels::WendlandC4Kernel>(params);
}
std::unique_ptr<kernels::Kernel> make_poly6_kernel(config::ParamReader& params) {
  return kernels::make_kernel<kernels::Poly6Kernel>(params);
}

}  // namespace surfrec::detail
