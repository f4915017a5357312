// deflect campaign status: counts per scan against the runs written, ETA against its rule.
#include "deflect/campaign/status.hpp"

#include "test_query_support.hpp"

#include <catch2/catch.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace deflect;
using db::RunState;

TEST_CASE("status: counts per scan, successes and ETA", "[status]") {
  auto store = db::Store::open_memory();
  const auto id = store.create_campaign(campaign::test::query_test_campaign());
  campaign::test::add_query_runs(store, id, 0,
                                 {{1e7, 1e10, 0.2, RunState::finished, -0.0197, 6e8, 10, 0.1, 30},
                                  {2e7, 1e10, 0.2, RunState::finished, -0.0300, 6e8, 10, 0.1, 50},
                                  {3e7, 1e10, 0.2, RunState::failed, 0, 0, 0, 0, 40},
                                  {4e7, 1e10, 0.2, RunState::stopped_early, -0.05, 6e8, 10, 0.1, 0}});
  campaign::test::add_query_runs(store, id, 1,
                                 {{5e7, 1e10, 0.2, RunState::running, 0, 0, 0, 0, 0},
                                  {6e7, 1e10, 0.2, RunState::running, 0, 0, 0, 0, 0},
                                  {7e7, 1e10, 0.2, RunState::submitted, 0, 0, 0, 0, 0},
                                  {8e7, 1e10, 0.2, RunState::planned, 0, 0, 0, 0, 0}});
  const auto status = campaign::campaign_status(store);
  REQUIRE(status.scans.size() == 2);
  const auto& first = status.scans[0].counts;
  CHECK(first.finished == 2);
  CHECK(first.failed == 1);
  CHECK(first.stopped_early == 1);
  CHECK(first.successes == 1);
  CHECK_FALSE(status.scans[0].eta_s.has_value());
  const auto& second = status.scans[1].counts;
  CHECK(second.running == 2);
  CHECK(second.submitted == 1);
  CHECK(second.planned == 1);
  CHECK(status.totals.total() == 8);
  // Mean wall time over the ended runs: (30 + 50 + 40 + 0) / 4 = 30 s; two run at a time.
  REQUIRE(status.mean_run_wall_s.has_value());
  CHECK(*status.mean_run_wall_s == Approx(30.0));
  // Scan 1: 4 open runs / 2 at a time × 30 s = 60 s. Campaign: budget 12 − 8 planned = 4 more,
  // so 8 runs to go: 4 × 30 s = 120 s.
  CHECK(status.scans[1].eta_s.value() == Approx(60.0));
  CHECK(status.eta_s.value() == Approx(120.0));
  // Cost: (30 + 50 + 40 + 0) s × 1 core over the 4 ended runs; the budget of 12 runs at that rate.
  CHECK(status.cores_per_run == 1);
  CHECK(status.measured_runs == 4);
  CHECK(status.measured_core_h == Approx(120.0 / 3600));
  CHECK(status.expected_core_h.value() == Approx(12 * 30.0 / 3600));
  std::ostringstream table, json;
  campaign::write_status(table, status, campaign::OutputFormat::table);
  campaign::write_status(json, status, campaign::OutputFormat::json);
  std::cout << table.str();
  CHECK(nlohmann::json::parse(json.str()).at("totals").at("successes") == 1);
  CHECK(nlohmann::json::parse(json.str()).at("cost").at("measured_core_h") == Approx(120.0 / 3600));
  CHECK_THAT(table.str(), Catch::Contains("cost: 0.0333 core-h measured over 4 ended runs") &&
                              Catch::Contains("the budget of 12 runs at that rate: 0.1 core-h"));
  // Scans are numbered from 1, as `campaign run` numbers them in its live line and JSON events.
  const auto scans = nlohmann::json::parse(json.str()).at("scans");
  CHECK(scans.at(0).at("scan") == 1);
  CHECK(scans.at(1).at("scan") == 2);
  std::ostringstream csv;
  campaign::write_status(csv, status, campaign::OutputFormat::csv);
  CHECK_THAT(csv.str(), Catch::Contains("\n1,") && Catch::Contains("\n2,") && !Catch::Contains("\n0,"));
  CHECK_THAT(table.str(), Catch::Contains("\n1     ") && !Catch::Contains("\n0     "));
  CHECK(table.str().find("pid") != std::string::npos);  // the memory store holds the writer lock
}

TEST_CASE("status: the command line reads a database a campaign is writing", "[status][cli]") {
  const auto dir = std::filesystem::temp_directory_path() / ("deflect-status-cli-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto db_path = (dir / "c.sqlite").string();
  auto writer = db::Store::open(db_path);  // stays open: status must not need the writer lock
  const auto id = writer.create_campaign(campaign::test::query_test_campaign());
  campaign::test::add_query_runs(writer, id, 0, {{1e7, 1e10, 0.2, RunState::finished, -0.0197, 6e8, 10, 0.1, 30}});
  const auto out = (dir / "status.json").string();
  REQUIRE(std::system((std::string(DEFLECT_BINARY) + " campaign status --db " + db_path + " --format json > " + out)
                          .c_str()) == 0);
  std::ifstream in(out);
  const auto doc = nlohmann::json::parse(in);
  CHECK(doc.at("totals").at("finished") == 1);
  CHECK(doc.at("writer").at("pid") == static_cast<std::int64_t>(getpid()));
  std::filesystem::remove_all(dir);
}
