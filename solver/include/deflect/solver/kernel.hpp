#pragma once
// SPH smoothing kernels in 3D. W(r, h) = sigma / h^3 * w(q), q = r / h, support q < extent.
// The neighbour search takes its radius from `extent()`, never from a separate constant.
//
// The polynomials are evaluated directly rather than tabulated: a 3-branch polynomial costs
// fewer cycles than a table lookup with interpolation and carries no interpolation error.
// Each kernel is also a type (kernel_shapes::*) so that a pair loop is compiled once per kernel
// with the polynomial inlined (with_kernel); Kernel is the run-time-chosen face of the same code.
#include <cmath>
#include <numbers>
#include <string>

namespace deflect::solver {

enum class KernelType { cubic_spline, quintic_spline, wendland_c4 };

KernelType kernel_type_from_name(const std::string& name);  // throws std::invalid_argument
const char* kernel_name(KernelType type);

namespace kernel_shapes {

struct CubicSpline {  // Monaghan & Lattanzio (1985) M4
  static constexpr KernelType type = KernelType::cubic_spline;
  static constexpr double extent = 2.0;
  static constexpr double sigma = 1.0 / std::numbers::pi;
  // Every piece is evaluated and one selected: q < 1 is unpredictable in a pair loop, and a
  // branch-free shape lets the batch pair kernel vectorise (pair/solid_pair_batch.hpp). The
  // selected piece is computed exactly as a branch would compute it.
  [[gnu::always_inline]] static double shape(double q) {
    const double inner = 1.0 - 1.5 * q * q + 0.75 * q * q * q;
    const double t = 2.0 - q;
    const double outer = 0.25 * t * t * t;
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }
  [[gnu::always_inline]] static double shape_derivative_over_q(double q) {
    const double t = 2.0 - q;
    const double inner = -3.0 + 2.25 * q;
    const double outer = -0.75 * t * t / q;
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }
};

struct QuinticSpline {  // Schoenberg M6, support 3h
  static constexpr KernelType type = KernelType::quintic_spline;
  static constexpr double extent = 3.0;
  static constexpr double sigma = 1.0 / (120.0 * std::numbers::pi);
  // Branch-free like the cubic spline: each piece is computed as a branch would, then selected.
  [[gnu::always_inline]] static double shape(double q) {
    auto p5 = [](double t) { return t * t * t * t * t; };
    const double w3 = p5(3.0 - q);
    const double w2 = q < 2.0 ? w3 - 6.0 * p5(2.0 - q) : w3;
    const double w1 = q < 1.0 ? w2 + 15.0 * p5(1.0 - q) : w2;
    return q >= 3.0 ? 0.0 : w1;
  }
  [[gnu::always_inline]] static double shape_derivative_over_q(double q) {
    // Expanded so the 1/q cancels analytically: w'(q)/q is a polynomial on [0, 1).
    // w(q) = 66 - 60 q^2 + 30 q^4 - 10 q^5 there.
    const double inner = -120.0 + 120.0 * q * q - 50.0 * q * q * q;
    auto p4 = [](double t) { return t * t * t * t; };
    const double dw3 = -5.0 * p4(3.0 - q);
    const double dw = q < 2.0 ? dw3 + 30.0 * p4(2.0 - q) : dw3;
    const double outer = dw / q;
    return q >= 3.0 ? 0.0 : (q < 1.0 ? inner : outer);
  }
};

struct WendlandC4 {  // Wendland (1995) C4 in 3D, written with support 2h (s = q/2)
  static constexpr KernelType type = KernelType::wendland_c4;
  static constexpr double extent = 2.0;
  static constexpr double sigma = 495.0 / (256.0 * std::numbers::pi);
  [[gnu::always_inline]] static double shape(double q) {
    const double s = 0.5 * q;
    const double t = 1.0 - s;
    const double t2 = t * t;
    const double w = t2 * t2 * t2 * (1.0 + 6.0 * s + (35.0 / 3.0) * s * s);
    return s >= 1.0 ? 0.0 : w;
  }
  [[gnu::always_inline]] static double shape_derivative_over_q(double q) {
    // d/dq of (1-s)^6 (1 + 6 s + 35/3 s^2) with s = q/2 equals -(56/3) s (1-s)^5 (1 + 5 s) * (1/2);
    // divided by q = 2 s: -(14/3) (1-s)^5 (1 + 5 s).
    const double s = 0.5 * q;
    const double t = 1.0 - s;
    const double t2 = t * t;
    const double dw = -(14.0 / 3.0) * t2 * t2 * t * (1.0 + 5.0 * s);
    return s >= 1.0 ? 0.0 : dw;
  }
};

}  // namespace kernel_shapes

/// W and its gradient factor for a kernel known at compile time (the pair loops' form).
template <class Shape>
struct TypedKernel {
  static constexpr KernelType type = Shape::type;
  static constexpr double extent = Shape::extent;
  static constexpr double sigma = Shape::sigma;
  /// W(r, h) [1/m^3].
  [[gnu::always_inline]] static double value(double r, double h) {
    const double inv_h = 1.0 / h;
    return Shape::sigma * inv_h * inv_h * inv_h * Shape::shape(r * inv_h);
  }
  /// (1/r) dW/dr [1/m^5]; grad_i W_ij = r_ij * gradient_factor(|r_ij|, h). Finite at r = 0.
  [[gnu::always_inline]] static double gradient_factor(double r, double h) {
    const double inv_h = 1.0 / h;
    const double q = r * inv_h;
    return Shape::sigma * inv_h * inv_h * inv_h * inv_h * inv_h * Shape::shape_derivative_over_q(q);
  }
};

/// Calls fn(TypedKernel<Shape>{}) for the kernel `type`: one compiled loop per kernel.
template <class Fn>
decltype(auto) with_kernel(KernelType type, Fn&& fn) {
  switch (type) {
    case KernelType::quintic_spline: return fn(TypedKernel<kernel_shapes::QuinticSpline>{});
    case KernelType::wendland_c4: return fn(TypedKernel<kernel_shapes::WendlandC4>{});
    case KernelType::cubic_spline: break;
  }
  return fn(TypedKernel<kernel_shapes::CubicSpline>{});
}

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
