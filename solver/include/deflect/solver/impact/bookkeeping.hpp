#pragma once
// Momentum and mass bookkeeping of an impact (PHYSICS.md section 6), per rank. These are pure
// functions over the owned particles; ImpactDiagnostics reduces them over the ranks.
//
// Ejecta (Kumamoto et al. 2022): material, of target or impactor alike, at least min_height above
// the ORIGINAL surface (outside the initial shape and farther than min_height from it) and moving
// away from the initial target centroid faster than the escape speed. Everything else is the
// asteroid, mass M_A. Delta V = (p_A . o) / M_A in the target's initial rest frame; with total
// momentum conserved this equals (p_total - p_ejecta) . o / M_A, which the budget lets one check.
#include "deflect/solver/impact/setup.hpp"

#include <span>
#include <vector>

namespace deflect::solver::impact {

class EjectaClassifier {
 public:
  EjectaClassifier(std::shared_ptr<const MeshQuery> surface, const Vec3& centroid, EjectaRule rule)
      : surface_(std::move(surface)), centroid_(centroid), rule_(rule) {}
  /// Cheapest test first: the outward speed, then inside the shape, then the distance bound.
  bool is_ejecta(const Vec3& position, const Vec3& velocity) const {
    const Vec3 radial = position - centroid_;
    const double r = radial.norm();
    if (!(r > 0.0) || velocity.dot(radial) <= rule_.escape_speed_m_s * r) return false;
    if (surface_->inside(position)) return false;
    return !surface_->any_within(position, rule_.min_height_m);
  }

 private:
  std::shared_ptr<const MeshQuery> surface_;
  Vec3 centroid_;
  EjectaRule rule_;
};

/// Extensive totals of one rank (or of all after reduction); every member is a plain sum.
struct MomentumBudget {
  double total_mass = 0;               // [kg]
  double asteroid_mass = 0;            // [kg] M_A
  double ejecta_mass = 0;              // [kg]
  double impactor_mass_in_ejecta = 0;  // [kg]
  double target_mass = 0;              // [kg] target material, anywhere
  double damaged_target_mass = 0;      // [kg] target material with D above the threshold
  Vec3 total_momentum = Vec3::Zero();     // [kg m/s]
  Vec3 asteroid_momentum = Vec3::Zero();  // [kg m/s]
  Vec3 ejecta_momentum = Vec3::Zero();    // [kg m/s]
  double kinetic_energy = 0;   // [J]
  double internal_energy = 0;  // [J]

  static constexpr std::size_t packed_size = 17;
  std::vector<double> pack() const;
  static MomentumBudget unpack(std::span<const double> values);
};

/// Sums over the owned particles [0, n_owned) of `store`.
MomentumBudget local_budget(const ParticleStore& store, const EjectaClassifier& ejecta, int target_material_id,
                            double damage_threshold);

/// Delta V along o [m/s]: the asteroid's centre-of-mass velocity component; NaN without asteroid mass.
double delta_v_along(const MomentumBudget& budget, const Vec3& orbital_direction);

/// Rivkin et al. (2021): beta = [(M_A/M_s) dV - V_perp.o + V_n (eps.o)] / [V_n (n + eps).o], with n the
/// inward unit normal, V_n = V_s.n, V_perp = V_s - V_n n, eps the offset of the ejecta recoil direction
/// from n and o the orbital direction. NaN when the denominator vanishes.
double rivkin_beta(double asteroid_mass_kg, double impactor_mass_kg, double delta_v_m_s, const Vec3& impactor_velocity,
                   const Vec3& inward_normal, const Vec3& recoil_offset, const Vec3& orbital_direction);

}  // namespace deflect::solver::impact
