#include "deflect/solver/eos.hpp"

#include <cmath>
#include <vector>

namespace deflect::solver {

void EquationOfState::evaluate_one(double density, double specific_energy, double& pressure,
                                   double& sound_speed) const {
  const std::uint32_t index = 0;
  evaluate({&density, &specific_energy}, {&pressure, &sound_speed}, std::span<const std::uint32_t>(&index, 1));
}

IdealGasEos::IdealGasEos(double gamma) : gamma_(gamma) {
  if (!(gamma > 1.0)) throw std::invalid_argument("ideal gas: gamma must exceed 1");
}

void IdealGasEos::evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const {
  for (const auto i : indices) {
    const double rho = in.density[i];
    // A negative energy would make c imaginary; it is floored here and the integrator reports it.
    const double u = std::max(in.specific_energy[i], 0.0);
    out.pressure[i] = (gamma_ - 1.0) * rho * u;
    out.sound_speed[i] = std::sqrt(gamma_ * (gamma_ - 1.0) * u);
  }
}

EosRegistry& EosRegistry::instance() {
  static EosRegistry registry;
  return registry;
}

EosRegistry::EosRegistry() {
  add("ideal_gas", [](ConfigSection& s) {
    return std::make_unique<IdealGasEos>(s.number("gamma", 5.0 / 3.0, 1.0, 10.0, /*min_inclusive=*/false));
  });
}

void EosRegistry::add(const std::string& type, Factory factory) { factories_[type] = std::move(factory); }

std::unique_ptr<EquationOfState> EosRegistry::create(ConfigSection& section) const {
  std::vector<std::string> types;
  for (const auto& [name, _] : factories_) types.push_back(name);
  const std::string type = section.choice("type", "", types);
  if (type.empty()) section.fail("type", "an EOS type");
  auto eos = factories_.at(type)(section);
  section.finish();
  return eos;
}

}  // namespace deflect::solver
