// The batch solid pair kernel (deflect/solver/pair/solid_pair_batch.hpp), compiled three times:
// for SSE2 (every x86-64), AVX2 and AVX-512F, each a `target` function around the same
// always-inline lane loop, chosen at run time. This unit is built with -ffp-contract=off (no
// fused multiply-add: the lanes must round as the scalar reference does), -fno-math-errno (sqrt
// without its errno branch) and -fno-trapping-math (both arms of a select may be evaluated): without
// either of the last two GCC leaves the loops scalar (solver/CMakeLists.txt).
#include "deflect/solver/pair/solid_pair_batch.hpp"

#include "deflect/solver/hydro.hpp"
#include "pair/batch_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace deflect::solver::pair {

namespace {

// Every expression below is the scalar reference's (solid_pair.hpp, symmetric_times, the engine's
// geometry and cut-off in pair_loop.hpp) with its operations in the same order: 3-vector sums
// left to right as Eigen forms them, std::max / std::min as their (a < b) selections. The stress
// components are read as p.s_over_rho2[k] each time: through a pointer or an array reference to
// them GCC 12 no longer recognises the loads as gathers and leaves the loop scalar.
// Damage = false: no particle of the sweep is damaged, the coupling is exactly 1 and its
// divisions and selects are not compiled in (1 * x is x: the same bits).
template <class W, bool Damage>
[[gnu::always_inline]] inline void terms_lanes(const BatchSide* __restrict sides, const ViscosityParameters& viscosity,
                                               SolidPairBatch& __restrict b) {
  const std::size_t count = b.count;
#pragma omp simd
  for (std::size_t s = 0; s < count; ++s) {
    const BatchSide& p = sides[b.i[s]];
    const BatchSide& q = sides[b.j[s]];
    const double rx = b.rx[s], ry = b.ry[s], rz = b.rz[s], r2 = b.r2[s], h_ij = b.h_ij[s];
    const double r = std::sqrt(r2);

    const double factor = W::gradient_factor(r, h_ij);
    const double gx = rx * factor, gy = ry * factor, gz = rz * factor;
    const double vx = p.vx - q.vx, vy = p.vy - q.vy, vz = p.vz - q.vz;
    const double vr = vx * rx + vy * ry + vz * rz;
    const ViscousTerm viscous = monaghan_gingold(viscosity, vr, r2, h_ij, p.c, q.c, p.rho, q.rho);

    // Pair damage coupling (solid_pair.hpp): evaluated in every lane, selected where it applies.
    double coupling = 1.0;
    if constexpr (Damage) {
      const double d_max = p.damage < q.damage ? q.damage : p.damage;
      const double ex = rx / r, ey = ry / r, ez = rz / r;
      const double nx = ((p.s_over_rho2[0] * ex + p.s_over_rho2[3] * ey) + p.s_over_rho2[4] * ez) +
                        ((q.s_over_rho2[0] * ex + q.s_over_rho2[3] * ey) + q.s_over_rho2[4] * ez);
      const double ny = ((p.s_over_rho2[3] * ex + p.s_over_rho2[1] * ey) + p.s_over_rho2[5] * ez) +
                        ((q.s_over_rho2[3] * ex + q.s_over_rho2[1] * ey) + q.s_over_rho2[5] * ez);
      const double nz = ((p.s_over_rho2[4] * ex + p.s_over_rho2[5] * ey) + p.s_over_rho2[2] * ez) +
                        ((q.s_over_rho2[4] * ex + q.s_over_rho2[5] * ey) + q.s_over_rho2[2] * ez);
      const double normal = (ex * nx + ey * ny + ez * nz) - (p.p_over_rho2 + q.p_over_rho2);
      const double damaged = 1.0 - (1.0 < d_max ? 1.0 : d_max);
      coupling = ((d_max > 0.0) & (r > 0.0) & (normal > 0.0)) ? damaged : 1.0;
    }

    const double aix = coupling * ((p.s_over_rho2[0] * gx + p.s_over_rho2[3] * gy) + p.s_over_rho2[4] * gz) - p.p_over_rho2 * gx;
    const double aiy = coupling * ((p.s_over_rho2[3] * gx + p.s_over_rho2[1] * gy) + p.s_over_rho2[5] * gz) - p.p_over_rho2 * gy;
    const double aiz = coupling * ((p.s_over_rho2[4] * gx + p.s_over_rho2[5] * gy) + p.s_over_rho2[2] * gz) - p.p_over_rho2 * gz;
    const double ajx = coupling * ((q.s_over_rho2[0] * gx + q.s_over_rho2[3] * gy) + q.s_over_rho2[4] * gz) - q.p_over_rho2 * gx;
    const double ajy = coupling * ((q.s_over_rho2[3] * gx + q.s_over_rho2[1] * gy) + q.s_over_rho2[5] * gz) - q.p_over_rho2 * gy;
    const double ajz = coupling * ((q.s_over_rho2[4] * gx + q.s_over_rho2[5] * gy) + q.s_over_rho2[2] * gz) - q.p_over_rho2 * gz;
    const double minus_pi = -viscous.pi;
    const double shx = minus_pi * gx, shy = minus_pi * gy, shz = minus_pi * gz;
    const double hx = 0.5 * shx, hy = 0.5 * shy, hz = 0.5 * shz;

    b.vx[s] = vx;
    b.vy[s] = vy;
    b.vz[s] = vz;
    b.gx[s] = gx;
    b.gy[s] = gy;
    b.gz[s] = gz;
    b.fx[s] = (aix + ajx) + shx;
    b.fy[s] = (aiy + ajy) + shy;
    b.fz[s] = (aiz + ajz) + shz;
    b.energy_i[s] = vx * (aix + hx) + vy * (aiy + hy) + vz * (aiz + hz);
    b.energy_j[s] = vx * (ajx + hx) + vy * (ajy + hy) + vz * (ajz + hz);
    b.work[s] = vx * gx + vy * gy + vz * gz;
    b.w[s] = W::value(r, h_ij);
  }
}

// The scatter: GCC vector extensions, which each target function lowers to its own width (two
// SSE2 halves, one AVX register). Lane by lane these are add_pair's operations (pair_forces.cpp):
// x - y is computed as x + (-y), which IEEE arithmetic rounds identically, and m (-e) = -(m e).
using lanes::add_into;
using lanes::v2d;
using lanes::v4d;

template <class V>
[[gnu::always_inline]] inline void subtract_product_from(double* p, const V& a, const V& b) {
  V sum;
  std::memcpy(&sum, p, sizeof sum);
  sum -= a * b;
  std::memcpy(p, &sum, sizeof sum);
}

/// out -= (s u) (x) g for a column-major 3x3 out: out[3c + r] -= (s u_r) g_c.
[[gnu::always_inline]] inline void subtract_outer9(double* out, double s, double u0, double u1, double u2, const v4d& g_lo,
                                                   const v4d& g_hi, double g2) {
  const double a0 = s * u0, a1 = s * u1, a2 = s * u2;
  const v4d a_lo = {a0, a1, a2, a0};
  const v4d a_hi = {a1, a2, a0, a1};
  subtract_product_from(out, a_lo, g_lo);
  subtract_product_from(out + 4, a_hi, g_hi);
  out[8] -= a2 * g2;
}

template <bool Correct>
constexpr bool kContiguousHeads = offsetof(SolidSums<Correct>, du) == offsetof(SolidSums<Correct>, a) + 3 * sizeof(double) &&
                                  offsetof(SolidSums<Correct>, kernel_density) == offsetof(SolidSums<Correct>, drho) + sizeof(double);
static_assert(kContiguousHeads<false> && kContiguousHeads<true>, "add_into spans a and du, drho and kernel_density");

template <bool Correct>
[[gnu::always_inline]] inline void scatter_lanes(const SolidPairBatch& b, const BatchSide* sides,
                                                 SolidSums<Correct>* const* receiver_i,
                                                 SolidSums<Correct>* const* receiver_j) {
  for (std::size_t s = 0; s < b.count; ++s) {
    const double g0 = b.gx[s], g1 = b.gy[s], g2 = b.gz[s];
    const v4d g_lo = {g0, g0, g0, g1};
    const v4d g_hi = {g1, g1, g2, g2};
    const v2d work_w = {b.work[s], b.w[s]};
    if (SolidSums<Correct>* acc = receiver_i[s]) {
      const BatchSide& other = sides[b.j[s]];
      const double m = other.m;
      const v4d head = {m * b.fx[s], m * b.fy[s], m * b.fz[s], -(m * b.energy_i[s])};
      add_into(*acc, offsetof(SolidSums<Correct>, a), head);  // a += m f, du -= m e
      add_into(*acc, offsetof(SolidSums<Correct>, drho), v2d(m * work_w));
      subtract_outer9(acc->gradient, other.volume, b.vx[s], b.vy[s], b.vz[s], g_lo, g_hi, g2);
      if constexpr (Correct) subtract_outer9(acc->correction, other.volume, b.rx[s], b.ry[s], b.rz[s], g_lo, g_hi, g2);
    }
    if (SolidSums<Correct>* acc = receiver_j[s]) {
      const BatchSide& other = sides[b.i[s]];
      const double m = other.m;
      const v4d head = {-(m * b.fx[s]), -(m * b.fy[s]), -(m * b.fz[s]), -(m * b.energy_j[s])};
      add_into(*acc, offsetof(SolidSums<Correct>, a), head);  // a -= m f, du -= m e
      add_into(*acc, offsetof(SolidSums<Correct>, drho), v2d(m * work_w));
      subtract_outer9(acc->gradient, other.volume, b.vx[s], b.vy[s], b.vz[s], g_lo, g_hi, g2);
      if constexpr (Correct) subtract_outer9(acc->correction, other.volume, b.rx[s], b.ry[s], b.rz[s], g_lo, g_hi, g2);
    }
  }
}

template <bool Correct>
void scatter_sse2(const SolidPairBatch& b, const BatchSide* sides, SolidSums<Correct>* const* ri, SolidSums<Correct>* const* rj) {
  scatter_lanes<Correct>(b, sides, ri, rj);
}
template <bool Correct>
__attribute__((target("avx2"))) void scatter_avx2(const SolidPairBatch& b, const BatchSide* sides,
                                                  SolidSums<Correct>* const* ri, SolidSums<Correct>* const* rj) {
  scatter_lanes<Correct>(b, sides, ri, rj);
}

template <bool Correct>
void scatter_dispatch(SimdLevel level, const SolidPairBatch& b, const BatchSide* sides, SolidSums<Correct>* const* ri,
                      SolidSums<Correct>* const* rj) {
  // AVX-512 has nothing wider to offer 3x3 blocks: it takes the AVX2 form.
  if (level == SimdLevel::sse2) {
    scatter_sse2<Correct>(b, sides, ri, rj);
  } else {
    scatter_avx2<Correct>(b, sides, ri, rj);
  }
}

// The passes that lanes::dispatch compiles once per instruction set.
struct Geometry {
  template <class W>
  [[gnu::always_inline]] static void run(const BatchSide* const& sides, SolidPairBatch& b) {
    lanes::geometry<W>(sides, b);
  }
};
template <bool Damage>
struct Terms {
  template <class W>
  [[gnu::always_inline]] static void run(const BatchSide* const& sides, const ViscosityParameters& viscosity,
                                         SolidPairBatch& b) {
    terms_lanes<W, Damage>(sides, viscosity, b);
  }
};

}  // namespace

void evaluate_pair_geometry(KernelType kernel, SimdLevel level, const BatchSide* sides, SolidPairBatch& batch) {
  lanes::dispatch<Geometry>(kernel, level, sides, batch);
}

void evaluate_solid_batch(KernelType kernel, SimdLevel level, const BatchSide* sides, const ViscosityParameters& viscosity,
                          bool any_damage, SolidPairBatch& batch) {
  if (any_damage) {
    lanes::dispatch<Terms<true>>(kernel, level, sides, viscosity, batch);
  } else {
    lanes::dispatch<Terms<false>>(kernel, level, sides, viscosity, batch);
  }
}

void scatter_solid_batch(SimdLevel level, const SolidPairBatch& batch, const BatchSide* sides,
                         SolidSums<false>* const* receiver_i, SolidSums<false>* const* receiver_j) {
  scatter_dispatch<false>(level, batch, sides, receiver_i, receiver_j);
}
void scatter_solid_batch(SimdLevel level, const SolidPairBatch& batch, const BatchSide* sides,
                         SolidSums<true>* const* receiver_i, SolidSums<true>* const* receiver_j) {
  scatter_dispatch<true>(level, batch, sides, receiver_i, receiver_j);
}

}  // namespace deflect::solver::pair
