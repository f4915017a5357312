// Impact diagnostics on hand-built particle sets with known answers: the ejecta rule, Delta V,
// beta (Rivkin et al. 2021), momentum bookkeeping, damage fraction, and the crater fit on
// synthetic hyperboloid and paraboloid craters.
#include "deflect/solver/impact/diagnostics.hpp"
#include "impact_test_support.hpp"

#include <catch2/catch.hpp>

#include <iostream>

#include <cmath>
#include <random>

using namespace deflect::solver;
using namespace deflect::solver::impact;

namespace {

std::size_t add(ParticleStore& s, const Vec3& x, const Vec3& v, double m, int material, double rho = 2000.0,
                double damage = 0.0) {
  const std::size_t i = s.n_owned();
  s.resize_owned(i + 1);
  s.get<field::Position>()[i] = x;
  s.get<field::Velocity>()[i] = v;
  s.get<field::Mass>()[i] = m;
  s.get<field::MaterialId>()[i] = material;
  s.get<field::Density>()[i] = rho;
  s.get<field::Damage>()[i] = damage;
  s.get<field::SpecificEnergy>()[i] = 10.0;
  s.get<field::GlobalId>()[i] = static_cast<std::int64_t>(i);
  return i;
}

// A sphere of radius 10 m hit vertically at its top; orbital direction +x in the body frame.
ImpactSetup sphere_setup() {
  ProblemConfig problem = test::vertical_problem(Vec3(0, 0, 10), 0.5);
  problem.orbital_direction_body = Vec3(1, 0, 0);
  problem.frame.impactor_along_minus_z = false;  // keep the body frame, so hand-built positions read plainly
  ImpactorConfig impactor = test::small_impactor(0.5, Vec3(300, 0, -1000));
  return make_impact_setup(make_icosphere_mesh(10.0, 4), problem, impactor);
}

}  // namespace

TEST_CASE("ejecta rule, Delta V and momentum bookkeeping on a hand-built set", "[impact][diagnostics]") {
  const ImpactSetup setup = sphere_setup();
  ParticleStore s;
  // Asteroid: at rest or slow, inside; a fast particle just 0.5 m above the surface; one 5 m above
  // moving inward; one 5 m above moving outward below the escape speed.
  add(s, Vec3(0, 0, 0), Vec3(0.01, 0, 0), 1000.0, 0);
  add(s, Vec3(3, 0, 0), Vec3(-0.02, 0.1, 0), 2000.0, 0, 2000.0, 0.9);
  add(s, Vec3(0, 0, 10.5), Vec3(0.4, 0, 3.0), 10.0, 0);
  add(s, Vec3(0, 15, 0), Vec3(0.7, -2.0, 0), 20.0, 0);
  add(s, Vec3(0, 0, -15), Vec3(0.5, 0, -0.04), 30.0, 0);
  add(s, Vec3(0, 0, 9.8), Vec3(0.2, 0, -0.1), 5.0, 1);  // impactor material, embedded
  // Ejecta: >= 1 m above and moving out faster than 0.05 m/s (one of impactor material).
  add(s, Vec3(0, 0, 12), Vec3(-1.0, 0, 2.0), 7.0, 0, 2000.0, 1.0);
  add(s, Vec3(11.5, 0, 0), Vec3(0.3, 0, 0), 3.0, 0);
  add(s, Vec3(0, 0, 14), Vec3(0.5, 0.2, 0.06), 2.0, 1);

  ImpactDiagnostics diagnostics(setup, MPI_COMM_WORLD);
  const ImpactSample sample = diagnostics.sample(s);
  const MomentumBudget& b = sample.budget;
  const double m_a = 1000 + 2000 + 10 + 20 + 30 + 5;
  const double p_a = 1000 * 0.01 + 2000 * -0.02 + 10 * 0.4 + 20 * 0.7 + 30 * 0.5 + 5 * 0.2;
  INFO("M_A " << b.asteroid_mass << " ejecta " << b.ejecta_mass << " dV " << sample.delta_v_m_s);
  CHECK(b.asteroid_mass == Approx(m_a).epsilon(1e-15));
  CHECK(b.ejecta_mass == Approx(12.0).epsilon(1e-15));
  CHECK(b.impactor_mass_in_ejecta == Approx(2.0).epsilon(1e-15));
  CHECK(sample.delta_v_m_s == Approx(p_a / m_a).epsilon(1e-14));
  const double target_mass = m_a - 5 + 10;
  CHECK(sample.damaged_mass_fraction == Approx((2000.0 + 7.0) / target_mass).epsilon(1e-15));
  const double closure = (b.asteroid_momentum + b.ejecta_momentum - b.total_momentum).norm() / b.total_momentum.norm();
  std::cout << "hand-built set: dV " << sample.delta_v_m_s << " m/s (exact " << p_a / m_a
            << "), momentum closure " << closure << "\n";
  CHECK(closure < 1e-15);
  CHECK(b.internal_energy == Approx(10.0 * b.total_mass).epsilon(1e-15));
  const auto row = diagnostics.history_row(sample);
  CHECK(row.size() == ImpactDiagnostics::history_columns().size());
  CHECK(ImpactDiagnostics::history_columns()[0].name == "delta_v");
}

TEST_CASE("momentum bookkeeping closes to round-off on a random cloud", "[impact][diagnostics]") {
  const ImpactSetup setup = sphere_setup();
  ParticleStore s;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-25.0, 25.0), w(-3.0, 3.0), mass(0.1, 100.0);
  for (int k = 0; k < 20000; ++k) add(s, Vec3(u(rng), u(rng), u(rng)), Vec3(w(rng), w(rng), w(rng)), mass(rng), k % 7 == 0);
  ImpactDiagnostics diagnostics(setup, MPI_COMM_WORLD);
  const MomentumBudget b = diagnostics.sample(s).budget;
  const double closure = (b.asteroid_momentum + b.ejecta_momentum - b.total_momentum).norm() / b.total_momentum.norm();
  const double mass_closure = std::abs(b.asteroid_mass + b.ejecta_mass - b.total_mass) / b.total_mass;
  std::cout << "random cloud: ejecta " << b.ejecta_mass / b.total_mass << " of the mass, momentum closure " << closure
            << ", mass closure " << mass_closure << "\n";
  CHECK(b.ejecta_mass > 0.0);
  CHECK(closure < 1e-12);
  CHECK(mass_closure < 1e-13);
}

TEST_CASE("beta recovers the momentum multiplication it was built with", "[impact][diagnostics]") {
  // Head-on along o: beta = M_A dV / (M_s V_s).
  const Vec3 n(0, 0, -1);
  CHECK(rivkin_beta(1e9, 600.0, 2e-5 * 3.0, Vec3(0, 0, 6000.0) * -1.0, n, Vec3::Zero(), n) ==
        Approx(1e9 * 6e-5 / (600.0 * 6000.0)).epsilon(1e-14));
  // Oblique, with a recoil offset: M_A dV = M_s V_s.o + (beta - 1) M_s V_n (n + eps).o.
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    const Vec3 normal = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 o = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 eps = 0.2 * Vec3(g(rng), g(rng), g(rng));
    const Vec3 v_s = 7000.0 * (normal + 0.3 * Vec3(g(rng), g(rng), g(rng))).normalized();
    const double beta = 1.0 + 4.0 * std::abs(g(rng));
    const double m_s = 612.0, m_a = 6e8;
    const double v_n = v_s.dot(normal);
    if (std::abs(v_n * (normal + eps).dot(o)) < 100.0) continue;  // ill-posed: o nearly normal to the recoil
    const double dv = (m_s * v_s.dot(o) + (beta - 1.0) * m_s * v_n * (normal + eps).dot(o)) / m_a;
    worst = std::max(worst, std::abs(rivkin_beta(m_a, m_s, dv, v_s, normal, eps, o) - beta) / beta);
  }
  std::cout << "beta round trip: worst relative error " << worst << "\n";
  CHECK(worst < 1e-12);
}

TEST_CASE("crater fit recovers width and depth of synthetic craters", "[impact][diagnostics]") {
  // Exact quadric samples first (the fit alone), then particles with a crater cut out.
  struct Bowl {
    double depth, a, b, c;  // hyperboloid z = zc + c sqrt(1 + x^2/a^2 + y^2/b^2), zc = -(depth + c)
    double height(double x, double y) const { return -(depth + c) + c * std::sqrt(1 + x * x / (a * a) + y * y / (b * b)); }
    double half_width_x() const { const double s = (depth + c) / c; return a * std::sqrt(s * s - 1); }
    double half_width_y() const { const double s = (depth + c) / c; return b * std::sqrt(s * s - 1); }
  };
  const Bowl bowl{2.0, 3.0, 2.0, 1.5};
  std::vector<Vec3> points;
  for (double x = -8; x <= 8; x += 0.25)
    for (double y = -8; y <= 8; y += 0.25)
      if (bowl.height(x, y) < 0) points.emplace_back(x + 1.0, y - 0.5, bowl.height(x, y));
  const CraterFit exact = fit_crater_surface(points);
  REQUIRE(exact.ok);
  INFO(exact.reason);
  CHECK(exact.depth_m == Approx(bowl.depth).epsilon(1e-9));
  CHECK(exact.width_x_m == Approx(2 * bowl.half_width_x()).epsilon(1e-9));
  CHECK(exact.width_y_m == Approx(2 * bowl.half_width_y()).epsilon(1e-9));
  CHECK((exact.centre - Eigen::Vector2d(1.0, -0.5)).norm() < 1e-9);

  // Particles: a lattice box, top at z = 0 (a flat target hit vertically at the origin), with the
  // material above the bowl removed (ejected) or rarefied below 95% of its density.
  const double d = 0.25;
  ProblemConfig problem = test::vertical_problem(Vec3(0.125, 0.125, 0.0), d);
  problem.crater.fit_radius_m = 9.0;
  ImpactorConfig impactor = test::small_impactor(0.5, Vec3(0, 0, -1000));
  const ImpactSetup setup = make_impact_setup(make_box_mesh(Vec3(-12, -12, -8), Vec3(12, 12, 0)), problem, impactor);
  ImpactDiagnostics diagnostics(setup, MPI_COMM_WORLD);
  ParticleStore initial, now;
  for (double z = -d / 2; z > -6; z -= d)
    for (double y = -10 + d / 2; y < 10; y += d)
      for (double x = -10 + d / 2; x < 10; x += d) {
        add(initial, Vec3(x, y, z), Vec3::Zero(), 1.0, 0, 2000.0);
        const bool removed = z > bowl.height(x - 0.125, y - 0.125);
        if (!removed) add(now, Vec3(x, y, z), Vec3::Zero(), 1.0, 0, 2000.0);
        else if (x > 0) add(now, Vec3(x, y, z), Vec3::Zero(), 1.0, 0, 1800.0);  // rarefied, stays in place
      }
  diagnostics.initialise(initial);
  const CraterFit fit = diagnostics.crater(now);
  INFO(fit.reason);
  REQUIRE(fit.ok);
  const double width_x = 2 * bowl.half_width_x(), width_y = 2 * bowl.half_width_y();
  std::cout << "synthetic crater (" << now.n_owned() << " particles, spacing " << d << " m): width x " << fit.width_x_m
            << " (exact " << width_x << "), width y " << fit.width_y_m << " (exact " << width_y << "), depth "
            << fit.depth_m << " (exact " << bowl.depth << "), " << fit.cells << " cells, rms " << fit.rms_residual_m
            << " m\n";
  // Cell tops and particle centres quantise the surface to one spacing; allow two.
  CHECK(std::abs(fit.width_x_m - width_x) < 2 * d);
  CHECK(std::abs(fit.width_y_m - width_y) < 2 * d);
  CHECK(std::abs(fit.depth_m - bowl.depth) < 2 * d);
  const auto metrics = diagnostics.final_metrics(now, 1.5);
  CHECK(metrics["crater_depth_m"].get<double>() == Approx(fit.depth_m));
  CHECK(metrics["initial_asteroid_mass_kg"].get<double>() == Approx(double(initial.n_owned())));
}
