// Pose endpoints with the 2 pi representatives of each arm's tool-side long joint (PipelineSettings::
// joint_representatives): which joints, what the copies are, and the UR5 queries they make solvable.
#include <catch2/catch.hpp>
#include <limits>
#include <random>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/lie.hpp"
#include "engine_fixtures.hpp"

using namespace duet;

namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = xyz;
  X.linear() = rpyToRotation(rpy);
  return X;
}

// Two queries of robots/queries/platforms.json (leader tool poses) whose principal preimages lie in different
// components of the valid manifold: ur5/none/T1 #56 and ur5/none/T3 #9 (seed = index + 1, as in the bench).
struct HardQuery {
  const char* transform;
  Eigen::Isometry3d start, goal;
  std::uint64_t seed;
};
std::vector<HardQuery> hardQueries() {
  return {{"T1", pose({0.36715046905115156, -0.3002744538375234, 0.412084959847593}, {0.8465216310713052, 0.8601908894933917, 1.846674534648738}),
           pose({0.017742306852367176, 0.27896086527073866, 1.0237103812509287}, {-0.416845834343263, -0.9285276756367981, -2.3208133481133366}), 57},
          {"T3", pose({-0.04987030923622552, 0.23733548606112798, 0.30145278485663574}, {2.5543043386445956, -0.874571341177346, 3.0781982413900892}),
           pose({-0.42158333923283375, 0.14745357430766864, 0.89847117206095}, {0.293525203553275, 1.3242340472413474, 2.913929953891854}), 10}};
}

double poseError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::max((a.translation() - b.translation()).norm(), so3Log(a.linear().transpose() * b.linear()).norm());
}

}  // namespace

TEST_CASE("the representative joints are each arm's last revolute joint with a range above 2 pi") {
  const Problem ur5 = test::loadSetup("dual_ur5", "ur5_none", "T1");
  REQUIRE(representativeJoints(*ur5.system) == std::vector<int>{5, 11});  // wrist 3 of both arms
  const Problem gen3 = test::loadSetup("dual_gen3", "gen3_none", "T1");  // continuous joints: none
  REQUIRE(representativeJoints(*gen3.system).empty());
  const Problem iiwa = test::loadSetup("dual_iiwa14_shelves", "iiwa_shelves", "T1");  // ranges below 2 pi
  REQUIRE(representativeJoints(*iiwa.system).empty());
}

TEST_CASE("joint representatives are the same physical states, 2 pi apart in the chosen joints, within limits") {
  const Problem p = test::loadSetup("dual_ur5", "ur5_sparse", "T2");
  const BimanualSystem& sys = *p.system;
  const std::vector<int> joints = representativeJoints(sys);
  SystemWorkspace ws(sys.world(), 3);
  std::mt19937_64 rng(41);
  const int nL = sys.leaderDof();
  int copies = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<VectorX> states;
    for (int k = 0; k < 3; ++k) {
      VectorX q;
      REQUIRE(sys.randomValidState(rng, ws, q));
      states.push_back(q);
    }
    const std::vector<VectorX> original = states;
    addJointRepresentatives(sys, joints, states);
    REQUIRE(states.size() >= original.size());
    REQUIRE(states.size() <= original.size() * 4);
    for (std::size_t k = 0; k < original.size(); ++k) REQUIRE((states[k] - original[k]).cwiseAbs().maxCoeff() == 0.0);
    for (std::size_t k = original.size(); k < states.size(); ++k) {
      const VectorX& q = states[k];
      // Its original: the one that differs only by multiples of 2 pi in the chosen joints.
      const VectorX* from = nullptr;
      for (const VectorX& o : original) {
        bool same = true;
        for (int i = 0; i < sys.dof() && same; ++i) {
          const bool chosen = std::find(joints.begin(), joints.end(), i) != joints.end();
          const double d = q[i] - o[i];
          same = chosen ? (std::abs(d) < 1e-12 || std::abs(std::abs(d) - 2.0 * M_PI) < 1e-12) : d == 0.0;
        }
        if (same) from = &o;
      }
      REQUIRE(from != nullptr);
      REQUIRE((q - *from).cwiseAbs().maxCoeff() > 6.0);
      for (int i = 0; i < sys.dof(); ++i) REQUIRE((q[i] >= sys.lower()[i] && q[i] <= sys.upper()[i]));
      // The same tool poses, so the same residual and validity.
      REQUIRE(poseError(sys.leaderToolPose(q.head(nL)), sys.leaderToolPose(from->head(nL))) < 1e-9);
      const ConstraintResidual res = sys.residual(q);
      REQUIRE(res.position_error <= 1e-9);
      REQUIRE(res.rotation_error <= 1e-9);
      REQUIRE(sys.check(q, ws) == StateStatus::kValid);
      ++copies;
    }
  }
  // Every principal wrist value in [-pi, pi] has its other representative within the UR5's +-2 pi: 3 copies each.
  REQUIRE(copies == 200 * 3 * 3);
}

TEST_CASE("pose queries whose principal preimages are disconnected are solved through the representatives") {
  for (const HardQuery& hq : hardQueries()) {
    const Problem p = test::loadSetup("dual_ur5", "ur5_none", hq.transform);
    PipelineSettings s;
    s.planner.seed = hq.seed;
    s.planner.time_limit = 1e6;  // the node budget decides, not the machine
    s.planner.max_nodes = 10000;
    s.shortcut_time_limit = std::numeric_limits<double>::infinity();
    // Without the representatives the trees cannot meet (their roots lie in different components).
    s.planner.joint_representatives = false;
    {
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(Endpoint::pose(hq.start), Endpoint::pose(hq.goal));
      INFO(hq.transform << ": " << r.plan.message);
      REQUIRE(r.status == PipelineStatus::kPlanningFailed);
      REQUIRE(r.plan.status == PlanStatus::kNodeLimit);
    }
    s.planner.joint_representatives = true;
    Pipeline pipe(p, s);
    const PipelineResult r = pipe.run(Endpoint::pose(hq.start), Endpoint::pose(hq.goal));
    INFO(to_string(r.status) << ": " << r.message);
    REQUIRE(r.status == PipelineStatus::kVerified);
    REQUIRE(r.plan.stats.start_roots + r.plan.stats.goal_roots > 0);
    // The trajectory starts and ends at the requested leader tool poses, on the constraint.
    const BimanualSystem& sys = *p.system;
    const int nL = sys.leaderDof();
    const Eigen::MatrixXd& q = r.trajectory.q;
    REQUIRE(poseError(sys.leaderToolPose(q.col(0).head(nL)), hq.start) < 1e-6);
    REQUIRE(poseError(sys.leaderToolPose(q.col(q.cols() - 1).head(nL)), hq.goal) < 1e-6);
    REQUIRE(r.max_residual_position <= 1e-10);
    // Same seed, same trajectory.
    Pipeline again(p, s);
    const PipelineResult r2 = again.run(Endpoint::pose(hq.start), Endpoint::pose(hq.goal));
    REQUIRE(r2.status == PipelineStatus::kVerified);
    REQUIRE(r2.trajectory.q.cols() == q.cols());
    REQUIRE((r2.trajectory.q - q).cwiseAbs().maxCoeff() == 0.0);
  }
}
