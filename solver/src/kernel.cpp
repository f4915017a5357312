#include "deflect/solver/kernel.hpp"

#include <numbers>
#include <stdexcept>

namespace deflect::solver {

KernelType kernel_type_from_name(const std::string& name) {
  if (name == "cubic_spline") return KernelType::cubic_spline;
  if (name == "quintic_spline") return KernelType::quintic_spline;
  if (name == "wendland_c4") return KernelType::wendland_c4;
  throw std::invalid_argument("unknown kernel '" + name + "' (expected cubic_spline, quintic_spline or wendland_c4)");
}

const char* kernel_name(KernelType type) {
  switch (type) {
    case KernelType::cubic_spline: return "cubic_spline";
    case KernelType::quintic_spline: return "quintic_spline";
    case KernelType::wendland_c4: return "wendland_c4";
  }
  return "unknown";
}

Kernel::Kernel(KernelType type) : type_(type) {
  constexpr double pi = std::numbers::pi;
  switch (type) {
    case KernelType::cubic_spline:  // Monaghan & Lattanzio (1985) M4
      extent_ = 2.0;
      sigma_ = 1.0 / pi;
      break;
    case KernelType::quintic_spline:  // Schoenberg M6, support 3h
      extent_ = 3.0;
      sigma_ = 1.0 / (120.0 * pi);
      break;
    case KernelType::wendland_c4:  // Wendland (1995) C4 in 3D, written with support 2h (s = q/2)
      extent_ = 2.0;
      sigma_ = 495.0 / (256.0 * pi);
      break;
  }
}

double Kernel::shape(double q) const {
  switch (type_) {
    case KernelType::cubic_spline:
      if (q < 1.0) return 1.0 - 1.5 * q * q + 0.75 * q * q * q;
      if (q < 2.0) {
        const double t = 2.0 - q;
        return 0.25 * t * t * t;
      }
      return 0.0;
    case KernelType::quintic_spline: {
      if (q >= 3.0) return 0.0;
      auto p5 = [](double t) { return t * t * t * t * t; };
      double w = p5(3.0 - q);
      if (q < 2.0) w -= 6.0 * p5(2.0 - q);
      if (q < 1.0) w += 15.0 * p5(1.0 - q);
      return w;
    }
    case KernelType::wendland_c4: {
      const double s = 0.5 * q;
      if (s >= 1.0) return 0.0;
      const double t = 1.0 - s;
      const double t2 = t * t;
      return t2 * t2 * t2 * (1.0 + 6.0 * s + (35.0 / 3.0) * s * s);
    }
  }
  return 0.0;
}

double Kernel::shape_derivative_over_q(double q) const {
  switch (type_) {
    case KernelType::cubic_spline:
      if (q < 1.0) return -3.0 + 2.25 * q;
      if (q < 2.0) {
        const double t = 2.0 - q;
        return -0.75 * t * t / q;
      }
      return 0.0;
    case KernelType::quintic_spline: {
      if (q >= 3.0) return 0.0;
      if (q < 1.0) {
        // Expanded so the 1/q cancels analytically: w'(q)/q is a polynomial on [0, 1).
        // w(q) = 66 - 60 q^2 + 30 q^4 - 10 q^5 there.
        return -120.0 + 120.0 * q * q - 50.0 * q * q * q;
      }
      auto p4 = [](double t) { return t * t * t * t; };
      double dw = -5.0 * p4(3.0 - q);
      if (q < 2.0) dw += 30.0 * p4(2.0 - q);
      return dw / q;
    }
    case KernelType::wendland_c4: {
      // d/dq of (1-s)^6 (1 + 6 s + 35/3 s^2) with s = q/2 equals -(56/3) s (1-s)^5 (1 + 5 s) * (1/2);
      // divided by q = 2 s: -(14/3) (1-s)^5 (1 + 5 s).
      const double s = 0.5 * q;
      if (s >= 1.0) return 0.0;
      const double t = 1.0 - s;
      const double t2 = t * t;
      return -(14.0 / 3.0) * t2 * t2 * t * (1.0 + 5.0 * s);
    }
  }
  return 0.0;
}

}  // namespace deflect::solver
