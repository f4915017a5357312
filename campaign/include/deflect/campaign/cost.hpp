#pragma once
// The planning table of `deflect campaign new`: how many runs the phases plan and what they cost in
// core-hours and wall time on the launcher's cores, from one run's measured cost (docs/campaign.md,
// "Cost"). `campaign status` prints the measured cost beside it (status.hpp).
#include "deflect/campaign/config.hpp"

namespace deflect::campaign {

struct CostPlan {
  int runs_min = 0, runs_max = 0;   // surrogate scans plan batch.min … batch.max runs; capped by max_runs
  double core_hours_per_run = 0.0;  // [core h]
  int cores_per_run = 1;            // ranks_per_run × threads_per_rank
  int runs_at_a_time = 1;           // launcher cores / cores per run (at least 1)
  [[nodiscard]] double core_hours_min() const { return runs_min * core_hours_per_run; }
  [[nodiscard]] double core_hours_max() const { return runs_max * core_hours_per_run; }
  /// [h] waves of runs_at_a_time runs, each wave one run's wall time (its core-hours over its cores).
  [[nodiscard]] double wall_hours_min() const { return waves(runs_min) * core_hours_per_run / cores_per_run; }
  [[nodiscard]] double wall_hours_max() const { return waves(runs_max) * core_hours_per_run / cores_per_run; }

 private:
  [[nodiscard]] double waves(int runs) const { return static_cast<double>((runs + runs_at_a_time - 1) / runs_at_a_time); }
};

/// The plan for `config` with one run costing core_seconds_per_run [core s].
[[nodiscard]] CostPlan cost_plan(const CampaignConfig& config, double core_seconds_per_run);

}  // namespace deflect::campaign
