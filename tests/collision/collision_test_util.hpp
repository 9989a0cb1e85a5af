#pragma once
// Shared helpers of the collision tests: loading (setup, scene, world) triples and seeded random states.
#include <catch2/catch.hpp>

#include <random>
#include <string>

#include "duet/collision/collision_world.hpp"
#include "duet/collision/scene.hpp"
#include "duet/kinematics/setup.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

namespace duet::test {

/// Unoptimized (assert-enabled) builds run the randomized tests on fewer states: the FCL reference and the
/// build-time pair ordering are ~50x slower there. Release runs the full counts.
#ifdef NDEBUG
inline constexpr int kTestScale = 1;
#else
inline constexpr int kTestScale = 8;
#endif

struct WorldFixture {
  BimanualSetup setup;
  Scene scene;
  std::unique_ptr<CollisionWorld> world;
};

inline WorldFixture loadWorld(const std::string& setup_name, const std::string& scene_name,
                              const CollisionWorldOptions& options = {}) {
  WorldFixture f;
  auto s = loadBimanualSetup(robotsPath("setups/" + setup_name + ".json"));
  if (!s.ok()) FAIL(s.error().describe());
  f.setup = std::move(s).value();
  auto sc = loadScene(robotsPath("scenes/" + scene_name + ".json"));
  if (!sc.ok()) FAIL(sc.error().describe());
  f.scene = std::move(sc).value();
  CollisionWorldOptions o = options;
  o.ordering_samples /= kTestScale;  // the order changes no result, only speed
  auto w = CollisionWorld::create(f.setup, f.scene, o);
  if (!w.ok()) FAIL(w.error().describe());
  f.world = std::make_unique<CollisionWorld>(std::move(w).value());
  return f;
}

/// A uniform random configuration of one arm within its sampling limits.
using duet::randomConfiguration;

inline VectorX vec(std::initializer_list<double> v) {
  VectorX q(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

}  // namespace duet::test
