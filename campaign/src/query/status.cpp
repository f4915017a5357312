// `deflect campaign status` (docs/query.md, "status").
#include "deflect/campaign/status.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>

namespace deflect::campaign {

void StateCounts::add(const QueryRow& row) {
  switch (row.run.state) {
    case db::RunState::planned: ++planned; break;
    case db::RunState::submitted: ++submitted; break;
    case db::RunState::running: ++running; break;
    case db::RunState::finished: ++finished; break;
    case db::RunState::stopped_early: ++stopped_early; break;
    case db::RunState::failed: ++failed; break;
  }
  if (row.success) ++successes;
  if (row.verdict == "undecided") ++undecided;
}

namespace {

double now_s() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

std::optional<double> run_wall_s(const db::RunRecord& run) {
  if (run.wall_time_s) return run.wall_time_s;
  if (run.ended_at_unix_s && run.started_at_unix_s) return *run.ended_at_unix_s - *run.started_at_unix_s;
  if (run.ended_at_unix_s && run.submitted_at_unix_s) return *run.ended_at_unix_s - *run.submitted_at_unix_s;
  return std::nullopt;
}

std::string duration_text(std::optional<double> seconds) {
  if (!seconds) return "-";
  char buffer[32];
  const double s = *seconds;
  if (s < 90)
    std::snprintf(buffer, sizeof buffer, "%.0f s", s);
  else if (s < 5400)
    std::snprintf(buffer, sizeof buffer, "%.1f min", s / 60);
  else
    std::snprintf(buffer, sizeof buffer, "%.1f h", s / 3600);
  return buffer;
}

}  // namespace

CampaignStatus campaign_status(const db::Store& store, const std::string& campaign_name) {
  const auto campaign = select_campaign(store, campaign_name);
  CampaignStatus status;
  status.campaign = campaign.name;
  status.target_delta_v_m_s = campaign.target_delta_v_m_s;
  status.target_tolerance_m_s = campaign.target_tolerance_m_s;
  status.writer = store.writer_lock();
  status.now_unix_s = now_s();

  std::map<std::int64_t, std::string> phase_names;
  for (const auto& phase : store.phases(campaign.id)) {
    phase_names[phase.id] = phase.name;
    status.budget_runs += phase.planned_runs;
  }
  std::map<std::int64_t, std::size_t> scan_slot;
  for (const auto& scan : store.scans(campaign.id)) {
    scan_slot[scan.id] = status.scans.size();
    status.scans.push_back({scan.index, phase_names[scan.phase_id], scan.kind, {}, std::nullopt});
  }
  double wall_sum = 0.0;
  int wall_count = 0;
  for (const auto& row : load_rows(store, campaign)) {
    status.totals.add(row);
    if (const auto it = scan_slot.find(row.run.scan_id); it != scan_slot.end()) status.scans[it->second].counts.add(row);
    const bool ended = row.run.state == db::RunState::finished || row.run.state == db::RunState::stopped_early ||
                       row.run.state == db::RunState::failed;
    if (const auto wall = run_wall_s(row.run); ended && wall && *wall >= 0) {
      wall_sum += *wall;
      ++wall_count;
    }
  }
  if (wall_count > 0) status.mean_run_wall_s = wall_sum / wall_count;
  // Cores a run occupies, from the stored config's launcher (defaults as the config reader's).
  const auto launcher = campaign.config.value("campaign", nlohmann::json::object()).value("launcher", nlohmann::json::object());
  if (launcher.is_object())
    status.cores_per_run = std::max(1, launcher.value("ranks_per_run", 1)) * std::max(1, launcher.value("threads_per_rank", 1));
  status.measured_runs = wall_count;
  status.measured_core_h = wall_sum * status.cores_per_run / 3600.0;
  if (wall_count > 0 && status.budget_runs > 0)
    status.expected_core_h = status.budget_runs * status.measured_core_h / wall_count;
  const double concurrency = std::max(1, status.totals.running);
  if (status.mean_run_wall_s) {
    for (auto& scan : status.scans)
      if (scan.counts.open() > 0) scan.eta_s = std::ceil(scan.counts.open() / concurrency) * *status.mean_run_wall_s;
    const int unplanned = std::max(0, status.budget_runs - status.totals.total());
    const int left = status.totals.open() + unplanned;
    if (left > 0) status.eta_s = std::ceil(left / concurrency) * *status.mean_run_wall_s;
  }
  return status;
}

void write_status(std::ostream& out, const CampaignStatus& status, OutputFormat format) {
  const auto counts_json = [](const StateCounts& c) {
    return nlohmann::ordered_json{{"planned", c.planned},       {"submitted", c.submitted},
                                  {"running", c.running},       {"finished", c.finished},
                                  {"stopped_early", c.stopped_early}, {"failed", c.failed},
                                  {"successes", c.successes},   {"undecided", c.undecided}};
  };
  const auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  if (format == OutputFormat::json) {
    nlohmann::ordered_json doc;
    doc["campaign"] = status.campaign;
    doc["target_delta_v_m_s"] = opt(status.target_delta_v_m_s);
    doc["target_tolerance_m_s"] = opt(status.target_tolerance_m_s);
    doc["scans"] = nlohmann::ordered_json::array();
    for (const auto& s : status.scans) {
      auto j = counts_json(s.counts);
      j["scan"] = s.index + 1;  // numbered from 1, as in `campaign run`'s live line and JSON events
      j["phase"] = s.phase;
      j["kind"] = s.kind;
      j["eta_s"] = opt(s.eta_s);
      doc["scans"].push_back(j);
    }
    doc["totals"] = counts_json(status.totals);
    doc["budget_runs"] = status.budget_runs;
    doc["mean_run_wall_s"] = opt(status.mean_run_wall_s);
    doc["eta_s"] = opt(status.eta_s);
    doc["cost"] = {{"cores_per_run", status.cores_per_run},
                   {"measured_runs", status.measured_runs},
                   {"measured_core_h", status.measured_core_h},
                   {"expected_core_h", opt(status.expected_core_h)}};
    if (status.writer)
      doc["writer"] = {{"pid", status.writer->pid},
                       {"host", status.writer->host},
                       {"heartbeat_age_s", status.now_unix_s - status.writer->heartbeat_at_unix_s}};
    else
      doc["writer"] = nullptr;
    out << doc.dump(2) << "\n";
    return;
  }
  if (format == OutputFormat::csv) {
    out << "scan,phase,kind,planned,submitted,running,finished,stopped_early,failed,successes,undecided,eta_s\n";
    for (const auto& s : status.scans) {
      const auto& c = s.counts;
      out << s.index + 1 << "," << s.phase << "," << s.kind << "," << c.planned << "," << c.submitted << "," << c.running
          << "," << c.finished << "," << c.stopped_early << "," << c.failed << "," << c.successes << "," << c.undecided << ","
          << (s.eta_s ? nlohmann::json(*s.eta_s).dump() : "") << "\n";
    }
    return;
  }
  out << "campaign " << status.campaign;
  if (status.target_delta_v_m_s && status.target_tolerance_m_s) {
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, ": target dV %.4g +- %.3g m/s", *status.target_delta_v_m_s,
                  *status.target_tolerance_m_s);
    out << buffer;
  }
  out << "\n";
  if (status.writer) {
    out << "campaign process: pid " << status.writer->pid << " on " << status.writer->host << ", heartbeat "
        << duration_text(status.now_unix_s - status.writer->heartbeat_at_unix_s) << " ago\n";
  } else {
    out << "campaign process: none (resume with `deflect campaign run`)\n";
  }
  char line[256];
  out << "scan  phase                      kind         planned  submitted  running  finished  stopped  failed  "
         "successes  undecided  ETA\n";
  const auto row = [&](const std::string& scan, const std::string& phase, const std::string& kind, const StateCounts& c,
                       std::optional<double> eta) {
    std::snprintf(line, sizeof line, "%-5s %-26.26s %-12.12s %7d  %9d  %7d  %8d  %7d  %6d  %9d  %9d  %s\n", scan.c_str(),
                  phase.c_str(), kind.c_str(), c.planned, c.submitted, c.running, c.finished, c.stopped_early,
                  c.failed, c.successes, c.undecided, duration_text(eta).c_str());
    out << line;
  };
  for (const auto& s : status.scans) row(std::to_string(s.index + 1), s.phase, s.kind, s.counts, s.eta_s);
  row("all", "", "", status.totals, status.eta_s);
  out << "budget " << status.budget_runs << " runs; mean run wall time " << duration_text(status.mean_run_wall_s)
      << "\n";
  char cost[256];
  if (status.measured_runs > 0) {
    char expected[48] = "unknown (no budget)";
    if (status.expected_core_h) std::snprintf(expected, sizeof expected, "%.3g core-h", *status.expected_core_h);
    std::snprintf(cost, sizeof cost,
                  "cost: %.3g core-h measured over %d ended runs (%.3g core-h each, %d core(s) per run); "
                  "the budget of %d runs at that rate: %s\n",
                  status.measured_core_h, status.measured_runs, status.measured_core_h / status.measured_runs,
                  status.cores_per_run, status.budget_runs, expected);
    out << cost;
  } else {
    out << "cost: nothing measured yet (no ended run); `deflect campaign new` printed the expected cost\n";
  }
}

}  // namespace deflect::campaign
