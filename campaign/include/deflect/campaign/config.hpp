#pragma once
// The campaign config: a "campaign" section inside a run spec. The rest of the file is the run
// template; each run's run.json is the template with the run's parameters written at the
// pointers of the bindings (docs/campaign.md lists every key with its unit and range).
#include "deflect/campaign/launcher.hpp"
#include "deflect/sampling/parameter_space.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace deflect::campaign {

/// Writes one search axis into the run spec: value (after transform) at a JSON pointer.
struct Binding {
  std::string axis;
  std::string pointer;   // e.g. "/target/material/damage/P_min_Pa"
  bool negate = false;   // "transform": "negate" (axes hold positive magnitudes of negative limits)
};

struct PhaseConfig {
  std::string name;
  sampling::ParameterSpace space;  // axes in the campaign's axis order
  nlohmann::json space_json;       // as sampling::space_to_json writes it (stored in the DB)
  int scans = 1;                   // scans of the phase, the random first scan included
  int first_scan_runs = 0;         // > 0: the phase opens with a random design of this many runs
  std::string first_scan_design = "random";  // "random" | "latin_hypercube"
  int batch_min = 3;               // runs per surrogate scan: clamp(candidates found, min, max)
  int batch_max = 16;
  int candidates = 10'000;         // candidates the surrogate must predict inside the window
  int max_candidate_draws = 1'000'000;
  // "spread": best-candidate picks among the candidates (the search); "edges": per axis the
  // candidates with the smallest and the largest value (2 × axes runs, fewer where they coincide),
  // so the range a campaign reports is one its runs tested (docs/campaign.md "Confirming the edges").
  // "edge_steps": per axis side, a probe along the axis from the outermost success (the other
  // coordinates kept): a step of edge_step outward (doubled after each success on the line), then
  // the midpoint toward the nearest miss on that line, until the bracket is narrower than
  // edge_tolerance (docs/campaign.md "Edge brackets").
  std::string picks = "spread";
  double edge_step = 0.05;       // [unit cube] first outward step from the outermost success
  double edge_tolerance = 0.01;  // [unit cube] a bracket this narrow is not probed further
  nlohmann::json source = nlohmann::json::object();  // the phase's config section as written
};

struct SurrogateConfig {
  std::string model = "tree";      // "tree" (the paper's CART) | "forest"
  int max_depth = 34;              // the paper's tree depth
  int min_samples_leaf = 1;
  int trees = 100;                 // forest only
  double spread_multiplier = 0.0;  // forest only: keep points whose window lies within k·spread
};

/// When a running run is stopped because its extrapolated ΔV∞ clearly misses the target window.
struct EarlyStopConfig {
  bool enabled = true;
  double margin_sigma = 3.0;            // [1] the interval ΔV∞ ± margin·σ must lie outside the window
  double min_simulated_time_s = 0.0;    // [s] no verdict before this simulated time
  int check_every_rows = 4;             // [1] the rule is evaluated on history prefixes of k·this rows
  int min_rows = 8;                     // [1] no verdict on fewer history rows
  // Calibrated verdicts (docs/campaign.md "Early stop"): ΔV∞ is forecast from the prefix's shape by
  // a regression on the campaign's own finished runs at the same prefix length, with the spread of
  // its leave-one-out errors as the interval.
  bool calibrated = true;
  int calibration_min_runs = 8;         // [1] finished runs a prefix length needs before it is trusted
  double calibration_widening = 0.5;    // [1] the error band is widened by this × its width on each side
  bool learn_within_scan = true;        // also learn from the own scan's runs planned earlier (see plan.hpp)
  // With calibration on, whether a prefix no forecast may judge yet (too few finished runs, or a
  // shape outside theirs) is judged by the prefix fit's ±margin·σ. Off by default: a run stopped so
  // is a run that teaches nothing, and the first scan needs its teachers.
  bool sigma_fallback = false;
};

struct CampaignConfig {
  std::string file;                 // where the config was read from (errors name it)
  std::string base_dir;             // its folder (relative paths of the template resolve here)
  std::string name;                 // default: the file name without extension
  std::uint64_t seed = 0;
  double target_delta_v_m_s = 0.0;  // [m/s] ΔV·ô the campaign inverts
  double tolerance_m_s = 0.0;       // [m/s] half width of the target window, > 0
  std::vector<Binding> bindings;
  std::vector<std::string> axis_names;  // the campaign's axis order (phase 1's)
  std::vector<PhaseConfig> phases;
  SurrogateConfig surrogate;
  EarlyStopConfig early_stop;
  int max_attempts = 3;             // submissions of one run before it stays failed
  int max_runs = 0;                 // campaign budget (0: none besides the phases' scans)
  double poll_interval_s = 1.0;     // [s] wall-clock between monitor passes (a local job's exit wakes it early)
  bool overlap_scans = true;        // plan a surrogate scan while the previous one runs (docs/campaign.md "Planning")
  std::string runs_dir;             // run folders; relative to the DB's folder; default "<db stem>-runs"
  std::string t_end_pointer = "/controls/t_end_s";  // where the template holds the simulated end time
  std::string snapshots;            // "none" | "final" | "every N" (history samples); empty: the template's
  LauncherConfig launcher;
  nlohmann::json run_template;      // the document without "campaign" (relative paths made absolute)

  [[nodiscard]] double window_low() const { return target_delta_v_m_s - tolerance_m_s; }
  [[nodiscard]] double window_high() const { return target_delta_v_m_s + tolerance_m_s; }
  [[nodiscard]] bool in_window(double delta_v_m_s) const {
    return delta_v_m_s >= window_low() && delta_v_m_s <= window_high();
  }
};

/// Reads and checks the "campaign" section of a parsed document (`file` names it in errors). Every
/// error is a solver::ConfigError naming the file, the JSON pointer and what is allowed.
[[nodiscard]] CampaignConfig campaign_config_from_json(const nlohmann::json& document, const std::string& file);
/// The same from a file.
[[nodiscard]] CampaignConfig load_campaign_config(const std::string& path);

/// The run spec of one run: the template with every bound axis written at its pointer.
/// `parameters` are in the campaign's axis order.
[[nodiscard]] nlohmann::json make_run_spec(const CampaignConfig& config, const std::vector<double>& parameters);

/// Runs the solver's own spec reader (solver::check_run_spec_without_setup) on the run template with
/// each axis of each phase at its min and at its max (the other axes at a point the phase's constraints
/// allow; an end no point reaches is skipped), so that an
/// axis range the solver refuses, or a binding to a key it does not read, fails `campaign new` instead
/// of every run. Only for templates `deflect solve` runs: those with a "problem" section, or whose
/// launcher runs deflect itself (local or slurm without a "command"). Throws solver::ConfigError naming
/// the config, the axis end and the solver's own message.
void check_template_at_axis_ends(const CampaignConfig& config);

}  // namespace deflect::campaign
