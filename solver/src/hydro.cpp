#include "deflect/solver/hydro.hpp"

#include "deflect/solver/pair/gas_pair.hpp"
#include "deflect/solver/pair/gas_pair_batch.hpp"
#include "deflect/solver/pair/gradient_pair.hpp"
#include "deflect/solver/pair_loop.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <vector>

namespace deflect::solver {

namespace {

struct DensitySum {
  double rho = 0.0;
  void merge(const DensitySum& o) { rho += o.rho; }
};
// A DensitySum held in a register by the batched scatter.
struct HeldDensity {
  double rho = 0.0;
  void load(const DensitySum& acc) { rho = acc.rho; }
  void store(DensitySum& acc) const { acc.rho = rho; }
};

struct GradientSum {
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d correction = Eigen::Matrix3d::Zero();
  void merge(const GradientSum& o) {
    gradient += o.gradient;
    correction += o.correction;
  }
};


// The hydro velocity gradient corrects wherever M is invertible at all (|det M| > 1e-3): the
// reconstruction needs the best linear gradient even in thin neighbourhoods. The solid sweep's
// stricter det M > 0.1 (NumericsConfig::correct_velocity_gradient) protects the stress rate.
constexpr double kHydroGradientMinDeterminant = 1e-3;

}  // namespace

PairCounts sum_density(ParticleStore& store, const PairList& pairs, const Kernel& kernel, GasPairEngine engine) {
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& m = store.get<field::Mass>();
  const auto& h = store.get<field::SmoothingLength>();
  auto& rho = store.get<field::Density>();
  auto& sums = thread_scratch<PairAccumulators<DensitySum>>();
  const pair::SimdLevel level = pair::best_simd_level();
  PairCounts counts;
  if (engine == GasPairEngine::scalar || level == pair::SimdLevel::sse2) {
    // The batch needs gathers: without AVX2 the scalar sweep is faster (bench/README.md).
    with_kernel(kernel.type(), [&](auto W) {
      const double extent = W.extent;
      counts = for_each_pair<Cutoff::either>(pairs, x, h, n, extent, sums,
                                             [&](const PairGeometry& g, DensitySum* acc_i, DensitySum* acc_j) __attribute__((always_inline)) {
                                               if (acc_i && g.r < extent * h[g.i]) acc_i->rho += m[g.j] * W.value(g.r, h[g.i]);
                                               if (acc_j && g.r < extent * h[g.j]) acc_j->rho += m[g.i] * W.value(g.r, h[g.j]);
                                             });
    });
  } else {
    auto& sides = thread_scratch<std::vector<pair::DensityBatchSide>>();
    sides.resize(store.size());
    parallel_for(store.size(), [&](std::size_t i) { sides[i] = {x[i][0], x[i][1], x[i][2], h[i], m[i]}; });
    const pair::DensityBatchSide* side = sides.data();
    const KernelType type = kernel.type();
    counts = for_each_pair_batched<pair::DensityPairBatch>(
        pairs, n, sums, [&](pair::DensityPairBatch& b) { pair::evaluate_density_geometry(type, level, side, b); },
        [&](pair::DensityPairBatch& b) { pair::evaluate_density_batch(type, level, side, b); },
        [&](const pair::DensityPairBatch& b, DensitySum* const* receiver_i, DensitySum* const* receiver_j) {
          // The run's first member's sum held in a register (pair::scatter_in_runs).
          pair::scatter_in_runs<HeldDensity>(
              b.count, receiver_i, receiver_j, [&](HeldDensity& sum, std::size_t s, bool first_member) __attribute__((always_inline)) {
                sum.rho += first_member ? side[b.j[s]].m * b.w_i[s] : side[b.i[s]].m * b.w_j[s];
              });
        });
  }
  with_kernel(kernel.type(), [&](auto W) {
    parallel_for(n, [&](std::size_t i) { rho[i] = m[i] * W.value(0.0, h[i]) + sums[i].rho; });
  });
  return counts;
}

PairCounts velocity_gradients(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                              ActiveParticles active) {
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  const auto& m = store.get<field::Mass>();
  const auto& h = store.get<field::SmoothingLength>();
  const auto& rho = store.get<field::Density>();
  auto& gradient = store.get<field::VelocityGradient>();
  auto& sums = thread_scratch<PairAccumulators<GradientSum>>();
  PairCounts counts;
  with_kernel(kernel.type(), [&](auto W) {
    counts = for_each_pair<Cutoff::symmetric>(
        pairs, x, h, n, W.extent, sums, [&](const PairGeometry& g, GradientSum* acc_i, GradientSum* acc_j) __attribute__((always_inline)) {
          const Vec3 grad_w = g.r_ij * W.gradient_factor(g.r, g.h_ij);  // grad_i W_ij = -grad_j W_ij
          const Vec3 v_ij = v[g.i] - v[g.j];
          if (acc_i) pair::add_gradient_terms(acc_i->gradient, acc_i->correction, m[g.j] / rho[g.j], v_ij, g.r_ij, grad_w);
          if (acc_j) pair::add_gradient_terms(acc_j->gradient, acc_j->correction, m[g.i] / rho[g.i], v_ij, g.r_ij, grad_w);
        }, active);
  });
  parallel_for(n, [&](std::size_t i) {
    if (!active(i)) return;
    gradient[i] = pair::corrected_gradient(sums[i].gradient, sums[i].correction, kHydroGradientMinDeterminant, true);
  });
  return counts;
}

PairCounts hydro_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel,
                             const ViscosityParameters& viscosity, ActiveParticles active, PairExchange* exchange,
                             GasPairEngine engine) {
  const std::size_t n = store.n_owned();
  const std::size_t n_all = store.size();
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  const auto& m = store.get<field::Mass>();
  const auto& h = store.get<field::SmoothingLength>();
  const auto& rho = store.get<field::Density>();
  const auto& P = store.get<field::Pressure>();
  const auto& c = store.get<field::SoundSpeed>();
  const auto& u = store.get<field::SpecificEnergy>();
  const auto& grad_v = store.get<field::VelocityGradient>();
  auto& a = store.get<field::Acceleration>();
  auto& du = store.get<field::EnergyRate>();
  auto& drho = store.get<field::DensityRate>();
  auto& divv = store.get<field::VelocityDivergence>();
  auto& kernel_density = store.get<field::KernelDensity>();
  const bool reconstruct = viscosity.reconstruction;

  auto& sums = thread_scratch<PairAccumulators<pair::GasSums>>();
  if (exchange) exchange->prepare(pairs.size());
  const pair::SimdLevel level = pair::best_simd_level();
  PairCounts counts;
  // The batch carries the plain viscosity; reconstruction and conductivity take the scalar sweep,
  // and so does a host without AVX2 (the batch needs gathers).
  if (engine == GasPairEngine::scalar || reconstruct || viscosity.conductivity.alpha > 0.0 ||
      level == pair::SimdLevel::sse2) {
    // Each particle's side of its pairs, once per sweep (owned and ghosts).
    auto& sides = thread_scratch<std::vector<pair::GasSide>>();
    sides.resize(n_all);
    parallel_for(n_all, [&](std::size_t i) {
      pair::GasSide& s = sides[i];
      s.v = v[i];
      s.m = m[i];
      s.rho = rho[i];
      s.P_over_rho2 = P[i] / (rho[i] * rho[i]);
      s.P = P[i];
      s.c = c[i];
      s.u = u[i];
      s.spacing = reconstruct ? std::cbrt(m[i] / rho[i]) : 0.0;
      s.grad_v = reconstruct ? &grad_v[i] : nullptr;
    });
    auto add = [](pair::GasSums& acc, double mass, const Vec3& f, double energy, double work, double w) __attribute__((always_inline)) {
      for (int a = 0; a < 3; ++a) acc.a[a] += mass * f[a];
      acc.du += mass * energy;
      acc.drho += mass * work;
      acc.kernel_density += mass * w;
    };
    with_kernel(kernel.type(), [&](auto W) {
      counts = for_each_pair<Cutoff::symmetric>(pairs, x, h, n, W.extent, sums, [&](const PairGeometry& g, pair::GasSums* acc_i, pair::GasSums* acc_j) __attribute__((always_inline)) {
        const pair::GasSide& si = sides[g.i];
        const pair::GasSide& sj = sides[g.j];
        const Vec3 grad_w = g.r_ij * W.gradient_factor(g.r, g.h_ij);  // grad_i W_ij
        const pair::GasPairTerms t = pair::gas_pair(si, sj, g.r_ij, g.r2, g.r, g.h_ij, grad_w, viscosity);
        if (exchange) exchange->record(g.k, -t.force_per_mass2, t.energy_i, t.energy_j);
        const double w = W.value(g.r, g.h_ij);
        // a_i -= m_j F is formed as a_i + m_j (-F): the same rounding, one helper for both members.
        if (acc_i) add(*acc_i, sj.m, -t.force_per_mass2, t.energy_i, t.work, w);
        if (acc_j) add(*acc_j, si.m, t.force_per_mass2, t.energy_j, t.work, w);
      }, active);
    });
  } else {
    auto& sides = thread_scratch<std::vector<pair::GasBatchSide>>();
    sides.resize(n_all);
    parallel_for(n_all, [&](std::size_t i) {
      sides[i] = {x[i][0], x[i][1], x[i][2], h[i], v[i][0], v[i][1], v[i][2], rho[i], c[i],
                  P[i] / (rho[i] * rho[i]), m[i]};
    });
    const pair::GasBatchSide* side = sides.data();
    const KernelType type = kernel.type();
    counts = for_each_pair_batched<pair::GasPairBatch>(
        pairs, n, sums, [&](pair::GasPairBatch& b) { pair::evaluate_gas_geometry(type, level, side, b); },
        [&](pair::GasPairBatch& b) { pair::evaluate_gas_batch(type, level, side, viscosity, b); },
        [&](const pair::GasPairBatch& b, pair::GasSums* const* receiver_i, pair::GasSums* const* receiver_j) {
          if (exchange && b.count > 0) {
            auto& records = exchange->block_of_place(b.k[0]);  // a batch lies in one thread's block
            for (std::size_t s = 0; s < b.count; ++s)
              records.push_back({b.k[s], Vec3(-b.fx[s], -b.fy[s], -b.fz[s]), b.energy_i[s], b.energy_j[s]});
          }
          pair::scatter_gas_batch(level, b, side, receiver_i, receiver_j);
        },
        active);
  }
  parallel_for(n, [&](std::size_t i) {
    if (!active(i)) return;
    a[i] = Vec3(sums[i].a[0], sums[i].a[1], sums[i].a[2]);
    du[i] = sums[i].du;
    drho[i] = sums[i].drho;
    kernel_density[i] = m[i] * kernel.value(0.0, h[i]) + sums[i].kernel_density;
    divv[i] = -drho[i] / rho[i];
  });
  return counts;
}

void update_smoothing_length(ParticleStore& store, double nodes_per_h, double max_ratio, double h_min,
                             double h_max) {
  const std::size_t n = store.n_owned();
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  auto& h = store.get<field::SmoothingLength>();
  parallel_for(n, [&](std::size_t i) {
    const double ideal = nodes_per_h * std::cbrt(m[i] / rho[i]);
    const double limited = std::clamp(ideal, h[i] / max_ratio, h[i] * max_ratio);
    h[i] = std::clamp(limited, h_min, h_max);
  });
}

}  // namespace deflect::solver
