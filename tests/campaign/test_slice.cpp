// Slices (campaign/slice.hpp): which particles a picture holds, the colour each square gets, the
// geometry and length scale, the averaging onto cells past max_marks, and the size bound.
#include "campaign_test_support.hpp"
#include "slice_test_support.hpp"

#include "deflect/campaign/slice.hpp"

#include <catch2/catch.hpp>

#include <map>
#include <regex>

using namespace deflect;
using deflect::test::SyntheticRun;
using deflect::test::TempDir;
namespace fs = std::filesystem;

namespace {

struct Square {
  double x = 0, y = 0, side = 0;
};

// The squares of each fill colour in a picture's <g class="marks">.
std::map<std::string, std::vector<Square>> squares_by_fill(const std::string& svg) {
  std::map<std::string, std::vector<Square>> out;
  const auto begin = svg.find("<g class=\"marks\">"), end = svg.find("</g>", begin);
  REQUIRE(begin != std::string::npos);
  const std::string marks = svg.substr(begin, end - begin);
  const std::regex path(R"re(<path fill="(#[0-9a-f]{6})" d="([^"]*)"/>)re");
  const std::regex square(R"(M(-?\d+) (-?\d+)h(\d+)v\d+h-\d+z)");
  for (auto it = std::sregex_iterator(marks.begin(), marks.end(), path); it != std::sregex_iterator(); ++it) {
    const std::string d = (*it)[2];
    for (auto s = std::sregex_iterator(d.begin(), d.end(), square); s != std::sregex_iterator(); ++s) {
      const double side = std::stod((*s)[3]);
      out[(*it)[1]].push_back({std::stod((*s)[1]) + side / 2, std::stod((*s)[2]) + side / 2, side});
    }
  }
  return out;
}

double luminance(const std::string& hex) {
  const auto channel = [&](int k) { return std::stoi(hex.substr(static_cast<std::size_t>(1 + 2 * k), 2), nullptr, 16); };
  return 0.2126 * channel(0) + 0.7152 * channel(1) + 0.0722 * channel(2);
}

}  // namespace

TEST_CASE("the slice plane holds the impactor's path and the impact point", "[slice]") {
  TempDir dir("slice-plane");
  const SyntheticRun synthetic;
  synthetic.write(dir.path());
  const auto plane = campaign::slice_plane(dir.path().string());
  CHECK(plane.source.find("result.json") != std::string::npos);
  CHECK(plane.origin == synthetic.impact_point());
  CHECK(plane.along == std::array<double, 3>{0.0, -1.0, 0.0});
  CHECK(plane.across == std::array<double, 3>{1.0, 0.0, 0.0});  // x: the axis least aligned with −y
  CHECK(std::abs(plane.normal[2]) == 1.0);

  // Without result.json (a run still going): from the impactor in the first snapshot.
  fs::remove(dir.path() / "result.json");
  const auto from_snapshot = campaign::slice_plane(dir.path().string());
  CHECK(from_snapshot.source.find("initial snapshot") != std::string::npos);
  CHECK(from_snapshot.origin == std::array<double, 3>{0.0, synthetic.impact_point()[1] + 2.0, 0.0});
  CHECK(from_snapshot.along == plane.along);

  const auto snapshots = campaign::list_snapshots(dir.path().string());
  REQUIRE(snapshots.size() == synthetic.times.size());
  CHECK(snapshots.back().time_s == synthetic.times.back());
  fs::remove_all(dir.path() / "snapshots");
  CHECK_THROWS_WITH(campaign::slice_plane(dir.path().string()), Catch::Contains("nothing tells where the impact is"));
}

TEST_CASE("a damage slice draws each particle of the plane's layer in the colour of its damage", "[slice]") {
  TempDir dir("slice-damage");
  const SyntheticRun synthetic;
  synthetic.write(dir.path());
  const auto plane = campaign::slice_plane(dir.path().string());
  const auto snapshots = campaign::list_snapshots(dir.path().string());
  const auto first = solver::output::read_snapshot(snapshots.front().h5_path);
  const auto last = solver::output::read_snapshot(snapshots.back().h5_path);
  const auto frame = campaign::slice_frame(first, plane);
  campaign::SliceOptions options;
  options.field = "damage";
  const auto picture = campaign::render_slice(last, plane, frame, options);

  // Expected: the lattice layer z = 0 (|z| <= half the 1 m spacing) and the ejecta above it, each at
  // damage level floor(24 D) of the 24 colour levels.
  const double t = synthetic.times.back();
  const auto p = synthetic.impact_point();
  std::map<int, int> expected_levels;
  int in_layer = 0;
  for (const auto& q : synthetic.particles(t)) {
    if (std::abs(q.x[2]) > 0.5) continue;
    ++in_layer;
    const double r = std::sqrt(q.x[0] * q.x[0] + (q.x[1] - p[1]) * (q.x[1] - p[1]) + q.x[2] * q.x[2]);
    expected_levels[std::min(23, static_cast<int>(std::floor(synthetic.damage(r, t) * 24)))] += 1;
  }
  CHECK(picture.slab_particles == in_layer);
  CHECK(in_layer == 11 * 11 + 3);
  CHECK(picture.outside == 0);
  CHECK_FALSE(picture.binned);
  CHECK(picture.value_min == 0.0);
  CHECK(picture.value_max == 1.0);

  // Magma brightens with the level: the fills ordered by luminance must carry the expected counts.
  const auto drawn = squares_by_fill(picture.svg);
  std::vector<std::pair<double, int>> by_luminance;
  for (const auto& [fill, squares] : drawn) by_luminance.emplace_back(luminance(fill), static_cast<int>(squares.size()));
  std::sort(by_luminance.begin(), by_luminance.end());
  std::vector<int> counts, expected_counts;
  for (const auto& entry : by_luminance) counts.push_back(entry.second);
  for (const auto& entry : expected_levels) expected_counts.push_back(entry.second);
  CHECK(counts == expected_counts);

  // Geometry: the layer is 11 m wide; with the ejecta at depths −2 … −4 m the drawn squares span
  // 15 m of depth (−4.5 … 10.5). The length scale's pixels per metre agree with the squares'.
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& [fill, squares] : drawn)
    for (const auto& s : squares) {
      x0 = std::min(x0, s.x - s.side / 2);
      x1 = std::max(x1, s.x + s.side / 2);
      y0 = std::min(y0, s.y - s.side / 2);
      y1 = std::max(y1, s.y + s.side / 2);
    }
  const double px_per_m = (x1 - x0) / 11.0;
  CHECK((y1 - y0) / px_per_m == Approx(15.0).margin(2.0 / px_per_m * 2));
  std::smatch bar;
  REQUIRE(std::regex_search(picture.svg, bar, std::regex(R"re(v4h([0-9.]+)v-4" fill="none" stroke="#000"/><text[^>]*>([0-9.]+) m<)re")));
  CHECK(std::stod(bar[1]) / std::stod(bar[2]) == Approx(px_per_m).epsilon(0.05));
  // The picture says what it shows, for the page's checks.
  CHECK(picture.svg.find("data-field=\"damage\"") != std::string::npos);
  CHECK(picture.svg.find("data-marks=\"" + std::to_string(in_layer) + "\"") != std::string::npos);
  CHECK(picture.svg.size() <= campaign::slice_svg_bound(options.max_marks));
}

TEST_CASE("ejecta, porosity and speed slices", "[slice]") {
  TempDir dir("slice-fields");
  const SyntheticRun synthetic;
  synthetic.write(dir.path());
  const auto plane = campaign::slice_plane(dir.path().string());
  const auto snapshots = campaign::list_snapshots(dir.path().string());
  const auto first = solver::output::read_snapshot(snapshots.front().h5_path);
  const auto last = solver::output::read_snapshot(snapshots.back().h5_path);
  const auto frame = campaign::slice_frame(first, plane);
  campaign::SliceOptions options;

  options.field = "ejecta";
  const auto ejecta = squares_by_fill(campaign::render_slice(last, plane, frame, options).svg);
  REQUIRE(ejecta.size() == 2);
  CHECK(ejecta.at("#e6550d").size() == 3);  // the three ejecta of the layer, orange
  CHECK(ejecta.at("#bdbdbd").size() == 11 * 11);

  options.field = "porosity";
  const auto porosity = campaign::render_slice(first, plane, frame, options);
  CHECK(porosity.value_max == Approx(1.0 - 1.0 / 1.25));  // the porosity away from the impact
  CHECK(porosity.value_min == Approx(0.0));               // crushed at the impact point

  options.field = "speed";
  const auto speed = campaign::render_slice(first, plane, frame, options);
  CHECK(speed.value_max == synthetic.impact_speed);  // the impactor
  CHECK(speed.value_min == Approx(synthetic.impact_speed * 1e-4));  // four decades, log colour scale

  options.field = "no_such_field";
  CHECK_THROWS_WITH(campaign::render_slice(first, plane, frame, options),
                    Catch::Contains("no scalar field 'no_such_field'") && Catch::Contains("fields: damage, porosity"));
}

TEST_CASE("past max_marks a slice averages onto cells and its SVG stays under the stated bound", "[slice]") {
  // An in-memory snapshot: a 300 × 300 layer of 0.1 m particles in the plane z = 0, D rising linearly
  // across it; the plane's path along −y through (0, 15, 0).
  solver::output::SnapshotData s;
  const int n = 300;
  std::vector<double> x, v, m, rho, d;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      s.ids.push_back(static_cast<std::int64_t>(i * n + j));
      x.insert(x.end(), {-15.0 + 0.1 * i, 15.0 - 0.1 * j, 0.0});
      v.insert(v.end(), {0.0, 1.0, 0.0});
      m.push_back(1.0);
      rho.push_back(1000.0);  // (m/ρ)^(1/3) = 0.1 m
      d.push_back(static_cast<double>(i) / (n - 1));
    }
  s.field_names = {"position", "velocity", "mass", "density", "damage"};
  s.units = {"m", "m/s", "kg", "kg/m^3", "1"};
  s.components = {3, 3, 1, 1, 1};
  s.values = {x, v, m, rho, d};
  campaign::SlicePlane plane;
  plane.origin = {0.0, 15.0, 0.0};
  plane.along = {0.0, -1.0, 0.0};
  plane.across = {1.0, 0.0, 0.0};
  plane.normal = {0.0, 0.0, 1.0};
  const auto frame = campaign::slice_frame(s, plane);

  campaign::SliceOptions options;
  options.max_marks = 800;
  const auto binned = campaign::render_slice(s, plane, frame, options);
  CHECK(binned.slab_particles == n * n);
  CHECK(binned.binned);
  CHECK(binned.marks <= 800);
  CHECK(binned.marks >= 200);  // and the cells are not needlessly coarse
  CHECK(binned.svg.size() <= campaign::slice_svg_bound(800));
  std::cout << "slice: " << n * n << " particles -> " << binned.marks << " cells, " << binned.svg.size() << " B (bound "
            << campaign::slice_svg_bound(800) << " B)\n";

  options.max_marks = n * n;  // every particle its own square
  const auto full = campaign::render_slice(s, plane, frame, options);
  CHECK_FALSE(full.binned);
  CHECK(full.marks == n * n);
  CHECK(full.svg.size() <= campaign::slice_svg_bound(n * n));
  std::cout << "slice: " << full.marks << " squares, " << full.svg.size() << " B (bound "
            << campaign::slice_svg_bound(n * n) << " B)\n";
}
