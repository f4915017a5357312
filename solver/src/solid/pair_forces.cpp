// The solid pair sweep: PHYSICS.md §1 with sigma = S - P I (the pair terms: pair/solid_pair.hpp),
// plus the velocity gradient -sum_j V_j v_ij (x) grad W_ij and, where the correction is on, its
// correction matrix. Compiled once per kernel and per correction setting, so a run pays only for
// the physics it has.
#include "solid.hpp"

#include "deflect/solver/pair/gradient_pair.hpp"
#include "deflect/solver/pair/solid_pair.hpp"
#include "deflect/solver/pair/solid_pair_batch.hpp"
#include "deflect/solver/pair_loop.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace deflect::solver::solid {

namespace {

/// Gray, Monaghan & Swift (2001) eq. 2.4-2.7: R = -eps sum over tensile principal stresses of
/// sigma_a / rho^2 e_a e_a^T. Zero for a state without tension.
SymTensor artificial_stress(const SymTensor& S, double P, double rho, double epsilon) {
  Matrix3 sigma = to_matrix(S);
  sigma.diagonal().array() -= P;
  Eigen::SelfAdjointEigenSolver<Matrix3> eigen;
  eigen.computeDirect(sigma);
  Matrix3 R = Matrix3::Zero();
  for (int a = 0; a < 3; ++a) {
    const double s = eigen.eigenvalues()[a];
    if (s > 0.0) R -= (epsilon * s / (rho * rho)) * eigen.eigenvectors().col(a) * eigen.eigenvectors().col(a).transpose();
  }
  return to_sym(R);
}

template <bool Correct>
using SolidSum = pair::SolidSums<Correct>;

// det M > 0.1: the stress rate takes the corrected gradient only from a well-filled
// neighbourhood (NumericsConfig::correct_velocity_gradient).
constexpr double kSolidGradientMinDeterminant = 0.1;

/// What one pair adds to one member's sums (the other member's m and V; the force enters i's sum
/// with +, j's with -), shared by the scalar and the batched sweep so that both sum the same products.
template <bool Correct, bool MemberI>
[[gnu::always_inline]] inline void add_pair(SolidSum<Correct>& acc, double m_other, double volume_other, const Vec3& force,
                                            double energy, double work, double w, const Vec3& v_ij, const Vec3& r_ij,
                                            const Vec3& grad_w) {
  for (int c = 0; c < 3; ++c) {
    if constexpr (MemberI) {
      acc.a[c] += m_other * force[c];
    } else {
      acc.a[c] -= m_other * force[c];
    }
  }
  acc.du -= m_other * energy;
  acc.drho += m_other * work;
  acc.kernel_density += m_other * w;
  pair::subtract_outer(acc.gradient, volume_other, v_ij, grad_w);
  if constexpr (Correct) pair::subtract_outer(acc.correction, volume_other, r_ij, grad_w);
}

/// Owned particles' fields from their merged sums.
template <bool Correct, class W>
void write_sums(ParticleStore& store, const PairAccumulators<SolidSum<Correct>>& sums, ActiveParticles active) {
  const auto& h = store.get<field::SmoothingLength>();
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  auto& a = store.get<field::Acceleration>();
  auto& du = store.get<field::EnergyRate>();
  auto& drho = store.get<field::DensityRate>();
  auto& divv = store.get<field::VelocityDivergence>();
  auto& kernel_density = store.get<field::KernelDensity>();
  auto& grad_v = store.get<field::VelocityGradient>();
  parallel_for(store.n_owned(), [&](std::size_t i) {
    if (!active(i)) return;
    const SolidSum<Correct>& s = sums[i];
    a[i] = Vec3(s.a[0], s.a[1], s.a[2]);
    du[i] = s.du;
    drho[i] = s.drho;
    kernel_density[i] = m[i] * W::value(0.0, h[i]) + s.kernel_density;
    divv[i] = -drho[i] / rho[i];
    const Matrix3 gradient = Eigen::Map<const Matrix3>(s.gradient);
    // The raw sum equals (true gradient) M_i; undo M_i where it is well conditioned.
    if constexpr (Correct) {
      grad_v[i] = pair::corrected_gradient(gradient, Eigen::Map<const Matrix3>(s.correction), kSolidGradientMinDeterminant, false);
    } else {
      grad_v[i] = gradient;
    }
  });
}

// The scalar sweep: one pair at a time through pair::solid_pair. It carries the artificial stress,
// and is the reference the batched sweep is tested against.
template <bool Correct, class W>
PairCounts solid_sweep(ParticleStore& store, const PairList& pairs, const std::vector<pair::SolidSide>& sides,
                       const std::vector<SymTensor>& artificial, const NumericsConfig& numerics,
                       ActiveParticles active, PairExchange* exchange, W) {
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& h = store.get<field::SmoothingLength>();
  const auto& visc = numerics.viscosity;
  const auto& as = numerics.artificial_stress;
  const bool use_artificial_stress = as.epsilon > 0.0;

  using Sum = SolidSum<Correct>;
  auto& sums = thread_scratch<PairAccumulators<Sum>>();
  if (exchange) exchange->prepare(pairs.size());
  const PairCounts counts = for_each_pair<Cutoff::symmetric>(
      pairs, x, h, n, W::extent, sums, [&](const PairGeometry& g, Sum* acc_i, Sum* acc_j) __attribute__((always_inline)) {
    const pair::SolidSide& si = sides[g.i];
    const pair::SolidSide& sj = sides[g.j];
    const Vec3 grad_w = g.r_ij * W::gradient_factor(g.r, g.h_ij);  // grad_i W_ij
    double weight = 0.0;
    const SymTensor* R_i = nullptr;
    const SymTensor* R_j = nullptr;
    if (use_artificial_stress) {
      const double dp = g.h_ij / numerics.nodes_per_h;  // the particle spacing h refers to
      weight = std::pow(W::value(g.r, g.h_ij) / W::value(dp, g.h_ij), as.exponent);
      R_i = &artificial[g.i];
      R_j = &artificial[g.j];
    }
    const pair::SolidPairTerms t = pair::solid_pair(si, sj, g.r_ij, g.r2, g.r, g.h_ij, grad_w, visc, R_i, R_j, weight);
    if (exchange) exchange->record(g.k, t.force_per_mass2, -t.energy_i, -t.energy_j);
    const double w = W::value(g.r, g.h_ij);
    if (acc_i) add_pair<Correct, true>(*acc_i, sj.m, sj.volume, t.force_per_mass2, t.energy_i, t.work, w, t.v_ij, g.r_ij, grad_w);
    if (acc_j) add_pair<Correct, false>(*acc_j, si.m, si.volume, t.force_per_mass2, t.energy_j, t.work, w, t.v_ij, g.r_ij, grad_w);
  }, active);
  write_sums<Correct, W>(store, sums, active);
  return counts;
}

// The batched sweep: pair terms from pair::evaluate_solid_batch (several pairs per instruction),
// scattered in list order by pair::scatter_solid_batch (add_pair's operations, 4 per instruction).
// No artificial stress.
template <bool Correct, class W>
PairCounts solid_sweep_batched(ParticleStore& store, const PairList& pairs, const std::vector<pair::BatchSide>& sides,
                               bool any_damage, const NumericsConfig& numerics, pair::SimdLevel level,
                               ActiveParticles active, PairExchange* exchange, W) {
  using Sum = SolidSum<Correct>;
  auto& sums = thread_scratch<PairAccumulators<Sum>>();
  if (exchange) exchange->prepare(pairs.size());
  const pair::BatchSide* side = sides.data();
  const PairCounts counts = for_each_pair_batched<pair::SolidPairBatch>(
      pairs, store.n_owned(), sums,
      [&](pair::SolidPairBatch& batch) { pair::evaluate_pair_geometry(W::type, level, side, batch); },
      [&](pair::SolidPairBatch& batch) {
        pair::evaluate_solid_batch(W::type, level, side, numerics.viscosity, any_damage, batch);
      },
      [&](const pair::SolidPairBatch& b, Sum* const* receiver_i, Sum* const* receiver_j) {
        if (exchange && b.count > 0) {
          auto& records = exchange->block_of_place(b.k[0]);  // a batch lies in one thread's block
          for (std::size_t s = 0; s < b.count; ++s)
            records.push_back({b.k[s], Vec3(b.fx[s], b.fy[s], b.fz[s]), -b.energy_i[s], -b.energy_j[s]});
        }
        pair::scatter_solid_batch(level, b, side, receiver_i, receiver_j);
      },
      active);
  write_sums<Correct, W>(store, sums, active);
  return counts;
}

}  // namespace

PairCounts solid_derivatives(ParticleStore& store, const PairList& pairs, const Kernel& kernel, const NumericsConfig& numerics,
                             ActiveParticles active, PairExchange* exchange, SolidPairEngine engine) {
  const std::size_t n_all = store.size();
  const auto& v = store.get<field::Velocity>();
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  const auto& P = store.get<field::Pressure>();
  const auto& c = store.get<field::SoundSpeed>();
  const auto& S = store.get<field::DeviatoricStress>();
  const auto& D = store.get<field::Damage>();
  const auto& as = numerics.artificial_stress;
  const bool use_artificial_stress = as.epsilon > 0.0;

  // Each particle's side of its pairs, owned and ghosts alike (ghosts carry S, P, rho, D), once
  // per evaluation rather than once per pair, in the form of the sweep that runs. The batched
  // kernel pays only where lanes are wide enough to carry its gathers: on an SSE2-only host it
  // runs lane by lane and is slower than the scalar sweep (bench/README.md).
  const pair::SimdLevel level = pair::best_simd_level();
  if (!use_artificial_stress && engine == SolidPairEngine::batched && level != pair::SimdLevel::sse2) {
    const auto& x = store.get<field::Position>();
    const auto& h = store.get<field::SmoothingLength>();
    auto& sides = thread_scratch<std::vector<pair::BatchSide>>();
    sides.resize(n_all);
    parallel_for(n_all, [&](std::size_t i) {
      pair::BatchSide& s = sides[i];
      const double inv_rho2 = 1.0 / (rho[i] * rho[i]);
      s.x = x[i][0];
      s.y = x[i][1];
      s.z = x[i][2];
      s.h = h[i];
      s.vx = v[i][0];
      s.vy = v[i][1];
      s.vz = v[i][2];
      s.rho = rho[i];
      s.c = c[i];
      s.p_over_rho2 = P[i] * inv_rho2;
      for (int k = 0; k < 6; ++k) s.s_over_rho2[k] = S[i][k] * inv_rho2;
      s.damage = D[i];
      s.m = m[i];
      s.volume = m[i] / rho[i];
    });
    const bool any_damage = std::any_of(D.begin(), D.begin() + static_cast<std::ptrdiff_t>(n_all), [](double d) { return d > 0.0; });
    return with_kernel(kernel.type(), [&](auto W) {
      return numerics.correct_velocity_gradient
                 ? solid_sweep_batched<true>(store, pairs, sides, any_damage, numerics, level, active, exchange, W)
                 : solid_sweep_batched<false>(store, pairs, sides, any_damage, numerics, level, active, exchange, W);
    });
  }
  auto& sides = thread_scratch<std::vector<pair::SolidSide>>();
  auto& artificial = thread_scratch<std::vector<SymTensor>>();
  sides.resize(n_all);
  artificial.resize(use_artificial_stress ? n_all : 0);
  parallel_for(n_all, [&](std::size_t i) {
    pair::SolidSide& s = sides[i];
    const double inv_rho2 = 1.0 / (rho[i] * rho[i]);
    s.v = v[i];
    s.m = m[i];
    s.rho = rho[i];
    s.volume = m[i] / rho[i];
    s.c = c[i];
    s.P_over_rho2 = P[i] * inv_rho2;
    for (int k = 0; k < 6; ++k) s.S_over_rho2[k] = S[i][k] * inv_rho2;
    s.damage = D[i];
    if (use_artificial_stress) artificial[i] = artificial_stress(S[i], P[i], rho[i], as.epsilon);
  });
  return with_kernel(kernel.type(), [&](auto W) {
    return numerics.correct_velocity_gradient ? solid_sweep<true>(store, pairs, sides, artificial, numerics, active, exchange, W)
                                              : solid_sweep<false>(store, pairs, sides, artificial, numerics, active, exchange, W);
  });
}

}  // namespace deflect::solver::solid
