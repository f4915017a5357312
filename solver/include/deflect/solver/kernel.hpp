#pragma once
// SPH smoothing kernels in 3D. W(r, h) = sigma / h^3 * w(q), q = r / h, support q < extent.
// The neighbour search takes its radius from `extent()`, never from a separate constant.
//
// The polynomials are evaluated directly rather than tabulated: a 3-branch polynomial costs
// fewer cycles than a table lookup with interpolation and carries no interpolation error.
#include <cmath>
#include <string>

namespace deflect::solver {

enum class KernelType { cubic_spline, quintic_spline, wendland_c4 };

KernelType kernel_type_from_name(const std::string& name);  // throws std::invalid_argument
const char* kernel_name(KernelType type);

class Kernel {
 public:
  explicit Kernel(KernelType type);

  KernelType type() const { return type_; }
  /// Support radius in units of h.
  double extent() const { return extent_; }

  /// W(r, h) [1/m^3].
  double value(double r, double h) const {
    const double inv_h = 1.0 / h;
    return sigma_ * inv_h * inv_h * inv_h * shape(r * inv_h);
  }
  /// (1/r) dW/dr [1/m^5]; grad_i W_ij = r_ij * gradient_factor(|r_ij|, h). Finite at r = 0.
  double gradient_factor(double r, double h) const {
    const double inv_h = 1.0 / h;
    const double q = r * inv_h;
    return sigma_ * inv_h * inv_h * inv_h * inv_h * inv_h * shape_derivative_over_q(q);
  }
  /// dW/dr [1/m^4].
  double derivative(double r, double h) const { return r * gradient_factor(r, h); }

  /// Dimensionless shape w(q).
  double shape(double q) const;
  /// w'(q) / q, finite as q -> 0 for every kernel here.
  double shape_derivative_over_q(double q) const;
  /// Normalisation sigma so that 4 pi sigma integral w(q) q^2 dq = 1.
  double sigma() const { return sigma_; }

 private:
  KernelType type_;
  double extent_;
  double sigma_;
};

}  // namespace deflect::solver
