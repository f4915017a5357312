// HistoryWriter: rows are readable from both files while the writer is open, restarts drop rows
// written after the checkpoint, and misuse is reported.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "deflect/solver/output.hpp"
#include "io_test_support.hpp"

namespace output = deflect::solver::output;
using deflect::test_io::ScratchDirectory;
using Column = output::HistoryWriter::Column;

namespace {

const std::vector<Column> columns{{"time", "s"}, {"delta_v", "m s^-1"}, {"ejecta_mass", "kg"}};

// Values chosen to expose lossy text formatting: no short decimal is exact for any of them.
std::vector<double> row_at(int index) {
  const double time = 1e-6 * index;
  return {time, std::sqrt(2.0) * index / 3.0, 1e-300 * std::exp(index) + std::numeric_limits<double>::denorm_min()};
}

output::RunMetadata metadata_for(const std::string& problem) {
  return {{{"seed", 7}, {"controls", {{"history_cadence", 10}}}}, "0.1.0", "deadbeef", problem};
}

void check_rows(const output::HistoryData& history, const std::vector<std::vector<double>>& expected) {
  REQUIRE(history.rows.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) CHECK(history.rows[i] == expected[i]);  // bit-exact
}

}  // namespace

TEST_CASE("history rows are readable from the .h5 and the .csv while the writer is open", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  std::vector<std::vector<double>> expected;
  output::HistoryWriter history(path, columns, metadata_for("sedov"), /*writer=*/true);
  CHECK(history.rows() == 0);
  CHECK(output::read_history(path).rows.empty());
  CHECK(output::read_history_csv(output::history_csv_path_for(path)).rows.empty());

  // Readers open the files afresh each time, as the campaign monitor does while the run goes.
  for (int batch = 0; batch < 3; ++batch) {
    for (int i = 0; i < 4; ++i) {
      expected.push_back(row_at(static_cast<int>(expected.size())));
      history.append(expected.back());
    }
    CHECK(history.rows() == expected.size());
    const auto from_h5 = output::read_history(path);
    const auto from_csv = output::read_history_csv(output::history_csv_path_for(path));
    check_rows(from_h5, expected);
    check_rows(from_csv, expected);
    for (const auto* read : {&from_h5, &from_csv}) {
      CHECK(read->names == std::vector<std::string>{"time", "delta_v", "ejecta_mass"});
      CHECK(read->units == std::vector<std::string>{"s", "m s^-1", "kg"});
    }
    CHECK(from_h5.attributes.at("problem") == "sedov");
    CHECK(from_h5.attributes.at("config") == metadata_for("sedov").config);
    CHECK(from_h5.attributes.at("format") == "deflect-history");
  }
}

TEST_CASE("history append rejects a row of the wrong width on every rank", "[output][history]") {
  ScratchDirectory scratch;
  for (const bool writer : {true, false}) {
    output::HistoryWriter history(scratch.file(writer ? "w.h5" : "r.h5"), columns, {}, writer);
    const std::vector<double> short_row{1.0, 2.0};
    CHECK_THROWS_AS(history.append(short_row), std::invalid_argument);
  }
}

TEST_CASE("history on a non-writer rank touches no file", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  {
    output::HistoryWriter history(path, columns, {}, /*writer=*/false);
    history.append(row_at(0));
    CHECK(history.rows() == 0);
  }
  CHECK(std::filesystem::is_empty(scratch.path()));
}

TEST_CASE("history columns must be usable in the text header", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  CHECK_THROWS_AS(output::HistoryWriter(path, {}, {}, true), std::invalid_argument);
  CHECK_THROWS_AS(output::HistoryWriter(path, {{"a,b", "s"}}, {}, true), std::invalid_argument);
  CHECK_THROWS_AS(output::HistoryWriter(path, {{"time", "s"}, {"time", "s"}}, {}, true), std::invalid_argument);
  CHECK_THROWS_AS(output::HistoryWriter(path, {{"mass", "kg"}}, {}, true, /*resume=*/true), std::invalid_argument);
}

TEST_CASE("history resume keeps rows up to the checkpoint time and appends after them", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  {
    output::HistoryWriter history(path, columns, metadata_for("first"), true);
    for (int i = 0; i < 10; ++i) history.append(row_at(i));
  }
  const double checkpoint_time = row_at(4)[0] + 0.5e-6;  // between rows 4 and 5
  std::vector<std::vector<double>> expected;
  for (int i = 0; i <= 4; ++i) expected.push_back(row_at(i));
  {
    output::HistoryWriter history(path, columns, metadata_for("restarted"), true, /*resume=*/true, checkpoint_time);
    CHECK(history.rows() == 5);
    const std::vector<double> new_row{row_at(5)[0], -1.0, -2.0};  // differs from the dropped row 5
    history.append(new_row);
    expected.push_back(new_row);
    CHECK(history.rows() == 6);
    check_rows(output::read_history(path), expected);  // while open
  }
  check_rows(output::read_history(path), expected);
  check_rows(output::read_history_csv(path), expected);  // the history path also finds the sidecar
  CHECK(output::read_history(path).attributes.at("problem") == "restarted");
  CHECK_FALSE(std::filesystem::exists(path + ".writing"));
}

TEST_CASE("history resume with no earlier history starts afresh", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  output::HistoryWriter history(path, columns, {}, true, /*resume=*/true, 1.0);
  CHECK(history.rows() == 0);
  history.append(row_at(0));
  check_rows(output::read_history(path), {row_at(0)});
}

TEST_CASE("history resume refuses a history with other columns", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  {
    output::HistoryWriter history(path, columns, {}, true);
    history.append(row_at(0));
  }
  const std::vector<Column> other{{"time", "s"}, {"beta", "1"}};
  CHECK_THROWS_AS(output::HistoryWriter(path, other, {}, true, true, 1.0), std::runtime_error);
}

TEST_CASE("history without resume replaces an earlier history", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("history.h5");
  {
    output::HistoryWriter history(path, columns, {}, true);
    history.append(row_at(0));
    history.append(row_at(1));
  }
  output::HistoryWriter history(path, columns, {}, true);
  CHECK(history.rows() == 0);
  CHECK(output::read_history(path).rows.empty());
  CHECK(output::read_history_csv(path).rows.empty());
}

TEST_CASE("history csv reader ignores an unfinished last line but not a malformed complete one", "[output][history]") {
  ScratchDirectory scratch;
  const std::string path = scratch.file("h.csv");
  {
    std::ofstream out(path);
    out << "time [s],mass [kg]\n0,1.5\n1e-3,2.5\n2e-3,3";  // third row cut mid-write
  }
  const auto history = output::read_history_csv(path);
  CHECK(history.names == std::vector<std::string>{"time", "mass"});
  CHECK(history.units == std::vector<std::string>{"s", "kg"});
  check_rows(history, {{0.0, 1.5}, {1e-3, 2.5}});
  {
    std::ofstream out(path);
    out << "time [s],mass [kg]\n0,1.5\n1e-3\n2e-3,3.5\n";
  }
  CHECK_THROWS_WITH(output::read_history_csv(path), Catch::Contains("line 3"));
}
