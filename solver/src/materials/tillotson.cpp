#include "deflect/solver/materials/tillotson.hpp"

#include "deflect/solver/materials/material_table.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace deflect::solver {

namespace {

// One allowed range per parameter, shared by validate() and the JSON reader so that both refuse
// the same sets with the same words. Upper bounds only catch unit slips (cgs for SI).
struct Range {
  const char* key;
  double TillotsonParameters::*member;
  double min;
  double max;
  bool min_inclusive;
};
constexpr Range kRanges[] = {
    {"rho0_kg_m3", &TillotsonParameters::rho0_kg_m3, 0.0, 1e5, false},
    {"a", &TillotsonParameters::a, 0.0, 10.0, true},
    {"b", &TillotsonParameters::b, 0.0, 10.0, true},
    {"A_Pa", &TillotsonParameters::A_Pa, 0.0, 1e13, false},
    {"B_Pa", &TillotsonParameters::B_Pa, 0.0, 1e13, true},
    {"alpha", &TillotsonParameters::alpha, 0.0, 100.0, true},
    {"beta", &TillotsonParameters::beta, 0.0, 100.0, true},
    {"E0_J_kg", &TillotsonParameters::E0_J_kg, 0.0, 1e12, false},
    {"E_iv_J_kg", &TillotsonParameters::E_iv_J_kg, 0.0, 1e12, false},
    {"E_cv_J_kg", &TillotsonParameters::E_cv_J_kg, 0.0, 1e12, false},
};

std::string range_text(const Range& r) {
  std::ostringstream out;
  out << (r.min_inclusive ? "[" : "(") << r.min << ", " << r.max << "]";
  return out.str();
}

bool inside(const Range& r, double x) {
  return std::isfinite(x) && (r.min_inclusive ? x >= r.min : x > r.min) && x <= r.max;
}

}  // namespace

void validate(const TillotsonParameters& p) {
  auto refuse = [&](const std::string& what) {
    throw std::invalid_argument("tillotson '" + p.name + "': " + what);
  };
  for (const auto& r : kRanges) {
    const double x = p.*r.member;
    if (!inside(r, x)) {
      std::ostringstream out;
      out << r.key << " = " << x << " is outside the allowed range " << range_text(r);
      refuse(out.str());
    }
  }
  if (!(p.a + p.b > 0.0)) refuse("a + b must be > 0 (no thermal pressure otherwise)");
  if (!(p.E_cv_J_kg > p.E_iv_J_kg)) refuse("E_cv_J_kg must be > E_iv_J_kg");
}

double ColdExpansionCut::factor(double eta) const {
  if (!on() || eta >= eta_min) return 1.0;
  if (eta <= eta_zero) return 0.0;
  return (eta - eta_zero) / (eta_min - eta_zero);
}

double ColdExpansionCut::slope(double eta) const {
  return on() && eta < eta_min && eta > eta_zero ? 1.0 / (eta_min - eta_zero) : 0.0;
}

TillotsonEos::TillotsonEos(TillotsonParameters parameters, ExpandedColdB expanded_cold_b, double c_min_fraction,
                           ColdExpansionCut cold_cut)
    : p_(std::move(parameters)), expanded_cold_b_(expanded_cold_b), cold_cut_(cold_cut) {
  validate(p_);
  if (!(c_min_fraction > 0.0 && c_min_fraction <= 1.0))
    throw std::invalid_argument("tillotson '" + p_.name + "': c_min_fraction must be in (0, 1]");
  const bool cut_valid = cold_cut_.on() ? (cold_cut_.eta_zero >= 0.0 && cold_cut_.eta_zero < cold_cut_.eta_min &&
                                           cold_cut_.eta_min <= 1.0)
                                        : cold_cut_.eta_zero == 0.0 && cold_cut_.eta_min == 0.0;
  if (!cut_valid)
    throw std::invalid_argument("tillotson '" + p_.name +
                                "': the cold cut needs 0 <= cold_cut_eta_zero < cold_cut_eta_min <= 1 (or both 0: off)");
  c_min_ = c_min_fraction * reference_sound_speed();
}

double TillotsonEos::reference_sound_speed() const { return std::sqrt(p_.A_Pa / p_.rho0_kg_m3); }

ThermoPoint TillotsonEos::thermo(double rho, double specific_energy) const {
  const double u = std::max(specific_energy, 0.0);  // [J/kg]
  const double rho0 = p_.rho0_kg_m3;
  const double eta = rho / rho0;
  const double mu = eta - 1.0;
  const double omega = 1.0 + u / (p_.E0_J_kg * eta * eta);
  // d(omega)/d(rho) = -2 (omega - 1) / rho and d(omega)/du = (omega - 1) / u = 1 / (E0 eta^2).
  const double b_over_omega = p_.b / omega;
  const double thermal_drho = 2.0 * p_.b * u * (omega - 1.0) / (omega * omega);  // from d(b/omega)/drho * rho u
  const double thermal_du = p_.b * rho * (omega - 1.0) / (omega * omega);         // from d(b/omega)/du * rho u

  // Compressed and cold expanded branch P_c.
  const double B_term = (mu < 0.0 && expanded_cold_b_ == ExpandedColdB::drop) ? 0.0 : p_.B_Pa;  // [Pa]
  ThermoPoint cold;
  cold.density = rho;
  cold.pressure = (p_.a + b_over_omega) * rho * u + p_.A_Pa * mu + B_term * mu * mu;
  cold.dP_drho = (p_.a + b_over_omega) * u + thermal_drho + (p_.A_Pa + 2.0 * B_term * mu) / rho0;
  cold.dP_du = (p_.a + b_over_omega) * rho - thermal_du;
  if (mu < 0.0 && cold_cut_.on()) {
    const double f = cold_cut_.factor(eta);
    cold.dP_drho = f * cold.dP_drho + cold.pressure * cold_cut_.slope(eta) / rho0;
    cold.dP_du *= f;
    cold.pressure *= f;
  }
  if (mu >= 0.0 || u <= p_.E_iv_J_kg) return cold;

  // Hot expanded branch P_e = a rho u + [b rho u / omega + A mu e^{-beta chi}] e^{-alpha chi^2}.
  const double chi = 1.0 / eta - 1.0;
  const double dchi_drho = -rho0 / (rho * rho);
  const double decay = std::exp(-p_.alpha * chi * chi);
  const double cold_decay = std::exp(-p_.beta * chi);
  const double F = b_over_omega * rho * u;
  const double dF_drho = b_over_omega * u + thermal_drho;
  const double dF_du = b_over_omega * rho - thermal_du;
  const double G = p_.A_Pa * mu * cold_decay;
  const double dG_drho = p_.A_Pa * cold_decay * (1.0 / rho0 - p_.beta * mu * dchi_drho);
  const double ddecay_drho = decay * (-2.0 * p_.alpha * chi * dchi_drho);
  ThermoPoint hot;
  hot.density = rho;
  hot.pressure = p_.a * rho * u + (F + G) * decay;
  hot.dP_drho = p_.a * u + (dF_drho + dG_drho) * decay + (F + G) * ddecay_drho;
  hot.dP_du = p_.a * rho + dF_du * decay;
  if (u >= p_.E_cv_J_kg) return hot;

  // Partial vaporisation: P = [(u - E_iv) P_e + (E_cv - u) P_c] / (E_cv - E_iv), linear in u.
  const double width = p_.E_cv_J_kg - p_.E_iv_J_kg;
  const double w_hot = (u - p_.E_iv_J_kg) / width;
  const double w_cold = (p_.E_cv_J_kg - u) / width;
  ThermoPoint blend;
  blend.density = rho;
  blend.pressure = w_hot * hot.pressure + w_cold * cold.pressure;
  blend.dP_drho = w_hot * hot.dP_drho + w_cold * cold.dP_drho;
  blend.dP_du = w_hot * hot.dP_du + w_cold * cold.dP_du + (hot.pressure - cold.pressure) / width;
  return blend;
}

void TillotsonEos::evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const {
  const double c_min2 = c_min_ * c_min_;
  for (const auto i : indices) {
    const ThermoPoint t = thermo(in.density[i], in.specific_energy[i]);
    out.pressure[i] = t.pressure;
    out.sound_speed[i] = std::sqrt(std::max(t.sound_speed_squared(), c_min2));
  }
}

std::unique_ptr<TillotsonEos> tillotson_from_json(ConfigSection& s) {
  const std::string material = s.choice("material", "", tillotson_material_names());
  const TillotsonParameters* base = material.empty() ? nullptr : find_tillotson_material(material);
  TillotsonParameters p = base ? *base : TillotsonParameters{};
  p.name = material.empty() ? "custom" : material;
  for (const auto& r : kRanges) {
    p.*r.member = base ? s.number(r.key, p.*r.member, r.min, r.max, r.min_inclusive)
                       : s.number(r.key, r.min, r.max, r.min_inclusive);
  }
  if (!(p.E_cv_J_kg > p.E_iv_J_kg)) {
    std::ostringstream expected;
    expected << "a number > E_iv_J_kg = " << p.E_iv_J_kg << " (complete after incipient vaporisation)";
    s.fail("E_cv_J_kg", expected.str());
  }
  if (!(p.a + p.b > 0.0)) s.fail("b", "a + b > 0");
  const auto cold_b = s.choice("expanded_cold_B", "classic", {"classic", "drop"}) == "drop" ? ExpandedColdB::drop
                                                                                           : ExpandedColdB::classic;
  const double c_min_fraction = s.number("c_min_fraction", 0.01, 0.0, 1.0, false);
  ColdExpansionCut cut;
  cut.eta_min = s.number("cold_cut_eta_min", 0.0, 0.0, 1.0, true);
  cut.eta_zero = s.number("cold_cut_eta_zero", 0.0, 0.0, 1.0, true);
  if (cut.on() && !(cut.eta_zero < cut.eta_min)) {
    std::ostringstream expected;
    expected << "a number in [0, cold_cut_eta_min = " << cut.eta_min << ")";
    s.fail("cold_cut_eta_zero", expected.str());
  }
  if (!cut.on() && cut.eta_zero != 0.0) s.fail("cold_cut_eta_min", "a number in (cold_cut_eta_zero, 1] when cold_cut_eta_zero is given");
  return std::make_unique<TillotsonEos>(p, cold_b, c_min_fraction, cut);
}

}  // namespace deflect::solver
