#pragma once
// Internal to the run layer: the files of a run folder that are not HDF5 (run.json, result.json) and the
// progress line.
#include <nlohmann/json.hpp>

#include <chrono>
#include <string>

namespace deflect::solver::run {

/// Writes `<path>.writing`, fsyncs it, renames it onto `path` and fsyncs the folder: the file is whole or
/// absent, also after a crash or power loss. Throws std::runtime_error naming the file.
void write_json_atomically(const std::string& path, const nlohmann::json& value);

/// "\r t = ... / ... s  dt = ...  step ...  ... steps/s  ETA ..." on stderr, at most twice a second, only
/// when enabled and stderr is a terminal.
class ProgressLine {
 public:
  ProgressLine(bool enabled, double t_end_s);
  void update(double time_s, double dt_s, long step);
  void finish();

 private:
  bool enabled_;
  double t_end_s_;
  std::chrono::steady_clock::time_point start_, last_print_;
  double start_time_s_ = -1.0;
  long start_step_ = 0;
  bool printed_ = false;
};

}  // namespace deflect::solver::run

namespace deflect::solver::run {

/// Before a run touches `run_dir`: throws ConfigError naming the first file there that the run would
/// delete or overwrite although deflect did not write it (a fresh run clears checkpoint/, snapshots/,
/// history.h5(.csv) and result.json; a restart only result.json; both rewrite run.json). deflect's files
/// are recognised by name and, where cheap, content (HDF5 signature, the history's CSV header, a JSON
/// object). The spec itself may be run_dir/run.json. Nothing is changed.
void check_run_folder_is_ours(const std::string& run_dir, const std::string& spec_path, bool restart);

}  // namespace deflect::solver::run
