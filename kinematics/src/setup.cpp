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
