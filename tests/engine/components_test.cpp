// The closed chain's lift class (components.hpp): the rotation lift it is built on, its constancy along every
// planned motion, and what the planner does with it (disconnected ends reported before any search, goal
// preimages of the other class dropped, configuration starts to pose goals).
#include <catch2/catch.hpp>
#include <array>
#include <limits>
#include <random>

#include "duet/engine/components.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/engine/planner.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/sampling.hpp"
#include "engine_fixtures.hpp"

using namespace duet;

namespace {

Endpoint configuration(const BimanualSystem& sys, const VectorX& q) {
  VectorX l, r;
  sys.toLeftRight(q, l, r);
  return Endpoint::configuration(l, r);
}

// A pair of valid states of the given relative class (+1 same, -1 opposite), drawn from rng.
std::pair<VectorX, VectorX> drawPair(const BimanualSystem& sys, const LiftClass& lift, int cls, std::mt19937_64& rng,
                                     SystemWorkspace& ws) {
  for (;;) {
    VectorX a, b;
    REQUIRE(sys.randomValidState(rng, ws, a));
    REQUIRE(sys.randomValidState(rng, ws, b));
    if (lift.compare(a, b) == cls) return {a, b};
  }
}

}  // namespace

TEST_CASE("the rotation lift covers each arm's rotation and flips sign under a 2 pi turn of any one joint", "[components]") {
  for (const auto& [setup, scene] : {std::pair<const char*, const char*>{"dual_ur5", "ur5_none"},
                                      {"dual_iiwa14_shelves", "iiwa_shelves"}, {"dual_gen3", "gen3_none"}}) {
    const Problem p = test::loadSetup(setup, scene, "T1");
    INFO(setup);
    for (Arm a : {Arm::kLeft, Arm::kRight}) {
      const ArmSetup& arm = p.setup->arm(a);
      const RobotModel& m = *arm.model;
      std::mt19937_64 rng(11);
      for (int trial = 0; trial < 500; ++trial) {
        VectorX q = randomConfiguration(m, rng);
        const Eigen::Quaterniond Q = m.rotationLift(q, arm.ee_link);
        REQUIRE(std::abs(Q.norm() - 1.0) < 1e-12);
        REQUIRE((Q.toRotationMatrix() - m.forwardKinematics(q, arm.ee_link).linear()).cwiseAbs().maxCoeff() < 1e-12);
        const int i = static_cast<int>(rng() % static_cast<std::uint64_t>(m.dof()));
        q[i] += 2.0 * M_PI;
        REQUIRE((m.rotationLift(q, arm.ee_link).coeffs() + Q.coeffs()).cwiseAbs().maxCoeff() < 1e-12);
      }
    }
  }
}

TEST_CASE("the lift class is defined where every joint is bounded and tells 2 pi readings of one state apart", "[components]") {
  CHECK_FALSE(LiftClass(*test::loadSetup("dual_gen3", "gen3_none", "T1").system).defined());  // continuous joints
  CHECK(LiftClass(*test::loadSetup("dual_iiwa14_shelves", "iiwa_shelves", "T1").system).defined());
  const Problem p = test::loadSetup("dual_ur5", "ur5_none", "T2");
  const BimanualSystem& sys = *p.system;
  const LiftClass lift(sys);
  REQUIRE(lift.defined());
  SystemWorkspace ws(sys.world(), 5);
  std::mt19937_64 rng(5);
  int shifted = 0;
  for (int trial = 0; trial < 200; ++trial) {
    VectorX q;
    REQUIRE(sys.randomValidState(rng, ws, q));
    REQUIRE(lift.compare(q, q) == 1);
    // One joint read 2 pi away: the same physical state in the other class; two joints: the same class.
    std::vector<int> movable;
    for (int i = 0; i < sys.dof(); ++i)
      if (q[i] + 2.0 * M_PI <= sys.upper()[i] || q[i] - 2.0 * M_PI >= sys.lower()[i]) movable.push_back(i);
    REQUIRE(movable.size() >= 2);
    VectorX r = q;
    const auto shift = [&](int i) { r[i] += r[i] + 2.0 * M_PI <= sys.upper()[i] ? 2.0 * M_PI : -2.0 * M_PI; };
    shift(movable[rng() % movable.size()]);
    REQUIRE(sys.check(r, ws) == StateStatus::kValid);
    REQUIRE(lift.compare(q, r) == -1);
    shift(movable[rng() % movable.size()]);  // another joint, or the same one back
    REQUIRE(lift.compare(q, r) == 1);
    ++shifted;
  }
  REQUIRE(shifted == 200);
}

TEST_CASE("every state of every planned motion is in the class of its start (the invariant the proof rests on)", "[components]") {
  struct Case {
    const char* setup;
    const char* scene;
    const char* transform;
  };
  for (const Case& c : {Case{"dual_ur5", "ur5_sparse", "T1"}, Case{"dual_ur5", "ur5_none", "T3"},
                        Case{"dual_iiwa14_shelves", "iiwa_shelves", "T1"}}) {
    INFO(c.setup << " " << c.transform);
    const Problem p = test::loadSetup(c.setup, c.scene, c.transform);
    const BimanualSystem& sys = *p.system;
    const LiftClass lift(sys);
    SystemWorkspace ws(sys.world(), 9);
    std::mt19937_64 rng(9);
    int solved = 0;
    for (int k = 0; k < 6; ++k) {
      VectorX a, b;
      REQUIRE(sys.randomValidState(rng, ws, a));
      REQUIRE(sys.randomValidState(rng, ws, b));
      PlannerSettings s;
      s.seed = static_cast<std::uint64_t>(k + 1);
      s.time_limit = 1e6;
      s.max_nodes = 20000;
      s.component_check = false;  // the law itself, not the filter that relies on it
      RrtConnectPlanner planner(p.system, s);
      const int nL = sys.leaderDof();
      const PlanResult r = planner.plan(Endpoint::pose(sys.leaderToolPose(a.head(nL))), Endpoint::pose(sys.leaderToolPose(b.head(nL))));
      if (r.status != PlanStatus::kSolved) continue;
      ++solved;
      for (std::size_t i = 1; i < r.path.size(); ++i) REQUIRE(lift.compare(r.path.front(), r.path[i]) == 1);
    }
    REQUIRE(solved >= 3);
  }
}

TEST_CASE("configurations of opposite classes are reported disconnected before any search, and no search joins them", "[components]") {
  const Problem p = test::loadSetup("dual_ur5", "ur5_none", "T1");
  const BimanualSystem& sys = *p.system;
  const LiftClass lift(sys);
  SystemWorkspace ws(sys.world(), 13);
  std::mt19937_64 rng(13);
  for (int k = 0; k < 3; ++k) {
    const auto [a, b] = drawPair(sys, lift, -1, rng, ws);
    PlannerSettings s;
    s.seed = static_cast<std::uint64_t>(k + 1);
    s.time_limit = 1e6;
    s.max_nodes = 30000;
    {
      RrtConnectPlanner planner(p.system, s);
      const PlanResult r = planner.plan(configuration(sys, a), configuration(sys, b));
      INFO(r.message);
      REQUIRE(r.status == PlanStatus::kDisconnected);
      REQUIRE(r.stats.iterations == 0);
      REQUIRE(r.stats.start_tree + r.stats.goal_tree == 0);
      CHECK_THAT(r.message, Catch::Contains("connected component"));
      CHECK_THAT(r.message, Catch::Contains("read"));  // the joints whose other reading is in the start's class
      CHECK_THAT(r.message, Catch::Contains("/"));
    }
    // The search, with the check off, never joins them (it stops at its node budget).
    s.component_check = false;
    RrtConnectPlanner planner(p.system, s);
    const PlanResult r = planner.plan(configuration(sys, a), configuration(sys, b));
    REQUIRE(r.status == PlanStatus::kNodeLimit);
  }
}

TEST_CASE("a configuration start plans to a pose goal through the goal preimages of its class", "[components]") {
  const Problem p = test::loadSetup("dual_ur5", "ur5_none", "T2");
  const BimanualSystem& sys = *p.system;
  const LiftClass lift(sys);
  SystemWorkspace ws(sys.world(), 17);
  std::mt19937_64 rng(17);
  const int nL = sys.leaderDof();
  int solved = 0, other_branch = 0;
  for (int k = 0; k < 8; ++k) {
    VectorX a, b;
    REQUIRE(sys.randomValidState(rng, ws, a));
    REQUIRE(sys.randomValidState(rng, ws, b));
    for (int i = 0; i < sys.dof(); ++i) a[i] = std::remainder(a[i], 2.0 * M_PI);  // read as a controller does
    REQUIRE(sys.check(a, ws) == StateStatus::kValid);
    PipelineSettings s;
    s.planner.seed = static_cast<std::uint64_t>(k + 1);
    s.planner.time_limit = 1e6;
    s.planner.max_nodes = 40000;
    s.shortcut_time_limit = std::numeric_limits<double>::infinity();
    Pipeline pipe(p, s);
    const Eigen::Isometry3d goal = sys.leaderToolPose(b.head(nL));
    const PipelineResult r = pipe.run(configuration(sys, a), Endpoint::pose(goal));
    INFO(k << ": " << to_string(r.status) << " " << r.message);
    // Half of the goal roots (the goal's preimages with their wrist 3 readings) are in the other class.
    REQUIRE(r.plan.stats.goal_roots_dropped > 0);
    if (r.status != PipelineStatus::kVerified) continue;
    ++solved;
    const Eigen::MatrixXd& q = r.trajectory.q;
    const VectorX first = q.col(0), last = q.col(q.cols() - 1);
    REQUIRE((first - a).cwiseAbs().maxCoeff() == 0.0);  // from the readings as given
    REQUIRE(lift.compare(a, last) == 1);
    REQUIRE((sys.leaderToolPose(last.head(nL)).translation() - goal.translation()).norm() < 1e-6);
    // The follower's UR5 branch (shoulder, elbow, wrist bits) at the end differs from the start's.
    const auto bits = [&](const VectorX& x) {
      return std::array<bool, 2>{x[nL + 2] > 0.0, std::sin(x[nL + 4]) > 0.0};
    };
    if (bits(first) != bits(last)) ++other_branch;
  }
  REQUIRE(solved >= 6);
  REQUIRE(other_branch >= 1);
}
