#include "deflect/sampling/designs.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "deflect/sampling/detail/point_cloud.hpp"

namespace deflect::sampling {
namespace {

Eigen::Index as_index(std::size_t i) { return static_cast<Eigen::Index>(i); }

void require_axes(const ParameterSpace& space) {
  if (space.dimension() == 0) throw std::invalid_argument("design requested on a parameter space with no axes");
}

[[noreturn]] void throw_no_volume(const ParameterSpace& space, const std::vector<std::size_t>& violations) {
  std::size_t worst = 0;
  for (std::size_t c = 1; c < violations.size(); ++c)
    if (violations[c] > violations[worst]) worst = c;
  throw std::runtime_error("the constraints of the parameter space leave (almost) no volume: " +
                           std::to_string(max_consecutive_rejections) +
                           " consecutive uniform draws were rejected, most often by '" +
                           space.constraints().at(worst).text + "'");
}

// Fisher–Yates with the platform-independent index draw.
void shuffle(std::vector<std::size_t>& values, Rng& rng) {
  for (std::size_t i = values.size(); i > 1; --i) std::swap(values[i - 1], values[uniform_index(rng, i)]);
}

}  // namespace

void draw_unit_point(const ParameterSpace& space, Rng& rng, std::span<double> unit_point) {
  require_axes(space);
  if (unit_point.size() != space.dimension())
    throw std::invalid_argument("draw_unit_point: output has " + std::to_string(unit_point.size()) +
                                " coordinates, the space has " + std::to_string(space.dimension()));
  std::vector<std::size_t> violations;
  for (std::size_t attempt = 0; attempt < max_consecutive_rejections; ++attempt) {
    for (auto& coordinate : unit_point) coordinate = unit_uniform(rng);
    if (space.satisfies_unit(unit_point)) return;
    if (violations.empty()) violations.assign(space.constraints().size(), 0);
    const auto physical = space.to_physical(unit_point);
    const std::string violated = space.first_violation(std::span<const double>(physical.data(), physical.size()));
    for (std::size_t c = 0; c < violations.size(); ++c)
      if (space.constraints()[c].text == violated) ++violations[c];
  }
  throw_no_volume(space, violations);
}

PointSet random_design(const ParameterSpace& space, std::size_t n, Rng& rng) {
  require_axes(space);
  PointSet points(as_index(n), as_index(space.dimension()));
  for (Eigen::Index row = 0; row < points.rows(); ++row)
    draw_unit_point(space, rng, std::span<double>(points.row(row).data(), space.dimension()));
  return points;
}

PointSet latin_hypercube(const ParameterSpace& space, std::size_t n, Rng& rng) {
  require_axes(space);
  const std::size_t d = space.dimension();
  // strata[axis][point]: which of the n strata point holds on that axis.
  std::vector<std::vector<std::size_t>> strata(d, std::vector<std::size_t>(n));
  for (auto& column : strata) {
    std::iota(column.begin(), column.end(), std::size_t{0});
    shuffle(column, rng);
  }
  PointSet points(as_index(n), as_index(d));
  const auto draw_in_strata = [&](std::size_t point) {
    for (std::size_t axis = 0; axis < d; ++axis)
      points(as_index(point), as_index(axis)) =
          (static_cast<double>(strata[axis][point]) + unit_uniform(rng)) / static_cast<double>(n);
  };
  const auto valid = [&](std::size_t point) {
    return space.satisfies_unit(std::span<const double>(points.row(as_index(point)).data(), d));
  };
  constexpr int redraws_per_point = 64;
  constexpr std::size_t swap_attempts_per_point = 20'000;
  for (std::size_t point = 0; point < n; ++point) {
    draw_in_strata(point);
    for (int attempt = 0; attempt < redraws_per_point && !valid(point); ++attempt) draw_in_strata(point);
  }
  // Points whose strata cannot satisfy the constraints trade a stratum with a partner; the
  // trade stands only if both end up valid, so earlier fixes are never undone.
  for (std::size_t point = 0; point < n; ++point) {
    std::size_t attempts = 0;
    while (!valid(point)) {
      if (++attempts > swap_attempts_per_point) {
        const Eigen::VectorXd physical =
            space.to_physical(std::span<const double>(points.row(as_index(point)).data(), d));
        throw std::runtime_error("latin_hypercube: could not place " + std::to_string(n) +
                                 " stratified points under the constraints (e.g. '" +
                                 space.first_violation(std::span<const double>(physical.data(), d)) +
                                 "'); use random_design or widen the axes");
      }
      const std::size_t partner = uniform_index(rng, n);
      const std::size_t axis = uniform_index(rng, d);
      if (partner == point) {
        draw_in_strata(point);
        continue;
      }
      const Eigen::VectorXd saved_point = points.row(as_index(point)).transpose();
      const Eigen::VectorXd saved_partner = points.row(as_index(partner)).transpose();
      std::swap(strata[axis][point], strata[axis][partner]);
      std::swap(points(as_index(point), as_index(axis)), points(as_index(partner), as_index(axis)));
      if (valid(point) && valid(partner)) break;
      std::swap(strata[axis][point], strata[axis][partner]);
      points.row(as_index(point)) = saved_point.transpose();
      points.row(as_index(partner)) = saved_partner.transpose();
      draw_in_strata(point);
    }
  }
  return points;
}

PointSet mitchell_design(const ParameterSpace& space, std::size_t n, Rng& rng, std::size_t candidates_per_point,
                         const PointSet& existing) {
  require_axes(space);
  const std::size_t d = space.dimension();
  if (candidates_per_point == 0) throw std::invalid_argument("mitchell_design: candidates_per_point must be positive");
  if (existing.rows() > 0 && static_cast<std::size_t>(existing.cols()) != d)
    throw std::invalid_argument("mitchell_design: existing points have " + std::to_string(existing.cols()) +
                                " coordinates, the space has " + std::to_string(d));
  detail::GrowingCloud cloud{d, {}};
  cloud.coordinates.reserve((static_cast<std::size_t>(existing.rows()) + n) * d);
  for (Eigen::Index row = 0; row < existing.rows(); ++row)
    for (std::size_t axis = 0; axis < d; ++axis) cloud.coordinates.push_back(existing(row, as_index(axis)));
  detail::DynamicTree tree(static_cast<int>(d), cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));

  PointSet result(as_index(n), as_index(d));
  std::vector<double> candidate(d), best(d);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t placed = cloud.kdtree_get_point_count();
    const std::size_t pool = candidates_per_point * std::max<std::size_t>(placed, 1);
    double best_distance = -1.0;
    for (std::size_t c = 0; c < pool; ++c) {
      draw_unit_point(space, rng, candidate);
      double distance_sq = std::numeric_limits<double>::infinity();
      if (placed > 0) {
        std::size_t nearest = 0;
        nanoflann::KNNResultSet<double, std::size_t> result_set(1);
        result_set.init(&nearest, &distance_sq);
        tree.findNeighbors(result_set, candidate.data(), nanoflann::SearchParams());
      }
      if (distance_sq > best_distance) {
        best_distance = distance_sq;
        best = candidate;
      }
    }
    for (std::size_t axis = 0; axis < d; ++axis) result(as_index(i), as_index(axis)) = best[axis];
    cloud.coordinates.insert(cloud.coordinates.end(), best.begin(), best.end());
    tree.addPoints(placed, placed);
  }
  return result;
}

}  // namespace deflect::sampling
