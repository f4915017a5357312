// The pairwise equations conserve momentum and energy exactly in their semi-discrete form; the
// kick-drift-kick integrator is second order, so the energy error of a fixed interval falls
// 4x when dt halves.
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <random>
#include <string>

using namespace deflect::solver;

namespace {

Simulation make_random_gas(double cfl, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = 12;  // perturbed 12^3 lattice in a periodic unit box
  const double dx = 1.0 / n;
  ParticleStore store;
  store.resize_owned(n * n * n);
  std::int64_t id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++id) {
        const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
        store.get<field::Position>()[id] = (Vec3(i + 0.5, j + 0.5, k + 0.5) + 0.3 * jitter) * dx;
        store.get<field::Velocity>()[id] = Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
        store.get<field::Mass>()[id] = dx * dx * dx * (0.5 + unit(rng));
        store.get<field::Density>()[id] = 1.0;
        store.get<field::SpecificEnergy>()[id] = 1.0 + unit(rng);
        store.get<field::SmoothingLength>()[id] = 1.3 * dx;
        store.get<field::GlobalId>()[id] = id;
      }
  BoundaryBox box;
  box.periodic = {true, true, true};
  box.upper = Vec3::Ones();
  NumericsConfig numerics;
  numerics.density = DensityMode::summation;
  numerics.cfl = cfl;
  std::vector<Material> materials;
  materials.push_back({"gas", std::make_unique<IdealGasEos>(5.0 / 3.0)});
  return Simulation(MPI_COMM_SELF, box, numerics, std::move(materials), std::move(store));
}

}  // namespace

TEST_CASE("pairwise hydro forces conserve momentum and energy to round-off", "[hydro][conservation]") {
  auto simulation = make_random_gas(0.25);
  simulation.initialise();
  const auto& s = simulation.particles();
  Vec3 momentum_rate = Vec3::Zero();
  double momentum_scale = 0.0, energy_rate = 0.0, energy_scale = 0.0;
  for (std::size_t i = 0; i < s.n_owned(); ++i) {
    const double m = s.get<field::Mass>()[i];
    const Vec3& a = s.get<field::Acceleration>()[i];
    const Vec3& v = s.get<field::Velocity>()[i];
    const double du = s.get<field::EnergyRate>()[i];
    momentum_rate += m * a;
    momentum_scale += m * a.norm();
    energy_rate += m * (v.dot(a) + du);
    energy_scale += m * (std::abs(v.dot(a)) + std::abs(du));
  }
  const double momentum_error = momentum_rate.norm() / momentum_scale;
  const double energy_error = std::abs(energy_rate) / energy_scale;
  std::cout << "conservation: |sum m a| / sum m|a| = " << momentum_error
            << ", |sum m (v.a + du/dt)| / scale = " << energy_error << "\n";
  CHECK(momentum_error < 1e-13);
  CHECK(energy_error < 1e-13);
}

TEST_CASE("kick-drift-kick is second order: energy error falls ~4x when dt halves", "[hydro][integrator]") {
  double drift[2];
  const double cfl[2] = {0.2, 0.1};
  for (int k = 0; k < 2; ++k) {
    auto simulation = make_random_gas(cfl[k]);
    simulation.initialise();
    const double e0 = simulation.totals().total_energy();
    const Vec3 p0 = simulation.totals().momentum;
    simulation.advance_to(0.05);
    drift[k] = std::abs(simulation.totals().total_energy() - e0) / e0;
    const double momentum_drift = (simulation.totals().momentum - p0).norm();
    std::cout << "integrator: cfl " << cfl[k] << " steps " << simulation.step_count() << " |dE|/E = " << drift[k]
              << " |dP| = " << momentum_drift << "\n";
    CHECK(momentum_drift < 1e-14);
  }
  const double ratio = drift[0] / drift[1];
  std::cout << "integrator: energy error ratio for dt ratio 2 = " << ratio << " (2nd order: 4)\n";
  CHECK(drift[0] < 1e-3);
  CHECK(ratio > 3.0);
  CHECK(ratio < 5.5);
}

TEST_CASE("a run whose total energy blows up stops with an error that says so", "[hydro][conservation]") {
  auto simulation = make_random_gas(0.25);
  simulation.initialise();
  const double e0 = simulation.totals().total_energy();
  for (int k = 0; k < 5; ++k) REQUIRE_NOTHROW(simulation.step());  // an honest run passes the check
  const double honest = simulation.totals().total_energy();
  // What a blow-up leaves behind: one particle with far more kinetic energy than the whole gas had.
  auto& store = simulation.particles();
  const double m = store.get<field::Mass>()[0];
  const Vec3 kick(std::sqrt(2.0 * 3.0 * e0 / m), 0.0, 0.0);
  store.get<field::Velocity>()[0] += kick;
  store.get<field::VelocityHalf>()[0] += kick;
  std::string message;
  try {
    for (int k = 0; k < 3; ++k) simulation.step();
  } catch (const SimulationError& e) {
    message = e.what();
  }
  std::cout << "energy check: honest run drifted " << std::abs(honest - e0) / e0 << " of E0 in 5 steps; after the kick: "
            << message << "\n";
  CHECK(std::abs(honest - e0) / e0 < 1e-3);
  CHECK(message.find("energy blow-up") != std::string::npos);
  CHECK(message.find("max_energy_growth") != std::string::npos);
}
