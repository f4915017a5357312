#include "deflect/surrogate/candidates.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::surrogate {

CandidateSet generate_candidates(const Predictor& predictor, std::size_t dimension, const UnitPointSampler& sampler,
                                 const CandidateRequest& request) {
  const auto& window = request.window;
  if (!std::isfinite(window.low) || !std::isfinite(window.high) || !(window.low < window.high))
    throw std::invalid_argument("candidate generation: target window [" + std::to_string(window.low) + ", " +
                                std::to_string(window.high) + "] must be finite with low < high");
  if (request.wanted == 0) throw std::invalid_argument("candidate generation: 'wanted' must be positive");
  if (request.max_draws < request.wanted)
    throw std::invalid_argument("candidate generation: max_draws (" + std::to_string(request.max_draws) +
                                ") is below wanted (" + std::to_string(request.wanted) + ")");
  if (!(request.spread_multiplier >= 0.0))
    throw std::invalid_argument("candidate generation: spread_multiplier must be >= 0");
  if (dimension == 0) throw std::invalid_argument("candidate generation: the surrogate has no inputs");
  if (!sampler || !predictor) throw std::invalid_argument("candidate generation: sampler and predictor are required");

  std::vector<double> kept_points, kept_mean, kept_spread;
  std::vector<double> point(dimension);
  CandidateSet result;
  result.wanted = request.wanted;
  while (result.drawn < request.max_draws && kept_mean.size() < request.wanted) {
    sampler(point);
    ++result.drawn;
    const Prediction p = predictor(point);
    const double gap = p.mean < window.low ? window.low - p.mean : (p.mean > window.high ? p.mean - window.high : 0.0);
    if (gap > request.spread_multiplier * p.spread) continue;
    if (request.max_spread && p.spread > *request.max_spread) continue;
    kept_points.insert(kept_points.end(), point.begin(), point.end());
    kept_mean.push_back(p.mean);
    kept_spread.push_back(p.spread);
  }
  const auto found = static_cast<Eigen::Index>(kept_mean.size());
  result.points = Eigen::Map<const Matrix>(kept_points.data(), found, static_cast<Eigen::Index>(dimension));
  result.predictions = Eigen::Map<const Eigen::VectorXd>(kept_mean.data(), found);
  result.spreads = Eigen::Map<const Eigen::VectorXd>(kept_spread.data(), found);
  return result;
}

CandidateSet generate_candidates(const RegressionTree& tree, const UnitPointSampler& sampler,
                                 const CandidateRequest& request) {
  if (tree.empty()) throw std::invalid_argument("candidate generation: the tree is untrained");
  return generate_candidates([&](std::span<const double> p) { return Prediction{tree.predict(p), 0.0}; },
                             tree.dimension(), sampler, request);
}

CandidateSet generate_candidates(const RandomForest& forest, const UnitPointSampler& sampler,
                                 const CandidateRequest& request) {
  if (forest.trees().empty()) throw std::invalid_argument("candidate generation: the forest is untrained");
  return generate_candidates([&](std::span<const double> p) { return forest.predict(p); }, forest.dimension(), sampler,
                             request);
}

}  // namespace deflect::surrogate
