#pragma once
// Equations of state behind one interface. A material's EOS is evaluated once per material
// group over an index list, never switched on per particle.
#include "deflect/solver/config.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>

namespace deflect::solver {

struct EosInput {
  const double* density;          // [kg/m^3]
  const double* specific_energy;  // [J/kg]
};
struct EosOutput {
  double* pressure;     // [Pa]
  double* sound_speed;  // [m/s]
};

class EquationOfState {
 public:
  virtual ~EquationOfState() = default;
  virtual std::string name() const = 0;
  /// Evaluates P and c for the particles listed in `indices`.
  virtual void evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const = 0;
  /// Single-state convenience for tests and set-up.
  void evaluate_one(double density, double specific_energy, double& pressure, double& sound_speed) const;
  /// Reference density [kg/m^3] (0 for a gas without one).
  virtual double reference_density() const { return 0.0; }
};

/// P = (gamma - 1) rho u, c = sqrt(gamma P / rho).
class IdealGasEos final : public EquationOfState {
 public:
  explicit IdealGasEos(double gamma);
  std::string name() const override { return "ideal_gas"; }
  void evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const override;
  double gamma() const { return gamma_; }

 private:
  double gamma_;
};

/// Materials by name: `"eos": {"type": "ideal_gas", "gamma": 1.4}`. Later packages register more.
class EosRegistry {
 public:
  using Factory = std::function<std::unique_ptr<EquationOfState>(ConfigSection&)>;
  static EosRegistry& instance();
  void add(const std::string& type, Factory factory);
  /// Reads {"type": ..., parameters...} and rejects unknown keys.
  std::unique_ptr<EquationOfState> create(ConfigSection& section) const;

 private:
  EosRegistry();
  std::map<std::string, Factory> factories_;
};

}  // namespace deflect::solver
