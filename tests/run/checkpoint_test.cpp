// A checkpoint carries every role::restart field bit for bit, with the clock, whatever rank count reads it.
#include "run_test_support.hpp"

#include "deflect/solver/checkpoint.hpp"
#include "deflect/solver/eos.hpp"
#include "deflect/solver/simulation.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <map>

using namespace deflect;
using namespace deflect::solver;
using namespace deflect::test_run;

namespace {

// A 6^3 block of hot gas expanding into vacuum: every particle moves and every derivative is non-zero.
Simulation expanding_block() {
  ParticleStore store;
  const int n = 6;
  const double dx = 0.1;  // [m]
  store.resize_owned(n * n * n);
  for (int i = 0, k = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) {
        store.get<field::Position>()[k] = Vec3(i, j, l) * dx;
        store.get<field::Velocity>()[k] = Vec3(0.01 * i, -0.02 * j, 0.0);
        store.get<field::Mass>()[k] = 1e-3;
        store.get<field::Density>()[k] = 1.0;
        store.get<field::SpecificEnergy>()[k] = 1.0 + 0.1 * l;
        store.get<field::SmoothingLength>()[k] = 1.2 * dx;
        store.get<field::GlobalId>()[k] = 1000 + k;
        store.get<field::Distension>()[k] = 1.0;
      }
  std::vector<Material> materials(1);
  materials[0].name = "gas";
  materials[0].eos = std::make_unique<IdealGasEos>(5.0 / 3.0);
  Simulation simulation(MPI_COMM_WORLD, BoundaryBox{}, NumericsConfig{}, std::move(materials), std::move(store));
  simulation.initialise();
  for (int s = 0; s < 7; ++s) simulation.step();
  return simulation;
}

// Every restart field's bytes, per global id.
template <class Store>
std::map<std::int64_t, std::string> restart_bytes(const Store& store) {
  std::map<std::int64_t, std::string> out;
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    std::string bytes;
    Store::for_each_field([&](auto tag) {
      using F = decltype(tag);
      if constexpr ((F::roles & role::restart) != 0u) {
        const auto& value = store.template get<F>()[i];
        bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
      }
    });
    out[store.template get<field::GlobalId>()[i]] = bytes;
  }
  return out;
}

}  // namespace

TEST_CASE("checkpoint round trip: every restart field and the clock bit for bit", "[run][checkpoint]") {
  ScratchDirectory scratch;
  const Simulation simulation = expanding_block();
  CheckpointContent content{simulation.clock(), {{"history_next_index", 5}}, {{"controls", {{"t_end_s", 1.0}}}}};
  const std::string path = write_checkpoint(scratch.file("checkpoint"), simulation, content, 2);
  CHECK(path == checkpoint_path(scratch.file("checkpoint"), 7));
  CHECK(newest_checkpoint(scratch.file("checkpoint"), MPI_COMM_WORLD) == path);

  const LoadedCheckpoint loaded = read_checkpoint(path, MPI_COMM_WORLD);
  CHECK(loaded.particle_count == 216);
  CHECK(loaded.written_by_ranks == 1);
  CHECK(loaded.content.clock.time == simulation.clock().time);
  CHECK(loaded.content.clock.dt == simulation.clock().dt);
  CHECK(loaded.content.clock.largest_dt == simulation.clock().largest_dt);
  CHECK(loaded.content.clock.step == 7);
  CHECK(loaded.content.loop["history_next_index"] == 5);
  CHECK(loaded.content.spec["controls"]["t_end_s"] == 1.0);

  const auto before = restart_bytes(simulation.particles());
  const auto after = restart_bytes(loaded.particles);
  REQUIRE(before.size() == after.size());
  std::size_t differing = 0;
  for (const auto& [id, bytes] : before) differing += after.at(id) != bytes;
  INFO("particles whose restart fields differ: " << differing);
  CHECK(differing == 0);

  // Older checkpoints beyond `keep` are removed.
  Simulation later = expanding_block();
  later.step();
  write_checkpoint(scratch.file("checkpoint"), later, {later.clock(), {}, {}}, 1);
  CHECK_FALSE(fs::exists(path));
  CHECK(newest_checkpoint(scratch.file("checkpoint"), MPI_COMM_WORLD) == checkpoint_path(scratch.file("checkpoint"), 8));
}

TEST_CASE("a missing checkpoint folder has no newest checkpoint", "[run][checkpoint]") {
  ScratchDirectory scratch;
  CHECK_FALSE(newest_checkpoint(scratch.file("nothing"), MPI_COMM_WORLD).has_value());
}
