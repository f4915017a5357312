// Launchers: local processes (core budget, SIGTERM, adoption by another campaign process, pid
// reuse), and in-process threads. The jobs are the model solver (a TEST DOUBLE of `deflect solve`).
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/launcher.hpp"
#include "deflect/campaign/launcher_process.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

using namespace deflect::campaign;
using deflect::test::TempDir;
using nlohmann::json;

namespace {

json model_run_spec(double seconds_per_row) {
  auto doc = deflect::test::model_campaign_document(DEFLECT_MODEL_SOLVER);
  doc.erase("campaign");
  doc["model"]["seconds_per_row"] = seconds_per_row;
  return doc;
}

JobRequest make_run(const TempDir& dir, const std::string& name, double seconds_per_row) {
  JobRequest request;
  request.run_key = name;
  request.run_dir = dir / name;
  std::filesystem::create_directories(request.run_dir);
  deflect::test::write_json(request.run_dir / "run.json", model_run_spec(seconds_per_row));
  return request;
}

LauncherConfig local_config(int cores) {
  LauncherConfig config;
  config.kind = "local";
  config.cores = cores;
  config.solver.command = {DEFLECT_MODEL_SOLVER};
  return config;
}

JobStatus wait_for_end(Launcher& launcher, const JobRecord& job, double timeout_s = 30.0) {
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    const auto status = launcher.poll(job);
    if (status.state == JobState::ended) return status;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void wait_for_rows(const std::filesystem::path& run_dir, std::size_t rows) {
  for (int i = 0; i < 3000; ++i) {
    std::ifstream in(run_dir / "history.h5.csv");
    std::size_t lines = 0;
    std::string line;
    while (std::getline(in, line)) ++lines;
    if (lines > rows) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

TEST_CASE("the solver command line puts mpirun in front only for several ranks", "[launch]") {
  SolverCommand command;
  command.command = {"/opt/deflect", "solve"};
  JobRequest request;
  request.run_dir = "/runs/run-00001";
  CHECK(command.argv_for(request) ==
        std::vector<std::string>{"/opt/deflect", "solve", "/runs/run-00001/run.json", "--out", "/runs/run-00001"});
  request.ranks = 4;
  request.restart = true;
  CHECK(command.argv_for(request) ==
        std::vector<std::string>{"mpirun", "--oversubscribe", "-np", "4", "/opt/deflect", "solve",
                                 "/runs/run-00001/run.json", "--out", "/runs/run-00001", "--restart"});
  SolverCommand by_default;
  CHECK(by_default.solver_argv(request).front() == self_executable());

  JobRecord record;
  record.launcher = "local";
  record.job_id = "123";
  record.pid = 123;
  record.start_ticks = 456;
  record.boot_id = "b";
  record.run_dir = "/runs/x";
  const auto back = JobRecord::from_json(record.to_json());
  CHECK(back.to_json() == record.to_json());
  CHECK_THROWS_AS(JobRecord::from_json(json::array()), std::invalid_argument);
}

TEST_CASE("local jobs run to the end within the core budget and are reaped", "[launch]") {
  TempDir dir("launch");
  auto launcher = make_local_launcher(local_config(2));
  CHECK(launcher->can_submit(1));
  const auto a = launcher->submit(make_run(dir, "a", 0.001));
  const auto b = launcher->submit(make_run(dir, "b", 0.001));
  CHECK_FALSE(launcher->can_submit(1));  // two cores, two jobs
  CHECK(a.pid > 0);
  CHECK(a.start_ticks > 0);
  CHECK(a.host == this_host_name());
  const auto end_a = wait_for_end(*launcher, a);
  const auto end_b = wait_for_end(*launcher, b);
  CHECK(end_a.state == JobState::ended);
  CHECK(end_a.exit_code == 0);
  CHECK(end_b.exit_code == 0);
  CHECK(launcher->can_submit(2));
  const auto result = deflect::test::read_json(dir / "a" / "result.json");
  CHECK(result.at("status") == "finished");
  CHECK(std::filesystem::exists(dir / "a" / "job-1.pid"));
  CHECK(std::filesystem::exists(dir / "a" / "solver-1.log"));

  // A program that does not exist fails at submit, with the reason.
  auto broken = local_config(1);
  broken.solver.command = {"/nonexistent/deflect"};
  auto bad = make_local_launcher(broken);
  CHECK_THROWS_WITH(bad->submit(make_run(dir, "c", 0.0)), Catch::Contains("No such file"));
}

TEST_CASE("local jobs with threads take ranks x threads cores and run with OMP_NUM_THREADS", "[launch]") {
  TempDir dir("launch_threads");
  auto config = local_config(4);
  config.threads_per_rank = 2;
  auto launcher = make_local_launcher(config);
  CHECK(launcher->can_submit(2));       // 2 ranks x 2 threads = the whole budget
  const auto a = launcher->submit(make_run(dir, "a", 0.001));
  CHECK(launcher->can_submit(1));       // 2 of 4 cores taken
  CHECK_FALSE(launcher->can_submit(2)); // another 2 x 2 would exceed 4
  const auto b = launcher->submit(make_run(dir, "b", 0.001));
  CHECK_FALSE(launcher->can_submit(1));
  CHECK(wait_for_end(*launcher, a).exit_code == 0);
  CHECK(wait_for_end(*launcher, b).exit_code == 0);
  // The job's environment carries the launcher's thread count, whatever the campaign's own was.
  const auto environment = deflect::test::read_json(dir / "a" / "result.json");
  INFO(environment.dump());
  CHECK(environment.value("omp_num_threads", std::string()) == "2");
}

TEST_CASE("stop sends SIGTERM: the job checkpoints, writes result.json 'stopped' and exits 0", "[launch]") {
  TempDir dir("launch-stop");
  auto launcher = make_local_launcher(local_config(1));
  const auto request = make_run(dir, "slow", 0.05);
  const auto job = launcher->submit(request);
  wait_for_rows(request.run_dir, 3);
  launcher->stop(job);
  const auto end = wait_for_end(*launcher, job);
  CHECK(end.exit_code == 0);
  const auto result = deflect::test::read_json(request.run_dir / "result.json");
  CHECK(result.at("status") == "stopped");
  CHECK(std::filesystem::exists(request.run_dir / "checkpoint" / "state.json"));
}

TEST_CASE("another campaign process recognises a live job by pid and start time, and a reused pid", "[launch]") {
  TempDir dir("launch-adopt");
  auto first = make_local_launcher(local_config(1));
  auto request = make_run(dir, "adopted", 0.05);
  const auto job = first->submit(request);
  wait_for_rows(request.run_dir, 2);

  // A fresh launcher (as after a campaign restart) judges the record through /proc.
  auto second = make_local_launcher(local_config(1));
  CHECK(second->poll(JobRecord::from_json(job.to_json())).state == JobState::running);
  CHECK_FALSE(second->can_submit(1));  // the adopted job holds the only core

  // The unrecorded-submission path: the pid file the child wrote before exec names the same job.
  const auto found = second->find_unrecorded(request);
  REQUIRE(found);
  CHECK(found->pid == job.pid);
  CHECK(found->start_ticks == job.start_ticks);
  request.attempt = 2;
  CHECK_FALSE(second->find_unrecorded(request));

  // Same pid, another start time: a different process.
  auto reused = job;
  reused.start_ticks += 1;
  CHECK(second->poll(reused).state == JobState::ended);
  auto elsewhere = job;
  elsewhere.host = "another-host";
  CHECK(second->poll(elsewhere).state == JobState::ended);

  second->kill(job);  // SIGKILL through the adopted record
  const auto end = wait_for_end(*first, job);
  CHECK(end.state == JobState::ended);
  CHECK(end.exit_code == 128 + SIGKILL);
  CHECK(second->poll(job).state == JobState::ended);
  CHECK_FALSE(std::filesystem::exists(request.run_dir / "result.json"));
}

TEST_CASE("in-process jobs run on worker threads and honour stop", "[launch]") {
  TempDir dir("launch-inprocess");
  const auto solve = [](const JobRequest& r, const std::function<bool()>& should_stop) {
    return deflect::test::run_model_solver({(r.run_dir / "run.json").string(), r.run_dir.string(), r.restart}, should_stop);
  };
  auto launcher = make_inprocess_launcher(1, solve);
  const auto fast = launcher->submit(make_run(dir, "fast", 0.0));
  CHECK_FALSE(launcher->can_submit(1));
  CHECK(wait_for_end(*launcher, fast).exit_code == 0);
  CHECK(deflect::test::read_json(dir / "fast" / "result.json").at("status") == "finished");

  const auto slow_request = make_run(dir, "slow", 0.05);
  const auto slow = launcher->submit(slow_request);
  wait_for_rows(slow_request.run_dir, 2);
  launcher->stop(slow);
  CHECK(wait_for_end(*launcher, slow).exit_code == 0);
  CHECK(deflect::test::read_json(dir / "slow" / "result.json").at("status") == "stopped");

  // A record of an earlier process is not one of ours: ended (the loop then treats it as lost).
  auto other = fast;
  other.job_id = "1-1";
  CHECK(make_inprocess_launcher(1, solve)->poll(other).state == JobState::ended);
}
