#pragma once
// The solid pair terms of solid_pair.hpp (plus the pair geometry and cut-off of pair_loop.hpp),
// evaluated for a batch of listed pairs at a time, lane by lane, so that the compiler evaluates
// 2, 4 or 8 pairs per instruction (SSE2, AVX2, AVX-512) instead of one.
//
// Why a batch and not the scalar pair function in the loop: the scalar sweep spends ~70 ns per
// pair on ~190 flops, 4 divisions and a square root, one pair at a time, with the cut-off and the
// viscosity as unpredictable branches. Here the arithmetic runs in vector lanes with the branches
// as selects; the engine (for_each_pair_batched) then scatters the batch into the sums in list
// order, so the sums are formed in the same order as the scalar sweep's.
//
// Same numbers on every host: each lane performs the IEEE operations of the scalar reference
// (solid_pair.hpp with Eigen's left-to-right 3-vector sums) in the same order, the unit is built
// without contraction into fused multiply-adds and without errno-setting math, and division and
// square root are correctly rounded at every vector width. The instruction set is picked at run
// time (best_simd_level), so one generic x86-64 binary uses the host's vector units.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/numerics.hpp"
#include "deflect/solver/pair/pair_batch.hpp"
#include "deflect/solver/simd.hpp"

#include <cstddef>
#include <cstdint>

namespace deflect::solver::pair {

/// One particle's side as the batch kernel gathers it: plain doubles, formed once per particle per
/// evaluation (owned and ghosts alike).
struct BatchSide {
  double x, y, z;        // [m]
  double h;              // [m]
  double vx, vy, vz;     // [m/s]
  double rho;            // [kg/m^3]
  double c;              // [m/s] bulk sound speed (viscosity)
  double p_over_rho2;    // P / rho^2
  double s_over_rho2[6]; // S / rho^2 (xx yy zz xy xz yz)
  double damage;         // D in [0, 1]
  double m;              // [kg] (read by the scatter)
  double volume;         // [m^3] m / rho (read by the scatter)
};

/// Up to `capacity` listed pairs. The engine fills i, j, k and count; evaluate_pair_geometry fills
/// the geometry and cut-off flags; the engine then keeps the slots inside the support (moving
/// them to the front, in order) and evaluate_solid_batch fills the pair terms of those.
struct SolidPairBatch : PairBatchSlots {
  double rx[slots], ry[slots], rz[slots];  // [m] r_ij = x_i - x_j
  double r2[slots];                              // [m^2]
  double h_ij[slots];                            // [m] (h_i + h_j) / 2
  double vx[slots], vy[slots], vz[slots];  // [m/s] v_ij = v_i - v_j
  double gx[slots], gy[slots], gz[slots];  // grad_i W(r_ij, h_ij) [1/m^4]
  double fx[slots], fy[slots], fz[slots];  // a_i += m_j f, a_j -= m_i f
  double energy_i[slots], energy_j[slots];    // du_i -= m_j energy_i, du_j -= m_i energy_j
  double work[slots];                            // v_ij . grad_i W_ij (continuity)
  double w[slots];                               // W(r_ij, h_ij) [1/m^3]

  /// Moves slot `from` to slot `to` (to <= from): the fields the terms are evaluated from.
  void keep(std::size_t from, std::size_t to) {
    keep_slot(from, to);
    rx[to] = rx[from], ry[to] = ry[from], rz[to] = rz[from], r2[to] = r2[from], h_ij[to] = h_ij[from];
  }
};

/// One owned particle's sums in the solid sweep (the scalar and the batched one): plain doubles,
/// laid out so that the batch scatter adds them 4 at a time (a and du together).
template <bool Correct>
struct SolidSums {
  double a[3] = {};                         // sum_j m_j f_ij: the acceleration [m/s^2]
  double du = 0.0;                          // -sum_j m_j energy_ij [J/(kg s)]; right after a
  double drho = 0.0;                        // sum_j m_j v_ij . grad W [kg/(m^3 s)]
  double kernel_density = 0.0;              // sum_j m_j W [kg/m^3]
  double gradient[9] = {};                  // -sum_j V_j v_ij (x) grad W, column-major (Eigen's) [1/s]
  double correction[Correct ? 9 : 1] = {};  // -sum_j V_j r_ij (x) grad W (the correction matrix M)
  void merge(const SolidSums& o) {
    for (int c = 0; c < 3; ++c) a[c] += o.a[c];
    du += o.du;
    drho += o.drho;
    kernel_density += o.kernel_density;
    for (int k = 0; k < 9; ++k) gradient[k] += o.gradient[k];
    if constexpr (Correct) {
      for (int k = 0; k < 9; ++k) correction[k] += o.correction[k];
    }
  }
};

/// Fills r_ij, r2, h_ij, in_reach and in_support of every slot of `batch` from sides[i], sides[j]
/// (positions and h), with the instruction set `level` (which the host must run).
void evaluate_pair_geometry(KernelType kernel, SimdLevel level, const BatchSide* sides, SolidPairBatch& batch);

/// Fills the pair terms (v_ij, grad W, force, energies, work, W) of every slot of `batch` from its
/// geometry and sides[i], sides[j], with the instruction set `level`. `any_damage` false promises
/// that no side has D > 0 (the damage coupling is then not evaluated). Identical results at every
/// level, and equal to pair::solid_pair without artificial stress
/// (tests/solid/solid_pair_batch_test.cpp).
void evaluate_solid_batch(KernelType kernel, SimdLevel level, const BatchSide* sides, const ViscosityParameters& viscosity,
                          bool any_damage, SolidPairBatch& batch);

/// Adds every slot of `batch` (its terms evaluated) into its members' sums, slot after slot in
/// order: receiver_i[s] (receiver_j[s]) is the sum of the slot's i (j) member, or nullptr where
/// that member receives nothing. The same operations as the scalar sweep's add_pair, 4 per
/// instruction where the layout allows (a and du, the columns of the outer products).
void scatter_solid_batch(SimdLevel level, const SolidPairBatch& batch, const BatchSide* sides,
                         SolidSums<false>* const* receiver_i, SolidSums<false>* const* receiver_j);
void scatter_solid_batch(SimdLevel level, const SolidPairBatch& batch, const BatchSide* sides,
                         SolidSums<true>* const* receiver_i, SolidSums<true>* const* receiver_j);

}  // namespace deflect::solver::pair
