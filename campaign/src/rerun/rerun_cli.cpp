// Command-line side of `deflect campaign rerun` and `deflect campaign rerun-report`.
#include "deflect/campaign/rerun.hpp"
#include "cli/cli_support.hpp"

#include "deflect/solver/config.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

namespace deflect::campaign {

using cli_support::campaign_group;
using cli_support::reporting_errors;

namespace {

bool any_filter(const QueryFilterArgs& f) {
  return f.successful || !f.states.empty() || !f.delta_v.empty() || !f.beta.empty() || !f.crater_width.empty() ||
         !f.crater_depth.empty() || !f.damaged.empty() || f.mass_kg || !f.ranges.empty() || !f.phases.empty();
}

struct RerunArgs {
  QueryFilterArgs filters;
  std::vector<std::int64_t> runs;
  std::vector<std::string> overrides;
  std::string phase_name;
};

struct ReportArgs {
  std::string db_path;
  std::string campaign;
  std::string phase;
  std::string format = "table";
};

void print_plan(const RerunPlan& plan, const std::string& db_path, const std::string& format) {
  if (format == "json") {
    nlohmann::ordered_json doc{{"campaign", plan.campaign},   {"phase", plan.phase_name},
                               {"phase_id", plan.phase_id},   {"scan_id", plan.scan_id},
                               {"originals", plan.originals}, {"reruns", plan.reruns},
                               {"overrides", nlohmann::ordered_json::parse(plan.overrides.dump())},
                               {"already_planned", plan.already_planned}};
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::cout << (plan.already_planned ? "re-run phase '" + plan.phase_name + "' was planned already (nothing written): "
                                     : "planned re-run phase '" + plan.phase_name + "': ")
            << plan.reruns.size() << " run(s) repeating";
  for (std::size_t i = 0; i < plan.originals.size(); ++i)
    std::cout << (i ? ", " : " ") << plan.originals[i] << " -> " << plan.reruns[i];
  std::cout << "\nwith";
  for (const auto& o : overrides_from_json(plan.overrides)) std::cout << " " << o.pointer << " = " << o.value.dump();
  std::cout << "\nnext: deflect campaign run --db " << db_path << "   (re-runs are not stopped early)\n"
            << "then: deflect campaign rerun-report --db " << db_path << " --phase " << plan.phase_name << "\n";
}

}  // namespace

void add_rerun_commands(CLI::App& app) {
  auto* group = campaign_group(app);

  auto args = std::make_shared<RerunArgs>();
  auto* rerun = group->add_subcommand(
      "rerun", "Plan a re-run phase: chosen runs again, with the same parameters, under overrides of the run template "
               "(e.g. another EOS); `deflect campaign run` then executes it");
  add_query_filter_options(*rerun, args->filters);
  rerun->add_option("--runs", args->runs, "Run ids to re-run, e.g. 12,17,31 (instead of the query filters)")
      ->delimiter(',');
  rerun->add_option("--set", args->overrides,
                    "POINTER=JSON: the value the re-runs use at POINTER of the run template, e.g. "
                    "/target/material/eos='{\"type\": \"mie_gruneisen\", \"material\": \"granite\"}' (repeatable)")
      ->required();
  rerun->add_option("--phase-name", args->phase_name, "Name of the new phase (default rerun-<k>)");
  rerun->callback([args] {
    reporting_errors([&] {
      if (args->filters.format == "csv") throw std::invalid_argument("--format: rerun prints table or json");
      RerunRequest request;
      request.db_path = args->filters.db_path;
      request.campaign = args->filters.campaign;
      request.run_ids = args->runs;
      request.overrides = args->overrides;
      request.phase_name = args->phase_name;
      if (!args->runs.empty() && any_filter(args->filters))
        throw std::invalid_argument("--runs names the runs; leave out the query filters (or drop --runs)");
      if (args->runs.empty()) request.selection = to_query_options(args->filters);
      print_plan(plan_rerun(request), request.db_path, args->filters.format);
    });
  });

  auto report = std::make_shared<ReportArgs>();
  auto* compare = group->add_subcommand(
      "rerun-report", "Compare a re-run phase with its originals: dV of each pair and the mean shift +- sd");
  compare->add_option("--db", report->db_path, "Campaign database (SQLite)")->required();
  compare->add_option("--campaign", report->campaign, "Campaign name (default: the database's only campaign)");
  compare->add_option("--phase", report->phase, "The re-run phase (its --phase-name)")->required();
  compare->add_option("--format", report->format, "table, csv or json")->capture_default_str()
      ->check(CLI::IsMember({"table", "csv", "json"}));
  compare->callback([report] {
    reporting_errors([&] {
      const auto store = db::Store::open(report->db_path, {.read_only = true});
      write_rerun_comparison(std::cout, compare_rerun(store, report->campaign, report->phase),
                             output_format_from_string(report->format));
    });
  });
}

}  // namespace deflect::campaign
