#pragma once
/// Mesh input for collision geometry: a small Wavefront OBJ reader (vertices and faces only) and the exact
/// convex hull of a point set (qhull). Collision meshes are always used as their convex hulls: the stored
/// decimated meshes are not exactly convex, and the hull is what the narrow phase needs. Not a hot path;
/// free functions without shared state (thread-safe).
#include <array>
#include <string>
#include <vector>

#include "duet/kinematics/error.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

/// Vertices and triangles of a mesh, in the mesh's own frame (scale applied), m.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  ///< indices into vertices (polygons are fanned)
};

/// Reads an OBJ file ("v" and "f" records; normals, texture coordinates, groups and materials are ignored),
/// multiplying every vertex by `scale` component-wise. Errors name the file, the line and the value.
Expected<TriangleMesh> loadObjMesh(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Loads a mesh file by extension (only .obj is supported; other extensions are an error naming the file).
Expected<TriangleMesh> loadMesh(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// The convex hull of `points`: only the hull vertices, and triangles oriented counter-clockwise seen from
/// outside (right-hand normal points out). `source` names the points in errors (e.g. the mesh file). Fails
/// when fewer than 4 points or all points are (nearly) coplanar.
Expected<TriangleMesh> convexHull(const std::vector<Eigen::Vector3d>& points, const std::string& source);

}  // namespace duet
