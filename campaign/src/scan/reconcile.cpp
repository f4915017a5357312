// Watching active runs and settling ended ones: the part of the loop that makes a campaign
// resumable. The first pass of every `deflect campaign run` is the reconciliation: each submitted
// or running run is polled through the launcher named in its record; a result.json found is
// ingested, a job that vanished without one is restarted from its checkpoint (or resubmitted) up
// to max_attempts, and live jobs are adopted and watched again.
#include "deflect/campaign/campaign_faults.hpp"
#include "deflect/campaign/campaign_runner.hpp"
#include "deflect/campaign/translate.hpp"

#include "deflect/db/errors.hpp"
#include "deflect/extrapolate/history_fit.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace deflect::campaign {

namespace fs = std::filesystem;

namespace {

std::string number_text(double x) {
  std::ostringstream out;
  out.precision(4);
  out << x;
  return out.str();
}

std::optional<db::FitRecord> fit_quantity(const std::vector<double>& t, const std::vector<double>& y, std::size_t rows,
                                          const std::string& quantity) {
  if (rows < 4 || y.size() < rows) return std::nullopt;
  const auto fit = extrapolate::fit_history(std::span<const double>(t.data(), rows), std::span<const double>(y.data(), rows));
  return fit_record(fit, quantity);
}

}  // namespace

db::JobInfo CampaignRunner::job_info_of(const JobRecord& job) {
  db::JobInfo info;
  info.launcher = job.launcher;
  info.job_id = job.job_id;
  info.host = job.host;
  info.pid = job.pid;
  info.process_start = job.boot_id + "/" + std::to_string(job.start_ticks);
  return info;
}

JobRecord CampaignRunner::job_record_of(const db::RunRecord& run) const {
  JobRecord job;
  job.launcher = run.job.launcher;
  job.job_id = run.job.job_id;
  job.host = run.job.host;
  job.pid = run.job.pid;
  const auto slash = run.job.process_start.rfind('/');
  if (slash != std::string::npos) {
    job.boot_id = run.job.process_start.substr(0, slash);
    try {
      job.start_ticks = std::stoll(run.job.process_start.substr(slash + 1));
    } catch (const std::exception&) {
      job.start_ticks = 0;
    }
  }
  job.ranks = config_.launcher.ranks_per_run;
  job.run_dir = run.run_dir.empty() ? run_dir_of(run.id) : fs::path(run.run_dir);
  job.log_path = job.run_dir / ("solver-" + std::to_string(run.attempt) + ".log");
  job.submitted_unix_s = run.submitted_at_unix_s.value_or(0.0);
  return job;
}

double CampaignRunner::t_end_s() const {
  return config_.run_template.at(nlohmann::json::json_pointer(config_.t_end_pointer)).get<double>();
}

Launcher& CampaignRunner::launcher_for(const std::string& kind) {
  if (kind == launcher_->name()) return *launcher_;
  auto& other = other_launchers_[kind];
  if (!other) {
    LauncherConfig config = config_.launcher;
    config.kind = kind;
    other = make_launcher(config);
  }
  return *other;
}

void CampaignRunner::poll_active() {
  std::map<std::string, std::vector<db::RunRecord>> by_launcher;
  for (auto state : {db::RunState::submitted, db::RunState::running}) {
    for (auto& run : store_.runs_in_state(campaign_.id, state)) by_launcher[run.job.launcher].push_back(std::move(run));
  }
  int alive = 0;
  for (auto& [kind, runs] : by_launcher) {
    std::vector<JobRecord> jobs;
    for (const auto& run : runs) jobs.push_back(job_record_of(run));
    std::vector<JobStatus> statuses;
    try {
      statuses = launcher_for(kind).poll_all(jobs);
    } catch (const std::exception& e) {
      // A launcher that cannot be built here (or fails to answer) cannot vouch for its jobs.
      statuses.assign(jobs.size(), JobStatus{JobState::ended, std::nullopt, std::string("cannot poll: ") + e.what()});
    }
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (statuses[i].state == JobState::ended) {
        settle_ended(runs[i], jobs[i], statuses[i]);
      } else {
        ++alive;
        if (first_pass_ && !watches_.count(runs[i].id)) ++summary_.reconciled_adopted;
        if (statuses[i].state == JobState::running) monitor(runs[i], jobs[i]);
        watches_[runs[i].id];  // a watch exists for every live job
      }
    }
  }
  max_active_ = std::max(max_active_, alive);
}

void CampaignRunner::settle_ended(const db::RunRecord& run, const JobRecord& job, const JobStatus& status) {
  watches_.erase(run.id);
  const fs::path result_path = job.run_dir / "result.json";
  std::error_code ec;
  if (fs::exists(result_path, ec)) {
    nlohmann::json result;
    try {
      std::ifstream in(result_path);
      result = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      handle_lost(run, std::string("its result.json is unreadable (") + e.what() + ")", true);
      return;
    }
    ingest(run, result);
    return;
  }
  if (status.exit_code && *status.exit_code == 2) {
    store_.mark_failed(run.id, "config error: the solver refused run.json (exit 2); see " + job.log_path.string());
    progress_->event("failed", {{"run", run.id}, {"reason", "config error"}},
                     "run " + std::to_string(run.id) + " failed: the solver refused its run.json (see " +
                         job.log_path.string() + ")");
    return;
  }
  handle_lost(run, "the job ended without result.json (" + status.detail + ")", true);
}

void CampaignRunner::handle_lost(const db::RunRecord& run, const std::string& why, bool restart_allowed) {
  (void)restart_allowed;  // submit() restarts from a checkpoint whenever one exists
  if (run.attempt >= config_.max_attempts) {
    store_.mark_failed(run.id, why + "; gave up after " + std::to_string(run.attempt) + " attempts");
    progress_->event("failed", {{"run", run.id}, {"attempts", run.attempt}, {"reason", why}},
                     "run " + std::to_string(run.id) + " failed after " + std::to_string(run.attempt) +
                         " attempts: " + why);
    return;
  }
  if (!lost_waiting_.count(run.id)) {
    progress_->event("lost", {{"run", run.id}, {"attempt", run.attempt}, {"reason", why}},
                     "run " + std::to_string(run.id) + " (attempt " + std::to_string(run.attempt) + "): " + why);
  }
  lost_waiting_.insert(run.id);
  submit(run, true);
}

void CampaignRunner::ingest(const db::RunRecord& run, const nlohmann::json& result) {
  const fs::path dir = run.run_dir.empty() ? run_dir_of(run.id) : fs::path(run.run_dir);
  const std::string status = result.is_object() ? result.value("status", std::string()) : std::string();
  if (status != "finished" && status != "stopped" && status != "failed") {
    handle_lost(run, "its result.json has no valid status", true);
    return;
  }
  std::optional<RunHistory> history;
  std::string history_problem;
  try {
    history = read_run_history(dir);
  } catch (const std::exception& e) {
    history_problem = e.what();
  }
  std::optional<EarlyStopVerdict> verdict;
  // Re-runs are a comparison: they need their full ΔV∞ wherever it lies, so no early stop.
  if (history && status != "failed" && !run.rerun_of) {
    const auto calibration = calibration_for(run);
    // Its verdict waits for the runs it learns from; the ended job holds no slot meanwhile.
    if (calibration.pending) return;
    verdict = early_stop_verdict(*history, config_, calibration.calibration);
  }
  if (status == "stopped" && !verdict) {
    handle_lost(run, "it was stopped from outside the campaign; continuing from its checkpoint", true);
    return;
  }

  db::RunOutcome outcome;
  db::MetricsRecord metrics;
  try {
    metrics = metrics_from_result_json(result);
  } catch (const std::exception& e) {
    store_.mark_failed(run.id, std::string("unreadable metrics in result.json: ") + e.what());
    return;
  }
  if (result.contains("wall_time_s") && result["wall_time_s"].is_number()) outcome.wall_time_s = result["wall_time_s"].get<double>();
  if (history) outcome.history = history->samples;
  const double simulated = metrics.simulated_time_s.value_or(history && history->rows() > 0 ? history->time_s.back() : 0.0);

  std::string text;
  if (status == "failed") {
    outcome.state = db::RunState::failed;
    outcome.reason = "solver failed: " + result.value("reason", std::string("no reason given"));
    text = "run " + std::to_string(run.id) + " failed (attempt " + std::to_string(run.attempt) + "): " + outcome.reason;
  } else if (verdict) {
    outcome.state = db::RunState::stopped_early;
    const double saved = std::max(0.0, t_end_s() - simulated);
    outcome.reason = verdict->describe(config_) + "; simulated " + number_text(simulated) + " s of " +
                     number_text(t_end_s()) + " s, saving " + number_text(saved) + " s" +
                     (status == "finished" ? " (the run had ended before the stop took effect)" : "");
    auto dv_fit = fit_record(verdict->fit, "delta_v");
    if (verdict->calibrated) {
      // The curve stays the prefix fit's; its ΔV∞ is the forecast the verdict rests on (the prefix
      // fit alone is biased wherever ΔV(t) still grows, and may be untrustworthy this early).
      dv_fit.asymptote = verdict->delta_v_inf_m_s;
      dv_fit.asymptote_stderr = verdict->delta_v_inf_stderr_m_s;
      dv_fit.trustworthy = true;
      dv_fit.problems.push_back("asymptote replaced by the calibrated forecast from the prefix's shape (the prefix fit's own: " +
                                number_text(verdict->prefix_delta_v_inf_m_s) + " m/s)");
    }
    outcome.fits.push_back(dv_fit);
    if (auto beta = fit_quantity(history->time_s, history->beta, verdict->decision_rows, "beta")) {
      outcome.fits.push_back(*beta);
      metrics.beta_inf = beta->asymptote;
      metrics.beta_inf_stderr = beta->asymptote_stderr;
    }
    metrics.delta_v_inf_m_s = verdict->delta_v_inf_m_s;
    metrics.delta_v_inf_stderr_m_s = verdict->delta_v_inf_stderr_m_s;
    text = "run " + std::to_string(run.id) + " stopped early: dV_inf = " + number_text(verdict->delta_v_inf_m_s) +
           " m/s, saved " + number_text(saved) + " s of simulated time";
  } else {
    outcome.state = db::RunState::finished;
    if (history) {
      if (auto dv = fit_quantity(history->time_s, history->delta_v_m_s, history->rows(), "delta_v")) {
        outcome.fits.push_back(*dv);
        metrics.delta_v_inf_m_s = dv->asymptote;
        metrics.delta_v_inf_stderr_m_s = dv->asymptote_stderr;
      }
      if (auto beta = fit_quantity(history->time_s, history->beta, history->rows(), "beta")) {
        outcome.fits.push_back(*beta);
        metrics.beta_inf = beta->asymptote;
        metrics.beta_inf_stderr = beta->asymptote_stderr;
      }
    } else {
      outcome.reason = "no history: " + (history_problem.empty() ? std::string("history.h5.csv is missing") : history_problem);
    }
  }
  const auto fit_of = [&](const char* quantity) -> std::optional<db::FitRecord> {
    for (const auto& fit : outcome.fits)
      if (fit.quantity == quantity) return fit;
    return std::nullopt;
  };
  db::RunRecord judged = run;
  judged.state = outcome.state;
  const auto judgement = judge_run(campaign_, judged, metrics, fit_of("delta_v"), fit_of("beta"));
  if (outcome.state == db::RunState::finished) {
    const auto dv_inf = metrics.delta_v_inf_m_s;
    text = "run " + std::to_string(run.id) + " finished: dV_inf = " + (dv_inf ? number_text(*dv_inf) : "?") + " m/s" +
           (judgement.verdict == Verdict::success     ? " (successful: within the target window)"
            : judgement.verdict == Verdict::undecided ? " (undecided: the extrapolation is not trustworthy)"
                                                      : "");
  }
  outcome.metrics = metrics;
  fault_point("ingest");
  store_.finish_run(run.id, outcome);
  fault_point("ingested");
  outcomes_.erase(run.id);
  if (first_pass_) ++summary_.reconciled_ingested;
  progress_->event(db::to_string(outcome.state),
                   {{"run", run.id}, {"attempt", run.attempt}, {"reason", outcome.reason},
                    {"delta_v_inf_m_s", metrics.delta_v_inf_m_s ? nlohmann::json(*metrics.delta_v_inf_m_s) : nlohmann::json()},
                    {"verdict", to_string(judgement.verdict)}},
                   text);
}

void CampaignRunner::monitor(const db::RunRecord& run, const JobRecord& job) {
  Watch& watch = watches_[run.id];
  std::optional<RunHistory> history;
  try {
    history = read_run_history(job.run_dir);
  } catch (const std::exception&) {
    return;  // a history being rewritten (restart) or damaged: look again next pass
  }
  if (!history || history->rows() == 0) return;
  if (run.state == db::RunState::submitted) store_.mark_running(run.id, job_info_of(job));
  const auto now = std::chrono::steady_clock::now();
  if (history->rows() > watch.stored_rows && now - watch.last_history_write > std::chrono::seconds(10)) {
    store_.replace_history(run.id, history->samples);
    watch.stored_rows = history->rows();
    watch.last_history_write = now;
  }
  if (run.rerun_of) return;  // re-runs are never stopped early (see ingest)
  if (!watch.verdict) {
    const auto calibration = calibration_for(run);
    if (calibration.pending) return;  // judged from the first prefix on once its teachers have settled
    watch.verdict = evaluate_early_stop(*history, config_, watch.evaluated_rows, calibration.calibration);
  }
  if (!watch.verdict) return;
  if (!watch.stop_requested || now - watch.stop_sent > std::chrono::seconds(120)) {
    launcher_for(job.launcher).stop(job);
    if (!watch.stop_requested) {
      progress_->event("stopping", {{"run", run.id}, {"reason", watch.verdict->describe(config_)}},
                       "stopping run " + std::to_string(run.id) + ": " + watch.verdict->describe(config_));
    }
    watch.stop_requested = true;
    watch.stop_sent = now;
  }
}

}  // namespace deflect::campaign
