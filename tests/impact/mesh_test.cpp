// Shape models: reading, topology checks and integral properties against closed forms and the
// values measured in configs/shapes/SOURCES.md.
#include "deflect/solver/impact/mesh.hpp"
#include "impact_test_support.hpp"

#include <catch2/catch.hpp>

#include <iostream>
#include <sstream>

#include <cmath>
#include <numbers>

using namespace deflect::solver;
using namespace deflect::solver::impact;

TEST_CASE("box mesh: volume, area, centroid and topology are exact", "[impact][mesh]") {
  const TriangleMesh box = make_box_mesh(Vec3(-1, -2, -3), Vec3(2, 1, 1));
  const MeshTopology topology = mesh_topology(box);
  CHECK(topology.closed_and_oriented());
  CHECK(topology.euler_characteristic == 2);
  const MeshProperties p = mesh_properties(box);
  INFO("volume " << p.volume << " area " << p.area);
  CHECK(p.volume == Approx(3.0 * 3.0 * 4.0).epsilon(1e-14));
  CHECK(p.area == Approx(2 * (9.0 + 12.0 + 12.0)).epsilon(1e-14));
  CHECK((p.centroid - Vec3(0.5, -0.5, -1.0)).norm() < 1e-14);
  CHECK(p.long_axis() == Approx(4.0).epsilon(1e-12));
  CHECK_NOTHROW(require_closed_outward(box, "box"));
}

TEST_CASE("icosphere mesh: volume converges to 4/3 pi r^3", "[impact][mesh]") {
  double previous_error = 1.0;
  for (int level = 2; level <= 5; ++level) {
    const TriangleMesh sphere = make_icosphere_mesh(2.0, level, Vec3(1, 2, 3));
    const MeshProperties p = mesh_properties(sphere);
    const double exact = 4.0 / 3.0 * std::numbers::pi * 8.0;
    const double error = std::abs(p.volume / exact - 1.0);
    std::cout << "icosphere level " << level << ": " << sphere.triangles.size() << " facets, volume rel error "
              << error << ", centroid offset " << (p.centroid - Vec3(1, 2, 3)).norm() << " m\n";
    CHECK(mesh_topology(sphere).closed_and_oriented());
    CHECK(error < previous_error / 3.5);  // second order in the edge length: x4 per level
    CHECK((p.centroid - Vec3(1, 2, 3)).norm() < 1e-12);
    previous_error = error;
  }
  CHECK(previous_error < 2e-3);
}

TEST_CASE("open, misoriented and inverted meshes are refused with what is wrong", "[impact][mesh]") {
  TriangleMesh open = make_box_mesh(Vec3::Zero(), Vec3::Ones());
  open.triangles.pop_back();
  const MeshTopology t = mesh_topology(open);
  CHECK(t.boundary_edges == 3);
  REQUIRE_THROWS_WITH(require_closed_outward(open, "open.obj"), Catch::Contains("3 open"));

  TriangleMesh flipped = make_box_mesh(Vec3::Zero(), Vec3::Ones());
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  CHECK(mesh_topology(flipped).misoriented_edges == 3);
  REQUIRE_THROWS_WITH(require_closed_outward(flipped, "flipped.obj"), Catch::Contains("same direction"));

  TriangleMesh inverted = make_box_mesh(Vec3::Zero(), Vec3::Ones());
  for (auto& tri : inverted.triangles) std::swap(tri[1], tri[2]);
  REQUIRE_THROWS_WITH(require_closed_outward(inverted, "inverted.obj"), Catch::Contains("face inward"));
}

TEST_CASE("OBJ reader drops unreferenced vertices, triangulates polygons and refuses bad files", "[impact][mesh]") {
  // A unit cube in km with quads, plus two unused vertices in the middle of the list.
  const std::string cube = test::temp_file("cube.obj",
                                           "# cube\nv 0 0 0\nv 1 0 0\nv 9 9 9\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n"
                                           "v 1 1 1\nv 0 1 1\nv 5 5 5\n"
                                           "f 1 5 4 2\nf 6 7 8 9\nf 1 2 7 6\nf 4 5 9 8\nf 1 6 9 5\nf 2 4 8 7\n");
  MeshFileInfo info;
  const TriangleMesh mesh = read_mesh(cube, 1000.0, &info);
  CHECK(info.vertices_in_file == 10);
  CHECK(info.unreferenced_vertices == 2);
  CHECK(info.polygons_triangulated == 6);
  CHECK(mesh.vertices.size() == 8);
  CHECK(mesh.triangles.size() == 12);
  CHECK(mesh_properties(mesh).volume == Approx(1e9).epsilon(1e-12));

  REQUIRE_THROWS_AS(read_mesh(test::shape_path("no_such_shape.obj"), 1.0), MeshError);
  const std::string bad_index = test::temp_file("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  REQUIRE_THROWS_WITH(read_mesh(bad_index, 1.0), Catch::Contains("vertex") && Catch::Contains("3 vertices"));
  const std::string no_facets = test::temp_file("no_facets.obj", "v 0 0 0\n");
  REQUIRE_THROWS_WITH(read_mesh(no_facets, 1.0), Catch::Contains("no facets"));
}

TEST_CASE("OBJ reader refuses a facet of more than 255 corners and a coordinate beyond single precision",
          "[impact][mesh]") {
  // The parser counts a facet's corners in an unsigned char: 259 corners read as 3, and the next facet
  // took its corners from the big one's. Here the big facet comes first, so the tetrahedron that
  // follows would have been read as facets of the 259-gon's vertices.
  std::ostringstream text;
  for (int k = 0; k < 259; ++k) text << "v " << k << " " << k * k << " 1\n";
  text << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf";
  for (int k = 1; k <= 259; ++k) text << " " << k;
  text << "\nf 260 262 261\nf 260 261 263\nf 260 263 262\nf 261 262 263\n";
  const std::string big = test::temp_file("big_facet.obj", text.str());
  REQUIRE_THROWS_WITH(read_mesh(big, 1.0), Catch::StartsWith(big) && Catch::Contains("more than 255 vertices"));

  const std::string huge = test::temp_file(
      "huge_coordinate.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  REQUIRE_THROWS_WITH(read_mesh(huge, 1.0), Catch::StartsWith(huge) && Catch::Contains("vertex 2") &&
                                                Catch::Contains("not a finite number"));
}

TEST_CASE("shipped shape models: counts and volumes match SOURCES.md", "[impact][mesh]") {
  struct Expected {
    const char* file;
    std::size_t triangles, unreferenced;
    double volume_m3;
  };
  const Expected shapes[] = {
      {"itokawa_low.obj", 49152, 772, 1.77856e7},
      {"25143itokawa.tab", 12192, 0, 2.40598e7},
      {"simplify_dimorphos_g_1940mm_spc_obj_0000n00000_v004.obj", 4914, 0, 1.75836e6},
      {"simplify_didymos_g_9309mm_spc_obj_0000n00000_v003.obj", 4914, 0, 2.03163e8},
  };
  for (const auto& e : shapes) {
    MeshFileInfo info;
    const TriangleMesh mesh = read_mesh(test::shape_path(e.file), 1000.0, &info);
    const MeshTopology topology = mesh_topology(mesh);
    const MeshProperties p = mesh_properties(mesh);
    const double error = std::abs(p.volume / e.volume_m3 - 1.0);
    std::cout << e.file << ": " << mesh.triangles.size() << " facets, " << info.unreferenced_vertices
              << " unreferenced vertices, volume " << p.volume << " m^3 (rel error vs SOURCES.md " << error
              << "), long axis " << p.long_axis() << " m, Euler " << topology.euler_characteristic << "\n";
    CHECK(mesh.triangles.size() == e.triangles);
    CHECK(info.unreferenced_vertices == e.unreferenced);
    CHECK(topology.closed_and_oriented());
    CHECK(topology.euler_characteristic == 2);
    CHECK(error < 1e-5);  // SOURCES.md quotes 6 significant digits
  }
}
