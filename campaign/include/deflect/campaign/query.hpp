#pragma once
// `deflect query`: the runs of a campaign database that satisfy constraints on inputs and outputs,
// with the derived columns of Kumamoto et al. (2022) and the ranges of every parameter over the
// selection (the paper's Table 1). Answers from the database alone (docs/query.md).
#include "deflect/db/store.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace deflect::campaign {

/// A closed interval; an empty side is unbounded.
struct ValueRange {
  std::optional<double> min;
  std::optional<double> max;
  [[nodiscard]] bool contains(double value) const {
    return (!min || value >= *min) && (!max || value <= *max);
  }
};

/// "MIN:MAX", ":MAX" or "MIN:" (numbers in SI units); throws std::invalid_argument otherwise.
[[nodiscard]] ValueRange parse_value_range(const std::string& text);
/// "10%" → 0.1, "0.1" → 0.1; throws std::invalid_argument for anything else or a negative value.
[[nodiscard]] double parse_fraction(const std::string& text);

/// A constraint on one column of the query's rows (an axis, an output or a derived column).
struct ColumnRange {
  std::string column;
  ValueRange range;
};

struct QueryOptions {
  std::string campaign;            ///< campaign name; empty: the database's only campaign
  bool successful_only = false;    ///< finished runs with ΔV inside the campaign's target window
  std::vector<db::RunState> states{db::RunState::finished};  ///< empty: every state
  std::optional<double> mass_kg;   ///< with mass_fraction: |M0 − mass| ≤ fraction · mass (M0 initial mass)
  double mass_fraction = 0.1;
  std::vector<ColumnRange> ranges; ///< all must hold; a row whose column is null fails its range
  /// Phases by name ("all": every phase). Empty: the search phases only, so re-runs under other
  /// overrides (docs/campaign.md) never mix into a search's answer unless asked for.
  std::vector<std::string> phases;
};

/// What the run's target material was, read from its resolved spec (template + bindings).
struct MaterialValues {
  std::optional<double> Y_s0_Pa;
  std::optional<double> G_s0_Pa;
  std::optional<double> porosity;              ///< [1]
  std::optional<double> bulk_modulus_Pa;       ///< the EOS's A (Tillotson) or the table's K
  std::optional<double> solid_density_kg_m3;   ///< the EOS reference density ρ0
};

/// Derived quantities of the paper (section 4).
[[nodiscard]] std::optional<double> poisson_ratio(std::optional<double> bulk_modulus_Pa, std::optional<double> shear_modulus_Pa);
/// ν outside [0, 0.45] is physically doubtful for rock (flagged, not dropped).
[[nodiscard]] bool poisson_ratio_doubtful(double nu);
/// "strong" (Y_s0 ≥ 10 MPa and G_s0 ≥ 10 GPa), "weak" (both below), "mixed", or "unknown".
[[nodiscard]] std::string strength_class(std::optional<double> Y_s0_Pa, std::optional<double> G_s0_Pa);
inline constexpr double strong_yield_threshold_Pa = 1.0e7;
inline constexpr double strong_shear_modulus_threshold_Pa = 1.0e10;
inline constexpr double disruption_damaged_fraction = 0.25;  ///< [1] damaged mass fraction above: risk

struct QueryRow {
  db::RunRecord run;
  std::string phase;                  ///< the name of the run's phase
  bool rerun = false;                 ///< a run of a re-run phase (run.rerun_of names its original)
  std::optional<db::MetricsRecord> metrics;
  MaterialValues material;
  std::optional<double> delta_v_m_s;  ///< the best ΔV (outcome.hpp): trustworthy ΔV∞, else ΔV at the end
  bool delta_v_extrapolated = false;  ///< delta_v_m_s is a trustworthy ΔV∞
  std::optional<double> beta;         ///< trustworthy β∞, else β at the end
  bool beta_extrapolated = false;
  std::optional<double> initial_mass_kg;
  std::optional<double> bulk_density_kg_m3;  ///< ρ0 (1 − porosity)
  std::optional<double> poisson_ratio;
  bool poisson_doubtful = false;
  std::string strength_class = "unknown";
  std::optional<double> crater_width_m;      ///< mean of the x and y widths
  std::optional<bool> disruption_risk;       ///< damaged mass fraction > 25 %
  bool success = false;                      ///< the one success rule (outcome.hpp)
  std::string verdict = "not_judged";        ///< success, undecided, miss or not_judged (outcome.hpp)
  /// Flat columns in display order: run_id, scan, state, attempt, the axes, outputs, derived.
  [[nodiscard]] nlohmann::ordered_json columns(const std::vector<std::string>& axis_names) const;
};

/// Minimum, maximum and mean of one column over the selected rows (nulls skipped).
struct ColumnSummary {
  std::string column;
  std::size_t count = 0;
  double min = 0.0;
  double max = 0.0;
  double mean = 0.0;
};

struct QueryResult {
  db::CampaignRecord campaign;
  std::vector<QueryRow> rows;
  std::vector<ColumnSummary> ranges;  ///< the axes, then ΔV, β, mass, density, ν
};

/// The campaign a query means (by name, or the only one); NotFoundError otherwise.
[[nodiscard]] db::CampaignRecord select_campaign(const db::Store& store, const std::string& name);
/// Every run of the campaign with its outputs and derived columns, before any filter.
[[nodiscard]] std::vector<QueryRow> load_rows(const db::Store& store, const db::CampaignRecord& campaign);
/// Applies QueryOptions to rows (throws std::invalid_argument for a range on an unknown column;
/// phase names are checked by run_query, which knows every phase).
[[nodiscard]] std::vector<QueryRow> filter_rows(std::vector<QueryRow> rows, const db::CampaignRecord& campaign,
                                                const QueryOptions& options);
[[nodiscard]] std::vector<ColumnSummary> summarize(const std::vector<QueryRow>& rows,
                                                   const std::vector<std::string>& axis_names);
[[nodiscard]] QueryResult run_query(const db::Store& store, const QueryOptions& options);

enum class OutputFormat { table, csv, json };
[[nodiscard]] OutputFormat output_format_from_string(const std::string& name);
/// table: aligned rows, then the ranges; csv: rows only (or the ranges when ranges_only);
/// json: {"campaign", "count", "runs": [...], "ranges": {...}}.
void write_query_result(std::ostream& out, const QueryResult& result, OutputFormat format, bool ranges_only = false);

/// The command-line filters shared by `deflect query` and `deflect analyze trends`.
struct QueryFilterArgs {
  std::string db_path;
  std::string campaign;
  bool successful = false;
  std::vector<std::string> states;   ///< default: finished; "all" for every state
  std::string delta_v;               ///< MIN:MAX [m/s], on ΔV∞ (ΔV at the end without a fit)
  std::string beta;                  ///< MIN:MAX [1]
  std::string crater_width;          ///< MIN:MAX [m], mean of the x and y widths
  std::string crater_depth;          ///< MIN:MAX [m]
  std::string damaged;               ///< MIN:MAX [1], damaged mass fraction
  std::optional<double> mass_kg;     ///< with mass_within: the initial mass as Hera would give it
  std::string mass_within = "10%";
  std::vector<std::string> ranges;   ///< NAME=MIN:MAX on any numeric column (axes included)
  std::vector<std::string> phases;   ///< phase names, or "all"; default: the search phases
  std::string format = "table";
};
void add_query_filter_options(CLI::App& command, QueryFilterArgs& args);
/// Throws std::invalid_argument naming the bad option.
[[nodiscard]] QueryOptions to_query_options(const QueryFilterArgs& args);

/// Registers `deflect query`, `deflect analyze trends` and `deflect campaign status` on the app
/// (the "campaign" subcommand is reused when it exists already). Each command runs in its
/// callback; a failure prints the reason on stderr and ends as CLI::RuntimeError with exit
/// status 2 for bad arguments and 1 for a database that cannot be read.
void add_query_commands(CLI::App& app);

/// Runs a command body with that error handling (shared by the three commands).
void run_reporting_errors(const std::function<void()>& body);

}  // namespace deflect::campaign
