// Inside test and signed distance against closed forms (cube, sphere) and an independent
// reference (the generalised winding number) on the 49k-facet Itokawa model.
#include "deflect/solver/impact/mesh_query.hpp"
#include "impact_test_support.hpp"

#include <catch2/catch.hpp>

#include <iostream>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

using namespace deflect::solver;
using namespace deflect::solver::impact;

namespace {
double box_signed_distance(const Vec3& p, const Vec3& half) {
  const Vec3 q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}
// Solid angle of triangle abc seen from p (Van Oosterom & Strackee 1983).
double solid_angle(const Vec3& p, const Vec3& a0, const Vec3& b0, const Vec3& c0) {
  const Vec3 a = a0 - p, b = b0 - p, c = c0 - p;
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double numerator = a.dot(b.cross(c));
  const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(numerator, denominator);
}
}  // namespace

TEST_CASE("cube: inside and signed distance are exact, also on rays through edges and vertices", "[impact][query]") {
  const Vec3 half(1.0, 1.0, 1.0);
  const MeshQuery query(make_box_mesh(-half, half));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  int wrong_inside = 0;
  double worst = 0;
  for (int k = 0; k < 20000; ++k) {
    Vec3 p(u(rng), u(rng), u(rng));
    // Every 4th point sits on x = y, the projection of the diagonal edges of the top and bottom
    // faces, every 8th on x = y = 0 or at a vertex's (x, y): rays through edges and vertices.
    if (k % 4 == 0) p.y() = p.x();
    if (k % 8 == 0) p.x() = p.y() = 0.0;
    if (k % 16 == 0) p.x() = p.y() = 1.0 - 1e-300;
    const double exact = box_signed_distance(p, half);
    if (std::abs(exact) < 1e-12) continue;  // on the surface itself
    wrong_inside += query.inside(p) != (exact < 0);
    worst = std::max(worst, std::abs(query.signed_distance(p) - exact));
  }
  INFO("wrong inside " << wrong_inside << ", worst signed-distance error " << worst);
  CHECK(wrong_inside == 0);
  CHECK(worst < 1e-14);
  // Exactly on the projection of a shared diagonal edge and of a vertex.
  CHECK(query.inside(Vec3(0.0, 0.0, 0.0)));
  CHECK(query.inside(Vec3(0.5, 0.5, 0.9)));
  CHECK(!query.inside(Vec3(0.5, 0.5, 1.5)));
  CHECK(!query.inside(Vec3(0.0, 0.0, -1.5)));
  CHECK(query.any_within(Vec3(0, 0, 1.4), 0.5));
  CHECK(!query.any_within(Vec3(0, 0, 1.6), 0.5));
}

TEST_CASE("icosphere: signed distance within the chord sagitta of |p| - r", "[impact][query]") {
  const double r = 3.0;
  const TriangleMesh mesh = make_icosphere_mesh(r, 4);
  const double edge = mesh_properties(mesh).mean_edge_length;
  const double sagitta = r * (1.0 - std::cos(edge / r));  // the facets lie at most this far inside the sphere
  const MeshQuery query(mesh);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> radius(0.0, 2.0 * r);
  double worst = 0;
  int wrong_inside = 0;
  for (int k = 0; k < 5000; ++k) {
    const Vec3 p = Vec3(g(rng), g(rng), g(rng)).normalized() * radius(rng);
    const double exact = p.norm() - r;
    worst = std::max(worst, std::abs(query.signed_distance(p) - exact));
    if (std::abs(exact) > sagitta) wrong_inside += query.inside(p) != (exact < 0);
  }
  INFO("sagitta " << sagitta << " m, worst |d - (|p| - r)| " << worst << " m");
  std::cout << "icosphere signed distance: worst deviation " << worst << " m, sagitta bound " << sagitta << " m\n";
  CHECK(wrong_inside == 0);
  CHECK(worst <= sagitta * 1.0001);
  const Vec3 n = query.mean_normal(Vec3(0, 0, r), 0.5);
  CHECK(n.dot(Vec3::UnitZ()) > 0.999);
}

// Its build, query and distance times are printed, not asserted: bench/setup_bench.sh reports them
// (a bound on wall time in a test fails under the sanitizers and on a loaded machine).
TEST_CASE("Itokawa 49k facets: inside test agrees with the winding number and the volume", "[impact][query]") {
  const TriangleMesh mesh = read_mesh(test::shape_path("itokawa_low.obj"), 1000.0);
  const auto start = std::chrono::steady_clock::now();
  const MeshQuery query(mesh);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const MeshProperties p = mesh_properties(mesh);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(p.bbox_lower.x(), p.bbox_upper.x()), uy(p.bbox_lower.y(), p.bbox_upper.y()),
      uz(p.bbox_lower.z(), p.bbox_upper.z());
  // Reference on a few hundred points: the winding number sum of solid angles over all facets.
  int disagreements = 0;
  const int n_reference = 200;
  for (int k = 0; k < n_reference; ++k) {
    const Vec3 x(ux(rng), uy(rng), uz(rng));
    double omega = 0;
    for (const auto& t : mesh.triangles) omega += solid_angle(x, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
    const bool reference = omega / (4.0 * std::numbers::pi) > 0.5;
    disagreements += query.inside(x) != reference;
  }
  // Timing over many points, and the Monte-Carlo volume as a third check.
  const int n = 200000;
  int inside = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) inside += query.inside(Vec3(ux(rng), uy(rng), uz(rng)));
  const double query_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double box = (p.bbox_upper - p.bbox_lower).prod();
  const double mc_volume = box * inside / n;
  const double sigma = box * std::sqrt(inside * (1.0 - double(inside) / n)) / n;
  std::cout << "Itokawa query: build " << build_s << " s, " << n << " inside tests in " << query_s << " s ("
            << 1e9 * query_s / n << " ns each), Monte-Carlo volume " << mc_volume << " +- " << sigma
            << " m^3 vs " << p.volume << ", winding-number disagreements " << disagreements << "/" << n_reference
            << "\n";
  CHECK(disagreements == 0);
  CHECK(std::abs(mc_volume - p.volume) < 4.0 * sigma);
  // Distance queries (the ejecta rule): finite and non-negative.
  const auto t1 = std::chrono::steady_clock::now();
  double sum = 0;
  for (int k = 0; k < 20000; ++k) sum += query.distance(Vec3(ux(rng), uy(rng), uz(rng)));
  const double distance_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  std::cout << "Itokawa query: 20000 distances in " << distance_s << " s (mean " << sum / 20000 << " m)\n";
  CHECK(std::isfinite(sum));
  CHECK(sum >= 0.0);
}
