// libFuzzer target (scripts/fuzz.sh) and corpus replay (CTest "fuzz: ..."): the shape reader
// read_mesh (OBJ and the PDS v/f `.tab` format, which share one syntax) on arbitrary bytes. It either
// returns a mesh with at least one facet, every index in range, every vertex used and every
// coordinate finite, with the file counts adding up, or throws MeshError naming the file. An accepted
// mesh then goes through the checks a run applies to it (topology, integrals, closed and outward),
// which must also either pass or refuse with MeshError naming the mesh.
#include "deflect/solver/impact/mesh.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

bool names(const deflect::solver::impact::MeshError& e, const std::string& what) {
  return std::string(e.what()).rfind(what, 0) == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace deflect::solver::impact;
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("deflect-fuzz-" + std::to_string(::getpid()) + ".obj")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  TriangleMesh mesh;
  MeshFileInfo info;
  try {
    mesh = read_mesh(path, 1000.0, &info);
  } catch (const MeshError& e) {
    if (!names(e, path + ": ")) std::abort();
    return 0;
  }
  if (mesh.triangles.empty() || info.triangles != mesh.triangles.size()) std::abort();
  if (info.vertices_in_file != mesh.vertices.size() + info.unreferenced_vertices) std::abort();
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t v : t) {
      if (v >= mesh.vertices.size()) std::abort();
      used[v] = true;
    }
  for (const bool u : used)
    if (!u) std::abort();
  for (const auto& v : mesh.vertices)
    if (!v.allFinite()) std::abort();
  const auto topology = mesh_topology(mesh);
  if (topology.edges == 0) std::abort();
  (void)mesh_properties(mesh);
  try {
    require_closed_outward(mesh, "fuzz mesh");
  } catch (const MeshError& e) {
    if (!names(e, "fuzz mesh")) std::abort();
  }
  return 0;
}
