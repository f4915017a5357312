// Progress output of `deflect campaign run` (campaign_progress.hpp).
#include "deflect/campaign/campaign_progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>

namespace deflect::campaign {

namespace {

std::string utc_now_iso8601() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char buffer[96];
  std::snprintf(buffer, sizeof(buffer), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900, utc.tm_mon + 1,
                utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec, static_cast<int>(millis));
  return buffer;
}

bool is_terminal(std::ostream& out) {
  if (&out == &std::cerr) return ::isatty(STDERR_FILENO) == 1;
  if (&out == &std::cout) return ::isatty(STDOUT_FILENO) == 1;
  return false;
}

}  // namespace

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof(buffer), "%ldh %02ldm", s / 3600, (s % 3600) / 60);
  } else if (s >= 60) {
    std::snprintf(buffer, sizeof(buffer), "%ldm %02lds", s / 60, s % 60);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%lds", s);
  }
  return buffer;
}

ProgressReporter::ProgressReporter(LogStyle style, std::ostream& out) : style_(style), out_(out) {
  if (style_ == LogStyle::automatic) style_ = is_terminal(out_) ? LogStyle::live : LogStyle::structured;
}

ProgressReporter::~ProgressReporter() {
  if (live_line_shown_) out_ << "\n" << std::flush;
}

void ProgressReporter::clear_live_line() {
  if (live_line_shown_) out_ << "\r\033[2K";
  live_line_shown_ = false;
}

void ProgressReporter::event(const std::string& name, const nlohmann::json& fields, const std::string& text) {
  switch (style_) {
    case LogStyle::quiet: return;
    case LogStyle::live:
      clear_live_line();
      out_ << text << "\n";
      if (!last_line_.empty()) {
        out_ << last_line_ << std::flush;
        live_line_shown_ = true;
      }
      return;
    default: {
      nlohmann::json line = {{"time", utc_now_iso8601()}, {"event", name}};
      for (const auto& [key, value] : fields.items()) line[key] = value;
      out_ << line.dump() << "\n" << std::flush;
    }
  }
}

void ProgressReporter::update(const ProgressCounts& c) {
  if (style_ == LogStyle::quiet) return;
  std::ostringstream line;
  line << "scan " << c.scan << "/" << c.scans_total << " (" << c.phase << ") | done "
       << c.finished + c.stopped_early << " (" << c.stopped_early << " stopped early) | running "
       << c.running + c.submitted << " | queued " << c.planned << " | failed " << c.failed << " | hits "
       << c.successes << (c.undecided > 0 ? " (+" + std::to_string(c.undecided) + " undecided)" : std::string())
       << " | ETA " << format_duration(c.eta_s);
  const std::string text = line.str();
  if (style_ == LogStyle::live) {
    if (text == last_line_ && live_line_shown_) return;
    clear_live_line();
    out_ << text << std::flush;
    live_line_shown_ = true;
    last_line_ = text;
    return;
  }
  // Structured: only when something changed, and at most every few seconds unless it did.
  const auto now = std::chrono::steady_clock::now();
  if (text == last_line_ && now - last_structured_ < std::chrono::seconds(60)) return;
  last_line_ = text;
  last_structured_ = now;
  event("progress",
        {{"scan", c.scan}, {"scans_total", c.scans_total}, {"phase", c.phase}, {"planned", c.planned},
         {"submitted", c.submitted}, {"running", c.running}, {"finished", c.finished},
         {"stopped_early", c.stopped_early}, {"failed", c.failed}, {"successes", c.successes},
         {"undecided", c.undecided},
         {"eta_s", c.eta_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(c.eta_s)}},
        text);
}

}  // namespace deflect::campaign
