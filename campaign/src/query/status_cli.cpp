// Command-line side of `deflect campaign status`.
#include "deflect/campaign/status.hpp"

#include "cli/cli_support.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

namespace deflect::campaign {

void add_status_commands(CLI::App& app) {
  CLI::App* campaign = cli_support::campaign_group(app);
  struct Args {
    std::string db_path, campaign, format = "table";
  };
  auto args = std::make_shared<Args>();
  auto* status = campaign->add_subcommand("status", "Per scan: planned/submitted/running/finished/stopped/failed runs, "
                                                    "successes and ETA");
  status->add_option("--db", args->db_path, "Campaign database (SQLite)")->required();
  status->add_option("--campaign", args->campaign, "Campaign name (default: the database's only campaign)");
  status->add_option("--format", args->format, "table, csv or json")->capture_default_str()->check(CLI::IsMember({"table", "csv", "json"}));
  status->callback([args] {
    run_reporting_errors([&] {
      const auto store = db::Store::open(args->db_path, {.read_only = true});
      write_status(std::cout, campaign_status(store, args->campaign), output_format_from_string(args->format));
    });
  });
}

}  // namespace deflect::campaign
