// The batch gas pair kernels (deflect/solver/pair/gas_pair_batch.hpp), compiled for SSE2, AVX2 and
// AVX-512F like the solid batch (pair/batch_lanes.hpp, solver/CMakeLists.txt for the flags).
// Every expression is the scalar reference's with its operations in the same order: gas_pair.hpp
// (heat = 0: no conductivity), the engine's geometry in pair_loop.hpp and sum_density's gathers.
#include "deflect/solver/pair/gas_pair_batch.hpp"

#include "deflect/solver/hydro.hpp"
#include "pair/batch_lanes.hpp"

#include <cmath>
#include <cstddef>

namespace deflect::solver::pair {

namespace {

using lanes::v2d;
using lanes::v4d;

// OneFirst: every slot's first member is slot 0's (PairBatchSlots::one_first), read once.
template <class W, bool OneFirst>
[[gnu::always_inline]] inline void gas_terms_of(const GasBatchSide* __restrict sides,
                                                const ViscosityParameters& viscosity, GasPairBatch& __restrict b) {
  const std::size_t count = b.count;
  const GasBatchSide* first = OneFirst ? &sides[b.i[0]] : nullptr;
#pragma omp simd
  for (std::size_t s = 0; s < count; ++s) {
    const GasBatchSide& p = OneFirst ? *first : sides[b.i[s]];
    const GasBatchSide& q = sides[b.j[s]];
    const double rx = b.rx[s], ry = b.ry[s], rz = b.rz[s], r2 = b.r2[s], h_ij = b.h_ij[s];
    const double r = std::sqrt(r2);
    const double factor = W::gradient_factor(r, h_ij);
    const double gx = rx * factor, gy = ry * factor, gz = rz * factor;
    const double vx = p.vx - q.vx, vy = p.vy - q.vy, vz = p.vz - q.vz;
    const double vr = vx * rx + vy * ry + vz * rz;
    const ViscousTerm viscous = monaghan_gingold(viscosity, vr, r2, h_ij, p.c, q.c, p.rho, q.rho);
    const double coefficient = p.p_over_rho2 + q.p_over_rho2 + viscous.pi;
    const double work = vx * gx + vy * gy + vz * gz;
    constexpr double heat = 0.0;  // gas_pair's conductive flux, off on this path
    b.fx[s] = coefficient * gx;
    b.fy[s] = coefficient * gy;
    b.fz[s] = coefficient * gz;
    b.work[s] = work;
    b.energy_i[s] = (p.p_over_rho2 + 0.5 * viscous.pi) * work + heat;
    b.energy_j[s] = (q.p_over_rho2 + 0.5 * viscous.pi) * work - heat;
    b.w[s] = W::value(r, h_ij);
  }
}

template <class W>
[[gnu::always_inline]] inline void gas_terms_lanes(const GasBatchSide* __restrict sides,
                                                   const ViscosityParameters& viscosity, GasPairBatch& __restrict b) {
  lanes::with_one_first(b, [&](auto one) __attribute__((always_inline)) { gas_terms_of<W, decltype(one)::value>(sides, viscosity, b); });
}

template <class W, bool OneFirst>
[[gnu::always_inline]] inline void density_geometry_of(const DensityBatchSide* __restrict sides,
                                                       DensityPairBatch& __restrict b) {
  constexpr double extent = W::extent;
  const std::size_t count = b.count;
  const DensityBatchSide* first = OneFirst ? &sides[b.listed_i[0]] : nullptr;
#pragma omp simd
  for (std::size_t s = 0; s < count; ++s) {
    const DensityBatchSide& p = OneFirst ? *first : sides[b.listed_i[s]];
    const DensityBatchSide& q = sides[b.listed_j[s]];
    const double rx = p.x - q.x, ry = p.y - q.y, rz = p.z - q.z;
    const double r2 = rx * rx + ry * ry + rz * rz;
    const double h_max = p.h > q.h ? p.h : q.h;
    const double reach = extent * h_max;
    const std::int64_t inside = r2 < reach * reach;
    b.in_reach[s] = inside;
    b.in_support[s] = inside;
    b.r2[s] = r2;
  }
}

template <class W>
[[gnu::always_inline]] inline void density_geometry_lanes(const DensityBatchSide* __restrict sides,
                                                          DensityPairBatch& __restrict b) {
  lanes::with_one_first(b, [&](auto one) __attribute__((always_inline)) { density_geometry_of<W, decltype(one)::value>(sides, b); });
}

template <class W, bool OneFirst>
[[gnu::always_inline]] inline void density_terms_of(const DensityBatchSide* __restrict sides,
                                                    DensityPairBatch& __restrict b) {
  constexpr double extent = W::extent;
  const std::size_t count = b.count;
  const DensityBatchSide* first = OneFirst ? &sides[b.i[0]] : nullptr;
#pragma omp simd
  for (std::size_t s = 0; s < count; ++s) {
    const DensityBatchSide& p = OneFirst ? *first : sides[b.i[s]];
    const DensityBatchSide& q = sides[b.j[s]];
    const double r = std::sqrt(b.r2[s]);
    // sum_density adds m_j W(r, h_i) only where r < extent h_i; elsewhere this adds m_j * 0, which
    // leaves a sum that started at +0 unchanged.
    const double w_i = W::value(r, p.h), w_j = W::value(r, q.h);
    b.w_i[s] = r < extent * p.h ? w_i : 0.0;
    b.w_j[s] = r < extent * q.h ? w_j : 0.0;
  }
}

template <class W>
[[gnu::always_inline]] inline void density_terms_lanes(const DensityBatchSide* __restrict sides,
                                                       DensityPairBatch& __restrict b) {
  lanes::with_one_first(b, [&](auto one) __attribute__((always_inline)) { density_terms_of<W, decltype(one)::value>(sides, b); });
}

// a -= m f, du += m e (as a + (-(m f)), which rounds as a - m f); drho += m work, kernel density += m W,
// on a particle's sums held as vector registers (scatter_in_runs, pair_batch.hpp).
struct GasSumsInRegisters {
  v4d head;     // a, du
  v2d drho_kd;  // drho, kernel density
  [[gnu::always_inline]] void load(const GasSums& acc) {
    std::memcpy(&head, acc.a, sizeof head);
    std::memcpy(&drho_kd, &acc.drho, sizeof drho_kd);
  }
  [[gnu::always_inline]] void store(GasSums& acc) const {
    std::memcpy(acc.a, &head, sizeof head);
    std::memcpy(&acc.drho, &drho_kd, sizeof drho_kd);
  }
};

[[gnu::always_inline]] inline void gas_scatter_lanes(const GasPairBatch& b, const GasBatchSide* sides,
                                                     GasSums* const* receiver_i, GasSums* const* receiver_j) {
  static_assert(offsetof(GasSums, du) == offsetof(GasSums, a) + 3 * sizeof(double) &&
                    offsetof(GasSums, kernel_density) == offsetof(GasSums, drho) + sizeof(double),
                "the head spans a and du, the pair drho and kernel_density");
  scatter_in_runs<GasSumsInRegisters>(
      b.count, receiver_i, receiver_j,
      [&](GasSumsInRegisters& sums, std::size_t s, bool first_member) __attribute__((always_inline)) {
        const double m = sides[first_member ? b.j[s] : b.i[s]].m;
        const double fx = m * b.fx[s], fy = m * b.fy[s], fz = m * b.fz[s];
        sums.head += first_member ? v4d{-fx, -fy, -fz, m * b.energy_i[s]} : v4d{fx, fy, fz, m * b.energy_j[s]};
        sums.drho_kd += v2d(m * v2d{b.work[s], b.w[s]});
      });
}

void gas_scatter_sse2(const GasPairBatch& b, const GasBatchSide* sides, GasSums* const* ri, GasSums* const* rj) {
  gas_scatter_lanes(b, sides, ri, rj);
}
__attribute__((target("avx2"))) void gas_scatter_avx2(const GasPairBatch& b, const GasBatchSide* sides,
                                                      GasSums* const* ri, GasSums* const* rj) {
  gas_scatter_lanes(b, sides, ri, rj);
}

struct GasGeometry {
  template <class W>
  [[gnu::always_inline]] static void run(const GasBatchSide* const& sides, GasPairBatch& b) {
    lanes::geometry<W>(sides, b);
  }
};
struct GasTerms {
  template <class W>
  [[gnu::always_inline]] static void run(const GasBatchSide* const& sides, const ViscosityParameters& viscosity,
                                         GasPairBatch& b) {
    gas_terms_lanes<W>(sides, viscosity, b);
  }
};
struct DensityGeometry {
  template <class W>
  [[gnu::always_inline]] static void run(const DensityBatchSide* const& sides, DensityPairBatch& b) {
    density_geometry_lanes<W>(sides, b);
  }
};
struct DensityTerms {
  template <class W>
  [[gnu::always_inline]] static void run(const DensityBatchSide* const& sides, DensityPairBatch& b) {
    density_terms_lanes<W>(sides, b);
  }
};

}  // namespace

void evaluate_gas_geometry(KernelType kernel, SimdLevel level, const GasBatchSide* sides, GasPairBatch& batch) {
  lanes::dispatch<GasGeometry>(kernel, level, sides, batch);
}

void evaluate_gas_batch(KernelType kernel, SimdLevel level, const GasBatchSide* sides,
                        const ViscosityParameters& viscosity, GasPairBatch& batch) {
  lanes::dispatch<GasTerms>(kernel, level, sides, viscosity, batch);
}

void scatter_gas_batch(SimdLevel level, const GasPairBatch& batch, const GasBatchSide* sides,
                       GasSums* const* receiver_i, GasSums* const* receiver_j) {
  // AVX-512 has nothing wider to offer four-wide sums: it takes the AVX2 form.
  if (level == SimdLevel::sse2) {
    gas_scatter_sse2(batch, sides, receiver_i, receiver_j);
  } else {
    gas_scatter_avx2(batch, sides, receiver_i, receiver_j);
  }
}

void evaluate_density_geometry(KernelType kernel, SimdLevel level, const DensityBatchSide* sides, DensityPairBatch& batch) {
  lanes::dispatch<DensityGeometry>(kernel, level, sides, batch);
}

void evaluate_density_batch(KernelType kernel, SimdLevel level, const DensityBatchSide* sides, DensityPairBatch& batch) {
  lanes::dispatch<DensityTerms>(kernel, level, sides, batch);
}

}  // namespace deflect::solver::pair
