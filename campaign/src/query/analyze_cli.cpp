// Command-line side of `deflect analyze trends`.
#include "deflect/campaign/analyze.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

namespace deflect::campaign {

void add_analyze_commands(CLI::App& app) {
  auto* analyze = app.add_subcommand("analyze", "Analyses of a campaign database");
  analyze->require_subcommand(1);
  struct Args {
    QueryFilterArgs filters;
    TrendOptions trend;
    bool no_perturb = false;
  };
  auto args = std::make_shared<Args>();
  auto* trends = analyze->add_subcommand(
      "trends", "Bootstrap slopes of dV_inf and beta_inf against each input (log10 for log axes)");
  add_query_filter_options(*trends, args->filters);
  trends->add_option("--resamples", args->trend.resamples, "Bootstrap resamples")->capture_default_str()->check(CLI::Range(10, 10'000'000));
  trends->add_option("--seed", args->trend.seed, "Seed of the resampling")->capture_default_str();
  trends->add_flag("--no-perturb", args->no_perturb, "Do not perturb each dV_inf by its standard error");
  trends->callback([args] {
    run_reporting_errors([&] {
      const auto options = to_query_options(args->filters);
      const auto store = db::Store::open(args->filters.db_path, {.read_only = true});
      const auto result = run_query(store, options);
      auto trend_options = args->trend;
      trend_options.perturb_by_stderr = !args->no_perturb;
      const auto found = fit_trends(result.rows, result.campaign, store.phases(result.campaign.id), trend_options);
      write_trends(std::cout, found, result.rows.size(), output_format_from_string(args->filters.format));
    });
  });
}

}  // namespace deflect::campaign
