#pragma once
// The time loop: one visible step function that reads like the algorithm.
#include "deflect/solver/config.hpp"
#include "deflect/solver/domain.hpp"
#include "deflect/solver/eos.hpp"
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/particles.hpp"

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::solver {

enum class DensityMode { continuity, summation };

struct NumericsConfig {
  KernelType kernel = KernelType::cubic_spline;
  double nodes_per_h = 1.2;          // h = nodes_per_h * (m/rho)^(1/3); cubic: ~57 neighbours
  DensityMode density = DensityMode::continuity;
  double cfl = 0.25;                 // Courant factor
  double max_dt_growth = 2.0;        // per step
  double max_h_ratio = 1.25;         // per step
  double h_min = 0.0;                // [m]
  double h_max = 1e300;              // [m]
  double dt_collapse_ratio = 1e-9;   // dt below this fraction of the largest dt so far is a failure
  int rebalance_interval = 20;       // steps between re-partitions
  ViscosityParameters viscosity;
};

/// Reads {"kernel", "nodes_per_h", "density", "cfl", "viscosity": {"linear","quadratic"}, ...}.
NumericsConfig numerics_from_json(ConfigSection section);
nlohmann::json to_json(const NumericsConfig& numerics);

struct Material {
  std::string name;
  std::unique_ptr<EquationOfState> eos;
};

/// Stops a run that produced a non-finite value or a collapsing time step.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ConservedTotals {
  double mass = 0;             // [kg]
  Vec3 momentum = Vec3::Zero();  // [kg m/s]
  double kinetic_energy = 0;   // [J]
  double internal_energy = 0;  // [J]
  double total_energy() const { return kinetic_energy + internal_energy; }
};

struct StepStatistics {
  std::size_t pairs = 0;
  std::size_t owned_neighbour_links = 0;  // sum over owned particles of their neighbour counts
  std::size_t ghosts = 0;
  int derivative_evaluations = 0;  // per step
};

/// Everything besides the particle store that a checkpoint must carry to continue a run.
struct ClockState {
  double time = 0.0;        // [s]
  double dt = 0.0;          // [s] the next step's proposed dt
  double largest_dt = 0.0;  // [s] for the dt-collapse check
  long step = 0;
};

class Simulation {
 public:
  /// Takes this rank's share of the initial particles (any split; balance() redistributes).
  Simulation(MPI_Comm comm, BoundaryBox box, NumericsConfig numerics, std::vector<Material> materials,
             ParticleStore initial);

  /// Partitions, evaluates the EOS and the first derivatives, and picks the first dt.
  void initialise();
  /// Continues from a checkpoint instead of initialise(): the store must hold every field with
  /// role::restart as written at the end of a step (derivatives included), and `clock` the
  /// matching clock(). Partitions and re-evaluates the derived fields; no derivative evaluation.
  void resume(const ClockState& clock);
  ClockState clock() const { return {time_, dt_, largest_dt_, step_}; }
  /// One kick–drift–kick step with one derivative evaluation.
  void step();
  /// Steps until `t_end`, landing on it exactly; calls `observer` after every step.
  void advance_to(double t_end, const std::function<void(const Simulation&)>& observer = {});

  double time() const { return time_; }
  double dt() const { return dt_; }
  long step_count() const { return step_; }
  const ParticleStore& particles() const { return store_; }
  ParticleStore& particles() { return store_; }
  const Domain& domain() const { return domain_; }
  const Kernel& kernel() const { return kernel_; }
  const NumericsConfig& numerics() const { return numerics_; }
  const StepStatistics& statistics() const { return statistics_; }
  ConservedTotals totals() const;  // collective

 private:
  void compute_derivatives();
  void evaluate_eos();
  double stable_time_step() const;  // collective
  void check_state() const;         // collective; throws SimulationError

  Domain domain_;
  NumericsConfig numerics_;
  Kernel kernel_;
  std::vector<Material> materials_;
  std::vector<std::vector<std::uint32_t>> material_members_;
  ParticleStore store_;
  PairList pairs_;
  StepStatistics statistics_;
  double time_ = 0.0;
  double dt_ = 0.0;
  double largest_dt_ = 0.0;
  double next_stop_ = 1e300;
  long step_ = 0;
};

}  // namespace deflect::solver
