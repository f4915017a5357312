// The Slurm launcher against a real single-node Slurm that the test starts itself
// (scripts/slurm-local.sh: munged + slurmctld + slurmd on this host, private config, ports and key).
// Skipped, with the reason printed, only where Slurm is not installed or the test is not root.
#include "deflect/campaign/launch_slurm.hpp"

#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

using namespace deflect::campaign;
namespace fs = std::filesystem;

namespace {

const std::string slurm_local_script = std::string(DEFLECT_SOURCE_DIR) + "/scripts/slurm-local.sh";
const std::string model_solver = std::string(DEFLECT_SOURCE_DIR) + "/tests/slurm/model_solver.sh";

std::string why_slurm_cannot_run() {
  for (const char* tool : {"/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/sbin/munged", "/usr/bin/sbatch"}) {
    if (::access(tool, X_OK) != 0) return std::string(tool) + " is not installed (Debian packages slurm-wlm, munge)";
  }
  if (::geteuid() != 0) return "not root: slurmd must run as root to start jobs";
  return "";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// A private cluster for one test: own state folder and ports, stopped (and removed) at the end.
struct LocalCluster {
  fs::path dir;
  double start_s = 0.0;
  bool up = false;
  explicit LocalCluster(const std::string& tag, int port, int min_job_age_s) {
    dir = fs::temp_directory_path() / ("deflect-slurm-" + tag + "-" + std::to_string(::getpid()));
    ::setenv("DEFLECT_SLURM_DIR", dir.c_str(), 1);
    ::setenv("DEFLECT_SLURM_PORT", std::to_string(port).c_str(), 1);
    ::setenv("DEFLECT_SLURM_MIN_JOB_AGE_S", std::to_string(min_job_age_s).c_str(), 1);
    ::setenv("SLURM_CONF", (dir / "etc" / "slurm.conf").c_str(), 1);
    const auto t0 = std::chrono::steady_clock::now();
    const auto started = detail::run_command({"bash", slurm_local_script, "start"}, 90);
    start_s = seconds_since(t0);
    std::cout << started.out << started.err;
    up = started.exit_code == 0;
  }
  ~LocalCluster() {
    const auto stopped = detail::run_command({"bash", slurm_local_script, "stop"}, 60);
    std::cout << stopped.out << stopped.err;
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

fs::path make_run_dir(const fs::path& root, const std::string& name, const std::string& spec = "{}") {
  const auto dir = root / name;
  fs::create_directories(dir);
  std::ofstream(dir / "run.json") << spec;
  return dir;
}

JobRequest request_for(const fs::path& dir, const std::string& key) {
  JobRequest r;
  r.run_key = key;
  r.run_dir = dir;
  return r;
}

/// Polls all records (one squeue per round) until every one has ended or the time runs out.
std::vector<JobStatus> poll_until_ended(SlurmLauncher& launcher, const std::vector<JobRecord>& records, double limit_s,
                                        int* rounds) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<JobStatus> statuses;
  *rounds = 0;
  while (seconds_since(t0) < limit_s) {
    statuses = launcher.poll_all(records);
    ++*rounds;
    bool all_ended = true;
    for (const auto& s : statuses) all_ended = all_ended && s.state == JobState::ended;
    if (all_ended) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  return statuses;
}

bool deflect_solve_available() {
  const auto help = detail::run_command({DEFLECT_BINARY, "solve", "--help"}, 30);
  return help.exit_code == 0;
}

// A tiny run of the solver's own test problem (a small sphere hitting a larger one): a few hundred
// particles (944 at 0.25 m spacing); 2e-5 s of simulated time take about 1 s on one core. The stopped run
// has a t_end it would need minutes for, and rows every 1e-6 s, so it is stopped with history rows in
// hand within a second or two.
std::string tiny_solve_spec(double t_end_s, double history_interval_s) {
  const nlohmann::json fluid = {{"name", "basalt"},
                                {"eos", {{"type", "tillotson"}, {"material", "basalt"}}},
                                {"strength", {{"model", "none"}}},
                                {"damage", {{"model", "none"}}},
                                {"porosity", {{"model", "none"}}}};
  nlohmann::json spec = {
      {"problem", {{"type", "sphere_collision"}, {"spacing_m", 0.25}, {"target_radius_m", 1.5}}},
      {"impactor", {{"material", fluid}, {"radius_m", 0.5}, {"density_kg_m3", 2700.0}, {"velocity_m_s", {0, 0, -1000.0}}}},
      {"target", {{"material", fluid}, {"density_kg_m3", 2700.0}}},
      {"controls", {{"t_end_s", t_end_s}, {"history_interval_s", history_interval_s}, {"checkpoint_interval_steps", 5}}}};
  return spec.dump(2);
}

}  // namespace

TEST_CASE("slurm launcher runs, polls, cancels and outlives Slurm's memory on a real local cluster", "[slurm][cluster]") {
  const auto reason = why_slurm_cannot_run();
  if (!reason.empty()) {
    WARN("SKIPPED: " << reason);
    return;
  }
  // MinJobAge = 2 s: Slurm forgets finished jobs within seconds, as a busy cluster does within minutes.
  LocalCluster cluster("test", 16917, 2);
  std::cout << "slurm-local start took " << cluster.start_s << " s\n";
  REQUIRE(cluster.up);
  CHECK(cluster.start_s < 60.0);

  const fs::path root = cluster.dir / "runs";
  SlurmSettings settings;
  settings.time_limit_s = 300;

  auto with_command = [&](std::vector<std::string> command) {
    SolverCommand c;
    c.command = std::move(command);
    return SlurmLauncher(settings, c);
  };
  // The model solver takes SECONDS EXIT_CODE before run.json --out DIR.
  auto long_job = with_command({"bash", model_solver, "60", "0"});
  auto quick_job = with_command({"bash", model_solver, "0", "0"});
  auto crashing_job = with_command({"bash", model_solver, "0", "7"});

  const auto t_submit = std::chrono::steady_clock::now();
  const auto cancelled = long_job.submit(request_for(make_run_dir(root, "cancelled"), "t-cancelled"));
  const auto quick = quick_job.submit(request_for(make_run_dir(root, "quick"), "t-quick"));
  const auto crashed = crashing_job.submit(request_for(make_run_dir(root, "crashed"), "t-crashed"));
  std::cout << "submitted jobs " << cancelled.job_id << ", " << quick.job_id << ", " << crashed.job_id << " in "
            << seconds_since(t_submit) << " s\n";
  CHECK(cancelled.launcher == "slurm");
  CHECK(cancelled.host == "deflect-local");
  CHECK(fs::is_regular_file(cancelled.run_dir / "slurm-a1.sbatch"));
  CHECK(cancelled.log_path == cancelled.run_dir / ("slurm-a1-" + cancelled.job_id + ".log"));

  // Wait for the long job to run, then stop it the way the campaign stops a run early.
  const auto t_run = std::chrono::steady_clock::now();
  JobStatus long_status;
  while (seconds_since(t_run) < 30) {
    long_status = long_job.poll(cancelled);
    if (long_status.state == JobState::running && fs::exists(cancelled.log_path)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  REQUIRE(long_status.state == JobState::running);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let the model set its SIGTERM trap
  const auto t_stop = std::chrono::steady_clock::now();
  long_job.stop(cancelled);
  std::cout << "scancel --signal=TERM returned in " << seconds_since(t_stop) << " s\n";

  int rounds = 0;
  const auto statuses = poll_until_ended(long_job, {cancelled, quick, crashed}, 60, &rounds);
  std::cout << "all three ended " << seconds_since(t_submit) << " s after submission (" << rounds
            << " polls, one squeue each)\n";
  for (std::size_t k = 0; k < statuses.size(); ++k) {
    std::cout << "  job " << k << ": " << to_string(statuses[k].state) << ", exit "
              << (statuses[k].exit_code ? std::to_string(*statuses[k].exit_code) : "?") << ", " << statuses[k].detail
              << "\n";
    CHECK(statuses[k].state == JobState::ended);
  }
  // The cancelled job saw SIGTERM, wrote result.json "stopped" and exited 0.
  CHECK(fs::exists(cancelled.run_dir / "sigterm-received"));
  CHECK(read_text(cancelled.run_dir / "result.json").find("\"stopped\"") != std::string::npos);
  CHECK(statuses[0].exit_code == 0);
  // The quick one finished; the crashed one left no result.json but its exit status.
  CHECK(read_text(quick.run_dir / "result.json").find("\"finished\"") != std::string::npos);
  CHECK(statuses[1].exit_code == 0);
  CHECK_FALSE(fs::exists(crashed.run_dir / "result.json"));
  CHECK(statuses[2].exit_code == 7);
  CHECK(read_text(quick.log_path).find("model solver: 0 s") != std::string::npos);

  // Slurm has forgotten a job (a record from an earlier controller, say): the run folder decides.
  JobRecord forgotten = quick;
  forgotten.job_id = "987654";
  const auto from_result = quick_job.poll(forgotten);
  INFO(from_result.detail);
  CHECK(from_result.state == JobState::ended);
  CHECK(from_result.detail.find("Slurm no longer knows job 987654; result.json says finished") != std::string::npos);
  JobRecord lost = forgotten;
  lost.run_dir = make_run_dir(root, "lost");
  lost.log_path = lost.run_dir / "slurm-a1-987654.log";
  const auto lost_status = quick_job.poll(lost);
  CHECK(lost_status.state == JobState::ended);
  CHECK(lost_status.detail.find("lost") != std::string::npos);
  CHECK_FALSE(lost_status.exit_code.has_value());
  // A result.json from an earlier attempt does not count for a later submission.
  JobRecord later = forgotten;
  later.submitted_unix_s = quick.submitted_unix_s + 3600.0;
  later.log_path = later.run_dir / "slurm-a2-987654.log";
  const auto later_status = quick_job.poll(later);
  INFO(later_status.detail);
  CHECK(later_status.detail.find("lost") != std::string::npos);

  // A job id Slurm handed out again (state lost, ids restarted) belongs to another folder: not ours.
  const auto reused = long_job.submit(request_for(make_run_dir(root, "reused"), "t-reused"));
  JobRecord stale = cancelled;
  stale.job_id = reused.job_id;
  const auto stale_status = long_job.poll(stale);
  INFO(stale_status.detail);
  CHECK(stale_status.state == JobState::ended);
  CHECK(stale_status.detail.find("another folder") != std::string::npos);
  // A pending or running job is cancelled outright by kill(); stop() of an ended job is a no-op.
  long_job.kill(reused);
  long_job.stop(quick);
  const auto reused_end = poll_until_ended(long_job, {reused}, 30, &rounds);
  CHECK(reused_end[0].state == JobState::ended);
}

TEST_CASE("slurm launcher runs the real deflect solve under srun", "[slurm][cluster]") {
  const auto reason = why_slurm_cannot_run();
  if (!reason.empty()) {
    WARN("SKIPPED: " << reason);
    return;
  }
  if (!deflect_solve_available()) {
    WARN("SKIPPED: this build's deflect has no `solve` subcommand yet; the model solver test stands in");
    return;
  }
  LocalCluster cluster("solve", 16927, 300);
  std::cout << "slurm-local start took " << cluster.start_s << " s\n";
  REQUIRE(cluster.up);
  const fs::path root = cluster.dir / "runs";
  SolverCommand solve;
  solve.command = {DEFLECT_BINARY, "solve"};
  SlurmSettings settings;
  settings.time_limit_s = 600;
  SlurmLauncher launcher(settings, solve);

  const auto finished = launcher.submit(request_for(make_run_dir(root, "finished", tiny_solve_spec(2e-5, 1e-6)), "t-solve"));
  const auto stopped = launcher.submit(request_for(make_run_dir(root, "stopped", tiny_solve_spec(1.0, 1e-6)), "t-solve-stop"));
  // Stop the long run once its history has rows (as early stopping does).
  const auto t0 = std::chrono::steady_clock::now();
  while (seconds_since(t0) < 60) {
    const auto history = read_text(stopped.run_dir / "history.h5.csv");
    if (std::count(history.begin(), history.end(), '\n') >= 3) break;  // header + 2 rows
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  launcher.stop(stopped);
  int rounds = 0;
  const auto statuses = poll_until_ended(launcher, {finished, stopped}, 120, &rounds);
  for (const auto& s : statuses) std::cout << "  " << to_string(s.state) << ": " << s.detail << "\n";
  std::cout << "solver jobs ended " << seconds_since(t0) << " s after submission\n";
  REQUIRE(statuses[0].state == JobState::ended);
  REQUIRE(statuses[1].state == JobState::ended);
  INFO(read_text(finished.log_path));
  const auto a = nlohmann::json::parse(read_text(finished.run_dir / "result.json"));
  CHECK(a.at("status") == "finished");
  INFO(read_text(stopped.log_path));
  const auto b = nlohmann::json::parse(read_text(stopped.run_dir / "result.json"));
  CHECK(b.at("status") == "stopped");
  CHECK(fs::exists(stopped.run_dir / "checkpoint"));
  CHECK(statuses[1].exit_code == 0);
}

TEST_CASE("slurm launcher reads result.json once Slurm has purged a finished job", "[.][slow][slurm][cluster]") {
  const auto reason = why_slurm_cannot_run();
  if (!reason.empty()) {
    WARN("SKIPPED: " << reason);
    return;
  }
  LocalCluster cluster("purge", 16937, 2);
  REQUIRE(cluster.up);
  SolverCommand quick;
  quick.command = {"bash", model_solver, "0", "0"};
  SlurmLauncher launcher(SlurmSettings{}, quick);
  const auto record = launcher.submit(request_for(make_run_dir(cluster.dir / "runs", "purged"), "t-purged"));
  const auto t0 = std::chrono::steady_clock::now();
  JobStatus status;
  while (seconds_since(t0) < 180) {
    status = launcher.poll(record);
    if (status.detail.find("no longer knows") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  std::cout << "Slurm purged the job " << seconds_since(t0) << " s after submission (MinJobAge = 2 s): "
            << status.detail << "\n";
  CHECK(status.state == JobState::ended);
  CHECK(status.detail.find("no longer knows job " + record.job_id + "; result.json says finished") != std::string::npos);
}
