#pragma once
/// \file
/// \brief SPH smoothing kernels and the precomputed tables the hot loops evaluate.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "surfrec/core/registry.hpp"

namespace surfrec::kernels {

/// \brief A kernel W(r) and its radial derivative tabulated over the squared distance r².
///
/// Values between samples are linearly interpolated. The table is a plain value type owned by
/// whoever built it; evaluating it is a few arithmetic operations, no virtual call.
/// \ingroup kernels
class KernelTable {
 public:
  KernelTable() = default;
  /// \param support compact support radius H (W = 0 for r ≥ H)
  /// \param values  W at r² = k·H²/(n−1), k = 0 … n−1 (n ≥ 2, last value 0)
  /// \param gradient_factors (dW/dr)/r at the same r² samples
  KernelTable(float support, std::vector<float> values, std::vector<float> gradient_factors);

  /// \brief Compact support radius H.
  float support() const { return support_; }
  /// \brief H².
  float support_squared() const { return support_squared_; }
  /// \brief The samples of W (for loops that evaluate the table inline: see value_within_support()).
  const float* samples() const { return values_.data(); }
  /// \brief (n − 1)/H²: multiplies r² into a sample position.
  float inverse_step() const { return inverse_step_; }
  /// \brief Number of samples.
  std::size_t size() const { return values_.size(); }

  /// \brief W(r) for a squared distance r² (0 for r² ≥ H²).
  float value(float r2) const {
    if (r2 >= support_squared_) return 0.0f;
    const float x = r2 * inverse_step_;
    const auto i = static_cast<std::int32_t>(x);  // 32-bit: one instruction each way
    const float t = x - static_cast<float>(i);
    return values_[i] + t * (values_[i + 1] - values_[i]);
  }
  /// \brief W(r) for r² known to be below H² (no range check).
  float value_within_support(float r2) const {
    const float x = r2 * inverse_step_;
    const auto i = static_cast<std::int32_t>(x);  // 32-bit: one instruction each way
    const float t = x - static_cast<float>(i);
    return values_[i] + t * (values_[i + 1] - values_[i]);
  }
  /// \brief (dW/dr)/r for a squared distance r², so that ∇W(r⃗) = gradient_factor(|r⃗|²)·r⃗.
  float gradient_factor(float r2) const {
    if (r2 >= support_squared_) return 0.0f;
    const float x = r2 * inverse_step_;
    const auto i = static_cast<std::int32_t>(x);  // 32-bit: one instruction each way
    const float t = x - static_cast<float>(i);
    return gradients_[i] + t * (gradients_[i + 1] - gradients_[i]);
  }

 private:
  float support_ = 0, support_squared_ = 0, inverse_step_ = 0;
  std::vector<float> values_, gradients_;
};

/// \brief An analytic SPH kernel with compact support 2h, normalised so that ∫W dV = 1.
///
/// All kernels here are parameterised by the smoothing length h and vanish beyond 2h, so the
/// same `smoothing_length` gives the same support whichever kernel is chosen.
/// \ingroup kernels
class Kernel {
 public:
  virtual ~Kernel() = default;
  /// \brief Registry name, e.g. "cubic_spline".
  virtual std::string name() const = 0;
  /// \brief W(r; h) in 3-D.
  virtual double value(double r, double h) const = 0;
  /// \brief dW/dr (r; h).
  virtual double derivative(double r, double h) const = 0;
  /// \brief Compact support radius for smoothing length h (2h for all built-ins).
  virtual double support(double h) const { return 2.0 * h; }
  /// \brief Samples value() and derivative() into a table of `table_size()` entries.
  KernelTable make_table(double h) const;
  /// \brief Number of table samples (configurable through the kernel's `table_size` parameter).
  std::size_t table_size() const { return table_size_; }
  void set_table_size(std::size_t n) { table_size_ = n; }

 private:
  std::size_t table_size_ = 4096;
};

/// \brief Registry of kernels: "cubic_spline" (spec eq. 4), "wendland_c2", "wendland_c4", "poly6".
Registry<Kernel>& kernel_registry();

}  // namespace surfrec::kernels
