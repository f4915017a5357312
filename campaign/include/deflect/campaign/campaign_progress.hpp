#pragma once
// What `deflect campaign run` tells its user: on a terminal one live line (runs done / running /
// failed, successes, ETA) with notable events printed above it; otherwise one JSON object per line
// ({"time": ISO 8601 UTC, "event": ..., ...}) that log collectors and `jq` read.
#include "deflect/campaign/campaign.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <iosfwd>
#include <string>

namespace deflect::campaign {

struct ProgressCounts {
  int scan = 0;           // 1-based number of the scan in progress
  int scans_total = 0;
  std::string phase;
  int planned = 0, submitted = 0, running = 0, finished = 0, stopped_early = 0, failed = 0;
  int successes = 0;      // the one success rule (outcome.hpp)
  int undecided = 0;      // finished, ΔV∞ not trustworthy
  double eta_s = -1.0;    // < 0: unknown
};

class ProgressReporter {
 public:
  ProgressReporter(LogStyle style, std::ostream& out);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  /// A notable event (run submitted / ended / stopped, scan planned, ...).
  void event(const std::string& name, const nlohmann::json& fields, const std::string& text);
  /// The counts of this pass: redraws the live line, or logs them when they changed (structured).
  void update(const ProgressCounts& counts);
  [[nodiscard]] LogStyle style() const { return style_; }

 private:
  void clear_live_line();
  LogStyle style_;
  std::ostream& out_;
  std::string last_line_;
  std::chrono::steady_clock::time_point last_structured_;
  bool live_line_shown_ = false;
};

/// "1h 02m", "3m 20s", "45s".
[[nodiscard]] std::string format_duration(double seconds);

}  // namespace deflect::campaign
