// Cell-linked-list pair search against brute force: a uniform lattice (exact distance ties), the
// graded impact set-up of configs/inverse_test_coarse.json (shells x1.15 from 1 m to 4 m, one
// small impactor particle) and the strongly deformed state at the end of an impact run
// (configs/demo.json: a crater, compressed and torn particles, ejecta).
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/parallel.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <set>
#include <string>

#include <unistd.h>

using namespace deflect::solver;
namespace fs = std::filesystem;

namespace {

using PairSet = std::set<std::pair<std::uint32_t, std::uint32_t>>;

PairSet as_set(const PairList& pairs) {
  PairSet out;
  for (std::size_t k = 0; k < pairs.size(); ++k)
    out.insert({std::min(pairs.first[k], pairs.second[k]), std::max(pairs.first[k], pairs.second[k])});
  return out;
}

/// Cell search and brute force agree as sets, with no duplicate and no ghost-ghost pair; the list
/// is the same for 1 and 2 threads and for every instruction set of the candidate test, entry by entry. Returns the number of levels used.
std::size_t check_against_brute_force(const std::string& what, const std::vector<Vec3>& x, const std::vector<double>& h,
                                      std::size_t n_owned, double extent) {
  CellPairSearch search;
  PairList cells, brute;
  set_threads(1);
  search.find(x, h, n_owned, extent, cells);
  find_pairs_brute_force(x, h, n_owned, extent, brute);
  const PairSet found = as_set(cells), truth = as_set(brute);
  std::size_t missing = 0, extra = 0;
  for (const auto& p : truth) missing += found.count(p) == 0;
  for (const auto& p : found) extra += truth.count(p) == 0;
  std::cout << what << ": " << x.size() << " particles (" << n_owned << " owned), " << search.levels()
            << " levels, pairs " << cells.size() << " (brute force " << brute.size() << "), missing " << missing
            << ", extra " << extra << "\n";
  CHECK(cells.size() == found.size());  // each pair once
  CHECK(missing == 0);
  CHECK(extra == 0);
  for (std::size_t k = 0; k < cells.size(); ++k) REQUIRE_FALSE((cells.first[k] >= n_owned && cells.second[k] >= n_owned));
  // Threads split the cells; the concatenated list must be the one-thread list exactly.
  PairList threaded;
  set_threads(2);
  CellPairSearch second;
  second.find(x, h, n_owned, extent, threaded);
  set_threads(1);
  CHECK(threaded.first == cells.first);
  CHECK(threaded.second == cells.second);
  // A warm search (kept bins) gives the same list again.
  PairList again;
  search.find(x, h, n_owned, extent, again);
  CHECK(again.first == cells.first);
  CHECK(again.second == cells.second);
  // Every instruction set of the candidate test gives the same list, entry by entry.
  for (pair::SimdLevel level : {pair::SimdLevel::sse2, pair::SimdLevel::avx2, pair::SimdLevel::avx512}) {
    if (!pair::simd_level_supported(level)) continue;
    CellPairSearch at_level(level);
    PairList listed;
    at_level.find(x, h, n_owned, extent, listed);
    std::size_t differ = listed.size() == cells.size() ? 0 : 1;
    for (std::size_t k = 0; differ == 0 && k < listed.size(); ++k)
      differ += listed.first[k] != cells.first[k] || listed.second[k] != cells.second[k];
    std::cout << "  candidate test at " << pair::simd_level_name(level) << ": " << listed.size() << " pairs, "
              << (differ == 0 ? "the same list" : "a different list") << "\n";
    CHECK(differ == 0);
  }
  return search.levels();
}

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> h;
};

Cloud cloud_from_snapshot(const std::string& path) {
  const auto snap = output::read_snapshot(path);
  const auto& x = snap.field("position");
  const auto& h = snap.field("smoothing_length");
  Cloud c;
  for (std::size_t i = 0; i < snap.ids.size(); ++i) {
    c.x.emplace_back(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    c.h.push_back(h[i]);
  }
  return c;
}

/// Runs `deflect solve` on a shipped config with some keys changed; returns its snapshot paths.
std::vector<std::string> solve_with_snapshots(const std::string& config, const nlohmann::json& controls,
                                              const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("deflect_cells_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ifstream in(std::string(DEFLECT_SOURCE_DIR) + "/" + config);
  nlohmann::json spec = nlohmann::json::parse(in);
  for (const auto& [key, value] : controls.items()) spec["controls"][key] = value;
  spec.erase("campaign");
  // Relative paths in the spec (the shape file) are resolved against the source tree.
  const std::string shape = spec["problem"]["shape"]["file"];
  spec["problem"]["shape"]["file"] = std::string(DEFLECT_SOURCE_DIR) + "/" + shape;
  std::ofstream(dir / "spec.json") << spec.dump(2);
  const std::string command = std::string(DEFLECT_BINARY) + " solve " + (dir / "spec.json").string() + " --out " +
                              (dir / "run").string() + " > " + (dir / "log.txt").string() + " 2>&1";
  REQUIRE(std::system(command.c_str()) == 0);
  std::vector<std::string> snapshots;
  for (const auto& entry : fs::directory_iterator(dir / "run" / "snapshots"))
    if (entry.path().extension() == ".h5") snapshots.push_back(entry.path().string());
  std::sort(snapshots.begin(), snapshots.end());
  return snapshots;
}

}  // namespace

TEST_CASE("cell lists equal brute force on a uniform lattice with exact distance ties", "[neighbours][cells]") {
  const int n = 14;
  Cloud c;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        c.x.emplace_back(0.1 * i, 0.1 * j, 0.1 * k);
        c.h.push_back(0.1);  // support 2h = exactly two lattice spacings: ties at the cut-off
      }
  const std::size_t n_owned = c.x.size() * 3 / 4;
  CHECK(check_against_brute_force("lattice, support 2 dx", c.x, c.h, n_owned, 2.0) == 1);
  CHECK(check_against_brute_force("lattice, skin-enlarged reach", c.x, c.h, n_owned, 2.0 * 1.15) == 1);
}

TEST_CASE("cell lists equal brute force for random h spread over three levels", "[neighbours][cells]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Cloud c;
  for (int i = 0; i < 3000; ++i) {
    c.x.emplace_back(unit(rng), unit(rng), unit(rng));
    c.h.push_back(0.01 * std::pow(2.0, 3.0 * unit(rng)));  // h from 0.01 to 0.08
  }
  c.h[3] = c.h[4];  // an exact tie
  c.x[4] = c.x[3] + Vec3(0.5 * c.h[3], 0, 0);
  CHECK(check_against_brute_force("random, h x8 spread", c.x, c.h, 2400, 2.0) >= 3);
}

TEST_CASE("cell lists equal brute force on the graded impact set-up and after an impact", "[neighbours][cells][impact]") {
  // Graded: the coarse inverse test's target at t = 0 (one step run to write the first snapshot).
  const auto graded = solve_with_snapshots("configs/inverse_test_coarse.json",
                                           {{"t_end_s", 1e-6}, {"snapshot_interval_s", 1e-6}, {"history_interval_s", 1e-6}},
                                           "graded");
  REQUIRE_FALSE(graded.empty());
  const Cloud start = cloud_from_snapshot(graded.front());
  const double h_ratio = *std::max_element(start.h.begin(), start.h.end()) / *std::min_element(start.h.begin(), start.h.end());
  std::cout << "graded set-up: h_max / h_min = " << h_ratio << "\n";
  CHECK(h_ratio > 3.0);
  CHECK(check_against_brute_force("graded inverse_test_coarse t=0", start.x, start.h, start.x.size() * 4 / 5,
                                  2.0 * 1.15) >= 2);

  // Deformed: the end of the demo impact (10 ms: crater, compressed rim, ejecta far from the body).
  const auto deformed = solve_with_snapshots("configs/demo.json", {{"snapshot_interval_s", 1e-2}}, "deformed");
  REQUIRE_FALSE(deformed.empty());
  const Cloud end = cloud_from_snapshot(deformed.back());
  check_against_brute_force("demo after the impact", end.x, end.h, end.x.size() * 2 / 3, 2.0 * 1.15);
}
