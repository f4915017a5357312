#pragma once
// Closed triangle meshes of asteroid shapes: reading (OBJ and the PDS v/f tab format), checks that
// say what is wrong with a mesh, integral properties (volume, centroid, principal extents) and the
// similarity transforms that place a shape in the body frame.
#include "deflect/solver/particles.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::solver::impact {

/// Thrown for a mesh that cannot be used: missing file, parse error, open or inverted surface.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TriangleMesh {
  std::vector<Vec3> vertices;                      // [m] (or the file's units before scaling)
  std::vector<std::array<std::uint32_t, 3>> triangles;  // 0-based, counter-clockwise seen from outside
};

struct MeshFileInfo {
  std::size_t vertices_in_file = 0;
  std::size_t unreferenced_vertices = 0;  // dropped on reading
  std::size_t triangles = 0;
  std::size_t polygons_triangulated = 0;  // faces with more than 3 corners
};

/// Reads an OBJ file or a PDS radar-shape `.tab` (same `v x y z` / `f i j k` syntax, 1-based)
/// and multiplies coordinates by `metres_per_unit` (1000 for km). Unreferenced vertices are
/// dropped and the indices compacted, so every vertex of the result is used by some facet.
/// Throws MeshError naming the file for a missing file, a parse error, an index out of range or
/// a file without facets.
TriangleMesh read_mesh(const std::string& path, double metres_per_unit, MeshFileInfo* info = nullptr);

/// Edge topology of a mesh: closed and consistently oriented means every undirected edge is used
/// by exactly two facets, once in each direction.
struct MeshTopology {
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;       // used by one facet: a hole
  std::size_t non_manifold_edges = 0;   // used by more than two facets
  std::size_t misoriented_edges = 0;    // two facets traverse it in the same direction
  std::size_t degenerate_triangles = 0; // repeated vertex index or zero area
  std::array<std::uint32_t, 2> example_bad_edge{0, 0};  // vertex indices of one offending edge
  long euler_characteristic = 0;        // V - E + F (2 for a closed genus-0 surface)
  bool closed_and_oriented() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0;
  }
};
MeshTopology mesh_topology(const TriangleMesh& mesh);

/// Divergence-theorem integrals over the enclosed solid (positive volume = outward facets).
struct MeshProperties {
  double volume = 0;           // [m^3] signed
  double area = 0;             // [m^2]
  Vec3 centroid = Vec3::Zero();  // [m] of the solid (uniform density)
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();  // columns, largest extent first
  Vec3 principal_extents = Vec3::Zero();  // [m] vertex extents along the principal axes of inertia
  Vec3 bbox_lower = Vec3::Zero(), bbox_upper = Vec3::Zero();  // [m]
  double mean_edge_length = 0;  // [m]
  double long_axis() const { return principal_extents[0]; }  // [m]
};
MeshProperties mesh_properties(const TriangleMesh& mesh);

/// Throws MeshError with a description of every defect (holes, non-manifold or misoriented edges,
/// inverted orientation, zero volume). `what` names the mesh in the message (e.g. its file).
void require_closed_outward(const TriangleMesh& mesh, const std::string& what);

/// x <- rotation * (scale * x - origin_shift), applied to every vertex. rotation must be proper.
void transform_mesh(TriangleMesh& mesh, double scale, const Vec3& origin_shift, const Eigen::Matrix3d& rotation);

/// Meshes built in code (tests, simple bodies): an axis-aligned box and a geodesic sphere
/// (icosahedron subdivided `subdivisions` times, vertices on the sphere), both outward.
TriangleMesh make_box_mesh(const Vec3& lower, const Vec3& upper);
TriangleMesh make_icosphere_mesh(double radius, int subdivisions, const Vec3& centre = Vec3::Zero());

}  // namespace deflect::solver::impact
