#include "deflect/sampling/best_candidate.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "deflect/sampling/detail/point_cloud.hpp"

namespace deflect::sampling {
namespace {

void require_finite(const PointSet& points, const char* what) {
  if (!points.allFinite()) throw std::invalid_argument(std::string("best-candidate selection: ") + what +
                                                       " contain a non-finite coordinate");
}

}  // namespace

Selection select_best_candidates(const PointSet& candidates, const PointSet& existing, std::size_t k) {
  const auto pool = static_cast<std::size_t>(candidates.rows());
  if (k > pool)
    throw std::invalid_argument("best-candidate selection: asked for " + std::to_string(k) + " points from a pool of " +
                                std::to_string(pool) + " candidates");
  if (existing.rows() > 0 && existing.cols() != candidates.cols())
    throw std::invalid_argument("best-candidate selection: candidates have " + std::to_string(candidates.cols()) +
                                " coordinates, existing points " + std::to_string(existing.cols()));
  require_finite(candidates, "candidates");
  require_finite(existing, "existing points");
  Selection selection;
  if (k == 0) return selection;

  // nearest_sq[i]: squared distance from candidate i to the closest existing-or-picked point.
  std::vector<double> nearest_sq(pool, std::numeric_limits<double>::infinity());
  if (existing.rows() > 0) {
    const detail::PointSetCloud cloud{existing};
    const detail::StaticTree tree(static_cast<int>(existing.cols()), cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    for (std::size_t i = 0; i < pool; ++i) {
      std::size_t nearest = 0;
      nanoflann::KNNResultSet<double, std::size_t> result_set(1);
      result_set.init(&nearest, &nearest_sq[i]);
      tree.findNeighbors(result_set, candidates.row(static_cast<Eigen::Index>(i)).data(), nanoflann::SearchParams());
    }
  }
  std::vector<bool> taken(pool, false);
  for (std::size_t pick = 0; pick < k; ++pick) {
    std::size_t best = pool;
    for (std::size_t i = 0; i < pool; ++i)
      if (!taken[i] && (best == pool || nearest_sq[i] > nearest_sq[best])) best = i;
    taken[best] = true;
    selection.indices.push_back(best);
    selection.nearest_distance.push_back(std::sqrt(nearest_sq[best]));
    const auto chosen = candidates.row(static_cast<Eigen::Index>(best));
    for (std::size_t i = 0; i < pool; ++i) {
      if (taken[i]) continue;
      // Summed in axis order like nanoflann's L2_Simple_Adaptor, so both sources of distance agree bit for bit.
      double distance_sq = 0.0;
      for (Eigen::Index axis = 0; axis < candidates.cols(); ++axis) {
        const double difference = candidates(static_cast<Eigen::Index>(i), axis) - chosen(axis);
        distance_sq += difference * difference;
      }
      if (distance_sq < nearest_sq[i]) nearest_sq[i] = distance_sq;
    }
  }
  return selection;
}

double min_pairwise_distance(const PointSet& points) {
  double best_sq = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (Eigen::Index j = i + 1; j < points.rows(); ++j)
      best_sq = std::min(best_sq, (points.row(i) - points.row(j)).squaredNorm());
  return std::sqrt(best_sq);
}

PointSet take_rows(const PointSet& points, const std::vector<std::size_t>& indices) {
  PointSet result(static_cast<Eigen::Index>(indices.size()), points.cols());
  for (std::size_t r = 0; r < indices.size(); ++r)
    result.row(static_cast<Eigen::Index>(r)) = points.row(static_cast<Eigen::Index>(indices.at(r)));
  return result;
}

}  // namespace deflect::sampling
