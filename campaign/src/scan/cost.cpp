// cost_plan: runs × core-hours per run, and the wall time that takes on the launcher's cores.
#include "deflect/campaign/cost.hpp"

#include <algorithm>

namespace deflect::campaign {

CostPlan cost_plan(const CampaignConfig& config, double core_seconds_per_run) {
  CostPlan plan;
  // As campaign new books each phase's budget: the random first scan, then surrogate scans of
  // clamp(candidates found, batch.min, batch.max) runs.
  for (const auto& phase : config.phases) {
    const int surrogate_scans = phase.scans - (phase.first_scan_runs > 0 ? 1 : 0);
    plan.runs_min += phase.first_scan_runs + surrogate_scans * phase.batch_min;
    plan.runs_max += phase.first_scan_runs + surrogate_scans * phase.batch_max;
  }
  if (config.max_runs > 0) {
    plan.runs_min = std::min(plan.runs_min, config.max_runs);
    plan.runs_max = std::min(plan.runs_max, config.max_runs);
  }
  plan.core_hours_per_run = core_seconds_per_run / 3600.0;
  plan.cores_per_run = std::max(1, config.launcher.ranks_per_run) * std::max(1, config.launcher.threads_per_rank);
  plan.runs_at_a_time = std::max(1, config.launcher.cores / plan.cores_per_run);
  return plan;
}

}  // namespace deflect::campaign
