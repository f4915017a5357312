#pragma once
// `deflect demo`: the hidden-truth inverse test of Kumamoto et al. (2022) end to end.
//  1. a truth run with material parameters from the config's "truth" section;
//  2. its ΔV (extrapolated exactly as the campaign extrapolates every run) becomes the observation;
//  3. an inverse campaign, written without the "truth" section, searches for every parameter set that
//     reproduces that ΔV with the real solver;
//  4. the successful sets, their ranges and whether the truth lies inside them are printed.
// Everything lands in one output folder, and a second call resumes where the first stopped.
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace deflect::campaign {

struct DemoOptions {
  std::string config_path = "configs/demo.json";
  std::string out_dir = "demo-out";
  std::optional<int> cores;   // overrides the config's launcher core budget
  bool fresh = false;         // delete out_dir first instead of resuming
};

struct TruthCheck {
  std::string axis;
  double truth = 0.0;
  double successful_min = 0.0;
  double successful_max = 0.0;
  bool inside = false;
  // The verdicts (outcome.hpp) of the runs that tested the surrogate's predicted edges of this axis
  // (phases with "picks": "edges"): "success" confirms the edge; empty when no edge run exists.
  std::string min_edge, max_edge;
  // How far each edge may still lie beyond the successful range, as the runs have tested it
  // (plan.hpp EdgeBracket): the value of the nearest run that did not succeed on the line through
  // the outermost success along this axis, else the search bound; with how many edge runs of this
  // side (the edges scan's run and the edge-step probes) succeeded. The truth lies inside the tested
  // ranges when outer_min <= truth <= outer_max.
  double outer_min = 0.0, outer_max = 0.0;
  bool min_bracketed = false, max_bracketed = false;  // outer value is a run's, not the search bound
  int min_confirming = 0, max_confirming = 0;
  bool inside_outer = false;
};

struct DemoSummary {
  double observed_delta_v_m_s = 0.0;  // the truth run's ΔV, as the campaign would extrapolate it
  double tolerance_m_s = 0.0;
  bool observed_is_extrapolated = false;
  int runs = 0;
  int successes = 0;
  std::vector<TruthCheck> truth_checks;  // empty when nothing succeeded
  bool truth_inside_ranges = false;
  bool truth_inside_outer_ranges = false;  // every truth inside [outer_min, outer_max]
  double nearest_success_distance = 0.0;  // unit-cube distance from the truth to the nearest success
  struct ScanCounts {
    int runs = 0;
    int successes = 0;
    int stopped_early = 0;
  };
  std::map<std::int64_t, ScanCounts> scans;  // by scan id
  double simulated_time_saved_s = 0.0;        // by early stops
  std::string db_path;
  std::string report_path;
  double wall_time_s = 0.0;
};

/// Runs (or resumes) the demo; prints its progress and results on `out`.
DemoSummary run_demo(const DemoOptions& options, std::ostream& out);

/// Registers `deflect demo`.
void add_demo_command(CLI::App& app);

}  // namespace deflect::campaign
