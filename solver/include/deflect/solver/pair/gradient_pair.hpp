#pragma once
// Two-particle terms of the linearly corrected velocity gradient (pure functions; hydro.hpp and
// the solid sweep use them).
#include "deflect/solver/particles.hpp"

#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>

namespace deflect::solver::pair {

using Matrix3 = Eigen::Matrix3d;

/// Adds the pair's share to a particle's raw gradient sum and correction matrix:
///   G += V_other (v_other - v_self) (x) grad W,  M += V_other (x_other - x_self) (x) grad W,
/// written with v_ij = v_i - v_j, r_ij = x_i - x_j and grad_w = grad_i W_ij (for particle j,
/// grad_j W_ji = -grad_w and v_ji = -v_ij, so the product is the same).
/// M -= (s a) b^T, written out: Eigen's expression for it is not inlined into the pair loops.
[[gnu::always_inline]] inline void subtract_outer(double* out, double s, const Vec3& a, const Vec3& b) {
  // column-major: m(r, c) = out[r + 3 c]
  const double a0 = s * a[0], a1 = s * a[1], a2 = s * a[2];
  for (int c = 0; c < 3; ++c) {
    out[3 * c + 0] -= a0 * b[c];
    out[3 * c + 1] -= a1 * b[c];
    out[3 * c + 2] -= a2 * b[c];
  }
}
[[gnu::always_inline]] inline void subtract_outer(Matrix3& m, double s, const Vec3& a, const Vec3& b) {
  subtract_outer(m.data(), s, a, b);
}

[[gnu::always_inline]] inline void add_gradient_terms(Matrix3& gradient, Matrix3& correction, double volume_other,
                                                      const Vec3& v_ij, const Vec3& r_ij, const Vec3& grad_w) {
  subtract_outer(gradient, volume_other, v_ij, grad_w);
  subtract_outer(correction, volume_other, r_ij, grad_w);
}

/// G M^-1 where M is well conditioned (det M > min_determinant), else the raw sum G: a particle
/// with a full neighbourhood has M ~ I; one with almost no neighbours keeps the raw estimate.
inline Matrix3 corrected_gradient(const Matrix3& raw, const Matrix3& correction, double min_determinant,
                                  bool absolute_determinant) {
  const double det = correction.determinant();
  const double test = absolute_determinant ? std::abs(det) : det;
  if (std::isfinite(det) && test > min_determinant) return raw * correction.inverse();
  return raw;
}

}  // namespace deflect::solver::pair
