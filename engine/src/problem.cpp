#include "duet/engine/problem.hpp"

namespace duet {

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
    p.transform = "explicit";
  } else {
    const NamedTransform* t = p.setup->transform(spec.transform);
    if (!t) return LoadError{spec.setup_file, "transforms", spec.transform, "no transform of this name in the setup"};
    X_LR = t->X_LR;
    p.transform = t->name;
    options.held_transform = t->name;
  }
  auto world = CollisionWorld::create(*p.setup, *p.scene, options);
  if (!world.ok()) return world.error();
  p.world = std::make_shared<const CollisionWorld>(std::move(world).value());
  const Arm leader = spec.leader.value_or(p.setup->default_leader);
  p.system = std::make_shared<const BimanualSystem>(p.setup, p.world, X_LR, leader, spec.system);
  return p;
}

std::shared_ptr<const BimanualSystem> withLeader(const Problem& p, Arm leader) {
  return std::make_shared<const BimanualSystem>(p.setup, p.world, p.system->X_LR(), leader, p.system->settings());
}

}  // namespace duet
