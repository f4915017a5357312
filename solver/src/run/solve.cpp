// deflect::solver::solve — one run from its spec to result.json (ARCHITECTURE.md §3, docs/run-contract.md).
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/run.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/run_spec.hpp"
#include "deflect/version.hpp"
#include "run/field_columns.hpp"
#include "run/run_folder.hpp"
#include "run/run_problem.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <pthread.h>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

namespace deflect::solver {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t stop_signal_flag = 0;
extern "C" void on_stop_signal(int) { stop_signal_flag = 1; }

struct StopRequested {};

struct RunPaths {
  std::string dir, run_json, history, checkpoints, snapshots, result;
  explicit RunPaths(const std::string& run_dir)
      : dir(run_dir),
        run_json((fs::path(run_dir) / "run.json").string()),
        history((fs::path(run_dir) / "history.h5").string()),
        checkpoints((fs::path(run_dir) / "checkpoint").string()),
        snapshots((fs::path(run_dir) / "snapshots").string()),
        result((fs::path(run_dir) / "result.json").string()) {}
};

// The run loop's own counters; they travel in every checkpoint so a restart samples exactly as an
// uninterrupted run would.
struct LoopState {
  long history_next_index = 0;   // next history row at the first step end with t >= index * interval
  long history_last_step = -1;   // step of the last row written
  long snapshot_next_index = 0;
  double wall_time_s = 0.0;      // wall time of the earlier segments, up to their checkpoint
  long restarts = 0;
  std::size_t measurement_next = 0;                              // index into measurement_times_s()
  nlohmann::json measurements = nlohmann::json::array();         // taken so far

  nlohmann::json to_json() const {
    return {{"history_next_index", history_next_index}, {"history_last_step", history_last_step},
            {"snapshot_next_index", snapshot_next_index}, {"wall_time_s", wall_time_s}, {"restarts", restarts},
            {"measurement_next", measurement_next}, {"measurements", measurements}};
  }
  static LoopState from_json(const nlohmann::json& j) {
    LoopState s;
    s.history_next_index = j.value("history_next_index", 0L);
    s.history_last_step = j.value("history_last_step", -1L);
    s.snapshot_next_index = j.value("snapshot_next_index", 0L);
    s.wall_time_s = j.value("wall_time_s", 0.0);
    s.restarts = j.value("restarts", 0L);
    s.measurement_next = j.value("measurement_next", std::size_t{0});
    s.measurements = j.value("measurements", nlohmann::json::array());
    return s;
  }
};

// Sample k is due at the first step end with t >= k * interval (interval 0: every step).
bool due(double time, long index, double interval) {
  return interval <= 0.0 || time >= static_cast<double>(index) * interval * (1.0 - 1e-12);
}
long next_index(double time, double interval) {
  return interval <= 0.0 ? 0 : static_cast<long>(std::floor(time / interval * (1.0 + 1e-12))) + 1;
}

// A restart continues the same physics: only "controls" (e.g. a longer t_end_s) may change.
void check_restart_compatible(const nlohmann::json& checkpoint_spec, const nlohmann::json& resolved,
                              const std::string& spec_path, const std::string& checkpoint) {
  const std::string where = restart_spec_difference(checkpoint_spec, resolved, checkpoint);
  if (!where.empty())
    throw ConfigError(spec_path + ": " + where + ": differs from the spec stored in " + checkpoint +
                      " (a restart continues the same run; only /controls may change)");
}

void remove_previous_outputs(const RunPaths& paths, bool keep_checkpoints) {
  std::error_code ignored;
  fs::remove(paths.result, ignored);
  if (keep_checkpoints) return;
  fs::remove_all(paths.checkpoints, ignored);
  fs::remove_all(paths.snapshots, ignored);
  fs::remove(paths.history, ignored);
  fs::remove(output::history_csv_path_for(paths.history), ignored);
}

void write_snapshot_file(const RunPaths& paths, const Simulation& simulation, long index,
                         const output::RunMetadata& metadata, const run::RunProblem& problem) {
  char name[32];
  std::snprintf(name, sizeof name, "snap_%04ld.h5", index);
  if (simulation.domain().rank() == 0) fs::create_directories(paths.snapshots);
  MPI_Barrier(simulation.domain().comm());
  const auto flat = run::flatten_fields(simulation.particles(), role::output);
  const auto& store = simulation.particles();
  const auto extra = problem.snapshot_int_fields(store);
  auto int_views = flat.int_views();
  for (const auto& [field_name, values] : extra) int_views.push_back({field_name, values});
  output::write_snapshot((fs::path(paths.snapshots) / name).string(), simulation.domain().comm(), simulation.time(),
                         simulation.step_count(),
                         std::span<const std::int64_t>(store.get<field::GlobalId>().data(), store.n_owned()),
                         flat.views(), int_views, metadata);
}

nlohmann::json failed_metrics(double time) {
  nlohmann::json m;
  for (const char* key : {"delta_v_m_s", "beta", "asteroid_mass_kg", "initial_asteroid_mass_kg", "ejecta_mass_kg",
                          "damaged_mass_fraction", "crater_width_x_m", "crater_width_y_m", "crater_depth_m"})
    m[key] = nullptr;
  m["simulated_time_s"] = time;
  return m;
}

// The checkpoints of `dir` (deflect's ckpt_<step>.h5 names), highest step first.
std::vector<std::string> checkpoints_newest_first(const std::string& dir) {
  std::vector<std::pair<std::string, std::string>> found;  // (name, path): fixed-width steps sort by name
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {};
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() != 18 || name.rfind("ckpt_", 0) != 0 || name.substr(15) != ".h5") continue;
    if (!std::all_of(name.begin() + 5, name.begin() + 15, [](char c) { return c >= '0' && c <= '9'; })) continue;
    found.emplace_back(name, entry.path().string());
  }
  std::sort(found.rbegin(), found.rend());
  std::vector<std::string> paths;
  for (auto& [name, path] : found) paths.push_back(std::move(path));
  return paths;
}

// A metric is null where it cannot be computed; a non-finite number is a broken run.
std::optional<std::string> first_non_finite_metric(const nlohmann::json& metrics) {
  for (const auto& [key, value] : metrics.items())
    if (value.is_number_float() && !std::isfinite(value.get<double>())) return key;
  return std::nullopt;
}

// A SIGTERM/SIGINT that arrived during start-up or set-up, agreed by one reduction. It reads the
// signal flag, not should_stop: a caller's should_stop is polled once per step, and callers (tests,
// the in-process launcher) may count those polls.
bool stop_signalled_anywhere(const Domain& domain, const SolveRequest& request) {
  const bool here = request.should_stop && stop_signal_received();
  return domain.sum(here ? 1.0 : 0.0) > 0.0;
}

}  // namespace

const char* status_name(RunStatus status) {
  switch (status) {
    case RunStatus::finished: return "finished";
    case RunStatus::stopped: return "stopped";
    case RunStatus::failed: return "failed";
  }
  return "failed";
}

void install_stop_signal_handlers() {
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
}
bool stop_signal_received() { return stop_signal_flag != 0; }
void clear_stop_signal() { stop_signal_flag = 0; }

namespace {
sigset_t stop_signal_set() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  return signals;
}
}  // namespace

void hold_stop_signals() {
  const sigset_t signals = stop_signal_set();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
}

void release_stop_signals(bool install_handlers) {
  if (install_handlers) install_stop_signal_handlers();
  const sigset_t signals = stop_signal_set();
  pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
}

SolveResult solve(const SolveRequest& request, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);

  // Everything that can be refused is read before the run folder is touched.
  // No default folder: the spec's own folder (the old default) put runs among the user's configs.
  if (request.out_dir.empty()) throw ConfigError(request.spec_path + ": no run folder given (--out DIR)");
  const RunSpec spec = load_run_spec(request.spec_path);
  const auto problem = run::make_run_problem(spec, comm);
  const nlohmann::json resolved = spec.resolved();
  const std::string run_dir = request.out_dir;
  const RunPaths paths(run_dir);

  std::optional<LoadedCheckpoint> loaded;
  if (request.restart) {
    // Newest first; one that cannot be read (a junk or damaged file) is skipped, saying so, in favour
    // of the next older one. Every rank reads the same file, so every rank skips the same ones.
    const auto candidates = checkpoints_newest_first(paths.checkpoints);
    for (const auto& candidate : candidates) {
      try {
        loaded = read_checkpoint(candidate, comm);
      } catch (const std::exception& error) {
        if (rank == 0)
          std::cerr << "deflect: skipping checkpoint " << candidate << " (" << error.what()
                    << "); trying the next older one\n";
        continue;
      }
      check_restart_compatible(loaded->content.spec, resolved, spec.path, candidate);
      if (rank == 0 && candidate != candidates.front())
        std::cerr << "deflect: restarting from " << candidate << " (the newest readable checkpoint)\n";
      break;
    }
  }

  run::check_run_folder_is_ours(run_dir, spec.path, loaded.has_value());
  if (rank == 0) {
    fs::create_directories(run_dir);
    remove_previous_outputs(paths, loaded.has_value());
    run::write_json_atomically(paths.run_json, resolved);
  }
  MPI_Barrier(comm);

  const RunControls& controls = spec.controls;
  LoopState loop = loaded ? LoopState::from_json(loaded->content.loop) : LoopState{};
  if (loaded) ++loop.restarts;
  const output::RunMetadata metadata{resolved, version_string, git_revision, problem->name()};

  Simulation simulation(comm, problem->box(), spec.numerics, problem->materials(),
                        loaded ? std::move(loaded->particles) : problem->initial_particles());
  const auto segment_start = Clock::now();
  auto wall_time = [&] { return loop.wall_time_s + std::chrono::duration<double>(Clock::now() - segment_start).count(); };
  run::ProgressLine progress(request.progress && rank == 0, controls.t_end_s);

  RunStatus status = RunStatus::finished;
  std::string reason = "reached t_end";
  nlohmann::json metrics;
  std::string last_checkpoint;
  bool collective_state_ok = true;

  auto checkpoint = [&] {
    CheckpointContent content{simulation.clock(), loop.to_json(), resolved};
    content.loop["wall_time_s"] = wall_time();
    last_checkpoint = write_checkpoint(paths.checkpoints, simulation, content, controls.keep_checkpoints);
    simulation.request_pair_rebuild();  // a restart from here rebuilds at the next step too
  };

  try {
    if (loaded) simulation.resume(loaded->content.clock);
    else simulation.initialise();

    std::vector<output::HistoryWriter::Column> columns{{"time", "s"}};
    for (auto& column : problem->columns()) columns.push_back(column);
    columns.insert(columns.end(), {{"step", "1"}, {"dt", "s"}, {"wall_time", "s"}});
    output::HistoryWriter history(paths.history, columns, metadata, rank == 0, loaded.has_value(),
                                  loaded ? loaded->content.clock.time : 0.0);
    auto write_history_row = [&] {
      std::vector<double> row{simulation.time()};
      for (double value : problem->sample(simulation)) row.push_back(value);
      row.insert(row.end(), {static_cast<double>(simulation.step_count()), simulation.dt(), wall_time()});
      // A diagnostic that is no longer a number (overflowed energy, a NaN velocity) ends the run: nothing
      // after it could be trusted, and a run must not "finish" with a null ΔV.
      for (std::size_t k = 0; k < row.size(); ++k) {
        if (std::isfinite(row[k])) continue;
        std::ostringstream why;
        why << "diagnostic '" << columns[k].name << "' is not finite (" << row[k] << ") at t = " << simulation.time()
            << " s, step " << simulation.step_count() << " (history column " << k + 1 << ")";
        throw SimulationError(why.str());
      }
      history.append(row);
      loop.history_last_step = simulation.step_count();
      loop.history_next_index = next_index(simulation.time(), controls.history_interval_s);
    };
    long snapshot_last_step = -1;
    auto write_snapshot_if_due = [&](bool force) {
      if (controls.snapshot_interval_s <= 0.0) return;
      if (!force && !due(simulation.time(), loop.snapshot_next_index, controls.snapshot_interval_s)) return;
      // The closing snapshot is forced, but one written at this very step already shows that state.
      if (force && snapshot_last_step == simulation.step_count()) return;
      write_snapshot_file(paths, simulation, loop.snapshot_next_index, metadata, *problem);
      snapshot_last_step = simulation.step_count();
      loop.snapshot_next_index = std::max(loop.snapshot_next_index + 1,
                                          next_index(simulation.time(), controls.snapshot_interval_s));
    };

    const std::vector<double> measurement_times = problem->measurement_times_s();
    auto measure_if_due = [&] {
      while (loop.measurement_next < measurement_times.size() &&
             simulation.time() >= measurement_times[loop.measurement_next] * (1.0 - 1e-12)) {
        loop.measurements.push_back(problem->measure(simulation));
        ++loop.measurement_next;
      }
    };

    if (!loaded) {
      write_history_row();
      measure_if_due();
      write_snapshot_if_due(false);
    }
    // A stop requested during set-up (spec, particles, neighbours) is honoured before the first step,
    // with a checkpoint of the initial state, as the contract promises for any SIGTERM.
    if (stop_signalled_anywhere(simulation.domain(), request)) throw StopRequested{};
    auto last_checkpoint_wall = Clock::now();
    simulation.advance_to(controls.t_end_s, [&](const Simulation& s) {
      if (due(s.time(), loop.history_next_index, controls.history_interval_s)) write_history_row();
      write_snapshot_if_due(false);
      measure_if_due();
      progress.update(s.time(), s.dt(), s.step_count());
      // One reduction per step makes every rank take the same decision (stop, checkpoint).
      const bool stop_here = request.should_stop && request.should_stop();
      const bool wall_due = rank == 0 && controls.checkpoint_interval_wall_s > 0.0 &&
                            std::chrono::duration<double>(Clock::now() - last_checkpoint_wall).count() >=
                                controls.checkpoint_interval_wall_s;
      const auto votes = s.domain().sum(std::vector<double>{stop_here ? 1.0 : 0.0, wall_due ? 1.0 : 0.0});
      if (votes[0] > 0.0) throw StopRequested{};
      const bool step_due = controls.checkpoint_interval_steps > 0 && s.step_count() % controls.checkpoint_interval_steps == 0;
      if (votes[1] > 0.0 || step_due) {
        checkpoint();
        last_checkpoint_wall = Clock::now();
      }
      if (controls.max_steps > 0 && s.step_count() >= controls.max_steps && s.time() < controls.t_end_s * (1 - 1e-12))
        throw SimulationError("step limit reached: " + std::to_string(s.step_count()) + " steps (controls/max_steps) at t = " +
                              std::to_string(s.time()) + " s");
    });
    if (loop.history_last_step != simulation.step_count()) write_history_row();
    if (controls.snapshot_interval_s > 0.0) write_snapshot_if_due(true);
    // Checked before the final checkpoint, so a broken end state is not kept as one.
    metrics = problem->final_metrics(simulation);
    if (const auto bad = first_non_finite_metric(metrics))
      throw SimulationError("final metric '" + *bad + "' is not finite at t = " + std::to_string(simulation.time()) + " s");
    if (controls.final_checkpoint) checkpoint();
  } catch (const StopRequested&) {
    status = RunStatus::stopped;
    reason = "stop requested (SIGTERM or the launcher) at t = " + std::to_string(simulation.time()) + " s";
    // No row is added at the stop time: the restart writes the rows an uninterrupted run would.
    checkpoint();
    metrics = problem->final_metrics(simulation);
  } catch (const SimulationError& error) {
    status = RunStatus::failed;
    reason = error.what();
    metrics = failed_metrics(simulation.time());
  } catch (const std::exception& error) {
    // I/O and other errors may have happened on one rank only: no more collectives after this.
    status = RunStatus::failed;
    reason = std::string("error: ") + error.what();
    metrics = failed_metrics(simulation.time());
    collective_state_ok = false;
  }
  progress.finish();

  const std::int64_t particles =
      collective_state_ok ? simulation.domain().sum(static_cast<std::int64_t>(simulation.particles().n_owned())) : -1;
  // Owned particles updated over the run (this session of it, since the start or the restart):
  // steps x particles without time bins, the active ones summed over sub-steps with them.
  const double particle_updates =
      collective_state_ok ? simulation.domain().sum(static_cast<double>(simulation.statistics().total_particle_updates)) : -1.0;
  nlohmann::json result = {
      {"status", status_name(status)},
      {"reason", reason},
      {"metrics", metrics},
      {"wall_time_s", wall_time()},
      {"particles", particles >= 0 ? nlohmann::json(particles) : nlohmann::json(nullptr)},
      {"ranks", size},
      {"threads", max_threads()},
      {"steps", simulation.step_count()},
      {"substeps", simulation.statistics().total_substeps},
      {"particle_updates", particle_updates >= 0 ? nlohmann::json(particle_updates) : nlohmann::json(nullptr)},
      {"restarts", loop.restarts},
      {"problem", problem->name()},
      {"measurements", loop.measurements},
      {"setup", problem->setup_summary()},
      {"checkpoint", last_checkpoint.empty() ? nlohmann::json(nullptr)
                                             : nlohmann::json(fs::path(last_checkpoint).filename().string())},
      {"deflect_version", version_string},
      {"git_revision", git_revision}};
  // result.json is written last: its presence says the run ended.
  if (rank == 0) run::write_json_atomically(paths.result, result);
  if (collective_state_ok) MPI_Barrier(comm);

  SolveResult out;
  out.status = status;
  out.reason = reason;
  out.result = std::move(result);
  out.run_dir = run_dir;
  return out;
}

}  // namespace deflect::solver
