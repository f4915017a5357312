#pragma once
// The gas sweeps' pair terms (gas_pair.hpp without reconstruction and conductivity, and the summed
// density's two gather kernels) for a batch of listed pairs at a time, lane by lane, as the solid
// batch does (solid_pair_batch.hpp says why and how the answers stay those of the scalar sweep,
// bit for bit). The engine is for_each_pair_batched (pair_loop.hpp).
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/numerics.hpp"
#include "deflect/solver/pair/solid_pair_batch.hpp"

#include <cstddef>
#include <cstdint>

namespace deflect::solver::pair {

/// One particle's side of a gas pair as the batch gathers it, formed once per particle per sweep.
struct GasBatchSide {
  double x, y, z;      // [m]
  double h;            // [m]
  double vx, vy, vz;   // [m/s]
  double rho;          // [kg/m^3]
  double c;            // [m/s]
  double p_over_rho2;  // P / rho^2 [m^5/(kg s^2)]
  double m;            // [kg]
};

/// Up to `capacity` listed pairs of the gas force sweep (the fields as in SolidPairBatch).
struct GasPairBatch : PairBatchSlots {
  double rx[slots], ry[slots], rz[slots];  // [m] r_ij = x_i - x_j
  double r2[slots];                              // [m^2]
  double h_ij[slots];                            // [m]
  double fx[slots], fy[slots], fz[slots];  // a_i -= m_j f, a_j += m_i f (GasPairTerms::force_per_mass2)
  double energy_i[slots], energy_j[slots];    // du_i += m_j energy_i, du_j += m_i energy_j
  double work[slots];                            // v_ij . grad_i W_ij
  double w[slots];                               // W(r_ij, h_ij) [1/m^3]
  void keep(std::size_t from, std::size_t to) {
    keep_slot(from, to);
    rx[to] = rx[from], ry[to] = ry[from], rz[to] = rz[from], r2[to] = r2[from], h_ij[to] = h_ij[from];
  }
};

/// One owned particle's sums of the gas force sweep (scalar and batched), a and du adjacent.
struct GasSums {
  double a[3] = {};             // [m/s^2]
  double du = 0.0;              // [J/(kg s)]
  double drho = 0.0;            // [kg/(m^3 s)]
  double kernel_density = 0.0;  // [kg/m^3] without the self term
  void merge(const GasSums& o) {
    for (int c = 0; c < 3; ++c) a[c] += o.a[c];
    du += o.du;
    drho += o.drho;
    kernel_density += o.kernel_density;
  }
};

/// One particle's side of the summed density.
struct DensityBatchSide {
  double x, y, z;  // [m]
  double h;        // [m]
  double m;        // [kg]
};

/// Up to `capacity` listed pairs of the summed density. Its cut-off is r < extent max(h_i, h_j)
/// (Cutoff::either): the geometry pass sets in_support = in_reach.
struct DensityPairBatch : PairBatchSlots {
  double r2[slots];   // [m^2]
  double w_i[slots];  // W(r, h_i) where r < extent h_i, else 0 [1/m^3]
  double w_j[slots];  // W(r, h_j) where r < extent h_j, else 0
  void keep(std::size_t from, std::size_t to) {
    keep_slot(from, to);
    r2[to] = r2[from];
  }
};

/// Geometry and cut-off of every slot (as evaluate_pair_geometry does for the solid batch).
void evaluate_gas_geometry(KernelType kernel, SimdLevel level, const GasBatchSide* sides, GasPairBatch& batch);

/// Force, energies, work and W of every slot from its geometry: pair::gas_pair's values without
/// reconstruction and conductivity (the caller keeps the scalar sweep for those), bit for bit.
void evaluate_gas_batch(KernelType kernel, SimdLevel level, const GasBatchSide* sides,
                        const ViscosityParameters& viscosity, GasPairBatch& batch);

/// Adds every slot into its members' sums in slot order, as the scalar sweep does.
void scatter_gas_batch(SimdLevel level, const GasPairBatch& batch, const GasBatchSide* sides,
                       GasSums* const* receiver_i, GasSums* const* receiver_j);

/// r2 and the flags of every slot of the density batch.
void evaluate_density_geometry(KernelType kernel, SimdLevel level, const DensityBatchSide* sides, DensityPairBatch& batch);

/// The two gather kernels W(r, h_i), W(r, h_j) of every slot, each zero outside its own support.
void evaluate_density_batch(KernelType kernel, SimdLevel level, const DensityBatchSide* sides, DensityPairBatch& batch);

}  // namespace deflect::solver::pair
