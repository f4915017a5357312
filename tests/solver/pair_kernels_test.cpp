// The two-particle kernels of the pair sweeps (pair/*.hpp) against hand values: the pressure
// force of two particles at rest, the Monaghan-Gingold viscosity of an approaching pair, the
// solid stress force with and without the damage coupling, and the pairwise energy balance
// (m_i m_j [v_ij.F - e_i - e_j] = 0) that makes the sweeps conserve energy.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/pair/gas_pair.hpp"
#include "deflect/solver/pair/gradient_pair.hpp"
#include "deflect/solver/pair/solid_pair.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <numbers>

using namespace deflect::solver;

namespace {
// A pair 0.3 m apart along x with h_ij = 0.25 m: cubic spline at q = 1.2, where
// w'(q)/q = -0.75 (2 - q)^2 / q = -0.4, so (1/r) dW/dr = -0.4 / (pi h^5).
const Vec3 kR(0.3, 0.0, 0.0);
constexpr double kH = 0.25;
double hand_gradient_factor() { return -0.4 / (std::numbers::pi * std::pow(kH, 5)); }

Eigen::Matrix3d as_matrix(const SymTensor& s) {
  Eigen::Matrix3d m;
  m << s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2];
  return m;
}
}  // namespace

TEST_CASE("cubic-spline gradient factor at q = 1.2 equals the hand value", "[pairs]") {
  const double typed = TypedKernel<kernel_shapes::CubicSpline>::gradient_factor(0.3, kH);
  const double runtime = Kernel(KernelType::cubic_spline).gradient_factor(0.3, kH);
  std::cout << "gradient factor: " << typed << " (hand " << hand_gradient_factor() << ")\n";
  CHECK(typed == Approx(hand_gradient_factor()).epsilon(1e-14));
  CHECK(typed == runtime);  // the typed and run-time kernels are the same code
}

TEST_CASE("symmetric tensor times vector equals the full matrix product", "[pairs]") {
  const SymTensor s{1.5, -2.0, 0.25, 0.7, -1.1, 3.3};
  const Vec3 g(0.2, -1.7, 4.0);
  const Vec3 reference = as_matrix(s) * g;
  CHECK((pair::symmetric_times(s, g) - reference).norm() < 1e-14 * reference.norm());
}

TEST_CASE("gas pair at rest: the pressure force per unit mass^2 is (P_i/rho_i^2 + P_j/rho_j^2) grad W", "[pairs]") {
  pair::GasSide i, j;
  i.rho = 1000.0, i.P = 2e5, i.P_over_rho2 = 0.2, i.c = 300.0, i.m = 1.0;
  j.rho = 800.0, j.P = 1e5, j.P_over_rho2 = 1e5 / (800.0 * 800.0), j.c = 250.0, j.m = 2.0;
  const Vec3 grad_w = kR * hand_gradient_factor();
  ViscosityParameters viscosity;
  const auto t = pair::gas_pair(i, j, kR, kR.squaredNorm(), kR.norm(), kH, grad_w, viscosity);
  // Hand: 0.2 + 0.15625 = 0.35625 times grad W = (0.3 * -0.4 / (pi 0.25^5), 0, 0).
  const double expected_x = 0.35625 * 0.3 * hand_gradient_factor();
  std::cout << "gas force/m^2 x: " << t.force_per_mass2.x() << " (hand " << expected_x << ")\n";
  CHECK(t.force_per_mass2.x() == Approx(expected_x).epsilon(1e-14));
  CHECK(t.force_per_mass2.y() == 0.0);
  CHECK(t.work == 0.0);
  CHECK(t.mu == 0.0);
  CHECK(t.energy_i == 0.0);
}

TEST_CASE("gas pair approaching: Monaghan-Gingold viscosity and the pairwise energy balance", "[pairs]") {
  pair::GasSide i, j;
  i.rho = 1000.0, i.P = 2e5, i.P_over_rho2 = 0.2, i.c = 300.0, i.m = 1.0, i.v = Vec3(-50.0, 0.0, 0.0);
  j.rho = 800.0, j.P = 1e5, j.P_over_rho2 = 0.15625, j.c = 250.0, j.m = 2.0, j.v = Vec3(50.0, 10.0, 0.0);
  ViscosityParameters viscosity;  // C_l = 1, C_q = 2, eps = 0.01
  const Vec3 grad_w = kR * hand_gradient_factor();
  const auto t = pair::gas_pair(i, j, kR, kR.squaredNorm(), kR.norm(), kH, grad_w, viscosity);
  // Hand: v_ij . r_ij = -100 * 0.3 = -30; mu = 0.25 * -30 / (0.09 + 0.01 * 0.0625) = -82.7586...;
  // Pi = (-1 * 275 * mu + 2 * mu^2) / 900.
  const double mu = 0.25 * -30.0 / (0.09 + 0.01 * 0.0625);
  const double pi = (-275.0 * mu + 2.0 * mu * mu) / 900.0;
  std::cout << "mu " << t.mu << " (hand " << mu << "), Pi (hand) " << pi << "\n";
  CHECK(t.mu == Approx(mu).epsilon(1e-14));
  CHECK(t.force_per_mass2.x() == Approx((0.35625 + pi) * grad_w.x()).epsilon(1e-13));
  const Vec3 v_ij = i.v - j.v;
  const double balance = v_ij.dot(t.force_per_mass2) - (t.energy_i + t.energy_j);
  std::cout << "gas pair energy balance residual " << balance << " of " << v_ij.dot(t.force_per_mass2) << "\n";
  CHECK(std::abs(balance) < 1e-13 * std::abs(v_ij.dot(t.force_per_mass2)));
}

TEST_CASE("solid pair: stress force (S/rho^2 - P/rho^2) grad W, damage coupling in tension, energy balance", "[pairs]") {
  pair::SolidSide i, j;
  i.m = 1.0, i.rho = 2000.0, i.volume = 5e-4, i.c = 3000.0, i.v = Vec3(5.0, -2.0, 1.0);
  j.m = 1.5, j.rho = 2500.0, j.volume = 6e-4, j.c = 3500.0, j.v = Vec3(-1.0, 0.5, 0.0);
  const SymTensor S_i{2e6, -1e6, -1e6, 5e5, 0.0, 3e5}, S_j{-4e5, 8e5, -4e5, 0.0, -2e5, 1e5};
  const double P_i = 1e7, P_j = 5e6;
  for (int k = 0; k < 6; ++k) {
    i.S_over_rho2[k] = S_i[k] / (2000.0 * 2000.0);
    j.S_over_rho2[k] = S_j[k] / (2500.0 * 2500.0);
  }
  i.P_over_rho2 = P_i / (2000.0 * 2000.0);
  j.P_over_rho2 = P_j / (2500.0 * 2500.0);
  ViscosityParameters viscosity;
  const Vec3 grad_w = kR * hand_gradient_factor();
  const double r = kR.norm(), r2 = kR.squaredNorm();

  // Receding pair (v_ij . r_ij = 1.8 > 0): no viscosity; compression: no damage coupling.
  auto t = pair::solid_pair(i, j, kR, r2, r, kH, grad_w, viscosity);
  Eigen::Matrix3d sigma = as_matrix(i.S_over_rho2) + as_matrix(j.S_over_rho2);
  sigma.diagonal().array() -= i.P_over_rho2 + j.P_over_rho2;
  const Vec3 reference = sigma * grad_w;
  std::cout << "solid force/m^2: " << t.force_per_mass2.transpose() << " (reference " << reference.transpose() << ")\n";
  CHECK((t.force_per_mass2 - reference).norm() < 1e-13 * reference.norm());
  CHECK(t.mu == 0.0);
  const double balance = t.v_ij.dot(t.force_per_mass2) - (t.energy_i + t.energy_j);
  CHECK(std::abs(balance) < 1e-13 * std::abs(t.v_ij.dot(t.force_per_mass2)));

  // Damage 0.6 on i and a tensile pair (negative pressures): the deviatoric part is scaled by 0.4.
  i.damage = 0.6;
  i.P_over_rho2 = -P_i / (2000.0 * 2000.0);
  j.P_over_rho2 = -P_j / (2500.0 * 2500.0);
  t = pair::solid_pair(i, j, kR, r2, r, kH, grad_w, viscosity);
  Eigen::Matrix3d damaged = 0.4 * (as_matrix(i.S_over_rho2) + as_matrix(j.S_over_rho2));
  damaged.diagonal().array() -= i.P_over_rho2 + j.P_over_rho2;
  const Vec3 damaged_reference = damaged * grad_w;
  CHECK((t.force_per_mass2 - damaged_reference).norm() < 1e-13 * damaged_reference.norm());
  // The same pair in compression keeps its full deviatoric stress.
  i.P_over_rho2 = P_i / (2000.0 * 2000.0);
  j.P_over_rho2 = P_j / (2500.0 * 2500.0);
  t = pair::solid_pair(i, j, kR, r2, r, kH, grad_w, viscosity);
  CHECK((t.force_per_mass2 - reference).norm() < 1e-13 * reference.norm());
}

TEST_CASE("velocity-gradient pair terms recover a linear field from a full shell of neighbours", "[pairs]") {
  // 26 neighbours of a lattice point with spacing 0.1 and h = 0.12, velocity v = L x.
  Eigen::Matrix3d L;
  L << 1.0, 2.0, -0.5, 0.3, -1.0, 0.0, 0.7, 0.1, 0.4;
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero(), M = Eigen::Matrix3d::Zero();
  const double h = 0.12, volume = 1e-3;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const Vec3 x_j(0.1 * a, 0.1 * b, 0.1 * c);
        const Vec3 r_ij = -x_j;  // particle i at the origin
        const Vec3 grad_w = r_ij * TypedKernel<kernel_shapes::CubicSpline>::gradient_factor(r_ij.norm(), h);
        pair::add_gradient_terms(G, M, volume, -(L * x_j), r_ij, grad_w);
      }
  const Eigen::Matrix3d corrected = pair::corrected_gradient(G, M, 1e-3, true);
  const double error = (corrected - L).norm() / L.norm();
  std::cout << "corrected gradient error on a lattice: " << error << "\n";
  CHECK(error < 1e-13);
}
