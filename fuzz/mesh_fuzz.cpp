// libFuzzer target: OBJ text -> TriangleMesh (loadMesh) -> convex hull (convexHull), as a scene or URDF mesh
// goes through CollisionWorld. Seeds: the shipped iiwa meshes.
#include "duet/collision/mesh.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace duet;
  const std::string path = fuzz::writeInput("input.obj", data, size);
  auto mesh = loadMesh(path);
  if (!mesh.ok()) {
    fuzz::require(!mesh.error().message.empty());
    return 0;
  }
  for (const auto& v : mesh.value().vertices) fuzz::require(v.allFinite());
  const int n = static_cast<int>(mesh.value().vertices.size());
  for (const auto& t : mesh.value().triangles)
    for (const int i : t) fuzz::require(i >= 0 && i < n);
  auto hull = convexHull(mesh.value().vertices, path);
  if (hull.ok()) {
    const int m = static_cast<int>(hull.value().vertices.size());
    for (const auto& t : hull.value().triangles)
      for (const int i : t) fuzz::require(i >= 0 && i < m);
  }
  return 0;
}
