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
