// The in-process launcher: each job is a worker thread of the campaign process that calls a solve
// function (by default deflect::solver::solve on MPI_COMM_SELF). Used by tests and for small
// campaigns; its jobs die with the campaign process, so after a restart they are lost and redone
// from their checkpoints.
//
// One job at a time (max_parallel_runs = 1) is the safe setting: the HDF5 library Debian ships is
// not built thread-safe (two jobs writing histories at once crash inside H5Fcreate), and the default
// solve function uses MPI_COMM_SELF from a worker thread while the main thread makes no MPI calls.
// max_parallel_runs > 1 is only for solve functions that touch neither.
#include "deflect/campaign/launcher.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/run.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <thread>

namespace deflect::campaign {

namespace {

int solve_in_process(const JobRequest& request, const std::function<bool()>& should_stop) {
  solver::SolveRequest solve_request;
  solve_request.spec_path = (request.run_dir / "run.json").string();
  solve_request.out_dir = request.run_dir.string();
  solve_request.restart = request.restart;
  solve_request.should_stop = should_stop;
  try {
    return solver::solve(solve_request, MPI_COMM_SELF).exit_code();
  } catch (const solver::ConfigError& e) {
    std::cerr << "deflect: config error in " << solve_request.spec_path << ": " << e.what() << "\n";
    return 2;
  }
}

struct Job {
  std::thread thread;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> done{false};
  std::atomic<int> exit_code{0};
  std::string error;
};

class InProcessLauncher final : public Launcher {
 public:
  InProcessLauncher(int max_parallel, InProcessSolve solve) : max_parallel_(max_parallel), solve_(std::move(solve)) {
    if (max_parallel_ < 1) throw std::invalid_argument("in-process launcher: max_parallel_runs must be >= 1");
    if (!solve_) solve_ = solve_in_process;
  }
  ~InProcessLauncher() override {
    for (auto& [id, job] : jobs_) job->stop_requested = true;
    for (auto& [id, job] : jobs_) {
      if (job->thread.joinable()) job->thread.join();
    }
  }

  std::string name() const override { return "inprocess"; }

  bool can_submit(int /*ranks*/) const override {
    int running = 0;
    for (const auto& [id, job] : jobs_) running += job->thread.joinable() ? 1 : 0;
    return running < max_parallel_;
  }

  JobRecord submit(const JobRequest& request) override {
    auto job = std::make_unique<Job>();
    Job* raw = job.get();
    // The pid makes ids of an earlier campaign process (found in the DB on resume) differ from ours.
    const std::string id = std::to_string(::getpid()) + "-" + std::to_string(++counter_);
    job->thread = std::thread([this, raw, request] {
      int code = 1;
      try {
        code = solve_(request, [raw] { return raw->stop_requested.load(); });
      } catch (const std::exception& e) {
        raw->error = e.what();
        code = 1;
      }
      raw->exit_code = code;
      raw->done = true;
    });
    jobs_[id] = std::move(job);
    JobRecord record;
    record.launcher = name();
    record.job_id = id;
    record.submitted_unix_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    record.ranks = 1;
    record.run_dir = request.run_dir;
    record.pid = 0;
    return record;
  }

  JobStatus poll(const JobRecord& record) override {
    const auto it = jobs_.find(record.job_id);
    if (record.launcher != name() || it == jobs_.end()) {
      return {JobState::ended, std::nullopt, "in-process job of an earlier campaign process"};
    }
    Job& job = *it->second;
    if (!job.done) return {JobState::running, std::nullopt, ""};
    if (job.thread.joinable()) job.thread.join();
    const int code = job.exit_code;
    return {JobState::ended, code, job.error.empty() ? "returned " + std::to_string(code) : job.error};
  }

  void stop(const JobRecord& record) override {
    if (const auto it = jobs_.find(record.job_id); it != jobs_.end()) it->second->stop_requested = true;
  }

 private:
  int max_parallel_;
  InProcessSolve solve_;
  long counter_ = 0;
  std::map<std::string, std::unique_ptr<Job>> jobs_;
};

}  // namespace

std::unique_ptr<Launcher> make_inprocess_launcher(int max_parallel_runs, InProcessSolve solve) {
  return std::make_unique<InProcessLauncher>(max_parallel_runs, std::move(solve));
}

}  // namespace deflect::campaign
