#pragma once
// Impact diagnostics for the time history and result.json, reduced over the ranks of a
// communicator. The only file of solver/impact that calls MPI.
#include "deflect/solver/impact/bookkeeping.hpp"
#include "deflect/solver/impact/crater.hpp"
#include "deflect/solver/impact/setup.hpp"
#include "deflect/solver/output.hpp"

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <vector>

namespace deflect::solver::impact {

struct ImpactSample {
  MomentumBudget budget;           // reduced over all ranks
  double delta_v_m_s = 0;          // along o
  double beta = 0;                 // Rivkin et al. (2021); NaN when undefined
  double damaged_mass_fraction = 0;  // damaged target mass / target mass
};

class ImpactDiagnostics {
 public:
  ImpactDiagnostics(ImpactSetup setup, MPI_Comm comm);

  /// Records the t = 0 state: the initial asteroid mass, the initial density per particle
  /// material (for the crater threshold) and the height map of the original surface. Collective.
  void initialise(const ParticleStore& initial);

  /// The history quantities. Collective.
  ImpactSample sample(const ParticleStore& store) const;

  /// Columns of history_row, in order (the run loop adds time, step and dt around them).
  static std::vector<output::HistoryWriter::Column> history_columns();
  std::vector<double> history_row(const ImpactSample& sample) const;

  /// 1 for each owned particle that counts as ejecta now, else 0 (the rule of bookkeeping.hpp).
  std::vector<std::int64_t> ejecta_flags(const ParticleStore& store) const;

  /// The crater now (needs initialise()). Collective.
  CraterFit crater(const ParticleStore& store) const;

  /// result.json metrics: delta_v_m_s, beta, asteroid_mass_kg, initial_asteroid_mass_kg,
  /// ejecta_mass_kg, damaged_mass_fraction, crater_width_x_m, crater_width_y_m, crater_depth_m,
  /// crater_diameter_m, simulated_time_s (null where not computable). Collective.
  nlohmann::json final_metrics(const ParticleStore& store, double time_s) const;

  const ImpactSetup& setup() const { return setup_; }
  const CraterFrame& crater_frame() const { return frame_; }
  double initial_asteroid_mass_kg() const { return initial_target_mass_; }

 private:
  HeightMap height_map(const ParticleStore& store) const;  // collective

  ImpactSetup setup_;
  MPI_Comm comm_;
  EjectaClassifier ejecta_;
  CraterFrame frame_;
  double fit_radius_ = 0, cell_ = 0, depth_threshold_ = 0;
  double initial_target_density_ = 0;  // [kg/m^3] mass-weighted mean over the target at t = 0
  double initial_target_mass_ = 0;
  HeightMap initial_map_;
  bool initialised_ = false;
};

}  // namespace deflect::solver::impact
