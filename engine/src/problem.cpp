#include "duet/engine/problem.hpp"

#include <cmath>
#include <stdexcept>

namespace duet {

namespace {
// The setup field whose shape uses mesh file `mesh` ("arms.left.gripper[2]", "transforms.T1.held_object[0]",
// "arms.right.urdf link 'x'"), or "".
std::string meshField(const BimanualSetup& setup, const std::string& mesh) {
  for (Arm a : {Arm::kLeft, Arm::kRight}) {
    const ArmSetup& arm = setup.arm(a);
    const std::string base = std::string("arms.") + to_string(a);
    for (std::size_t i = 0; i < arm.gripper.size(); ++i)
      if (arm.gripper[i].shape.mesh_file == mesh) return base + ".gripper[" + std::to_string(i) + "]";
    for (const LinkInfo& link : arm.model->links())
      for (const PlacedShape& c : link.collision)
        if (c.shape.mesh_file == mesh) return base + ".urdf (" + arm.urdf_path + ") link '" + link.name + "'";
  }
  for (const NamedTransform& t : setup.transforms)
    for (std::size_t i = 0; i < t.held_object.size(); ++i)
      if (t.held_object[i].shape.mesh_file == mesh) return "transforms." + t.name + ".held_object[" + std::to_string(i) + "]";
  return "";
}
}  // namespace

Expected<Problem> loadProblem(const ProblemSpec& spec) {
  auto setup = loadBimanualSetup(spec.setup_file);
  if (!setup.ok()) return setup.error();
  Problem p;
  p.setup = std::make_shared<const BimanualSetup>(std::move(setup).value());
  Scene scene;
  if (!spec.scene_file.empty()) {
    auto sc = loadScene(spec.scene_file);
    if (!sc.ok()) return sc.error();
    scene = std::move(sc).value();
  }
  p.scene = std::make_shared<const Scene>(scene);
  Eigen::Isometry3d X_LR;
  CollisionWorldOptions options;
  options.padding = spec.system.padding;
  if (spec.explicit_X_LR) {
    X_LR = *spec.explicit_X_LR;
    const Eigen::Matrix3d R = X_LR.linear();
    if (!X_LR.matrix().allFinite() || !(R.transpose() * R).isIdentity(1e-9) || !(R.determinant() > 0.0))
      return LoadError{spec.setup_file, "explicit_X_LR", "", "the explicit relative transform is not a finite rigid transform"};
    p.transform = "explicit";
  } else {
    const NamedTransform* t = p.setup->transform(spec.transform);
    if (!t) {
      std::string names;
      for (const auto& n : p.setup->transforms) names += (names.empty() ? "" : ", ") + n.name;
      return LoadError{spec.setup_file, "transforms", spec.transform, "no transform of this name in the setup (it has " + names + ")"};
    }
    X_LR = t->X_LR;
    p.transform = t->name;
    options.held_transform = t->name;
  }
  auto world = CollisionWorld::create(*p.setup, *p.scene, options);
  if (!world.ok()) {
    // A robot, gripper or held-object mesh that cannot be loaded: name the setup field that uses it.
    const LoadError& e = world.error();
    if (const std::string field = meshField(*p.setup, e.file); !field.empty())
      return LoadError{p.setup->file, field, e.file, e.message};
    return e;
  }
  p.world = std::make_shared<const CollisionWorld>(std::move(world).value());
  const Arm leader = spec.leader.value_or(p.setup->default_leader);
  p.system = std::make_shared<const BimanualSystem>(p.setup, p.world, X_LR, leader, spec.system);
  return p;
}

std::shared_ptr<const BimanualSystem> withLeader(const Problem& p, Arm leader) {
  return std::make_shared<const BimanualSystem>(p.setup, p.world, p.system->X_LR(), leader, p.system->settings());
}

std::shared_ptr<const BimanualSystem> withExtraPadding(const Problem& p, double extra) {
  if (!(extra >= 0.0) || !std::isfinite(extra))
    throw std::invalid_argument("withExtraPadding: extra padding " + std::to_string(extra) + " m is not a finite value >= 0");
  CollisionWorldOptions options;
  options.padding = p.world->padding() + extra;
  options.held_transform = p.transform == "explicit" ? "" : p.transform;
  auto world = CollisionWorld::create(*p.setup, *p.scene, options);
  if (!world.ok()) throw std::invalid_argument("withExtraPadding: " + world.error().describe());  // built once already
  SystemSettings ss = p.system->settings();
  ss.reachability_samples = 0;
  ss.padding = options.padding;
  return std::make_shared<const BimanualSystem>(p.setup, std::make_shared<const CollisionWorld>(std::move(world).value()),
                                                p.system->X_LR(), p.system->leader(), ss);
}

}  // namespace duet
