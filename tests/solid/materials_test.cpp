// Constitutive laws of strength, damage and porosity against their closed forms, the Material
// JSON's refusals, the Jaumann rate's objectivity, and exact conservation of the solid pair loop.
#include "deflect/solver/materials/material.hpp"
#include "deflect/solver/simulation.hpp"

#include "../../solver/src/solid/solid.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

using namespace deflect::solver;

namespace {

nlohmann::json rock() {
  return {{"name", "rock"},
          {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
          {"strength",
           {{"model", "collins"}, {"Y_s0_Pa", 1e7}, {"Y_d0_Pa", 1e5}, {"G_s0_Pa", 1e10}, {"G_d0_Pa", 1e8},
            {"Y_M_Pa", 3.5e9}, {"mu_intact", 1.2}, {"mu_damaged", 0.6}}},
          {"damage",
           {{"model", "weibull"}, {"k_per_m3", 5e30}, {"m", 9}, {"P_min_Pa", -1e6}, {"P_d_min_Pa", -1e2},
            {"activation", "pseudo_plastic_strain"}, {"crack_speed_fraction", 0.4}}},
          {"porosity", {{"model", "strain_alpha"}, {"porosity", 0.2}, {"eps_e", -1.88e-4}, {"kappa", 0.9}}}};
}

std::string refusal(const nlohmann::json& material) {
  try {
    material_from_json(ConfigSection(material, "run.json", "/target/material"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Collins yield: intact and damaged branches and their limits", "[materials][strength]") {
  CollinsParameters p;
  CHECK(collins_intact_yield(p, -1e8) == p.Y_s0_Pa);  // P' = max(P, 0)
  const double P = 1e8;
  const double expected = p.Y_s0_Pa + 1.2 * P / (1.0 + 1.2 * P / (p.Y_M_Pa - p.Y_s0_Pa));
  CHECK(collins_intact_yield(p, P) == Approx(expected).epsilon(1e-15));
  const double high = collins_intact_yield(p, 1e15);
  std::cout << "collins: Y_i(1e15 Pa) / Y_M = " << high / p.Y_M_Pa << "\n";
  CHECK(std::abs(high / p.Y_M_Pa - 1.0) < 1e-5);  // tends to the von Mises limit
  CHECK(collins_damaged_yield(p, P) == Approx(p.Y_d0_Pa + 0.6 * P));
  CHECK(collins_damaged_yield(p, 1e12) == Approx(collins_intact_yield(p, 1e12)));  // min(Y_i, Y_d)
  // Damage blends the branches; porosity scales strength and modulus by 1 - phi = 1/alpha.
  CHECK(collins_yield(p, P, 0.25, 1.25) ==
        Approx((0.75 * collins_intact_yield(p, P) + 0.25 * collins_damaged_yield(p, P)) * 0.8));
  CHECK(collins_shear_modulus(p, 0.5, 1.25) == Approx(0.5 * (p.G_s0_Pa + p.G_d0_Pa) * 0.8));
}

TEST_CASE("damaged pressure: tensile cut-offs P_min and P_d_min, compression unchanged", "[materials][damage]") {
  const double P_min = -1e6, P_d_min = -1e2;
  CHECK(damaged_pressure(5e8, 0.7, P_min, P_d_min) == Approx(5e8));
  CHECK(damaged_pressure(-5e5, 0.0, P_min, P_d_min) == -5e5);
  CHECK(damaged_pressure(-5e7, 0.0, P_min, P_d_min) == P_min);
  CHECK(damaged_pressure(-5e7, 1.0, P_min, P_d_min) == P_d_min);
  CHECK(damaged_pressure(-5e7, 0.5, P_min, P_d_min) == P_min + P_d_min);
}

TEST_CASE("Weibull flaws: weakest-flaw statistics follow 1 - exp(-k V eps^m) at every volume", "[materials][damage]") {
  WeibullParameters p;
  const int n = 20000;
  for (const double volume : {1e-6, 1e-6 / 8.0}) {
    const double eps_one = std::pow(1.0 / (p.k_per_m3 * volume), 1.0 / p.m);  // k V eps^m = 1
    int below = 0;
    std::vector<double> strains;
    for (int id = 0; id < n; ++id) {
      const double eps = weakest_flaw_strain(p, volume, 42, id);
      below += eps <= eps_one;
      strains.push_back(eps);
    }
    const double fraction = static_cast<double>(below) / n;
    const double expected = 1.0 - std::exp(-1.0);
    const double sigma = std::sqrt(expected * (1 - expected) / n);
    std::nth_element(strains.begin(), strains.begin() + n / 2, strains.end());
    const double median = strains[n / 2];
    const double median_expected = std::pow(std::log(2.0) / (p.k_per_m3 * volume), 1.0 / p.m);
    std::cout << "weibull V = " << volume << " m^3: P(eps_min <= eps_1) = " << fraction << " (expected " << expected
              << " +- " << sigma << "), median rel. error " << median / median_expected - 1.0 << "\n";
    CHECK(std::abs(fraction - expected) < 4.0 * sigma);
    CHECK(std::abs(median / median_expected - 1.0) < 0.01);
  }
  // The draw depends on (seed, id) only: the same particle gets the same flaw on any rank.
  CHECK(weakest_flaw_strain(p, 1e-6, 42, 1234) == weakest_flaw_strain(p, 1e-6, 42, 1234));
  CHECK(weakest_flaw_strain(p, 1e-6, 42, 1234) != weakest_flaw_strain(p, 1e-6, 43, 1234));
}

TEST_CASE("strain-alpha curve: regimes, continuity of alpha and its slope, full compaction", "[materials][porosity]") {
  StrainAlphaParameters p;
  p.porosity = 0.3;
  p.eps_x = p.eps_e + std::log(0.5 * (1.0 + p.alpha0()) / p.alpha0()) / p.kappa;
  const double d = 1e-7;
  auto slope = [&](double eps) { return (strain_alpha_distension(p, eps + d) - strain_alpha_distension(p, eps - d)) / (2 * d); };
  CHECK(strain_alpha_distension(p, 0.0) == p.alpha0());
  CHECK(strain_alpha_distension(p, p.eps_e) == p.alpha0());
  const double ax = strain_alpha_distension(p, p.eps_x);
  CHECK(ax == Approx(p.alpha_x()).epsilon(1e-14));
  const double jump = std::abs(strain_alpha_distension(p, p.eps_x + 1e-12) - strain_alpha_distension(p, p.eps_x - 1e-12));
  const double slope_jump = std::abs(slope(p.eps_x + 1e-5) - slope(p.eps_x - 1e-5)) / slope(p.eps_x);
  std::cout << "strain-alpha: alpha jump at eps_x " << jump << ", relative slope jump " << slope_jump << "\n";
  CHECK(jump < 1e-11);
  CHECK(slope_jump < 1e-3);
  CHECK(slope(p.eps_x + 1e-5) == Approx(p.kappa * p.alpha0() * std::exp(p.kappa * (p.eps_x + 1e-5 - p.eps_e))).epsilon(1e-5));
  CHECK(strain_alpha_distension(p, p.eps_c()) == Approx(1.0).epsilon(1e-14));
  CHECK(strain_alpha_distension(p, p.eps_c() - 0.1) == 1.0);
  CHECK(slope(p.eps_c() + 1e-5) == Approx(0.0).margin(1e-3));
}

TEST_CASE("Material JSON: the contract's example reads; bad input is refused by name and range", "[materials][config]") {
  const auto material = material_from_json(ConfigSection(rock(), "run.json", "/target/material"));
  CHECK(material.is_solid());
  CHECK(material.initial_distension() == Approx(1.25));
  CHECK(material.initial_density() == Approx(2700.0 * 0.8));  // M = V rho_s (1 - phi)
  CHECK(to_json(material)["strength"]["Y_s0_Pa"] == 1e7);

  struct Case {
    std::string what, pointer, key;
    nlohmann::json value;
    std::string expected;
  };
  const std::vector<Case> cases{
      {"porosity 1", "porosity", "porosity", 1.0, "[0, 1)"},
      {"porosity < 0", "porosity", "porosity", -0.1, "[0, 1)"},
      {"negative G_s0", "strength", "G_s0_Pa", -1.0, "G_s0_Pa"},
      {"Y_d0 > Y_s0", "strength", "Y_d0_Pa", 2e7, "Y_s0_Pa = 1e+07"},
      {"G_d0 > G_s0", "strength", "G_d0_Pa", 2e10, "G_s0_Pa = 1e+10"},
      {"P_min > 0", "damage", "P_min_Pa", 1.0, "P_min_Pa"},
      {"P_d_min > 0", "damage", "P_d_min_Pa", 1.0, "P_d_min_Pa"},
      {"|P_d_min| > |P_min|", "damage", "P_d_min_Pa", -2e6, "P_min_Pa = -1e+06"},
      {"unknown key", "strength", "Y_s0", 1.0, "Y_s0"},
  };
  for (const auto& c : cases) {
    auto bad = rock();
    bad[c.pointer][c.key] = c.value;
    const std::string message = refusal(bad);
    INFO(c.what << ": " << message);
    std::cout << "refused (" << c.what << "): " << message << "\n";
    CHECK(message.find("run.json: /target/material/" + c.pointer) != std::string::npos);
    CHECK(message.find(c.key) != std::string::npos);
    CHECK(message.find(c.expected) != std::string::npos);
  }
}

TEST_CASE("Jaumann rate: a rigidly rotating stress state rotates with the body", "[materials][strength]") {
  // dS/dt = Omega S - S Omega for a pure spin; integrated with RK4 over a quarter turn, S must
  // equal R S0 R^T. The stress rate comes from the solid stage itself (material_group_rates).
  ParticleStore store;
  store.resize_owned(1);
  const auto material = material_from_json(ConfigSection(rock(), "test", ""));
  const double omega = 2.0;  // [rad/s] about z
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(0, 1) = -omega;
  L(1, 0) = omega;  // v = omega x r
  store.get<field::VelocityGradient>()[0] = L;
  store.get<field::ShearModulus>()[0] = 1e10;
  store.get<field::SmoothingLength>()[0] = 1.0;
  store.get<field::Density>()[0] = 2700.0;
  const SymTensor S0{3e6, -1e6, -2e6, 1.5e6, 0.5e6, -0.7e6};
  NumericsConfig numerics;
  const std::vector<std::uint32_t> members{0};
  auto rate = [&](const SymTensor& S) {
    store.get<field::DeviatoricStress>()[0] = S;
    material_group_rates(store, material, members, numerics, 2.0);
    return store.get<field::DeviatoricStressRate>()[0];
  };
  auto axpy = [](const SymTensor& a, double f, const SymTensor& b) {
    SymTensor out;
    for (int k = 0; k < 6; ++k) out[k] = a[k] + f * b[k];
    return out;
  };
  const double angle = std::acos(-1.0) / 2.0;
  const int steps = 400;
  const double dt = angle / omega / steps;
  SymTensor S = S0;
  for (int k = 0; k < steps; ++k) {
    const auto k1 = rate(S);
    const auto k2 = rate(axpy(S, dt / 2, k1));
    const auto k3 = rate(axpy(S, dt / 2, k2));
    const auto k4 = rate(axpy(S, dt, k3));
    for (int c = 0; c < 6; ++c) S[c] += dt / 6 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d expected = R * solid::to_matrix(S0) * R.transpose();
  const double error = (solid::to_matrix(S) - expected).norm() / expected.norm();
  std::cout << "jaumann: |S - R S0 R^T| / |S0| after a quarter turn = " << error << "\n";
  CHECK(error < 1e-9);
}

TEST_CASE("solid pair loop conserves momentum and energy to round-off", "[materials][conservation]") {
  // With the artificial stress the scalar sweep runs; without it the batched one (on hosts with
  // AVX2), here with the periodic self-images of a small box.
  const double epsilon = GENERATE(0.3, 0.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = 10;
  const double dx = 0.1;  // [m]
  ParticleStore store;
  store.resize_owned(n * n * n);
  for (int id = 0; id < n * n * n; ++id) {
    const int i = id / (n * n), j = (id / n) % n, k = id % n;
    const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Position>()[id] = (Vec3(i + 0.5, j + 0.5, k + 0.5) + 0.3 * jitter) * dx;
    store.get<field::Velocity>()[id] = 10.0 * Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Density>()[id] = 2160.0 * (1.0 + 0.01 * (unit(rng) - 0.5));
    store.get<field::Mass>()[id] = 2160.0 * dx * dx * dx * (0.8 + 0.4 * unit(rng));
    store.get<field::SpecificEnergy>()[id] = 1e3 * unit(rng);
    store.get<field::SmoothingLength>()[id] = 1.5 * dx;
    store.get<field::GlobalId>()[id] = id;
    store.get<field::CrackFraction>()[id] = unit(rng) < 0.5 ? unit(rng) : 0.0;  // damaged pairs couple
    const double a = 1e6 * (unit(rng) - 0.5), b = 1e6 * (unit(rng) - 0.5);
    store.get<field::DeviatoricStress>()[id] = {a, b, -a - b, 1e6 * (unit(rng) - 0.5), 1e6 * (unit(rng) - 0.5),
                                                1e6 * (unit(rng) - 0.5)};
  }
  BoundaryBox box;
  box.periodic = {true, true, true};
  box.upper = Vec3::Constant(n * dx);
  NumericsConfig numerics;
  numerics.nodes_per_h = 1.5;
  numerics.artificial_stress.epsilon = epsilon;
  std::vector<Material> materials;
  auto config = rock();
  config["strength"]["Y_s0_Pa"] = 1e9;  // keep the random S inside the yield surface
  config["strength"]["Y_d0_Pa"] = 1e9;
  materials.push_back(material_from_json(ConfigSection(config, "test", "")));
  Simulation simulation(MPI_COMM_SELF, box, numerics, std::move(materials), std::move(store));
  simulation.initialise();
  const auto& s = simulation.particles();
  Vec3 momentum_rate = Vec3::Zero();
  double momentum_scale = 0, energy_rate = 0, energy_scale = 0, damaged = 0;
  for (std::size_t i = 0; i < s.n_owned(); ++i) {
    const double m = s.get<field::Mass>()[i];
    const Vec3& a = s.get<field::Acceleration>()[i];
    const double du = s.get<field::EnergyRate>()[i];
    const double va = s.get<field::Velocity>()[i].dot(a);
    momentum_rate += m * a;
    momentum_scale += m * a.norm();
    energy_rate += m * (va + du);
    energy_scale += m * (std::abs(va) + std::abs(du));
    damaged += s.get<field::Damage>()[i] > 0.0;
  }
  const double momentum_error = momentum_rate.norm() / momentum_scale;
  const double energy_error = std::abs(energy_rate) / energy_scale;
  std::cout << "solid conservation (" << damaged << " damaged particles, artificial stress " << epsilon
            << "): |sum m a| / scale = "
            << momentum_error << ", |sum m (v.a + du/dt)| / scale = " << energy_error << "\n";
  CHECK(damaged > 100);
  CHECK(momentum_error < 1e-13);
  CHECK(energy_error < 1e-13);
}
