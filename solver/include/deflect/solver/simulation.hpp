#pragma once
// The time loop: one visible step function that reads like the algorithm.
#include "deflect/solver/config.hpp"
#include "deflect/solver/domain.hpp"
#include "deflect/solver/eos.hpp"
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/materials/material.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/numerics.hpp"
#include "deflect/solver/particles.hpp"

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::solver {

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
  std::size_t pairs = 0;                  // listed pairs inside the true support (this rank)
  std::size_t owned_neighbour_links = 0;  // sum over owned particles of their neighbour counts
  std::size_t listed_pairs = 0;           // pairs in the skin-enlarged list (this rank)
  std::size_t ghosts = 0;
  int derivative_evaluations = 0;  // per step
  long pair_rebuilds = 0;          // pair list + halo rebuilds since initialise()/resume()
  bool pairs_rebuilt = false;      // whether the last derivative evaluation rebuilt them
  // Individual time steps (numerics.time_bins); without them one sub-step updates every particle.
  long substeps = 0;                // derivative evaluations (sync points) of the last step
  std::size_t particle_updates = 0; // owned particles updated over the last step (this rank)
  long woken = 0;                   // particles whose step the limiter cut short (this rank, since initialise)
  long bins_over_cfl = 0;           // steps clamped to the finest bin above their own limit (this rank)
  std::uint64_t total_particle_updates = 0;  // owned particles updated since initialise()/resume() (this rank)
  long total_substeps = 0;                   // sync points since initialise()/resume()
};

/// Everything besides the particle store that a checkpoint must carry to continue a run.
struct ClockState {
  double time = 0.0;        // [s]
  double dt = 0.0;          // [s] the next step's proposed dt (time bins: the last base step's length)
  double largest_dt = 0.0;  // [s] for the dt-collapse check
  long step = 0;
  double initial_energy = 0.0;  // [J] total energy after initialise(), for the energy-growth check (0: unknown)
};

class Simulation {
 public:
  /// Takes this rank's share of the initial particles (any split; balance() redistributes).
  Simulation(MPI_Comm comm, BoundaryBox box, NumericsConfig numerics, std::vector<Material> materials,
             ParticleStore initial);

  /// Partitions, seeds the Weibull flaws of damaged materials (where weakest_flaw_strain is 0),
  /// evaluates the material state and the first derivatives, and picks the first dt.
  void initialise();
  /// Continues from a checkpoint instead of initialise(): the store must hold every field with
  /// role::restart as written at the end of a step (derivatives included), and `clock` the
  /// matching clock(). Partitions and re-evaluates the derived fields; no derivative evaluation.
  void resume(const ClockState& clock);
  ClockState clock() const { return {time_, dt_, largest_dt_, step_, initial_energy_}; }
  /// One kick–drift–kick step with one derivative evaluation; with time bins, one base step:
  /// every particle advances by it in its own power-of-two sub-steps, and all are synchronized
  /// at its end (docs/solver.md, "Time bins").
  void step();
  /// Makes the next derivative evaluation re-partition and rebuild the pair list and halo, as
  /// the first one after resume() does: called right after a checkpoint is written, it gives
  /// the uninterrupted run the rebuild schedule of a run restarted from that checkpoint.
  void request_pair_rebuild();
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
  const std::vector<Material>& materials() const { return materials_; }
  /// Whether the solid stages run (some material has strength, damage or porosity); otherwise
  /// the step is the pure hydro path.
  bool has_solids() const { return has_solids_; }
  const StepStatistics& statistics() const { return statistics_; }
  ConservedTotals totals() const;  // collective

 private:
  enum class Stage { predicted, committed };
  void step_global();
  // Time bins (time_bins.cpp).
  void step_binned();
  void plan_base_step();
  void reschedule_active(std::int64_t now);
  /// Applies every visited pair's exchange to both members, weighted by the half steps of the
  /// member that integrates the pair (the finer one): the closing half of its ending step, then
  /// the opening half of its next (time_bins.cpp).
  void exchange_pair_impulses();
  void open_first_base_step();
  /// Flags the ghosts whose step ends at this sync point (their owners' StepEndTick came with the
  /// halo); returns the flags of owned particles and ghosts.
  const std::uint8_t* mark_active_ghosts();
  void limit_bins_by_neighbours(std::int64_t now, bool at_base_start);
  double time_at_tick(std::int64_t tick) const;
  double particle_time_step(std::size_t i) const;  // this particle's own stable step [s], before the CFL factor
  void compute_derivatives();
  /// Whether the pair list must be rebuilt now (collective: one reduction, every rank agrees).
  bool pair_rebuild_due() const;
  /// Rebuilds the halo and the pair list out to the skin-enlarged reach, or refreshes the
  /// ghosts of the kept halo.
  void prepare_pairs(bool rebuild);
  void build_pairs();
  void record_pair_counts(const PairCounts& counts);
  unsigned ghost_fields_not_read() const;  // role bits of the ghost fields no sweep of this run reads
  double pair_reach() const { return kernel_.extent() * (1.0 + numerics_.neighbour_skin); }
  void group_by_material();
  void evaluate_eos();
  /// The state update after each stage, in PHYSICS.md's order: distension from the strain
  /// history -> EOS at the matrix density -> damage-modified pressure -> P/alpha -> strength limit.
  /// `committed` (end of step) also accumulates plastic strain and the compaction history.
  void update_material_state(Stage stage);
  void select_active_members();
  void solid_rates();
  /// Kicks the running (half-step) solid state by kick_dt times its rates, then sets the state the
  /// next evaluation sees to running + predict_dt * rate: one pass where the step had two.
  void kick_solid_state(double kick_dt, double predict_dt);
  double stable_time_step() const;  // collective
  void check_state() const;         // collective; throws SimulationError
  void check_energy_growth() const; // collective; throws SimulationError past max_energy_growth

  Domain domain_;
  NumericsConfig numerics_;
  Kernel kernel_;
  std::vector<Material> materials_;
  std::vector<std::vector<std::uint32_t>> material_members_;
  // The store's owned_layout() the groups were formed at (none: not formed). A particle's material
  // never changes, so the groups hold until the owned particles are re-ordered or migrate.
  std::optional<std::uint64_t> groups_layout_;
  bool has_solids_ = false;
  std::vector<double> density_floor_;  // [kg/m^3] per material (0: none)
  void apply_density_floor(std::vector<double>& density) const;
  std::vector<double> matrix_density_;  // scratch of the EOS stage: alpha rho of porous particles
  ParticleStore store_;
  CellPairSearch pair_search_;  // keeps its bins and buffers between rebuilds
  std::vector<std::uint32_t> image_owners_;  // per ghost, the owned particle it is an image of (kept between rebuilds)
  PairList listed_pairs_;  // skin-enlarged, kept between rebuilds; the sweeps skip pairs beyond the support
  SkinReference pair_reference_;     // positions and h the pair list was built from
  bool pair_rebuild_requested_ = true;
  bool rebalance_due_ = false;
  StepStatistics statistics_;
  double time_ = 0.0;
  double dt_ = 0.0;
  double largest_dt_ = 0.0;
  double initial_energy_ = 0.0;  // [J]
  double next_stop_ = 1e300;
  long step_ = 0;
  // Time bins: which owned particles end their sub-step now, per material group too; the base
  // step's start and length on the integer time line. all_active_ holds for the global step.
  std::vector<std::uint8_t> active_;  // owned particles, then ghosts
  std::vector<std::vector<std::uint32_t>> active_members_;
  bool all_active_ = true;
  PairExchange pair_exchange_;  // the last sweep's pair impulses (time bins)
  std::vector<std::vector<std::int32_t>> bin_demand_;  // limit_bins_by_neighbours(): per thread, kept
  bool full_sync_ = true;
  double base_time_ = 0.0;
  double base_dt_ = 0.0;
  std::int64_t sync_tick_ = 0;  // the sync point being evaluated
};

}  // namespace deflect::solver
