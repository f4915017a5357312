// Per-particle rates of the solid state: PHYSICS.md §3 (Jaumann stress rate), §4 (activation
// strain and crack growth), §5 (volumetric strain of the compaction model).
#include "deflect/solver/materials/stages.hpp"

#include "deflect/solver/parallel.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace deflect::solver {

using Matrix3 = Eigen::Matrix3d;

namespace {
double largest_eigenvalue(const Matrix3& m) {
  Eigen::SelfAdjointEigenSolver<Matrix3> eigen;
  eigen.computeDirect(m, Eigen::EigenvaluesOnly);
  return eigen.eigenvalues()[2];  // ascending order
}
}  // namespace

void material_group_rates(ParticleStore& store, const Material& material, std::span<const std::uint32_t> members,
                          const NumericsConfig& numerics, double kernel_extent) {
  const auto& grad_v = store.get<field::VelocityGradient>();
  const auto& G = store.get<field::ShearModulus>();
  const auto& S = store.get<field::DeviatoricStress>();
  auto& S_rate = store.get<field::DeviatoricStressRate>();
  const bool rotate = numerics.stress_rotation == StressRotation::jaumann;

  if (material.strength) {
    parallel_for_each(members, [&](std::uint32_t i) {
      const Matrix3& L = grad_v[i];
      const Matrix3 strain_rate = 0.5 * (L + L.transpose());
      Matrix3 rate = 2.0 * G[i] * strain_rate;
      rate.diagonal().array() -= 2.0 * G[i] * strain_rate.trace() / 3.0;
      if (rotate) {
        const Matrix3 spin = 0.5 * (L - L.transpose());
        const Matrix3 s = to_matrix(S[i]);
        rate += spin * s - s * spin;
      }
      S_rate[i] = to_sym(rate);
    });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) { S_rate[i] = SymTensor{}; });
  }

  auto& s_rate = store.get<field::CrackFractionRate>();
  auto& E_rate = store.get<field::ActivationStrainTensorRate>();
  if (material.damage) {
    const auto& p = material.damage->parameters();
    const auto& E = store.get<field::ActivationStrainTensor>();
    const auto& s = store.get<field::CrackFraction>();
    const auto& weakest = store.get<field::WeakestFlawStrain>();
    const auto& flaw_volume = store.get<field::FlawVolume>();
    const auto& c_l = store.get<field::LongitudinalSoundSpeed>();
    const auto& c = store.get<field::SoundSpeed>();
    const auto& h = store.get<field::SmoothingLength>();
    const auto& rho = store.get<field::Density>();
    const auto& P = store.get<field::Pressure>();
    parallel_for_each(members, [&](std::uint32_t i) {
      const Matrix3& L = grad_v[i];
      const Matrix3 strain = to_matrix(E[i]);
      Matrix3 rate = 0.5 * (L + L.transpose());
      if (rotate) {
        const Matrix3 spin = 0.5 * (L - L.transpose());
        rate += spin * strain - strain * spin;
      }
      E_rate[i] = to_sym(rate);

      double activation = 0.0;
      if (p.activation == ActivationStrain::pseudo_plastic_strain) {
        activation = largest_eigenvalue(strain);
      } else {
        Matrix3 sigma = to_matrix(S[i]);
        sigma.diagonal().array() -= P[i];
        const double K = rho[i] * c[i] * c[i];
        const double young = G[i] > 0.0 ? 9.0 * K * G[i] / (3.0 * K + G[i]) : 3.0 * K;
        activation = largest_eigenvalue(sigma) / young;
      }
      const double limit = damage_limit(p, activation, weakest[i], flaw_volume[i]);
      // Cracks grow at c_g c_l across the particle's kernel support until the active flaws'
      // share of damage is reached; D never heals.
      s_rate[i] = (limit > 0.0 && s[i] < std::cbrt(limit)) ? p.crack_speed_fraction * c_l[i] / (kernel_extent * h[i])
                                                            : 0.0;
    });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) {
      s_rate[i] = 0.0;
      E_rate[i] = SymTensor{};
    });
  }

  auto& eps_rate = store.get<field::VolumetricStrainRate>();
  if (material.porosity) {
    const auto& divv = store.get<field::VelocityDivergence>();
    const auto& du = store.get<field::EnergyRate>();
    parallel_for_each(members, [&](std::uint32_t i) { eps_rate[i] = material.porosity->compaction_strain_rate(divv[i], du[i]); });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) { eps_rate[i] = 0.0; });
  }
}

void seed_flaws(ParticleStore& store, const WeibullDamage& damage, std::span<const std::uint32_t> members) {
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  const auto& id = store.get<field::GlobalId>();
  auto& weakest = store.get<field::WeakestFlawStrain>();
  auto& volume = store.get<field::FlawVolume>();
  for (const auto i : members) {
    if (weakest[i] > 0.0) continue;  // already seeded (a restart, or a set-up that seeds itself)
    volume[i] = m[i] / rho[i];
    weakest[i] = weakest_flaw_strain(damage.parameters(), volume[i], damage.parameters().seed, id[i]);
  }
}

}  // namespace deflect::solver
