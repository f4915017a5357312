// Early stop replayed on a campaign whose runs all went to t_end (early_stop.enabled false, e.g. a
// demo or recovery campaign made so): for every search run, the verdict the campaign would have
// given (the same function, the same calibration set: the runs its scan learned from), against
// what the run really did. Prints, for the calibrated rule and the prefix-sigma rule alone:
// the share of the simulated time of missing runs that a stop would have saved, and the runs a stop
// would have misjudged (successes and undecided runs stopped). Reading a run to its end is what
// makes the misclassification count exact.
//
//   build/bench/bench_early_stop DB.sqlite [DB2.sqlite ...]   (BENCH_WIDENINGS=1: also widenings 0, 0.25, 1,
//                                                             and learning from earlier scans only;
//                                                             BENCH_VERBOSE=1: the last scan's models;
//                                                             BENCH_RESOLVED=1: also the stricter success rule;
//                                                             BENCH_MIN_ROWS, BENCH_MIN_RUNS, BENCH_WIDENING:
//                                                             replay another rule than the stored config's)
#include "deflect/campaign/config.hpp"
#include "deflect/campaign/monitor.hpp"
#include "deflect/campaign/outcome.hpp"
#include "deflect/campaign/plan.hpp"
#include "deflect/db/store.hpp"

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <string>

using namespace deflect;

namespace {

struct Tally {
  double miss_time_s = 0.0, saved_on_misses_s = 0.0, saved_elsewhere_s = 0.0;
  int misses = 0, misses_stopped = 0, successes = 0, successes_stopped = 0, undecided = 0, undecided_stopped = 0;
  void add(const Tally& o) {
    miss_time_s += o.miss_time_s, saved_on_misses_s += o.saved_on_misses_s, saved_elsewhere_s += o.saved_elsewhere_s;
    misses += o.misses, misses_stopped += o.misses_stopped, successes += o.successes;
    successes_stopped += o.successes_stopped, undecided += o.undecided, undecided_stopped += o.undecided_stopped;
  }
  void print(const std::string& label) const {
    std::printf("  %-34s saved %5.1f%% of the misses' simulated time (%d of %d misses stopped); "
                "successes stopped %d of %d; undecided stopped %d of %d\n",
                label.c_str(), miss_time_s > 0 ? 100.0 * saved_on_misses_s / miss_time_s : 0.0, misses_stopped, misses,
                successes_stopped, successes, undecided_stopped, undecided);
  }
};

// resolved_only: the stricter success rule that BENCH_RESOLVED replays (docs/campaign.md "Early
// stop"): a run in the window whose ΔV∞ standard error exceeds the tolerance is undecided, not a
// success, and only runs whose ΔV∞ is known to within the tolerance teach the forecast.
Tally replay(const db::Store& store, const db::CampaignRecord& record, campaign::CampaignConfig config,
             bool resolved_only = false) {
  config.early_stop.enabled = true;
  const double t_end = config.run_template.at(nlohmann::json::json_pointer(config.t_end_pointer)).get<double>();
  auto scans = store.scans(record.id);
  std::erase_if(scans, [](const db::ScanRecord& s) { return s.kind == "rerun"; });
  const auto runs = store.runs(record.id);
  std::map<std::int64_t, campaign::RunJudgement> judged;
  std::map<std::int64_t, std::optional<campaign::CalibrationRun>> lessons;
  for (const auto& run : runs) {
    judged[run.id] = campaign::judge_run(record, run, store.metrics(run.id), store.fit(run.id, "delta_v"), store.fit(run.id, "beta"));
    auto& j = judged[run.id];
    const bool resolved = j.delta_v.stderr_of && record.target_tolerance_m_s && *j.delta_v.stderr_of <= *record.target_tolerance_m_s;
    if (resolved_only && j.verdict == campaign::Verdict::success && !resolved) j.verdict = campaign::Verdict::undecided;
    const bool teaches = j.delta_v.basis == campaign::DeltaVBasis::extrapolated && (!resolved_only || resolved);
    if (run.state == db::RunState::finished)
      lessons[run.id] = campaign::calibration_run(campaign::history_from_samples(store.history(run.id)),
                                                  teaches ? j.delta_v.value : std::nullopt, config.early_stop);
  }
  const int lag = config.early_stop.learn_within_scan ? campaign::concurrent_runs_of(config) : 0;
  Tally tally;
  // A run the replayed rule stops does not teach the runs after it, as in a live campaign (its
  // history ends at the stop). Its neighbours' parameters stay the replayed campaign's own.
  std::set<std::int64_t> stopped;
  for (std::size_t order = 0; order < scans.size(); ++order) {
    for (const auto& run : runs) {
      if (run.scan_id != scans[order].id || run.rerun_of || run.state != db::RunState::finished) continue;
      // the same set the campaign's monitor uses for this run (none for the sigma rule alone)
      std::vector<campaign::CalibrationRun> set;
      if (config.early_stop.calibrated)
        for (const auto id : campaign::runs_calibrating(run, scans, runs, campaign::overlap_runs_of(config), lag))
          if (lessons.count(id) && lessons.at(id) && !stopped.count(id)) set.push_back(*lessons.at(id));
      const auto calibration = campaign::calibrate_prefixes(set, config.early_stop);
      if (std::getenv("BENCH_VERBOSE") && config.early_stop.calibrated && order + 1 == scans.size()) {
        std::printf("  run %lld: %d finished runs teach it; rows [residual low, high] runs:", static_cast<long long>(run.id),
                    calibration.runs);
        for (const auto& [rows, m] : calibration.by_rows) std::printf(" %zu [%.3f, %.3f] %d;", rows, m.residual_low, m.residual_high, m.runs);
        std::printf("\n");
      }
      const auto& j = judged.at(run.id);
      const auto verdict = campaign::early_stop_verdict(campaign::history_from_samples(store.history(run.id)), config,
                                                        config.early_stop.calibrated ? &calibration : nullptr);
      const double saved = verdict ? t_end - verdict->decision_time_s : 0.0;
      if (verdict) stopped.insert(run.id);
      switch (j.verdict) {
        case campaign::Verdict::miss:
          ++tally.misses;
          tally.miss_time_s += t_end;
          tally.misses_stopped += verdict ? 1 : 0;
          tally.saved_on_misses_s += saved;
          break;
        case campaign::Verdict::success:
          if (verdict)  // the misjudgements are what a reader of the figures needs to see
            std::printf("  success stopped: run %lld (scan %zu), %d finished runs teaching, at t = %g s: [%g, %g] m/s%s; "
                        "its dV_inf %g m/s\n",
                        static_cast<long long>(run.id), order + 1, calibration.runs, verdict->decision_time_s, verdict->forecast_low_m_s,
                        verdict->forecast_high_m_s, verdict->calibrated ? " (calibrated)" : " (sigma)", j.delta_v.value.value_or(0.0));
          ++tally.successes;
          tally.successes_stopped += verdict ? 1 : 0;
          tally.saved_elsewhere_s += saved;
          break;
        default:
          ++tally.undecided;
          tally.undecided_stopped += verdict ? 1 : 0;
          tally.saved_elsewhere_s += saved;
          break;
      }
    }
  }
  return tally;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: bench_early_stop DB.sqlite [DB2.sqlite ...] (campaigns run with early_stop.enabled false)\n";
    return 2;
  }
  Tally calibrated_total, sigma_total, resolved_total;
  const bool with_resolved = std::getenv("BENCH_RESOLVED") != nullptr;
  for (int a = 1; a < argc; ++a) {
    const auto store = db::Store::open(argv[a], {.read_only = true});
    const auto record = store.only_campaign();
    auto config = campaign::campaign_config_from_json(record.config, record.config_path);
    if (const char* rows = std::getenv("BENCH_MIN_ROWS")) config.early_stop.min_rows = std::atoi(rows);  // replay another rule
    if (const char* n = std::getenv("BENCH_MIN_RUNS")) config.early_stop.calibration_min_runs = std::atoi(n);
    if (const char* w = std::getenv("BENCH_WIDENING")) config.early_stop.calibration_widening = std::atof(w);
    if (const char* f = std::getenv("BENCH_SIGMA_FALLBACK")) config.early_stop.sigma_fallback = std::atoi(f) != 0;
    std::printf("%s (campaign %s): early_stop min_rows %d, check_every_rows %d, margin_sigma %g, "
                "min_simulated_time_s %g, calibration_min_runs %d, widening %g\n",
                argv[a], record.name.c_str(), config.early_stop.min_rows, config.early_stop.check_every_rows,
                config.early_stop.margin_sigma, config.early_stop.min_simulated_time_s, config.early_stop.calibration_min_runs,
                config.early_stop.calibration_widening);
    config.early_stop.calibrated = true;
    const auto calibrated = replay(store, record, config);
    calibrated.print("calibrated (config's widening):");
    calibrated_total.add(calibrated);
    if (std::getenv("BENCH_WIDENINGS")) {
      for (const double widening : {0.0, 0.25, 1.0}) {
        auto variant = config;
        variant.early_stop.calibration_widening = widening;
        char label[64];
        std::snprintf(label, sizeof label, "  calibrated, widening %.2f:", widening);
        replay(store, record, variant).print(label);
      }
      auto earlier_scans_only = config;
      earlier_scans_only.early_stop.learn_within_scan = false;
      replay(store, record, earlier_scans_only).print("  calibrated, earlier scans only:");
    }
    if (with_resolved) {
      const auto resolved = replay(store, record, config, true);
      resolved.print("resolved successes only:");
      resolved_total.add(resolved);
    }
    config.early_stop.calibrated = false;
    const auto sigma = replay(store, record, config);
    sigma.print("prefix sigma only (before):");
    sigma_total.add(sigma);
  }
  if (argc > 2) {
    std::printf("all %d campaigns:\n", argc - 1);
    calibrated_total.print("calibrated:");
    sigma_total.print("prefix sigma only (before):");
    if (with_resolved) resolved_total.print("resolved successes only:");
  }
  return 0;
}
