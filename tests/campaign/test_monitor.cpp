// Monitoring: reading growing (and damaged) histories, and the early-stop rule.
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/config.hpp"
#include "deflect/campaign/monitor.hpp"
#include "deflect/solver/output.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace deflect::campaign;
using nlohmann::json;

namespace {

CampaignConfig model_config() {
  return campaign_config_from_json(deflect::test::model_campaign_document("/bin/true"), "campaign.json");
}

// ΔV(t) = dv_inf (1 − exp(−t/τ)) + noise, sampled like the model solver.
RunHistory synthetic(double dv_inf, std::size_t rows, double noise_m_s, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise_m_s);
  RunHistory h;
  for (std::size_t r = 0; r < rows; ++r) {
    const double t = 0.02 * static_cast<double>(r);
    h.time_s.push_back(t);
    h.delta_v_m_s.push_back(dv_inf * (1.0 - std::exp(-t / 0.1)) + gauss(rng));
  }
  return h;
}

}  // namespace

TEST_CASE("early stop fires for a run clearly outside the window, never for one inside", "[monitor]") {
  const auto config = model_config();  // window [-0.021, -0.019] m/s, 3 sigma, t >= 0.2 s, every 5 rows
  const auto far = synthetic(-0.030, 51, 2e-5, 1);
  const auto verdict = early_stop_verdict(far, config);
  REQUIRE(verdict);
  INFO("decided at t = " << verdict->decision_time_s << " s with dV_inf = " << verdict->delta_v_inf_m_s << " +- "
                         << verdict->delta_v_inf_stderr_m_s);
  std::cout << "monitor: far run (dV_inf -0.030 m/s) stopped at t = " << verdict->decision_time_s
            << " s, extrapolated " << verdict->delta_v_inf_m_s << " +- " << verdict->delta_v_inf_stderr_m_s
            << " m/s, error " << std::abs(verdict->delta_v_inf_m_s + 0.030) << " m/s\n";
  CHECK(verdict->decision_rows == 15);  // the first prefix of k*5 rows with >= 10 rows and t >= 0.2 s
  CHECK(verdict->decision_time_s >= config.early_stop.min_simulated_time_s);
  CHECK(std::abs(verdict->delta_v_inf_m_s + 0.030) < 5.0 * verdict->delta_v_inf_stderr_m_s + 1e-5);
  CHECK(verdict->describe(config).find("outside the target window") != std::string::npos);

  for (double inside : {-0.0200, -0.0192, -0.0208}) {
    CHECK_FALSE(early_stop_verdict(synthetic(inside, 51, 2e-5, 2), config));
  }
  // Just outside, but within the 3-sigma margin of a noisy history: no verdict either.
  CHECK_FALSE(early_stop_verdict(synthetic(-0.0212, 51, 5e-4, 3), config));

  auto off = config;
  off.early_stop.enabled = false;
  CHECK_FALSE(early_stop_verdict(far, off));
}

TEST_CASE("the verdict does not depend on when the monitor looked", "[monitor]") {
  const auto config = model_config();
  std::mt19937 rng(42);
  for (double dv_inf : {-0.030, -0.0225, -0.017, -0.020}) {
    const auto full = synthetic(dv_inf, 51, 2e-5, 7);
    const auto once = early_stop_verdict(full, config);
    // Look at the growing history in random chunks, as a monitor with irregular polls would.
    RunHistory growing;
    std::size_t evaluated = 0;
    std::optional<EarlyStopVerdict> incremental;
    std::size_t r = 0;
    while (r < full.rows() && !incremental) {
      const std::size_t chunk = 1 + rng() % 9;
      for (std::size_t k = 0; k < chunk && r < full.rows(); ++k, ++r) {
        growing.time_s.push_back(full.time_s[r]);
        growing.delta_v_m_s.push_back(full.delta_v_m_s[r]);
      }
      incremental = evaluate_early_stop(growing, config, evaluated);
    }
    INFO("dV_inf " << dv_inf);
    REQUIRE(once.has_value() == incremental.has_value());
    if (once) {
      CHECK(once->decision_rows == incremental->decision_rows);
      CHECK(once->delta_v_inf_m_s == incremental->delta_v_inf_m_s);  // bit for bit
    }
  }
}

TEST_CASE("histories are read while they grow, with a torn last line and a repeated row", "[monitor]") {
  deflect::test::TempDir dir("monitor");
  CHECK_FALSE(read_run_history(dir.path()));  // nothing yet
  {
    deflect::solver::output::HistoryWriter writer((dir / "history.h5").string(),
                                                  {{"time", "s"}, {"delta_v", "m/s"}, {"beta", "1"}}, {}, true);
    for (int r = 0; r < 6; ++r) {
      const std::vector<double> row = {0.1 * r, -0.001 * r, 1.0 + r};
      writer.append(row);
    }
  }
  const auto csv = dir / "history.h5.csv";
  auto h = read_run_history(dir.path());
  REQUIRE(h);
  CHECK(h->rows() == 6);
  CHECK(h->samples[5].delta_v_m_s == -0.005);
  CHECK(h->samples[5].beta == 6.0);
  // A row cut by a crash in the middle of its write, and a row repeated by a restart.
  {
    std::ofstream out(csv, std::ios::app);
    out << "0.5,-0.005,6\n0.6,-0.0";
  }
  h = read_run_history(dir.path());
  REQUIRE(h);
  CHECK(h->rows() == 6);
  // Garbage in the middle is an unreadable history: reported, not silently used.
  {
    std::ofstream out(csv, std::ios::app);
    out << "\nnot,a,number\n0.7,-0.007,8\n";
  }
  CHECK_THROWS_AS(read_run_history(dir.path()), std::runtime_error);
}
