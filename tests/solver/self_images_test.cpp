// Periodic images of a rank's own particles: a pair between a particle and an image of another
// particle of the same rank is listed once and its sums go to both owners. Checked against a
// brute-force periodic sum over every image within reach, on a box where images are a few
// neighbours and on one so small that a particle meets its own images and those of the next box.
#include "deflect/solver/eos.hpp"
#include "deflect/solver/kernel.hpp"
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <memory>
#include <random>

using namespace deflect::solver;

namespace {

struct PeriodicCase {
  int n;           // particles per axis
  double h_in_dx;  // smoothing length in lattice spacings
};

// A jittered n^3 lattice in the unit box, every field the sweeps read set.
ParticleStore periodic_lattice(const PeriodicCase& c) {
  const int n = c.n;
  const double dx = 1.0 / n;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  ParticleStore store;
  store.resize_owned(static_cast<std::size_t>(n) * n * n);
  std::size_t id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++id) {
        const Vec3 jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
        store.get<field::Position>()[id] = (Vec3(i + 0.5, j + 0.5, k + 0.5) + 0.3 * jitter) * dx;
        store.get<field::Velocity>()[id] = Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
        store.get<field::Mass>()[id] = dx * dx * dx * (0.5 + unit(rng));
        store.get<field::Density>()[id] = 1.0;
        store.get<field::SpecificEnergy>()[id] = 1.0 + unit(rng);
        store.get<field::SmoothingLength>()[id] = c.h_in_dx * dx;
        store.get<field::GlobalId>()[id] = static_cast<std::int64_t>(id);
      }
  return store;
}

NumericsConfig periodic_numerics() {
  NumericsConfig numerics;
  numerics.density = DensityMode::summation;
  numerics.max_h_ratio = 1.0 + 1e-12;  // keep h as set: the reference uses it
  return numerics;
}

std::unique_ptr<Simulation> periodic_simulation(ParticleStore store) {
  BoundaryBox box;
  box.periodic = {true, true, true};
  box.upper = Vec3::Ones();
  std::vector<Material> materials;
  materials.push_back({"gas", std::make_unique<IdealGasEos>(5.0 / 3.0)});
  auto simulation = std::make_unique<Simulation>(MPI_COMM_SELF, box, periodic_numerics(), std::move(materials), std::move(store));
  simulation->initialise();
  return simulation;
}

void check_periodic_sums(const PeriodicCase& c) {
  const double dx = 1.0 / c.n;
  const ParticleStore initial = periodic_lattice(c);
  const NumericsConfig numerics = periodic_numerics();
  const auto owned_simulation = periodic_simulation(initial);
  const Simulation& simulation = *owned_simulation;

  const Kernel kernel(numerics.kernel);
  const auto& s = simulation.particles();
  const std::size_t count = s.n_owned();
  const int images = static_cast<int>(std::ceil(kernel.extent() * c.h_in_dx * dx)) + 1;
  double worst_rho = 0.0;
  std::size_t reference_pairs = 0;
  for (std::size_t a = 0; a < count; ++a) {
    const std::int64_t ia = s.get<field::GlobalId>()[a];
    const Vec3 xa = initial.get<field::Position>()[ia];
    const double ha = s.get<field::SmoothingLength>()[a];
    double rho = initial.get<field::Mass>()[ia] * kernel.value(0.0, ha);
    for (std::size_t b = 0; b < count; ++b) {
      const Vec3 xb = initial.get<field::Position>()[b];
      for (int p = -images; p <= images; ++p)
        for (int q = -images; q <= images; ++q)
          for (int r = -images; r <= images; ++r) {
            if (static_cast<std::size_t>(ia) == b && p == 0 && q == 0 && r == 0) continue;
            const double d = (xa - xb - Vec3(p, q, r)).norm();
            if (d < kernel.extent() * ha) {
              rho += initial.get<field::Mass>()[b] * kernel.value(d, ha);
              ++reference_pairs;  // every (ordered) neighbour; each pair is seen from both sides
            }
          }
    }
    worst_rho = std::max(worst_rho, std::abs(s.get<field::Density>()[a] - rho) / rho);
  }
  Vec3 momentum_rate = Vec3::Zero();
  double scale = 0.0;
  for (std::size_t a = 0; a < count; ++a) {
    momentum_rate += s.get<field::Mass>()[a] * s.get<field::Acceleration>()[a];
    scale += s.get<field::Mass>()[a] * s.get<field::Acceleration>()[a].norm();
  }
  const double links = static_cast<double>(simulation.statistics().owned_neighbour_links);
  std::cout << c.n << "^3 particles, h = " << c.h_in_dx << " dx (support " << kernel.extent() * c.h_in_dx * dx
            << " of the box): " << s.n_ghost() << " image ghosts, density against the brute-force periodic sum "
            << worst_rho << ", |sum m a| / sum m|a| " << momentum_rate.norm() / scale << ", neighbour links "
            << links << " (reference " << reference_pairs << ")\n";
  CHECK(worst_rho < 1e-12);
  CHECK(momentum_rate.norm() < 1e-12 * scale);
  CHECK(links == static_cast<double>(reference_pairs));
}

}  // namespace

TEST_CASE("periodic self-images: each pair once, sums to both owners, as a brute-force periodic sum",
          "[neighbours][periodic]") {
  check_periodic_sums({8, 1.3});   // images are the boundary layers
  check_periodic_sums({3, 1.6});   // support 1.07 box widths: own images, two images of a neighbour
}

TEST_CASE("self-images mapped while the pairs are found: map_self_images' list, entry by entry",
          "[neighbours][periodic]") {
  for (const PeriodicCase c : {PeriodicCase{8, 1.3}, PeriodicCase{3, 1.6}}) {
    const auto simulation = periodic_simulation(periodic_lattice(c));
    const auto& s = simulation->particles();
    const auto& x = s.get<field::Position>();
    const auto& h = s.get<field::SmoothingLength>();
    const std::vector<std::uint32_t> owners = simulation->domain().self_image_owners();
    REQUIRE(!owners.empty());
    const double extent = Kernel(simulation->numerics().kernel).extent() * (1.0 + simulation->numerics().neighbour_skin);
    CellPairSearch search;
    PairList during, afterwards;
    search.find(x, h, s.n_owned(), extent, afterwards);
    const std::size_t unmapped = afterwards.size();
    map_self_images(afterwards, x, s.n_owned(), owners);
    search.find(x, h, s.n_owned(), extent, during, owners);
    std::cout << c.n << "^3, h = " << c.h_in_dx << " dx: " << unmapped << " pairs found, " << unmapped - afterwards.size()
              << " mirror twins dropped; mapped during the search " << during.size() << "\n";
    CHECK(afterwards.size() < unmapped);
    CHECK(during.first == afterwards.first);
    CHECK(during.second == afterwards.second);
    CHECK(during.image_owner == afterwards.image_owner);
  }
}
