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

/// P(rho, u) with its partial derivatives, before any sound-speed floor. The adiabatic sound speed
/// follows as c^2 = dP/drho|_u + (P / rho^2) dP/du|_rho.
struct ThermoPoint {
  double pressure = 0.0;  // [Pa]
  double dP_drho = 0.0;   // [Pa m^3/kg] at constant specific energy
  double dP_du = 0.0;     // [Pa kg/J] = [kg/m^3] at constant density
  double density = 0.0;   // [kg/m^3] the state it was evaluated at
  double sound_speed_squared() const { return dP_drho + pressure / (density * density) * dP_du; }  // [m^2/s^2]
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

  /// P and its partial derivatives at one state, without the sound-speed floor (the EOS contract
  /// tests compare it with finite differences). Default: central differences of evaluate_one.
  virtual ThermoPoint thermo(double density, double specific_energy) const;
  /// Adiabatic bulk modulus K_s = rho c^2 [Pa] with the c that evaluate() returns (floor included).
  virtual double bulk_modulus(double density, double specific_energy) const;
  /// Sound speed of the unshocked reference state [m/s] (c_s0 of the porosity model; the solid's
  /// K + 4G/3 wave speed starts from it). Default: evaluate_one at (reference_density(), 0).
  virtual double reference_sound_speed() const;
  /// Grueneisen parameter Gamma = (1/rho) dP/du|_rho [1] (the porosity model's thermal correction).
  virtual double gruneisen(double density, double specific_energy) const;
};

/// P = (gamma - 1) rho u, c = sqrt(gamma P / rho).
class IdealGasEos final : public EquationOfState {
 public:
  explicit IdealGasEos(double gamma);
  std::string name() const override { return "ideal_gas"; }
  void evaluate(EosInput in, EosOutput out, std::span<const std::uint32_t> indices) const override;
  ThermoPoint thermo(double density, double specific_energy) const override;
  double gamma() const { return gamma_; }

 private:
  double gamma_;
};

/// Materials by name: `"eos": {"type": "ideal_gas", "gamma": 1.4}`, `{"type": "tillotson",
/// "material": "sio2", "A_Pa": ...}` (materials/tillotson.hpp), `{"type": "mie_gruneisen",
/// "material": "aluminium_6061"}` (materials/mie_gruneisen.hpp). docs/materials.md lists the keys.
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
