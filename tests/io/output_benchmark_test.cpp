// Cost of the output guarantees, for docs/output.md. Hidden from the default run (tag [.]):
//   test_io "[benchmark]"        (set DEFLECT_BENCH_DIR to measure on the run directory's file system)
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "deflect/solver/output.hpp"
#include "io_test_support.hpp"

namespace output = deflect::solver::output;
using deflect::test_io::ScratchDirectory;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::string bench_file(const ScratchDirectory& scratch, const std::string& name) {
  const char* directory = std::getenv("DEFLECT_BENCH_DIR");
  return directory != nullptr ? (std::filesystem::path(directory) / name).string() : scratch.file(name);
}

}  // namespace

TEST_CASE("benchmark: snapshot write rate, 1e5 particles x 11 fields", "[.][benchmark]") {
  ScratchDirectory scratch;
  const std::size_t count = 100000;
  const std::vector<std::pair<std::string, int>> layout{
      {"position", 3}, {"velocity", 3}, {"acceleration", 3}, {"density", 1}, {"pressure", 1},
      {"internal_energy", 1}, {"smoothing_length", 1}, {"mass", 1}, {"damage", 1}, {"stress", 6}};
  std::vector<std::vector<double>> storage;
  std::vector<output::FieldView> fields;
  for (const auto& [name, components] : layout) {
    storage.emplace_back(count * static_cast<std::size_t>(components));
    for (std::size_t i = 0; i < storage.back().size(); ++i) storage.back()[i] = 1e-3 * static_cast<double>(i);
  }
  for (std::size_t f = 0; f < layout.size(); ++f)
    fields.push_back({layout[f].first, "SI", layout[f].second, storage[f]});
  std::vector<std::int64_t> ids(count), material(count, 1);
  for (std::size_t i = 0; i < count; ++i) ids[i] = static_cast<std::int64_t>(i);
  const std::vector<output::IntFieldView> int_fields{{"material", material}};

  const std::string path = bench_file(scratch, "bench_snapshot.h5");
  const int repetitions = 5;
  double best = 1e30, total = 0;
  for (int r = 0; r < repetitions; ++r) {
    const auto start = Clock::now();
    output::write_snapshot(path, MPI_COMM_SELF, 1.0, r, ids, fields, int_fields, {});
    const double elapsed = seconds_since(start);
    best = std::min(best, elapsed);
    total += elapsed;
  }
  // write_snapshot leaves the data in the page cache (as any MPI-IO write does); this is the extra
  // time until it is on the device.
  const auto sync_start = Clock::now();
  const int descriptor = ::open(path.c_str(), O_RDONLY);
  REQUIRE(descriptor >= 0);
  REQUIRE(::fsync(descriptor) == 0);
  ::close(descriptor);
  const double sync_seconds = seconds_since(sync_start);
  const double megabytes = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::cout << "snapshot: last write + fsync " << (total / repetitions + sync_seconds) * 1e3 << " ms ("
            << megabytes / (total / repetitions + sync_seconds) << " MB/s to the device)\n";
  std::cout << "snapshot: " << count << " particles, " << layout.size() + 2 << " datasets, " << megabytes
            << " MB; best " << best * 1e3 << " ms (" << megabytes / best << " MB/s), mean " << total / repetitions * 1e3
            << " ms (" << megabytes * repetitions / total << " MB/s)\n";
  CHECK(output::read_snapshot(path).ids.size() == count);
  std::filesystem::remove(path);
  std::filesystem::remove(output::xdmf_path_for(path));
}

TEST_CASE("benchmark: history append cost per row", "[.][benchmark]") {
  ScratchDirectory scratch;
  std::vector<output::HistoryWriter::Column> columns{{"time", "s"}};
  for (int c = 1; c < 12; ++c) columns.push_back({"quantity_" + std::to_string(c), "1"});
  const std::string path = bench_file(scratch, "bench_history.h5");
  const int rows = 2000;
  std::vector<double> row(columns.size());
  {
    output::HistoryWriter history(path, columns, {}, true);
    const auto start = Clock::now();
    for (int i = 0; i < rows; ++i) {
      for (std::size_t c = 0; c < row.size(); ++c) row[c] = 1.0 / (i + 1.0 + static_cast<double>(c));
      history.append(row);
    }
    const double per_row = seconds_since(start) / rows;
    std::cout << "history: append() " << per_row * 1e6 << " us per row (" << columns.size() << " columns, " << rows
              << " rows, .csv write+fsync and .h5 extend+write+flush)\n";
  }
  // The share of that cost that is the fsync: the same line-sized write+fsync on the same file system.
  const std::string raw = bench_file(scratch, "bench_fsync.txt");
  const int descriptor = ::open(raw.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND, 0644);
  REQUIRE(descriptor >= 0);
  const std::string line(200, 'x');
  const auto start = Clock::now();
  for (int i = 0; i < rows; ++i) {
    REQUIRE(::write(descriptor, line.data(), line.size()) == static_cast<ssize_t>(line.size()));
    REQUIRE(::fsync(descriptor) == 0);
  }
  std::cout << "history: bare write+fsync of a 200-byte line " << seconds_since(start) / rows * 1e6 << " us\n";
  ::close(descriptor);
  for (const auto& file : {path, output::history_csv_path_for(path), raw}) std::filesystem::remove(file);
}
