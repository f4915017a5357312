#pragma once
// Launchers: how the campaign starts, watches and stops solver jobs. One interface, three
// implementations: in-process (tests; a worker thread calls a solve function), local processes
// within a core budget (each `deflect solve`, optionally under `mpirun -np k`), and Slurm
// (one batch job per run; implemented in its own file against this interface).
//
// How the scan loop uses a launcher (campaign/src/scan/campaign.cpp, reconcile.cpp):
//  1. For a run in state `planned` it writes <run_dir>/run.json, then, while
//     `can_submit(request.ranks)` is true, asks `find_unrecorded(request)` (a job started by a
//     campaign process that died before recording it) and otherwise calls `submit(request)`; the
//     JobRecord is stored in the DB (db::JobInfo: launcher, job_id, host, pid, process_start =
//     "<boot_id>/<start_ticks>") in the transaction that marks the run `submitted`. A submit that
//     throws counts as a failed attempt with the exception's message as the reason.
//  2. Every poll interval it calls `poll_all(records)` for all submitted/running runs. `queued` and
//     `running` keep the run where it is (a run moves to `running` once its history has rows);
//     `ended` means the job is gone: the loop then reads <run_dir>/result.json; if it is present the
//     run is ingested (finished / stopped / failed as result.json says), if it is absent the run was
//     lost (killed, node failure) and is retried: restarted from its newest checkpoint when
//     <run_dir>/checkpoint/ holds one, resubmitted from scratch otherwise, up to max_attempts.
//  3. To stop a run early it calls `stop(record)` (SIGTERM / scancel); the solver checkpoints,
//     writes result.json with status "stopped" and exits 0; the loop sees `ended` and ingests it as
//     `stopped_early`.
//  4. On start (resume) the loop rebuilds records from the DB with JobRecord::from_json and polls
//     them with the launcher named in record.launcher (make_launcher builds one on demand), so a
//     campaign resumed with another launcher still recognises the jobs of the previous one.
// Only the campaign process touches the DB; launchers and jobs touch run folders only.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace deflect::campaign {

/// What to run: the run folder (which holds run.json) and how.
struct JobRequest {
  std::string run_key;              // unique, human-readable job name, e.g. "c1-s3-r12-a2"
  std::filesystem::path run_dir;    // holds run.json; the job writes only inside it
  bool restart = false;             // continue from the newest checkpoint (`solve ... --restart`)
  int ranks = 1;                    // MPI ranks (= cores) of the job; 1: no mpirun
  int attempt = 1;                  // 1 for the first try; the log file is named after it
};

/// Identity of a submitted job, stored in the DB so that another campaign process can find it again.
/// A local process is identified by (host, boot_id, pid, start_ticks): pid alone can be reused.
struct JobRecord {
  std::string launcher;             // "inprocess" | "local" | "slurm"
  std::string job_id;               // local: pid as text; slurm: the job id; inprocess: a counter
  std::string host;                 // hostname of the submitting machine (local) or the Slurm cluster
  std::string boot_id;              // /proc/sys/kernel/random/boot_id when submitted (local), else ""
  std::int64_t pid = 0;             // local: the process id; 0 where not known
  std::int64_t start_ticks = 0;     // local: /proc/<pid>/stat field 22 (clock ticks since boot)
  double submitted_unix_s = 0.0;    // wall-clock time of submission [s since 1970]
  int ranks = 1;                    // cores the job holds (counted against a core budget)
  std::filesystem::path run_dir;
  std::filesystem::path log_path;   // stdout + stderr of the job, inside run_dir; may be empty

  nlohmann::json to_json() const;
  static JobRecord from_json(const nlohmann::json& j);  // throws std::invalid_argument on bad input
};

enum class JobState {
  queued,   // accepted, not yet started (Slurm PENDING)
  running,  // alive
  ended,    // no longer alive, for whatever reason: look for result.json
};
const char* to_string(JobState state);

struct JobStatus {
  JobState state = JobState::queued;
  std::optional<int> exit_code;  // known when the launcher reaped the job or the scheduler reports it
  std::string detail;            // e.g. "exited 3", "killed by signal 9", "sacct: TIMEOUT", "pid gone"
};

/// The solver command line. The job runs
///   [mpi_prefix with {ranks} replaced, when ranks > 1] command... <run_dir>/run.json --out <run_dir> [--restart]
/// Default command: this executable (/proc/self/exe resolved) with "solve".
struct SolverCommand {
  std::vector<std::string> command;                                   // empty: {self_executable(), "solve"}
  std::vector<std::string> mpi_prefix = {"mpirun", "--oversubscribe", "-np", "{ranks}"};
  /// The full argv for one request (used by the local launcher; Slurm wraps its own srun line).
  std::vector<std::string> argv_for(const JobRequest& request) const;
  /// The solver part only, without the MPI prefix: command... run.json --out dir [--restart].
  std::vector<std::string> solver_argv(const JobRequest& request) const;
};
/// Absolute path of the running executable (readlink /proc/self/exe).
std::string self_executable();

class Launcher {
 public:
  virtual ~Launcher() = default;
  virtual std::string name() const = 0;  // the JobRecord::launcher value this launcher writes

  /// Whether a job of `ranks` cores may be submitted now (core budget, queue limit).
  virtual bool can_submit(int ranks) const = 0;
  /// Starts (or queues) a job and returns its record. Throws std::runtime_error when it cannot.
  virtual JobRecord submit(const JobRequest& request) = 0;
  /// Asks whether a job is alive. Must work for records written by another process of this campaign
  /// (resume); a record this launcher cannot judge (another host) reports `ended` with a detail.
  virtual JobStatus poll(const JobRecord& record) = 0;
  /// One call for many records (Slurm: one squeue/sacct for all); default: poll each.
  virtual std::vector<JobStatus> poll_all(const std::vector<JobRecord>& records);
  /// Asks the job to stop gracefully (SIGTERM to the solver / scancel). Returns at once; the job
  /// is seen as `ended` by a later poll. Stopping an ended job is not an error.
  virtual void stop(const JobRecord& record) = 0;
  /// Returns after `timeout`, or earlier when a job this launcher started may have ended (the local
  /// launcher watches its children's pidfds), so a free core is refilled without waiting a poll.
  virtual void wait_for_change(std::chrono::duration<double> timeout);
  /// Kills what is left (SIGKILL), used on campaign shutdown by tests only.
  virtual void kill(const JobRecord& record) { stop(record); }
  /// A job this launcher started for `request` (same run_dir and attempt) whose record may never
  /// have reached the DB because the campaign process died right after submitting. The loop asks
  /// before it submits an attempt, and adopts what it finds instead of starting a second job.
  /// Local: <run_dir>/job-<attempt>.pid, written by the child before exec. Default: none.
  virtual std::optional<JobRecord> find_unrecorded(const JobRequest& request) {
    (void)request;
    return std::nullopt;
  }
};

/// Launcher settings from the campaign config ("campaign"/"launcher") and the command line.
struct LauncherConfig {
  std::string kind = "local";       // "inprocess" | "local" | "slurm"
  int cores = 1;                    // local: core budget shared by all running jobs
  int ranks_per_run = 1;            // MPI ranks per run (local and slurm)
  int threads_per_rank = 1;         // OpenMP threads per rank (local: counted in the core budget,
                                    // OMP_NUM_THREADS of the job; slurm: the default cpus_per_task)
  bool isolated_singletons = true;  // local: start one-rank jobs without Open MPI's orted (docs/campaign.md)
  SolverCommand solver;             // what a job runs
  nlohmann::json slurm = nlohmann::json::object();  // the "slurm" object, read by the Slurm launcher
};

/// The in-process launcher's solve function (tests use a model solver; the default calls
/// deflect::solver::solve on MPI_COMM_SELF). It must honour should_stop like `deflect solve` honours
/// SIGTERM (write result.json with status "stopped") and return the process-like exit status.
using InProcessSolve = std::function<int(const JobRequest& request, const std::function<bool()>& should_stop)>;

std::unique_ptr<Launcher> make_inprocess_launcher(int max_parallel_runs, InProcessSolve solve = {});
std::unique_ptr<Launcher> make_local_launcher(const LauncherConfig& config);
/// Implemented in campaign/src/launch/launch_slurm*.cpp.
std::unique_ptr<Launcher> make_slurm_launcher(const LauncherConfig& config);
/// Dispatches on config.kind.
std::unique_ptr<Launcher> make_launcher(const LauncherConfig& config);

}  // namespace deflect::campaign
