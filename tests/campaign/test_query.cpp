// deflect query: derived columns against their formulas, filters against brute force, formats,
// and the command line.
#include "deflect/campaign/query.hpp"

#include "deflect/solver/materials/material_table.hpp"
#include "test_query_support.hpp"

#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

using namespace deflect;
using campaign::test::add_query_runs;
using campaign::test::query_test_campaign;
using db::RunState;

namespace {

// Five finished runs (two inside the ΔV window), a stopped one and a running one.
db::Store make_store(const std::string& path = ":memory:") {
  auto store = db::Store::open(path);
  const auto id = store.create_campaign(query_test_campaign());
  add_query_runs(store, id, 0,
                 {{1e7, 1e10, 0.20, RunState::finished, -0.01970, 6.0e8, 12.0, 0.10, 30},
                  {3e5, 1e8, 0.40, RunState::finished, -0.01990, 4.5e8, 25.0, 0.40, 40},
                  {5e7, 5e10, 0.10, RunState::finished, -0.01500, 6.8e8, 8.0, 0.05, 20},
                  {1e4, 3e7, 0.60, RunState::finished, -0.03000, 3.0e8, 40.0, 0.80, 50},
                  {2e6, 2e9, 0.30, RunState::finished, -0.01960, 5.3e8, 18.0, 0.30, 35},
                  {1e6, 1e9, 0.25, RunState::stopped_early, -0.05000, 5.6e8, 20.0, 0.2, 10},
                  {4e6, 4e9, 0.15, RunState::running, 0, 0, 0, 0, 0}});
  return store;
}

}  // namespace

TEST_CASE("query: derived columns follow their formulas", "[query]") {
  auto store = make_store();
  const auto result = campaign::run_query(store, {});
  REQUIRE(result.rows.size() == 5);  // finished runs only, by default
  const auto* sio2 = solver::find_tillotson_material("sio2");
  REQUIRE(sio2);
  double worst_nu = 0.0, worst_rho = 0.0;
  for (const auto& row : result.rows) {
    const double K = sio2->A_Pa, G = row.run.parameters.at("G_s0_Pa"), phi = row.run.parameters.at("porosity");
    // ν from Young's modulus, an independent route: E = 9KG / (3K + G), ν = E / (2G) − 1.
    const double E = 9.0 * K * G / (3.0 * K + G);
    const double nu = E / (2.0 * G) - 1.0;
    REQUIRE(row.poisson_ratio.has_value());
    worst_nu = std::max(worst_nu, std::abs(*row.poisson_ratio - nu));
    CHECK(row.poisson_doubtful == (nu < 0 || nu > 0.45));
    worst_rho = std::max(worst_rho, std::abs(*row.bulk_density_kg_m3 - 2650.0 * (1.0 - phi)) / 2650.0);
    const double Y = row.run.parameters.at("Y_s0_Pa");
    const std::string expected = (Y >= 1e7 && G >= 1e10) ? "strong" : (Y < 1e7 && G < 1e10) ? "weak" : "mixed";
    CHECK(row.strength_class == expected);
    CHECK(*row.disruption_risk == (*row.metrics->damaged_mass_fraction > 0.25));
    CHECK(row.delta_v_extrapolated);
    CHECK(*row.delta_v_m_s == *row.metrics->delta_v_inf_m_s);
    CHECK(*row.crater_width_m == Approx(0.5 * (*row.metrics->crater_width_x_m + *row.metrics->crater_width_y_m)));
    CHECK(row.material.Y_s0_Pa.value() == Y);  // read back from the resolved spec
  }
  std::cout << "query derived: max |nu - nu_ref| = " << worst_nu << ", max rel density error = " << worst_rho << "\n";
  CHECK(worst_nu < 1e-14);
  CHECK(worst_rho < 1e-15);
  // A weak, soft rock: G = 3e7 Pa against K = A ~ 4e10 Pa gives ν near 0.5: flagged.
  bool flagged = false;
  for (const auto& row : result.rows) flagged = flagged || row.poisson_doubtful;
  CHECK(flagged);
}

TEST_CASE("query: filters select exactly what brute force selects", "[query]") {
  auto store = make_store();
  const auto campaign = store.only_campaign();
  const auto all = campaign::load_rows(store, campaign);
  REQUIRE(all.size() == 7);

  campaign::QueryOptions successful;
  successful.successful_only = true;
  const auto s = campaign::run_query(store, successful);
  std::size_t expected = 0;
  for (const auto& row : all)
    expected += row.run.state == RunState::finished && std::abs(*row.delta_v_m_s + 0.01972) <= 0.0007;
  CHECK(expected == 3);
  CHECK(s.rows.size() == expected);

  campaign::QueryOptions mass = successful;
  mass.mass_kg = 5.99758e8;
  mass.mass_fraction = campaign::parse_fraction("10%");
  const auto m = campaign::run_query(store, mass);
  REQUIRE(m.rows.size() == 1);  // 6.0e8 is within 10 %; 4.5e8 and 5.3e8 are not
  CHECK(m.rows[0].initial_mass_kg.value() == 6.0e8);

  campaign::QueryOptions ranged;
  ranged.states.clear();  // every state
  ranged.ranges = {{"porosity", campaign::parse_value_range("0.15:0.4")},
                   {"crater_width_m", campaign::parse_value_range(":20")}};
  const auto r = campaign::run_query(store, ranged);
  std::size_t brute = 0;
  for (const auto& row : all) {
    const double phi = row.run.parameters.at("porosity");
    brute += phi >= 0.15 && phi <= 0.4 && row.crater_width_m && *row.crater_width_m <= 20;
  }
  CHECK(r.rows.size() == brute);
  CHECK(brute == 3);  // the running run has no crater and fails the crater range

  // Ranges over the selection = min/max of the rows (the paper's Table 1).
  const auto& ranges = s.ranges;
  double lo = 1e300, hi = -1e300;
  for (const auto& row : s.rows) {
    lo = std::min(lo, row.run.parameters.at("Y_s0_Pa"));
    hi = std::max(hi, row.run.parameters.at("Y_s0_Pa"));
  }
  REQUIRE(ranges.front().column == "Y_s0_Pa");
  CHECK(ranges.front().min == lo);
  CHECK(ranges.front().max == hi);
  CHECK(ranges.front().count == s.rows.size());

  campaign::QueryOptions bad;
  bad.ranges = {{"no_such_column", {}}};
  CHECK_THROWS_AS(campaign::run_query(store, bad), std::invalid_argument);
  CHECK_THROWS_AS(campaign::parse_value_range("1:2:3"), std::invalid_argument);
  CHECK_THROWS_AS(campaign::parse_value_range("3:1"), std::invalid_argument);
  CHECK_THROWS_AS(campaign::parse_fraction("ten"), std::invalid_argument);
  CHECK(campaign::parse_value_range("-0.0204:-0.019").max.value() == -0.019);
  CHECK_FALSE(campaign::parse_value_range(":5").min.has_value());
}

TEST_CASE("query: csv and json carry every selected row", "[query]") {
  auto store = make_store();
  const auto result = campaign::run_query(store, {});
  std::ostringstream csv, json, table;
  campaign::write_query_result(csv, result, campaign::OutputFormat::csv);
  campaign::write_query_result(json, result, campaign::OutputFormat::json);
  campaign::write_query_result(table, result, campaign::OutputFormat::table);
  std::istringstream lines(csv.str());
  std::string header, line;
  std::getline(lines, header);
  const auto commas = std::count(header.begin(), header.end(), ',');
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    CHECK(std::count(line.begin(), line.end(), ',') == commas);
    ++rows;
  }
  CHECK(rows == result.rows.size());
  const auto doc = nlohmann::json::parse(json.str());
  CHECK(doc.at("count") == result.rows.size());
  CHECK(doc.at("runs").size() == result.rows.size());
  CHECK(doc.at("ranges").at("porosity").at("min") == 0.1);
  std::cout << table.str();
  CHECK(table.str().find("ranges over the selection") != std::string::npos);
}

TEST_CASE("query: the command line answers from the database file", "[query][cli]") {
  const auto dir = std::filesystem::temp_directory_path() / ("deflect-query-cli-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto db_path = (dir / "c.sqlite").string();
  { auto store = make_store(db_path); }
  const auto out = (dir / "out.json").string();
  const std::string command = std::string(DEFLECT_BINARY) + " query --db " + db_path +
                              " --successful --dv=-0.0199:-0.0196 --range porosity=0.1:0.35 --format json > " + out;
  const int status = std::system(command.c_str());
  CHECK(status == 0);
  std::ifstream in(out);
  const auto doc = nlohmann::json::parse(in);
  std::cout << "deflect query --successful --dv ... --range porosity=0.1:0.35: " << doc.at("count") << " runs\n";
  CHECK(doc.at("count") == 2);  // porosity 0.2 and 0.3; 0.4 is outside the porosity range
  // Bad arguments exit 2, a foreign file exits 1, both with a message and nothing on stdout.
  CHECK(WEXITSTATUS(std::system((std::string(DEFLECT_BINARY) + " query --db " + db_path +
                                 " --dv 5:1 > /dev/null 2>&1").c_str())) == 2);
  std::ofstream(dir / "junk.sqlite") << "not a database at all, definitely not one.....................";
  CHECK(WEXITSTATUS(std::system((std::string(DEFLECT_BINARY) + " query --db " + (dir / "junk.sqlite").string() +
                                 " > /dev/null 2>&1").c_str())) == 1);
  std::filesystem::remove_all(dir);
}
