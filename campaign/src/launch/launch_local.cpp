// The local launcher: solver jobs as child processes of the campaign, within a core budget.
//
// Each job runs in its own process group (so a Ctrl-C aimed at the campaign does not kill the
// runs, and SIGTERM reaches every rank under mpirun), with stdout and stderr appended to
// <run_dir>/solver-<attempt>.log. Before exec the child writes its pid to <run_dir>/job-<attempt>.pid,
// so a campaign killed between fork and its DB write can still find the job (find_unrecorded).
// Between fork and exec the child calls only async-signal-safe functions: the campaign process
// may hold other threads (MPI's, the in-process launcher's), and malloc could deadlock there.
#include "deflect/campaign/launcher.hpp"
#include "deflect/campaign/launcher_process.hpp"
#include "deflect/campaign/launch_slurm.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <thread>
#include <vector>

namespace deflect::campaign {

namespace {

namespace fs = std::filesystem;

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// PATH lookup in the parent: execvp may allocate, execv does not.
std::string resolve_program(const std::string& program) {
  if (program.find('/') != std::string::npos) return program;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const auto end = dirs.find(':', start);
    const std::string dir = dirs.substr(start, end == std::string::npos ? std::string::npos : end - start);
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    if (end == std::string::npos) break;
    start = end + 1;
  }
  throw std::runtime_error("cannot find the program '" + program + "' on PATH");
}

// Async-signal-safe helpers for the child.
void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      return;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}
std::size_t format_decimal(long value, char* out) {  // out holds >= 24 chars
  char reversed[24];
  std::size_t n = 0;
  unsigned long v = static_cast<unsigned long>(value < 0 ? -value : value);
  do {
    reversed[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v > 0);
  std::size_t k = 0;
  if (value < 0) out[k++] = '-';
  while (n > 0) out[k++] = reversed[--n];
  out[k++] = '\n';
  return k;
}

std::string pid_file_name(int attempt) { return "job-" + std::to_string(attempt) + ".pid"; }
std::string log_file_name(int attempt) { return "solver-" + std::to_string(attempt) + ".log"; }

class LocalLauncher final : public Launcher {
 public:
  explicit LocalLauncher(LauncherConfig config)
      : config_(std::move(config)), host_(this_host_name()), boot_id_(this_boot_id()) {}

  std::string name() const override { return "local"; }

  bool can_submit(int ranks) const override {
    int used = 0;
    for (const auto& [id, cores] : tracked_) used += cores;
    // A job takes ranks x threads cores (hybrid MPI x OpenMP).
    return used == 0 || used + ranks * config_.threads_per_rank <= config_.cores;  // an oversized job still runs, alone
  }

  JobRecord submit(const JobRequest& request) override {
    auto argv = config_.solver.argv_for(request);
    argv.front() = resolve_program(argv.front());
    const fs::path log_path = request.run_dir / log_file_name(request.attempt);
    const fs::path pid_path = request.run_dir / pid_file_name(request.attempt);
    const fs::path pid_tmp = request.run_dir / (pid_file_name(request.attempt) + ".tmp");
    std::vector<char*> c_argv;
    for (auto& word : argv) c_argv.push_back(word.data());
    c_argv.push_back(nullptr);
    // The campaign process is an MPI singleton: a child that inherited its PMIx/ORTE variables would
    // try to join it (and hang in MPI_Finalize) instead of starting its own MPI job.
    auto environment = detail::environment_without_mpi_runtime();
    // The job's threads per rank: its own setting, not whatever the campaign process inherited.
    std::erase_if(environment, [](const std::string& entry) { return entry.rfind("OMP_NUM_THREADS=", 0) == 0; });
    environment.push_back("OMP_NUM_THREADS=" + std::to_string(config_.threads_per_rank));
    // A one-rank job is an MPI singleton. Open MPI starts an orted daemon for every singleton and
    // probes its network transports (measured: MPI_Init + MPI_Finalize 0.55 s → 0.13 s), about 0.4 s of
    // an idle core per run where a demo run takes ~2 s. Isolated, shared-memory-free and self-only, it needs
    // none of that; a user's own setting of these variables wins.
    if (request.ranks <= 1 && config_.isolated_singletons) {
      for (const char* setting : {"OMPI_MCA_ess_singleton_isolated=1", "OMPI_MCA_pml=ob1", "OMPI_MCA_btl=self"}) {
        const std::string name = std::string(setting).substr(0, std::string(setting).find('=') + 1);
        if (std::none_of(environment.begin(), environment.end(), [&](const std::string& e) { return e.rfind(name, 0) == 0; }))
          environment.emplace_back(setting);
      }
    }
    std::vector<char*> c_envp;
    for (auto& entry : environment) c_envp.push_back(entry.data());
    c_envp.push_back(nullptr);
    {  // a header line per attempt, so the log tells which command ran
      std::ofstream log(log_path, std::ios::app);
      log << "# deflect campaign, attempt " << request.attempt << ":";
      for (const auto& word : argv) log << ' ' << word;
      log << '\n';
    }

    int status_pipe[2];
    if (::pipe2(status_pipe, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(status_pipe[0]);
      ::close(status_pipe[1]);
      throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    }
    if (pid == 0) exec_child(c_argv, c_envp, log_path.c_str(), pid_path.c_str(), pid_tmp.c_str(), status_pipe[1]);

    ::close(status_pipe[1]);
    int child_errno = 0;
    ssize_t got = 0;
    do {
      got = ::read(status_pipe[0], &child_errno, sizeof(child_errno));
    } while (got < 0 && errno == EINTR);
    ::close(status_pipe[0]);
    if (got == static_cast<ssize_t>(sizeof(child_errno))) {
      int status = 0;
      ::waitpid(pid, &status, 0);
      throw std::runtime_error("cannot start '" + argv.front() + "': " + std::strerror(child_errno));
    }

    JobRecord record = record_of(pid, request, log_path);
    if (const auto stat = read_process_stat(pid)) record.start_ticks = stat->start_ticks;
    record.submitted_unix_s = unix_now_s();
    children_[pid] = std::nullopt;
    // Readable once the child exits, so wait_for_change wakes at once (Linux ≥ 5.3; else it sleeps).
    if (const long fd = ::syscall(SYS_pidfd_open, pid, 0); fd >= 0) exit_watch_[pid] = static_cast<int>(fd);
    tracked_[record.job_id] = request.ranks * config_.threads_per_rank;
    return record;
  }

  JobStatus poll(const JobRecord& record) override {
    JobStatus status = check(record);
    if (status.state == JobState::ended) {
      tracked_.erase(record.job_id);
    } else {
      tracked_[record.job_id] = record.ranks * config_.threads_per_rank;
    }
    return status;
  }

  void stop(const JobRecord& record) override { signal_job(record, SIGTERM); }
  void kill(const JobRecord& record) override { signal_job(record, SIGKILL); }

  std::optional<JobRecord> find_unrecorded(const JobRequest& request) override {
    std::ifstream in(request.run_dir / pid_file_name(request.attempt));
    long pid = 0;
    if (!(in >> pid) || pid <= 0) return std::nullopt;
    JobRecord record = record_of(pid, request, request.run_dir / log_file_name(request.attempt));
    // The start time is taken only from a process that is provably this job.
    if (const auto stat = read_process_stat(pid); stat && runs_this_job(pid, request.run_dir)) {
      record.start_ticks = stat->start_ticks;
    }
    return record;
  }

 private:
  [[noreturn]] static void exec_child(std::vector<char*>& argv, std::vector<char*>& envp, const char* log_path, const char* pid_path,
                                      const char* pid_tmp, int status_fd) {
    ::setpgid(0, 0);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    struct sigaction default_action {};
    default_action.sa_handler = SIG_DFL;
    for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGPIPE, SIGCHLD}) ::sigaction(sig, &default_action, nullptr);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    const int log_fd = ::open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log_fd >= 0) {
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
    }
    const int pid_fd = ::open(pid_tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (pid_fd >= 0) {
      char digits[24];
      write_all(pid_fd, digits, format_decimal(static_cast<long>(::getpid()), digits));
      ::fsync(pid_fd);
      ::close(pid_fd);
      ::rename(pid_tmp, pid_path);
    }
    // Descriptors of the campaign (the database above all) must not leak into the job.
    for (int fd = 3; fd < 4096; ++fd) {
      if (fd != status_fd) ::close(fd);
    }
    ::execve(argv[0], argv.data(), envp.data());
    const int error = errno;
    write_all(status_fd, reinterpret_cast<const char*>(&error), sizeof(error));
    ::_exit(127);
  }

  static bool runs_this_job(std::int64_t pid, const fs::path& run_dir) {
    return process_command_line(pid).find((run_dir / "run.json").string()) != std::string::npos;
  }

  JobStatus check(const JobRecord& record) {
    if (record.launcher != name()) return {JobState::ended, std::nullopt, "not a local job (" + record.launcher + ")"};
    if (record.host != host_) {
      return {JobState::ended, std::nullopt,
              "submitted on host " + record.host + ", which this host (" + host_ + ") cannot check; treated as lost"};
    }
    if (!record.boot_id.empty() && !boot_id_.empty() && record.boot_id != boot_id_) {
      return {JobState::ended, std::nullopt, "the machine rebooted since the job started"};
    }
    const auto pid = static_cast<pid_t>(record.pid);
    if (auto child = children_.find(pid); child != children_.end()) {
      if (!child->second) {
        int status = 0;
        const pid_t reaped = ::waitpid(pid, &status, WNOHANG);
        if (reaped == 0) return {JobState::running, std::nullopt, ""};
        child->second = reaped == pid ? status : -1;
      }
      const int status = *child->second;
      if (status >= 0 && WIFEXITED(status)) {
        return {JobState::ended, WEXITSTATUS(status), "exited " + std::to_string(WEXITSTATUS(status))};
      }
      if (status >= 0 && WIFSIGNALED(status)) {
        return {JobState::ended, 128 + WTERMSIG(status), "killed by signal " + std::to_string(WTERMSIG(status))};
      }
      return {JobState::ended, std::nullopt, "ended"};
    }
    // A job of an earlier campaign process: judge it by /proc.
    const auto stat = read_process_stat(record.pid);
    if (!stat) return {JobState::ended, std::nullopt, "process " + record.job_id + " is gone"};
    if (stat->state == 'Z' || stat->state == 'X') return {JobState::ended, std::nullopt, "process exited"};
    const bool same = record.start_ticks != 0 ? stat->start_ticks == record.start_ticks
                                              : runs_this_job(record.pid, record.run_dir);
    if (!same) return {JobState::ended, std::nullopt, "pid " + record.job_id + " now belongs to another process"};
    return {JobState::running, std::nullopt, ""};
  }

  void signal_job(const JobRecord& record, int sig) {
    if (check(record).state != JobState::running) return;
    // The child made itself a process-group leader: signal the group (mpirun and its ranks).
    if (::kill(-static_cast<pid_t>(record.pid), sig) != 0) ::kill(static_cast<pid_t>(record.pid), sig);
  }

 public:
  void wait_for_change(std::chrono::duration<double> timeout) override {
    std::vector<pollfd> fds;
    std::vector<pid_t> pids;
    for (const auto& [pid, fd] : exit_watch_) {
      fds.push_back({fd, POLLIN, 0});
      pids.push_back(pid);
    }
    if (fds.empty()) {
      std::this_thread::sleep_for(timeout);
      return;
    }
    const int ms = static_cast<int>(std::ceil(std::chrono::duration<double, std::milli>(timeout).count()));
    if (::poll(fds.data(), fds.size(), ms) <= 0) return;
    // An exited child's pidfd stays readable; forget it so the next wait waits for the others.
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents == 0) continue;
      ::close(fds[k].fd);
      exit_watch_.erase(pids[k]);
    }
  }

  ~LocalLauncher() override {
    for (const auto& [pid, fd] : exit_watch_) ::close(fd);
  }

 private:
  // What submit and find_unrecorded both know of a job: who runs it, where, and its log.
  JobRecord record_of(long pid, const JobRequest& request, const fs::path& log_path) const {
    JobRecord record;
    record.launcher = name();
    record.job_id = std::to_string(pid);
    record.host = host_;
    record.boot_id = boot_id_;
    record.pid = pid;
    record.ranks = request.ranks;
    record.run_dir = request.run_dir;
    record.log_path = log_path;
    return record;
  }

  LauncherConfig config_;
  std::map<pid_t, int> exit_watch_;  // pidfds of running children
  std::string host_;
  std::string boot_id_;
  std::map<pid_t, std::optional<int>> children_;  // started here: pid → wait status once reaped (-1: lost)
  std::map<std::string, int> tracked_;            // jobs believed alive: job id → cores
};

}  // namespace

std::unique_ptr<Launcher> make_local_launcher(const LauncherConfig& config) {
  return std::make_unique<LocalLauncher>(config);
}

}  // namespace deflect::campaign
