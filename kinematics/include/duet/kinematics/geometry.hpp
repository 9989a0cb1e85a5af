#pragma once
/// Plain collision-geometry descriptions as read from URDF <collision> elements, setup files (grippers, held
/// objects) and scene files. The collision module turns them into FCL objects; kinematics only carries them.
#include <string>
#include <vector>

#include "duet/kinematics/types.hpp"

namespace duet {

/// A primitive or a mesh. Dimensions in m.
struct Shape {
  enum class Type { kBox, kSphere, kCylinder, kMesh };
  Type type = Type::kBox;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  ///< full edge lengths (box)
  double radius = 0.0;                                 ///< sphere, cylinder
  double length = 0.0;                                 ///< cylinder, along its local z, centred
  std::string mesh_file;                               ///< absolute path (mesh)
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

inline const char* to_string(Shape::Type t) {
  switch (t) {
    case Shape::Type::kBox: return "box";
    case Shape::Type::kSphere: return "sphere";
    case Shape::Type::kCylinder: return "cylinder";
    case Shape::Type::kMesh: return "mesh";
  }
  return "?";
}

/// A shape placed in a parent frame: X_PS is the pose of the shape frame S in the parent frame P.
struct PlacedShape {
  std::string name;
  Shape shape;
  Eigen::Isometry3d X_PS = Eigen::Isometry3d::Identity();
};

}  // namespace duet
