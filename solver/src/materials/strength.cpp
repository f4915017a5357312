#include "deflect/solver/materials/strength.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace deflect::solver {

namespace {
std::string format(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
}  // namespace

double collins_intact_yield(const CollinsParameters& p, double pressure_Pa) {
  const double P = std::max(pressure_Pa, 0.0);
  return p.Y_s0_Pa + p.mu_intact * P / (1.0 + p.mu_intact * P / (p.Y_M_Pa - p.Y_s0_Pa));
}

double collins_damaged_yield(const CollinsParameters& p, double pressure_Pa) {
  const double P = std::max(pressure_Pa, 0.0);
  return std::min(collins_intact_yield(p, pressure_Pa), p.Y_d0_Pa + p.mu_damaged * P);
}

double collins_yield(const CollinsParameters& p, double pressure_Pa, double damage, double distension) {
  const double D = std::clamp(damage, 0.0, 1.0);
  const double blended = (1.0 - D) * collins_intact_yield(p, pressure_Pa) + D * collins_damaged_yield(p, pressure_Pa);
  return blended / distension;
}

double collins_shear_modulus(const CollinsParameters& p, double damage, double distension) {
  const double D = std::clamp(damage, 0.0, 1.0);
  return ((1.0 - D) * p.G_s0_Pa + D * p.G_d0_Pa) / distension;
}

VonMisesStrength::VonMisesStrength(VonMisesParameters parameters) : p_(parameters) {
  if (!(p_.Y_Pa >= 0.0)) throw std::invalid_argument("von_mises: Y_Pa must be in [0, inf)");
  if (!(p_.G_Pa >= 0.0)) throw std::invalid_argument("von_mises: G_Pa must be in [0, inf)");
}

nlohmann::json VonMisesStrength::to_json() const { return {{"model", "von_mises"}, {"Y_Pa", p_.Y_Pa}, {"G_Pa", p_.G_Pa}}; }

void VonMisesStrength::shear_modulus(StrengthInput in, double* G, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) G[i] = p_.G_Pa / in.distension[i];
}

void VonMisesStrength::yield_stress(StrengthInput in, double* Y, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) Y[i] = p_.Y_Pa / in.distension[i];
}

CollinsStrength::CollinsStrength(CollinsParameters parameters) : p_(parameters) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("collins: " + what);
  };
  require(p_.Y_s0_Pa >= 0.0, "Y_s0_Pa must be in [0, inf)");
  require(p_.Y_d0_Pa >= 0.0 && p_.Y_d0_Pa <= p_.Y_s0_Pa, "Y_d0_Pa must be in [0, Y_s0_Pa = " + format(p_.Y_s0_Pa) + "]");
  require(p_.G_s0_Pa >= 0.0, "G_s0_Pa must be in [0, inf)");
  require(p_.G_d0_Pa >= 0.0 && p_.G_d0_Pa <= p_.G_s0_Pa, "G_d0_Pa must be in [0, G_s0_Pa = " + format(p_.G_s0_Pa) + "]");
  require(p_.Y_M_Pa > p_.Y_s0_Pa, "Y_M_Pa must exceed Y_s0_Pa = " + format(p_.Y_s0_Pa));
  require(p_.mu_intact >= 0.0 && p_.mu_damaged >= 0.0, "mu_intact and mu_damaged must be in [0, inf)");
}

nlohmann::json CollinsStrength::to_json() const {
  return {{"model", "collins"},         {"Y_s0_Pa", p_.Y_s0_Pa},     {"Y_d0_Pa", p_.Y_d0_Pa},
          {"G_s0_Pa", p_.G_s0_Pa},      {"G_d0_Pa", p_.G_d0_Pa},     {"Y_M_Pa", p_.Y_M_Pa},
          {"mu_intact", p_.mu_intact}, {"mu_damaged", p_.mu_damaged}};
}

void CollinsStrength::shear_modulus(StrengthInput in, double* G, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) G[i] = collins_shear_modulus(p_, in.damage[i], in.distension[i]);
}

void CollinsStrength::yield_stress(StrengthInput in, double* Y, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) Y[i] = collins_yield(p_, in.pressure[i], in.damage[i], in.distension[i]);
}

namespace {

constexpr double huge_Pa = 1e15;  // far above any rock or metal modulus

std::unique_ptr<StrengthModel> read_von_mises(ConfigSection& s) {
  VonMisesParameters p;
  p.Y_Pa = s.number("Y_Pa", 0.0, huge_Pa);
  p.G_Pa = s.number("G_Pa", 0.0, huge_Pa);
  s.finish();
  return std::make_unique<VonMisesStrength>(p);
}

std::unique_ptr<StrengthModel> read_collins(ConfigSection& s) {
  CollinsParameters p;
  p.Y_s0_Pa = s.number("Y_s0_Pa", 0.0, huge_Pa);
  p.Y_d0_Pa = s.number("Y_d0_Pa", 0.0, huge_Pa);
  p.G_s0_Pa = s.number("G_s0_Pa", 0.0, huge_Pa);
  p.G_d0_Pa = s.number("G_d0_Pa", 0.0, huge_Pa);
  p.Y_M_Pa = s.number("Y_M_Pa", p.Y_M_Pa, 0.0, huge_Pa);
  p.mu_intact = s.number("mu_intact", p.mu_intact, 0.0, 10.0);
  p.mu_damaged = s.number("mu_damaged", p.mu_damaged, 0.0, 10.0);
  s.finish();
  if (p.Y_d0_Pa > p.Y_s0_Pa) s.fail("Y_d0_Pa", "a number in [0, Y_s0_Pa = " + format(p.Y_s0_Pa) + "]");
  if (p.G_d0_Pa > p.G_s0_Pa) s.fail("G_d0_Pa", "a number in [0, G_s0_Pa = " + format(p.G_s0_Pa) + "]");
  if (p.Y_M_Pa <= p.Y_s0_Pa) s.fail("Y_M_Pa", "a number in (Y_s0_Pa = " + format(p.Y_s0_Pa) + ", " + format(huge_Pa) + "]");
  return std::make_unique<CollinsStrength>(p);
}

}  // namespace

StrengthRegistry& strength_registry() {
  static StrengthRegistry registry = [] {
    StrengthRegistry r;
    r.add("von_mises", read_von_mises);
    r.add("collins", read_collins);
    return r;
  }();
  return registry;
}

std::unique_ptr<StrengthModel> strength_from_json(ConfigSection s) { return strength_registry().create(s); }

}  // namespace deflect::solver
