#include "deflect/solver/materials/mie_gruneisen.hpp"

#include "deflect/solver/materials/material_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace deflect::solver {

namespace {

// Shared by validate() and the JSON reader (see tillotson.cpp). Upper bounds catch unit slips.
struct Range {
  const char* key;
  double MieGruneisenParameters::*member;
  double min;
  double max;
  bool min_inclusive;
};
constexpr Range kRanges[] = {
    {"rho0_kg_m3", &MieGruneisenParameters::rho0_kg_m3, 0.0, 1e5, false},
    {"C0_m_s", &MieGruneisenParameters::C0_m_s, 0.0, 2e4, false},
    {"s", &MieGruneisenParameters::s, 0.0, 5.0, true},
    {"gamma0", &MieGruneisenParameters::gamma0, 0.0, 10.0, true},
};

// The compressed branch is continued along its tangent once 1 - (s - 1) mu falls to this value,
// far beyond any compression a linear U_s-u_p fit describes.
constexpr double kCapDenominator = 0.2;  // [1]

}  // namespace

void validate(const MieGruneisenParameters& p) {
  for (const auto& r : kRanges) {
    const double x = p.*r.member;
    const bool ok = std::isfinite(x) && (r.min_inclusive ? x >= r.min : x > r.min) && x <= r.max;
    if (!ok) {
      std::ostringstream out;
      out << "mie_gruneisen '" << p.name << "': " << r.key << " = " << x << " is outside the allowed range "
          << (r.min_inclusive ? "[" : "(") << r.min << ", " << r.max << "]";
      throw std::invalid_argument(out.str());
    }
  }
}

MieGruneisenEos::MieGruneisenEos(MieGruneisenParameters parameters, double c_min_fraction)
    : p_(std::move(parameters)) {
  validate(p_);
  if (!(c_min_fraction > 0.0 && c_min_fraction <= 1.0))
    throw std::invalid_argument("mie_gruneisen '" + p_.name + "': c_min_fraction must be in (0, 1]");
  mu_cap_ = p_.s > 1.0 ? (1.0 - kCapDenominator) / (p_.s - 1.0) : std::numeric_limits<double>::infinity();
  c_min_ = c_min_fraction * p_.C0_m_s;
}

void MieGruneisenEos::compressed_cold(double mu, double& pressure, double& dP_dmu) const {
  // f(mu) = mu (1 + k mu) / D^2 with k = 1 - Gamma0/2 and D = 1 - (s - 1) mu.
  const double k = 1.0 - 0.5 * p_.gamma0;
  const double D = 1.0 - (p_.s - 1.0) * mu;
  const double N = mu * (1.0 + k * mu);
  const double dN = 1.0 + 2.0 * k * mu;
  const double scale = p_.rho0_kg_m3 * p_.C0_m_s * p_.C0_m_s;  // [Pa]
  pressure = scale * N / (D * D);
  dP_dmu = scale * (dN / (D * D) + 2.0 * N * (p_.s - 1.0) / (D * D * D));
}

ThermoPoint MieGruneisenEos::thermo(double rho, double u) const {
  const double rho0 = p_.rho0_kg_m3;
  const double mu = rho / rho0 - 1.0;
  double cold = 0.0, dcold_dmu = 0.0;
  if (mu < 0.0) {
    cold = rho0 * p_.C0_m_s * p_.C0_m_s * mu;
    dcold_dmu = rho0 * p_.C0_m_s * p_.C0_m_s;
  } else if (mu <= mu_cap_) {
    compressed_cold(mu, cold, dcold_dmu);
  } else {
    compressed_cold(mu_cap_, cold, dcold_dmu);
    cold += dcold_dmu * (mu - mu_cap_);
  }
  ThermoPoint t;
  t.density = rho;
  t.pressure = cold + p_.gamma0 * rho0 * u;
  t.dP_drho = dcold_dmu / rho0;
  t.dP_du = p_.gamma0 * rho0;
  return t;
}

double MieGruneisenEos::gruneisen(double rho, double /*u*/) const { return p_.gamma0 * p_.rho0_kg_m3 / rho; }

void MieGruneisenEos::evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const {
  const double c_min2 = c_min_ * c_min_;
  for (const auto i : indices) {
    const ThermoPoint t = thermo(in.density[i], in.specific_energy[i]);
    out.pressure[i] = t.pressure;
    out.sound_speed[i] = std::sqrt(std::max(t.sound_speed_squared(), c_min2));
  }
}

std::unique_ptr<MieGruneisenEos> mie_gruneisen_from_json(ConfigSection& s) {
  const std::string material = s.choice("material", "", mie_gruneisen_material_names());
  const MieGruneisenParameters* base = material.empty() ? nullptr : find_mie_gruneisen_material(material);
  MieGruneisenParameters p = base ? *base : MieGruneisenParameters{};
  p.name = material.empty() ? "custom" : material;
  for (const auto& r : kRanges) {
    p.*r.member = base ? s.number(r.key, p.*r.member, r.min, r.max, r.min_inclusive)
                       : s.number(r.key, r.min, r.max, r.min_inclusive);
  }
  const double c_min_fraction = s.number("c_min_fraction", 0.01, 0.0, 1.0, false);
  return std::make_unique<MieGruneisenEos>(p, c_min_fraction);
}

}  // namespace deflect::solver
