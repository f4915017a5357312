#pragma once
// The Slurm launcher: one batch job per run (docs/slurm.md).
//
// submit() writes <run_dir>/slurm-a<attempt>.sbatch (job name = run key, ntasks = ranks, cpus per task,
// time limit, --no-requeue, output file <run_dir>/slurm-a<attempt>-<job id>.log, working directory
// run_dir) whose body is `srun <deflect> solve run.json --out <run_dir> [--restart]`, and submits it
// with `sbatch --parsable`. poll_all() asks `squeue` once for all jobs; a job Slurm still lists is
// judged by its state (exit code from `scontrol show job` once it has ended); a job Slurm has forgotten
// (MinJobAge passed, controller state lost) is judged from the run folder: result.json written after
// the submission, else the exit-status file the batch script leaves, else "lost". stop() sends SIGTERM
// to the job's steps (`scancel --signal=TERM`), so the solver checkpoints and writes result.json with
// status "stopped"; a job still pending is simply cancelled.
// The launcher never asks Slurm to requeue: retries are the campaign's decision.
#include "deflect/campaign/launcher.hpp"
#include "deflect/solver/config.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace deflect::campaign {

/// The "slurm" object of the launcher config. Every key is optional.
struct SlurmSettings {
  std::string partition;                    // "partition": sbatch --partition; "" = cluster default
  std::string account;                      // "account": sbatch --account; "" = user default
  std::string qos;                          // "qos": sbatch --qos
  double time_limit_s = 0.0;                // "time_limit_s": sbatch --time, rounded up to minutes; 0 = partition default
  int cpus_per_task = 1;                    // "cpus_per_task": cores per MPI rank (threads)
  double signal_before_limit_s = 0.0;       // "signal_before_limit_s": SIGTERM this long before the limit (0: only Slurm's own)
  std::vector<std::string> sbatch_options;  // "sbatch_options": extra #SBATCH lines, e.g. "--mem-per-cpu=2G"
  std::vector<std::string> srun_options;    // "srun_options": extra srun arguments, e.g. "--mpi=pmix"
  std::vector<std::string> setup;           // "setup": shell lines run before srun, e.g. "module load openmpi"
  int max_jobs = 0;                         // "max_jobs": jobs of this launcher queued or running at once; 0 = no limit
  double command_timeout_s = 120.0;         // "command_timeout_s": longest wait for one sbatch/squeue/scancel call
  std::string bin_dir;                      // "bin_dir": folder of sbatch, squeue, scontrol, scancel; "" = PATH
  /// Where a result.json counts as this attempt's: modified no earlier than submission minus this slack,
  /// which absorbs clock skew between the submitting host and the file server [s].
  double result_clock_slack_s = 2.0;        // "result_clock_slack_s"
};

/// Reads and checks the "slurm" object (unknown keys refused, errors name file and pointer).
SlurmSettings read_slurm_settings(solver::ConfigSection section);
SlurmSettings slurm_settings_from_json(const nlohmann::json& slurm, const std::string& file = "campaign config",
                                       const std::string& pointer = "/campaign/launcher/slurm");

/// The batch script for one request. solver_argv is the solver part of the command line
/// (SolverCommand::solver_argv). Pure: tested without Slurm.
std::string slurm_batch_script(const SlurmSettings& settings, const std::vector<std::string>& solver_argv,
                               const JobRequest& request);
/// "--time" text for a limit in seconds: D-HH:MM:SS, rounded up to whole minutes.
std::string slurm_time_limit(double seconds);
/// Quotes one word for a POSIX shell.
std::string shell_quote(const std::string& word);

/// One line of `squeue -o '%i|%T|%r|%Z'`.
struct SqueueEntry {
  std::string job_id;
  std::string state;     // PENDING, RUNNING, COMPLETED, ...
  std::string reason;
  std::string work_dir;  // the job's working directory: the run folder (guards against reused ids)
};
/// Parses squeue's output; lines it cannot read are skipped.
std::map<std::string, SqueueEntry> parse_squeue(const std::string& text);
/// Slurm's job state names mapped onto the launcher's: PENDING → queued, RUNNING/COMPLETING/... →
/// running, COMPLETED/FAILED/CANCELLED/TIMEOUT/... → ended. Unknown names count as running (wait).
JobState job_state_from_slurm(const std::string& slurm_state);

namespace detail {
/// Result of a child process run to completion.
struct CommandResult {
  int exit_code = -1;     // -1 when it could not be started or was killed for the timeout
  bool timed_out = false;
  std::string out, err;
};
/// Runs argv (argv[0] looked up in PATH) without a shell, capturing stdout and stderr. The child gets
/// this process's environment less the MPI runtime's variables (environment_without_mpi_runtime).
CommandResult run_command(const std::vector<std::string>& argv, double timeout_s);
/// Whether "NAME=value" belongs to the MPI runtime of this process (PMIx server address, Open MPI job
/// identity, ...) rather than to the user: such variables must not reach a job started from here.
bool is_mpi_runtime_variable(const std::string& entry);
/// environ without those variables.
std::vector<std::string> environment_without_mpi_runtime();
}  // namespace detail

class SlurmLauncher final : public Launcher {
 public:
  SlurmLauncher(SlurmSettings settings, SolverCommand solver, int default_ranks = 1);

  std::string name() const override { return "slurm"; }
  bool can_submit(int ranks) const override;
  JobRecord submit(const JobRequest& request) override;
  JobStatus poll(const JobRecord& record) override;
  std::vector<JobStatus> poll_all(const std::vector<JobRecord>& records) override;
  void stop(const JobRecord& record) override;
  void kill(const JobRecord& record) override;  // scancel (SIGTERM, then SIGKILL after KillWait)

  const SlurmSettings& settings() const { return settings_; }

 private:
  std::string tool(const std::string& name) const;
  detail::CommandResult call(std::vector<std::string> argv) const;
  /// squeue for these ids; empty optional when squeue itself failed (controller unreachable).
  std::optional<std::map<std::string, SqueueEntry>> query(const std::vector<std::string>& ids) const;
  JobStatus judge_known(const JobRecord& record, const SqueueEntry& entry) const;
  JobStatus judge_forgotten(const JobRecord& record, const std::string& why) const;
  std::string cluster_name();

  SlurmSettings settings_;
  SolverCommand solver_;
  int default_ranks_;
  std::string cluster_;
  std::set<std::string> active_;  // job ids submitted or seen alive and not yet seen ended
};

}  // namespace deflect::campaign
