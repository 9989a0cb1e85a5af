#pragma once
/// Scene files: the static obstacles of a workcell, as shapes placed in the world frame. Format (docs/robots.md):
/// {"name", "description"?, "obstacles": [{"name", "type": box|sphere|cylinder|mesh, "size"|"radius"|"length"|
/// "file"+"scale"?, "pose"?: {"xyz", "rpy"}}]}. Immutable after loading; share as const.
#include <string>
#include <vector>

#include "duet/kinematics/error.hpp"
#include "duet/kinematics/geometry.hpp"

namespace duet {

/// The obstacles of one scene. Obstacle names are unique and non-empty; X_PS is the pose in the world frame.
struct Scene {
  std::string name;
  std::string description;
  std::string file;                     ///< path as given to loadScene (empty for scenes built in code)
  std::vector<PlacedShape> obstacles;   ///< X_PS = X_WO; mesh files absolute and checked to load
};

/// Loads a scene file. Errors (LoadError) name the file, the JSON field path and the value: a missing or
/// non-positive size/radius/length, a non-finite pose entry (JSON null, as NaN is written), an unknown shape
/// type, a duplicate or missing obstacle name, a mesh file that is missing or cannot be read as OBJ.
Expected<Scene> loadScene(const std::string& path);

}  // namespace duet
