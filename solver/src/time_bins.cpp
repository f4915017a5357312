// Individual time steps: power-of-two time bins inside a base step (docs/solver.md, "Time bins").
//
// A base step of length T is an integer time line of 2^B ticks (B = numerics.time_bins.max_bins).
// A particle in bin k steps T / 2^k, i.e. 2^(B-k) ticks, on steps that start on multiples of that
// many ticks, so every particle is synchronized at the base step's end. At every sync point all
// particles are drifted, the sleeping ones' state (v, u, rho, S, damage, strains) is predicted
// from their last rates, the material state of all is re-evaluated there (EOS, yield), and the
// pair sweeps visit only the pairs with a member at the sync point.
//
// Momentum and energy are exchanged pair by pair (PairExchange): a pair is integrated with the
// steps of its finer member, whose sync points are the pair's. At each of them both members get
// the pair's impulse at once - the closing half of the finer member's ending step plus the opening
// half of its next one - so every impulse has its equal and opposite, and total momentum is kept
// to round-off as with a global step. A particle's own kick-drift-kick covers the other state
// (rho, S, damage, strains) with its own rates and steps.
//
// Bins change only at a particle's own sync points: down at once, up by at most one bin and only
// where the new, longer step stays aligned. The neighbour limiter keeps every particle at most
// `limiter_bins` bins coarser than a neighbour inside its support (or entering it before the
// coarser one's step ends); a particle whose neighbour drops to a much finer bin (a shock arriving)
// has its step cut short and ends it at the next tick of its new bin (Saitoh & Makino 2009; Durier
// & Dalla Vecchia 2012).
//
// Everything here is a function of the particle state, the bins and the planned base step, which
// the checkpoint carries (each base step is planned, and its opening impulses applied, at the end
// of the previous one), so a restarted run repeats the uninterrupted one; every decision that
// spans ranks (the next sync point, the finest bin) is one reduction that all ranks share.
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

namespace deflect::solver {

namespace {

constexpr double kNotAtSync = std::numeric_limits<double>::infinity();

std::int64_t ticks_of_bin(int bin, int max_bins) { return std::int64_t{1} << (max_bins - bin); }

/// PairList::receiver by value: the owned count and the image table held in the object itself, so
/// that a loop which stores bytes or ints keeps them in registers.
struct Receivers {
  Receivers(const PairList& pairs, std::size_t n_owned)
      : owned(n_owned), image_owner(pairs.image_owner.empty() ? nullptr : pairs.image_owner.data()) {}
  std::uint32_t operator()(std::uint32_t p) const {
    if (p < owned) return p;
    return image_owner == nullptr ? PairList::kNotAnImage : image_owner[p - owned];
  }
  std::size_t owned;
  const std::uint32_t* image_owner;
};

/// The coarsest bin whose step base_dt / 2^k does not exceed `allowed`; max_bins when none fits.
int bin_for(double allowed, double base_dt, int max_bins) {
  int k = 0;
  double step = base_dt;
  while (k < max_bins && step > allowed) {
    step *= 0.5;
    ++k;
  }
  return k;
}

/// One particle's running (half-step) state and the state the next evaluation sees, with the
/// same clamps as the global step (density floor, damage <= 1). Velocity and energy are kicked by
/// the pair exchange, not here; they are predicted with the particle's own-pair rates.
struct HalfState {
  ParticleStore& store;
  bool integrate_density;
  bool solids;
  const std::vector<double>& density_floor;

  /// running += dt_half * rate, for everything but velocity and energy
  void kick(std::size_t i, double dt_half) const {
    if (integrate_density) {
      double& rho_half = store.get<field::DensityHalf>()[i];
      rho_half = rho_half + dt_half * store.get<field::DensityRate>()[i];
      if (solids) rho_half = std::max(rho_half, density_floor[store.get<field::MaterialId>()[i]]);
    }
    if (!solids) return;
    // Unaliased pointers: the tensors' six components then go through vector registers (the same
    // operations per component).
    double* __restrict S_half = store.get<field::DeviatoricStressHalf>()[i].data();
    double* __restrict E_half = store.get<field::ActivationStrainTensorHalf>()[i].data();
    const double* __restrict S_rate = store.get<field::DeviatoricStressRate>()[i].data();
    const double* __restrict E_rate = store.get<field::ActivationStrainTensorRate>()[i].data();
    for (int c = 0; c < 6; ++c) S_half[c] = S_half[c] + dt_half * S_rate[c];
    for (int c = 0; c < 6; ++c) E_half[c] = E_half[c] + dt_half * E_rate[c];
    double& s_half = store.get<field::CrackFractionHalf>()[i];
    s_half = std::min(1.0, s_half + dt_half * store.get<field::CrackFractionRate>()[i]);
    store.get<field::VolumetricStrainHalf>()[i] += dt_half * store.get<field::VolumetricStrainRate>()[i];
  }

  /// state = running + dt * rate, plus the finer partners' pending halves; `end_of_step`: the
  /// corrected end-of-step state (running state, every partner's closing kick received)
  void predict(std::size_t i, double dt, bool end_of_step = false) const {
    const double pending = end_of_step ? 0.0 : 1.0;
    store.get<field::Velocity>()[i] = store.get<field::VelocityHalf>()[i] + dt * store.get<field::OwnAcceleration>()[i] +
                                      pending * store.get<field::PendingVelocity>()[i];
    store.get<field::SpecificEnergy>()[i] = store.get<field::SpecificEnergyHalf>()[i] +
                                            dt * store.get<field::OwnEnergyRate>()[i] +
                                            pending * store.get<field::PendingEnergy>()[i];
    if (integrate_density) {
      double rho = store.get<field::DensityHalf>()[i] + dt * store.get<field::DensityRate>()[i];
      if (solids) rho = std::max(rho, density_floor[store.get<field::MaterialId>()[i]]);
      store.get<field::Density>()[i] = rho;
    }
    if (!solids) return;
    double* __restrict S = store.get<field::DeviatoricStress>()[i].data();
    double* __restrict E = store.get<field::ActivationStrainTensor>()[i].data();
    const double* __restrict S_half = store.get<field::DeviatoricStressHalf>()[i].data();
    const double* __restrict E_half = store.get<field::ActivationStrainTensorHalf>()[i].data();
    const double* __restrict S_rate = store.get<field::DeviatoricStressRate>()[i].data();
    const double* __restrict E_rate = store.get<field::ActivationStrainTensorRate>()[i].data();
    for (int c = 0; c < 6; ++c) S[c] = S_half[c] + dt * S_rate[c];
    for (int c = 0; c < 6; ++c) E[c] = E_half[c] + dt * E_rate[c];
    store.get<field::CrackFraction>()[i] =
        std::min(1.0, store.get<field::CrackFractionHalf>()[i] + dt * store.get<field::CrackFractionRate>()[i]);
    store.get<field::VolumetricStrain>()[i] =
        store.get<field::VolumetricStrainHalf>()[i] + dt * store.get<field::VolumetricStrainRate>()[i];
  }
};

/// What the pair exchange gives one owned particle at one sync point: the exchange adds to all of
/// them together for each member of a pair.
struct ImpulseSum {
  Vec3 closing_v = Vec3::Zero(), opening_v = Vec3::Zero(), pending_v = Vec3::Zero();
  double closing_u = 0.0, opening_u = 0.0, pending_u = 0.0;
};

/// What the pair exchange gives each owned particle at one sync point. Kept between sync points:
/// a sub-step touches few particles, so only the records touched last time are zeroed again
/// (every untouched record is zero), not all of them.
struct Impulses {
  std::vector<ImpulseSum> sum;
  std::vector<std::uint8_t> touched;
  std::vector<Vec3> own_a;  // a second thread's own-pair rates (the first writes the store's)
  std::vector<double> own_du;

  void clear(std::size_t n) {
    if (sum.size() != n) {
      sum.assign(n, ImpulseSum{});
      touched.assign(n, 0);
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!touched[i]) continue;
      sum[i] = ImpulseSum{};
      touched[i] = 0;
    }
  }
};

}  // namespace

double Simulation::time_at_tick(std::int64_t tick) const {
  const std::int64_t ticks = std::int64_t{1} << numerics_.time_bins.max_bins;
  // The base step ends exactly where it was planned to, so stops (t_end) land on the time line.
  if (tick >= ticks) return base_time_ + base_dt_;
  return base_time_ + base_dt_ * (static_cast<double>(tick) / static_cast<double>(ticks));
}

const std::uint8_t* Simulation::mark_active_ghosts() {
  const std::size_t n = store_.n_owned();
  active_.resize(store_.size());
  const auto& end = store_.get<field::StepEndTick>();
  for (std::size_t g = n; g < store_.size(); ++g) active_[g] = end[g] == sync_tick_;
  return active_.data();
}

void Simulation::plan_base_step() {
  const int max_bins = numerics_.time_bins.max_bins;
  const std::size_t n = store_.n_owned();
  auto& bin = store_.get<field::TimeBin>();
  auto& allowed = thread_scratch<std::vector<double>>();
  allowed.resize(n);
  // Each particle's own limit, and at most twice its last step (one bin up). dt_ is the base step
  // that just ended (after initialise: the global step).
  parallel_for(n, [&](std::size_t i) {
    allowed[i] = std::min(numerics_.cfl * particle_time_step(i), 2.0 * std::ldexp(dt_, -bin[i]));
  });
  double local_min = 1e300, local_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    local_min = std::min(local_min, allowed[i]);
    local_max = std::max(local_max, allowed[i]);
  }
  // Every particle is synchronized here, at the end of the last base step.
  if (step_ > 0) check_energy_growth();
  const double finest = domain_.min(local_min);
  const double coarsest = domain_.max(local_max);
  largest_dt_ = std::max(largest_dt_, finest);
  if (finest < numerics_.dt_collapse_ratio * largest_dt_) {
    std::ostringstream message;
    message << "time step collapsed at step " << step_ << ", t = " << time_ << " s: the finest particle step " << finest
            << " s is below " << numerics_.dt_collapse_ratio << " x the largest so far (" << largest_dt_ << " s)";
    throw SimulationError(message.str());
  }
  // The base step: the coarsest particle's step, grown by at most max_dt_growth, short enough that
  // the finest particle sits one bin above the finest bin (room to halve its step mid-way), and
  // landing on the next stop (a stop already reached does not bound it: a later run may go on).
  base_dt_ = std::min({coarsest, numerics_.max_dt_growth * dt_, std::ldexp(finest, max_bins - 1)});
  const double to_stop = next_stop_ - time_;
  if (to_stop > 1e-12 * std::max(std::abs(time_), base_dt_)) base_dt_ = std::min(base_dt_, to_stop);
  base_time_ = time_;
  for (std::size_t i = 0; i < n; ++i) {
    bin[i] = bin_for(allowed[i], base_dt_, max_bins);
    if (std::ldexp(base_dt_, -bin[i]) > allowed[i] * (1.0 + 1e-12)) ++statistics_.bins_over_cfl;
  }
  auto& start = store_.get<field::StepStartTick>();
  auto& end = store_.get<field::StepEndTick>();
  for (std::size_t i = 0; i < n; ++i) start[i] = 0;
  limit_bins_by_neighbours(0, true);
  for (std::size_t i = 0; i < n; ++i) end[i] = ticks_of_bin(bin[i], max_bins);
}

void Simulation::limit_bins_by_neighbours(std::int64_t now, bool at_base_start) {
  const int max_bins = numerics_.time_bins.max_bins;
  const int limit = numerics_.time_bins.limiter_bins;
  const std::size_t n = store_.n_owned();
  auto& bin = store_.get<field::TimeBin>();
  // The ghosts' bins and velocities as the owners have them now (the active ones' new bins).
  domain_.update_ghosts<field::TimeBin, field::Velocity>(store_);
  const auto& x = store_.get<field::Position>();
  const auto& v = store_.get<field::Velocity>();
  const auto& h = store_.get<field::SmoothingLength>();
  const double extent = kernel_.extent();
  // The finest bin demanded by any neighbour that is inside the support, or will be before the
  // coarser one's step ends at the pair's present closing speed: a particle must not sleep
  // through the arrival of a fast neighbour (the impactor). A maximum: independent of the order,
  // so each thread takes a block of the list into its own demands and the blocks' maxima are the
  // same for any thread count.
  std::array<double, 32> step_of_bin{};
  for (int k = 0; k <= max_bins; ++k) step_of_bin[static_cast<std::size_t>(k)] = std::ldexp(base_dt_, -k);
  const std::size_t pairs = listed_pairs_.size();
  const int threads = threads_for(pairs, 8192);
  if (bin_demand_.size() < static_cast<std::size_t>(threads)) bin_demand_.resize(static_cast<std::size_t>(threads));
  parallel_region(threads, [&](int t) {
    std::vector<std::int32_t>& demands = bin_demand_[static_cast<std::size_t>(t)];
    demands.assign(n, 0);
    // Raw pointers and locals, not captures: an int store into the demands might otherwise alias
    // (and force reloads of) everything reached through a reference.
    std::int32_t* const demanded = demands.data();
    const std::int32_t* const bin_of = bin.data();
    const std::uint32_t* const first = listed_pairs_.first.data();
    const std::uint32_t* const second = listed_pairs_.second.data();
    const std::size_t owned = n;
    const int allowed_gap = limit;
    const Receivers receiver(listed_pairs_, owned);
    const Block block = block_of(pairs, t, threads);
    const std::size_t end = block.end;
    for (std::size_t k = block.begin; k < end; ++k) {
      const std::uint32_t i = first[k], j = second[k];
      const int bin_i = bin_of[i], bin_j = bin_of[j];
      // Most pairs are within the limit already, whatever their distance: decided without geometry,
      // and first from the two bins alone (|bin_i - bin_j| <= limit: neither member can be too coarse,
      // since each compares the other's bin with at least its own), before the receivers are looked up.
      if (bin_j - bin_i <= allowed_gap && bin_i - bin_j <= allowed_gap) continue;
      const std::uint32_t ri = receiver(i), rj = receiver(j);
      const bool i_too_coarse = ri < owned && bin_j - allowed_gap > std::max(bin_i, demanded[ri]);
      const bool j_too_coarse = rj < owned && bin_i - allowed_gap > std::max(bin_j, demanded[rj]);
      if (!i_too_coarse && !j_too_coarse) continue;
      const double reach = extent * std::max(h[i], h[j]);
      const Vec3 r_ij = x[i] - x[j];
      const double r = r_ij.norm();
      const double closing_speed = r > 0.0 ? std::max(0.0, -(v[i] - v[j]).dot(r_ij) / r) : 0.0;
      const double coarser_step = step_of_bin[static_cast<std::size_t>(std::min(bin_i, bin_j))];
      if (r - closing_speed * coarser_step >= reach) continue;
      if (i_too_coarse) demanded[ri] = bin_j - allowed_gap;
      if (j_too_coarse) demanded[rj] = bin_i - allowed_gap;
    }
  });
  std::vector<std::int32_t>& demanded = bin_demand_[0];
  if (threads > 1) {
    parallel_for(n, [&](std::size_t i) {
      for (int t = 1; t < threads; ++t) demanded[i] = std::max(demanded[i], bin_demand_[static_cast<std::size_t>(t)][i]);
    });
  }
  auto& end = store_.get<field::StepEndTick>();
  const double tick = std::ldexp(base_dt_, -max_bins);
  const HalfState half{store_, numerics_.density == DensityMode::continuity, has_solids_, density_floor_};
  statistics_.woken += static_cast<long>(parallel_count(n, [&](std::size_t i) {
    const int wanted = std::min(demanded[i], max_bins);
    if (wanted <= bin[i]) return false;
    bool woken = false;
    if (!at_base_start && !active_[i]) {
      // Asleep in a coarse step while a neighbour now steps much finer: end the step at the next
      // tick of the finer bin, and take back the part of its own opening kick beyond it. (Its
      // velocity and energy were opened by the pair exchange and keep that opening: both members
      // of each pair got it, so momentum stays exact.)
      const std::int64_t step = ticks_of_bin(wanted, max_bins);
      const std::int64_t new_end = (now / step + 1) * step;
      if (new_end < end[i]) {
        half.kick(i, -0.5 * static_cast<double>(end[i] - new_end) * tick);
        end[i] = new_end;
        woken = true;
      }
    }
    bin[i] = wanted;
    return woken;
  }));
}

void Simulation::reschedule_active(std::int64_t now) {
  const int max_bins = numerics_.time_bins.max_bins;
  const std::size_t n = store_.n_owned();
  auto& bin = store_.get<field::TimeBin>();
  auto& start = store_.get<field::StepStartTick>();
  auto& end = store_.get<field::StepEndTick>();
  const double tick = std::ldexp(base_dt_, -max_bins);
  statistics_.bins_over_cfl += static_cast<long>(parallel_count(n, [&](std::size_t i) {
    if (!active_[i]) return false;
    const double last = static_cast<double>(end[i] - start[i]) * tick;
    const double allowed = std::min(numerics_.cfl * particle_time_step(i), 2.0 * last);
    int k = bin_for(allowed, base_dt_, max_bins);
    const bool over_cfl = std::ldexp(base_dt_, -k) > allowed * (1.0 + 1e-12);
    // A longer step must start on a multiple of its length (finer ones always do).
    while (now % ticks_of_bin(k, max_bins) != 0) ++k;
    bin[i] = k;
    return over_cfl;
  }));
  limit_bins_by_neighbours(now, false);
  parallel_for(n, [&](std::size_t i) {
    if (!active_[i]) return;
    start[i] = now;
    end[i] = now + ticks_of_bin(bin[i], max_bins);
  });
}

void Simulation::exchange_pair_impulses() {
  const std::size_t n = store_.n_owned();
  const auto& m = store_.get<field::Mass>();
  const auto& closing_half = store_.get<field::ClosingHalfStep>();
  const auto& opening_half = store_.get<field::OpeningHalfStep>();
  auto& own_a = store_.get<field::OwnAcceleration>();
  auto& own_du = store_.get<field::OwnEnergyRate>();
  parallel_for(n, [&](std::size_t i) {
    if (!all_active_ && !active_[i]) return;
    own_a[i] = Vec3::Zero();
    own_du[i] = 0.0;
  });
  // Each thread sums a contiguous block of the list in list order into its own impulses (the
  // first thread into the caller's, and its own-pair rates straight into the store); the blocks
  // are then added in thread order. One thread sums exactly as a single pass in list order; more
  // threads change only the association of the sums (round-off), as in every pair sweep.
  auto& impulses = thread_scratch<Impulses>();
  auto& more = thread_scratch<std::vector<Impulses>>();
  // The sweep's threads recorded the visited pairs by block of the list; thread t takes block t,
  // so the sums are formed in the order and association they always were.
  const int threads = pair_exchange_.block_count();
  if (more.size() + 1 < static_cast<std::size_t>(threads)) more.resize(static_cast<std::size_t>(threads) - 1);
  parallel_region(threads, [&](int t) {
    Impulses& mine = t == 0 ? impulses : more[static_cast<std::size_t>(t) - 1];
    mine.clear(n);
    if (t > 0) {
      mine.own_a.assign(n, Vec3::Zero());
      mine.own_du.assign(n, 0.0);
    }
    // The columns are held as raw pointers: through the vectors the compiler reloads every base
    // address after each store, since a double store might alias them.
    const std::uint32_t* const first = listed_pairs_.first.data();
    const std::uint32_t* const second = listed_pairs_.second.data();
    const double* const mass = m.data();
    const double* const close_half = closing_half.data();
    const double* const open_half = opening_half.data();
    const std::vector<PairExchange::Record>& records = pair_exchange_.blocks[static_cast<std::size_t>(t)].records;
    const PairExchange::Record* const record = records.data();
    const std::size_t visited = records.size();
    ImpulseSum* const sum = mine.sum.data();
    std::uint8_t* const touched = mine.touched.data();
    Vec3* const own_acceleration = t == 0 ? own_a.data() : mine.own_a.data();
    double* const own_energy_rate = t == 0 ? own_du.data() : mine.own_du.data();
    // Locals, not captures: after each byte store (touched) the compiler must reload anything it
    // reaches through a reference.
    const std::size_t owned = n;
    const Receivers receiver(listed_pairs_, owned);
    for (std::size_t r = 0; r < visited; ++r) {
      const std::size_t k = record[r].k;
      const std::uint32_t i = first[k], j = second[k];
      const std::uint32_t ri = receiver(i), rj = receiver(j);
      // The pair's half steps are those of its finer member: the smaller of the two (infinite for
      // a member not at this sync point; at least one member is).
      const double w_close = std::min(close_half[i], close_half[j]);
      const double w_open = std::min(open_half[i], open_half[j]);
      const Vec3 f = record[r].force;
      if (ri < owned) {
        const double m_j = mass[j], e_i = record[r].energy_i;
        ImpulseSum& to = sum[ri];
        to.closing_v += (m_j * w_close) * f;
        to.opening_v += (m_j * w_open) * f;
        to.closing_u += m_j * w_close * e_i;
        to.opening_u += m_j * w_open * e_i;
        touched[ri] = 1;
        if (open_half[i] <= open_half[j]) {  // i integrates this pair over its next step
          own_acceleration[ri] += m_j * f;
          own_energy_rate[ri] += m_j * e_i;
        } else {
          to.pending_v += (m_j * w_open) * f;
          to.pending_u += m_j * w_open * e_i;
        }
      }
      if (rj < owned) {
        const double m_i = mass[i], e_j = record[r].energy_j;
        ImpulseSum& to = sum[rj];
        to.closing_v -= (m_i * w_close) * f;
        to.opening_v -= (m_i * w_open) * f;
        to.closing_u += m_i * w_close * e_j;
        to.opening_u += m_i * w_open * e_j;
        touched[rj] = 1;
        if (open_half[j] <= open_half[i]) {
          own_acceleration[rj] -= m_i * f;
          own_energy_rate[rj] += m_i * e_j;
        } else {
          to.pending_v -= (m_i * w_open) * f;
          to.pending_u += m_i * w_open * e_j;
        }
      }
    }
  });
  if (threads > 1) {
    parallel_for(n, [&](std::size_t i) {
      for (int t = 1; t < threads; ++t) {
        const Impulses& other = more[static_cast<std::size_t>(t) - 1];
        if (!other.touched[i]) continue;
        ImpulseSum& to = impulses.sum[i];
        const ImpulseSum& from = other.sum[i];
        to.closing_v += from.closing_v;
        to.opening_v += from.opening_v;
        to.closing_u += from.closing_u;
        to.opening_u += from.opening_u;
        to.pending_v += from.pending_v;
        to.pending_u += from.pending_u;
        impulses.touched[i] = 1;
        own_a[i] += other.own_a[i];
        own_du[i] += other.own_du[i];
      }
    });
  }
  // A particle whose pairs were evaluated here gets the new pending halves; the others keep theirs
  // (their finer partners' steps are still running).
  auto& pending_v = store_.get<field::PendingVelocity>();
  auto& pending_u = store_.get<field::PendingEnergy>();
  parallel_for(n, [&](std::size_t i) {
    if (!impulses.touched[i]) return;
    pending_v[i] = impulses.sum[i].pending_v;
    pending_u[i] = impulses.sum[i].pending_u;
  });
}

void Simulation::open_first_base_step() {
  // After initialise(): every particle starts its first step; nothing closes (closing halves 0).
  plan_base_step();
  const std::size_t n = store_.n_owned();
  const double tick = std::ldexp(base_dt_, -numerics_.time_bins.max_bins);
  const auto& end = store_.get<field::StepEndTick>();
  auto& closing_half = store_.get<field::ClosingHalfStep>();
  auto& opening_half = store_.get<field::OpeningHalfStep>();
  for (std::size_t i = 0; i < n; ++i) {
    closing_half[i] = 0.0;
    opening_half[i] = 0.5 * static_cast<double>(end[i]) * tick;
  }
  domain_.update_ghosts<field::ClosingHalfStep, field::OpeningHalfStep>(store_);
  exchange_pair_impulses();
  const auto& impulses = thread_scratch<Impulses>();
  const HalfState half{store_, numerics_.density == DensityMode::continuity, has_solids_, density_floor_};
  auto& v_half = store_.get<field::VelocityHalf>();
  auto& u_half = store_.get<field::SpecificEnergyHalf>();
  parallel_for(n, [&](std::size_t i) {
    v_half[i] += impulses.sum[i].opening_v;
    u_half[i] += impulses.sum[i].opening_u;
    half.kick(i, opening_half[i]);
  });
  dt_ = base_dt_;
}

void Simulation::step_binned() {
  const int max_bins = numerics_.time_bins.max_bins;
  const std::int64_t ticks = std::int64_t{1} << max_bins;
  if ((step_ + 1) % numerics_.rebalance_interval == 0) rebalance_due_ = true;
  // This base step was planned, and opened, at the end of the previous one (or by initialise()).
  base_time_ = time_;
  base_dt_ = dt_;
  const HalfState half{store_, numerics_.density == DensityMode::continuity, has_solids_, density_floor_};
  auto& x = store_.get<field::Position>();
  auto& v_half = store_.get<field::VelocityHalf>();
  auto& u_half = store_.get<field::SpecificEnergyHalf>();
  auto& start = store_.get<field::StepStartTick>();
  auto& end = store_.get<field::StepEndTick>();
  const auto& bin = store_.get<field::TimeBin>();
  auto& closing_half = store_.get<field::ClosingHalfStep>();
  auto& opening_half = store_.get<field::OpeningHalfStep>();
  parallel_for(store_.n_owned(), [&](std::size_t i) {
    start[i] = 0;
    end[i] = ticks_of_bin(bin[i], max_bins);
  });

  statistics_.substeps = 0;
  statistics_.particle_updates = 0;
  std::int64_t now = 0;
  while (now < ticks) {
    const double tick = std::ldexp(base_dt_, -max_bins);
    // Tick counts up to 2^20 are exact in a double.
    const double local_next = parallel_min(
        store_.n_owned(), [&](std::size_t i) { return static_cast<double>(end[i]); }, static_cast<double>(ticks));
    const auto next = static_cast<std::int64_t>(domain_.min(local_next));
    const double drift = time_at_tick(next) - time_at_tick(now);
    // Drift everyone; predict every particle's state to the sync point from its last rates.
    parallel_for(store_.n_owned(), [&](std::size_t i) {
      x[i] += drift * v_half[i];
      half.predict(i, (static_cast<double>(next - start[i]) - 0.5 * static_cast<double>(end[i] - start[i])) * tick);
    });
    time_ = time_at_tick(next);
    sync_tick_ = next;
    active_.resize(store_.n_owned());
    const std::size_t active_count = parallel_count(store_.n_owned(), [&](std::size_t i) {
      active_[i] = end[i] == next;
      return active_[i] != 0;
    });
    full_sync_ = next == ticks;
    all_active_ = full_sync_;  // every step ends at the base step's end
    compute_derivatives();
    // A rebalance at the full sync may have moved particles: everything below reads the store.
    const std::size_t n = store_.n_owned();
    if (all_active_) active_.assign(n, 1);
    parallel_for(n, [&](std::size_t i) {
      closing_half[i] = active_[i] ? 0.5 * static_cast<double>(end[i] - start[i]) * tick : kNotAtSync;
    });
    if (full_sync_) {
      // Plan the next base step now, so that a checkpoint written after this step holds it opened.
      dt_ = base_dt_;
      plan_base_step();
    } else {
      reschedule_active(next);
    }
    const double next_tick = std::ldexp(base_dt_, -max_bins);
    parallel_for(n, [&](std::size_t i) {
      opening_half[i] = active_[i] ? 0.5 * static_cast<double>(end[i] - start[i]) * next_tick : kNotAtSync;
    });
    domain_.update_ghosts<field::ClosingHalfStep, field::OpeningHalfStep>(store_);
    exchange_pair_impulses();
    const auto& impulses = thread_scratch<Impulses>();
    // Close: the pair impulses for everyone, the own kick of the particles at the sync point.
    parallel_for(n, [&](std::size_t i) {
      v_half[i] += impulses.sum[i].closing_v;
      u_half[i] += impulses.sum[i].closing_u;
      if (!active_[i]) return;
      half.kick(i, closing_half[i]);
      half.predict(i, 0.0, true);
    });
    update_material_state(Stage::committed);
    check_state();
    // Open the next steps.
    parallel_for(n, [&](std::size_t i) {
      v_half[i] += impulses.sum[i].opening_v;
      u_half[i] += impulses.sum[i].opening_u;
      if (active_[i]) half.kick(i, opening_half[i]);
    });
    ++statistics_.substeps;
    ++statistics_.total_substeps;
    statistics_.particle_updates += full_sync_ ? n : active_count;
    statistics_.total_particle_updates += full_sync_ ? n : active_count;
    now = next;
  }
  // time_ is the end of this base step; base_time_ and base_dt_ already describe the next one.
  all_active_ = full_sync_ = true;
  ++step_;
  dt_ = base_dt_;
}

}  // namespace deflect::solver
