#include "deflect/solver/neighbours.hpp"

#include <nanoflann.hpp>

#include <algorithm>

namespace deflect::solver {

namespace {

struct PointCloud {
  std::span<const Vec3> points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t index, std::size_t dim) const { return points[index][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, 3,
                                                   std::uint32_t>;

/// Whether the pair is recorded from particle i's query (the larger-h member; ties by index).
inline bool owns_pair(std::size_t i, std::size_t j, std::span<const double> h) {
  return h[i] > h[j] || (h[i] == h[j] && i < j);
}

/// A nanoflann result set that keeps only the partners particle `query` records, so no
/// (index, distance) list is built and sorted for the half that would be thrown away.
class OwnedPartners {
 public:
  OwnedPartners(std::size_t query, double radius2, std::span<const double> h, std::size_t n_owned,
                std::vector<std::uint32_t>& out)
      : query_(query), radius2_(radius2), h_(h), query_is_ghost_(query >= n_owned), n_owned_(n_owned), out_(out) {}
  void init() {}
  void clear() { out_.clear(); }
  std::size_t size() const { return out_.size(); }
  bool full() const { return true; }
  double worstDist() const { return radius2_; }
  bool addPoint(double r2, std::uint32_t j) {
    if (r2 < radius2_ && j != query_ && owns_pair(query_, j, h_) && !(query_is_ghost_ && j >= n_owned_)) {
      out_.push_back(j);
    }
    return true;
  }

 private:
  std::size_t query_;
  double radius2_;
  std::span<const double> h_;
  bool query_is_ghost_;
  std::size_t n_owned_;
  std::vector<std::uint32_t>& out_;
};

}  // namespace

void find_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
                double kernel_extent, PairList& pairs) {
  pairs.first.clear();
  pairs.second.clear();
  if (positions.empty()) return;
  PointCloud cloud{positions};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(24));
  tree.buildIndex();

  std::vector<std::uint32_t> partners;
  nanoflann::SearchParams params(32, 0.0f, /*sorted=*/false);
  pairs.first.reserve(positions.size() * 40);
  pairs.second.reserve(positions.size() * 40);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const double radius = kernel_extent * smoothing_lengths[i];
    OwnedPartners result(i, radius * radius, smoothing_lengths, n_owned, partners);
    partners.clear();
    tree.findNeighbors(result, positions[i].data(), params);
    // A fixed order of partners makes every per-particle sum reproducible run to run.
    std::sort(partners.begin(), partners.end());
    for (const auto j : partners) {
      pairs.first.push_back(static_cast<std::uint32_t>(i));
      pairs.second.push_back(j);
    }
  }
}

void find_pairs_brute_force(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                            std::size_t n_owned, double kernel_extent, PairList& pairs) {
  pairs.first.clear();
  pairs.second.clear();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    for (std::size_t j = 0; j < positions.size(); ++j) {
      if (i == j || !owns_pair(i, j, smoothing_lengths)) continue;
      if (i >= n_owned && j >= n_owned) continue;
      const double radius = kernel_extent * smoothing_lengths[i];
      if ((positions[i] - positions[j]).squaredNorm() < radius * radius) {
        pairs.first.push_back(static_cast<std::uint32_t>(i));
        pairs.second.push_back(static_cast<std::uint32_t>(j));
      }
    }
  }
}

}  // namespace deflect::solver
