// Running the Slurm client commands (sbatch, squeue, scontrol, scancel) as child processes, without a
// shell, capturing their output. A timeout guards the campaign against a client that hangs on an
// unreachable controller (Slurm's clients retry for MessageTimeout and more).
#include "deflect/campaign/launch_slurm.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

extern char** environ;

namespace deflect::campaign::detail {

namespace {

struct Pipe {
  int read_end = -1, write_end = -1;
  bool open() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return false;
    read_end = fds[0];
    write_end = fds[1];
    return true;
  }
  void close_all() {
    if (read_end >= 0) ::close(read_end);
    if (write_end >= 0) ::close(write_end);
    read_end = write_end = -1;
  }
};

}  // namespace

bool is_mpi_runtime_variable(const std::string& entry) {
  const auto starts = [&](const char* prefix) { return entry.rfind(prefix, 0) == 0; };
  if (starts("OMPI_ALLOW_RUN_AS_ROOT")) return false;  // a user's choice, needed by jobs run as root
  // What MPI_Init leaves in the environment of a singleton or an mpirun rank: the address of its
  // PMIx server and its job identity. A child inheriting them tries to join that job instead of
  // starting its own (Open MPI: "orte_ess_init failed"), and the parent's MPI_Finalize then hangs.
  for (const char* prefix : {"PMIX_", "PMI_", "ORTE_", "PRTE_", "OMPI_COMM_WORLD_", "OMPI_UNIVERSE_SIZE", "OMPI_APP_CTX_",
                             "OMPI_NUM_APP_CTX", "OMPI_FIRST_RANKS", "OMPI_COMMAND", "OMPI_ARGV", "OMPI_FILE_LOCATION",
                             "OMPI_MCA_ess", "OMPI_MCA_orte_", "OMPI_MCA_pmix", "OMPI_MCA_initial_wdir", "OMPI_MCA_mpi_yield",
                             "OMPI_MCA_shmem_RUNTIME_QUERY_hint", "OMPI_MCA_ompi_command", "HYDRA_", "MPIR_"}) {
    if (starts(prefix)) return true;
  }
  return false;
}

std::vector<std::string> environment_without_mpi_runtime() {
  std::vector<std::string> out;
  for (char** e = environ; e && *e; ++e) {
    const std::string entry(*e);
    if (!is_mpi_runtime_variable(entry)) out.push_back(entry);
  }
  return out;
}

CommandResult run_command(const std::vector<std::string>& argv, double timeout_s) {
  CommandResult result;
  if (argv.empty()) {
    result.err = "empty command";
    return result;
  }
  Pipe out, err;
  if (!out.open() || !err.open()) {
    out.close_all();
    err.close_all();
    result.err = std::string("pipe: ") + std::strerror(errno);
    return result;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out.write_end, 1);
  posix_spawn_file_actions_adddup2(&actions, err.write_end, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto environment = environment_without_mpi_runtime();
  std::vector<char*> envp;
  for (const auto& entry : environment) envp.push_back(const_cast<char*>(entry.c_str()));
  envp.push_back(nullptr);
  pid_t pid = 0;
  const int spawn_error = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(out.write_end);
  ::close(err.write_end);
  out.write_end = err.write_end = -1;
  if (spawn_error != 0) {
    out.close_all();
    err.close_all();
    result.err = "cannot start " + argv[0] + ": " + std::strerror(spawn_error);
    return result;
  }

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out.read_end, POLLIN, 0}, {err.read_end, POLLIN, 0}};
  std::string* sinks[2] = {&result.out, &result.err};
  int open_streams = 2;
  char buffer[4096];
  while (open_streams > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      result.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    const int ready = ::poll(fds, 2, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno != EINTR) break;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[k].fd, buffer, sizeof buffer);
      if (n > 0) {
        sinks[k]->append(buffer, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        fds[k].fd = -1;  // poll ignores negative descriptors
        --open_streams;
      }
    }
  }
  out.close_all();
  err.close_all();
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (result.timed_out) {
    result.err += "\n(killed after " + std::to_string(timeout_s) + " s)";
    result.exit_code = -1;
  } else if (WIFEXITED(status)) {
    result.exit_code = WEXITSTATUS(status);
  } else {
    result.exit_code = -1;
    result.err += "\n(killed by signal " + std::to_string(WTERMSIG(status)) + ")";
  }
  return result;
}

}  // namespace deflect::campaign::detail
