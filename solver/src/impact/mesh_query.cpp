#include "deflect/solver/impact/mesh_query.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace deflect::solver::impact {

namespace {

constexpr std::uint32_t leaf_size = 4;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denominator = 1.0 / (va + vb + vc);
  return a + ab * (vb * denominator) + ac * (vc * denominator);
}

double box_distance_squared(const Vec3& p, const Vec3& lower, const Vec3& upper) {
  const Vec3 d = (lower - p).cwiseMax(Vec3::Zero()).cwiseMax(p - upper);
  return d.squaredNorm();
}

// Orientation of p against the directed edge u -> w in the xy plane, with p perturbed by
// (eps, eps^2): never zero unless the edge itself is degenerate in projection.
int perturbed_orientation(const Vec3& u, const Vec3& w, const Vec3& p) {
  const double ex = w.x() - u.x(), ey = w.y() - u.y();
  const double o = ex * (p.y() - u.y()) - ey * (p.x() - u.x());
  if (o > 0) return 1;
  if (o < 0) return -1;
  if (ey != 0) return ey > 0 ? -1 : 1;
  if (ex != 0) return ex > 0 ? 1 : -1;
  return 0;
}

}  // namespace

MeshQuery::MeshQuery(TriangleMesh mesh) : mesh_(std::move(mesh)) {
  build_grid();
  build_tree();
}

void MeshQuery::build_grid() {
  lower_ = Vec3::Constant(1e300);
  upper_ = Vec3::Constant(-1e300);
  for (const Vec3& v : mesh_.vertices) {
    lower_ = lower_.cwiseMin(v);
    upper_ = upper_.cwiseMax(v);
  }
  // About one facet per cell on average: a ray then tests a handful of facets.
  const double wx = std::max(upper_.x() - lower_.x(), 1e-300), wy = std::max(upper_.y() - lower_.y(), 1e-300);
  const double n_cells = std::max<double>(1.0, static_cast<double>(mesh_.triangles.size()));
  const double cell = std::sqrt(wx * wy / n_cells);
  nx_ = std::clamp(static_cast<int>(std::ceil(wx / cell)), 1, 4096);
  ny_ = std::clamp(static_cast<int>(std::ceil(wy / cell)), 1, 4096);
  cell_x_ = wx / nx_;
  cell_y_ = wy / ny_;
  auto cell_range = [&](const std::array<std::uint32_t, 3>& t, int& i0, int& i1, int& j0, int& j1) {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const std::uint32_t v : t) {
      x0 = std::min(x0, mesh_.vertices[v].x());
      x1 = std::max(x1, mesh_.vertices[v].x());
      y0 = std::min(y0, mesh_.vertices[v].y());
      y1 = std::max(y1, mesh_.vertices[v].y());
    }
    i0 = std::clamp(static_cast<int>(std::floor((x0 - lower_.x()) / cell_x_)), 0, nx_ - 1);
    i1 = std::clamp(static_cast<int>(std::floor((x1 - lower_.x()) / cell_x_)), 0, nx_ - 1);
    j0 = std::clamp(static_cast<int>(std::floor((y0 - lower_.y()) / cell_y_)), 0, ny_ - 1);
    j1 = std::clamp(static_cast<int>(std::floor((y1 - lower_.y()) / cell_y_)), 0, ny_ - 1);
  };
  std::vector<std::uint32_t> counts(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
  for (const auto& t : mesh_.triangles) {
    int i0, i1, j0, j1;
    cell_range(t, i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++counts[static_cast<std::size_t>(j) * nx_ + i + 1];
  }
  std::partial_sum(counts.begin(), counts.end(), counts.begin());
  cell_start_ = counts;
  cell_facets_.resize(cell_start_.back());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::uint32_t k = 0; k < mesh_.triangles.size(); ++k) {
    int i0, i1, j0, j1;
    cell_range(mesh_.triangles[k], i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) cell_facets_[fill[static_cast<std::size_t>(j) * nx_ + i]++] = k;
  }
}

int MeshQuery::crossing(std::uint32_t triangle, const Vec3& p) const {
  const auto& t = mesh_.triangles[triangle];
  int sign[3];
  for (int c = 0; c < 3; ++c) {
    const std::uint32_t a = t[c], b = t[(c + 1) % 3];
    // Canonical order: both facets sharing the edge evaluate the same expression.
    const int s = a < b ? perturbed_orientation(mesh_.vertices[a], mesh_.vertices[b], p)
                        : -perturbed_orientation(mesh_.vertices[b], mesh_.vertices[a], p);
    if (s == 0) return 0;
    sign[c] = s;
  }
  if (sign[0] != sign[1] || sign[1] != sign[2]) return 0;
  // Height of the facet's plane above p (barycentric weights from the projected sub-areas).
  const Vec3& a = mesh_.vertices[t[0]];
  const Vec3& b = mesh_.vertices[t[1]];
  const Vec3& c = mesh_.vertices[t[2]];
  auto area2 = [](const Vec3& u, const Vec3& v, const Vec3& w) {
    return (v.x() - u.x()) * (w.y() - u.y()) - (v.y() - u.y()) * (w.x() - u.x());
  };
  const double wa = area2(p, b, c), wb = area2(a, p, c), wc = area2(a, b, p);
  const double total = wa + wb + wc;
  const double z = total != 0.0 ? (wa * a.z() + wb * b.z() + wc * c.z()) / total : (a.z() + b.z() + c.z()) / 3.0;
  return z > p.z() ? 1 : 0;
}

bool MeshQuery::inside(const Vec3& p) const {
  if (p.x() < lower_.x() || p.x() > upper_.x() || p.y() < lower_.y() || p.y() > upper_.y() || p.z() < lower_.z() ||
      p.z() > upper_.z()) {
    return false;
  }
  const int i = std::clamp(static_cast<int>(std::floor((p.x() - lower_.x()) / cell_x_)), 0, nx_ - 1);
  const int j = std::clamp(static_cast<int>(std::floor((p.y() - lower_.y()) / cell_y_)), 0, ny_ - 1);
  const std::size_t cell = static_cast<std::size_t>(j) * nx_ + i;
  int crossings = 0;
  for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) crossings += crossing(cell_facets_[k], p);
  return (crossings & 1) == 1;
}

void MeshQuery::build_tree() {
  const auto n = static_cast<std::uint32_t>(mesh_.triangles.size());
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  std::vector<Vec3> centres(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    const auto& t = mesh_.triangles[k];
    centres[k] = (mesh_.vertices[t[0]] + mesh_.vertices[t[1]] + mesh_.vertices[t[2]]) / 3.0;
  }
  nodes_.reserve(2 * (n / leaf_size + 1));
  nodes_.emplace_back();
  build_node(0, 0, n, centres);
}

void MeshQuery::build_node(std::uint32_t index, std::uint32_t begin, std::uint32_t end,
                           const std::vector<Vec3>& centres) {
  Vec3 lower = Vec3::Constant(1e300), upper = Vec3::Constant(-1e300);
  Vec3 c_lower = lower, c_upper = upper;
  for (std::uint32_t k = begin; k < end; ++k) {
    for (const std::uint32_t v : mesh_.triangles[order_[k]]) {
      lower = lower.cwiseMin(mesh_.vertices[v]);
      upper = upper.cwiseMax(mesh_.vertices[v]);
    }
    c_lower = c_lower.cwiseMin(centres[order_[k]]);
    c_upper = c_upper.cwiseMax(centres[order_[k]]);
  }
  nodes_[index].lower = lower;
  nodes_[index].upper = upper;
  if (end - begin <= leaf_size) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return;
  }
  int axis = 0;
  const Vec3 extent = c_upper - c_lower;
  if (extent.y() > extent[axis]) axis = 1;
  if (extent.z() > extent[axis]) axis = 2;
  const std::uint32_t middle = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + middle, order_.begin() + end,
                   [&](std::uint32_t a, std::uint32_t b) { return centres[a][axis] < centres[b][axis]; });
  const auto left = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  nodes_.emplace_back();  // the right child is always left + 1
  nodes_[index].first = left;
  nodes_[index].count = 0;
  build_node(left, begin, middle, centres);
  build_node(left + 1, middle, end, centres);
}

template <class Visit>
void MeshQuery::visit_near(const Vec3& p, double& radius_squared, Visit&& visit) const {
  // Depth-first, nearer child first; `visit(triangle)` may shrink radius_squared and returns
  // false to stop the search.
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (box_distance_squared(p, node.lower, node.upper) >= radius_squared) continue;
    if (node.count > 0) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
        if (!visit(order_[k])) return;
      }
      continue;
    }
    const std::uint32_t left = node.first, right = node.first + 1;
    const double dl = box_distance_squared(p, nodes_[left].lower, nodes_[left].upper);
    const double dr = box_distance_squared(p, nodes_[right].lower, nodes_[right].upper);
    // Push the farther child first so the nearer one is searched first.
    if (dl <= dr) {
      stack[top++] = right;
      stack[top++] = left;
    } else {
      stack[top++] = left;
      stack[top++] = right;
    }
  }
}

ClosestPoint MeshQuery::closest(const Vec3& p) const {
  ClosestPoint best;
  double best_squared = 1e300;
  visit_near(p, best_squared, [&](std::uint32_t k) {
    const auto& t = mesh_.triangles[k];
    const Vec3 q = closest_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
    const double d2 = (q - p).squaredNorm();
    if (d2 < best_squared) {
      best_squared = d2;
      best.point = q;
      best.triangle = k;
    }
    return true;
  });
  best.distance = std::sqrt(best_squared);
  return best;
}

double MeshQuery::signed_distance(const Vec3& p) const {
  const double d = distance(p);
  return inside(p) ? -d : d;
}

bool MeshQuery::any_within(const Vec3& p, double radius) const {
  double radius_squared = radius * radius;
  bool found = false;
  visit_near(p, radius_squared, [&](std::uint32_t k) {
    const auto& t = mesh_.triangles[k];
    const Vec3 q = closest_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
    found = (q - p).squaredNorm() < radius * radius;
    return !found;
  });
  return found;
}

Vec3 MeshQuery::facet_normal(std::uint32_t triangle) const {
  const auto& t = mesh_.triangles[triangle];
  return (mesh_.vertices[t[1]] - mesh_.vertices[t[0]]).cross(mesh_.vertices[t[2]] - mesh_.vertices[t[0]]).normalized();
}

Vec3 MeshQuery::mean_normal(const Vec3& p, double radius) const {
  Vec3 sum = Vec3::Zero();
  double radius_squared = radius * radius;
  visit_near(p, radius_squared, [&](std::uint32_t k) {
    const auto& t = mesh_.triangles[k];
    const Vec3 q = closest_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
    // The cross product is twice the area times the unit normal: area weighting for free.
    if ((q - p).squaredNorm() < radius * radius) {
      sum += (mesh_.vertices[t[1]] - mesh_.vertices[t[0]]).cross(mesh_.vertices[t[2]] - mesh_.vertices[t[0]]);
    }
    return true;
  });
  if (sum.squaredNorm() == 0.0) return facet_normal(closest(p).triangle);
  return sum.normalized();
}

}  // namespace deflect::solver::impact
