#pragma once
// TEST DOUBLE of `deflect solve`: a model solver that implements the run contract (history.h5 +
// its csv sidecar through HistoryWriter, checkpoint/, result.json written last, SIGTERM → stopped,
// --restart) with an analytic, smooth ΔV(params, t) instead of a simulation, so the campaign's
// mechanics can be tested in seconds. Nothing outside tests/ uses it.
//
// Its spec section "model" (ignored keys elsewhere are left alone):
//   "offset_m_s": ΔV∞ at the origin,  "terms": [{"pointer", "weight_m_s", "log10": bool, "reference"}]
//       ΔV∞ = offset + Σ weight · g(value at pointer), g(v) = log10(v / reference) or (v − reference)
//   "tau_s": rise time (ΔV(t) = ΔV∞ (1 − exp(−t/τ)) + noise),  "noise_m_s": amplitude of a
//       deterministic pseudo-noise (a hash of the row and the parameters),
//   "seconds_per_row": wall-clock sleep per history row,  "checkpoint_every_rows",
//   "crash_once_at_row": the first attempt kills itself (SIGKILL) on reaching this row,
//   "fail_when": {"pointer", "above"}: the run fails (status failed, exit 3) when the value exceeds.
// Simulated time: /controls/t_end_s and /controls/history_interval_s.
#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace deflect::test {

struct ModelSolveRequest {
  std::string spec_path;
  std::string out_dir;   // empty: the spec's folder
  bool restart = false;
};

/// Runs the model; returns the exit status `deflect solve` would (0 finished/stopped, 2 bad spec, 3 failed).
int run_model_solver(const ModelSolveRequest& request, const std::function<bool()>& should_stop);

/// The exact ΔV∞ the model converges to for a spec (the "truth" tests compare against).
double model_delta_v_inf(const nlohmann::json& spec);
/// ΔV(t) without noise.
double model_delta_v(const nlohmann::json& spec, double t_s);

}  // namespace deflect::test
