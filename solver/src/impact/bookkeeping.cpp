#include "deflect/solver/impact/bookkeeping.hpp"

#include <cmath>
#include <limits>

namespace deflect::solver::impact {

std::vector<double> MomentumBudget::pack() const {
  return {total_mass,        asteroid_mass,        ejecta_mass,         impactor_mass_in_ejecta, target_mass,
          damaged_target_mass, total_momentum.x(), total_momentum.y(), total_momentum.z(),     asteroid_momentum.x(),
          asteroid_momentum.y(), asteroid_momentum.z(), ejecta_momentum.x(), ejecta_momentum.y(), ejecta_momentum.z(),
          kinetic_energy,    internal_energy};
}

MomentumBudget MomentumBudget::unpack(std::span<const double> v) {
  MomentumBudget b;
  b.total_mass = v[0];
  b.asteroid_mass = v[1];
  b.ejecta_mass = v[2];
  b.impactor_mass_in_ejecta = v[3];
  b.target_mass = v[4];
  b.damaged_target_mass = v[5];
  b.total_momentum = Vec3(v[6], v[7], v[8]);
  b.asteroid_momentum = Vec3(v[9], v[10], v[11]);
  b.ejecta_momentum = Vec3(v[12], v[13], v[14]);
  b.kinetic_energy = v[15];
  b.internal_energy = v[16];
  return b;
}

MomentumBudget local_budget(const ParticleStore& store, const EjectaClassifier& ejecta, int target_material_id,
                            double damage_threshold) {
  const auto& x = store.get<field::Position>();
  const auto& v = store.get<field::Velocity>();
  const auto& m = store.get<field::Mass>();
  const auto& u = store.get<field::SpecificEnergy>();
  const auto& material = store.get<field::MaterialId>();
  const auto& damage = store.get<field::Damage>();
  MomentumBudget b;
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    const Vec3 p = m[i] * v[i];
    b.total_mass += m[i];
    b.total_momentum += p;
    b.kinetic_energy += 0.5 * m[i] * v[i].squaredNorm();
    b.internal_energy += m[i] * u[i];
    const bool is_target = material[i] == target_material_id;
    if (is_target) {
      b.target_mass += m[i];
      if (damage[i] > damage_threshold) b.damaged_target_mass += m[i];
    }
    if (ejecta.is_ejecta(x[i], v[i])) {
      b.ejecta_mass += m[i];
      b.ejecta_momentum += p;
      if (!is_target) b.impactor_mass_in_ejecta += m[i];
    } else {
      b.asteroid_mass += m[i];
      b.asteroid_momentum += p;
    }
  }
  return b;
}

double delta_v_along(const MomentumBudget& budget, const Vec3& orbital_direction) {
  if (!(budget.asteroid_mass > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return budget.asteroid_momentum.dot(orbital_direction) / budget.asteroid_mass;
}

double rivkin_beta(double asteroid_mass_kg, double impactor_mass_kg, double delta_v_m_s, const Vec3& impactor_velocity,
                   const Vec3& inward_normal, const Vec3& recoil_offset, const Vec3& orbital_direction) {
  const Vec3 n = inward_normal.normalized();
  const Vec3 o = orbital_direction.normalized();
  const double v_n = impactor_velocity.dot(n);
  const Vec3 v_perp = impactor_velocity - v_n * n;
  const double denominator = v_n * (n + recoil_offset).dot(o);
  if (denominator == 0.0 || !(impactor_mass_kg > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return ((asteroid_mass_kg / impactor_mass_kg) * delta_v_m_s - v_perp.dot(o) + v_n * recoil_offset.dot(o)) /
         denominator;
}

}  // namespace deflect::solver::impact
