#include "deflect/solver/impact/crater.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace deflect::solver::impact {

CraterFrame crater_frame(const MeshQuery& surface, const Vec3& impact_point, const Vec3& outward, double radius) {
  // Plane z = a x + b y + c in a provisional frame along `outward`, fitted to nearby vertices.
  const Vec3 w = outward.normalized();
  Vec3 u = Vec3::UnitX() - Vec3::UnitX().dot(w) * w;
  if (u.norm() < 1e-6) u = Vec3::UnitY() - Vec3::UnitY().dot(w) * w;
  u.normalize();
  const Vec3 v = w.cross(u);
  std::vector<Vec3> near;
  for (const Vec3& p : surface.mesh().vertices) {
    if ((p - impact_point).norm() <= radius) near.emplace_back((p - impact_point).dot(u), (p - impact_point).dot(v), (p - impact_point).dot(w));
  }
  Vec3 normal = w;
  if (near.size() >= 3) {
    Eigen::MatrixXd a(near.size(), 3);
    Eigen::VectorXd z(near.size());
    for (std::size_t k = 0; k < near.size(); ++k) {
      a.row(static_cast<Eigen::Index>(k)) << near[k].x(), near[k].y(), 1.0;
      z[static_cast<Eigen::Index>(k)] = near[k].z();
    }
    const Eigen::Vector3d c = a.colPivHouseholderQr().solve(z);
    normal = (w - c[0] * u - c[1] * v).normalized();
  }
  CraterFrame frame;
  frame.origin = impact_point;
  Vec3 x = Vec3::UnitX() - Vec3::UnitX().dot(normal) * normal;
  if (x.norm() < 1e-6) x = Vec3::UnitY() - Vec3::UnitY().dot(normal) * normal;
  x.normalize();
  frame.axes.row(0) = x.transpose();
  frame.axes.row(1) = normal.cross(x).transpose();
  frame.axes.row(2) = normal.transpose();
  return frame;
}

HeightMap::HeightMap(double radius_m, double cell_m) : radius(radius_m), cell(cell_m) {
  n = std::max(1, static_cast<int>(std::ceil(2.0 * radius / cell)));
  radius = 0.5 * n * cell;
  top.assign(static_cast<std::size_t>(n) * n, empty);
}

void HeightMap::add(const Vec3& p) {
  if (p.squaredNorm() > radius * radius * 3.0) return;
  const int i = static_cast<int>(std::floor((p.x() + radius) / cell));
  const int j = static_cast<int>(std::floor((p.y() + radius) / cell));
  if (i < 0 || j < 0 || i >= n || j >= n) return;
  double& t = top[static_cast<std::size_t>(j) * n + i];
  t = std::max(t, p.z());
}

namespace {

// The rim ellipse {x : (x - x0)^T M (x - x0) = -q_min} gives widths, axes and centre; false if M is not
// positive definite or the quadric stays above the plane.
bool rim_from_quadratic(const Eigen::Matrix2d& m, const Eigen::Vector2d& lin, double f, double scale, CraterFit& fit,
                        double& q_min) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(m);
  if (!(eigen.eigenvalues().minCoeff() > 0.0)) return false;
  const Eigen::Matrix2d inverse = m.inverse();
  const Eigen::Vector2d centre = -0.5 * inverse * lin;
  q_min = f + 0.5 * lin.dot(centre);
  if (!(q_min < 0.0)) return false;
  fit.width_x_m = 2.0 * std::sqrt(-q_min * inverse(0, 0)) * scale;
  fit.width_y_m = 2.0 * std::sqrt(-q_min * inverse(1, 1)) * scale;
  fit.major_axis_m = 2.0 * std::sqrt(-q_min / eigen.eigenvalues()[0]) * scale;
  fit.minor_axis_m = 2.0 * std::sqrt(-q_min / eigen.eigenvalues()[1]) * scale;
  fit.diameter_m = 0.5 * (fit.major_axis_m + fit.minor_axis_m);
  fit.centre = centre * scale;
  return true;
}

}  // namespace

CraterFit fit_crater_surface(const std::vector<Vec3>& points) {
  CraterFit fit;
  fit.cells = static_cast<int>(points.size());
  if (points.size() < 7) {
    fit.reason = "crater not resolved: " + std::to_string(points.size()) + " crater cells (at least 7 needed)";
    return fit;
  }
  // Work in units of the data's extent so the least-squares problem stays well scaled.
  double scale = 0;
  for (const Vec3& p : points) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  const auto rows = static_cast<Eigen::Index>(points.size());
  Eigen::MatrixXd a(rows, 7);
  Eigen::VectorXd b(rows), z_data(rows);
  for (Eigen::Index k = 0; k < rows; ++k) {
    const Vec3 p = points[static_cast<std::size_t>(k)] / scale;
    a.row(k) << p.x() * p.x(), p.y() * p.y(), p.x() * p.y(), p.x(), p.y(), p.z(), 1.0;
    b[k] = p.z() * p.z();
    z_data[k] = p.z();
  }
  // Hyperboloid (algebraic fit). Staircase data (a crater resolved by few particle layers) can make
  // the fitted quadric miss the bowl shape; then the paraboloid z = Q(x, y), its limit, is used.
  Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  Eigen::Matrix2d m;
  m << c[0], 0.5 * c[2], 0.5 * c[2], c[1];
  const double e = c[5];
  double q_min = 0;
  auto surface = [&](const Vec3& p) {  // fitted height at (x, y), scaled units
    const double q = m(0, 0) * p.x() * p.x() + m(1, 1) * p.y() * p.y() + 2 * m(0, 1) * p.x() * p.y() + c[3] * p.x() +
                     c[4] * p.y() + c[6];
    return fit.model == "hyperboloid" ? 0.5 * e + std::sqrt(std::max(0.0, 0.25 * e * e + q)) : q;
  };
  if (e < 0.0 && rim_from_quadratic(m, Eigen::Vector2d(c[3], c[4]), c[6], scale, fit, q_min) &&
      0.25 * e * e + q_min >= 0.0) {
    fit.model = "hyperboloid";
    fit.depth_m = -(0.5 * e + std::sqrt(0.25 * e * e + q_min)) * scale;
  } else {
    Eigen::MatrixXd design(rows, 6);
    design << a.leftCols(5), Eigen::VectorXd::Ones(rows);
    const Eigen::VectorXd p6 = design.colPivHouseholderQr().solve(z_data);
    m << p6[0], 0.5 * p6[2], 0.5 * p6[2], p6[1];
    c[3] = p6[3];
    c[4] = p6[4];
    c[6] = p6[5];
    if (!rim_from_quadratic(m, Eigen::Vector2d(c[3], c[4]), c[6], scale, fit, q_min)) {
      fit.reason = "neither a hyperboloid nor a paraboloid bowl fits the " + std::to_string(points.size()) +
                   " crater cells";
      return fit;
    }
    fit.model = "paraboloid";
    fit.depth_m = -q_min * scale;
  }
  double sum = 0;
  for (const Vec3& point : points) {
    const Vec3 p = point / scale;
    sum += (surface(p) - p.z()) * (surface(p) - p.z());
  }
  fit.rms_residual_m = std::sqrt(sum / static_cast<double>(points.size())) * scale;
  fit.ok = true;
  return fit;
}

CraterFit fit_crater(const HeightMap& initial, const HeightMap& now, double depth_threshold_m) {
  std::vector<Vec3> points;
  for (int j = 0; j < now.n; ++j) {
    for (int i = 0; i < now.n; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * now.n + i;
      if (initial.top[k] == HeightMap::empty || now.top[k] == HeightMap::empty) continue;
      const double depression = initial.top[k] - now.top[k];
      if (depression > depth_threshold_m) points.emplace_back(now.centre_x(i), now.centre_x(j), -depression);
    }
  }
  return fit_crater_surface(points);
}

}  // namespace deflect::solver::impact
