// The batched gas sweeps (pair/gas_pair_batch.hpp) against the scalar reference: the same numbers
// bit for bit, pair by pair at every instruction set this host runs (against pair::gas_pair and
// the summed density's gathers), and sweep by sweep on a disordered state with ghosts and periodic
// self-images, all or a quarter of the particles active, with the exchange record.
#include "deflect/solver/hydro.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/pair/gas_pair.hpp"
#include "deflect/solver/pair/gas_pair_batch.hpp"
#include "deflect/solver/pair_loop.hpp"
#include "deflect/solver/particles.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

using namespace deflect::solver;

namespace {

// A jittered n^3 lattice, h varying by +-30 % (so that max(h_i, h_j) and h_ij differ), random
// velocities (approaching and receding pairs), densities, pressures and sound speeds. The last
// quarter of the particles are ghosts.
ParticleStore disordered_gas(int n, std::uint64_t seed, double h_scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double dx = 0.1;  // [m]
  const std::size_t total = static_cast<std::size_t>(n) * n * n;
  ParticleStore store;
  store.resize_owned(total - total / 4);
  store.resize_ghosts(total / 4);
  for (std::size_t id = 0; id < total; ++id) {
    const int i = static_cast<int>(id) / (n * n), j = (static_cast<int>(id) / n) % n, k = static_cast<int>(id) % n;
    const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Position>()[id] = (Vec3(i, j, k) + 0.4 * jitter) * dx;
    store.get<field::Velocity>()[id] = 3.0 * Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
    store.get<field::Density>()[id] = 1.2 * (1.0 + 0.3 * (unit(rng) - 0.5));
    store.get<field::Mass>()[id] = 1.2 * dx * dx * dx * (0.8 + 0.4 * unit(rng));
    store.get<field::SmoothingLength>()[id] = h_scale * 1.3 * dx * (0.7 + 0.6 * unit(rng));
    store.get<field::Pressure>()[id] = 1e5 * (0.5 + unit(rng));
    store.get<field::SoundSpeed>()[id] = 340.0 * (0.5 + unit(rng));
    store.get<field::SpecificEnergy>()[id] = 2e5 * (0.5 + unit(rng));
  }
  return store;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

const std::vector<pair::SimdLevel> kLevels = {pair::SimdLevel::sse2, pair::SimdLevel::avx2, pair::SimdLevel::avx512};
const std::vector<KernelType> kKernels = {KernelType::cubic_spline, KernelType::quintic_spline, KernelType::wendland_c4};

}  // namespace

TEST_CASE("batched gas pair terms equal pair::gas_pair and the density gathers bit for bit at every SIMD level",
          "[pairs][simd][hydro]") {
  const ParticleStore s = disordered_gas(7, 3);
  const auto& x = s.get<field::Position>();
  const auto& v = s.get<field::Velocity>();
  const auto& h = s.get<field::SmoothingLength>();
  const auto& rho = s.get<field::Density>();
  const auto& P = s.get<field::Pressure>();
  const auto& c = s.get<field::SoundSpeed>();
  const auto& m = s.get<field::Mass>();
  PairList pairs;
  find_pairs(x, h, s.n_owned(), 2.0 * 1.2, pairs);
  std::vector<pair::GasBatchSide> sides(s.size());
  std::vector<pair::DensityBatchSide> density_sides(s.size());
  std::vector<pair::GasSide> scalar_sides(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    sides[i] = {x[i][0], x[i][1], x[i][2], h[i], v[i][0], v[i][1], v[i][2], rho[i], c[i], P[i] / (rho[i] * rho[i]), m[i]};
    density_sides[i] = {x[i][0], x[i][1], x[i][2], h[i], m[i]};
    scalar_sides[i].v = v[i];
    scalar_sides[i].m = m[i];
    scalar_sides[i].rho = rho[i];
    scalar_sides[i].P_over_rho2 = P[i] / (rho[i] * rho[i]);
    scalar_sides[i].P = P[i];
    scalar_sides[i].c = c[i];
  }
  ViscosityParameters viscosity;
  viscosity.linear = 1.5;
  viscosity.quadratic = 0.75;
  for (KernelType type : kKernels) {
    for (pair::SimdLevel level : kLevels) {
      if (!pair::simd_level_supported(level)) continue;
      std::size_t compared = 0, mismatched = 0, density_compared = 0, density_mismatched = 0;
      auto batch = std::make_unique<pair::GasPairBatch>();
      auto density = std::make_unique<pair::DensityPairBatch>();
      for (std::size_t k0 = 0; k0 < pairs.size(); k0 += pair::GasPairBatch::capacity) {
        const std::size_t count = std::min(pair::GasPairBatch::capacity, pairs.size() - k0);
        for (auto* b : {&batch->i, &density->i}) std::copy_n(pairs.first.begin() + k0, count, *b);
        for (auto* b : {&batch->j, &density->j}) std::copy_n(pairs.second.begin() + k0, count, *b);
        batch->count = density->count = count;
        pair::evaluate_gas_geometry(type, level, sides.data(), *batch);
        pair::evaluate_gas_batch(type, level, sides.data(), viscosity, *batch);
        pair::evaluate_density_geometry(type, level, density_sides.data(), *density);
        pair::evaluate_density_batch(type, level, density_sides.data(), *density);
        with_kernel(type, [&](auto W) {
          for (std::size_t slot = 0; slot < count; ++slot) {
            const std::uint32_t i = pairs.first[k0 + slot], j = pairs.second[k0 + slot];
            const Vec3 r_ij = x[i] - x[j];
            const double r2 = r_ij.squaredNorm(), r = std::sqrt(r2), h_ij = 0.5 * (h[i] + h[j]);
            const bool in_reach = r2 < W.extent * std::max(h[i], h[j]) * W.extent * std::max(h[i], h[j]);
            CHECK((batch->in_reach[slot] != 0) == in_reach);
            CHECK((batch->in_support[slot] != 0) == (r2 < W.extent * W.extent * h_ij * h_ij));
            // Density: every pair in reach, each side's gather kernel inside its own support only.
            if (in_reach) {
              ++density_compared;
              const double w_i = r < W.extent * h[i] ? W.value(r, h[i]) : 0.0;
              const double w_j = r < W.extent * h[j] ? W.value(r, h[j]) : 0.0;
              density_mismatched += !(same_bits(density->w_i[slot], w_i) && same_bits(density->w_j[slot], w_j) &&
                                      density->in_support[slot] != 0);
            }
            if (batch->in_support[slot] == 0) continue;
            ++compared;
            const Vec3 grad_w = r_ij * W.gradient_factor(r, h_ij);
            const pair::GasPairTerms t = pair::gas_pair(scalar_sides[i], scalar_sides[j], r_ij, r2, r, h_ij, grad_w, viscosity);
            bool same = same_bits(batch->energy_i[slot], t.energy_i) && same_bits(batch->energy_j[slot], t.energy_j) &&
                        same_bits(batch->work[slot], t.work) && same_bits(batch->w[slot], W.value(r, h_ij)) &&
                        same_bits(batch->fx[slot], t.force_per_mass2[0]) && same_bits(batch->fy[slot], t.force_per_mass2[1]) &&
                        same_bits(batch->fz[slot], t.force_per_mass2[2]);
            mismatched += !same;
          }
        });
      }
      std::cout << "gas batch at " << pair::simd_level_name(level) << ", " << kernel_name(type) << ": " << compared
                << " force pairs, " << mismatched << " differ; " << density_compared << " density pairs, "
                << density_mismatched << " differ\n";
      CHECK(compared > 1000);
      CHECK(mismatched == 0);
      CHECK(density_mismatched == 0);
    }
  }
}

TEST_CASE("batched gas sweeps equal the scalar sweeps bit for bit (ghosts, self-images, active sets, exchange)",
          "[pairs][simd][hydro][conservation]") {
  // h_scale 0.7: a few dozen pairs per particle, batches of several particles' runs; 1.6: more
  // than kRunBatch, batches cut at the runs' ends (PairBatchSlots::one_first) when all are active.
  bool saw_runs = false, saw_mixed = false;
  for (double h_scale : {0.7, 1.6})
  for (bool images : {false, true}) {
    for (bool some_active : {false, true}) {
      ParticleStore batched = disordered_gas(8, 11, h_scale);
      ParticleStore scalar = disordered_gas(8, 11, h_scale);
      const std::size_t n = batched.n_owned();
      PairList pairs;
      find_pairs(batched.get<field::Position>(), batched.get<field::SmoothingLength>(), n, 2.0 * 1.2, pairs);
      const bool by_run = pairs.size() >= kRunBatch * n;
      (by_run ? saw_runs : saw_mixed) = true;
      if (images) {
        // Every other ghost stands for an image of an owned particle: its sums go to that owner.
        pairs.image_owner.assign(batched.size() - n, PairList::kNotAnImage);
        for (std::size_t g = 0; g < pairs.image_owner.size(); g += 2)
          pairs.image_owner[g] = static_cast<std::uint32_t>((7 * g) % n);
      }
      std::vector<std::uint8_t> flags(batched.size());
      std::mt19937 rng(5);
      for (auto& f : flags) f = some_active ? static_cast<std::uint8_t>(rng() % 4 == 0) : 1;
      const ActiveParticles active{some_active ? flags.data() : nullptr};
      ViscosityParameters viscosity;
      viscosity.linear = 1.5;
      viscosity.quadratic = 0.75;
      const Kernel kernel(KernelType::cubic_spline);
      PairExchange exchange_b, exchange_s;
      const PairCounts db = sum_density(batched, pairs, kernel, GasPairEngine::batched);
      const PairCounts ds = sum_density(scalar, pairs, kernel, GasPairEngine::scalar);
      const PairCounts cb = hydro_derivatives(batched, pairs, kernel, viscosity, active, &exchange_b, GasPairEngine::batched);
      const PairCounts cs = hydro_derivatives(scalar, pairs, kernel, viscosity, active, &exchange_s, GasPairEngine::scalar);
      CHECK(db.pairs == ds.pairs);
      CHECK(db.owned_links == ds.owned_links);
      CHECK(cb.pairs == cs.pairs);
      CHECK(cb.owned_links == cs.owned_links);
      std::size_t differing = 0, checked = 0;
      for (std::size_t i = 0; i < n; ++i) {
        differing += !same_bits(batched.get<field::Density>()[i], scalar.get<field::Density>()[i]);
        if (!active(i)) continue;
        ++checked;
        bool same = same_bits(batched.get<field::EnergyRate>()[i], scalar.get<field::EnergyRate>()[i]) &&
                    same_bits(batched.get<field::DensityRate>()[i], scalar.get<field::DensityRate>()[i]) &&
                    same_bits(batched.get<field::KernelDensity>()[i], scalar.get<field::KernelDensity>()[i]) &&
                    same_bits(batched.get<field::VelocityDivergence>()[i], scalar.get<field::VelocityDivergence>()[i]);
        for (int a = 0; a < 3; ++a)
          same = same && same_bits(batched.get<field::Acceleration>()[i][a], scalar.get<field::Acceleration>()[i][a]);
        differing += !same;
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
        for (int a = 0; a < 3; ++a) same = same && same_bits(b.force[a], s.force[a]);
        exchange_differing += !same;
      }
      std::cout << "batched vs scalar gas sweeps (h x " << h_scale << ", " << pairs.size() / n << " listed pairs per particle, "
                << (images ? "self-images" : "no images") << ", "
                << (some_active ? "1/4" : "all") << " active): " << checked << " particles, " << differing << " differ; "
                << visited << " exchange records, " << exchange_differing << " differ\n";
      CHECK(checked > 80);
      CHECK(visited > 1000);
      CHECK(differing == 0);
      CHECK(exchange_differing == 0);
    }
  }
  CHECK(saw_runs);
  CHECK(saw_mixed);
}
