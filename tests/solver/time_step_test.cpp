// The time step of a particle much lighter than its neighbours. An impactor particle that has
// expanded inside a coarse target (6.6 kg at 50 kg/m^3 among 1,500 kg neighbours) rings faster than
// its own sound speed says: the neighbours' masses enter its density rate, and a step set by
// h_i / c_i alone let such a particle oscillate unstably until a run blew up (the strong-dense
// target of the resolution ladder at 0.5 m, t = 0.0203 s; docs/solver.md, "Time step"). The step
// now takes the sound speed chi = (kernel-summed density) / (own density) times larger.
#include "deflect/solver/materials/linear_eos.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <string>

using namespace deflect::solver;

namespace {

constexpr int kSide = 8;  // 8^3 lattice in a periodic unit box

/// A barotropic medium at rest and at zero pressure (linear EOS, rho0 1, c0 1), with its middle
/// particle replaced by one `mass_ratio` times lighter at `density_ratio` times lower density (its
/// own material: zero pressure there too), set moving at about a tenth of the sound speed. Its density
/// rate carries its neighbours' masses, so it rings in its cavity at ~chi c0 / h.
Simulation make_light_particle_in_heavy_medium(double mass_ratio, double density_ratio, int max_bins) {
  const double dx = 1.0 / kSide;
  ParticleStore store;
  store.resize_owned(kSide * kSide * kSide);
  std::int64_t id = 0;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j)
      for (int k = 0; k < kSide; ++k, ++id) {
        store.get<field::Position>()[id] = Vec3(i + 0.5, j + 0.5, k + 0.5) * dx;
        store.get<field::Velocity>()[id] = Vec3::Zero();
        store.get<field::Mass>()[id] = dx * dx * dx;
        store.get<field::Density>()[id] = 1.0;
        store.get<field::SpecificEnergy>()[id] = 0.0;
        store.get<field::SmoothingLength>()[id] = 1.3 * dx;
        store.get<field::MaterialId>()[id] = 0;
        store.get<field::GlobalId>()[id] = id;
      }
  const std::int64_t light = (kSide / 2 * kSide + kSide / 2) * kSide + kSide / 2;
  store.get<field::Velocity>()[light] = Vec3(0.1, 0.05, 0.0);
  store.get<field::Mass>()[light] = dx * dx * dx / mass_ratio;
  store.get<field::Density>()[light] = 1.0 / density_ratio;
  store.get<field::SmoothingLength>()[light] = 1.3 * std::cbrt(density_ratio / mass_ratio) * dx;
  store.get<field::MaterialId>()[light] = 1;
  BoundaryBox box;
  box.periodic = {true, true, true};
  box.upper = Vec3::Ones();
  NumericsConfig numerics;
  numerics.density = DensityMode::continuity;
  numerics.time_bins.max_bins = max_bins;
  std::vector<Material> materials;
  materials.push_back({"heavy", std::make_unique<LinearEos>(1.0, 1.0)});
  materials.push_back({"light", std::make_unique<LinearEos>(1.0 / density_ratio, 1.0)});
  return Simulation(MPI_COMM_SELF, box, numerics, std::move(materials), std::move(store));
}

}  // namespace

TEST_CASE("a light particle among heavy ones keeps a stable step: energy is conserved", "[hydro][time_step]") {
  // 300:1 in mass, 50:1 in density: chi ~ 30 (the blown-up ladder runs' particles had 4-60).
  // Measured: |dE|/E 9e-7 (global step) and 1.8e-5 (4 bins); with the step of c_i alone (chi
  // left out) 1.4e-2 and 4.8e-3, the ringing particle pumping energy into the medium.
  for (int max_bins : {0, 4}) {
    auto simulation = make_light_particle_in_heavy_medium(300.0, 50.0, max_bins);
    simulation.initialise();
    const double e0 = simulation.totals().total_energy();
    const std::size_t light = [&] {
      const auto& m = simulation.particles().get<field::Mass>();
      std::size_t k = 0;
      for (std::size_t i = 0; i < simulation.particles().n_owned(); ++i) k = m[i] < m[k] ? i : k;
      return k;
    }();
    const double chi = simulation.particles().get<field::KernelDensity>()[light] /
                       simulation.particles().get<field::Density>()[light];
    // t = 0.5 is four sound-crossing times of one spacing (0.125 at c0 = 1).
    std::string failure;
    try {
      simulation.advance_to(0.5);
    } catch (const SimulationError& e) {
      failure = e.what();
    }
    const double drift = std::abs(simulation.totals().total_energy() - e0) / e0;
    const double speed = simulation.particles().get<field::Velocity>()[light].norm();
    std::cout << "light particle (max_bins " << max_bins << "): chi " << chi << ", " << simulation.step_count()
              << " steps to t = " << simulation.time() << ", |dE|/E = " << drift << ", its speed " << speed << (failure.empty() ? "" : ", failed: " + failure) << "\n";
    CHECK(chi > 10.0);
    CHECK(failure.empty());
    CHECK(drift < 1e-4);
    CHECK(speed < 1.0);  // it started at ~0.11 c0: not thrown out
  }
}
