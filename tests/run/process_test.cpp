// `deflect solve` as a process: kill -9 mid-run then --restart gives the uninterrupted history;
// SIGTERM checkpoints, writes result.json "stopped" and exits 0; a restart on 2 MPI ranks continues a
// serial run; exit code 2 for a bad spec.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"

#include <catch2/catch.hpp>

#include <signal.h>
#include <spawn.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <thread>

extern char** environ;

using namespace deflect;
using namespace deflect::test_run;

namespace {

const std::string deflect_binary = DEFLECT_BINARY;

// A clean environment for child processes: the test executable is an MPI singleton, and its OMPI_*
// variables would make a child mpirun or deflect believe it is part of this job.
std::string clean_env() {
  return "env -i PATH=\"$PATH\" HOME=\"${HOME:-/tmp}\" OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
}

pid_t spawn_solve(const std::string& spec, const std::string& out) {
  const std::string command = "exec " + clean_env() + "'" + deflect_binary + "' solve '" + spec + "' --out '" + out +
                              "' > '" + out + ".log' 2>&1";
  pid_t pid = 0;
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) == 0);
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Waits until the run folder has a checkpoint and at least `rows` completed history rows after it.
void wait_until_midway(const std::string& out, std::size_t rows) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ignored;
    if (solver::newest_checkpoint(out + "/checkpoint", MPI_COMM_SELF) && fs::exists(out + "/history.h5.csv", ignored)) {
      try {
        if (solver::output::read_history_csv(out + "/history.h5").rows.size() >= rows) return;
      } catch (const std::exception&) {
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL("the run did not get midway within 60 s");
}

int solve_command(const std::string& arguments) {
  return run_shell(clean_env() + "'" + deflect_binary + "' solve " + arguments + " > /dev/null 2>&1");
}

double history_difference(const std::string& a, const std::string& b, const std::string& what) {
  const auto d = compare_histories(solver::output::read_history_csv(a + "/history.h5"),
                                   solver::output::read_history_csv(b + "/history.h5"));
  std::cout << what << ": " << d.rows_a << " vs " << d.rows_b << " rows, largest relative difference "
            << d.worst_relative << " (column " << d.worst_column << ")\n";
  return d.worst_relative;
}

// Waits until `pid` runs the deflect binary (after the shell's and env's execs) and holds SIGTERM
// blocked: main() has started and MPI_Init and the set-up are still ahead of it.
bool wait_until_holding_stop_signals(pid_t pid) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  const std::string proc = "/proc/" + std::to_string(pid);
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code error;
    const auto exe = fs::read_symlink(proc + "/exe", error);
    if (!error && exe.filename() == "deflect") {
      std::ifstream status(proc + "/status");
      std::string line;
      while (std::getline(status, line)) {
        if (line.rfind("SigBlk:", 0) != 0) continue;
        const unsigned long long blocked = std::stoull(line.substr(7), nullptr, 16);
        if (blocked & (1ULL << (SIGTERM - 1))) return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

}  // namespace

TEST_CASE("SIGTERM during start-up and set-up stops before the first step, and the restart runs it whole",
          "[run][process]") {
  ScratchDirectory scratch;
  const std::string spec = scratch.file("spec.json");
  write_json(spec, sphere_spec(2.5e-3));
  const std::string whole = scratch.file("whole"), early = scratch.file("early");
  REQUIRE(solve_command("'" + spec + "' --out '" + whole + "'") == 0);

  const pid_t pid = spawn_solve(spec, early);
  REQUIRE(wait_until_holding_stop_signals(pid));
  REQUIRE(kill(pid, SIGTERM) == 0);
  // Before the hold, a signal this early ended the process (143) with nothing written.
  CHECK(wait_for(pid) == 0);
  const auto result = read_json(early + "/result.json");
  CHECK(result["status"] == "stopped");
  CHECK(result["steps"] == 0);
  CHECK(fs::exists(solver::checkpoint_path(early + "/checkpoint", 0)));

  REQUIRE(solve_command("'" + spec + "' --out '" + early + "' --restart") == 0);
  CHECK(read_json(early + "/result.json")["status"] == "finished");
  CHECK(history_difference(whole, early, "SIGTERM in set-up, restart") <= 1e-9);
}

TEST_CASE("kill -9 mid-run then --restart gives the same history as an uninterrupted run", "[run][process]") {
  ScratchDirectory scratch;
  const std::string spec = scratch.file("spec.json");
  write_json(spec, sphere_spec(2.5e-3));
  const std::string whole = scratch.file("whole"), killed = scratch.file("killed");
  REQUIRE(solve_command("'" + spec + "' --out '" + whole + "'") == 0);

  const pid_t pid = spawn_solve(spec, killed);
  wait_until_midway(killed, 20);
  REQUIRE(kill(pid, SIGKILL) == 0);
  CHECK(wait_for(pid) == 128 + SIGKILL);
  CHECK_FALSE(fs::exists(killed + "/result.json"));
  const auto rows_at_kill = solver::output::read_history_csv(killed + "/history.h5").rows.size();
  std::cout << "killed with " << rows_at_kill << " history rows written\n";

  REQUIRE(solve_command("'" + spec + "' --out '" + killed + "' --restart") == 0);
  const auto result = read_json(killed + "/result.json");
  CHECK(result["status"] == "finished");
  CHECK(result["restarts"] == 1);
  CHECK(history_difference(whole, killed, "kill -9 + restart (1 rank)") <= 1e-9);
}

TEST_CASE("SIGTERM checkpoints and stops with exit 0 and the run continues on 2 MPI ranks", "[run][process]") {
  ScratchDirectory scratch;
  const std::string spec = scratch.file("spec.json");
  write_json(spec, sphere_spec(2.5e-3));
  const std::string whole = scratch.file("whole"), stopped = scratch.file("stopped");
  REQUIRE(solve_command("'" + spec + "' --out '" + whole + "'") == 0);

  const pid_t pid = spawn_solve(spec, stopped);
  wait_until_midway(stopped, 20);
  REQUIRE(kill(pid, SIGTERM) == 0);
  CHECK(wait_for(pid) == 0);
  const auto result = read_json(stopped + "/result.json");
  CHECK(result["status"] == "stopped");
  const long stop_step = result["steps"].get<long>();
  CHECK(fs::exists(solver::checkpoint_path(stopped + "/checkpoint", stop_step)));

  // The serial checkpoint continues on 2 ranks: particles are re-read as global arrays and re-partitioned.
  const int status = run_shell(clean_env() + "mpirun --oversubscribe -np 2 '" + deflect_binary + "' solve '" + spec +
                               "' --out '" + stopped + "' --restart > '" + stopped + ".mpi.log' 2>&1");
  REQUIRE(status == 0);
  const auto resumed = read_json(stopped + "/result.json");
  CHECK(resumed["status"] == "finished");
  CHECK(resumed["ranks"] == 2);
  // Different rank counts sum forces in a different order, so agreement is to round-off, not bit-wise.
  CHECK(history_difference(whole, stopped, "SIGTERM at step " + std::to_string(stop_step) + ", restart on 2 ranks") <=
        1e-9);
}

TEST_CASE("exit status 2 for a bad spec and nothing written", "[run][process]") {
  ScratchDirectory scratch;
  auto spec = sphere_spec();
  spec["controls"]["t_end_s"] = -1;
  write_json(scratch.file("bad.json"), spec);
  CHECK(solve_command("'" + scratch.file("bad.json") + "' --out '" + scratch.file("out") + "'") == 2);
  CHECK_FALSE(fs::exists(scratch.file("out")));
}
