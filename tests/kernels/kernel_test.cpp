#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <numbers>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/kernels/kernel.hpp"

using surfrec::kernels::Kernel;
using surfrec::kernels::kernel_registry;
using surfrec::kernels::KernelTable;

namespace {

/// Builds a kernel the way the configuration does: factory, then finish() on the reader.
std::unique_ptr<Kernel> create(const std::string& name, const nlohmann::json& params) {
  const auto* entry = kernel_registry().find(name);
  REQUIRE(entry != nullptr);
  surfrec::config::ParamReader reader(params, "/kernel/params");
  auto kernel = entry->factory(reader);
  reader.finish();
  REQUIRE(kernel != nullptr);
  return kernel;
}

std::unique_ptr<Kernel> make(const std::string& name) { return create(name, nlohmann::json::object()); }

/// 4π ∫₀^H W(r) r² dr by composite Simpson; `intervals` is a multiple of 4 so that r = h
/// (the cubic spline's joint, H/2) is a node.
double radial_integral(const Kernel& kernel, double h, int intervals = 40000) {
  const double big_h = kernel.support(h);
  const double step = big_h / intervals;
  double sum = 0.0;
  for (int k = 0; k <= intervals; ++k) {
    const double r = k * step;
    const double f = kernel.value(r, h) * r * r;
    const double w = (k == 0 || k == intervals) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    sum += w * f;
  }
  return 4.0 * std::numbers::pi * sum * step / 3.0;
}

}  // namespace

TEST_CASE("the kernel registry holds the four built-in kernels") {
  const std::vector<std::string> expected{"cubic_spline", "poly6", "wendland_c2", "wendland_c4"};
  CHECK(kernel_registry().names() == expected);
  for (const auto& name : kernel_registry().names()) CHECK(make(name)->name() == name);
}

TEST_CASE("every registered kernel integrates to 1 and has support 2h") {
  for (const auto& name : kernel_registry().names()) {
    const auto kernel = make(name);
    for (const double h : {1.0, 0.032, 2.5}) {
      CAPTURE(name);
      CAPTURE(h);
      const double integral = radial_integral(*kernel, h);
      MESSAGE(name << " h=" << h << ": 4*pi*int W r^2 dr - 1 = " << integral - 1.0);
      CHECK(std::abs(integral - 1.0) < 1e-4);
      CHECK(kernel->support(h) == doctest::Approx(2.0 * h));
      CHECK(kernel->value(2.0 * h, h) == 0.0);
      CHECK(kernel->value(2.5 * h, h) == 0.0);
      CHECK(kernel->derivative(2.0 * h, h) == 0.0);
      CHECK(kernel->value(0.0, h) > kernel->value(0.5 * h, h));
      CHECK(kernel->value(0.5 * h, h) > kernel->value(1.5 * h, h));
      CHECK(kernel->value(1.5 * h, h) > 0.0);
    }
  }
}

TEST_CASE("the cubic spline is the spec's eq. 3-4") {
  const auto kernel = make("cubic_spline");
  const double h = 0.7;
  for (double q = 0.0; q < 2.2; q += 0.01) {
    const double s = q < 1.0   ? 3.0 / (2.0 * std::numbers::pi) * (2.0 / 3.0 - q * q + 0.5 * q * q * q)
                     : q < 2.0 ? 3.0 / (2.0 * std::numbers::pi) * std::pow(2.0 - q, 3) / 6.0
                               : 0.0;
    CHECK(kernel->value(q * h, h) == doctest::Approx(s / (h * h * h)).epsilon(1e-12));
  }
}

TEST_CASE("every registered kernel's derivative is the derivative of its value") {
  for (const auto& name : kernel_registry().names()) {
    const auto kernel = make(name);
    const double h = 0.8;
    double max_error = 0.0, scale = 0.0;
    for (double r = 0.001; r < 2.0 * h - 0.001; r += 0.0137) {
      const double e = 1e-6;
      const double numeric = (kernel->value(r + e, h) - kernel->value(r - e, h)) / (2.0 * e);
      max_error = std::max(max_error, std::abs(numeric - kernel->derivative(r, h)));
      scale = std::max(scale, std::abs(kernel->derivative(r, h)));
    }
    CAPTURE(name);
    CHECK(max_error < 1e-6 * scale);
    CHECK(kernel->derivative(0.0, h) == doctest::Approx(0.0));
  }
}

TEST_CASE("kernel tables match the analytic value and gradient factor") {
  for (const auto& name : kernel_registry().names()) {
    const auto kernel = make(name);
    CHECK(kernel->table_size() == 4096);
    for (const double h : {1.0, 0.032}) {
      CAPTURE(name);
      CAPTURE(h);
      const KernelTable table = kernel->make_table(h);
      const double big_h = 2.0 * h;
      REQUIRE(table.size() == 4096);
      CHECK(table.support() == doctest::Approx(big_h));
      CHECK(table.support_squared() == doctest::Approx(big_h * big_h));

      // The gradient factor at r = 0 is the limit of (dW/dr)/r.
      const double tiny = 1e-7 * h;
      const double g0 = kernel->derivative(tiny, h) / tiny;
      const double w0 = kernel->value(0.0, h);
      CHECK(table.value(0.0f) == doctest::Approx(w0).epsilon(1e-6));
      CHECK(table.gradient_factor(0.0f) == doctest::Approx(g0).epsilon(1e-5));

      // Dense sampling between the table's nodes: 16 points per interval over all of [0, H²).
      double value_error = 0.0, factor_error = 0.0, gradient_error = 0.0, max_slope = 0.0;
      const int samples = 16 * 4095;
      for (int k = 0; k < samples; ++k) {
        const double r2 = big_h * big_h * (k + 0.5) / samples;
        const double r = std::sqrt(r2);
        const double w = kernel->value(r, h);
        const double dw = kernel->derivative(r, h);
        const double tw = table.value(static_cast<float>(r2));
        const double tg = table.gradient_factor(static_cast<float>(r2));
        value_error = std::max(value_error, std::abs(tw - w));
        factor_error = std::max(factor_error, std::abs(tg - dw / r));
        gradient_error = std::max(gradient_error, std::abs(tg * r - dw));  // error of |grad W|
        max_slope = std::max(max_slope, std::abs(dw));
      }
      const double rel_value = value_error / w0;
      const double rel_factor = factor_error / std::abs(g0);
      const double rel_gradient = gradient_error / max_slope;
      MESSAGE(name << " h=" << h << " (4096 samples): max |table W - W| / W(0) = " << rel_value
                   << ", max |table g - g| / |g(0)| = " << rel_factor
                   << ", max |table g * r - dW/dr| / max|dW/dr| = " << rel_gradient);
      // Linear interpolation over r² of terms in r³ (cubic spline, Wendland C2) costs ~1e-5 of W(0)
      // in the first interval; poly6 is a polynomial in r² and much more exact.
      CHECK(rel_value < 2e-5);
      // The gradient factor of the cubic spline and Wendland C2 has a term linear in r = sqrt(r²),
      // which a linear interpolant over r² can follow only to ~1% in the first interval; the
      // gradient itself (factor times r) stays within ~1e-3 of its maximum.
      CHECK(rel_factor < 2e-2);
      CHECK(rel_gradient < 2e-3);
    }
  }
}

TEST_CASE("the tables' gradient factor at r = 0 is the analytic limit of (dW/dr)/r") {
  const double h = 0.3, big_h = 2.0 * h, pi = std::numbers::pi;
  const double h5 = std::pow(h, 5), big_h5 = std::pow(big_h, 5);
  const std::pair<const char*, double> limits[] = {
      {"cubic_spline", -3.0 / (pi * h5)},                           // (1/(pi h^3)) (-3q + 2.25q^2) / (h r)
      {"wendland_c2", -20.0 * 21.0 / (2.0 * pi * big_h5)},          // -20 C (1-s)^3 / H^2
      {"wendland_c4", -56.0 / 3.0 * 495.0 / (32.0 * pi * big_h5)},  // -56/3 C (1-s)^5 (1+5s) / H^2
      {"poly6", -6.0 * 315.0 / (64.0 * pi * big_h5)},               // -6 C (H^2 - r^2)^2
  };
  for (const auto& [name, limit] : limits) {
    CAPTURE(name);
    const KernelTable table = make(name)->make_table(h);
    CHECK(table.gradient_factor(0.0f) == doctest::Approx(limit).epsilon(1e-6));
  }
}

TEST_CASE("kernel tables are zero at and beyond the support") {
  for (const auto& name : kernel_registry().names()) {
    CAPTURE(name);
    const auto kernel = make(name);
    const KernelTable table = kernel->make_table(0.05);
    const float h2 = table.support_squared();
    CHECK(table.value(h2) == 0.0f);
    CHECK(table.gradient_factor(h2) == 0.0f);
    CHECK(table.value(2.0f * h2) == 0.0f);
    CHECK(table.gradient_factor(1e30f) == 0.0f);
    // Just inside the support: finite, tiny, and read within the table.
    const float inside = std::nextafter(h2, 0.0f);
    CHECK(std::isfinite(table.value(inside)));
    CHECK(table.value(inside) >= 0.0f);
    CHECK(table.value(inside) < 1e-6f * table.value(0.0f));
    CHECK(std::abs(table.gradient_factor(inside)) < 1e-3f * std::abs(table.gradient_factor(0.0f)));
  }
}

TEST_CASE("kernel table sizes are configurable; unknown and out-of-range params are rejected") {
  for (const auto& name : kernel_registry().names()) {
    CAPTURE(name);
    const auto small = create(name, nlohmann::json{{"table_size", 64}});
    CHECK(small->table_size() == 64);
    CHECK(small->make_table(1.0).size() == 64);
    CHECK(create(name, nlohmann::json())->table_size() == 4096);  // null params: defaults

    CHECK_THROWS_AS(create(name, nlohmann::json{{"tablesize", 64}}), surfrec::ConfigError);
    CHECK_THROWS_AS(create(name, nlohmann::json{{"table_size", 8}}), surfrec::ConfigError);
    CHECK_THROWS_AS(create(name, nlohmann::json{{"table_size", 1 << 21}}), surfrec::ConfigError);
    CHECK_THROWS_AS(create(name, nlohmann::json{{"table_size", 100.5}}), surfrec::ConfigError);
    CHECK_THROWS_AS(create(name, nlohmann::json::array()), surfrec::ConfigError);
    try {
      create(name, nlohmann::json{{"smoothing", 1}});
      FAIL("expected a ConfigError");
    } catch (const surfrec::ConfigError& e) {
      CHECK(e.pointer() == "/kernel/params/smoothing");
      CHECK(std::string(e.what()).find("table_size") != std::string::npos);
    }
    // The reader describes the parameter.
    surfrec::config::ParamReader reader(nlohmann::json::object(), "/kernel/params");
    kernel_registry().find(name)->factory(reader);
    REQUIRE(reader.infos().size() == 1);
    CHECK(reader.infos()[0].key == "table_size");
    CHECK(reader.infos()[0].kind == "integer");
    CHECK(reader.infos()[0].default_value == 4096);
  }
}

TEST_CASE("make_table rejects a bad smoothing length, KernelTable bad samples") {
  const auto kernel = make("cubic_spline");
  CHECK_THROWS_AS(kernel->make_table(0.0), surfrec::InvalidInput);
  CHECK_THROWS_AS(kernel->make_table(-1.0), surfrec::InvalidInput);
  CHECK_THROWS_AS(kernel->make_table(std::nan("")), surfrec::InvalidInput);
  CHECK_THROWS_AS(KernelTable(1.0f, {1.0f}, {0.0f}), surfrec::InvalidInput);
  CHECK_THROWS_AS(KernelTable(1.0f, {1.0f, 0.0f}, {0.0f}), surfrec::InvalidInput);
  CHECK_THROWS_AS(KernelTable(0.0f, {1.0f, 0.0f}, {0.0f, 0.0f}), surfrec::InvalidInput);
  // A two-sample table is a linear ramp over r².
  const KernelTable ramp(2.0f, {1.0f, 0.0f}, {-1.0f, 0.0f});
  CHECK(ramp.value(0.0f) == 1.0f);
  CHECK(ramp.value(1.0f) == doctest::Approx(0.75f));
  CHECK(ramp.value(4.0f) == 0.0f);
  CHECK(ramp.gradient_factor(2.0f) == doctest::Approx(-0.5f));
}
