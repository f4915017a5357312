#pragma once
// The campaign's translators into the store's records: the solver's result.json (run contract)
// and the extrapolation's fits. The store holds records; what the other libraries write is read
// here, so db/ depends on neither the solver's output format nor the extrapolation.
#include "deflect/db/records.hpp"
#include "deflect/extrapolate/history_fit.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace deflect::campaign {

/// The metrics of a result.json (docs/run-contract.md) as a MetricsRecord (run_id 0, no ∞ values).
/// Throws std::invalid_argument naming the key when a present metric is neither a number nor null.
[[nodiscard]] db::MetricsRecord metrics_from_result_json(const nlohmann::json& result);

/// A fit as the store keeps it, its coefficient covariance included (+inf where singular).
[[nodiscard]] db::FitRecord fit_record(const extrapolate::HistoryFit& fit, std::string quantity);

}  // namespace deflect::campaign
