// IkSolver::outsideWorkspace: a closed-form claim of unreachability must never be made for a reachable target.
#include <catch2/catch.hpp>
#include <limits>
#include <memory>
#include <random>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/ik_ur5.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

std::shared_ptr<const RobotModel> load(const char* urdf, const char* base, const char* tip) {
  auto m = RobotModel::fromUrdfFile(test::robotsPath(urdf), base, tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::make_shared<const RobotModel>(std::move(m).value());
}

Eigen::Isometry3d randomPose(std::mt19937_64& rng, double half_size) {
  std::uniform_real_distribution<double> u(-half_size, half_size);
  std::normal_distribution<double> n;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return X;
}

// The laws for one solver: never claimed for FK of an in-limit configuration (also with joint `pinned` at a
// limit, the boundary of the claim); every claimed random pose has no analytic solution and no cold DLS one.
void checkLaws(const IkSolver& solver, int pinned) {
  const RobotModel& m = solver.model();
  DlsSettings cold;
  cold.cold_restarts = 20;
  const DlsIkSolver dls(std::shared_ptr<const RobotModel>(&m, [](const RobotModel*) {}), cold);
  std::mt19937_64 rng(17);
  IkWorkspace ws(3);
  IkSolutions all;
  VectorX q;
  int claimed_fk = 0;
  for (int i = 0; i < 4000; ++i) {
    q = randomConfiguration(m, rng);
    if (i % 2 == 1) q[pinned] = i % 4 == 1 ? m.upperLimits()[pinned] : m.lowerLimits()[pinned];
    claimed_fk += solver.outsideWorkspace(m.forwardKinematics(q)) ? 1 : 0;
  }
  CHECK(claimed_fk == 0);
  int claimed = 0, wrong = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Isometry3d X = randomPose(rng, 1.6);
    if (i % 2 == 0) X.translation().head<2>() *= 0.08;  // near the base axis (the UR5's claim lives there)
    if (!solver.outsideWorkspace(X)) continue;
    ++claimed;
    if (solver.solveAll(X, ws, all) == IkStatus::kSolved) ++wrong;
    if (i % 10 == 0 && dls.solveCold(X, ws, q) == IkStatus::kSolved) ++wrong;
  }
  CHECK(wrong == 0);
  CHECK(claimed > 200);  // the claim is exercised, not vacuous
}

}  // namespace

TEST_CASE("the iiwa's closed-form unreachability claim holds: never for a reachable pose, never with a solution") {
  const IiwaIkSolver solver(load("urdf/iiwa14_convex.urdf", "base", "iiwa_link_7"));
  checkLaws(solver, 3);  // joint 4 at its limits: the elbow test's boundary
}

TEST_CASE("the UR5's closed-form unreachability claim holds: never for a reachable pose, never with a solution") {
  const Ur5IkSolver solver(load("urdf/ur5.urdf", "base_link", "tool0"));
  checkLaws(solver, 1);
}

TEST_CASE("solvers without a closed form claim nothing, and invalid targets are not claimed") {
  const auto iiwa = load("urdf/iiwa14_convex.urdf", "base", "iiwa_link_7");
  const DlsIkSolver dls(iiwa);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200; ++i) CHECK_FALSE(dls.outsideWorkspace(randomPose(rng, 5.0)));
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(IiwaIkSolver(iiwa).outsideWorkspace(nan));
  CHECK_FALSE(Ur5IkSolver(load("urdf/ur5.urdf", "base_link", "tool0")).outsideWorkspace(nan));
}
