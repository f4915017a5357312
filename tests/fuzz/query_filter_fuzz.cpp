// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): the filters of
// `deflect query` from the command line to the result. Each line of the input is one argument after
// `deflect query --db X`; they go through the command's own option parser, to_query_options
// (parse_value_range, parse_fraction, --state, --range NAME=MIN:MAX), run_query on a small campaign in
// an in-memory database built once, and every output format. A bad argument must be refused by the
// parser or with std::invalid_argument (exit 2), an unknown campaign name with NotFoundError; no other
// database error and no other exception may come out. A range is accepted only on a column every row
// has and that holds numbers (or nothing) in every row, and refused on any other name.
#include "deflect/campaign/query.hpp"
#include "deflect/db/errors.hpp"
#include "../campaign/test_query_support.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using namespace deflect;

db::Store& fixture() {
  static db::Store store = [] {
    auto s = db::Store::open_memory();
    const auto id = s.create_campaign(campaign::test::query_test_campaign());
    using db::RunState;
    campaign::test::add_query_runs(s, id, 0,
                                   {{1e7, 1e10, 0.20, RunState::finished, -0.01970, 6.0e8, 12.0, 0.10, 30},
                                    {3e5, 1e8, 0.40, RunState::finished, -0.01990, 4.5e8, 25.0, 0.40, 40},
                                    {1e6, 1e9, 0.25, RunState::stopped_early, -0.05000, 5.6e8, 20.0, 0.2, 10},
                                    {2e6, 2e9, 0.30, RunState::failed, 0, 0, 0, 0, 0}});
    campaign::test::add_query_runs(s, id, 1,
                                   {{5e7, 5e10, 0.10, RunState::finished, -0.01500, 6.8e8, 8.0, 0.05, 20},
                                    {4e6, 4e9, 0.15, RunState::running, 0, 0, 0, 0, 0},
                                    {4e5, 4e8, 0.35, RunState::planned, 0, 0, 0, 0, 0}});
    return s;
  }();
  return store;
}

// A range's column is fair game when every row has it and none holds text or yes/no there.
bool numeric_in_every_row(const std::vector<campaign::QueryRow>& rows, const std::vector<std::string>& axes,
                          const std::string& column) {
  for (const auto& row : rows) {
    const auto columns = row.columns(axes);
    if (!columns.contains(column)) return false;
    const auto& v = columns.at(column);
    if (!v.is_number() && !v.is_null()) return false;
  }
  return true;
}

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "%s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args{"query", "--db", "fixture.sqlite"};
  {
    std::string text(reinterpret_cast<const char*>(data), size), line;
    std::istringstream lines(text);
    while (std::getline(lines, line)) args.push_back(line);
  }
  CLI::App app("fuzz");
  campaign::QueryFilterArgs filters;
  campaign::add_query_filter_options(app, filters);
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError&) {
    return 0;  // the parser's own refusal (exit 2)
  }
  campaign::QueryOptions options;
  try {
    options = campaign::to_query_options(filters);
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).rfind("--", 0) != 0) fail("a refusal that names no option", e.what());
    return 0;
  } catch (const std::exception& e) {
    fail("to_query_options threw something else", e.what());
  }
  const db::Store& store = fixture();
  campaign::QueryResult result;
  bool refused = false;
  try {
    result = campaign::run_query(store, options);
  } catch (const std::invalid_argument&) {
    refused = true;
  } catch (const db::NotFoundError& e) {
    if (filters.campaign.empty() || std::string(e.what()).find("no campaign named") == std::string::npos)
      fail("NotFoundError for a campaign that exists", e.what());
    return 0;
  } catch (const std::exception& e) {
    fail("run_query threw something else", e.what());
  }
  const auto campaign_record = store.only_campaign();
  const auto all_rows = campaign::load_rows(store, campaign_record);
  for (const auto& r : options.ranges) {
    const bool fair = numeric_in_every_row(all_rows, campaign_record.axis_names, r.column);
    if (!fair && !refused) fail("a range on a column outside the numeric ones was accepted", r.column);
  }
  if (refused) return 0;
  for (const auto& row : result.rows) {
    const auto columns = row.columns(result.campaign.axis_names);
    for (const auto& r : options.ranges) {
      const auto& v = columns.at(r.column);
      if (!v.is_number() || !r.range.contains(v.get<double>())) fail("a row outside its range was kept", r.column);
    }
  }
  try {
    for (const auto format : {campaign::OutputFormat::table, campaign::OutputFormat::csv, campaign::OutputFormat::json})
      for (const bool ranges_only : {false, true}) {
        std::ostringstream out;
        campaign::write_query_result(out, result, format, ranges_only);
      }
  } catch (const std::exception& e) {
    fail("writing a result threw", e.what());
  }
  return 0;
}
