#include "duet/collision/scene.hpp"

#include <set>

#include "duet/collision/mesh.hpp"
#include "duet/kinematics/json_reader.hpp"

namespace duet {

Expected<Scene> loadScene(const std::string& path) {
  auto parsed = JsonReader::parseFile(path);
  if (!parsed.ok()) return parsed.error();
  const nlohmann::json& root = parsed.value();
  const JsonReader reader(path);
  Scene scene;
  scene.file = path;
  try {
    scene.name = reader.string(root, "name", "");
    if (root.contains("description")) scene.description = reader.string(root, "description", "");
    const nlohmann::json& obstacles = reader.require(root, "obstacles", "");
    if (!obstacles.is_array()) reader.fail("obstacles", obstacles.dump().substr(0, 80), "expected an array of shapes");
    std::set<std::string> names;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const std::string field = "obstacles[" + std::to_string(i) + "]";
      PlacedShape ps = reader.shape(obstacles[i], field, reader.directory());
      if (ps.name.empty()) reader.fail(field + ".name", "", "every obstacle needs a non-empty name");
      if (!names.insert(ps.name).second) reader.fail(field + ".name", ps.name, "duplicate obstacle name");
      if (ps.shape.type == Shape::Type::kMesh) {
        auto mesh = loadMesh(ps.shape.mesh_file, ps.shape.mesh_scale);
        if (!mesh.ok()) reader.fail(field + ".file", ps.shape.mesh_file, "mesh cannot be loaded: " + mesh.error().describe());
        auto hull = convexHull(mesh.value().vertices, ps.shape.mesh_file);
        if (!hull.ok()) reader.fail(field + ".file", ps.shape.mesh_file, hull.error().describe());
      }
      scene.obstacles.push_back(std::move(ps));
    }
  } catch (const JsonFieldError& e) {
    return e.error;
  }
  return scene;
}

}  // namespace duet
