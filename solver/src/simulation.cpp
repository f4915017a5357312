#include "deflect/solver/simulation.hpp"

#include "deflect/solver/parallel.hpp"
#include "solid/solid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace deflect::solver {

namespace {

// The half-step kick and the prediction of one state column, element by element over `count`
// doubles: half += kick * rate, then now = half + predict * rate (clamped at 1 for the damage),
// the same operations in the same order as a loop over the particles. Raw, unaliased pointers and
// the step sizes as values let the compiler keep the step sizes in registers and use vector
// registers; through the captured vectors of a particle loop it reloads them after every store.
void kick_then_predict(double* __restrict half, double* __restrict now, const double* __restrict rate,
                       std::size_t count, double kick, double predict) {
  for (std::size_t k = 0; k < count; ++k) {
    const double kicked = half[k] + kick * rate[k];
    half[k] = kicked;
    now[k] = kicked + predict * rate[k];
  }
}
void kick_then_predict_at_most_1(double* __restrict half, double* __restrict now, const double* __restrict rate,
                                 std::size_t count, double kick, double predict) {
  for (std::size_t k = 0; k < count; ++k) {
    const double kicked = std::min(1.0, half[k] + kick * rate[k]);
    half[k] = kicked;
    now[k] = std::min(1.0, kicked + predict * rate[k]);
  }
}

/// fn(first, count) for contiguous blocks of [0, n), one per thread (parallel_for's split).
template <class Fn>
void on_particle_blocks(std::size_t n, Fn&& fn) {
  const int threads = threads_for(n, 2048);
  parallel_region(threads, [&](int t) {
    const Block b = block_of(n, t, threads);
    if (b.end > b.begin) fn(b.begin, b.end - b.begin);
  });
}

static_assert(sizeof(SymTensor) == 6 * sizeof(double), "a symmetric tensor is six contiguous doubles");

}  // namespace

Simulation::Simulation(MPI_Comm comm, BoundaryBox box, NumericsConfig numerics, std::vector<Material> materials,
                       ParticleStore initial)
    : domain_(comm, box),
      numerics_(numerics),
      kernel_(numerics.kernel),
      materials_(std::move(materials)),
      store_(std::move(initial)) {
  if (materials_.empty()) throw std::invalid_argument("a simulation needs at least one material");
  for (const auto& material : materials_) {
    if (!material.eos) throw std::invalid_argument("material '" + material.name + "' has no EOS");
    has_solids_ = has_solids_ || material.is_solid();
  }
  for (const auto& material : materials_)
    density_floor_.push_back(has_solids_ ? numerics_.min_density_fraction * material.eos->reference_density() : 0.0);
}

void Simulation::apply_density_floor(std::vector<double>& density) const {
  if (!has_solids_) return;
  const auto& material = store_.get<field::MaterialId>();
  parallel_for(store_.n_owned(), [&](std::size_t i) { density[i] = std::max(density[i], density_floor_[material[i]]); });
}

void Simulation::group_by_material() {
  if (groups_layout_ == store_.owned_layout()) return;
  const auto& material = store_.get<field::MaterialId>();
  // Cleared, not replaced: the groups keep their storage between calls (twice per step).
  material_members_.resize(materials_.size());
  for (auto& members : material_members_) members.clear();
  for (std::size_t i = 0; i < store_.n_owned(); ++i) {
    const auto id = material[i];
    if (id < 0 || static_cast<std::size_t>(id) >= materials_.size()) {
      throw SimulationError("particle " + std::to_string(store_.get<field::GlobalId>()[i]) + " has material id " +
                            std::to_string(id) + " but only " + std::to_string(materials_.size()) +
                            " materials are defined");
    }
    material_members_[id].push_back(static_cast<std::uint32_t>(i));
  }
  groups_layout_ = store_.owned_layout();
}

void Simulation::evaluate_eos() {
  // Group owned particles by material once per evaluation, then let each EOS run over its group.
  group_by_material();
  const EosInput in{store_.get<field::Density>().data(), store_.get<field::SpecificEnergy>().data()};
  const EosOutput out{store_.get<field::Pressure>().data(), store_.get<field::SoundSpeed>().data()};
  for (std::size_t k = 0; k < materials_.size(); ++k) {
    const EquationOfState& eos = *materials_[k].eos;
    parallel_blocks(material_members_[k], [&](std::span<const std::uint32_t> block) { eos.evaluate(in, out, block); });
  }
}

void Simulation::update_material_state(Stage stage) {
  if (!has_solids_) {
    evaluate_eos();
    return;
  }
  group_by_material();
  matrix_density_.resize(store_.n_owned());
  // Every particle's state is predicted to the sync point (its neighbours see it there); only the
  // particles that end their step commit theirs (plastic strain, compaction history, kick state).
  const bool committed = stage == Stage::committed;
  if (committed && !all_active_) select_active_members();
  for (std::size_t k = 0; k < materials_.size(); ++k)
    update_material_group(store_, materials_[k], committed && !all_active_ ? active_members_[k] : material_members_[k],
                          committed, matrix_density_);
}

void Simulation::select_active_members() {
  active_members_.resize(materials_.size());  // cleared, not replaced: kept storage
  for (std::size_t k = 0; k < materials_.size(); ++k) {
    active_members_[k].clear();
    for (const auto i : material_members_[k])
      if (active_[i]) active_members_[k].push_back(i);
  }
}

void Simulation::solid_rates() {
  if (!all_active_) select_active_members();
  for (std::size_t k = 0; k < materials_.size(); ++k)
    material_group_rates(store_, materials_[k], all_active_ ? material_members_[k] : active_members_[k], numerics_,
                         kernel_.extent());
}

bool Simulation::pair_rebuild_due() const {
  // Every rank knows the same requests and the same step count; only the skin test is local.
  // Re-partitioning waits for a point where every particle is synchronized (time bins).
  if (pair_rebuild_requested_ || (rebalance_due_ && full_sync_) || numerics_.neighbour_skin <= 0.0) return true;
  const bool stale = pair_reference_.exceeded(store_.get<field::Position>(), store_.get<field::SmoothingLength>(),
                                              store_.n_owned(), kernel_.extent(), numerics_.neighbour_skin);
  return domain_.max(stale ? 1.0 : 0.0) > 0.0;
}

void Simulation::prepare_pairs(bool rebuild) {
  if (rebuild) {
    build_pairs();
  } else {
    domain_.refresh_ghosts(store_, ghost_fields_not_read());
  }
  statistics_.listed_pairs = listed_pairs_.size();
}

unsigned Simulation::ghost_fields_not_read() const {
  // What the halo need not carry before an evaluation: a ghost's stress, damage and distension are
  // read by the solid sweep only, its bin, ticks and half steps by the time bins only; and summed
  // density sends the density and the fields that follow from it after its sum
  // (compute_derivatives), so the values sent before it would never be read.
  unsigned not_read = 0;
  if (!has_solids_) not_read |= role::solid_ghost;
  if (numerics_.time_bins.max_bins == 0) not_read |= role::binned_ghost;
  if (numerics_.density == DensityMode::summation) not_read |= role::after_density_sum;
  return not_read;
}

void Simulation::record_pair_counts(const PairCounts& counts) {
  statistics_.pairs = counts.pairs;
  statistics_.owned_neighbour_links = counts.owned_links;
}

void Simulation::build_pairs() {
  domain_.build_ghosts(store_, pair_reach(), ghost_fields_not_read());
  // The rank's own periodic images are mapped to their owners while the pairs are found.
  domain_.self_image_owners(image_owners_);
  // Pairs across ranks once (Newton's third law across the cut): not with time bins, whose pair
  // impulses are applied member by member at each one's own sync point.
  const bool once_across_ranks =
      numerics_.newton_across_ranks && domain_.size() > 1 && numerics_.time_bins.max_bins == 0;
  pair_search_.find(store_.get<field::Position>(), store_.get<field::SmoothingLength>(), store_.n_owned(),
                    pair_reach(), listed_pairs_, image_owners_,
                    once_across_ranks ? std::span<const std::int64_t>(store_.get<field::GlobalId>())
                                      : std::span<const std::int64_t>());
  if (once_across_ranks) {
    listed_pairs_.ghost_slots = store_.n_ghost();
    listed_pairs_.return_ghost_sums = [this](void* sums, std::size_t bytes, void (*merge)(void*, const void*)) {
      domain_.return_ghost_sums(store_.n_owned(), sums, bytes, merge);
    };
  }
  pair_reference_.record(store_.get<field::Position>(), store_.get<field::SmoothingLength>(), store_.n_owned());
  pair_rebuild_requested_ = false;
  ++statistics_.pair_rebuilds;
}

void Simulation::request_pair_rebuild() {
  pair_rebuild_requested_ = true;
  if (numerics_.time_bins.max_bins > 0) {
    // Between base steps every particle is synchronized: re-partition now, as resume() does, so a
    // restarted run and the uninterrupted one hold their particles in the same order from here.
    domain_.balance(store_, numerics_.time_bins.max_bins > 0);
    rebalance_due_ = false;
  } else {
    rebalance_due_ = true;
  }
}

void Simulation::compute_derivatives() {
  update_smoothing_length(store_, numerics_.nodes_per_h, numerics_.max_h_ratio, numerics_.h_min, numerics_.h_max);
  // Particles are wrapped into the periodic box and re-partitioned only when the list is rebuilt:
  // both move particles (or their indices) under a kept list. Between rebuilds a particle may
  // stand outside the box by less than its share of the skin; its ghost images follow it.
  const bool rebuild = pair_rebuild_due();
  if (rebuild) {
    domain_.wrap_periodic(store_);
    if (rebalance_due_ && full_sync_) {
      domain_.balance(store_, numerics_.time_bins.max_bins > 0);
      rebalance_due_ = false;
    }
  }
  PairExchange* exchange = numerics_.time_bins.max_bins > 0 ? &pair_exchange_ : nullptr;
  if (numerics_.density == DensityMode::summation) {
    prepare_pairs(rebuild);
    record_pair_counts(sum_density(store_, listed_pairs_, kernel_));
    update_material_state(Stage::predicted);
    // The fields the refresh left out for this (role::after_density_sum), now summed or derived.
    domain_.update_ghost_role(store_, role::after_density_sum, ghost_fields_not_read() & ~role::after_density_sum);
  } else {
    update_material_state(Stage::predicted);
    prepare_pairs(rebuild);
  }
  const ActiveParticles active = all_active_ ? ActiveParticles{} : ActiveParticles{mark_active_ghosts()};
  if (has_solids_) {
    record_pair_counts(solid::solid_derivatives(store_, listed_pairs_, kernel_, numerics_, active, exchange));
    solid_rates();
  } else {
    if (numerics_.viscosity.reconstruction) {
      // The limiter compares both particles' slopes, so ghosts need their owners' gradients.
      velocity_gradients(store_, listed_pairs_, kernel_, active);
      domain_.update_ghosts<field::VelocityGradient>(store_);
    }
    record_pair_counts(hydro_derivatives(store_, listed_pairs_, kernel_, numerics_.viscosity, active, exchange));
  }
  statistics_.ghosts = store_.n_ghost();
  statistics_.derivative_evaluations = 1;
  statistics_.pairs_rebuilt = rebuild;
}

double Simulation::particle_time_step(std::size_t i) const {
  const auto& h = store_.get<field::SmoothingLength>();
  // Solids: the longitudinal speed c_l = sqrt((K + 4G/3)/rho) bounds the step.
  const auto& c = has_solids_ ? store_.get<field::LongitudinalSoundSpeed>() : store_.get<field::SoundSpeed>();
  const auto& a = store_.get<field::Acceleration>();
  const auto& divv = store_.get<field::VelocityDivergence>();
  const auto& visc = numerics_.viscosity;
  double dt_i = 1e300;
  // A particle much lighter than its neighbours (an impactor particle in a coarse target) rings
  // faster than its own sound speed says: the neighbours' masses enter its density rate and its
  // pressure force, so its response scales with chi = (kernel-summed density) / (its density).
  // Its sound speed is taken chi times larger; chi <= 1 elsewhere (a free surface), which keeps
  // the ordinary limit (docs/solver.md, "Time step").
  const double chi = std::max(1.0, store_.get<field::KernelDensity>()[i] / store_.get<field::Density>()[i]);
  const double signal = chi * c[i] + 1.2 * (visc.linear * c[i] + visc.quadratic * h[i] * std::abs(std::min(0.0, divv[i])));
  if (signal > 0.0) dt_i = std::min(dt_i, h[i] / signal);
  const double accel = a[i].norm();
  if (accel > 0.0) dt_i = std::min(dt_i, std::sqrt(h[i] / accel));
  return dt_i;
}

double Simulation::stable_time_step() const {
  const double dt = parallel_min(store_.n_owned(), [&](std::size_t i) { return particle_time_step(i); }, 1e300);
  return numerics_.cfl * domain_.min(dt);
}

void Simulation::initialise() {
  groups_layout_.reset();  // the store may have been filled since construction
  domain_.balance(store_);  // no bins yet: equal counts
  pair_rebuild_requested_ = true;
  rebalance_due_ = false;
  statistics_.pair_rebuilds = 0;
  const std::size_t n = store_.n_owned();
  if (has_solids_) {
    group_by_material();
    for (std::size_t k = 0; k < materials_.size(); ++k) {
      if (materials_[k].damage) seed_flaws(store_, *materials_[k].damage, material_members_[k]);
    }
    for (std::size_t i = 0; i < n; ++i) {
      store_.get<field::DeviatoricStressHalf>()[i] = store_.get<field::DeviatoricStress>()[i];
      store_.get<field::CrackFractionHalf>()[i] = store_.get<field::CrackFraction>()[i];
      store_.get<field::ActivationStrainTensorHalf>()[i] = store_.get<field::ActivationStrainTensor>()[i];
      store_.get<field::VolumetricStrainHalf>()[i] = store_.get<field::VolumetricStrain>()[i];
    }
  }
  // The kick state starts equal to the state itself.
  for (std::size_t i = 0; i < n; ++i) {
    store_.get<field::VelocityHalf>()[i] = store_.get<field::Velocity>()[i];
    store_.get<field::SpecificEnergyHalf>()[i] = store_.get<field::SpecificEnergy>()[i];
    store_.get<field::DensityHalf>()[i] = store_.get<field::Density>()[i];
  }
  // Time bins: every particle starts in bin 0 of a base step as long as the global step; the first
  // base steps then grow by at most one bin per particle step (time_bins.cpp).
  for (std::size_t i = 0; i < n; ++i) {
    store_.get<field::TimeBin>()[i] = 0;
    store_.get<field::PendingVelocity>()[i] = Vec3::Zero();
    store_.get<field::PendingEnergy>()[i] = 0.0;
    store_.get<field::OwnAcceleration>()[i] = Vec3::Zero();
    store_.get<field::OwnEnergyRate>()[i] = 0.0;
  }
  all_active_ = full_sync_ = true;
  compute_derivatives();
  dt_ = stable_time_step();
  largest_dt_ = dt_;
  check_state();
  initial_energy_ = totals().total_energy();
  if (numerics_.time_bins.max_bins > 0) open_first_base_step();
}

void Simulation::resume(const ClockState& clock) {
  groups_layout_.reset();
  domain_.balance(store_, numerics_.time_bins.max_bins > 0);
  // The first evaluation re-partitions (at the drifted positions) and rebuilds, exactly as the
  // uninterrupted run does after writing the checkpoint (request_pair_rebuild()).
  request_pair_rebuild();
  statistics_.pair_rebuilds = 0;
  // Idempotent on a checkpointed state: S is already on the yield surface, the history current.
  update_material_state(Stage::predicted);
  time_ = clock.time;
  dt_ = clock.dt;
  largest_dt_ = clock.largest_dt;
  step_ = clock.step;
  check_state();
  // A checkpoint written before the check existed carries no initial energy: take the current one.
  initial_energy_ = clock.initial_energy > 0.0 ? clock.initial_energy : totals().total_energy();
}

void Simulation::step() {
  if (numerics_.time_bins.max_bins > 0) {
    step_binned();
  } else {
    step_global();
  }
}

void Simulation::step_global() {
  auto& x = store_.get<field::Position>();
  auto& v = store_.get<field::Velocity>();
  auto& u = store_.get<field::SpecificEnergy>();
  auto& rho = store_.get<field::Density>();
  auto& v_half = store_.get<field::VelocityHalf>();
  auto& u_half = store_.get<field::SpecificEnergyHalf>();
  auto& rho_half = store_.get<field::DensityHalf>();
  const bool integrate_density = numerics_.density == DensityMode::continuity;
  const double dt = std::min(dt_, next_stop_ - time_);

  // Kick to the half step, drift, and predict the end-of-step state the forces are evaluated at.
  auto kick = [&](double half_dt) {
    const auto& a = store_.get<field::Acceleration>();
    const auto& du = store_.get<field::EnergyRate>();
    const auto& drho = store_.get<field::DensityRate>();
    parallel_for(store_.n_owned(), [&](std::size_t i) {
      v_half[i] = v_half[i] + half_dt * a[i];
      u_half[i] = u_half[i] + half_dt * du[i];
      if (integrate_density) rho_half[i] = rho_half[i] + half_dt * drho[i];
    });
  };
  auto predict = [&](double half_dt) {
    const auto& a = store_.get<field::Acceleration>();
    const auto& du = store_.get<field::EnergyRate>();
    const auto& drho = store_.get<field::DensityRate>();
    parallel_for(store_.n_owned(), [&](std::size_t i) {
      v[i] = v_half[i] + half_dt * a[i];
      u[i] = u_half[i] + half_dt * du[i];
      if (integrate_density) rho[i] = rho_half[i] + half_dt * drho[i];
    });
  };

  kick(0.5 * dt);
  if (integrate_density) apply_density_floor(rho_half);
  if (has_solids_) kick_solid_state(0.5 * dt, 0.5 * dt);
  parallel_for(store_.n_owned(), [&](std::size_t i) { x[i] += dt * v_half[i]; });
  predict(0.5 * dt);
  if (integrate_density) apply_density_floor(rho);
  time_ += dt;
  ++step_;
  // Re-partitioning (and wrapping into the periodic box) happens in compute_derivatives, with a
  // rebuild of the pair list.
  if (step_ % numerics_.rebalance_interval == 0) rebalance_due_ = true;

  compute_derivatives();
  kick(0.5 * dt);
  if (integrate_density) apply_density_floor(rho_half);
  if (has_solids_) kick_solid_state(0.5 * dt, 0.0);
  // The corrected end-of-step state equals the half-step state after the second kick.
  parallel_for(store_.n_owned(), [&](std::size_t i) {
    v[i] = v_half[i];
    u[i] = u_half[i];
    if (integrate_density) rho[i] = rho_half[i];
  });
  update_material_state(Stage::committed);
  check_state();
  statistics_.substeps = 1;
  statistics_.particle_updates = store_.n_owned();
  statistics_.total_particle_updates += store_.n_owned();
  ++statistics_.total_substeps;

  const double proposed = stable_time_step();
  dt_ = std::min(proposed, numerics_.max_dt_growth * dt);
  largest_dt_ = std::max(largest_dt_, dt_);
  if (dt_ < numerics_.dt_collapse_ratio * largest_dt_) {
    std::ostringstream message;
    message << "time step collapsed at step " << step_ << ", t = " << time_ << " s: dt = " << dt_
            << " s is below " << numerics_.dt_collapse_ratio << " x the largest dt so far (" << largest_dt_ << " s)";
    throw SimulationError(message.str());
  }
  check_energy_growth();
}

void Simulation::check_energy_growth() const {
  // Only a positive reference is a scale (a cold, resting start has none to grow from).
  if (!(initial_energy_ > 0.0)) return;
  const double energy = totals().total_energy();
  if (energy <= numerics_.max_energy_growth * initial_energy_) return;
  std::ostringstream message;
  message << "energy blow-up at step " << step_ << ", t = " << time_ << " s: the total energy " << energy
          << " J is " << energy / initial_energy_ << " x its initial " << initial_energy_
          << " J (limit numerics.max_energy_growth = " << numerics_.max_energy_growth
          << "); nothing in the equations adds energy, so the state is no longer a solution";
  throw SimulationError(message.str());
}

void Simulation::kick_solid_state(double kick_dt, double predict_dt) {
  // S, s = D^(1/3), the activation strain and eps_v follow the same kick-drift-kick as u and rho:
  // the running (half-step) state is kicked, and the state the next derivative evaluation sees is
  // running + predict_dt * rate (predict_dt = 0: the corrected end-of-step state). Nothing between
  // the step's kick and predict changes these fields, so the two are one pass over memory, with
  // the same operations as two.
  auto& S = store_.get<field::DeviatoricStress>();
  auto& S_half = store_.get<field::DeviatoricStressHalf>();
  const auto& S_rate = store_.get<field::DeviatoricStressRate>();
  auto& s = store_.get<field::CrackFraction>();
  auto& s_half = store_.get<field::CrackFractionHalf>();
  const auto& s_rate = store_.get<field::CrackFractionRate>();
  auto& E = store_.get<field::ActivationStrainTensor>();
  auto& E_half = store_.get<field::ActivationStrainTensorHalf>();
  const auto& E_rate = store_.get<field::ActivationStrainTensorRate>();
  auto& eps = store_.get<field::VolumetricStrain>();
  auto& eps_half = store_.get<field::VolumetricStrainHalf>();
  const auto& eps_rate = store_.get<field::VolumetricStrainRate>();
  on_particle_blocks(store_.n_owned(), [&](std::size_t first, std::size_t count) {
    kick_then_predict(S_half[first].data(), S[first].data(), S_rate[first].data(), 6 * count, kick_dt, predict_dt);
    kick_then_predict(E_half[first].data(), E[first].data(), E_rate[first].data(), 6 * count, kick_dt, predict_dt);
    // Damage never exceeds 1 (s = D^(1/3) <= 1).
    kick_then_predict_at_most_1(&s_half[first], &s[first], &s_rate[first], count, kick_dt, predict_dt);
    kick_then_predict(&eps_half[first], &eps[first], &eps_rate[first], count, kick_dt, predict_dt);
  });
}

void Simulation::advance_to(double t_end, const std::function<void(const Simulation&)>& observer) {
  next_stop_ = t_end;
  // A relative tolerance keeps a last, round-off-sized step from being taken.
  while (time_ < t_end * (1.0 - 1e-12)) {
    step();
    if (observer) observer(*this);
  }
  next_stop_ = 1e300;
}

void Simulation::check_state() const {
  const std::size_t n = store_.n_owned();
  const auto& x = store_.get<field::Position>();
  const auto& v = store_.get<field::Velocity>();
  const auto& u = store_.get<field::SpecificEnergy>();
  const auto& rho = store_.get<field::Density>();
  const auto& h = store_.get<field::SmoothingLength>();
  const auto& id = store_.get<field::GlobalId>();
  auto what_is_wrong = [&](std::size_t i) -> const char* {
    if (!x[i].allFinite()) return "position";
    if (!v[i].allFinite()) return "velocity";
    if (!std::isfinite(u[i])) return "specific internal energy";
    if (!std::isfinite(rho[i]) || rho[i] <= 0.0) return "density";
    if (!std::isfinite(h[i]) || h[i] <= 0.0) return "smoothing length";
    if (has_solids_ && !std::isfinite(von_mises(store_.get<field::DeviatoricStress>()[i])))
      return "deviatoric stress";
    return nullptr;
  };
  std::string problem;
  // The first bad particle in index order, as a sequential scan finds it.
  const std::size_t first_bad = parallel_find_first(n, [&](std::size_t i) { return what_is_wrong(i) != nullptr; });
  if (first_bad < n) {
    const std::size_t i = first_bad;
    std::ostringstream message;
    message << "non-finite or non-positive " << what_is_wrong(i) << " at step " << step_ << ", t = " << time_
            << " s, particle id " << id[i] << " (rank " << domain_.rank() << ")";
    problem = message.str();
  }
  const double bad = domain_.max(problem.empty() ? 0.0 : 1.0);
  if (bad > 0.0) {
    throw SimulationError(problem.empty() ? "invalid state on another rank at step " + std::to_string(step_)
                                          : problem);
  }
}

ConservedTotals Simulation::totals() const {
  const std::size_t n = store_.n_owned();
  const auto& m = store_.get<field::Mass>();
  const auto& v = store_.get<field::Velocity>();
  const auto& u = store_.get<field::SpecificEnergy>();
  // Each thread sums its block in index order and the blocks are added in thread order: one
  // thread gives the sequential sums exactly, more threads the same sums to round-off (this runs
  // every step, for the energy check, and was a serial pass while the other threads waited).
  const int threads = threads_for(n, 8192);
  std::vector<std::array<double, 6>> partial(static_cast<std::size_t>(threads));
  parallel_region(threads, [&](int t) {
    const Block b = block_of(n, t, threads);
    std::array<double, 6> sum{};
    for (std::size_t i = b.begin; i < b.end; ++i) {
      sum[0] += m[i];
      for (int a = 0; a < 3; ++a) sum[1 + a] += m[i] * v[i][a];
      sum[4] += 0.5 * m[i] * v[i].squaredNorm();
      sum[5] += m[i] * u[i];
    }
    partial[static_cast<std::size_t>(t)] = sum;
  });
  std::vector<double> local(partial[0].begin(), partial[0].end());
  for (std::size_t t = 1; t < partial.size(); ++t)
    for (int c = 0; c < 6; ++c) local[c] += partial[t][c];
  const auto global = domain_.sum(local);
  ConservedTotals t;
  t.mass = global[0];
  t.momentum = Vec3(global[1], global[2], global[3]);
  t.kinetic_energy = global[4];
  t.internal_energy = global[5];
  return t;
}

}  // namespace deflect::solver
