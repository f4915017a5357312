// The one success rule (campaign/outcome.hpp): every command that counts or lists successful runs
// counts the same runs, including runs whose ΔV∞ is not trustworthy and runs whose ΔV at the end
// lies in the window while their ΔV∞ does not (where `campaign run` and `query` once disagreed).
#include "deflect/campaign/outcome.hpp"
#include "deflect/campaign/query.hpp"
#include "deflect/campaign/report.hpp"
#include "deflect/campaign/status.hpp"

#include "test_query_support.hpp"

#include <catch2/catch.hpp>

#include <iostream>

using namespace deflect;
using db::RunState;

namespace {

// Target −0.01972 ± 0.0007 m/s (query_test_campaign).
std::vector<campaign::test::RunOutputs> mixed_runs() {
  using R = campaign::test::RunOutputs;
  return {
      // success: trustworthy ΔV∞ inside (ΔV at the end, 0.9 ΔV∞, is outside: the end value is not the rule)
      R{1e7, 1e10, 0.2, RunState::finished, -0.0197, 6e8, 10, 0.1, 30},
      R{2e7, 1e10, 0.2, RunState::finished, -0.0200, 6e8, 10, 0.1, 30},
      // undecided: ΔV∞ inside but not trustworthy
      R{3e7, 1e10, 0.2, RunState::finished, -0.0197, 6e8, 10, 0.1, 30, false},
      // undecided: ΔV at the end inside, untrustworthy ΔV∞ outside
      R{4e7, 1e10, 0.2, RunState::finished, -0.0300, 6e8, 10, 0.1, 30, false, -0.0197},
      // miss: trustworthy ΔV∞ outside although the end value is inside
      R{5e7, 1e10, 0.2, RunState::finished, -0.0300, 6e8, 10, 0.1, 30, true, -0.0197},
      // not judged: stopped early or failed, whatever their values
      R{6e7, 1e10, 0.2, RunState::stopped_early, -0.0197, 6e8, 10, 0.1, 5},
      R{7e7, 1e10, 0.2, RunState::failed, -0.0197, 6e8, 10, 0.1, 5},
  };
}

}  // namespace

TEST_CASE("success rule: the verdict of each kind of run", "[outcome]") {
  const auto record = campaign::test::query_test_campaign();
  db::MetricsRecord m;
  m.delta_v_m_s = -0.0197;
  m.delta_v_inf_m_s = -0.030;
  db::FitRecord fit;
  fit.trustworthy = true;
  const auto trusted = campaign::best_delta_v(m, fit);
  CHECK(trusted.basis == campaign::DeltaVBasis::extrapolated);
  CHECK(*trusted.value == -0.030);
  CHECK(campaign::judge_run(record, RunState::finished, trusted) == campaign::Verdict::miss);
  fit.trustworthy = false;
  const auto at_end = campaign::best_delta_v(m, fit);
  CHECK(at_end.basis == campaign::DeltaVBasis::end_of_run);
  CHECK(*at_end.value == -0.0197);
  CHECK(campaign::judge_run(record, RunState::finished, at_end) == campaign::Verdict::undecided);
  CHECK(campaign::best_delta_v(m, std::nullopt).basis == campaign::DeltaVBasis::end_of_run);
  m.delta_v_inf_m_s = -0.0197;
  fit.trustworthy = true;
  CHECK(campaign::judge_run(record, RunState::finished, campaign::best_delta_v(m, fit)) == campaign::Verdict::success);
  CHECK(campaign::judge_run(record, RunState::stopped_early, campaign::best_delta_v(m, fit)) ==
        campaign::Verdict::not_judged);
  // The window is inclusive at both edges, and a campaign without one judges nothing.
  CHECK(campaign::in_target_window(-1.0, 0.25, -1.25));
  CHECK(campaign::in_target_window(-1.0, 0.25, -0.75));
  CHECK_FALSE(campaign::in_target_window(-1.0, 0.25, -0.7499));
  auto no_window = record;
  no_window.target_delta_v_m_s.reset();
  CHECK(campaign::judge_run(no_window, RunState::finished, campaign::best_delta_v(m, fit)) == campaign::Verdict::not_judged);
}

TEST_CASE("success rule: query, status and report count the same runs", "[outcome][query][status][report]") {
  auto store = db::Store::open_memory();
  const auto id = store.create_campaign(campaign::test::query_test_campaign());
  campaign::test::add_query_runs(store, id, 0, mixed_runs());

  campaign::QueryOptions successful;
  successful.successful_only = true;
  successful.states.clear();
  const auto queried = campaign::run_query(store, successful);
  const auto status = campaign::campaign_status(store);
  const auto report = campaign::report_data(store, id);
  int undecided_in_query = 0;
  campaign::QueryOptions all;
  all.states.clear();
  for (const auto& row : campaign::run_query(store, all).rows) undecided_in_query += row.verdict == "undecided" ? 1 : 0;
  int undecided_in_report = 0;
  for (const auto& run : report.at("runs")) undecided_in_report += run.at("verdict") == "undecided" ? 1 : 0;

  std::cout << "successes: query " << queried.rows.size() << ", status " << status.totals.successes << ", report "
            << report.at("successful_count") << "; undecided: query " << undecided_in_query << ", status "
            << status.totals.undecided << ", report " << undecided_in_report << "\n";
  CHECK(queried.rows.size() == 2);
  CHECK(status.totals.successes == 2);
  CHECK(report.at("successful_count") == 2);
  CHECK(undecided_in_query == 2);
  CHECK(status.totals.undecided == 2);
  CHECK(undecided_in_report == 2);
  for (const auto& row : queried.rows) {
    CHECK(row.delta_v_extrapolated);
    CHECK(row.run.state == RunState::finished);
  }
}
