// Artificial conductivity (Price 2008): it conserves energy pair by pair, moves heat only from
// hot to cold, and on a lattice its rate equals the continuum limit of the SPH operator,
// computed here by quadrature of the kernel.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

using namespace deflect::solver;

namespace {

/// du/dt of the conductivity alone: the hydro rates with it minus those without it.
std::vector<double> conductive_rate(ParticleStore& store, const Kernel& kernel, ConductivityParameters conductivity) {
  PairList pairs;
  find_pairs(store.get<field::Position>(), store.get<field::SmoothingLength>(), store.n_owned(), kernel.extent(), pairs);
  ViscosityParameters with;
  with.conductivity = conductivity;
  hydro_derivatives(store, pairs, kernel, with);
  std::vector<double> rate = store.get<field::EnergyRate>();
  hydro_derivatives(store, pairs, kernel, ViscosityParameters{});
  for (std::size_t i = 0; i < store.n_owned(); ++i) rate[i] -= store.get<field::EnergyRate>()[i];
  return rate;
}

}  // namespace

TEST_CASE("artificial conductivity conserves energy pairwise and moves heat from hot to cold",
          "[hydro][conductivity]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = 10;
  const double dx = 0.1;  // [m]
  ParticleStore store;
  store.resize_owned(n * n * n);
  const IdealGasEos gas(5.0 / 3.0);
  for (int id = 0; id < n * n * n; ++id) {
    const Vec3 cell(id % n, (id / n) % n, id / (n * n));
    const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Position>()[id] = (cell + 0.3 * jitter) * dx;
    store.get<field::Velocity>()[id] = Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Mass>()[id] = dx * dx * dx * (0.5 + unit(rng));
    store.get<field::Density>()[id] = 0.8 + 0.4 * unit(rng);
    store.get<field::SpecificEnergy>()[id] = 1.0 + 3.0 * unit(rng);
    store.get<field::SmoothingLength>()[id] = 1.3 * dx * (0.8 + 0.4 * unit(rng));
    store.get<field::GlobalId>()[id] = id;
    gas.evaluate_one(store.get<field::Density>()[id], store.get<field::SpecificEnergy>()[id],
                     store.get<field::Pressure>()[id], store.get<field::SoundSpeed>()[id]);
  }
  const Kernel kernel(KernelType::cubic_spline);
  for (const auto signal : {ConductivitySignal::pressure, ConductivitySignal::velocity}) {
    const auto rate = conductive_rate(store, kernel, {1.0, signal});
    double net = 0, scale = 0, dissipation = 0;
    for (std::size_t i = 0; i < store.n_owned(); ++i) {
      const double m = store.get<field::Mass>()[i];
      net += m * rate[i];
      scale += m * std::abs(rate[i]);
      // d/dt of sum m u^2 / 2: heat flowing downhill can only reduce the spread of u.
      dissipation += m * store.get<field::SpecificEnergy>()[i] * rate[i];
    }
    const char* name = signal == ConductivitySignal::pressure ? "pressure" : "velocity";
    std::cout << "conductivity (" << name << " signal): |sum m du/dt| / sum m |du/dt| = " << std::abs(net) / scale
              << ", d/dt sum m u^2/2 = " << dissipation << " (scale " << scale << ")\n";
    INFO(name);
    CHECK(scale > 0.0);
    CHECK(std::abs(net) / scale < 1e-13);
    CHECK(dissipation < 0.0);
  }
}

TEST_CASE("artificial conductivity on a lattice matches the continuum limit of its operator",
          "[hydro][conductivity]") {
  // Uniform compression v = -lambda x makes the velocity signal |v_ij . r_hat| = lambda r_ij
  // exact, and a uniform lattice with rho = m/dx^3 makes m_j/rhobar = dx^3. For
  // u = u0 + delta cos(k x) the operator's continuum limit is
  //   du/dt = alpha lambda delta cos(k x_i) * I(k),
  //   I(k) = integral d^3r  r F(r) (1 - cos(k r_x)) = integral_0^R 4 pi r^3 F(r) (1 - sin(kr)/(kr)) dr,
  // with F = dW/dr (< 0), so heat leaves the crests. The lattice sum must approach it.
  const int nx = 40, ny = 9;
  const double dx = 0.05, h = 1.3 * dx, lambda = 2.0, alpha = 1.0, delta = 0.1;  // [m], [m], [1/s], [1], [J/kg]
  const double k = 2.0 * M_PI / (20 * dx);                                        // [1/m]
  ParticleStore store;
  store.resize_owned(nx * ny * ny);
  for (int id = 0; id < nx * ny * ny; ++id) {
    const Vec3 x = Vec3(id % nx, (id / nx) % ny, id / (nx * ny)) * dx;
    store.get<field::Position>()[id] = x;
    store.get<field::Velocity>()[id] = -lambda * x;
    store.get<field::Mass>()[id] = dx * dx * dx;
    store.get<field::Density>()[id] = 1.0;
    store.get<field::SpecificEnergy>()[id] = 1.0 + delta * std::cos(k * x.x());
    store.get<field::SmoothingLength>()[id] = h;
    store.get<field::Pressure>()[id] = 1.0;
    store.get<field::SoundSpeed>()[id] = 1.0;
    store.get<field::GlobalId>()[id] = id;
  }
  const Kernel kernel(KernelType::cubic_spline);
  const auto rate = conductive_rate(store, kernel, {alpha, ConductivitySignal::velocity});

  // I(k) by the midpoint rule over the kernel's support; F(r) = r * gradient_factor(r, h).
  const double support = kernel.extent() * h;
  const int steps = 20000;
  double integral = 0.0;
  for (int s = 0; s < steps; ++s) {
    const double r = (s + 0.5) * support / steps;
    const double F = r * kernel.gradient_factor(r, h);
    integral += 4.0 * M_PI * r * r * r * F * (1.0 - std::sin(k * r) / (k * r)) * support / steps;
  }
  // Compare at particles more than one support from every face (the lattice is not periodic).
  double worst = 0.0;
  int compared = 0;
  const double peak = alpha * lambda * delta * std::abs(integral);
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    const Vec3& x = store.get<field::Position>()[i];
    const bool interior = (x.array() > support).all() && x.x() < (nx - 1) * dx - support &&
                          x.y() < (ny - 1) * dx - support && x.z() < (ny - 1) * dx - support;
    if (!interior) continue;
    const double expected = alpha * lambda * delta * std::cos(k * x.x()) * integral;
    worst = std::max(worst, std::abs(rate[i] - expected) / peak);
    ++compared;
  }
  std::cout << "conductivity lattice vs continuum: " << compared << " particles, peak rate " << peak
            << " W/kg, max error / peak " << worst << "\n";
  CHECK(compared > 50);
  CHECK(worst < 0.03);
}

TEST_CASE("artificial conductivity: numerics keys, round trip and refusals", "[hydro][conductivity][config]") {
  const auto doc = nlohmann::json::parse(R"({"numerics": {"conductivity": {"alpha_u": 0.5, "signal": "velocity"}}})");
  ConfigSection top(doc, "run.json", "");
  const NumericsConfig n = numerics_from_json(top.section("numerics"));
  CHECK(n.viscosity.conductivity.alpha == 0.5);
  CHECK(n.viscosity.conductivity.signal == ConductivitySignal::velocity);
  const auto back_doc = to_json(n);
  ConfigSection back(back_doc, "resolved", "/numerics");
  const NumericsConfig again = numerics_from_json(back);
  CHECK(again.viscosity.conductivity.alpha == 0.5);
  CHECK(again.viscosity.conductivity.signal == ConductivitySignal::velocity);
  CHECK(NumericsConfig{}.viscosity.conductivity.alpha == 0.0);  // off unless asked for
  const auto bad = nlohmann::json::parse(R"({"conductivity": {"alpha_u": -1}})");
  CHECK_THROWS_WITH(numerics_from_json(ConfigSection(bad, "run.json", "/numerics")),
                    Catch::Contains("/numerics/conductivity/alpha_u") && Catch::Contains("[0, 10]"));
  const auto typo = nlohmann::json::parse(R"({"conductivity": {"alpha": 1}})");
  CHECK_THROWS_WITH(numerics_from_json(ConfigSection(typo, "run.json", "/numerics")),
                    Catch::Contains("/numerics/conductivity/alpha: unknown key"));
}
