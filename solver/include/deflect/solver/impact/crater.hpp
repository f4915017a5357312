#pragma once
// Crater measurement (PHYSICS.md section 6). Target material below a fraction of its initial
// density is treated as removed. In a local frame at the impact point (z' = outward normal of a
// least-squares plane through the original surface, x' = the simulation x axis projected on that
// plane), the top of the remaining material is binned into a height map; the crater is where the
// top lies lower than it did at t = 0 by more than a threshold. A quadric
//     z^2 = A x^2 + B y^2 + G x y + C x + D y + E z + F
// (linear in its coefficients: Eigen least squares) is fitted to the crater cells; it contains
// the upper sheet of a two-sheet hyperboloid z = E/2 + sqrt(E^2/4 + Q(x, y)), E < 0, and its
// paraboloid limit (fitted directly, z = Q(x, y), when the algebraic fit is not a bowl, as happens
// with craters only a few particle layers deep). The rim is the ellipse Q(x, y) = 0 on the pre-impact plane z = 0; the widths
// are the ellipse's extents along x' and y', the diameter the mean of its two axes, and the depth
// the distance from the plane to the bottom, -min z.
#include "deflect/solver/impact/mesh_query.hpp"

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace deflect::solver::impact {

struct CraterFrame {
  Vec3 origin = Vec3::Zero();                          // [m] the impact point
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // rows: x', y', z' (outward)
  Vec3 local(const Vec3& x) const { return axes * (x - origin); }
};

/// The plane through the mesh vertices within `radius` of the impact point (least squares),
/// oriented along `outward`.
CraterFrame crater_frame(const MeshQuery& surface, const Vec3& impact_point, const Vec3& outward, double radius);

/// Highest z' per cell of a square grid of cells of size `cell` covering [-radius, radius]^2.
struct HeightMap {
  double radius = 0, cell = 0;
  int n = 0;                  // cells per side
  std::vector<double> top;    // n*n, -infinity where empty
  static constexpr double empty = -std::numeric_limits<double>::infinity();
  HeightMap() = default;
  HeightMap(double radius_m, double cell_m);
  /// Adds a point given in the crater frame (ignored outside the grid or the fit sphere).
  void add(const Vec3& local);
  double centre_x(int i) const { return -radius + (i + 0.5) * cell; }
};

struct CraterFit {
  bool ok = false;
  std::string reason;           // why not, when !ok
  std::string model;            // "hyperboloid", or "paraboloid" where the hyperboloid fit is not a bowl
  int cells = 0;                // crater cells used
  double width_x_m = 0;         // extent of the rim ellipse along x'
  double width_y_m = 0;         // along y'
  double major_axis_m = 0;      // full axes of the rim ellipse
  double minor_axis_m = 0;
  double diameter_m = 0;        // mean of the two axes
  double depth_m = 0;           // plane to bottom
  double rms_residual_m = 0;    // of the fitted surface at the crater cells
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // rim-ellipse centre in (x', y')
};

/// Fits the crater from the height maps at t = 0 and now (same grid).
CraterFit fit_crater(const HeightMap& initial, const HeightMap& now, double depth_threshold_m);

/// The quadric fit alone, on points (x', y', z') with z' < 0 inside the crater.
CraterFit fit_crater_surface(const std::vector<Vec3>& points);

}  // namespace deflect::solver::impact
