#include "duet/kinematics/setup.hpp"

#include <filesystem>

#include "duet/kinematics/json_reader.hpp"
#include "duet/kinematics/names.hpp"

namespace duet {

Eigen::Isometry3d ArmSetup::toolPose(const Eigen::Ref<const VectorX>& q) const {
  return X_WB * model->forwardKinematics(q, ee_link) * X_EeT;
}

const NamedTransform* BimanualSetup::transform(const std::string& transform_name) const {
  for (const auto& t : transforms)
    if (t.name == transform_name) return &t;
  return nullptr;
}

namespace {

/// The arm's `controller_joint_names` (optional): an object URDF joint name -> controller joint name. Keys must
/// be movable joints of the arm's chain, values non-empty strings, and the resulting names distinct.
std::vector<std::string> readControllerNames(const JsonReader& r, const nlohmann::json& a, const std::string& path,
                                             const RobotModel& m) {
  std::vector<std::string> urdf_names;
  for (const JointInfo& joint : m.joints()) urdf_names.push_back(joint.name);
  std::vector<std::string> names = urdf_names;
  if (!a.contains("controller_joint_names")) return names;
  const std::string field = path + ".controller_joint_names";
  const auto& map = a.at("controller_joint_names");
  if (!map.is_object())
    r.fail(field, map.dump(), "expected an object mapping URDF joint names to controller joint names");
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key_field = field + "." + it.key();
    std::size_t k = 0;
    while (k < urdf_names.size() && urdf_names[k] != it.key()) ++k;
    if (k == urdf_names.size())
      r.fail(key_field, it.key(),
             "not a movable joint of the arm's chain (its joints are " + joinNames(urdf_names, " and ") + ")" +
                 didYouMean(it.key(), urdf_names));
    if (!it.value().is_string()) r.fail(key_field, it.value().dump(), "expected a string (the controller's joint name)");
    const std::string name = it.value().get<std::string>();
    if (name.empty()) r.fail(key_field, name, "must not be empty");
    names[k] = name;
  }
  for (std::size_t i = 0; i < names.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (names[i] == names[k])
        r.fail(field, names[i],
               "two joints would have the same controller name: " + urdf_names[k] + " and " + urdf_names[i]);
  return names;
}

ArmSetup readArm(const JsonReader& r, const nlohmann::json& arms, const std::string& arm_name) {
  const std::string path = "arms." + arm_name;
  const auto& a = r.require(arms, arm_name, "arms");
  ArmSetup arm;
  const std::string urdf_rel = r.string(a, "urdf", path);
  arm.urdf_path = r.resolve(urdf_rel);
  const std::string base_link = r.string(a, "base_link", path);
  const std::string ee_link = r.string(a, "ee_link", path);
  auto model = RobotModel::fromUrdfFile(arm.urdf_path, base_link, ee_link);
  if (!model.ok()) {
    LoadError e = model.error();
    // Name the setup field that led to the URDF problem, keep the URDF's own description.
    r.fail(path + ".urdf", urdf_rel, e.describe());
  }
  RobotModel m = std::move(model).value();
  arm.ee_link = m.linkIndex(ee_link);
  arm.X_WB = r.pose(a, "base_pose", path);
  arm.X_EeT = a.contains("tool") ? r.pose(a, "tool", path) : Eigen::Isometry3d::Identity();
  const VectorX acc = r.vector(a, "acceleration_limits", path, m.dof());
  for (int i = 0; i < acc.size(); ++i)
    if (!(acc[i] > 0.0))
      r.fail(path + ".acceleration_limits[" + std::to_string(i) + "]", std::to_string(acc[i]), "must be > 0");
  m.setAccelerationLimits(acc);
  arm.controller_joint_names = readControllerNames(r, a, path, m);
  if (a.contains("gripper")) {
    const auto& g = a.at("gripper");
    if (!g.is_array()) r.fail(path + ".gripper", g.dump(), "expected an array of shapes");
    for (std::size_t i = 0; i < g.size(); ++i) {
      PlacedShape s = r.shape(g[i], path + ".gripper[" + std::to_string(i) + "]", r.directory());
      if (s.name.empty()) s.name = "gripper_" + std::to_string(i);
      arm.gripper.push_back(std::move(s));
    }
  }
  arm.model = std::make_shared<const RobotModel>(std::move(m));
  return arm;
}

}  // namespace

Expected<BimanualSetup> loadBimanualSetup(const std::string& path) {
  auto parsed = JsonReader::parseFile(path);
  if (!parsed.ok()) return parsed.error();
  const nlohmann::json& j = parsed.value();
  JsonReader r(std::filesystem::absolute(path).lexically_normal().string());
  try {
    BimanualSetup s;
    s.file = r.file();
    s.name = r.string(j, "name", "");
    if (j.contains("description")) s.description = r.string(j, "description", "");
    const auto& arms = r.require(j, "arms", "");
    for (auto it = arms.begin(); it != arms.end(); ++it)
      if (it.key() != "left" && it.key() != "right")
        r.fail("arms." + it.key(), "", "unknown arm (expected left and right)" + didYouMean(it.key(), {"left", "right"}));
    s.arms[index(Arm::kLeft)] = readArm(r, arms, "left");
    s.arms[index(Arm::kRight)] = readArm(r, arms, "right");
    const std::string leader = j.contains("default_leader") ? r.string(j, "default_leader", "") : "left";
    if (leader == "left") s.default_leader = Arm::kLeft;
    else if (leader == "right") s.default_leader = Arm::kRight;
    else r.fail("default_leader", leader, "expected \"left\" or \"right\"");
    const auto& ts = r.require(j, "transforms", "");
    if (!ts.is_object() || ts.empty()) r.fail("transforms", ts.dump(), "expected a non-empty object of named transforms");
    for (auto it = ts.begin(); it != ts.end(); ++it) {
      const std::string tp = "transforms." + it.key();
      NamedTransform t;
      t.name = it.key();
      if (!it.value().is_object()) r.fail(tp, it.value().dump(), "expected an object with xyz and rpy");
      if (!it.value().contains("xyz")) r.fail(tp + ".xyz", "", "missing field");
      t.X_LR = r.inlinePose(it.value(), tp);
      if (it.value().contains("description")) t.description = r.string(it.value(), "description", tp);
      if (it.value().contains("held_object")) {
        const auto& h = it.value().at("held_object");
        if (h.is_array()) {
          for (std::size_t i = 0; i < h.size(); ++i) t.held_object.push_back(r.shape(h[i], tp + ".held_object[" + std::to_string(i) + "]", r.directory()));
        } else {
          t.held_object.push_back(r.shape(h, tp + ".held_object", r.directory()));
        }
        for (auto& o : t.held_object)
          if (o.name.empty()) o.name = "object";
      }
      s.transforms.push_back(std::move(t));
    }
    if (j.contains("allowed_collisions")) {
      const auto& ac = j.at("allowed_collisions");
      if (!ac.is_array()) r.fail("allowed_collisions", ac.dump(), "expected an array of [a, b] pairs");
      for (std::size_t i = 0; i < ac.size(); ++i) {
        const auto& p = ac[i];
        if (!p.is_array() || p.size() != 2 || !p[0].is_string() || !p[1].is_string())
          r.fail("allowed_collisions[" + std::to_string(i) + "]", p.dump(), "expected a pair of names");
        s.allowed_collisions.emplace_back(p[0].get<std::string>(), p[1].get<std::string>());
      }
    }
    return s;
  } catch (const JsonFieldError& e) {
    return e.error;
  } catch (const nlohmann::json::exception& e) {
    return LoadError{r.file(), "", "", std::string("malformed setup: ") + e.what()};
  }
}

}  // namespace duet
