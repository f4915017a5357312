// `deflect report`: open the database read-only, build the page, write it atomically.
#include "deflect/campaign/report.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <unistd.h>

namespace deflect::campaign {

ReportSummary write_report(const ReportOptions& options) {
  db::OpenOptions open;
  open.read_only = true;
  open.create = false;
  if (!std::filesystem::exists(options.db_path)) throw db::NotFoundError(options.db_path + ": no such database");
  const auto store = db::Store::open(options.db_path, open);
  db::CampaignRecord campaign;
  if (options.campaign.empty()) {
    campaign = store.only_campaign();
  } else {
    const auto found = store.find_campaign(options.campaign);
    if (!found) throw db::NotFoundError(options.db_path + ": no campaign named '" + options.campaign + "'");
    campaign = *found;
  }
  if (options.slice_runs.size() > static_cast<std::size_t>(ReportOptions::max_slice_runs))
    throw std::invalid_argument("--runs: at most " + std::to_string(ReportOptions::max_slice_runs) + " runs (got " +
                                std::to_string(options.slice_runs.size()) + "); `deflect show` draws any run");
  auto data = report_data(store, campaign.id, options);
  data["slices"] = report_slices(store, data, options);
  const auto page = report_html(data);

  const std::filesystem::path out(options.output_path);
  const auto tmp = out.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream file(tmp, std::ios::binary);
    file << page;
    if (!file.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, out);

  ReportSummary summary;
  summary.bytes = page.size();
  summary.plots = 4;
  for (const auto& run : data.at("runs")) {
    summary.runs += 1;
    summary.successful += run.at("successful").get<bool>() ? 1 : 0;
    summary.plots += run.at("history").at("t").empty() ? 0 : 1;
  }
  for (const auto& sliced : data.at("slices")) summary.slices += static_cast<int>(sliced.at("pictures").size());
  return summary;
}

void register_report_command(CLI::App& app) {
  auto options = std::make_shared<ReportOptions>();
  auto* report = app.add_subcommand("report", "Write a self-contained HTML report of a campaign (figures and tables)");
  report->add_option("--db", options->db_path, "Campaign database (opened read-only)")->required();
  report->add_option("-o,--out", options->output_path, "HTML file to write")->capture_default_str();
  report->add_option("--campaign", options->campaign, "Campaign name (default: the database's only campaign)");
  report->add_option("--runs", options->slice_runs, "Run ids whose slices are drawn besides the best run's (at most 4)");
  report->add_option("--truth-run", options->truth_run_dir, "A run folder drawn first as the truth run (deflect demo's truth/)")
      ->check(CLI::ExistingDirectory);
  report->add_option("--slice-times", options->slice_times, "Snapshot times per sliced run (0: no slices)")
      ->check(CLI::Range(0, 20))
      ->capture_default_str();
  report->callback([options] {
    try {
      const auto summary = write_report(*options);
      std::cout << "deflect report: " << options->output_path << " (" << summary.runs << " runs, " << summary.successful
                << " successful, " << summary.plots << " plots, " << summary.slices << " slices, " << summary.bytes / 1024 << " KiB)\n";
    } catch (const std::invalid_argument& e) {
      std::cerr << "deflect report: " << e.what() << "\n";
      throw CLI::RuntimeError(2);
    } catch (const db::DbError& e) {
      // As for query and status: a database that is missing, foreign or damaged exits 1.
      std::cerr << "deflect report: " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    } catch (const std::exception& e) {
      std::cerr << "deflect report: error: " << e.what() << "\n";
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace deflect::campaign
