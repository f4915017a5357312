#include "deflect/solver/kernel.hpp"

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
  with_kernel(type, [&](auto kernel) {
    extent_ = decltype(kernel)::extent;
    sigma_ = decltype(kernel)::sigma;
  });
}

double Kernel::shape(double q) const {
  switch (type_) {
    case KernelType::cubic_spline: return kernel_shapes::CubicSpline::shape(q);
    case KernelType::quintic_spline: return kernel_shapes::QuinticSpline::shape(q);
    case KernelType::wendland_c4: return kernel_shapes::WendlandC4::shape(q);
  }
  return 0.0;
}

double Kernel::shape_derivative_over_q(double q) const {
  switch (type_) {
    case KernelType::cubic_spline: return kernel_shapes::CubicSpline::shape_derivative_over_q(q);
    case KernelType::quintic_spline: return kernel_shapes::QuinticSpline::shape_derivative_over_q(q);
    case KernelType::wendland_c4: return kernel_shapes::WendlandC4::shape_derivative_over_q(q);
  }
  return 0.0;
}

}  // namespace deflect::solver
