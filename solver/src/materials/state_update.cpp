// The state update of a material group after a stage (PHYSICS.md §2-§5 in order).
#include "deflect/solver/materials/stages.hpp"
#include "deflect/solver/parallel.hpp"

#include <algorithm>
#include <cmath>

namespace deflect::solver {

void update_material_group(ParticleStore& store, const Material& material, std::span<const std::uint32_t> members,
                           bool committed, std::vector<double>& matrix_density) {
  const auto& rho = store.get<field::Density>();
  auto& P = store.get<field::Pressure>();
  auto& c = store.get<field::SoundSpeed>();
  auto& alpha = store.get<field::Distension>();
  auto& D = store.get<field::Damage>();
  auto& S = store.get<field::DeviatoricStress>();
  auto& S_half = store.get<field::DeviatoricStressHalf>();
  auto& G = store.get<field::ShearModulus>();
  auto& Y = store.get<field::YieldStress>();
  auto& c_l = store.get<field::LongitudinalSoundSpeed>();
  auto& plastic = store.get<field::PlasticStrain>();
  auto& eps_v = store.get<field::VolumetricStrain>();
  auto& eps_min = store.get<field::MinVolumetricStrain>();
  const auto& crack = store.get<field::CrackFraction>();

  // 1. Distension from the compaction history; the EOS sees the matrix density alpha rho.
  // Each stage runs over the group in contiguous blocks, one per thread; every model is const.
  if (material.porosity) {
    const auto& p = material.porosity->parameters();
    parallel_for_each(members, [&](std::uint32_t i) {
      if (committed) eps_min[i] = std::min(eps_min[i], eps_v[i]);
      alpha[i] = strain_alpha_distension(p, std::min(eps_min[i], eps_v[i]));
      matrix_density[i] = alpha[i] * rho[i];
    });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) { alpha[i] = 1.0; });
  }
  // 2. EOS.
  const EosInput in{material.porosity ? matrix_density.data() : rho.data(),
                    store.get<field::SpecificEnergy>().data()};
  parallel_blocks(members, [&](std::span<const std::uint32_t> block) { material.eos->evaluate(in, {P.data(), c.data()}, block); });
  // 3. Damage-modified pressure (tensile cut-offs) of the matrix.
  if (material.damage) {
    parallel_blocks(members, [&](std::span<const std::uint32_t> block) {
      for (const auto i : block) D[i] = std::min(1.0, crack[i] * crack[i] * crack[i]);
      material.damage->limit_pressure(P.data(), D.data(), block);
    });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) { D[i] = 0.0; });
  }
  // 4. Porosity: the bulk carries the matrix pressure over its solid fraction, P = P_s / alpha.
  //    (c stays the matrix value: K and rho both scale with 1/alpha.)
  if (material.porosity) parallel_for_each(members, [&](std::uint32_t i) { P[i] /= alpha[i]; });
  // 5. Strength: G and Y from (P, D, alpha), radial return of S onto the yield surface.
  if (material.strength) {
    const StrengthInput strength_in{P.data(), D.data(), alpha.data()};
    parallel_blocks(members, [&](std::span<const std::uint32_t> block) {
      material.strength->shear_modulus(strength_in, G.data(), block);
      material.strength->yield_stress(strength_in, Y.data(), block);
    });
    parallel_for_each(members, [&](std::uint32_t i) {
      const double equivalent = von_mises(S[i]);
      if (equivalent > Y[i]) {
        const double f = Y[i] / equivalent;
        for (auto& component : S[i]) component *= f;
        if (committed && G[i] > 0.0) plastic[i] += (equivalent - Y[i]) / (3.0 * G[i]);
      }
      if (committed) S_half[i] = S[i];
      c_l[i] = std::sqrt(c[i] * c[i] + 4.0 * G[i] / (3.0 * rho[i]));
    });
  } else {
    parallel_for_each(members, [&](std::uint32_t i) {
      G[i] = 0.0;
      Y[i] = 0.0;
      S[i] = SymTensor{};
      c_l[i] = c[i];
    });
  }
}

}  // namespace deflect::solver
