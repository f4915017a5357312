// The scan loop of `deflect campaign run`: plan a scan when the previous one has settled, submit
// its runs within the launcher's capacity, and let reconcile.cpp watch and ingest them.
#include "deflect/campaign/campaign.hpp"

#include "deflect/campaign/campaign_faults.hpp"
#include "deflect/campaign/campaign_runner.hpp"
#include "deflect/campaign/plan.hpp"
#include "deflect/campaign/rerun.hpp"
#include "deflect/solver/config.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <thread>

namespace deflect::campaign {

namespace fs = std::filesystem;

namespace {

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

fs::path runs_dir_for(const CampaignConfig& config, const std::string& db_path) {
  const fs::path db = fs::absolute(db_path);
  if (config.runs_dir.empty()) return db.parent_path() / (db.stem().string() + "-runs");
  const fs::path dir(config.runs_dir);
  return dir.is_absolute() ? dir : db.parent_path() / dir;
}

// The document stored in the DB: the resolved run template plus the campaign section as written.
nlohmann::json stored_document(const CampaignConfig& config, const nlohmann::json& original) {
  nlohmann::json document = config.run_template;
  document["campaign"] = original.at("campaign");
  return document;
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

bool has_checkpoint(const fs::path& run_dir) {
  std::error_code ec;
  const fs::path dir = run_dir / "checkpoint";
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".tmp") return true;
  }
  return false;
}

}  // namespace

std::int64_t create_campaign(const std::string& config_path, const std::string& db_path) {
  const nlohmann::json original = solver::read_json_file(config_path);
  const std::string absolute_config = fs::absolute(config_path).lexically_normal().string();
  const CampaignConfig config = campaign_config_from_json(original, absolute_config);
  check_template_at_axis_ends(config);
  const fs::path runs_dir = runs_dir_for(config, db_path);
  std::error_code ec;
  // One campaign per database: every command (run, status, report, rerun) acts on "the" campaign of
  // --db, so a second one would leave both without a way to be named. Checked before anything is
  // written, and before the runs folder, whose run folders then belong to the campaign found here.
  if (fs::is_regular_file(db_path, ec) && fs::file_size(db_path, ec) > 0) {
    const auto existing = db::Store::open(db_path, {.read_only = true});
    const auto campaigns = existing.campaigns();
    if (!campaigns.empty()) {
      const std::string held = campaigns.front().name;
      throw std::invalid_argument(
          db_path + " already holds campaign '" + held + "' (a database holds one campaign): " +
          (held == config.name ? "resume it with `deflect campaign run --db " + db_path + "`"
                               : "give the new campaign its own --db") );
    }
  }
  if (fs::is_directory(runs_dir, ec)) {
    for (const auto& entry : fs::directory_iterator(runs_dir, ec)) {
      if (entry.path().filename().string().rfind("run-", 0) == 0) {
        throw std::invalid_argument("the runs folder " + runs_dir.string() +
                                    " already holds run folders of a campaign that is not in " + db_path +
                                    "; set campaign/runs_dir to a new folder, or move the old one away");
      }
    }
  }
  auto store = db::Store::open(db_path);
  store.acquire_writer_lock();
  return store.in_transaction([&] {
    db::CampaignRecord record;
    record.name = config.name;
    record.config = stored_document(config, original);
    record.config_path = absolute_config;
    record.seed = config.seed;
    record.axis_names = config.axis_names;
    record.target_delta_v_m_s = config.target_delta_v_m_s;
    record.target_tolerance_m_s = config.tolerance_m_s;
    const auto id = store.create_campaign(record);
    for (std::size_t p = 0; p < config.phases.size(); ++p) {
      const auto& phase = config.phases[p];
      db::PhaseRecord row;
      row.campaign_id = id;
      row.index = static_cast<int>(p);
      row.name = phase.name;
      row.planned_scans = phase.scans;
      row.planned_runs = phase.first_scan_runs + (phase.scans - (phase.first_scan_runs > 0 ? 1 : 0)) * phase.batch_max;
      row.config = phase.source;
      row.config["space"] = phase.space_json;
      store.add_phase(row);
    }
    return id;
  });
}

CampaignRunner::CampaignRunner(const RunOptions& options)
    : options_(options), store_(db::Store::open(options.db_path, db::OpenOptions{.create = false})) {
  store_.acquire_writer_lock();
  campaign_ = store_.only_campaign();
  config_ = campaign_config_from_json(campaign_.config, campaign_.config_path);
  // From the stored config, before --cores: a resume on other cores plans the same scans.
  overlap_runs_ = overlap_runs_of(config_);
  if (options_.launcher_kind) config_.launcher.kind = *options_.launcher_kind;
  if (options_.cores) config_.launcher.cores = *options_.cores;
  if (options_.poll_interval_s) config_.poll_interval_s = *options_.poll_interval_s;
  runs_dir_ = runs_dir_for(config_, options_.db_path);
  fs::create_directories(runs_dir_);
  launcher_ = options_.make_launcher ? options_.make_launcher(config_) : make_launcher(config_.launcher);
  for (const auto& phase : store_.phases(campaign_.id)) phase_ids_[phase.index] = phase.id;
  progress_ = std::make_unique<ProgressReporter>(options_.log_style, options_.log ? *options_.log : std::cerr);
}

fs::path CampaignRunner::run_dir_of(std::int64_t run_id) const {
  std::ostringstream name;
  name << "run-" << std::setw(5) << std::setfill('0') << run_id;
  return runs_dir_ / name.str();
}

bool CampaignRunner::retryable(const db::RunRecord& run) const {
  return run.state == db::RunState::failed && run.attempt < config_.max_attempts &&
         run.reason.rfind("config error", 0) != 0;
}

bool CampaignRunner::is_settled(const db::RunRecord& run) const {
  return db::is_final(run.state) || (run.state == db::RunState::failed && !retryable(run));
}

const RunJudgement& CampaignRunner::judgement_of(const db::RunRecord& run) {
  static const RunJudgement unsettled;
  if (!db::is_final(run.state)) return unsettled;
  if (const auto it = outcomes_.find(run.id); it != outcomes_.end()) return it->second;
  return outcomes_[run.id] =
             judge_run(campaign_, run, store_.metrics(run.id), store_.fit(run.id, "delta_v"), store_.fit(run.id, "beta"));
}

int CampaignRunner::overlap_of_phase_id(std::int64_t phase_id) const {
  // An edge-step scan probes from the outcomes of every earlier run, its predecessor's last ones
  // included (those are often its only probes), so it waits for them.
  for (const auto& [index, id] : phase_ids_)
    if (id == phase_id) return config_.phases.at(static_cast<std::size_t>(index)).picks == "edge_steps" ? 0 : overlap_runs_;
  return overlap_runs_;
}

CampaignRunner::CalibrationLookup CampaignRunner::calibration_for(const db::RunRecord& run) {
  if (run.rerun_of || !config_.early_stop.enabled || !config_.early_stop.calibrated) return {};
  if (const auto it = calibrations_.find(run.id); it != calibrations_.end()) return {&it->second, false};
  const auto runs = store_.runs(campaign_.id);
  const int lag = config_.early_stop.learn_within_scan ? concurrent_runs_of(config_) : 0;
  const auto scans = search_scans();
  int overlap = overlap_runs_;
  for (const auto& scan : scans)
    if (scan.id == run.scan_id) overlap = overlap_of_phase_id(scan.phase_id);
  const auto calibrating = runs_calibrating(run, scans, runs, overlap, lag);
  std::vector<CalibrationRun> lessons;
  for (const auto& other : runs) {
    if (!calibrating.count(other.id)) continue;
    // A verdict waits until every run it learns from has settled: it is then the same whenever it is given.
    if (!is_settled(other)) return {nullptr, true};
    // Only runs that went to t_end teach what a prefix misses; their ΔV∞ must be trustworthy.
    if (other.state != db::RunState::finished) continue;
    auto cached = calibration_runs_.find(other.id);
    if (cached == calibration_runs_.end()) {
      const auto& judgement = judgement_of(other);
      const auto final_value = judgement.delta_v.basis == DeltaVBasis::extrapolated ? judgement.delta_v.value : std::nullopt;
      cached = calibration_runs_.emplace(other.id, calibration_run(history_from_samples(store_.history(other.id)), final_value,
                                                                   config_.early_stop)).first;
    }
    if (cached->second) lessons.push_back(*cached->second);
  }
  return {&(calibrations_[run.id] = calibrate_prefixes(lessons, config_.early_stop)), false};
}

std::vector<db::ScanRecord> CampaignRunner::search_scans() const {
  auto scans = store_.scans(campaign_.id);
  std::erase_if(scans, [](const db::ScanRecord& s) { return s.kind == "rerun"; });
  return scans;
}

const CampaignConfig& CampaignRunner::config_for(const db::RunRecord& run) {
  if (!run.rerun_of) return config_;
  if (const auto it = rerun_configs_.find(run.scan_id); it != rerun_configs_.end()) return it->second;
  const auto scan = store_.scan(run.scan_id);
  for (const auto& phase : store_.phases(campaign_.id)) {
    if (phase.id != scan.phase_id || !phase.rerun_overrides) continue;
    CampaignConfig config = rerun_config(campaign_, overrides_from_json(*phase.rerun_overrides));
    // What this process was told (launcher, cores, poll interval) holds for re-runs too.
    config.launcher = config_.launcher;
    config.poll_interval_s = config_.poll_interval_s;
    return rerun_configs_.emplace(run.scan_id, std::move(config)).first->second;
  }
  throw std::runtime_error("run " + std::to_string(run.id) + " is a re-run, but its scan " +
                           std::to_string(run.scan_id) + " belongs to no re-run phase");
}

CampaignRunner::Planning CampaignRunner::plan_next_scan() {
  // Re-runs repeat search runs under other overrides: the search neither learns from them nor
  // counts them against its budget, so it plans the same scans with or without them.
  const auto scans = search_scans();
  const auto sequence = scan_sequence(config_);
  if (scans.size() >= sequence.size()) return Planning::exhausted;
  const ScanPosition position = sequence[scans.size()];
  auto runs = store_.runs(campaign_.id);  // ordered by id: the planning input is deterministic
  std::erase_if(runs, [](const db::RunRecord& r) { return r.rerun_of.has_value(); });
  // What a scan learns from is fixed in advance, never "whatever has finished by now", so a resumed
  // campaign plans what an uninterrupted one planned: every run of the earlier scans, except (with
  // overlap) the last `overlap_runs_` runs of the previous scan. Those are the ones still going when
  // the rest have settled; they are kept away from (best-candidate) but not learned from, and the
  // next scan is planned without waiting for them, so the cores they free find work queued.
  const auto learned = runs_learned_by(scans.size(), scans, runs, overlap_of_phase_id(phase_ids_.at(position.phase)));
  for (const auto& run : runs)
    if (learned.count(run.id) && !is_settled(run)) return Planning::waiting;
  int max_new = -1;
  if (config_.max_runs > 0) {
    max_new = config_.max_runs - static_cast<int>(runs.size());
    if (max_new <= 0) return Planning::exhausted;
  }
  std::vector<KnownRun> known;
  for (const auto& run : runs) {
    KnownRun k;
    for (const auto& axis : config_.axis_names) k.parameters.push_back(run.parameters.at(axis));
    if (learned.count(run.id) && is_settled(run)) {
      const RunJudgement judgement = judgement_of(run);
      k.learned = true;
      k.success = judgement.success();
      if (run.state == db::RunState::finished || run.state == db::RunState::stopped_early) k.delta_v_inf_m_s = judgement.delta_v.value;
    }
    known.push_back(std::move(k));
  }
  const ScanPlan plan = plan_scan(config_, position, known, max_new);
  if (plan.points.empty()) return Planning::exhausted;
  fault_point("plan");
  int added = 0;
  store_.in_transaction([&] {
    db::ScanRecord scan;
    scan.campaign_id = campaign_.id;
    scan.phase_id = phase_ids_.at(position.phase);
    scan.index = position.scan_index;
    scan.seed = plan.seed;
    scan.kind = plan.kind;
    scan.surrogate = plan.summary;
    scan.candidate_count = plan.candidate_count;
    const auto scan_id = store_.add_scan(scan);
    for (const auto& point : plan.points) {
      db::RunRecord run;
      run.campaign_id = campaign_.id;
      run.scan_id = scan_id;
      for (std::size_t a = 0; a < point.size(); ++a) run.parameters[config_.axis_names[a]] = point[a];
      run.planned_at_unix_s = unix_now_s();
      try {
        store_.add_run(run);
        ++added;
      } catch (const db::DuplicateRunError&) {
        // The same point twice (only possible on a degenerate space): keep one run.
      }
    }
  });
  fault_point("planned");
  const auto& phase = config_.phases[static_cast<std::size_t>(position.phase)];
  progress_->event("scan_planned",
                   {{"scan", position.scan_index + 1}, {"phase", phase.name}, {"kind", plan.kind}, {"runs", added},
                    {"candidates", plan.candidate_count}},
                   "scan " + std::to_string(position.scan_index + 1) + " (" + phase.name + ", " + plan.kind + "): " +
                       std::to_string(added) + " runs" +
                       (plan.kind == "surrogate" ? ", " + std::to_string(plan.candidate_count) + " candidates" : ""));
  return Planning::planned;
}

bool CampaignRunner::submit(const db::RunRecord& run, bool count_as_retry) {
  const int attempt = run.attempt + 1;
  const fs::path dir = run_dir_of(run.id);
  JobRequest request;
  request.run_dir = dir;
  request.attempt = attempt;
  request.ranks = config_.launcher.ranks_per_run;
  request.run_key = campaign_.name + "-r" + std::to_string(run.id) + "-a" + std::to_string(attempt);
  if (!launcher_->can_submit(request.ranks)) return false;
  store_.check_file_in_place();  // not a run folder at the old path of a database that moved away
  fs::create_directories(dir);
  if (!fs::exists(dir / "run.json")) {
    std::vector<double> parameters;
    for (const auto& axis : config_.axis_names) parameters.push_back(run.parameters.at(axis));
    nlohmann::json spec = make_run_spec(config_for(run), parameters);
    spec["_deflect_campaign"] = {{"campaign", campaign_.name}, {"run_id", run.id}, {"scan_id", run.scan_id},
                                 {"parameters", run.parameters}};
    if (run.rerun_of) spec["_deflect_campaign"]["rerun_of"] = *run.rerun_of;
    write_file_atomically(dir / "run.json", spec.dump(2) + "\n");
  }
  request.restart = attempt > 1 && has_checkpoint(dir);

  JobRecord job;
  bool adopted = false;
  if (auto found = launcher_->find_unrecorded(request)) {
    job = *found;
    adopted = true;
  } else {
    // A result.json of an earlier attempt must not pass for this attempt's.
    std::error_code ec;
    if (fs::exists(dir / "result.json", ec)) {
      fs::rename(dir / "result.json", dir / ("result-" + std::to_string(run.attempt) + ".json"), ec);
    }
    try {
      job = launcher_->submit(request);
    } catch (const std::exception& e) {
      db::JobInfo info;
      info.launcher = launcher_->name();
      store_.in_transaction([&] {
        store_.mark_submitted(run.id, info, dir.string());
        store_.mark_failed(run.id, std::string("could not start the job: ") + e.what());
      });
      progress_->event("submit_failed", {{"run", run.id}, {"attempt", attempt}, {"error", e.what()}},
                       "run " + std::to_string(run.id) + ": could not start: " + e.what());
      return true;
    }
    fault_point("spawn");
  }
  store_.mark_submitted(run.id, job_info_of(job), dir.string());
  fault_point("submitted");
  watches_.erase(run.id);
  lost_waiting_.erase(run.id);
  if (first_pass_ && adopted) ++summary_.reconciled_adopted;
  if (first_pass_ && count_as_retry) ++summary_.reconciled_retried;
  progress_->event(adopted ? "adopted" : "submitted",
                   {{"run", run.id}, {"attempt", attempt}, {"restart", request.restart}, {"job", job.job_id},
                    {"launcher", job.launcher}},
                   std::string(adopted ? "adopted" : "submitted") + " run " + std::to_string(run.id) + " (attempt " +
                       std::to_string(attempt) + (request.restart ? ", from its checkpoint" : "") + ", job " +
                       job.job_id + ")");
  return true;
}

void CampaignRunner::submit_pending() {
  for (const auto& run : store_.runs(campaign_.id)) {
    if (run.state == db::RunState::planned || retryable(run)) {
      if (!submit(run, run.state == db::RunState::failed)) return;
    }
  }
}

void CampaignRunner::report_progress() {
  ProgressCounts c;
  const auto scans = search_scans();
  const auto sequence = scan_sequence(config_);
  c.scans_total = static_cast<int>(sequence.size());
  c.scan = static_cast<int>(scans.size());
  if (!scans.empty()) c.phase = config_.phases[static_cast<std::size_t>(sequence[scans.size() - 1].phase)].name;
  double wall_sum = 0.0;
  int wall_count = 0, unsettled = 0;
  for (const auto& run : store_.runs(campaign_.id)) {
    switch (run.state) {
      case db::RunState::planned: ++c.planned; break;
      case db::RunState::submitted: ++c.submitted; break;
      case db::RunState::running: ++c.running; break;
      case db::RunState::finished: ++c.finished; break;
      case db::RunState::stopped_early: ++c.stopped_early; break;
      case db::RunState::failed: ++c.failed; break;
    }
    if (!run.rerun_of) {
      const Verdict verdict = judgement_of(run).verdict;
      c.successes += verdict == Verdict::success ? 1 : 0;
      c.undecided += verdict == Verdict::undecided ? 1 : 0;
    }
    if (run.wall_time_s) {
      wall_sum += *run.wall_time_s;
      ++wall_count;
    }
    if (!is_settled(run)) ++unsettled;
  }
  int future = 0;
  for (std::size_t s = scans.size(); s < sequence.size(); ++s) {
    const auto& phase = config_.phases[static_cast<std::size_t>(sequence[s].phase)];
    future += sequence[s].scan_in_phase == 0 && phase.first_scan_runs > 0 ? phase.first_scan_runs : phase.batch_max;
  }
  if (wall_count > 0) c.eta_s = (unsettled + future) * (wall_sum / wall_count) / std::max(1, max_active_);
  progress_->update(c);
}

CampaignSummary CampaignRunner::run() {
  const auto start = std::chrono::steady_clock::now();
  const auto poll = std::chrono::duration<double>(config_.poll_interval_s);
  // Reconcile first: whatever happened while no campaign process watched is settled before
  // anything new is planned.
  poll_active();
  first_pass_ = false;
  if (summary_.reconciled_ingested + summary_.reconciled_adopted + summary_.reconciled_retried > 0) {
    progress_->event("reconciled",
                     {{"ingested", summary_.reconciled_ingested}, {"adopted", summary_.reconciled_adopted},
                      {"retried", summary_.reconciled_retried}},
                     "resumed: ingested " + std::to_string(summary_.reconciled_ingested) + ", adopted " +
                         std::to_string(summary_.reconciled_adopted) + ", restarted or resubmitted " +
                         std::to_string(summary_.reconciled_retried) + " runs");
  }
  long passes = 0;
  while (true) {
    if (options_.should_stop && options_.should_stop()) break;
    // A database whose folder was moved or removed stops the campaign here, before run folders are
    // made at the old path beside it (StorageError, exit 1; `campaign run` resumes once it is back).
    store_.check_file_in_place();
    if (std::chrono::steady_clock::now() - last_heartbeat_ > std::chrono::seconds(5)) {
      store_.heartbeat();
      last_heartbeat_ = std::chrono::steady_clock::now();
    }
    if (passes > 0) poll_active();
    submit_pending();
    // The next scan waits for the search runs it learns from only; re-runs (planned by `campaign
    // rerun`) run beside the search, and the campaign is complete when they have settled too.
    const Planning planning = plan_next_scan();
    if (planning == Planning::planned) {
      submit_pending();
    } else if (planning == Planning::exhausted) {
      const auto runs = store_.runs(campaign_.id);
      if (std::all_of(runs.begin(), runs.end(), [&](const db::RunRecord& r) { return is_settled(r); })) {
        summary_.complete = true;
        break;
      }
    }
    report_progress();
    ++passes;
    if (options_.max_passes > 0 && passes >= options_.max_passes) break;
    // A planned scan may be followed by the next one at once (overlap); otherwise wait for news.
    if (planning != Planning::planned) launcher_->wait_for_change(poll);
  }
  report_progress();

  summary_.scans = static_cast<int>(search_scans().size());
  for (const auto& run : store_.runs(campaign_.id)) {
    ++summary_.runs;
    if (run.rerun_of) ++summary_.reruns;
    switch (run.state) {
      case db::RunState::finished: {
        ++summary_.finished;
        if (!run.rerun_of) {
          const Verdict verdict = judgement_of(run).verdict;
          summary_.successes += verdict == Verdict::success ? 1 : 0;
          summary_.undecided += verdict == Verdict::undecided ? 1 : 0;
        }
        break;
      }
      case db::RunState::stopped_early: {
        ++summary_.stopped_early;
        const auto metrics = store_.metrics(run.id);
        if (metrics && metrics->simulated_time_s) summary_.simulated_time_saved_s += std::max(0.0, t_end_s() - *metrics->simulated_time_s);
        break;
      }
      case db::RunState::failed: ++summary_.failed; break;
      default: ++summary_.active; break;
    }
  }
  summary_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary_;
}

CampaignSummary run_campaign(const RunOptions& options) {
  CampaignRunner runner(options);
  return runner.run();
}

void print_summary(std::ostream& out, const CampaignSummary& s) {
  out << (s.complete ? "campaign complete" : "campaign paused (run `deflect campaign run` again to resume)") << ": "
      << s.scans << " scans, " << s.runs << " runs: " << s.finished << " finished, " << s.stopped_early
      << " stopped early, " << s.failed << " failed, " << s.active << " still active"
      << (s.reruns > 0 ? " (" + std::to_string(s.reruns) + " of them re-runs)" : std::string()) << "; " << s.successes
      << " successful (trustworthy dV_inf within the target window)"
      << (s.undecided > 0 ? ", " + std::to_string(s.undecided) + " undecided (dV_inf not trustworthy)" : std::string())
      << "; simulated time saved by early stops " << s.simulated_time_saved_s
      << " s; wall time " << format_duration(s.wall_time_s) << "\n";
}

}  // namespace deflect::campaign
