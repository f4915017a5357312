#pragma once
// Planning one scan: a pure function of the config, the scan's position and the runs known so far.
// The scan's random numbers come from sampling::scan_seed(campaign seed, scan index) alone, so a
// campaign that is interrupted and resumed plans exactly what an uninterrupted one would.
#include "deflect/campaign/config.hpp"
#include "deflect/db/records.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace deflect::campaign {

/// A run already planned, in the campaign's axis order, with what it taught (if it has ended).
struct KnownRun {
  std::vector<double> parameters;         // physical values, campaign axis order
  std::optional<double> delta_v_inf_m_s;  // the value the surrogate learns; empty: not ended or failed
  bool learned = false;                   // its outcome is part of this plan's input (ended, in the learned set)
  bool success = false;                   // the one success rule (outcome.hpp), for a learned run
};

/// Where a scan sits in the campaign.
struct ScanPosition {
  int phase = 0;           // index into CampaignConfig::phases
  int scan_in_phase = 0;   // 0-based
  int scan_index = 0;      // 0-based, campaign-wide (seeds the RNG)
};

struct ScanPlan {
  ScanPosition position;
  std::uint64_t seed = 0;
  std::string kind;                            // "random" | "latin_hypercube" | "surrogate" | "edges" | "edge_steps"
  std::vector<std::vector<double>> points;     // physical values, campaign axis order
  nlohmann::json summary = nlohmann::json();   // the surrogate and the selection (null for a design)
  std::int64_t candidate_count = 0;            // candidates the surrogate predicted inside the window
};

/// The scans the phases ask for, in order; the campaign runs them one after the other.
[[nodiscard]] std::vector<ScanPosition> scan_sequence(const CampaignConfig& config);

/// Plans one scan. The first scan of a phase with first_scan_runs > 0 is a design (random or Latin
/// hypercube) of that many runs; any other scan fits the surrogate on the ended runs (inputs in
/// the phase's unit cube), keeps candidates predicted inside the target window and picks
/// clamp(found, batch.min, batch.max) of them by best-candidate against every run planned so far.
/// When the surrogate finds fewer than batch.min, the rest are explored by best-candidate from
/// uniform draws; with fewer than two ended runs to learn from the scan is a random design of
/// batch.max. At most max_new_runs points are returned (the campaign budget; < 0: no limit).
[[nodiscard]] ScanPlan plan_scan(const CampaignConfig& config, const ScanPosition& position,
                                 const std::vector<KnownRun>& known, int max_new_runs = -1);

/// One side of one axis of the level set as the runs have tested it (docs/campaign.md "Edge
/// brackets"): the outermost successful run along that axis, and on the line through it along
/// the axis (every other coordinate equal) the nearest run beyond it, which cannot be a success.
struct EdgeBracket {
  std::size_t axis = 0;
  int direction = -1;                     // -1: the smallest value ("min"), +1: the largest ("max")
  std::optional<std::size_t> outermost;   // index into the known runs; empty: no success yet
  double from_unit = 0.0;                 // [unit] its value on the axis
  std::optional<std::size_t> beyond;      // the nearest run beyond it on its line
  std::optional<double> beyond_unit;      // [unit] that run's value on the axis
  bool pending = false;                   // a run on the line beyond has not been learned yet
  int successes_behind = 0;               // successes on the line on the inner side (earlier steps)
  /// [unit] how far the edge may still lie beyond the outermost success: to the nearest run
  /// beyond it, else to the search bound.
  [[nodiscard]] double width_unit() const {
    return beyond_unit ? std::abs(*beyond_unit - from_unit) : (direction < 0 ? from_unit : 1.0 - from_unit);
  }
};
/// Both sides of every axis, in axis order (min, max).
[[nodiscard]] std::vector<EdgeBracket> edge_brackets(const sampling::ParameterSpace& space, const std::vector<KnownRun>& known);

/// How many runs go at once: launcher cores / (ranks × threads per run), at least 1.
[[nodiscard]] int concurrent_runs_of(const CampaignConfig& config);
/// How many runs of the previous scan a scan does not wait for (docs/campaign.md "Planning"):
/// concurrent_runs_of with overlap_scans, else 0.
[[nodiscard]] int overlap_runs_of(const CampaignConfig& config);

/// Ids of the search runs that the search scan numbered `scan_order` (0-based among the search
/// scans, in order) learns from: every run of the earlier scans but the previous scan's last
/// `overlap_runs` runs by id (submission order). Re-runs are never learned from. The early-stop
/// calibration of that scan's runs uses the same set.
[[nodiscard]] std::set<std::int64_t> runs_learned_by(std::size_t scan_order, const std::vector<db::ScanRecord>& search_scans,
                                                     const std::vector<db::RunRecord>& runs, int overlap_runs);

/// Ids of the runs whose finished histories calibrate the early stop of `run` (docs/campaign.md
/// "Early stop"): those its scan learned from (runs_learned_by) and, with `within_scan_lag` > 0,
/// the runs of its own scan planned at least `within_scan_lag` places before it (by id). The set is
/// fixed by the plan, not by what has finished, so its verdicts replay; a run whose set has not
/// settled yet waits for its verdict. Empty for re-runs.
[[nodiscard]] std::set<std::int64_t> runs_calibrating(const db::RunRecord& run, const std::vector<db::ScanRecord>& search_scans,
                                                      const std::vector<db::RunRecord>& runs, int overlap_runs,
                                                      int within_scan_lag);

}  // namespace deflect::campaign
