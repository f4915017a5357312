#pragma once
// Reference solutions for the verification problems (PHYSICS.md §7).
namespace deflect::solver::analytic {

struct GasState {
  double density;
  double velocity;
  double pressure;
};

/// Exact solution of the 1D Riemann problem for an ideal gas (Toro 2009, ch. 4).
class RiemannSolution {
 public:
  RiemannSolution(GasState left, GasState right, double gamma);
  /// State at similarity coordinate xi = (x - x0) / t.
  GasState sample(double xi) const;
  double star_pressure() const { return p_star_; }
  double star_velocity() const { return u_star_; }

 private:
  double pressure_function(double p, const GasState& s, double c, double& derivative) const;
  GasState left_, right_;
  double gamma_, c_left_, c_right_;
  double p_star_ = 0, u_star_ = 0;
};

/// Sedov–Taylor similarity constant xi0 for a point blast in 3D (from Kamm & Timmes 2007 tables).
/// Only the two adiabatic indices used by the tests are tabulated; others throw.
double sedov_xi0(double gamma);
/// Shock radius R(t) = xi0 (E t^2 / rho0)^(1/5) [m].
double sedov_shock_radius(double energy, double density, double time, double gamma);

/// Noh (1987) spherical implosion with unit inflow speed and density, gamma = 5/3:
/// density 64 inside r < t/3, (1 + t/r)^2 outside.
double noh_density(double r, double t);

}  // namespace deflect::solver::analytic
