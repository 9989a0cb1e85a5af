#include "duet/collision/mesh.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace duet {

namespace {

std::string extensionLower(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Parses one OBJ face corner "i", "i/t", "i//n" or "i/t/n"; negative indices count back from the end.
bool parseCorner(const std::string& token, int num_vertices, int& index) {
  const std::string head = token.substr(0, token.find('/'));
  char* end = nullptr;
  const long v = std::strtol(head.c_str(), &end, 10);
  if (head.empty() || end == nullptr || *end != '\0' || v == 0) return false;
  const long i = v > 0 ? v - 1 : num_vertices + v;
  if (i < 0 || i >= num_vertices) return false;
  index = static_cast<int>(i);
  return true;
}

}  // namespace

Expected<TriangleMesh> loadObjMesh(const std::string& path, const Eigen::Vector3d& scale) {
  std::ifstream in(path);
  if (!in) return LoadError{path, "", "", "cannot open mesh file"};
  TriangleMesh mesh;
  std::string line;
  int line_no = 0;
  std::vector<int> corners;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    if (!(ls >> tag)) continue;
    const std::string where = "line " + std::to_string(line_no);
    if (tag == "v") {
      Eigen::Vector3d p;
      if (!(ls >> p.x() >> p.y() >> p.z()) || !p.allFinite())
        return LoadError{path, where, line, "expected a vertex 'v x y z' with finite coordinates"};
      const Eigen::Vector3d scaled = p.cwiseProduct(scale);
      if (!scaled.allFinite()) return LoadError{path, where, line, "vertex overflows when scaled"};
      mesh.vertices.push_back(scaled);
    } else if (tag == "f") {
      corners.clear();
      std::string token;
      const int n = static_cast<int>(mesh.vertices.size());
      while (ls >> token) {
        int idx = 0;
        if (!parseCorner(token, n, idx)) return LoadError{path, where, token, "bad face vertex index"};
        corners.push_back(idx);
      }
      if (corners.size() < 3) return LoadError{path, where, line, "a face needs at least 3 vertices"};
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
  }
  if (mesh.vertices.empty()) return LoadError{path, "", "", "mesh has no vertices"};
  return mesh;
}

Expected<TriangleMesh> loadMesh(const std::string& path, const Eigen::Vector3d& scale) {
  const std::string ext = extensionLower(path);
  if (ext == "obj") return loadObjMesh(path, scale);
  {
    std::ifstream probe(path);
    if (!probe) return LoadError{path, "", "", "cannot open mesh file"};
  }
  return LoadError{path, "", ext, "unsupported mesh format (only .obj is supported)"};
}

Expected<TriangleMesh> convexHull(const std::vector<Eigen::Vector3d>& points, const std::string& source) {
  if (points.size() < 4) return LoadError{source, "", std::to_string(points.size()), "a convex hull needs at least 4 points"};
  std::vector<coordT> coords;
  coords.reserve(points.size() * 3);
  for (const auto& p : points) {
    coords.push_back(p.x());
    coords.push_back(p.y());
    coords.push_back(p.z());
  }
  // qhull reports errors to a FILE*: capture them instead of printing (the library never prints).
  FILE* err = std::tmpfile();
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err);
  char flags[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, flags, nullptr, err);
  TriangleMesh hull;
  std::string message;
  if (exitcode == 0) {
    std::vector<int> remap(points.size(), -1);
    for (facetT* facet = qh->facet_list; facet != nullptr && facet->next != nullptr; facet = facet->next) {
      if (qh_setsize(qh, facet->vertices) != 3) continue;  // Qt triangulates every facet
      int tri[3];
      for (int k = 0; k < 3; ++k) {
        auto* vertex = static_cast<vertexT*>(facet->vertices->e[k].p);
        const int id = qh_pointid(qh, vertex->point);
        if (remap[static_cast<std::size_t>(id)] < 0) {
          remap[static_cast<std::size_t>(id)] = static_cast<int>(hull.vertices.size());
          hull.vertices.push_back(points[static_cast<std::size_t>(id)]);
        }
        tri[k] = remap[static_cast<std::size_t>(id)];
      }
      // Orient the triangle so that its right-hand normal agrees with qhull's outward facet normal.
      const Eigen::Vector3d& a = hull.vertices[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3d& b = hull.vertices[static_cast<std::size_t>(tri[1])];
      const Eigen::Vector3d& c = hull.vertices[static_cast<std::size_t>(tri[2])];
      const Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      if ((b - a).cross(c - a).dot(n) < 0.0) std::swap(tri[1], tri[2]);
      hull.triangles.push_back({tri[0], tri[1], tri[2]});
    }
  } else if (err != nullptr) {
    std::rewind(err);
    char buf[256];
    while (std::fgets(buf, sizeof buf, err) != nullptr && message.size() < 400) message += buf;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0;
  int totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (err != nullptr) std::fclose(err);
  if (exitcode != 0 || hull.triangles.size() < 4) {
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) message.pop_back();
    return LoadError{source, "", std::to_string(exitcode),
                     "convex hull failed (degenerate or coplanar points)" + (message.empty() ? "" : ": " + message)};
  }
  return hull;
}

}  // namespace duet
