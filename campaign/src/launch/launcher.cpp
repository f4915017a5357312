// What every launcher shares: the job record's JSON form, the solver command line, the factory.
#include "deflect/campaign/launcher.hpp"

#include <unistd.h>

#include <thread>

#include <stdexcept>
#include <string_view>

namespace deflect::campaign {

const char* to_string(JobState state) {
  switch (state) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::ended: return "ended";
  }
  return "unknown";
}

nlohmann::json JobRecord::to_json() const {
  return {{"launcher", launcher},     {"job_id", job_id},
          {"host", host},             {"boot_id", boot_id},
          {"pid", pid},               {"start_ticks", start_ticks},
          {"submitted_unix_s", submitted_unix_s}, {"ranks", ranks},
          {"run_dir", run_dir.string()}, {"log_path", log_path.string()}};
}

JobRecord JobRecord::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("job record: expected a JSON object, got " + j.dump());
  JobRecord r;
  try {
    r.launcher = j.at("launcher").get<std::string>();
    r.job_id = j.value("job_id", std::string());
    r.host = j.value("host", std::string());
    r.boot_id = j.value("boot_id", std::string());
    r.pid = j.value("pid", std::int64_t{0});
    r.start_ticks = j.value("start_ticks", std::int64_t{0});
    r.submitted_unix_s = j.value("submitted_unix_s", 0.0);
    r.ranks = j.value("ranks", 1);
    r.run_dir = j.value("run_dir", std::string());
    r.log_path = j.value("log_path", std::string());
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("job record: ") + e.what());
  }
  return r;
}

std::string self_executable() {
  std::string buffer(4096, '\0');
  const ssize_t n = ::readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (n <= 0) throw std::runtime_error("cannot read /proc/self/exe to find the deflect executable");
  buffer.resize(static_cast<std::size_t>(n));
  // Rebuilt while the campaign runs: the kernel names the old file "<path> (deleted)"; the path now
  // holds the new binary, which is what the user meant to run.
  constexpr std::string_view deleted = " (deleted)";
  if (buffer.size() > deleted.size() && buffer.ends_with(deleted)) {
    const std::string rebuilt = buffer.substr(0, buffer.size() - deleted.size());
    if (::access(rebuilt.c_str(), X_OK) == 0) return rebuilt;
  }
  return buffer;
}

std::vector<std::string> SolverCommand::solver_argv(const JobRequest& request) const {
  std::vector<std::string> argv = command.empty() ? std::vector<std::string>{self_executable(), "solve"} : command;
  argv.push_back((request.run_dir / "run.json").string());
  argv.push_back("--out");
  argv.push_back(request.run_dir.string());
  if (request.restart) argv.push_back("--restart");
  return argv;
}

std::vector<std::string> SolverCommand::argv_for(const JobRequest& request) const {
  std::vector<std::string> argv;
  if (request.ranks > 1) {
    for (const auto& word : mpi_prefix) argv.push_back(word == "{ranks}" ? std::to_string(request.ranks) : word);
  }
  for (auto& word : solver_argv(request)) argv.push_back(std::move(word));
  return argv;
}

void Launcher::wait_for_change(std::chrono::duration<double> timeout) { std::this_thread::sleep_for(timeout); }

std::vector<JobStatus> Launcher::poll_all(const std::vector<JobRecord>& records) {
  std::vector<JobStatus> out;
  out.reserve(records.size());
  for (const auto& record : records) out.push_back(poll(record));
  return out;
}

std::unique_ptr<Launcher> make_launcher(const LauncherConfig& config) {
  if (config.kind == "local") return make_local_launcher(config);
  if (config.kind == "inprocess") return make_inprocess_launcher(1);
  if (config.kind == "slurm") return make_slurm_launcher(config);
  throw std::invalid_argument("unknown launcher '" + config.kind + "' (expected inprocess, local or slurm)");
}

}  // namespace deflect::campaign
