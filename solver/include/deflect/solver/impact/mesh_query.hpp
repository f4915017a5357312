#pragma once
// Fast geometric queries against a closed triangle mesh: inside/outside, unsigned and signed
// distance, closest point. Built once per shape (the original surface of the target) and shared.
//
// Inside: parity of the crossings of a ray along +z, with the facets binned in a 2D grid over x, y.
// The point-in-projected-triangle test evaluates each edge's orientation from its canonical
// (lower index first) vertex order and breaks exact ties by a symbolic perturbation of the query
// point, so a ray through an edge or a vertex is counted by exactly one of the facets that share
// it: the parity is exact for any closed mesh, with no random re-casting.
// Distance: an axis-aligned bounding-box tree (median split) with closest-point-on-triangle leaves.
#include "deflect/solver/impact/mesh.hpp"

#include <cstdint>
#include <vector>

namespace deflect::solver::impact {

struct ClosestPoint {
  double distance = 0;  // [m]
  Vec3 point = Vec3::Zero();
  std::uint32_t triangle = 0;
};

class MeshQuery {
 public:
  /// The mesh must be closed (require_closed_outward); it is copied.
  explicit MeshQuery(TriangleMesh mesh);

  const TriangleMesh& mesh() const { return mesh_; }
  bool inside(const Vec3& p) const;
  ClosestPoint closest(const Vec3& p) const;
  double distance(const Vec3& p) const { return closest(p).distance; }
  /// Negative inside, positive outside [m].
  double signed_distance(const Vec3& p) const;
  /// True when some facet is closer than `radius` (stops at the first one found).
  bool any_within(const Vec3& p, double radius) const;
  /// Unit outward normal of one facet.
  Vec3 facet_normal(std::uint32_t triangle) const;
  /// Area-weighted mean outward normal of the facets whose closest point lies within `radius` of p.
  Vec3 mean_normal(const Vec3& p, double radius) const;

 private:
  struct Node {
    Vec3 lower, upper;
    std::uint32_t first = 0;  // leaf: first index into order_; inner: index of the left child
    std::uint32_t count = 0;  // leaf: number of triangles; 0 for an inner node (right = left + 1)
  };
  void build_grid();
  void build_tree();
  void build_node(std::uint32_t index, std::uint32_t begin, std::uint32_t end, const std::vector<Vec3>& centres);
  int crossing(std::uint32_t triangle, const Vec3& p) const;  // 1 if the +z ray from p crosses it
  template <class Visit>
  void visit_near(const Vec3& p, double& radius_squared, Visit&& visit) const;

  TriangleMesh mesh_;
  // 2D grid over (x, y): facets per cell in CSR form.
  Vec3 lower_, upper_;
  int nx_ = 1, ny_ = 1;
  double cell_x_ = 1, cell_y_ = 1;
  std::vector<std::uint32_t> cell_start_, cell_facets_;
  // Bounding-box tree.
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
};

}  // namespace deflect::solver::impact
