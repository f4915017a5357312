#include "deflect/solver/kernel.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using deflect::solver::Kernel;
using deflect::solver::KernelType;

namespace {
const KernelType all_kernels[] = {KernelType::cubic_spline, KernelType::quintic_spline, KernelType::wendland_c4};

/// 4 pi integral_0^support W(r, h) r^2 dr by composite Simpson.
double volume_integral(const Kernel& kernel, double h) {
  const int n = 20000;
  const double b = kernel.extent() * h, dr = b / n;
  double sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double r = k * dr;
    const double weight = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    sum += weight * kernel.value(r, h) * r * r;
  }
  return 4.0 * std::numbers::pi * sum * dr / 3.0;
}
}  // namespace

TEST_CASE("every kernel integrates to one over its support", "[kernel]") {
  for (const auto type : all_kernels) {
    const Kernel kernel(type);
    for (const double h : {0.01, 1.0, 37.0}) {
      const double error = std::abs(volume_integral(kernel, h) - 1.0);
      INFO(deflect::solver::kernel_name(type) << " h = " << h << ": |integral - 1| = " << error);
      CHECK(error < 1e-10);
    }
  }
}

TEST_CASE("kernel gradients match finite differences of the kernel", "[kernel]") {
  for (const auto type : all_kernels) {
    const Kernel kernel(type);
    const double h = 0.7;
    double worst = 0.0;
    for (double q = 0.05; q < kernel.extent(); q += 0.0371) {
      const double r = q * h, step = 1e-6 * h;
      const double numeric = (kernel.value(r + step, h) - kernel.value(r - step, h)) / (2.0 * step);
      const double scale = std::abs(kernel.derivative(0.5 * h, h)) + 1e-30;
      worst = std::max(worst, std::abs(kernel.derivative(r, h) - numeric) / scale);
    }
    INFO(deflect::solver::kernel_name(type) << ": worst relative gradient error " << worst);
    CHECK(worst < 1e-7);
  }
}

TEST_CASE("kernels vanish at and beyond the support, and are finite at r = 0", "[kernel]") {
  for (const auto type : all_kernels) {
    const Kernel kernel(type);
    CHECK(kernel.value(kernel.extent() * 1.0, 1.0) == Approx(0.0).margin(1e-15));
    CHECK(kernel.value(kernel.extent() * 1.5, 1.0) == 0.0);
    CHECK(kernel.gradient_factor(kernel.extent() * 1.01, 1.0) == 0.0);
    CHECK(std::isfinite(kernel.gradient_factor(0.0, 1.0)));
    CHECK(kernel.value(0.0, 1.0) > kernel.value(0.5, 1.0));
  }
  CHECK_THROWS_WITH(deflect::solver::kernel_type_from_name("gaussian"), Catch::Contains("cubic_spline"));
}
