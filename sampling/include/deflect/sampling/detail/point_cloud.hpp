#pragma once
// nanoflann dataset adaptors over deflect point storage.
#include <nanoflann.hpp>

#include <cstddef>
#include <vector>

#include "deflect/sampling/parameter_space.hpp"

namespace deflect::sampling::detail {

/// Read-only view of a PointSet (rows = points).
struct PointSetCloud {
  const PointSet& points;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points.rows()); }
  [[nodiscard]] double kdtree_get_pt(std::size_t row, std::size_t dim) const {
    return points(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(dim));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

/// Growing flat storage for the dynamic index used by Mitchell's generator.
struct GrowingCloud {
  std::size_t dimension = 0;
  std::vector<double> coordinates;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return coordinates.size() / dimension; }
  [[nodiscard]] double kdtree_get_pt(std::size_t row, std::size_t dim) const { return coordinates[row * dimension + dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

using StaticTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointSetCloud>,
                                                       PointSetCloud, -1, std::size_t>;
using DynamicTree = nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<double, GrowingCloud>,
                                                               GrowingCloud, -1, std::size_t>;

}  // namespace deflect::sampling::detail
