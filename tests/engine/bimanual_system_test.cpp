// The chart sigma of the paper (eqs. 6-7) as the engine has it, BimanualSystem::lift: the follower solved on
// the constraint for a leader configuration, warm from a seed, with either arm leading; and the leader's
// preimages of a pose endpoint (makeEndpointSet). These are the laws the kinematics module's stand-alone
// follower chart was tested on before it was folded into the engine's one chart.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "duet/engine/bimanual_system.hpp"
#include "duet/engine/planner.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"
#include "engine_fixtures.hpp"

using namespace duet;
using duet::test::loadSetup;

namespace {

struct SetupCase {
  const char* setup;
  const char* scene;
  const char* transform;
};
constexpr SetupCase kCases[] = {{"dual_ur5", "ur5_none", "T1"},          {"dual_ur5", "ur5_none", "T2"},
                                {"dual_ur5", "ur5_none", "T3"},          {"dual_gen3", "gen3_none", "T1"},
                                {"dual_gen3", "gen3_none", "T2"},        {"dual_gen3", "gen3_none", "T3"},
                                {"dual_iiwa14_shelves", "iiwa_shelves", "T1"}};

double residual(const BimanualSystem& sys, const VectorX& q) {
  const ConstraintResidual r = sys.residual(q);
  return std::max(r.position_error, r.rotation_error);
}

VectorX join(const VectorX& qL, const VectorX& qF) {
  VectorX q(qL.size() + qF.size());
  q << qL, qF;
  return q;
}

}  // namespace

TEST_CASE("the engine's chart puts the pair on the constraint along leader paths and moves the follower "
          "continuously, either arm leading, on every setup and transform") {
  for (const SetupCase& c : kCases) {
    const Problem p = loadSetup(c.setup, c.scene, c.transform);
    const auto swapped = makeRoleSwapped(*p.system);
    for (const BimanualSystem* sys : {p.system.get(), swapped.get()}) {
      SystemWorkspace ws(sys->world());
      std::mt19937_64 rng(2001);
      const RobotModel& L = sys->leaderModel();
      const RobotModel& F = sys->followerModel();
      int steps = 0, solved = 0, starts = 0, near_singular_jumps = 0;
      for (int attempt = 0; attempt < 4000 && starts < 10; ++attempt) {
        VectorX qL = randomConfiguration(L, rng, 0.2), qF;
        if (sys->liftRandom(qL, rng, ws, qF) != IkStatus::kSolved || !F.withinLimits(qF)) continue;
        ++starts;
        REQUIRE(residual(*sys, join(qL, qF)) <= 1e-10);
        VectorX dir = randomConfiguration(L, rng);
        dir /= dir.cwiseAbs().maxCoeff();
        // Walk the leader in 0.01 rad steps, the follower seeded with its previous state each time.
        for (int k = 0; k < 20; ++k) {
          const VectorX qL_next = qL + 0.01 * dir;
          VectorX qF_next;
          ++steps;
          if (sys->lift(qL_next, qF, ws, qF_next) != IkStatus::kSolved) break;  // left the workspace: no error
          ++solved;
          INFO(c.setup << " " << c.transform << " leader " << to_string(sys->leader()) << " start " << starts
                       << " step " << k);
          CHECK(residual(*sys, join(qL_next, qF_next)) <= 1e-10);
          // First order, the minimum-norm motion: |dq_F| <= |d xi_F| / sigma_min(J_F); a factor 3 for the step's
          // curvature. Near the singular set a small leader step may force a large follower motion (the paper's
          // discontinuities, which the interpolation refuses): counted, and rare.
          const double jump = (qF_next - qF).norm();
          const double dxi = se3Log(sys->followerTipTarget(qL).inverse() * sys->followerTipTarget(qL_next)).norm();
          const double sigma = sys->followerSigmaMin(qF, ws);
          if (sigma >= 0.05) CHECK(jump <= 3.0 * dxi / sigma + 1e-3);
          else if (jump >= 1.0) ++near_singular_jumps;
          qL = qL_next;
          qF = qF_next;
        }
      }
      INFO(c.setup << " " << c.transform << " leader " << to_string(sys->leader()) << ": " << solved << " of "
                   << steps << " steps solved from " << starts << " starts, " << near_singular_jumps
                   << " jumps near the singular set");
      REQUIRE(starts >= 5);
      CHECK(solved >= steps * 8 / 10);
      CHECK(near_singular_jumps <= solved / 20);
    }
  }
}

TEST_CASE("the engine's chart refuses non-finite leader configurations and seeds, and wrong sizes") {
  const Problem p = loadSetup("dual_ur5", "ur5_none");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  VectorX qF;
  VectorX qL = VectorX::Zero(6);
  qL[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK(sys.lift(qL, VectorX::Zero(6), ws, qF) != IkStatus::kSolved);
  CHECK(sys.lift(VectorX::Zero(6), VectorX::Constant(6, std::numeric_limits<double>::infinity()), ws, qF) !=
        IkStatus::kSolved);
  CHECK(sys.lift(VectorX::Zero(6), VectorX::Zero(5), ws, qF) != IkStatus::kSolved);
}

TEST_CASE("the leader's preimages of a pose endpoint reproduce the pose, lie on the constraint within the limits, "
          "and are distinct") {
  for (const SetupCase& c : kCases) {
    const Problem p = loadSetup(c.setup, c.scene, c.transform);
    const BimanualSystem& sys = *p.system;
    SystemWorkspace ws(sys.world());
    std::mt19937_64 rng(2002);
    PlannerSettings settings;
    settings.max_preimages = 16;
    int poses = 0;
    for (int attempt = 0; attempt < 200 && poses < 5; ++attempt) {
      VectorX q(sys.dof());
      if (!sys.randomValidState(rng, ws, q)) continue;
      const Eigen::Isometry3d X_WT = sys.leaderToolPose(q.head(sys.leaderDof()));
      const EndpointSet set = makeEndpointSet(sys, Endpoint::pose(X_WT), settings, ws);
      INFO(c.setup << " " << c.transform << " pose " << poses << ": " << set.message);
      REQUIRE(!set.states.empty());
      ++poses;
      for (std::size_t i = 0; i < set.states.size(); ++i) {
        const VectorX& s = set.states[i];
        const Eigen::Isometry3d Y = sys.leaderToolPose(s.head(sys.leaderDof()));
        CHECK((Y.translation() - X_WT.translation()).norm() <= 1e-10);
        CHECK(so3Log(Y.linear().transpose() * X_WT.linear()).norm() <= 1e-10);
        CHECK(residual(sys, s) <= 1e-10);
        CHECK(((s - sys.lower()).minCoeff() >= -1e-12 && (sys.upper() - s).minCoeff() >= -1e-12));
        for (std::size_t j = 0; j < i; ++j) CHECK((s - set.states[j]).cwiseAbs().maxCoeff() > 1e-6);
      }
    }
    CHECK(poses == 5);
  }
}
