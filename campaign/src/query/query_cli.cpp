// Command-line side of `deflect query` and the registration of the read-side commands.
#include "deflect/campaign/analyze.hpp"
#include "deflect/campaign/query.hpp"
#include "deflect/campaign/status.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <stdexcept>

namespace deflect::campaign {

void run_reporting_errors(const std::function<void()>& body) {
  try {
    body();
  } catch (const CLI::Error&) {
    throw;
  } catch (const std::invalid_argument& e) {
    std::cerr << "deflect: " << e.what() << "\n";
    throw CLI::RuntimeError(2);
  } catch (const std::exception& e) {
    std::cerr << "deflect: " << e.what() << "\n";
    throw CLI::RuntimeError(1);
  }
}

void add_query_filter_options(CLI::App& command, QueryFilterArgs& args) {
  command.add_option("--db", args.db_path, "Campaign database (SQLite)")->required();
  command.add_option("--campaign", args.campaign, "Campaign name (default: the database's only campaign)");
  command.add_flag("--successful", args.successful, "Only finished runs whose dV lies in the campaign's target window");
  command.add_option("--state", args.states,
                     "Run states to include (planned, submitted, running, finished, stopped_early, failed, all); "
                     "default: finished");
  command.add_option("--dv", args.delta_v, "dV window MIN:MAX in m/s (on dV_inf; write --dv=-0.0204:-0.019)");
  command.add_option("--beta", args.beta, "beta range MIN:MAX (on beta_inf)");
  command.add_option("--crater-width", args.crater_width, "Crater width range MIN:MAX in m (mean of x and y widths)");
  command.add_option("--crater-depth", args.crater_depth, "Crater depth range MIN:MAX in m");
  command.add_option("--damaged", args.damaged, "Damaged mass fraction range MIN:MAX");
  command.add_option("--mass", args.mass_kg, "Asteroid mass in kg (e.g. as Hera measures it); see --mass-within");
  command.add_option("--mass-within", args.mass_within, "Allowed relative deviation from --mass (0.1 or 10%)")->capture_default_str();
  command.add_option("--range", args.ranges, "NAME=MIN:MAX on any numeric column, e.g. --range porosity=0.1:0.26");
  command.add_option("--phase", args.phases,
                     "Only runs of these phases (names; 'all' for every phase); default: the search phases, "
                     "without re-run phases");
  command.add_option("--format", args.format, "table, csv or json")->capture_default_str()
      ->check(CLI::IsMember({"table", "csv", "json"}));
}

QueryOptions to_query_options(const QueryFilterArgs& args) {
  QueryOptions o;
  o.campaign = args.campaign;
  o.successful_only = args.successful;
  o.phases = args.phases;
  if (!args.states.empty()) {
    o.states.clear();
    for (const auto& s : args.states) {
      if (s == "all") {
        o.states.clear();
        break;
      }
      try {
        o.states.push_back(db::run_state_from_string(s));
      } catch (const db::DbError& e) {
        throw std::invalid_argument(std::string("--state: ") + e.what());
      }
    }
  }
  const auto add = [&](const std::string& text, const char* column, const char* option) {
    if (text.empty()) return;
    try {
      o.ranges.push_back({column, parse_value_range(text)});
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(option) + ": " + e.what());
    }
  };
  add(args.delta_v, "delta_v_m_s", "--dv");
  add(args.beta, "beta", "--beta");
  add(args.crater_width, "crater_width_m", "--crater-width");
  add(args.crater_depth, "crater_depth_m", "--crater-depth");
  add(args.damaged, "damaged_mass_fraction", "--damaged");
  for (const auto& r : args.ranges) {
    const auto eq = r.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--range '" + r + "': expected NAME=MIN:MAX");
    add(r.substr(eq + 1), r.substr(0, eq).c_str(), "--range");
  }
  if (args.mass_kg) {
    o.mass_kg = args.mass_kg;
    try {
      o.mass_fraction = parse_fraction(args.mass_within);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--mass-within: ") + e.what());
    }
  }
  return o;
}

namespace {

struct QueryCommand {
  QueryFilterArgs filters;
  bool ranges_only = false;
};

}  // namespace

void add_query_commands(CLI::App& app) {
  auto args = std::make_shared<QueryCommand>();
  auto* query = app.add_subcommand("query", "Select runs from a campaign database by inputs and outputs");
  add_query_filter_options(*query, args->filters);
  query->add_flag("--ranges", args->ranges_only, "Print only the ranges of each column over the selection");
  query->callback([args] {
    run_reporting_errors([&] {
      const auto options = to_query_options(args->filters);
      const auto store = db::Store::open(args->filters.db_path, {.read_only = true});
      const auto result = run_query(store, options);
      write_query_result(std::cout, result, output_format_from_string(args->filters.format), args->ranges_only);
    });
  });
  add_analyze_commands(app);
  add_status_commands(app);
}

}  // namespace deflect::campaign
