#pragma once
// One particle store of named structure-of-arrays fields. Every per-particle quantity of every
// physics package lives here; each field declares its unit and its communication roles, so the
// halo, the load balancer, the output and the checkpoint know what to move without being told.
//
// Layout: owned particles occupy [0, n_owned), ghosts (copies from other ranks and periodic
// images) follow in [n_owned, size()). Physics loops never call MPI.
#include "deflect/solver/parallel.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <tuple>
#include <vector>

namespace deflect::solver {

using Vec3 = Eigen::Vector3d;
using SymTensor = std::array<double, 6>;  // xx yy zz xy xz yz

namespace role {
inline constexpr unsigned ghost = 1u;    // copied owner -> ghost before each derivative evaluation
inline constexpr unsigned migrate = 2u;  // travels with a particle when it changes rank
inline constexpr unsigned output = 4u;   // written to snapshots
inline constexpr unsigned restart = 8u;  // needed to continue a run bit-for-bit
inline constexpr unsigned state = migrate | restart;
// A ghost field that no step changes (mass, ids, material): sent when the halo is built, not when
// the ghosts of a kept halo are refreshed.
inline constexpr unsigned constant = 16u;
// Ghost fields that only some runs read of a ghost, so that a halo need not carry them elsewhere
// (Simulation::ghost_fields_not_read): the solid sweep's (stress, damage, distension), the time
// bins' (bin, ticks, half steps), and those that summed density sends after its sum (density and
// what follows from it) instead of before the evaluation.
inline constexpr unsigned solid_ghost = 32u;
inline constexpr unsigned binned_ghost = 64u;
inline constexpr unsigned after_density_sum = 128u;
}  // namespace role

namespace field {
#define DEFLECT_FIELD(Tag, Type, Name, Unit, Roles)          \
  struct Tag {                                               \
    using type = Type;                                       \
    static constexpr const char* name = Name;                \
    static constexpr const char* unit = Unit;                \
    static constexpr unsigned roles = Roles;                 \
  }
// Integrated state.
DEFLECT_FIELD(Position, Vec3, "position", "m", role::ghost | role::state | role::output);
DEFLECT_FIELD(Velocity, Vec3, "velocity", "m/s", role::ghost | role::state | role::output);
DEFLECT_FIELD(Mass, double, "mass", "kg", role::ghost | role::constant | role::state | role::output);
DEFLECT_FIELD(SmoothingLength, double, "smoothing_length", "m", role::ghost | role::state | role::output);
DEFLECT_FIELD(Density, double, "density", "kg/m^3", role::ghost | role::after_density_sum | role::state | role::output);
DEFLECT_FIELD(SpecificEnergy, double, "specific_internal_energy", "J/kg", role::ghost | role::state | role::output);
DEFLECT_FIELD(MaterialId, std::int32_t, "material_id", "1", role::ghost | role::constant | role::state | role::output);
DEFLECT_FIELD(GlobalId, std::int64_t, "id", "1", role::ghost | role::constant | role::state);
// Kick state of the leapfrog (values at the half step).
DEFLECT_FIELD(VelocityHalf, Vec3, "velocity_half", "m/s", role::state);
DEFLECT_FIELD(SpecificEnergyHalf, double, "specific_internal_energy_half", "J/kg", role::state);
DEFLECT_FIELD(DensityHalf, double, "density_half", "kg/m^3", role::state);
// Derived by the EOS stage.
DEFLECT_FIELD(Pressure, double, "pressure", "Pa", role::ghost | role::after_density_sum | role::output);
DEFLECT_FIELD(SoundSpeed, double, "sound_speed", "m/s", role::ghost | role::after_density_sum | role::output);
// Derivatives (owned particles only).
DEFLECT_FIELD(Acceleration, Vec3, "acceleration", "m/s^2", role::state);
DEFLECT_FIELD(EnergyRate, double, "specific_energy_rate", "W/kg", role::state);
DEFLECT_FIELD(DensityRate, double, "density_rate", "kg/m^3/s", role::state);
// Part of the state: a particle's own time step (time bins) is planned from it at the next step.
DEFLECT_FIELD(VelocityDivergence, double, "velocity_divergence", "1/s", role::state | role::output);
// The kernel-summed density sum_j m_j W_ij (self included) next to the integrated one: their
// ratio tells a particle much lighter than its neighbours, whose step must be shorter than its
// own sound speed says (Simulation::particle_time_step). Derived each evaluation, not state.
DEFLECT_FIELD(KernelDensity, double, "kernel_density", "kg/m^3", 0u);
// Solid mechanics (used by the strength, damage and porosity packages; docs/solid.md).
// Strength: the deviatoric stress S is integrated with the Jaumann rate like u and rho (its kick
// state and rate travel with checkpoints); G, Y and c_l are derived each stage.
DEFLECT_FIELD(DeviatoricStress, SymTensor, "deviatoric_stress", "Pa",
              role::ghost | role::solid_ghost | role::after_density_sum | role::state | role::output);
DEFLECT_FIELD(DeviatoricStressHalf, SymTensor, "deviatoric_stress_half", "Pa", role::state);
DEFLECT_FIELD(DeviatoricStressRate, SymTensor, "deviatoric_stress_rate", "Pa/s", role::state);
DEFLECT_FIELD(PlasticStrain, double, "plastic_strain", "1", role::state | role::output);
DEFLECT_FIELD(ShearModulus, double, "shear_modulus", "Pa", role::output);
DEFLECT_FIELD(YieldStress, double, "yield_stress", "Pa", role::output);
DEFLECT_FIELD(LongitudinalSoundSpeed, double, "longitudinal_sound_speed", "m/s", role::output);
// Corrected velocity gradient dv^a/dx^b of owned particles (row a, column b).
DEFLECT_FIELD(VelocityGradient, Eigen::Matrix3d, "velocity_gradient", "1/s", 0u);
// Damage: D = s^3 with s = D^(1/3) integrated (cracks grow at a bounded speed), the activation
// strain tensor, and each particle's Weibull flaws (weakest activation strain, k V at seeding).
DEFLECT_FIELD(Damage, double, "damage", "1", role::ghost | role::solid_ghost | role::after_density_sum | role::state | role::output);
DEFLECT_FIELD(CrackFraction, double, "damage_cube_root", "1", role::state);
DEFLECT_FIELD(CrackFractionHalf, double, "damage_cube_root_half", "1", role::state);
DEFLECT_FIELD(CrackFractionRate, double, "damage_cube_root_rate", "1/s", role::state);
DEFLECT_FIELD(ActivationStrainTensor, SymTensor, "activation_strain", "1", role::state | role::output);
DEFLECT_FIELD(ActivationStrainTensorHalf, SymTensor, "activation_strain_half", "1", role::state);
DEFLECT_FIELD(ActivationStrainTensorRate, SymTensor, "activation_strain_rate", "1/s", role::state);
DEFLECT_FIELD(WeakestFlawStrain, double, "weakest_flaw_strain", "1", role::state | role::output);
DEFLECT_FIELD(FlawVolume, double, "flaw_volume", "m^3", role::state);
// Porosity: distension alpha = 1/(1 - phi) follows from the volumetric strain eps_v (integrated)
// and the most compressive eps_v reached (irreversible compaction).
DEFLECT_FIELD(Distension, double, "distension", "1",
              role::ghost | role::solid_ghost | role::after_density_sum | role::state | role::output);
DEFLECT_FIELD(VolumetricStrain, double, "volumetric_strain", "1", role::state | role::output);
DEFLECT_FIELD(VolumetricStrainHalf, double, "volumetric_strain_half", "1", role::state);
DEFLECT_FIELD(VolumetricStrainRate, double, "volumetric_strain_rate", "1/s", role::state);
DEFLECT_FIELD(MinVolumetricStrain, double, "min_volumetric_strain", "1", role::state);
// Individual time steps (time bins): the bin k of a particle's step dt_base / 2^k, and where its
// current step starts and ends on the integer time line of the base step (ticks of dt_base / 2^max_bins).
DEFLECT_FIELD(TimeBin, std::int32_t, "time_bin", "1", role::ghost | role::binned_ghost | role::state);
DEFLECT_FIELD(StepStartTick, std::int64_t, "step_start_tick", "1", role::migrate);
DEFLECT_FIELD(StepEndTick, std::int64_t, "step_end_tick", "1", role::ghost | role::binned_ghost | role::migrate);
// The half steps with which a pair integrates its exchange at a sync point: the closing half of the
// ending step and the opening half of the next one (infinite for a particle not at a sync point).
DEFLECT_FIELD(ClosingHalfStep, double, "closing_half_step", "s", role::ghost | role::binned_ghost);
DEFLECT_FIELD(OpeningHalfStep, double, "opening_half_step", "s", role::ghost | role::binned_ghost);
// The rates of the pairs a particle integrates itself (partners not finer): a sleeping particle's
// velocity and energy are predicted with them, since its finer partners kick it directly.
DEFLECT_FIELD(OwnAcceleration, Vec3, "own_acceleration", "m/s^2", role::state);
DEFLECT_FIELD(OwnEnergyRate, double, "own_specific_energy_rate", "W/kg", role::state);
// The opening impulses of the pairs a finer partner integrates, already in the kick state: what a
// leapfrog predictor adds for them by the partner's next sync point.
DEFLECT_FIELD(PendingVelocity, Vec3, "pending_velocity", "m/s", role::state);
DEFLECT_FIELD(PendingEnergy, double, "pending_specific_energy", "J/kg", role::state);
#undef DEFLECT_FIELD
}  // namespace field

template <class... Fields>
class FieldStore {
 public:
  template <class F>
  std::vector<typename F::type>& get() { return std::get<Column<F>>(columns_).data; }
  template <class F>
  const std::vector<typename F::type>& get() const { return std::get<Column<F>>(columns_).data; }

  std::size_t n_owned() const { return n_owned_; }
  std::size_t size() const { return size_; }
  std::size_t n_ghost() const { return size_ - n_owned_; }
  /// Changes whenever the owned particles may have changed place or number (resize_owned,
  /// permute_owned): what is derived from their order (material groups) is valid while it holds.
  std::uint64_t owned_layout() const { return owned_layout_; }

  /// Resizes owned storage and drops all ghosts.
  void resize_owned(std::size_t n) {
    ++owned_layout_;
    n_owned_ = n;
    set_size(n);
  }
  /// Keeps owned particles, makes room for n ghosts after them.
  void resize_ghosts(std::size_t n) { set_size(n_owned_ + n); }

  /// Calls f(tag) for every field tag, in declaration order.
  template <class Fn>
  static void for_each_field(Fn&& fn) { (fn(Fields{}), ...); }

  /// Reorders the owned particles: new index k takes old index order[k]. Drops ghosts.
  void permute_owned(const std::vector<std::size_t>& order) {
    ++owned_layout_;
    resize_ghosts(0);
    for_each_field([&](auto tag) {
      using T = typename decltype(tag)::type;
      auto& column = get<decltype(tag)>();
      // Into a scratch column that then swaps with this one: the next field of the same type
      // reuses the old storage, so a re-partition allocates (and page-faults) nothing once warm,
      // and the store holds one spare column per value type, not one per field. (A static inside
      // this generic lambda would be one per field: every column twice, and a fresh allocation
      // whenever a column had grown since its own last permutation.) The scratch is as large as
      // the column was with its ghosts, so that the ghosts of the next build fit again without a
      // new allocation.
      std::vector<T>& reordered = permutation_scratch<T>();
      if (reordered.capacity() < column.capacity()) {
        reordered.clear();  // what it held is not needed: reserve then copies nothing
        reordered.reserve(column.capacity());
      }
      reordered.resize(order.size());
      // Bound to a reference first: named inside the lambda, a worker thread would see its own.
      std::vector<T>& into = reordered;
      parallel_for(order.size(), [&](std::size_t k) { into[k] = column[order[k]]; });
      column.swap(reordered);
    });
    n_owned_ = size_ = order.size();
  }

 private:
  template <class T>
  static std::vector<T>& permutation_scratch() {
    static thread_local std::vector<T> scratch;
    return scratch;
  }
  // One column per tag: tags, not value types, index the tuple, so many double fields coexist.
  template <class F>
  struct Column {
    std::vector<typename F::type> data;
  };
  void set_size(std::size_t n) {
    size_ = n;
    for_each_field([&](auto tag) { get<decltype(tag)>().resize(n); });
  }

  std::tuple<Column<Fields>...> columns_;
  std::size_t n_owned_ = 0;
  std::size_t size_ = 0;
  std::uint64_t owned_layout_ = 0;
};

using ParticleStore = FieldStore<
    field::Position, field::Velocity, field::Mass, field::SmoothingLength, field::Density, field::SpecificEnergy,
    field::MaterialId, field::GlobalId, field::VelocityHalf, field::SpecificEnergyHalf, field::DensityHalf,
    field::Pressure, field::SoundSpeed, field::Acceleration, field::EnergyRate, field::DensityRate,
    field::VelocityDivergence, field::KernelDensity, field::DeviatoricStress, field::DeviatoricStressHalf,
    field::DeviatoricStressRate, field::PlasticStrain, field::ShearModulus, field::YieldStress,
    field::LongitudinalSoundSpeed, field::VelocityGradient, field::Damage, field::CrackFraction,
    field::CrackFractionHalf, field::CrackFractionRate, field::ActivationStrainTensor,
    field::ActivationStrainTensorHalf, field::ActivationStrainTensorRate, field::WeakestFlawStrain,
    field::FlawVolume, field::Distension, field::VolumetricStrain, field::VolumetricStrainHalf,
    field::VolumetricStrainRate, field::MinVolumetricStrain, field::TimeBin, field::StepStartTick,
    field::StepEndTick, field::ClosingHalfStep, field::OpeningHalfStep, field::OwnAcceleration, field::OwnEnergyRate,
    field::PendingVelocity, field::PendingEnergy>;

}  // namespace deflect::solver
