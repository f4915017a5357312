#include "deflect/solver/hydro.hpp"

#include "deflect/solver/pair/gas_pair.hpp"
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

struct GradientSum {
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d correction = Eigen::Matrix3d::Zero();
  void merge(const GradientSum& o) {
    gradient += o.gradient;
    correction += o.correction;
  }
};

struct GasSum {
  Vec3 a = Vec3::Zero();
  double du = 0.0, drho = 0.0, kernel_density = 0.0;
  void merge(const GasSum& o) {
    a += o.a;
    du += o.du;
    drho += o.drho;
    kernel_density += o.kernel_density;
  }
};

// The hydro velocity gradient corrects wherever M is invertible at all (|det M| > 1e-3): the
// reconstruction needs the best linear gradient even in thin neighbourhoods. The solid sweep's
// stricter det M > 0.1 (NumericsConfig::correct_velocity_gradient) protects the stress rate.
constexpr double kHydroGradientMinDeterminant = 1e-3;

}  // namespace

PairCounts sum_density(ParticleStore& store, const PairList& pairs, const Kernel& kernel) {
  const std::size_t n = store.n_owned();
  const auto& x = store.get<field::Position>();
  const auto& m = store.get<field::Mass>();
  const auto& h = store.get<field::SmoothingLength>();
  auto& rho = store.get<field::Density>();
  auto& sums = thread_scratch<PairAccumulators<DensitySum>>();
  PairCounts counts;
  with_kernel(kernel.type(), [&](auto W) {
    const double extent = W.extent;
    counts = for_each_pair<Cutoff::either>(pairs, x, h, n, extent, sums,
                                  [&](const PairGeometry& g, DensitySum* acc_i, DensitySum* acc_j) __attribute__((always_inline)) {
                                    if (acc_i && g.r < extent * h[g.i]) acc_i->rho += m[g.j] * W.value(g.r, h[g.i]);
                                    if (acc_j && g.r < extent * h[g.j]) acc_j->rho += m[g.i] * W.value(g.r, h[g.j]);
                                  });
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
                             const ViscosityParameters& viscosity, ActiveParticles active, PairExchange* exchange) {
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

  auto& sums = thread_scratch<PairAccumulators<GasSum>>();
  if (exchange) exchange->prepare(pairs.size());
  PairCounts counts;
  with_kernel(kernel.type(), [&](auto W) {
    counts = for_each_pair<Cutoff::symmetric>(pairs, x, h, n, W.extent, sums, [&](const PairGeometry& g, GasSum* acc_i, GasSum* acc_j) __attribute__((always_inline)) {
      const pair::GasSide& si = sides[g.i];
      const pair::GasSide& sj = sides[g.j];
      const Vec3 grad_w = g.r_ij * W.gradient_factor(g.r, g.h_ij);  // grad_i W_ij
      const pair::GasPairTerms t = pair::gas_pair(si, sj, g.r_ij, g.r2, g.r, g.h_ij, grad_w, viscosity);
      if (exchange) exchange->record(g.k, -t.force_per_mass2, t.energy_i, t.energy_j);
      const double w = W.value(g.r, g.h_ij);
      if (acc_i) {
        acc_i->a -= sj.m * t.force_per_mass2;
        acc_i->du += sj.m * t.energy_i;
        acc_i->drho += sj.m * t.work;
        acc_i->kernel_density += sj.m * w;
      }
      if (acc_j) {
        acc_j->a += si.m * t.force_per_mass2;
        acc_j->du += si.m * t.energy_j;
        acc_j->drho += si.m * t.work;
        acc_j->kernel_density += si.m * w;
      }
    }, active);
  });
  parallel_for(n, [&](std::size_t i) {
    if (!active(i)) return;
    a[i] = sums[i].a;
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
