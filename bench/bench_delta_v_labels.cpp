// What each finished run's ΔV∞ would be under other extrapolation rules than the one the campaign
// stores: refits every finished search run's history (extrapolate::fit_history, the campaign's own
// call and options) and writes one CSV row per run with both models' asymptote, standard error and
// BIC, the chosen model and whether the fit is trustworthy. bench/delta_v_labels.py reads it to ask
// whether a steadier ΔV∞ (one model always, or the two averaged by their BIC weights) would let the
// early stop's forecast band narrow (docs/campaign.md "Early stop").
//
//   build/bench/bench_delta_v_labels DB.sqlite [DB2.sqlite ...] > labels.csv
#include "deflect/db/store.hpp"
#include "deflect/extrapolate/history_fit.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <vector>

using namespace deflect;

namespace {

void print_model(const std::optional<extrapolate::ModelFit>& fit) {
  if (!fit || !fit->converged || fit->parameters.size() == 0) {
    std::printf(",,,");
    return;
  }
  const auto errors = fit->standard_errors();
  std::printf(",%.17g,%.17g,%.17g", fit->parameters[0], errors.size() > 0 ? errors[0] : NAN, fit->bic);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: bench_delta_v_labels DB.sqlite [DB2.sqlite ...] > labels.csv\n";
    return 2;
  }
  std::printf("database,run_id,exp_c1,exp_c1_stderr,exp_bic,gauss_c1,gauss_c1_stderr,gauss_bic,chosen,trustworthy\n");
  for (int a = 1; a < argc; ++a) {
    const auto store = db::Store::open(argv[a], {.read_only = true});
    const auto record = store.only_campaign();
    for (const auto& run : store.runs(record.id)) {
      if (run.state != db::RunState::finished || run.rerun_of) continue;
      std::vector<double> t, y;
      for (const auto& sample : store.history(run.id)) {
        t.push_back(sample.time_s);
        y.push_back(sample.delta_v_m_s);
      }
      if (t.size() < 4) continue;
      const auto fit = extrapolate::fit_history(t, y);
      std::printf("%s,%lld", argv[a], static_cast<long long>(run.id));
      print_model(fit.exponential);
      print_model(fit.with_gaussian);
      std::printf(",%s,%d\n", fit.chosen ? extrapolate::model_name(fit.chosen->model) : "", fit.trustworthy ? 1 : 0);
    }
  }
  return 0;
}
