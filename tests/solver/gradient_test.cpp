// Consistency of the discrete operators on a lattice: with a linear pressure field the SPH
// acceleration equals -grad P / rho, and with a linear velocity field the continuity equation
// gives d rho/dt = -rho div v, away from the boundary.
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <iostream>

using namespace deflect::solver;

TEST_CASE("pressure gradient and velocity divergence are exact for linear fields on a lattice", "[hydro]") {
  const int n = 16;
  const double dx = 1.0 / n, gamma = 5.0 / 3.0, gradient = 0.5, strain_rate = 0.3;
  ParticleStore store;
  store.resize_owned(n * n * n);
  std::int64_t id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++id) {
        const Vec3 x = Vec3(i + 0.5, j + 0.5, k + 0.5) * dx;
        store.get<field::Position>()[id] = x;
        store.get<field::Velocity>()[id] = Vec3(strain_rate * x[0], 0.0, 0.0);
        store.get<field::Mass>()[id] = dx * dx * dx;
        store.get<field::Density>()[id] = 1.0;
        store.get<field::SpecificEnergy>()[id] = 1.0 + gradient * x[0];
        store.get<field::SmoothingLength>()[id] = 1.2 * dx;
        store.get<field::GlobalId>()[id] = id;
      }
  NumericsConfig numerics;
  numerics.viscosity.linear = numerics.viscosity.quadratic = 0.0;  // expansion only, but be explicit
  numerics.max_h_ratio = 1.0 + 1e-12;  // keep the lattice's h
  std::vector<Material> materials;
  materials.push_back({"gas", std::make_unique<IdealGasEos>(gamma)});
  Simulation simulation(MPI_COMM_SELF, BoundaryBox{}, numerics, std::move(materials), std::move(store));
  simulation.initialise();
  const auto& s = simulation.particles();
  const double expected_ax = -(gamma - 1.0) * gradient;  // -dP/dx / rho with rho = 1
  double worst_a = 0, worst_div = 0;
  int interior = 0;
  for (std::size_t i = 0; i < s.n_owned(); ++i) {
    const Vec3& x = s.get<field::Position>()[i];
    if ((x.array() < 0.3).any() || (x.array() > 0.7).any()) continue;
    ++interior;
    worst_a = std::max(worst_a, std::abs(s.get<field::Acceleration>()[i][0] - expected_ax) / std::abs(expected_ax));
    worst_div = std::max(worst_div, std::abs(s.get<field::VelocityDivergence>()[i] - strain_rate) / strain_rate);
  }
  std::cout << "lattice consistency: " << interior << " interior particles, worst |a_x/a_exact - 1| = " << worst_a
            << ", worst |div v/exact - 1| = " << worst_div << "\n";
  CHECK(interior > 100);
  CHECK(worst_a < 0.02);
  CHECK(worst_div < 0.02);
}
