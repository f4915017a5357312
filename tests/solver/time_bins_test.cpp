// Individual time steps on the Sedov-Taylor blast, the classic test of time bins: a hot centre
// with steps thousands of times shorter than the cold gas it expands into. With the neighbour
// limiter the binned run keeps the global step's shock radius and energy while updating far fewer
// particles; without it (a limit of 20 bins) the sleeping cold gas is hit by the shock in the
// middle of its long step and the energy drift grows more than tenfold.
#include "deflect/solver/verify.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

using namespace deflect::solver;

namespace {
nlohmann::json sedov(int max_bins, int limiter_bins) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("deflect-sedov-bins-" + std::to_string(max_bins) + "-" + std::to_string(limiter_bins) + ".json");
  std::ofstream(path) << nlohmann::json{{"numerics", {{"time_bins", {{"max_bins", max_bins}, {"limiter_bins", limiter_bins}}}}}}.dump();
  VerifyOptions options;
  options.resolution = 24;
  options.config_path = path.string();
  auto metrics = run_verification("sedov", options, MPI_COMM_WORLD);
  std::filesystem::remove(path);
  metrics.erase("config");
  metrics.erase("radial_density_profile");
  return metrics;
}
}  // namespace

TEST_CASE("time bins: Sedov blast keeps the global step's shock and energy, and the limiter is what keeps them",
          "[verify][sedov][time-bins]") {
  const auto global = sedov(0, 1);
  const auto binned = sedov(6, 1);
  const auto unlimited = sedov(6, 20);
  const double updates_global = global["steps"].get<double>() * global["particles"].get<double>();
  const double updates_binned = binned["particle_updates"];
  std::cout << "sedov 24^3, global step: shock radius error " << global["shock_radius_rel_error"] << ", energy drift "
            << global["energy_rel_drift"] << ", " << updates_global << " particle updates\n"
            << "  6 bins, limiter 1: shock radius error " << binned["shock_radius_rel_error"] << ", energy drift "
            << binned["energy_rel_drift"] << ", " << updates_binned << " particle updates ("
            << updates_global / updates_binned << "x fewer), " << binned["woken_particles"] << " woken\n"
            << "  6 bins, no limiter: shock radius error " << unlimited["shock_radius_rel_error"] << ", energy drift "
            << unlimited["energy_rel_drift"] << "\n";
  CHECK(std::abs(binned["shock_radius_rel_error"].get<double>() - global["shock_radius_rel_error"].get<double>()) < 0.005);
  CHECK(std::abs(binned["energy_rel_drift"].get<double>()) < 2e-3);
  CHECK(binned["momentum_rel_drift"].get<double>() < 1e-12);
  CHECK(binned["bins_over_cfl"].get<double>() == 0.0);
  CHECK(updates_global / updates_binned > 4.0);
  // Measured: 9.8e-3 without the limiter against 7.0e-4 with it.
  CHECK(std::abs(unlimited["energy_rel_drift"].get<double>()) > 5.0 * std::abs(binned["energy_rel_drift"].get<double>()));
}
