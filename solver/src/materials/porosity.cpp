#include "deflect/solver/materials/porosity.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace deflect::solver {

double StrainAlphaParameters::alpha_x() const { return alpha0() * std::exp(kappa * (eps_x - eps_e)); }

double StrainAlphaParameters::eps_c() const {
  const double ax = alpha_x();
  return eps_x + 2.0 * (1.0 - ax) / (kappa * ax);
}

double strain_alpha_distension(const StrainAlphaParameters& p, double eps) {
  if (eps >= p.eps_e) return p.alpha0();
  if (eps >= p.eps_x) return p.alpha0() * std::exp(p.kappa * (eps - p.eps_e));
  const double eps_c = p.eps_c();
  if (eps <= eps_c) return 1.0;
  const double s = (eps_c - eps) / (eps_c - p.eps_x);
  return 1.0 + (p.alpha_x() - 1.0) * s * s;
}

StrainAlphaPorosity::StrainAlphaPorosity(StrainAlphaParameters parameters) : p_(parameters) {
  if (!(p_.porosity >= 0.0 && p_.porosity < 1.0)) throw std::invalid_argument("strain_alpha: porosity must be in [0, 1)");
  if (!(p_.eps_e <= 0.0)) throw std::invalid_argument("strain_alpha: eps_e must be in [-1, 0]");
  if (!(p_.kappa > 0.0)) throw std::invalid_argument("strain_alpha: kappa must be positive");
  if (!(p_.eps_x < p_.eps_e) || !(p_.alpha_x() > 1.0) || !(p_.alpha_x() <= p_.alpha0()))
    throw std::invalid_argument("strain_alpha: eps_x must lie below eps_e with 1 < alpha(eps_x) <= alpha0");
}

nlohmann::json StrainAlphaPorosity::to_json() const {
  return {{"model", "strain_alpha"}, {"porosity", p_.porosity},         {"eps_e", p_.eps_e},
          {"kappa", p_.kappa},       {"eps_x", p_.eps_x},               {"gruneisen_s0", p_.gruneisen_s0},
          {"c_s0_m_s", p_.c_s0_m_s}, {"eps_c_derived", p_.eps_c()},     {"alpha_x_derived", p_.alpha_x()}};
}

double StrainAlphaPorosity::compaction_strain_rate(double divv, double du) const {
  if (p_.gruneisen_s0 <= 0.0 || p_.c_s0_m_s <= 0.0) return divv;
  return divv - p_.gruneisen_s0 / (p_.c_s0_m_s * p_.c_s0_m_s) * du;
}

namespace {
std::unique_ptr<StrainAlphaPorosity> read_strain_alpha(ConfigSection& s, double reference_sound_speed_m_s) {
  StrainAlphaParameters p;
  // phi in [0, 1): the half-open range is checked here, so the message states it exactly.
  const auto& porosity = s.raw("porosity");
  if (!porosity.is_number() || !(porosity.get<double>() >= 0.0 && porosity.get<double>() < 1.0))
    s.fail("porosity", porosity.is_null() ? "a number in [0, 1) (required)" : "a number in [0, 1)");
  p.porosity = porosity.get<double>();
  p.eps_e = s.number("eps_e", p.eps_e, -1.0, 0.0);
  p.kappa = s.number("kappa", p.kappa, 0.0, 100.0, false);
  // Default: alpha_x = (1 + alpha0)/2, i.e. eps_x = eps_e + ln(alpha_x / alpha0) / kappa.
  const double alpha0 = p.alpha0();
  const double default_eps_x = p.eps_e + std::log(0.5 * (1.0 + alpha0) / alpha0) / p.kappa;
  if (s.has("eps_x")) {
    // eps_x must leave alpha_x in (1, alpha0]: eps_x in (eps_e - ln(alpha0)/kappa, eps_e].
    const double lowest = p.eps_e - std::log(alpha0) / p.kappa;
    p.eps_x = s.number("eps_x", default_eps_x, lowest, p.eps_e, false);
  } else {
    p.eps_x = default_eps_x;
  }
  p.gruneisen_s0 = s.number("gruneisen_s0", 0.0, 0.0, 10.0);
  p.c_s0_m_s = s.number("c_s0_m_s", reference_sound_speed_m_s, 0.0, 1e6);
  s.finish();
  if (p.porosity == 0.0) return nullptr;
  if (p.eps_x >= p.eps_e) s.fail("eps_x", "a number below eps_e");
  return std::make_unique<StrainAlphaPorosity>(p);
}
}  // namespace

PorosityRegistry& porosity_registry() {
  static PorosityRegistry registry = [] {
    PorosityRegistry r;
    r.add("strain_alpha", read_strain_alpha);
    return r;
  }();
  return registry;
}

std::unique_ptr<StrainAlphaPorosity> porosity_from_json(ConfigSection s, double reference_sound_speed_m_s) {
  return porosity_registry().create(s, reference_sound_speed_m_s);
}

}  // namespace deflect::solver
