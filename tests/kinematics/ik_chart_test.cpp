#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "alloc_counter.hpp"
#include "duet/kinematics/constraint.hpp"
#include "duet/kinematics/ik_chart.hpp"
#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

const char* kSetups[] = {"setups/dual_ur5.json", "setups/dual_iiwa14_shelves.json", "setups/dual_gen3.json"};

BimanualSetup load(const std::string& rel) {
  auto s = loadBimanualSetup(test::robotsPath(rel));
  if (!s.ok()) FAIL(s.error().describe());
  return std::move(s).value();
}


// Residual of (q_leader, q_follower) in the setup's left/right convention.
double residual(const BimanualSetup& s, Arm leader, const VectorX& qL, const VectorX& qF, const Eigen::Isometry3d& X_LR) {
  const ConstraintResidual r = leader == Arm::kLeft ? constraintResidual(s, qL, qF, X_LR) : constraintResidual(s, qF, qL, X_LR);
  return std::max(r.position_error, r.rotation_error);
}

// A valid bimanual state (q_L, q_F) for the chart: a random follower configuration, the leader solved cold.
bool validState(const BimanualSetup& s, const FollowerChart& chart, std::mt19937_64& rng, IkWorkspace& ws, VectorX& qL,
                VectorX& qF) {
  const ArmSetup& F = s.arm(chart.follower());
  const ArmSetup& L = s.arm(chart.leader());
  qF = randomConfiguration(*F.model, rng, 0.2);
  const Eigen::Isometry3d X_WF = F.toolPose(qF);
  const Eigen::Isometry3d X_WL = X_WF * chart.leaderToFollowerTool().inverse();
  DlsSettings quick;
  quick.cold_restarts = 8;
  const DlsIkSolver leader_dls(L.model, quick);
  const Eigen::Isometry3d target = L.X_WB.inverse() * X_WL * L.X_EeT.inverse();
  return leader_dls.solveCold(target, ws, qL) == IkStatus::kSolved;
}

double smallestSingularValue(const RobotModel& m, const VectorX& q) {
  Matrix6X J;
  m.jacobian(q, J, JacobianFrame::kBody);
  const Eigen::MatrixXd Jd = J;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jd);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

}  // namespace

TEST_CASE("the follower chart puts the pair on the constraint manifold along leader paths, either arm leading") {
  for (const char* rel : kSetups) {
    const BimanualSetup s = load(rel);
    for (const auto& t : s.transforms) {
      for (Arm leader : {Arm::kLeft, Arm::kRight}) {
        const std::uint64_t seed = 2001;
        std::mt19937_64 rng(seed);
        IkWorkspace ws(seed);
        std::vector<std::pair<VectorX, VectorX>> starts;
        {
          const FollowerChart chart(s, leader, t.X_LR);
          for (int n = 0; n < 400 && starts.size() < 10; ++n) {
            VectorX qL;
            VectorX qF;
            if (validState(s, chart, rng, ws, qL, qF)) starts.emplace_back(qL, qF);
          }
        }
        INFO(rel << " " << t.name << " leader " << to_string(leader) << " seed " << seed);
        REQUIRE(starts.size() >= 5);
        std::vector<VectorX> dirs;
        for (std::size_t n = 0; n < starts.size(); ++n) {
          VectorX dir = randomConfiguration(*s.arm(leader).model, rng);
          dirs.push_back(dir / dir.cwiseAbs().maxCoeff());
        }
        for (FollowerMode mode : {FollowerMode::kSolver, FollowerMode::kDlsWarm}) {
          const FollowerChart chart(s, leader, t.X_LR, mode);
          int steps_ok = 0;
          int steps = 0;
          int jumps = 0;
          for (std::size_t n = 0; n < starts.size(); ++n) {
            VectorX qL = starts[n].first;
            VectorX qF = starts[n].second;
            REQUIRE(residual(s, leader, qL, qF, t.X_LR) <= 1e-10);
            // Walk the leader in 0.01 rad steps; the chart, seeded with the previous follower state, must keep the
            // residual at zero and move the follower continuously.
            for (int k = 0; k < 20; ++k) {
              const VectorX qL_next = qL + 0.01 * dirs[n];
              VectorX qF_next;
              const IkStatus st = chart.follower(qL_next, qF, ws, qF_next);
              ++steps;
              INFO("mode " << to_string(mode) << " state " << n << " step " << k << " status " << to_string(st));
              if (st != IkStatus::kSolved) break;  // the path left the workspace or the limits: not an error
              ++steps_ok;
              CHECK(residual(s, leader, qL_next, qF_next, t.X_LR) <= 1e-10);
              CHECK(s.arm(chart.follower()).model->withinLimits(qF_next));
              // Continuity away from follower singularities (near them a small leader step may legitimately force a
              // large follower motion: the discontinuities of the paper); never a 2 pi jump.
              // First order: |dq_F| <= |d xi_F| / sigma_min(J_F) for the minimum-norm motion; allow a factor 3 for
              // other redundancy resolutions and the curvature of a 0.01 rad step. The analytic UR5 solve returns the
              // branch nearest the seed, which switches branch (a jump) when the seed's branch leaves the workspace or
              // the limits: counted, not failed; DLS continuation never switches.
              const double jump = (qF_next - qF).norm();
              const double dxi = se3Log(chart.followerTarget(qL).inverse() * chart.followerTarget(qL_next)).norm();
              const double sigma = smallestSingularValue(*s.arm(chart.follower()).model, qF);
              const bool continuous = jump < 1.0 && (sigma < 0.05 || jump <= 3.0 * dxi / sigma + 1e-3);
              if (!continuous) ++jumps;
              if (mode == FollowerMode::kDlsWarm) CHECK(continuous);
              qL = qL_next;
              qF = qF_next;
            }
          }
          INFO("mode " << to_string(mode) << " steps " << steps_ok << "/" << steps << " jumps " << jumps);
          CHECK(steps_ok >= steps * 8 / 10);
          CHECK(jumps <= steps_ok / 20);
        }
      }
    }
  }
}

TEST_CASE("leader preimages reproduce the leader tool pose and are distinct") {
  for (const char* rel : kSetups) {
    const BimanualSetup s = load(rel);
    const FollowerChart chart(s, s.default_leader, s.transforms.front().X_LR);
    const ArmSetup& L = s.arm(chart.leader());
    std::mt19937_64 rng(2002);
    IkWorkspace ws(2002);
    IkSolutions sols;
    for (int n = 0; n < 5; ++n) {
      const Eigen::Isometry3d X_WT = L.toolPose(randomConfiguration(*L.model, rng, 0.2));
      const IkStatus st = chart.leaderPreimages(X_WT, 16, ws, sols);
      INFO(rel << " pose " << n << " status " << to_string(st));
      REQUIRE(st == IkStatus::kSolved);
      CHECK(sols.size >= 2);
      CHECK(sols.size <= 16);
      for (int i = 0; i < sols.size; ++i) {
        const Eigen::Isometry3d Y = L.toolPose(sols.q[static_cast<std::size_t>(i)]);
        CHECK((Y.translation() - X_WT.translation()).norm() <= 1e-10);
        CHECK(so3Log(Y.linear().transpose() * X_WT.linear()).norm() <= 1e-10);
        CHECK(L.model->withinLimits(sols.q[static_cast<std::size_t>(i)]));
        for (int j = 0; j < i; ++j)
          CHECK((sols.q[static_cast<std::size_t>(i)] - sols.q[static_cast<std::size_t>(j)]).cwiseAbs().maxCoeff() > 1e-6);
      }
    }
  }
}

TEST_CASE("the chart rejects non-finite leader configurations and a setup whose ee link is not the model tip") {
  BimanualSetup s = load("setups/dual_ur5.json");
  const FollowerChart chart(s, Arm::kLeft, s.transforms.front().X_LR);
  IkWorkspace ws(1);
  VectorX qF;
  VectorX qL = VectorX::Zero(6);
  qL[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK(chart.follower(qL, VectorX::Zero(6), ws, qF) == IkStatus::kInvalidInput);
  CHECK(chart.follower(VectorX::Zero(5), VectorX::Zero(6), ws, qF) == IkStatus::kInvalidInput);
  CHECK(chart.follower(VectorX::Zero(6), VectorX::Constant(6, std::numeric_limits<double>::infinity()), ws, qF) ==
        IkStatus::kInvalidInput);
  s.arms[1].ee_link = s.arms[1].model->tipLink() - 1;
  CHECK_THROWS_AS(FollowerChart(s, Arm::kLeft, s.transforms.front().X_LR), std::invalid_argument);
}

TEST_CASE("a chart evaluation makes no heap allocation after warm-up") {
  for (const char* rel : kSetups) {
    const BimanualSetup s = load(rel);
    for (FollowerMode mode : {FollowerMode::kSolver, FollowerMode::kDlsWarm}) {
      const FollowerChart chart(s, Arm::kLeft, s.transforms.front().X_LR, mode);
      std::mt19937_64 rng(2004);
      IkWorkspace ws(2004);
      VectorX qL;
      VectorX qF;
      int tries = 0;
      while (!validState(s, chart, rng, ws, qL, qF) && tries < 20) ++tries;
      VectorX out;
      (void)chart.follower(qL, qF, ws, out);
      test::AllocationScope scope;
      for (int k = 0; k < 100; ++k) {
        qL.array() += 1e-4;
        (void)chart.follower(qL, qF, ws, out);
      }
      const std::size_t allocations = scope.allocations();
      INFO(rel << " " << to_string(mode));
      CHECK(allocations == 0);
    }
  }
}

TEST_CASE("with an iiwa follower the chart at the follower's own psi and branch returns the follower") {
  const BimanualSetup s = load("setups/dual_iiwa14_shelves.json");
  for (Arm leader : {Arm::kLeft, Arm::kRight}) {
    const FollowerChart chart(s, leader, s.transforms.front().X_LR);
    const auto* iiwa = dynamic_cast<const IiwaIkSolver*>(&chart.followerSolver());
    REQUIRE(iiwa != nullptr);
    std::mt19937_64 rng(2005);
    IkWorkspace ws(2005);
    int checked = 0;
    for (int n = 0; n < 200 && checked < 10; ++n) {
      VectorX qL;
      VectorX qF;
      if (!validState(s, chart, rng, ws, qL, qF)) continue;
      if (std::abs(qF[1]) < 0.01 || std::abs(qF[3]) < 0.01 || std::abs(qF[5]) < 0.01) continue;
      ++checked;
      const PsiBranch pb = iiwa->psiAndBranchOf(qF);
      VectorX out;
      REQUIRE(chart.followerAt(qL, pb.psi, pb.branch, out) == IkStatus::kSolved);
      CHECK((out - qF).cwiseAbs().maxCoeff() <= 1e-7);
      CHECK(residual(s, leader, qL, out, s.transforms.front().X_LR) <= 1e-10);
    }
    CHECK(checked >= 5);
  }
  const BimanualSetup u = load("setups/dual_ur5.json");
  const FollowerChart ur(u, Arm::kLeft, u.transforms.front().X_LR);
  VectorX out;
  CHECK(ur.followerAt(VectorX::Zero(6), 0.0, 0, out) == IkStatus::kInvalidInput);
}
