// TEST DOUBLE of `deflect solve` (model_solver.hpp): analytic ΔV(t) through the run contract.
#include "model_solver.hpp"

#include "deflect/solver/output.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

namespace deflect::test {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double at(const json& spec, const std::string& pointer) { return spec.at(json::json_pointer(pointer)).get<double>(); }

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Deterministic pseudo-noise in [-1, 1] for one row of one parameter set.
double noise(double dv_inf, long row) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &dv_inf, sizeof(bits));
  return static_cast<double>(mix(bits ^ mix(static_cast<std::uint64_t>(row))) >> 11) * 0x1.0p-53 * 2.0 - 1.0;
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
  }
  fs::rename(tmp, path);
}

}  // namespace

double model_delta_v_inf(const json& spec) {
  const json& model = spec.at("model");
  double dv = model.value("offset_m_s", 0.0);
  for (const auto& term : model.value("terms", json::array())) {
    const double v = at(spec, term.at("pointer").get<std::string>());
    const double reference = term.value("reference", term.value("log10", false) ? 1.0 : 0.0);
    const double g = term.value("log10", false) ? std::log10(v / reference) : v - reference;
    dv += term.at("weight_m_s").get<double>() * g;
  }
  return dv;
}

double model_delta_v(const json& spec, double t_s) {
  const double tau = spec.at("model").value("tau_s", 0.1);
  return model_delta_v_inf(spec) * (1.0 - std::exp(-t_s / tau));
}

int run_model_solver(const ModelSolveRequest& request, const std::function<bool()>& should_stop) {
  const auto start = std::chrono::steady_clock::now();
  json spec;
  try {
    std::ifstream in(request.spec_path);
    spec = json::parse(in);
    (void)model_delta_v_inf(spec);
    (void)at(spec, "/controls/t_end_s");
  } catch (const std::exception& e) {
    std::cerr << "model solver: config error: " << request.spec_path << ": " << e.what() << "\n";
    return 2;
  }
  const fs::path out = request.out_dir.empty() ? fs::path(request.spec_path).parent_path() : fs::path(request.out_dir);
  fs::create_directories(out / "checkpoint");
  const json& model = spec.at("model");
  const double t_end = at(spec, "/controls/t_end_s");
  const double interval = spec.at("controls").value("history_interval_s", t_end / 50.0);
  const double noise_amplitude = model.value("noise_m_s", 0.0);
  const double seconds_per_row = model.value("seconds_per_row", 0.0);
  const long checkpoint_every = model.value("checkpoint_every_rows", 5L);
  const long crash_row = model.value("crash_once_at_row", -1L);
  const long rows_total = std::lround(t_end / interval);
  const double dv_inf = model_delta_v_inf(spec);
  const double tau = model.value("tau_s", 0.1);

  long first_row = 0;
  const fs::path checkpoint = out / "checkpoint" / "state.json";
  if (request.restart && fs::exists(checkpoint)) {
    std::ifstream in(checkpoint);
    first_row = json::parse(in).at("next_row").get<long>();
  }
  const double resume_after = first_row > 0 ? (first_row - 1) * interval : -1.0;
  std::vector<solver::output::HistoryWriter::Column> columns = {
      {"time", "s"},          {"delta_v", "m/s"}, {"beta", "1"},
      {"asteroid_mass", "kg"}, {"ejecta_mass", "kg"}, {"damaged_mass_fraction", "1"},
      {"total_energy", "J"},   {"step", "1"},      {"dt", "s"}};
  solver::output::RunMetadata metadata{spec, "model-solver", "", "model"};
  solver::output::HistoryWriter history((out / "history.h5").string(), columns, metadata, true, first_row > 0,
                                        resume_after);

  const auto write_result = [&](const std::string& status, const std::string& reason, long rows_done) {
    const double t = rows_done > 0 ? (rows_done - 1) * interval : 0.0;
    const double dv = dv_inf * (1.0 - std::exp(-t / tau));
    json result = {{"status", status},
                   {"reason", reason},
                   {"metrics",
                    {{"delta_v_m_s", dv},
                     {"beta", 1.0 + 2.0 * (1.0 - std::exp(-t / tau))},
                     {"asteroid_mass_kg", 6e8},
                     {"initial_asteroid_mass_kg", 6e8},
                     {"ejecta_mass_kg", 1e5 * (1.0 - std::exp(-t / tau))},
                     {"damaged_mass_fraction", 0.1},
                     {"crater_width_x_m", nullptr},
                     {"crater_width_y_m", nullptr},
                     {"crater_depth_m", nullptr},
                     {"simulated_time_s", t}}},
                   {"wall_time_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
                   {"particles", 0},
                   {"ranks", 1},
                   // What the launcher set for the job's threads (tests of the core budget read it).
                   {"omp_num_threads", std::getenv("OMP_NUM_THREADS") ? std::getenv("OMP_NUM_THREADS") : ""},
                   {"steps", rows_done},
                   {"deflect_version", "model-solver (test double)"}};
    write_atomically(out / "result.json", result.dump(2));
  };
  const auto save_checkpoint = [&](long next_row) {
    write_atomically(checkpoint, json{{"next_row", next_row}}.dump());
  };

  if (model.contains("fail_when")) {
    const auto& rule = model["fail_when"];
    if (at(spec, rule.at("pointer").get<std::string>()) > rule.at("above").get<double>()) {
      write_result("failed", "model failure: " + rule.at("pointer").get<std::string>() + " above " +
                                 rule.at("above").dump(), 0);
      return 3;
    }
  }
  for (long row = first_row; row <= rows_total; ++row) {
    if (row == crash_row && !fs::exists(out / "crashed.marker")) {
      std::ofstream(out / "crashed.marker") << "crashed once at row " << row << "\n";
      ::kill(::getpid(), SIGKILL);
    }
    if (should_stop && should_stop()) {
      save_checkpoint(row);
      write_result("stopped", "stop requested", row);
      return 0;
    }
    const double t = row * interval;
    const double shape = 1.0 - std::exp(-t / tau);
    const double dv = dv_inf * shape + noise_amplitude * noise(dv_inf, row);
    const std::vector<double> values = {t, dv, 1.0 + 2.0 * shape, 6e8, 1e5 * shape, 0.1, 1e9, static_cast<double>(row),
                                        interval};
    history.append(values);
    if (checkpoint_every > 0 && (row + 1) % checkpoint_every == 0) save_checkpoint(row + 1);
    if (seconds_per_row > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds_per_row));
  }
  save_checkpoint(rows_total + 1);
  write_result("finished", "reached t_end", rows_total + 1);
  return 0;
}

}  // namespace deflect::test
