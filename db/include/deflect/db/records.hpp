#pragma once
// The typed rows of a deflect campaign database (docs/db.md). Every quantity is SI; the unit is in
// the member name. Optional members are NULL in SQL when empty: a metric that could not be
// computed is absent, never a sentinel number.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace deflect::db {

/// The life of one run (ARCHITECTURE §4):
///   planned → submitted → running → finished | stopped_early | failed
/// A lost or failed run may be submitted again (attempt + 1); finished and stopped_early are final
/// and their rows are immutable.
enum class RunState { planned, submitted, running, finished, stopped_early, failed };

[[nodiscard]] const char* to_string(RunState state);
/// Throws DbError for a name that is not a state.
[[nodiscard]] RunState run_state_from_string(std::string_view name);
/// finished and stopped_early: nothing may change the run any more.
[[nodiscard]] bool is_final(RunState state);
/// The transitions Store accepts (docs/db.md, "the contract").
[[nodiscard]] bool is_allowed_transition(RunState from, RunState to);

/// Parameter values keyed by axis name (the campaign's axis_names), in the axis units.
using Parameters = std::map<std::string, double>;

struct CampaignRecord {
  std::int64_t id = 0;  ///< assigned by Store::create_campaign
  std::string name;     ///< unique within a database
  nlohmann::json config = nlohmann::json::object();  ///< the complete validated campaign config
  std::string config_path;  ///< where it was read from (informative only)
  std::uint64_t seed = 0;   ///< the campaign seed; scan RNGs derive from (seed, scan index)
  /// One REAL column per axis in the runs table, in this order. Names must be SQL identifiers
  /// ([A-Za-z_][A-Za-z0-9_]*) and must not collide with a fixed column of runs.
  std::vector<std::string> axis_names;
  /// The observable the campaign inverts: a run succeeds when its ΔV∞ lies within
  /// target ± tolerance. Empty when the campaign has no target (then nothing "succeeds").
  std::optional<double> target_delta_v_m_s;
  std::optional<double> target_tolerance_m_s;
  double created_at_unix_s = 0.0;  ///< set by Store when 0
};

struct PhaseRecord {
  std::int64_t id = 0;
  std::int64_t campaign_id = 0;
  int index = 0;            ///< 0-based order of the phase within the campaign
  std::string name;
  int planned_runs = 0;     ///< run budget of the phase (0: none)
  int planned_scans = 0;    ///< scan budget of the phase (0: none)
  nlohmann::json config = nlohmann::json::object();  ///< the phase's own config section
  /// Set for a re-run phase (schema 3): the overrides of the run template its runs use, as
  /// [{"pointer": "/target/material/eos", "value": {...}}, ...], applied in order. Empty for the
  /// search phases of the config.
  std::optional<nlohmann::json> rerun_overrides;
  [[nodiscard]] bool is_rerun() const { return rerun_overrides.has_value(); }
};

struct ScanRecord {
  std::int64_t id = 0;
  std::int64_t campaign_id = 0;
  std::int64_t phase_id = 0;
  int index = 0;                 ///< 0-based, campaign-wide; unique per campaign
  std::uint64_t seed = 0;        ///< the scan's RNG seed (derived from campaign seed and index)
  std::string kind;              ///< "random", "latin_hypercube", "surrogate", ...
  nlohmann::json surrogate;      ///< summary of the surrogate that planned the scan (null for random)
  std::int64_t candidate_count = 0;  ///< candidates drawn (0 for random designs)
  double created_at_unix_s = 0.0;
};

/// Where and how the launcher runs an attempt; recorded on submission, refined when running.
struct JobInfo {
  std::string launcher;       ///< "in_process", "local", "mpirun", "slurm"
  std::string job_id;         ///< Slurm job id, or empty
  std::string host;           ///< host the process runs on
  std::int64_t pid = 0;       ///< 0 when unknown
  std::string process_start;  ///< process start time as the launcher reads it (pid reuse check)
};

struct RunRecord {
  std::int64_t id = 0;
  std::int64_t campaign_id = 0;
  std::int64_t scan_id = 0;
  Parameters parameters;        ///< exactly the campaign's axis_names
  RunState state = RunState::planned;
  int attempt = 0;              ///< number of submissions so far (0 while planned)
  JobInfo job;
  std::string run_dir;          ///< the run folder of the run contract
  std::optional<double> planned_at_unix_s;
  std::optional<double> submitted_at_unix_s;
  std::optional<double> started_at_unix_s;
  std::optional<double> ended_at_unix_s;
  std::optional<double> wall_time_s;  ///< solver wall time from result.json
  std::string reason;           ///< why it failed or was stopped (empty otherwise)
  /// A re-run (schema 3): the id of the search run it repeats with its phase's overrides. Its
  /// parameters are the original's. Empty for the runs the search planned.
  std::optional<std::int64_t> rerun_of;
};

/// One history sample (the history columns of the run contract).
struct HistorySample {
  double time_s = 0.0;
  double delta_v_m_s = 0.0;
  double beta = 0.0;
  double asteroid_mass_kg = 0.0;
  double ejecta_mass_kg = 0.0;
  double damaged_mass_fraction = 0.0;
  double total_energy_J = 0.0;
  std::int64_t step = 0;
  double dt_s = 0.0;
};

/// One extrapolation of a history (deflect::extrapolate::fit_history), per run and quantity.
struct FitRecord {
  std::int64_t run_id = 0;
  std::string quantity;                   ///< "delta_v" or "beta"
  std::string model;                      ///< "exponential", "exponential_gaussian", or "none"
  std::vector<double> coefficients;       ///< C1..C3 or C1..C6, natural units
  std::vector<std::vector<double>> covariance;  ///< rows of the coefficient covariance (may hold inf)
  std::optional<double> asymptote;        ///< y(∞) = C1 (m/s for delta_v, 1 for beta)
  std::optional<double> asymptote_stderr;
  bool trustworthy = false;
  std::vector<std::string> problems;
  std::int64_t point_count = 0;
  double t_max_s = 0.0;                   ///< last history time the fit saw
};

/// Quantities at one fixed simulated time (for comparing runs at equal times).
struct TimedMetrics {
  double time_s = 0.0;
  std::optional<double> delta_v_m_s;
  std::optional<double> beta;
  std::optional<double> asteroid_mass_kg;
};

/// The outputs of one run: result.json metrics plus the extrapolated values.
struct MetricsRecord {
  std::int64_t run_id = 0;
  std::string status;   ///< result.json status: finished | stopped | failed
  std::optional<double> delta_v_m_s;   ///< at the end of the simulation
  std::optional<double> beta;
  std::optional<double> asteroid_mass_kg;
  std::optional<double> initial_asteroid_mass_kg;
  std::optional<double> ejecta_mass_kg;
  std::optional<double> damaged_mass_fraction;
  std::optional<double> crater_width_x_m;
  std::optional<double> crater_width_y_m;
  std::optional<double> crater_depth_m;
  std::optional<double> simulated_time_s;
  std::optional<double> delta_v_inf_m_s;         ///< from the delta_v fit
  std::optional<double> delta_v_inf_stderr_m_s;
  std::optional<double> beta_inf;                ///< from the beta fit
  std::optional<double> beta_inf_stderr;
  std::optional<std::int64_t> particles;
  std::optional<std::int64_t> ranks;
  std::optional<std::int64_t> steps;
  std::vector<TimedMetrics> at_times;
  nlohmann::json result = nlohmann::json::object();  ///< the whole result.json, verbatim
};



}  // namespace deflect::db
