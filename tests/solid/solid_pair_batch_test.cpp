// The batched solid pair kernel (pair/solid_pair_batch.hpp) against the scalar reference
// (pair::solid_pair and the scalar sweep): the same numbers bit for bit, at every instruction set
// this host runs, pair by pair and summed over a disordered, damaged, partly tensile state.
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/pair/solid_pair.hpp"
#include "deflect/solver/pair/solid_pair_batch.hpp"
#include "deflect/solver/particles.hpp"

#include "../../solver/src/solid/solid.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <iostream>
#include <random>
#include <vector>

using namespace deflect::solver;

namespace {

// A jittered n^3 lattice with h varying by +-30 % (so that the list's reach max(h_i, h_j) and the
// pair's support h_ij differ), random velocities, pressures of both signs, deviatoric stresses,
// and damage on about half the particles (a third of those fully damaged).
ParticleStore disordered_state(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double dx = 0.1;  // [m]
  ParticleStore store;
  store.resize_owned(static_cast<std::size_t>(n) * n * n);
  for (int id = 0; id < n * n * n; ++id) {
    const int i = id / (n * n), j = (id / n) % n, k = id % n;
    const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Position>()[id] = (Vec3(i, j, k) + 0.4 * jitter) * dx;
    store.get<field::Velocity>()[id] = 100.0 * Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Density>()[id] = 2500.0 * (1.0 + 0.1 * (unit(rng) - 0.5));
    store.get<field::Mass>()[id] = 2500.0 * dx * dx * dx * (0.8 + 0.4 * unit(rng));
    store.get<field::SmoothingLength>()[id] = 1.3 * dx * (0.7 + 0.6 * unit(rng));
    store.get<field::Pressure>()[id] = 1e7 * (unit(rng) - 0.3);
    store.get<field::SoundSpeed>()[id] = 2000.0 * (0.5 + unit(rng));
    const double a = 1e6 * (unit(rng) - 0.5), b = 1e6 * (unit(rng) - 0.5);
    store.get<field::DeviatoricStress>()[id] = {a, b, -a - b, 1e6 * (unit(rng) - 0.5), 1e6 * (unit(rng) - 0.5),
                                                1e6 * (unit(rng) - 0.5)};
    const double d = unit(rng);
    store.get<field::Damage>()[id] = d < 0.5 ? 0.0 : (d < 0.67 ? 1.0 : unit(rng));
  }
  return store;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

pair::BatchSide side_of(const ParticleStore& s, std::size_t i) {
  pair::BatchSide b{};
  const double inv_rho2 = 1.0 / (s.get<field::Density>()[i] * s.get<field::Density>()[i]);
  const Vec3& x = s.get<field::Position>()[i];
  const Vec3& v = s.get<field::Velocity>()[i];
  b.x = x[0], b.y = x[1], b.z = x[2];
  b.h = s.get<field::SmoothingLength>()[i];
  b.vx = v[0], b.vy = v[1], b.vz = v[2];
  b.rho = s.get<field::Density>()[i];
  b.c = s.get<field::SoundSpeed>()[i];
  b.p_over_rho2 = s.get<field::Pressure>()[i] * inv_rho2;
  for (int k = 0; k < 6; ++k) b.s_over_rho2[k] = s.get<field::DeviatoricStress>()[i][k] * inv_rho2;
  b.damage = s.get<field::Damage>()[i];
  b.m = s.get<field::Mass>()[i];
  b.volume = b.m / b.rho;
  return b;
}

const std::vector<pair::SimdLevel> kLevels = {pair::SimdLevel::sse2, pair::SimdLevel::avx2, pair::SimdLevel::avx512};

}  // namespace

TEST_CASE("batch solid pair kernel equals pair::solid_pair bit for bit at every SIMD level", "[pairs][simd]") {
  const ParticleStore store = disordered_state(6, 3);
  std::vector<pair::BatchSide> sides(store.size());
  for (std::size_t i = 0; i < store.size(); ++i) sides[i] = side_of(store, i);
  PairList pairs;
  find_pairs(store.get<field::Position>(), store.get<field::SmoothingLength>(), store.n_owned(), 2.0 * 1.1, pairs);
  ViscosityParameters viscosity;
  viscosity.linear = 1.5;
  viscosity.quadratic = 0.75;

  // The same state without damage, for the kernel variant that leaves the coupling out.
  std::vector<pair::BatchSide> intact = sides;
  for (auto& side : intact) side.damage = 0.0;

  for (auto [type, any_damage] : {std::pair{KernelType::cubic_spline, true}, std::pair{KernelType::quintic_spline, true},
                                  std::pair{KernelType::wendland_c4, true}, std::pair{KernelType::cubic_spline, false}}) {
    const Kernel kernel(type);
    const std::vector<pair::BatchSide>& state = any_damage ? sides : intact;
    std::size_t compared = 0, mismatched = 0, damaged = 0, levels_run = 0;
    double worst = 0.0;  // largest relative difference to the reference over the force components
    for (pair::SimdLevel level : kLevels) {
      if (!pair::simd_level_supported(level)) continue;
      ++levels_run;
      pair::SolidPairBatch batch;
      for (std::size_t begin = 0; begin < pairs.size(); begin += pair::SolidPairBatch::capacity) {
        batch.count = std::min(pair::SolidPairBatch::capacity, pairs.size() - begin);
        for (std::size_t s = 0; s < batch.count; ++s) {
          batch.i[s] = pairs.first[begin + s];
          batch.j[s] = pairs.second[begin + s];
        }
        pair::evaluate_pair_geometry(type, level, state.data(), batch);
        // The terms are evaluated for every slot here (the engine evaluates only those in the
        // support), so that the geometry of all of them is compared as well.
        pair::evaluate_solid_batch(type, level, state.data(), viscosity, any_damage, batch);
        for (std::size_t s = 0; s < batch.count; ++s) {
          const std::uint32_t i = batch.i[s], j = batch.j[s];
          // The reference: the scalar engine's geometry and cut-off and pair::solid_pair.
          const Vec3 r_ij = store.get<field::Position>()[i] - store.get<field::Position>()[j];
          const double r2 = r_ij.squaredNorm();
          const double h_i = store.get<field::SmoothingLength>()[i], h_j = store.get<field::SmoothingLength>()[j];
          const double reach = kernel.extent() * (h_i > h_j ? h_i : h_j);
          const double h_ij = 0.5 * (h_i + h_j);
          const bool in_reach = r2 < reach * reach;
          const bool in_support = r2 < kernel.extent() * kernel.extent() * h_ij * h_ij;
          REQUIRE(static_cast<bool>(batch.in_reach[s]) == in_reach);
          REQUIRE(static_cast<bool>(batch.in_support[s]) == in_support);
          if (!in_support) continue;
          const double r = std::sqrt(r2);
          const Vec3 grad_w = r_ij * kernel.gradient_factor(r, h_ij);
          pair::SolidSide a, b;
          for (auto [out, k] : {std::pair{&a, i}, std::pair{&b, j}}) {
            const pair::BatchSide& in = state[k];
            out->v = Vec3(in.vx, in.vy, in.vz);
            out->m = in.m, out->rho = in.rho, out->volume = in.volume, out->c = in.c;
            out->P_over_rho2 = in.p_over_rho2;
            for (int c = 0; c < 6; ++c) out->S_over_rho2[c] = in.s_over_rho2[c];
            out->damage = in.damage;
          }
          const pair::SolidPairTerms t = pair::solid_pair(a, b, r_ij, r2, r, h_ij, grad_w, viscosity);
          const double got[] = {batch.fx[s], batch.fy[s], batch.fz[s], batch.energy_i[s], batch.energy_j[s],
                                batch.work[s], batch.w[s], batch.gx[s], batch.gy[s], batch.gz[s], batch.vx[s],
                                batch.rx[s], batch.r2[s], batch.h_ij[s]};
          const double want[] = {t.force_per_mass2[0], t.force_per_mass2[1], t.force_per_mass2[2], t.energy_i, t.energy_j,
                                 t.work, kernel.value(r, h_ij), grad_w[0], grad_w[1], grad_w[2], t.v_ij[0],
                                 r_ij[0], r2, h_ij};
          bool same = true;
          for (std::size_t c = 0; c < std::size(got); ++c) {
            same = same && same_bits(got[c], want[c]);
            if (c < 3) worst = std::max(worst, std::abs(got[c] - want[c]) / std::max(t.force_per_mass2.norm(), 1e-300));
          }
          mismatched += !same;
          ++compared;
          damaged += std::max(a.damage, b.damage) > 0.0;
        }
      }
    }
    std::cout << "batch kernel (" << kernel_name(type) << (any_damage ? ", damaged state" : ", no damage") << ", "
              << levels_run << " SIMD levels on this host, best "
              << pair::simd_level_name(pair::best_simd_level()) << "): " << compared << " pair evaluations, " << mismatched
              << " not bit-identical to pair::solid_pair, worst relative force difference " << worst << "\n";
    CHECK(levels_run >= 1);
    CHECK(compared > 10000);
    CHECK((damaged > 1000) == any_damage);  // the damage coupling was exercised (or is absent)
    CHECK(mismatched == 0);
    CHECK(worst == 0.0);
  }
}

TEST_CASE("batched solid sweep equals the scalar sweep bit for bit (all and some particles active, exchange record)",
          "[pairs][simd][conservation]") {
  for (bool correct : {false, true}) {
    for (bool some_active : {false, true}) {
     for (bool damage : {true, false}) {
      ParticleStore batched = disordered_state(8, 5);
      ParticleStore scalar = disordered_state(8, 5);
      if (!damage) {
        for (auto* store : {&batched, &scalar}) {
          for (auto& d : store->get<field::Damage>()) d = 0.0;
        }
      }
      PairList pairs;
      find_pairs(batched.get<field::Position>(), batched.get<field::SmoothingLength>(), batched.n_owned(), 2.0 * 1.2, pairs);
      NumericsConfig numerics;
      numerics.correct_velocity_gradient = correct;
      numerics.viscosity.quadratic = 0.75;
      std::vector<std::uint8_t> flags(batched.size());
      std::mt19937 rng(7);
      for (auto& f : flags) f = some_active ? static_cast<std::uint8_t>(rng() % 4 == 0) : 1;
      const ActiveParticles active{some_active ? flags.data() : nullptr};
      PairExchange exchange_b, exchange_s;
      const Kernel kernel(KernelType::cubic_spline);
      const PairCounts cb = solid::solid_derivatives(batched, pairs, kernel, numerics, active, &exchange_b,
                                                     solid::SolidPairEngine::batched);
      const PairCounts cs = solid::solid_derivatives(scalar, pairs, kernel, numerics, active, &exchange_s,
                                                     solid::SolidPairEngine::scalar);
      CHECK(cb.pairs == cs.pairs);
      CHECK(cb.owned_links == cs.owned_links);
      std::size_t differing = 0, checked = 0;
      Vec3 momentum_rate = Vec3::Zero();
      double momentum_scale = 0.0;
      for (std::size_t i = 0; i < batched.n_owned(); ++i) {
        if (!active(i)) continue;
        ++checked;
        const Vec3& a_b = batched.get<field::Acceleration>()[i];
        const Vec3& a_s = scalar.get<field::Acceleration>()[i];
        bool same = same_bits(batched.get<field::EnergyRate>()[i], scalar.get<field::EnergyRate>()[i]) &&
                    same_bits(batched.get<field::DensityRate>()[i], scalar.get<field::DensityRate>()[i]) &&
                    same_bits(batched.get<field::KernelDensity>()[i], scalar.get<field::KernelDensity>()[i]);
        for (int c = 0; c < 3; ++c) same = same && same_bits(a_b[c], a_s[c]);
        for (int c = 0; c < 9; ++c) {
          same = same && same_bits(batched.get<field::VelocityGradient>()[i].data()[c],
                                   scalar.get<field::VelocityGradient>()[i].data()[c]);
        }
        differing += !same;
        momentum_rate += batched.get<field::Mass>()[i] * a_b;
        momentum_scale += batched.get<field::Mass>()[i] * a_b.norm();
      }
      std::size_t exchange_differing = 0, visited = 0;
      // The same pairs recorded, in list order, with the same bits.
      const auto records_b = exchange_b.in_list_order(), records_s = exchange_s.in_list_order();
      REQUIRE(records_b.size() == records_s.size());
      for (std::size_t r = 0; r < records_b.size(); ++r) {
        const auto &b = records_b[r], &s = records_s[r];
        ++visited;
        if (r > 0 && !(records_b[r - 1].k < b.k)) ++exchange_differing;
        bool same = b.k == s.k && same_bits(b.energy_i, s.energy_i) && same_bits(b.energy_j, s.energy_j);
        for (int c = 0; c < 3; ++c) same = same && same_bits(b.force[c], s.force[c]);
        exchange_differing += !same;
      }
      const double momentum_error = momentum_rate.norm() / momentum_scale;
      std::cout << "batched vs scalar sweep (correction " << correct << ", " << (some_active ? "1/4" : "all")
                << " active, " << (damage ? "damaged" : "no damage") << "): " << checked << " particles, " << differing
                << " differ; " << visited
                << " exchange records, " << exchange_differing << " differ; |sum m a| / scale = " << momentum_error
                << "\n";
      CHECK(checked > 100);
      CHECK(visited > 1000);
      CHECK(differing == 0);
      CHECK(exchange_differing == 0);
      if (!some_active) CHECK(momentum_error < 1e-13);  // every pair summed into both members
     }
    }
  }
}
