#include "deflect/solver/analytic.hpp"
#include "deflect/solver/eos.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace deflect::solver;

TEST_CASE("ideal gas: P = (gamma-1) rho u and c^2 = gamma P / rho", "[eos]") {
  const IdealGasEos gas(1.4);
  double p = 0, c = 0;
  gas.evaluate_one(2.0, 3.0, p, c);
  CHECK(p == Approx(0.4 * 2.0 * 3.0).epsilon(1e-15));
  CHECK(c * c == Approx(1.4 * p / 2.0).epsilon(1e-14));
  CHECK_THROWS(IdealGasEos(1.0));
  auto doc = nlohmann::json::parse(R"({"type": "ideal_gas", "gamma": 1.4, "extra": 1})");
  ConfigSection section(doc, "m.json", "/materials/0/eos");
  CHECK_THROWS_WITH(EosRegistry::instance().create(section), Catch::Contains("/materials/0/eos/extra"));
}

TEST_CASE("exact Riemann solver reproduces the published Sod star state", "[analytic]") {
  // Reference values (Toro 2009, table 4.3; PHYSICS.md §7).
  const analytic::RiemannSolution sod({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 1.4);
  CHECK(sod.star_pressure() == Approx(0.30313).epsilon(2e-5));
  CHECK(sod.star_velocity() == Approx(0.92745).epsilon(2e-5));
  const double t = 0.2;
  CHECK(sod.sample((0.6 - 0.5) / t).density == Approx(0.42632).epsilon(2e-5));  // left star, inside contact
  CHECK(sod.sample((0.8 - 0.5) / t).density == Approx(0.26557).epsilon(2e-5));  // right star, behind shock
  CHECK(sod.sample((0.86 - 0.5) / t).density == Approx(0.125));                 // ahead of the shock at 0.8504
  CHECK(sod.sample((0.84 - 0.5) / t).density == Approx(0.26557).epsilon(2e-5));
  CHECK(sod.sample((0.2 - 0.5) / t).density == Approx(1.0));                    // ahead of the rarefaction
}

TEST_CASE("Sedov and Noh reference formulas", "[analytic]") {
  CHECK(analytic::sedov_shock_radius(1.0, 1.0, 1.0, 5.0 / 3.0) == Approx(1.15167));
  CHECK_THROWS(analytic::sedov_xi0(1.3));
  CHECK(analytic::noh_density(0.1, 0.6) == 64.0);
  CHECK(analytic::noh_density(0.6, 0.6) == Approx(4.0));
}
