// The Slurm launcher (see launch_slurm.hpp and docs/slurm.md): batch script per run, sbatch --parsable,
// one squeue per poll for all jobs, the run folder as the witness once Slurm has forgotten a job.
#include "deflect/campaign/launch_slurm.hpp"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace deflect::campaign {

namespace fs = std::filesystem;

namespace {

// How many job ids one squeue call carries: keeps the command line short on a big campaign.
constexpr std::size_t max_ids_per_squeue = 200;

std::vector<std::string> read_words(solver::ConfigSection& section, const std::string& key, bool options) {
  const auto& value = section.raw(key);
  if (value.is_null()) return {};
  const std::string expected = options ? "an array of option strings starting with '-', without newlines"
                                       : "an array of strings without newlines";
  if (!value.is_array()) section.fail(key, expected);
  std::vector<std::string> out;
  for (const auto& item : value) {
    if (!item.is_string()) section.fail(key, expected);
    const auto text = item.get<std::string>();
    if (text.find('\n') != std::string::npos || (options && (text.empty() || text[0] != '-'))) section.fail(key, expected);
    out.push_back(text);
  }
  return out;
}

bool safe_for_sbatch_line(const std::string& text) {
  // #SBATCH lines are split on blanks, and '%' in --output is a Slurm filename pattern.
  for (const char c : text) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '%' || c == '"' || c == '\'' || c == '\\') return false;
  }
  return true;
}

std::string job_name_for(const std::string& run_key) {
  std::string name = run_key.empty() ? std::string("deflect-run") : run_key;
  for (char& c : name) {
    const bool plain = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
    if (!plain) c = '_';
  }
  return name;
}

std::string first_line(const std::string& text) {
  const auto end = text.find_first_of("\r\n");
  return end == std::string::npos ? text : text.substr(0, end);
}

std::string trim(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  std::size_t start = 0;
  while (start < text.size() && std::isspace(static_cast<unsigned char>(text[start]))) ++start;
  return text.substr(start);
}

double now_unix_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::optional<double> modified_unix_s(const fs::path& path) {
  struct stat info{};
  if (::stat(path.c_str(), &info) != 0) return std::nullopt;
  return static_cast<double>(info.st_mtim.tv_sec) + 1e-9 * static_cast<double>(info.st_mtim.tv_nsec);
}

bool same_folder(const std::string& a, const fs::path& b) {
  std::error_code ec;
  const auto ca = fs::weakly_canonical(fs::path(a), ec);
  if (ec) return fs::path(a).lexically_normal() == b.lexically_normal();
  const auto cb = fs::weakly_canonical(b, ec);
  if (ec) return fs::path(a).lexically_normal() == b.lexically_normal();
  return ca == cb;
}

std::string join(const std::vector<std::string>& words, const std::string& separator) {
  std::string out;
  for (std::size_t k = 0; k < words.size(); ++k) out += (k ? separator : "") + words[k];
  return out;
}

// The status of a result.json written by this attempt (modified after its submission), if any.
std::optional<std::string> fresh_result_status(const JobRecord& record, double slack_s) {
  const auto path = record.run_dir / "result.json";
  const auto mtime = modified_unix_s(path);
  if (!mtime || *mtime < record.submitted_unix_s - slack_s) return std::nullopt;
  try {
    std::ifstream in(path);
    const auto result = nlohmann::json::parse(in);
    return result.value("status", std::string("unknown"));
  } catch (const std::exception&) {
    return std::string("unreadable");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------- config

SlurmSettings read_slurm_settings(solver::ConfigSection section) {
  SlurmSettings s;
  s.partition = section.text("partition", "");
  s.account = section.text("account", "");
  s.qos = section.text("qos", "");
  for (const auto* key : {"partition", "account", "qos"}) {
    const auto& value = key == std::string("partition") ? s.partition : key == std::string("account") ? s.account : s.qos;
    if (!safe_for_sbatch_line(value)) section.fail(key, "a Slurm name without blanks, quotes or '%'");
  }
  // 365 days: far beyond any cluster's MaxTime, but finite.
  s.time_limit_s = section.number("time_limit_s", 0.0, 0.0, 365.0 * 86400.0);
  s.cpus_per_task = static_cast<int>(section.integer("cpus_per_task", 1, 1, 4096));
  s.signal_before_limit_s = section.number("signal_before_limit_s", 0.0, 0.0, 65535.0);  // Slurm's sig_time limit
  s.sbatch_options = read_words(section, "sbatch_options", true);
  s.srun_options = read_words(section, "srun_options", true);
  s.setup = read_words(section, "setup", false);
  s.max_jobs = static_cast<int>(section.integer("max_jobs", 0, 0, 1'000'000));
  s.command_timeout_s = section.number("command_timeout_s", 120.0, 0.0, 3600.0, false);
  s.bin_dir = section.text("bin_dir", "");
  s.result_clock_slack_s = section.number("result_clock_slack_s", 2.0, 0.0, 3600.0);
  section.finish();
  return s;
}

SlurmSettings slurm_settings_from_json(const nlohmann::json& slurm, const std::string& file, const std::string& pointer) {
  return read_slurm_settings(solver::ConfigSection(slurm, file, pointer));
}

// ----------------------------------------------------------------------------------------- the script

std::string shell_quote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+@") ==
                           std::string::npos) {
    return word;
  }
  std::string out = "'";
  for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string slurm_time_limit(double seconds) {
  const long minutes = std::max(1L, static_cast<long>(std::ceil(seconds / 60.0)));
  const long days = minutes / 1440, hours = (minutes % 1440) / 60, rest = minutes % 60;
  char text[64];
  std::snprintf(text, sizeof text, "%ld-%02ld:%02ld:00", days, hours, rest);
  return text;
}

std::string slurm_batch_script(const SlurmSettings& s, const std::vector<std::string>& solver_argv,
                               const JobRequest& request) {
  const std::string dir = request.run_dir.string();
  if (!request.run_dir.is_absolute()) throw std::invalid_argument("slurm launcher: run folder must be absolute: " + dir);
  if (!safe_for_sbatch_line(dir)) {
    throw std::invalid_argument("slurm launcher: run folder '" + dir + "' holds a blank, quote, backslash or '%', "
                                "which #SBATCH lines cannot carry");
  }
  if (request.ranks < 1) throw std::invalid_argument("slurm launcher: ranks must be at least 1");
  const std::string stem = "slurm-a" + std::to_string(request.attempt);
  std::ostringstream out;
  out << "#!/bin/bash\n"
      << "# Written by deflect's Slurm launcher: run " << request.run_key << ", attempt " << request.attempt << ".\n"
      << "# `sbatch " << stem << ".sbatch` in this folder repeats the attempt by hand.\n"
      << "#SBATCH --job-name=" << job_name_for(request.run_key) << "\n"
      << "#SBATCH --ntasks=" << request.ranks << "\n"
      << "#SBATCH --cpus-per-task=" << s.cpus_per_task << "\n"
      << "#SBATCH --chdir=" << dir << "\n"
      << "#SBATCH --output=" << dir << "/" << stem << "-%j.log\n"
      // Retries are the campaign's: a requeued job would run behind its back.
      << "#SBATCH --no-requeue\n";
  if (!s.partition.empty()) out << "#SBATCH --partition=" << s.partition << "\n";
  if (!s.account.empty()) out << "#SBATCH --account=" << s.account << "\n";
  if (!s.qos.empty()) out << "#SBATCH --qos=" << s.qos << "\n";
  if (s.time_limit_s > 0) out << "#SBATCH --time=" << slurm_time_limit(s.time_limit_s) << "\n";
  if (s.signal_before_limit_s > 0) {
    out << "#SBATCH --signal=TERM@" << static_cast<long>(std::ceil(s.signal_before_limit_s)) << "\n";
  }
  for (const auto& option : s.sbatch_options) out << "#SBATCH " << option << "\n";
  out << "set -u\n";
  for (const auto& line : s.setup) out << line << "\n";
  // Each rank runs cpus_per_task OpenMP threads (deflect solve reads OMP_NUM_THREADS).
  out << "export OMP_NUM_THREADS=" << s.cpus_per_task << "\n";
  std::vector<std::string> srun = {"srun", "--ntasks=" + std::to_string(request.ranks),
                                   "--cpus-per-task=" + std::to_string(s.cpus_per_task)};
  srun.insert(srun.end(), s.srun_options.begin(), s.srun_options.end());
  srun.insert(srun.end(), solver_argv.begin(), solver_argv.end());
  std::vector<std::string> quoted;
  for (const auto& word : srun) quoted.push_back(shell_quote(word));
  out << join(quoted, " ") << "\n"
      << "status=$?\n"
      // The exit status outlives Slurm's memory of the job; written atomically.
      << "echo \"$status\" > " << stem << "-\"$SLURM_JOB_ID\".exit.tmp && mv -f " << stem << "-\"$SLURM_JOB_ID\".exit.tmp "
      << stem << "-\"$SLURM_JOB_ID\".exit\n"
      << "exit \"$status\"\n";
  return out.str();
}

// ------------------------------------------------------------------------------------------ squeue

std::map<std::string, SqueueEntry> parse_squeue(const std::string& text) {
  std::map<std::string, SqueueEntry> entries;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    SqueueEntry e;
    std::size_t from = 0;
    std::string* fields[3] = {&e.job_id, &e.state, &e.reason};
    bool complete = true;
    for (auto* field : fields) {
      const auto bar = line.find('|', from);
      if (bar == std::string::npos) {
        complete = false;
        break;
      }
      *field = trim(line.substr(from, bar - from));
      from = bar + 1;
    }
    if (!complete || e.job_id.empty()) continue;
    e.work_dir = trim(line.substr(from));  // last: a path may hold '|'
    entries[e.job_id] = e;
  }
  return entries;
}

JobState job_state_from_slurm(const std::string& slurm_state) {
  static const std::set<std::string> queued = {"PENDING",     "CONFIGURING", "REQUEUED",     "REQUEUE_HOLD",
                                               "REQUEUE_FED", "RESV_DEL_HOLD", "POWER_UP_NODE"};
  static const std::set<std::string> ended = {"COMPLETED", "FAILED",   "CANCELLED",     "TIMEOUT",
                                              "NODE_FAIL", "PREEMPTED", "BOOT_FAIL",    "DEADLINE",
                                              "OUT_OF_MEMORY", "SPECIAL_EXIT", "REVOKED"};
  const auto word = first_line(slurm_state).substr(0, slurm_state.find(' '));  // "CANCELLED by 0" → CANCELLED
  if (queued.count(word)) return JobState::queued;
  if (ended.count(word)) return JobState::ended;
  // RUNNING, COMPLETING (processes still exiting), SUSPENDED, STOPPED, SIGNALING, STAGE_OUT, RESIZING, ...
  return JobState::running;
}

// ---------------------------------------------------------------------------------------- launcher

SlurmLauncher::SlurmLauncher(SlurmSettings settings, SolverCommand solver, int default_ranks)
    : settings_(std::move(settings)), solver_(std::move(solver)), default_ranks_(std::max(1, default_ranks)) {}

std::string SlurmLauncher::tool(const std::string& name) const {
  return settings_.bin_dir.empty() ? name : (fs::path(settings_.bin_dir) / name).string();
}

detail::CommandResult SlurmLauncher::call(std::vector<std::string> argv) const {
  argv[0] = tool(argv[0]);
  return detail::run_command(argv, settings_.command_timeout_s);
}

std::string SlurmLauncher::cluster_name() {
  if (!cluster_.empty()) return cluster_;
  const auto config = call({"scontrol", "show", "config"});
  std::istringstream lines(config.out);
  std::string line;
  while (std::getline(lines, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos && trim(line.substr(0, eq)) == "ClusterName") cluster_ = trim(line.substr(eq + 1));
  }
  return cluster_;
}

bool SlurmLauncher::can_submit(int /*ranks*/) const {
  // Slurm owns the cores; the only limit here is how many jobs the campaign keeps in the queue.
  return settings_.max_jobs == 0 || active_.size() < static_cast<std::size_t>(settings_.max_jobs);
}

JobRecord SlurmLauncher::submit(const JobRequest& original) {
  JobRequest request = original;
  if (request.ranks < 1) request.ranks = default_ranks_;
  std::error_code ec;
  request.run_dir = fs::absolute(request.run_dir, ec).lexically_normal();
  if (!fs::is_regular_file(request.run_dir / "run.json")) {
    throw std::runtime_error("slurm launcher: no run.json in " + request.run_dir.string());
  }
  const auto script = slurm_batch_script(settings_, solver_.solver_argv(request), request);
  const auto stem = "slurm-a" + std::to_string(request.attempt);
  const auto script_path = request.run_dir / (stem + ".sbatch");
  {
    std::ofstream out(script_path.string() + ".tmp");
    out << script;
    if (!out.flush()) throw std::runtime_error("slurm launcher: cannot write " + script_path.string());
  }
  fs::rename(script_path.string() + ".tmp", script_path);

  JobRecord record;
  record.launcher = name();
  record.submitted_unix_s = now_unix_s();  // before sbatch: a result.json older than this is not ours
  const auto submitted = call({"sbatch", "--parsable", script_path.string()});
  // --parsable prints "<id>" or "<id>;<cluster>".
  const auto line = trim(first_line(submitted.out));
  const auto id = line.substr(0, line.find(';'));
  if (submitted.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789_") != std::string::npos) {
    throw std::runtime_error("slurm launcher: sbatch " + script_path.string() + " failed (exit " +
                             std::to_string(submitted.exit_code) + "): " + trim(submitted.err + " " + submitted.out));
  }
  record.job_id = id;
  record.host = cluster_name();
  record.ranks = request.ranks;
  record.run_dir = request.run_dir;
  record.log_path = request.run_dir / (stem + "-" + id + ".log");
  active_.insert(id);
  return record;
}

std::optional<std::map<std::string, SqueueEntry>> SlurmLauncher::query(const std::vector<std::string>& ids) const {
  std::map<std::string, SqueueEntry> all;
  for (std::size_t begin = 0; begin < ids.size(); begin += max_ids_per_squeue) {
    const std::vector<std::string> chunk(ids.begin() + static_cast<long>(begin),
                                         ids.begin() + static_cast<long>(std::min(ids.size(), begin + max_ids_per_squeue)));
    const auto answer = call({"squeue", "--noheader", "--states=all", "--jobs=" + join(chunk, ","),
                              "--format=%i|%T|%r|%Z"});
    if (answer.exit_code != 0) {
      // squeue fails this way when every id asked for is unknown: that is an answer, not a failure.
      if (answer.err.find("Invalid job id") != std::string::npos) continue;
      return std::nullopt;
    }
    all.merge(parse_squeue(answer.out));
  }
  return all;
}

JobStatus SlurmLauncher::judge_known(const JobRecord& record, const SqueueEntry& entry) const {
  JobStatus status;
  status.state = job_state_from_slurm(entry.state);
  status.detail = "Slurm: " + entry.state;
  if (!entry.reason.empty() && entry.reason != "None") status.detail += " (" + entry.reason + ")";
  if (status.state != JobState::ended) return status;
  // scontrol keeps the exit code of a finished job as long as squeue lists it ("ExitCode=3:0").
  const auto shown = call({"scontrol", "--oneliner", "show", "job", record.job_id});
  const auto at = shown.out.find("ExitCode=");
  if (shown.exit_code == 0 && at != std::string::npos) {
    const auto text = shown.out.substr(at + 9, shown.out.find_first_of(" \n", at) - at - 9);
    try {
      status.exit_code = std::stoi(text.substr(0, text.find(':')));
      status.detail += ", exit code " + text;
    } catch (const std::exception&) {
    }
  }
  return status;
}

JobStatus SlurmLauncher::judge_forgotten(const JobRecord& record, const std::string& why) const {
  JobStatus status;
  status.state = JobState::ended;
  if (const auto result = fresh_result_status(record, settings_.result_clock_slack_s)) {
    status.exit_code = (*result == "finished" || *result == "stopped") ? 0 : 3;
    status.detail = why + "; result.json says " + *result;
    return status;
  }
  auto exit_path = record.log_path;
  exit_path.replace_extension(".exit");
  if (std::ifstream in(exit_path); in) {
    int code = -1;
    if (in >> code) {
      status.exit_code = code;
      status.detail = why + "; the batch script exited " + std::to_string(code) + " without a result.json";
      return status;
    }
  }
  status.detail = why + " and the run left no result.json: lost";
  return status;
}

std::vector<JobStatus> SlurmLauncher::poll_all(const std::vector<JobRecord>& records) {
  std::vector<std::string> ids;
  for (const auto& r : records) {
    if (r.launcher == name() && !r.job_id.empty()) ids.push_back(r.job_id);
  }
  const auto known = ids.empty() ? std::optional<std::map<std::string, SqueueEntry>>{std::map<std::string, SqueueEntry>{}}
                                 : query(ids);
  const std::string cluster = known ? cluster_name() : cluster_;
  std::vector<JobStatus> out;
  out.reserve(records.size());
  for (const auto& r : records) {
    JobStatus status;
    if (r.launcher != name() || r.job_id.empty()) {
      status.state = JobState::ended;
      status.detail = "not a Slurm job record (launcher '" + r.launcher + "')";
    } else if (!r.host.empty() && !cluster.empty() && r.host != cluster) {
      status.state = JobState::ended;
      status.detail = "job " + r.job_id + " belongs to Slurm cluster '" + r.host + "', this is '" + cluster + "'";
    } else if (!known) {
      // The controller did not answer: the job may well be alive. Only the run folder can say it ended.
      if (fresh_result_status(r, settings_.result_clock_slack_s)) {
        status = judge_forgotten(r, "squeue failed");
      } else {
        status.state = JobState::running;
        status.detail = "squeue failed; job " + r.job_id + " assumed alive";
      }
    } else if (const auto it = known->find(r.job_id); it != known->end() && same_folder(it->second.work_dir, r.run_dir)) {
      status = judge_known(r, it->second);
    } else if (it != known->end()) {
      // The id was handed out again (controller state lost): the job we submitted is gone.
      status = judge_forgotten(r, "Slurm job " + r.job_id + " now belongs to another folder (" + it->second.work_dir + ")");
    } else {
      status = judge_forgotten(r, "Slurm no longer knows job " + r.job_id);
    }
    if (status.state == JobState::ended) {
      active_.erase(r.job_id);
    } else if (r.launcher == name()) {
      active_.insert(r.job_id);  // a resumed campaign counts the jobs it finds against max_jobs
    }
    out.push_back(std::move(status));
  }
  return out;
}

JobStatus SlurmLauncher::poll(const JobRecord& record) { return poll_all({record}).front(); }

void SlurmLauncher::stop(const JobRecord& record) {
  if (record.launcher != name() || record.job_id.empty()) return;
  const auto known = query({record.job_id});
  JobState state = JobState::running;
  if (known) {
    const auto it = known->find(record.job_id);
    if (it == known->end() || !same_folder(it->second.work_dir, record.run_dir)) return;  // gone already
    state = job_state_from_slurm(it->second.state);
  }
  if (state == JobState::ended) return;
  // A pending job has nothing to checkpoint, and `scancel --signal` would block until it starts.
  // A running one gets SIGTERM in its steps (not the batch shell), so the solver checkpoints and exits 0.
  const auto answer = state == JobState::queued ? call({"scancel", record.job_id})
                                                : call({"scancel", "--signal=TERM", record.job_id});
  if (answer.exit_code != 0 && answer.err.find("Invalid job id") == std::string::npos &&
      answer.err.find("already completing or completed") == std::string::npos) {
    throw std::runtime_error("slurm launcher: scancel of job " + record.job_id + " failed: " + trim(answer.err));
  }
}

void SlurmLauncher::kill(const JobRecord& record) {
  if (record.launcher != name() || record.job_id.empty()) return;
  call({"scancel", record.job_id});
  active_.erase(record.job_id);
}

std::unique_ptr<Launcher> make_slurm_launcher(const LauncherConfig& config) {
  auto settings = slurm_settings_from_json(config.slurm);
  // launcher.threads_per_rank is the default of slurm.cpus_per_task (an explicit value wins).
  if (!config.slurm.contains("cpus_per_task")) settings.cpus_per_task = config.threads_per_rank;
  return std::make_unique<SlurmLauncher>(std::move(settings), config.solver, config.ranks_per_run);
}

}  // namespace deflect::campaign
