// The campaign's translators into store records (campaign/translate.hpp): result.json metrics, and
// fits whose coefficient covariance reaches the database whole.
#include "deflect/campaign/translate.hpp"
#include "deflect/db/store.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace deflect;

TEST_CASE("translate: result.json metrics, null stays null, a wrong type names its key", "[translate]") {
  const auto m = campaign::metrics_from_result_json(nlohmann::json::parse(R"({
      "status": "finished", "reason": "t_end reached",
      "metrics": {"delta_v_m_s": -0.0195, "beta": 2.9, "crater_depth_m": null, "simulated_time_s": 0.5},
      "particles": 20000, "ranks": 2, "steps": 900})"));
  CHECK(m.status == "finished");
  CHECK(m.delta_v_m_s.value() == -0.0195);
  CHECK(m.beta.value() == 2.9);
  CHECK_FALSE(m.crater_depth_m.has_value());
  CHECK(m.particles.value() == 20000);
  CHECK(m.result.at("reason") == "t_end reached");  // kept verbatim
  const auto refusal = [](const char* text) -> std::string {
    try {
      (void)campaign::metrics_from_result_json(nlohmann::json::parse(text));
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  CHECK(refusal(R"({"metrics": {"beta": "x"}})").find("/metrics/beta") != std::string::npos);
  CHECK(refusal(R"({"steps": 1.5})").find("/steps") != std::string::npos);
  CHECK_THROWS(campaign::metrics_from_result_json(nlohmann::json::array()));
}

TEST_CASE("translate: a fit's covariance survives the trip into the database", "[translate][db]") {
  std::vector<double> t, y;
  for (int k = 1; k <= 40; ++k) {
    t.push_back(0.01 * k);
    y.push_back(-0.02 * (1.0 - std::exp(-t.back() / 0.1)) + 1e-6 * std::sin(3.1 * k));
  }
  const auto fit = extrapolate::fit_history(t, y);
  REQUIRE(fit.chosen);
  const auto record = campaign::fit_record(fit, "delta_v");
  REQUIRE(record.covariance.size() == static_cast<std::size_t>(fit.chosen->covariance.rows()));

  auto store = db::Store::open_memory();
  db::CampaignRecord c;
  c.name = "translate";
  c.axis_names = {"x"};
  const auto campaign_id = store.create_campaign(c);
  db::PhaseRecord phase;
  phase.campaign_id = campaign_id;
  phase.name = std::string("search");
  db::ScanRecord scan;
  scan.campaign_id = campaign_id;
  scan.phase_id = store.add_phase(phase);
  db::RunRecord run;
  run.campaign_id = campaign_id;
  run.scan_id = store.add_scan(scan);
  run.parameters = {{"x", 1.0}};
  const auto id = store.add_run(run);
  store.mark_submitted(id, db::JobInfo{}, "runs/1");
  store.mark_running(id, db::JobInfo{});
  db::RunOutcome outcome;
  outcome.state = db::RunState::finished;
  outcome.fits = {record};
  outcome.metrics = db::MetricsRecord{};
  store.finish_run(id, outcome);

  const auto back = store.fit(id, "delta_v");
  REQUIRE(back);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < fit.chosen->covariance.rows(); ++i)
    for (Eigen::Index j = 0; j < fit.chosen->covariance.cols(); ++j) {
      const double a = fit.chosen->covariance(i, j), b = back->covariance.at(i).at(j);
      if (std::isinf(a)) CHECK(std::isinf(b));
      else worst = std::max(worst, std::abs(a - b) / std::max(std::abs(a), 1e-300));
    }
  std::cout << "covariance round trip: " << back->covariance.size() << " rows, largest relative difference " << worst << "\n";
  CHECK(worst == 0.0);
  CHECK(back->model == extrapolate::model_name(fit.chosen->model));
  CHECK(back->asymptote.value() == fit.asymptote);
}
