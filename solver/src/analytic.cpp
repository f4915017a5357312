#include "deflect/solver/analytic.hpp"

#include <cmath>
#include <stdexcept>

namespace deflect::solver::analytic {

RiemannSolution::RiemannSolution(GasState left, GasState right, double gamma)
    : left_(left), right_(right), gamma_(gamma) {
  c_left_ = std::sqrt(gamma * left.pressure / left.density);
  c_right_ = std::sqrt(gamma * right.pressure / right.density);
  const double du = right.velocity - left.velocity;
  if (2.0 / (gamma - 1.0) * (c_left_ + c_right_) <= du) throw std::domain_error("Riemann problem creates vacuum");
  // Newton iteration on f(p) = f_L(p) + f_R(p) + du = 0 from the two-rarefaction guess.
  const double z = (gamma - 1.0) / (2.0 * gamma);
  double p = std::pow((c_left_ + c_right_ - 0.5 * (gamma - 1.0) * du) /
                          (c_left_ / std::pow(left.pressure, z) + c_right_ / std::pow(right.pressure, z)),
                      1.0 / z);
  for (int iteration = 0; iteration < 100; ++iteration) {
    double dl = 0, dr = 0;
    const double f = pressure_function(p, left_, c_left_, dl) + pressure_function(p, right_, c_right_, dr) + du;
    const double next = std::max(p - f / (dl + dr), 1e-14 * p);
    const bool converged = std::abs(next - p) < 1e-15 * (next + p);
    p = next;
    if (converged) break;
  }
  p_star_ = p;
  double dl = 0, dr = 0;
  u_star_ = 0.5 * (left.velocity + right.velocity) +
            0.5 * (pressure_function(p, right_, c_right_, dr) - pressure_function(p, left_, c_left_, dl));
}

double RiemannSolution::pressure_function(double p, const GasState& s, double c, double& derivative) const {
  const double g = gamma_;
  if (p > s.pressure) {  // shock
    const double a = 2.0 / ((g + 1.0) * s.density);
    const double b = (g - 1.0) / (g + 1.0) * s.pressure;
    const double root = std::sqrt(a / (p + b));
    derivative = root * (1.0 - 0.5 * (p - s.pressure) / (p + b));
    return (p - s.pressure) * root;
  }
  // rarefaction
  const double ratio = p / s.pressure;
  derivative = std::pow(ratio, -(g + 1.0) / (2.0 * g)) / (s.density * c);
  return 2.0 * c / (g - 1.0) * (std::pow(ratio, (g - 1.0) / (2.0 * g)) - 1.0);
}

GasState RiemannSolution::sample(double xi) const {
  const double g = gamma_;
  if (xi <= u_star_) {
    const GasState& s = left_;
    const double c = c_left_;
    if (p_star_ > s.pressure) {
      const double shock_speed =
          s.velocity - c * std::sqrt((g + 1.0) / (2.0 * g) * p_star_ / s.pressure + (g - 1.0) / (2.0 * g));
      if (xi <= shock_speed) return s;
      const double ratio = p_star_ / s.pressure;
      const double rho = s.density * (ratio + (g - 1.0) / (g + 1.0)) / ((g - 1.0) / (g + 1.0) * ratio + 1.0);
      return {rho, u_star_, p_star_};
    }
    const double head = s.velocity - c;
    const double c_star = c * std::pow(p_star_ / s.pressure, (g - 1.0) / (2.0 * g));
    const double tail = u_star_ - c_star;
    if (xi <= head) return s;
    if (xi >= tail) return {s.density * std::pow(p_star_ / s.pressure, 1.0 / g), u_star_, p_star_};
    const double factor = 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * c) * (s.velocity - xi);
    return {s.density * std::pow(factor, 2.0 / (g - 1.0)), 2.0 / (g + 1.0) * (c + 0.5 * (g - 1.0) * s.velocity + xi),
            s.pressure * std::pow(factor, 2.0 * g / (g - 1.0))};
  }
  const GasState& s = right_;
  const double c = c_right_;
  if (p_star_ > s.pressure) {
    const double shock_speed =
        s.velocity + c * std::sqrt((g + 1.0) / (2.0 * g) * p_star_ / s.pressure + (g - 1.0) / (2.0 * g));
    if (xi >= shock_speed) return s;
    const double ratio = p_star_ / s.pressure;
    const double rho = s.density * (ratio + (g - 1.0) / (g + 1.0)) / ((g - 1.0) / (g + 1.0) * ratio + 1.0);
    return {rho, u_star_, p_star_};
  }
  const double head = s.velocity + c;
  const double c_star = c * std::pow(p_star_ / s.pressure, (g - 1.0) / (2.0 * g));
  const double tail = u_star_ + c_star;
  if (xi >= head) return s;
  if (xi <= tail) return {s.density * std::pow(p_star_ / s.pressure, 1.0 / g), u_star_, p_star_};
  const double factor = 2.0 / (g + 1.0) - (g - 1.0) / ((g + 1.0) * c) * (s.velocity - xi);
  return {s.density * std::pow(factor, 2.0 / (g - 1.0)), 2.0 / (g + 1.0) * (-c + 0.5 * (g - 1.0) * s.velocity + xi),
          s.pressure * std::pow(factor, 2.0 * g / (g - 1.0))};
}

double sedov_xi0(double gamma) {
  if (std::abs(gamma - 5.0 / 3.0) < 1e-9) return 1.15167;
  if (std::abs(gamma - 1.4) < 1e-9) return 1.03275;
  throw std::invalid_argument("Sedov xi0 is tabulated for gamma = 5/3 and 1.4 only");
}

double sedov_shock_radius(double energy, double density, double time, double gamma) {
  return sedov_xi0(gamma) * std::pow(energy * time * time / density, 0.2);
}

double noh_density(double r, double t) {
  if (r < t / 3.0) return 64.0;
  const double f = 1.0 + t / r;
  return f * f;
}

}  // namespace deflect::solver::analytic
