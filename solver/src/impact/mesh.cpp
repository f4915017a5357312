#include "deflect/solver/impact/mesh.hpp"

#include <tiny_obj_loader.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <sstream>

namespace deflect::solver::impact {

TriangleMesh read_mesh(const std::string& path, double metres_per_unit, MeshFileInfo* info) {
  if (!std::filesystem::is_regular_file(path)) throw MeshError(path + ": shape file not found");
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // fan-triangulated below, so polygons can be counted
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    throw MeshError(path + ": cannot parse the shape file: " + reader.Error());
  }
  const auto& coordinates = reader.GetAttrib().vertices;
  const std::size_t n_file_vertices = coordinates.size() / 3;

  MeshFileInfo file_info;
  file_info.vertices_in_file = n_file_vertices;
  // Compact the vertex list to the referenced vertices, in first-use order of the file's index.
  std::vector<std::int64_t> new_index(n_file_vertices, -1);
  std::vector<std::uint32_t> used;
  TriangleMesh mesh;
  auto vertex = [&](const tinyobj::index_t& index, std::size_t face) {
    const int i = index.vertex_index;
    if (i < 0 || static_cast<std::size_t>(i) >= n_file_vertices) {
      throw MeshError(path + ": facet " + std::to_string(face + 1) + " refers to vertex " + std::to_string(i + 1) +
                      ", but the file has " + std::to_string(n_file_vertices) + " vertices");
    }
    if (new_index[i] < 0) {
      new_index[i] = static_cast<std::int64_t>(used.size());
      used.push_back(static_cast<std::uint32_t>(i));
    }
    return static_cast<std::uint32_t>(new_index[i]);
  };
  std::size_t face = 0;
  for (const auto& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    // tinyobjloader stores each facet's corner count in an unsigned char: a facet of 256 or more
    // corners gets a wrapped count, and every later facet would then read the wrong corners.
    std::size_t counted = 0;
    for (const unsigned char corners : shape.mesh.num_face_vertices) counted += corners;
    if (counted != indices.size()) {
      throw MeshError(path + ": a facet has more than 255 vertices (the most the OBJ reader takes); "
                      "split it into smaller facets");
    }
    std::size_t offset = 0;
    for (const unsigned char corners : shape.mesh.num_face_vertices) {
      if (corners < 3) throw MeshError(path + ": facet " + std::to_string(face + 1) + " has fewer than 3 vertices");
      if (corners > 3) ++file_info.polygons_triangulated;
      const std::uint32_t first = vertex(indices[offset], face);
      for (unsigned k = 1; k + 1 < corners; ++k) {
        mesh.triangles.push_back({first, vertex(indices[offset + k], face), vertex(indices[offset + k + 1], face)});
      }
      offset += corners;
      ++face;
    }
  }
  if (mesh.triangles.empty()) throw MeshError(path + ": the shape file holds no facets");
  mesh.vertices.reserve(used.size());
  for (const std::uint32_t v : used) {
    mesh.vertices.emplace_back(metres_per_unit * coordinates[3 * v], metres_per_unit * coordinates[3 * v + 1],
                               metres_per_unit * coordinates[3 * v + 2]);
    // The reader keeps single-precision coordinates: 1e39 becomes infinity, which no later check sees.
    if (!mesh.vertices.back().allFinite()) {
      throw MeshError(path + ": vertex " + std::to_string(v + 1) + " has a coordinate that is not a finite number (" +
                      "above 3.4e38, the single-precision limit, or not a number)");
    }
  }
  file_info.unreferenced_vertices = n_file_vertices - used.size();
  file_info.triangles = mesh.triangles.size();
  if (info) *info = file_info;
  return mesh;
}

MeshTopology mesh_topology(const TriangleMesh& mesh) {
  MeshTopology topology;
  // One record per directed edge, keyed by its undirected vertex pair; sorting groups the uses.
  struct EdgeUse {
    std::uint64_t key;
    bool forward;  // traversed from the smaller to the larger vertex index
  };
  std::vector<EdgeUse> uses;
  uses.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Vec3 normal = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || normal.squaredNorm() == 0.0) ++topology.degenerate_triangles;
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = t[c], b = t[(c + 1) % 3];
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      uses.push_back({(lo << 32) | hi, a < b});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) { return x.key < y.key; });
  bool have_example = false;
  auto note_example = [&](std::uint64_t key) {
    if (have_example) return;
    topology.example_bad_edge = {static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key & 0xffffffffu)};
    have_example = true;
  };
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    int forward = 0;
    while (j < uses.size() && uses[j].key == uses[i].key) forward += uses[j++].forward ? 1 : 0;
    const std::size_t count = j - i;
    ++topology.edges;
    if (count == 1) {
      ++topology.boundary_edges;
      note_example(uses[i].key);
    } else if (count > 2) {
      ++topology.non_manifold_edges;
      note_example(uses[i].key);
    } else if (forward != 1) {
      ++topology.misoriented_edges;
      note_example(uses[i].key);
    }
    i = j;
  }
  topology.euler_characteristic = static_cast<long>(mesh.vertices.size()) - static_cast<long>(topology.edges) +
                                  static_cast<long>(mesh.triangles.size());
  return topology;
}

MeshProperties mesh_properties(const TriangleMesh& mesh) {
  MeshProperties p;
  // Signed tetrahedra from the origin (origin-independent for a closed mesh); second moments from
  // the tetrahedron formula  int x x^T dV = det/120 (a a^T + b b^T + c c^T + s s^T),  s = a + b + c.
  double six_volume = 0;
  Vec3 first_moment = Vec3::Zero();
  Eigen::Matrix3d second_moment = Eigen::Matrix3d::Zero();
  double edge_sum = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3& b = mesh.vertices[t[1]];
    const Vec3& c = mesh.vertices[t[2]];
    const double det = a.dot(b.cross(c));
    const Vec3 s = a + b + c;
    six_volume += det;
    first_moment += det / 24.0 * s;
    second_moment += det / 120.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    p.area += 0.5 * (b - a).cross(c - a).norm();
    edge_sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
  }
  p.volume = six_volume / 6.0;
  p.mean_edge_length = mesh.triangles.empty() ? 0.0 : edge_sum / (3.0 * static_cast<double>(mesh.triangles.size()));
  p.bbox_lower = Vec3::Constant(1e300);
  p.bbox_upper = Vec3::Constant(-1e300);
  for (const Vec3& v : mesh.vertices) {
    p.bbox_lower = p.bbox_lower.cwiseMin(v);
    p.bbox_upper = p.bbox_upper.cwiseMax(v);
  }
  if (p.volume == 0.0) return p;
  p.centroid = first_moment / p.volume;
  const Eigen::Matrix3d covariance = second_moment / p.volume - p.centroid * p.centroid.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  Eigen::Matrix3d axes = eigen.eigenvectors();
  Vec3 extents;
  for (int k = 0; k < 3; ++k) {
    double lo = 1e300, hi = -1e300;
    for (const Vec3& v : mesh.vertices) {
      const double x = axes.col(k).dot(v);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    extents[k] = hi - lo;
  }
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int i, int j) { return extents[i] > extents[j]; });
  for (int k = 0; k < 3; ++k) {
    p.principal_axes.col(k) = axes.col(order[k]);
    p.principal_extents[k] = extents[order[k]];
  }
  return p;
}

void require_closed_outward(const TriangleMesh& mesh, const std::string& what) {
  const MeshTopology topology = mesh_topology(mesh);
  std::ostringstream problems;
  if (!topology.closed_and_oriented()) {
    problems << "the mesh is not a closed, consistently oriented surface (" << topology.edges << " edges: "
             << topology.boundary_edges << " open (used by one facet), " << topology.non_manifold_edges
             << " used by more than two facets, " << topology.misoriented_edges
             << " traversed twice in the same direction; e.g. the edge between vertices "
             << topology.example_bad_edge[0] + 1 << " and " << topology.example_bad_edge[1] + 1
             << " of the used vertices)";
  } else {
    const double volume = mesh_properties(mesh).volume;
    if (!(volume > 0.0)) {
      problems << "the facets face inward (signed volume " << volume
               << " m^3 < 0): reverse the vertex order of every facet";
    }
  }
  const std::string text = problems.str();
  if (!text.empty()) throw MeshError(what + ": " + text);
}

void transform_mesh(TriangleMesh& mesh, double scale, const Vec3& origin_shift, const Eigen::Matrix3d& rotation) {
  for (Vec3& v : mesh.vertices) v = rotation * (scale * v - origin_shift);
}

TriangleMesh make_box_mesh(const Vec3& lower, const Vec3& upper) {
  TriangleMesh mesh;
  for (int k = 0; k < 8; ++k) {
    mesh.vertices.emplace_back((k & 1) ? upper.x() : lower.x(), (k & 2) ? upper.y() : lower.y(),
                               (k & 4) ? upper.z() : lower.z());
  }
  // Two outward triangles per face (corner k has bits x = 1, y = 2, z = 4).
  mesh.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                    {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return mesh;
}

TriangleMesh make_icosphere_mesh(double radius, int subdivisions, const Vec3& centre) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
      {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (Vec3& p : v) p.normalize();
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto middle = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto found = midpoint.find(key);
      if (found != midpoint.end()) return found->second;
      v.push_back((v[a] + v[b]).normalized());
      const auto index = static_cast<std::uint32_t>(v.size() - 1);
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<std::array<std::uint32_t, 3>> finer;
    for (const auto& tri : f) {
      const std::uint32_t ab = middle(tri[0], tri[1]), bc = middle(tri[1], tri[2]), ca = middle(tri[2], tri[0]);
      finer.push_back({tri[0], ab, ca});
      finer.push_back({tri[1], bc, ab});
      finer.push_back({tri[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    f = std::move(finer);
  }
  TriangleMesh mesh;
  for (const Vec3& p : v) mesh.vertices.push_back(centre + radius * p);
  mesh.triangles = std::move(f);
  return mesh;
}

}  // namespace deflect::solver::impact
