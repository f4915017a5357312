// A run killed with SIGKILL at an arbitrary moment leaves every completed history row readable, and
// the history can be resumed from what it left.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>

#include "deflect/solver/output.hpp"
#include "io_test_support.hpp"

namespace output = deflect::solver::output;
using deflect::test_io::ScratchDirectory;

namespace {

const std::vector<output::HistoryWriter::Column> columns{
    {"time", "s"}, {"momentum", "kg m s^-1"}, {"energy", "J"}, {"damage_fraction", "1"}};

std::vector<double> row_at(std::int64_t index) {
  const double x = static_cast<double>(index);
  return {1e-5 * x, 3.0 * x + 0.1, x * x / 7.0, 1.0 / (x + 3.0)};
}

// The child plays the solver: append rows as fast as possible, report each completed append()
// through the pipe, never return. It uses no Catch or MPI state inherited from the parent.
[[noreturn]] void run_writer_until_killed(const std::string& path, int report_fd) {
  try {
    output::HistoryWriter history(path, columns, {{{"child", true}}, "test", "none", "crash"}, true);
    for (std::int64_t row = 0; row < 1000000; ++row) {
      history.append(row_at(row));
      if (::write(report_fd, &row, sizeof row) != static_cast<ssize_t>(sizeof row)) ::_exit(3);
    }
  } catch (...) {
    ::_exit(2);
  }
  ::_exit(4);  // the parent should have killed us long before
}

// Kills and reaps the child if a failed check leaves kill_writer_after early, so no writer outlives
// the test (it would keep appending into a deleted scratch directory).
class ChildGuard {
 public:
  explicit ChildGuard(pid_t child) : child_(child) {}
  ~ChildGuard() {
    if (child_ <= 0) return;
    ::kill(child_, SIGKILL);
    ::waitpid(child_, nullptr, 0);
  }
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;
  void reaped() { child_ = 0; }

 private:
  pid_t child_;
};

struct CrashOutcome {
  std::int64_t completed_rows = 0;  // rows whose append() had returned when the kill landed
};

// While the writer is still appending: at least the reported rows, each one intact.
void check_live_prefix(const output::HistoryData& history, std::int64_t reported_rows) {
  REQUIRE(static_cast<std::int64_t>(history.rows.size()) >= reported_rows);
  for (std::size_t i = 0; i < history.rows.size(); ++i) REQUIRE(history.rows[i] == row_at(static_cast<std::int64_t>(i)));
}

CrashOutcome kill_writer_after(const std::string& path, std::int64_t rows_before_kill, int extra_microseconds) {
  int pipe_fds[2];
  REQUIRE(::pipe(pipe_fds) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    run_writer_until_killed(path, pipe_fds[1]);
  }
  ::close(pipe_fds[1]);
  ChildGuard guard(child);
  CrashOutcome outcome;
  std::int64_t reported = -1;
  while (reported + 1 < rows_before_kill && ::read(pipe_fds[0], &reported, sizeof reported) == sizeof reported) {
  }
  // A monitor in another process reads both files while the run goes (the writer keeps appending).
  check_live_prefix(output::read_history_csv(path), reported + 1);
  check_live_prefix(output::read_history(path), reported + 1);
  // The extra delay moves the kill to a random point inside a later append() (CSV write, fsync,
  // HDF5 extend / write / flush), not only to the gap right after one.
  std::this_thread::sleep_for(std::chrono::microseconds(extra_microseconds));
  REQUIRE(::kill(child, SIGKILL) == 0);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  guard.reaped();
  REQUIRE(WIFSIGNALED(status));  // it died from our kill, not from an error of its own
  CHECK(WTERMSIG(status) == SIGKILL);
  for (std::int64_t row; ::read(pipe_fds[0], &row, sizeof row) == sizeof row;) reported = row;
  ::close(pipe_fds[0]);
  outcome.completed_rows = reported + 1;
  return outcome;
}

void check_prefix(const output::HistoryData& history, std::int64_t completed_rows) {
  // Every completed row must be there; at most one more (written, not yet reported) may follow.
  REQUIRE(static_cast<std::int64_t>(history.rows.size()) >= completed_rows);
  REQUIRE(static_cast<std::int64_t>(history.rows.size()) <= completed_rows + 1);
  for (std::size_t i = 0; i < history.rows.size(); ++i) REQUIRE(history.rows[i] == row_at(static_cast<std::int64_t>(i)));
}

}  // namespace

TEST_CASE("history survives kill -9 of the writer at any moment", "[output][history][crash]") {
  // Up to 300 rows crosses the 256-row chunk boundary of the .h5 table in some trials.
  std::mt19937 random(20240531);
  const int trials = std::getenv("DEFLECT_CRASH_TRIALS") ? std::atoi(std::getenv("DEFLECT_CRASH_TRIALS")) : 12;
  for (int trial = 0; trial < trials; ++trial) {
    ScratchDirectory scratch;
    const std::string path = scratch.file("history.h5");
    const auto rows_before_kill = std::uniform_int_distribution<std::int64_t>(1, 300)(random);
    const int extra_microseconds = std::uniform_int_distribution<int>(0, 3000)(random);
    INFO("trial " << trial << ": kill after " << rows_before_kill << " rows + " << extra_microseconds << " us");
    const auto outcome = kill_writer_after(path, rows_before_kill, extra_microseconds);
    REQUIRE(outcome.completed_rows >= rows_before_kill);

    // The text sidecar is the channel guaranteed to survive.
    const auto from_csv = output::read_history_csv(path);
    check_prefix(from_csv, outcome.completed_rows);

    // The .h5 was flushed under SWMR after every row; a SWMR reader opens it despite the writer's
    // "open for writing" mark left in the superblock.
    const auto from_h5 = output::read_history(path);
    check_prefix(from_h5, outcome.completed_rows);

    // A restart picks up where the killed run stopped and carries on in both files.
    output::HistoryWriter resumed(path, columns, {}, true, /*resume=*/true, 1e9);
    const auto kept = static_cast<std::int64_t>(resumed.rows());
    CHECK(kept == static_cast<std::int64_t>(std::max(from_csv.rows.size(), from_h5.rows.size())));
    resumed.append(row_at(kept));
    check_prefix(output::read_history(path), kept + 1);
    check_prefix(output::read_history_csv(path), kept + 1);
  }
}
