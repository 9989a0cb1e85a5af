#pragma once
/// A bimanual setup: two arms (left, right) with their URDF models, world base poses, tool frames, grippers,
/// the default leader and the named relative transforms. Loaded from a setup JSON file (format in
/// docs/conventions.md). Immutable after loading; share it as const across threads.
#include <memory>
#include <string>
#include <vector>

#include "duet/kinematics/error.hpp"
#include "duet/kinematics/geometry.hpp"
#include "duet/kinematics/robot_model.hpp"

namespace duet {

/// One arm of a setup.
struct ArmSetup {
  std::shared_ptr<const RobotModel> model;
  std::string urdf_path;                                  ///< absolute
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  ///< base link in world
  int ee_link = -1;                                        ///< index into model->links()
  Eigen::Isometry3d X_EeT = Eigen::Isometry3d::Identity(); ///< tool frame in the ee link frame
  std::vector<PlacedShape> gripper;                        ///< shapes in the ee link frame
  /// The name a controller knows each joint by, in URDF chain order (model->joints()): the setup's
  /// `controller_joint_names` map (URDF joint name -> controller joint name), the URDF name where it has none.
  /// Distinct within the arm.
  std::vector<std::string> controller_joint_names;

  /// World pose of the tool frame: X_WT = X_WB * FK_ee(q) * X_EeT.
  [[nodiscard]] Eigen::Isometry3d toolPose(const Eigen::Ref<const VectorX>& q) const;
};

/// A named relative transform T = X_{T_left, T_right}: the pose of the right arm's tool frame in the left
/// arm's tool frame, whichever arm leads.
struct NamedTransform {
  std::string name;
  std::string description;
  Eigen::Isometry3d X_LR = Eigen::Isometry3d::Identity();
  std::vector<PlacedShape> held_object;  ///< the carried object, poses in the LEFT tool frame (may be empty)
};

struct BimanualSetup {
  std::string name;
  std::string description;
  std::string file;  ///< absolute path of the setup file
  ArmSetup arms[2];  ///< indexed by duet::index(Arm)
  Arm default_leader = Arm::kLeft;
  std::vector<NamedTransform> transforms;
  /// Pairs never checked for collision, as written ("left/<link>", "right/gripper", "object", ...).
  std::vector<std::pair<std::string, std::string>> allowed_collisions;

  [[nodiscard]] const ArmSetup& arm(Arm a) const { return arms[index(a)]; }
  /// The transform named `name`, or nullptr.
  [[nodiscard]] const NamedTransform* transform(const std::string& transform_name) const;
};

/// Loads a setup file. Errors name the file, the JSON field path and the value.
Expected<BimanualSetup> loadBimanualSetup(const std::string& path);

/// X_{T_leader, T_follower} for the given leader from X_LR (left->right).
inline Eigen::Isometry3d leaderToFollower(const Eigen::Isometry3d& X_LR, Arm leader) {
  return leader == Arm::kLeft ? X_LR : X_LR.inverse();
}

}  // namespace duet
