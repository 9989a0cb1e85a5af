#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

using test::RobotCase;
const auto& kRobots = test::kShippedArms;

std::shared_ptr<const RobotModel> loadRobot(const RobotCase& r) {
  auto m = RobotModel::fromUrdfFile(test::robotsPath(r.urdf), r.base, r.tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::make_shared<const RobotModel>(std::move(m).value());
}

// Uniform in the sampling box shrunk by `margin` from each bound.

double positionError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return (A.translation() - B.translation()).norm();
}
double rotationError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return so3Log(A.linear().transpose() * B.linear()).norm();
}

double smallestSingularValue(const RobotModel& m, const VectorX& q) {
  Matrix6X J;
  m.jacobian(q, J, JacobianFrame::kBody);
  const Eigen::MatrixXd Jd = J;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jd);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

}  // namespace

TEST_CASE("a DLS solve warm-started 0.05 rad away converges to 1e-12 and stays on the seed's branch") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    const std::uint64_t seed = 1001;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> noise(-0.05, 0.05);
    IkWorkspace ws(7);
    int solved = 0;
    int tried = 0;
    for (int n = 0; n < 3000; ++n) {
      const VectorX q = randomConfiguration(*model, rng, 0.1);
      if (smallestSingularValue(*model, q) < 0.02) continue;  // the law below is about regular points
      ++tried;
      VectorX s = q;
      for (int i = 0; i < s.size(); ++i) s[i] += noise(rng);
      const Eigen::Isometry3d X = model->forwardKinematics(q);
      VectorX sol;
      const IkStatus st = solver.solve(X, s, ws, sol);
      INFO(rc.name << " seed " << seed << " sample " << n << " status " << to_string(st));
      REQUIRE(st == IkStatus::kSolved);
      ++solved;
      const Eigen::Isometry3d Y = model->forwardKinematics(sol);
      CHECK(positionError(X, Y) <= 1e-12);
      CHECK(rotationError(X, Y) <= 1e-12);
      CHECK(model->withinLimits(sol));
      // Same branch: a 6-DoF arm returns the generating configuration; a 7-DoF one stays near the seed on the
      // self-motion manifold.
      if (model->dof() == 6) {
        CHECK((sol - q).cwiseAbs().maxCoeff() <= 1e-8);
      } else {
        CHECK((sol - s).cwiseAbs().maxCoeff() <= 0.3);
      }
      CHECK(ws.iterations <= 12);
    }
    CHECK(tried > 1000);
    CHECK(solved == tried);
  }
}

TEST_CASE("a DLS solve from 0.01 rad away needs at most five FK evaluations") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    std::mt19937_64 rng(1002);
    IkWorkspace ws(1);
    long total = 0;
    int count = 0;
    for (int n = 0; n < 500; ++n) {
      const VectorX q = randomConfiguration(*model, rng, 0.1);
      if (smallestSingularValue(*model, q) < 0.05) continue;
      VectorX s = q;
      for (int i = 0; i < s.size(); ++i) s[i] += (i % 2 ? 0.01 : -0.01);
      VectorX sol;
      REQUIRE(solver.solve(model->forwardKinematics(q), s, ws, sol) == IkStatus::kSolved);
      total += ws.iterations;
      ++count;
    }
    INFO(rc.name << " mean evaluations " << double(total) / count);
    CHECK(double(total) / count <= 5.0);
  }
}

TEST_CASE("cold DLS with random restarts solves random reachable poses within limits") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    const std::uint64_t seed = 1003;
    std::mt19937_64 rng(seed);
    IkWorkspace ws(seed);
    int ok = 0;
    const int n_targets = 200;
    for (int n = 0; n < n_targets; ++n) {
      const Eigen::Isometry3d X = model->forwardKinematics(randomConfiguration(*model, rng));
      VectorX sol;
      const IkStatus st = solver.solveCold(X, ws, sol);
      INFO(rc.name << " seed " << seed << " target " << n << " status " << to_string(st));
      if (st != IkStatus::kSolved) continue;
      ++ok;
      const Eigen::Isometry3d Y = model->forwardKinematics(sol);
      CHECK(positionError(X, Y) <= 1e-12);
      CHECK(rotationError(X, Y) <= 1e-12);
      CHECK(model->withinLimits(sol));
      for (int i = 0; i < sol.size(); ++i)
        if (model->continuousMask()[i]) CHECK(std::abs(sol[i]) <= M_PI);
    }
    INFO(rc.name);
    CHECK(ok >= n_targets - 1);
  }
}

TEST_CASE("DLS reports far targets as unreachable and non-finite inputs as invalid") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    IkWorkspace ws(3);
    const VectorX q0 = VectorX::Zero(model->dof());
    VectorX sol;
    Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
    far.translation() << 5.0, -3.0, 2.0;
    CHECK(solver.solve(far, q0, ws, sol) == IkStatus::kUnreachable);
    CHECK(solver.solveCold(far, ws, sol) == IkStatus::kUnreachable);
    Eigen::Isometry3d bad = model->forwardKinematics(q0);
    bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
    CHECK(solver.solve(bad, q0, ws, sol) == IkStatus::kInvalidInput);
    CHECK(solver.solveCold(bad, ws, sol) == IkStatus::kInvalidInput);
    VectorX nan_seed = q0;
    nan_seed[2] = std::numeric_limits<double>::quiet_NaN();
    CHECK(solver.solve(model->forwardKinematics(q0), nan_seed, ws, sol) == IkStatus::kInvalidInput);
    CHECK(solver.solve(model->forwardKinematics(q0), VectorX::Zero(model->dof() - 1), ws, sol) ==
          IkStatus::kInvalidInput);
    Eigen::Isometry3d sheared = model->forwardKinematics(q0);
    sheared.linear()(0, 1) += 0.1;
    CHECK(solver.solve(sheared, q0, ws, sol) == IkStatus::kInvalidInput);
  }
}

TEST_CASE("DLS never returns a solved status with a wrong pose or outside the limits near limits and singularities") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    const std::uint64_t seed = 1005;
    std::mt19937_64 rng(seed);
    IkWorkspace ws(seed);
    std::uniform_real_distribution<double> noise(-0.1, 0.1);
    int statuses[5] = {0, 0, 0, 0, 0};
    for (int n = 0; n < 1000; ++n) {
      VectorX q = randomConfiguration(*model, rng);
      // Put one bounded joint on or beyond a limit, or one wrist/elbow joint at zero (singular for all three).
      const int j = static_cast<int>(rng() % static_cast<std::uint64_t>(model->dof()));
      const int kind = static_cast<int>(rng() % 3);
      if (!model->continuousMask()[j]) {
        if (kind == 0) q[j] = model->upperLimits()[j];
        if (kind == 1) q[j] = model->lowerLimits()[j] - 0.05;  // target only reachable outside the limits
      }
      if (kind == 2) q[j] = 0.0;
      VectorX s = q;
      for (int i = 0; i < s.size(); ++i) s[i] += noise(rng);
      s = s.cwiseMax(model->lowerLimits()).cwiseMin(model->upperLimits());
      const Eigen::Isometry3d X = model->forwardKinematics(q);
      VectorX sol;
      const IkStatus st = solver.solve(X, s, ws, sol);
      ++statuses[static_cast<int>(st)];
      INFO(rc.name << " seed " << seed << " sample " << n << " status " << to_string(st));
      CHECK(st != IkStatus::kInvalidInput);
      CHECK(st != IkStatus::kUnreachable);
      CHECK(sol.allFinite());
      if (st == IkStatus::kSolved) {
        const Eigen::Isometry3d Y = model->forwardKinematics(sol);
        CHECK(positionError(X, Y) <= 1e-12);
        CHECK(rotationError(X, Y) <= 1e-12);
        CHECK(model->withinLimits(sol));
      }
    }
    INFO(rc.name << " solved " << statuses[0] << " limits " << statuses[2] << " not converged " << statuses[3]);
    CHECK(statuses[0] > 500);
  }
}

TEST_CASE("DLS keeps continuous joints unwrapped next to the seed") {
  const auto model = loadRobot(kRobots[2]);  // gen3: joints 1, 3, 5, 7 continuous
  const DlsIkSolver solver(model);
  std::mt19937_64 rng(1006);
  IkWorkspace ws(1);
  for (int n = 0; n < 300; ++n) {
    VectorX q = randomConfiguration(*model, rng, 0.1);
    for (int i : {0, 2, 4, 6}) q[i] += 2.0 * M_PI * static_cast<double>(static_cast<int>(rng() % 5) - 2);
    VectorX s = q;
    s.array() += 0.02;
    VectorX sol;
    REQUIRE(solver.solve(model->forwardKinematics(q), s, ws, sol) == IkStatus::kSolved);
    CHECK((sol - s).cwiseAbs().maxCoeff() <= 0.3);
  }
}

TEST_CASE("a warm DLS solve makes no heap allocation after warm-up") {
  for (const auto& rc : kRobots) {
    const auto model = loadRobot(rc);
    const DlsIkSolver solver(model);
    std::mt19937_64 rng(1007);
    IkWorkspace ws(1);
    const VectorX q = randomConfiguration(*model, rng, 0.3);
    VectorX s = q;
    s.array() += 0.01;
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    VectorX sol;
    (void)solver.solve(X, s, ws, sol);
    test::AllocationScope scope;
    for (int k = 0; k < 50; ++k) {
      REQUIRE(solver.solve(X, s, ws, sol) == IkStatus::kSolved);
      (void)solver.solveCold(X, ws, sol);
    }
    const std::size_t allocations = scope.allocations();
    INFO(rc.name);
    CHECK(allocations == 0);
  }
}
