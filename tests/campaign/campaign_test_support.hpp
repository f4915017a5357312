#pragma once
// Shared pieces of the campaign tests: a campaign config over the model solver (a TEST DOUBLE of
// `deflect solve`, tests/campaign/model_solver), temporary folders, running the deflect binary,
// and a comparable digest of a campaign database.
#include "deflect/db/store.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace deflect::test {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed by the destructor.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device seed;
    path_ = fs::temp_directory_path() / ("deflect-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(seed()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    if (!std::getenv("DEFLECT_KEEP_TEST_DIRS")) fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline void write_json(const fs::path& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
}

inline nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

/// The model: ΔV∞ = −0.03 + 0.004 log10(Y_s0/1e3) + 0.0005 log10(Y_d0/10) + 1e-10 P_min − 0.02 (φ − 0.1) [m/s],
/// so over the search box ΔV∞ ∈ [−0.0381, −0.016] m/s and the target −0.02 ± 0.001 m/s is a slab.
inline nlohmann::json model_section(double seconds_per_row = 0.003) {
  return {{"offset_m_s", -0.03},
          {"terms",
           {{{"pointer", "/target/material/strength/Y_s0_Pa"}, {"weight_m_s", 0.004}, {"log10", true}, {"reference", 1e3}},
            {{"pointer", "/target/material/strength/Y_d0_Pa"}, {"weight_m_s", 0.0005}, {"log10", true}, {"reference", 10.0}},
            {{"pointer", "/target/material/damage/P_min_Pa"}, {"weight_m_s", 1e-10}, {"log10", false}, {"reference", 0.0}},
            {{"pointer", "/target/material/porosity/porosity"}, {"weight_m_s", -0.02}, {"log10", false}, {"reference", 0.1}}}},
          {"tau_s", 0.1},
          {"noise_m_s", 2e-5},
          {"seconds_per_row", seconds_per_row},
          {"checkpoint_every_rows", 5}};
}

inline nlohmann::json model_axes(double porosity_max = 0.5) {
  return {{"Y_s0_Pa", {{"min", 1e3}, {"max", 1e6}, {"scale", "log"}}},
          {"Y_d0_Pa", {{"min", 1e1}, {"max", 1e5}, {"scale", "log"}}},
          {"neg_P_min_Pa", {{"min", 1e1}, {"max", 1e6}, {"scale", "log"}}},
          {"porosity", {{"min", 0.1}, {"max", porosity_max}, {"scale", "linear"}}}};
}

/// A run spec with a campaign section: two phases (a wide one opening with a random scan, a
/// narrower one), early stop on, the local launcher running the model solver executable.
inline nlohmann::json model_campaign_document(const std::string& model_solver_path) {
  nlohmann::json doc = {
      {"description", "campaign test over the model solver (test double)"},
      {"target",
       {{"material",
         {{"strength", {{"Y_s0_Pa", 1e4}, {"Y_d0_Pa", 1e2}}},
          {"damage", {{"P_min_Pa", -1e3}}},
          {"porosity", {{"porosity", 0.2}}}}}}},
      {"controls", {{"t_end_s", 1.0}, {"history_interval_s", 0.02}}},
      {"model", model_section()}};
  doc["campaign"] = {
      {"name", "model-test"},
      {"seed", 20221001},
      {"target", {{"delta_v_m_s", -0.02}, {"tolerance_m_s", 0.001}}},
      {"bindings",
       {{{"axis", "Y_s0_Pa"}, {"pointer", "/target/material/strength/Y_s0_Pa"}},
        {{"axis", "Y_d0_Pa"}, {"pointer", "/target/material/strength/Y_d0_Pa"}},
        {{"axis", "neg_P_min_Pa"}, {"pointer", "/target/material/damage/P_min_Pa"}, {"transform", "negate"}},
        {{"axis", "porosity"}, {"pointer", "/target/material/porosity/porosity"}}}},
      {"phases",
       {{{"name", "wide"},
         {"axes", model_axes()},
         {"constraints", {"Y_d0_Pa < Y_s0_Pa"}},
         {"scans", 3},
         {"first_scan_runs", 10},
         {"batch", {{"min", 3}, {"max", 5}}},
         {"candidates", 2000}},
        {{"name", "narrow"},
         {"axes", model_axes(0.3)},
         {"constraints", {"Y_d0_Pa < Y_s0_Pa"}},
         {"scans", 2},
         {"batch", {{"min", 3}, {"max", 4}}},
         {"candidates", 2000}}}},
      {"early_stop", {{"margin_sigma", 3.0}, {"min_simulated_time_s", 0.2}, {"check_every_rows", 5}, {"min_rows", 10}}},
      {"max_attempts", 3},
      {"poll_interval_s", 0.02},
      {"launcher", {{"kind", "local"}, {"cores", 2}, {"command", {model_solver_path}}}}};
  return doc;
}

/// What must agree between an interrupted and an uninterrupted campaign: per scan its seed, kind
/// and candidate count; per run its scan, exact parameters, state, and the ΔV∞ the surrogate
/// learns (the deciding prefix's for runs stopped early).
struct CampaignDigest {
  std::vector<std::string> scans;
  std::vector<std::string> runs;
  int total_attempts = 0;
};

inline std::string exact(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

inline CampaignDigest digest(const fs::path& db_path) {
  auto store = db::Store::open(db_path.string(), {.read_only = true});
  const auto campaign = store.only_campaign();
  CampaignDigest d;
  for (const auto& scan : store.scans(campaign.id)) {
    d.scans.push_back(std::to_string(scan.index) + " seed " + std::to_string(scan.seed) + " " + scan.kind + " candidates " +
                      std::to_string(scan.candidate_count));
  }
  std::map<std::int64_t, int> scan_index;
  for (const auto& scan : store.scans(campaign.id)) scan_index[scan.id] = scan.index;
  for (const auto& run : store.runs(campaign.id)) {
    std::string line = "run " + std::to_string(run.id) + " scan " + std::to_string(scan_index[run.scan_id]) + " " +
                       db::to_string(run.state);
    for (const auto& [name, value] : run.parameters) line += " " + name + "=" + exact(value);
    if (const auto metrics = store.metrics(run.id); metrics && metrics->delta_v_inf_m_s) {
      line += " dv_inf=" + exact(*metrics->delta_v_inf_m_s);
    }
    d.runs.push_back(line);
    d.total_attempts += run.attempt;
  }
  return d;
}

struct ProcessResult {
  int exit_code = -1;       // -1: killed by a signal
  int signal = 0;
  std::string output;       // stdout + stderr
};

/// How much slower than a release build the code under test runs: DEFLECT_TEST_TIME_SCALE (default
/// 1; scripts/asan.sh sets 10 for the sanitizer build). Only safety timeouts are scaled, never a
/// bound that a test asserts.
inline double test_time_scale() {
  const char* text = std::getenv("DEFLECT_TEST_TIME_SCALE");
  const double scale = text ? std::atof(text) : 1.0;
  return scale >= 1.0 ? scale : 1.0;
}

/// Runs argv (with extra environment entries) to its end, or kills it with SIGKILL after kill_after_s
/// (< 0: never) or after timeout_s × test_time_scale(), a safety net for a campaign that hangs.
/// Output goes to output_path and is read back.
inline ProcessResult run_process(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                                 const fs::path& output_path, double kill_after_s = -1.0, double timeout_s = 120.0) {
  std::vector<std::string> args = argv;
  std::vector<char*> c_args;
  for (auto& a : args) c_args.push_back(a.data());
  c_args.push_back(nullptr);
  std::vector<std::string> envs = env;
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (auto& e : envs) ::putenv(e.data());
    const int fd = ::open(output_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(c_args[0], c_args.data());
    ::_exit(127);
  }
  const auto start = std::chrono::steady_clock::now();
  ProcessResult result;
  int status = 0;
  while (true) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if ((kill_after_s >= 0 && elapsed >= kill_after_s) || elapsed > timeout_s * test_time_scale()) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  std::ifstream in(output_path);
  result.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return result;
}

}  // namespace deflect::test
