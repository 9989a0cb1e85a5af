#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_factory.hpp"
#include "duet/kinematics/ik_ur5.hpp"
#include "duet/kinematics/lie.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

std::shared_ptr<const RobotModel> loadUr5(const char* base = "base_link", const char* tip = "tool0") {
  auto m = RobotModel::fromUrdfFile(test::robotsPath("urdf/ur5.urdf"), base, tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::make_shared<const RobotModel>(std::move(m).value());
}

double poseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max((A.translation() - B.translation()).norm(), so3Log(A.linear().transpose() * B.linear()).norm());
}

// Principal configuration (every joint in (-pi, pi]).
VectorX randomPrincipal(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  VectorX q(6);
  for (int i = 0; i < 6; ++i) q[i] = u(rng);
  return q;
}

// Distance of the wrist point to the shoulder singular cylinder (radius d4 about the base axis), in m.
double shoulderMargin(const Ur5IkSolver& s, const VectorX& q) {
  const Eigen::Isometry3d X = s.model().forwardKinematics(q);
  // o5 in the model base: the tool origin minus d6 along the tool0 z axis (tip = tool0 here).
  const Eigen::Vector3d o5 = X.translation() - s.dh().d6 * X.linear().col(2);
  return std::hypot(o5.x(), o5.y()) - s.dh().d4;
}

}  // namespace

TEST_CASE("every UR5 analytic solution reproduces the target pose and the generating configuration is among them") {
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  const std::uint64_t seed = 3001;
  std::mt19937_64 rng(seed);
  IkSolutions sols;
  int checked = 0;
  for (int n = 0; n < 10000; ++n) {
    const VectorX q = randomPrincipal(rng);
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    const IkStatus st = solver.solveAll(X, sols);
    INFO("seed " << seed << " sample " << n << " status " << to_string(st));
    REQUIRE(st == IkStatus::kSolved);
    for (int i = 0; i < sols.size; ++i) {
      const VectorX& qi = sols.q[static_cast<std::size_t>(i)];
      CHECK(poseError(model->forwardKinematics(qi), X) <= 1e-10);
      CHECK(model->withinLimits(qi));
      CHECK(qi.cwiseAbs().maxCoeff() <= M_PI);
      CHECK(solver.branchOf(qi) == sols.branch[static_cast<std::size_t>(i)]);
    }
    // Completeness away from the documented singular sets.
    if (std::abs(std::sin(q[4])) < 1e-3 || std::abs(std::sin(q[2])) < 1e-3 || shoulderMargin(solver, q) < 1e-4) continue;
    ++checked;
    bool found = false;
    for (int i = 0; i < sols.size; ++i) {
      const VectorX d = sols.q[static_cast<std::size_t>(i)] - q;
      if (d.unaryExpr([](double x) { return wrapToPi(x); }).cwiseAbs().maxCoeff() <= 1e-7) {
        found = true;
        CHECK(sols.branch[static_cast<std::size_t>(i)] == solver.branchOf(q));
      }
    }
    CHECK(found);
  }
  CHECK(checked > 9000);
}

TEST_CASE("the UR5 solve picks the seed's branch and the joint representatives nearest the seed") {
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  const DlsIkSolver dls(model);
  const std::uint64_t seed = 3002;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> wide(-2.0 * M_PI, 2.0 * M_PI);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  IkWorkspace ws(seed);
  for (int n = 0; n < 5000; ++n) {
    VectorX q(6);
    for (int i = 0; i < 6; ++i) q[i] = i == 2 ? wide(rng) / 2.0 : wide(rng);
    // Away from the singular sets, so that no other branch is nearer to the seed than q itself.
    if (std::abs(std::sin(q[4])) < 0.15 || std::abs(std::sin(q[2])) < 0.15 || shoulderMargin(solver, q) < 0.02) continue;
    VectorX s = q;
    for (int i = 0; i < 6; ++i) s[i] += noise(rng);
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    VectorX sol;
    INFO("seed " << seed << " sample " << n);
    REQUIRE(solver.solve(X, s, ws, sol) == IkStatus::kSolved);
    CHECK((sol - q).cwiseAbs().maxCoeff() <= 1e-7);
    CHECK(solver.branchOf(sol) == solver.branchOf(q));
    // Analytic and DLS agree where both apply.
    VectorX sol_dls;
    REQUIRE(dls.solve(X, s, ws, sol_dls) == IkStatus::kSolved);
    CHECK((sol_dls - sol).cwiseAbs().maxCoeff() <= 1e-7);
  }
}

TEST_CASE("UR5 singular sets give a status and never a wrong pose") {
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  const std::uint64_t seed = 3003;
  std::mt19937_64 rng(seed);
  IkWorkspace ws(seed);
  IkSolutions sols;
  int solved = 0;
  int all_solved = 0;
  int singular_solutions = 0;
  int theta6_from_seed = 0;
  const int n_samples = 3000;
  for (int n = 0; n < n_samples; ++n) {
    VectorX q = randomPrincipal(rng);
    const int kind = n % 5;
    if (kind == 0) q[4] = 0.0;                       // wrist singular
    if (kind == 1) q[4] = 1e-9 * (n % 2 ? 1 : -1);   // nearly wrist singular
    if (kind == 2) q[4] = M_PI;                       // wrist singular, flipped
    if (kind == 3) q[2] = 0.0;                        // stretched elbow
    if (kind == 4) q[2] = M_PI;                       // folded elbow, on the elbow limit
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    VectorX s = q;
    s.array() += 0.01;
    VectorX sol;
    const IkStatus st = solver.solve(X, s, ws, sol);
    INFO("seed " << seed << " sample " << n << " kind " << kind << " status " << to_string(st));
    // Allowed: solved (then exact), or an honest failure status; never invalid/unreachable for a reachable pose.
    CHECK(st != IkStatus::kInvalidInput);
    CHECK(st != IkStatus::kUnreachable);
    if (st == IkStatus::kSolved) {
      ++solved;
      CHECK(sol.allFinite());
      CHECK(poseError(model->forwardKinematics(sol), X) <= 1e-10);
      CHECK(model->withinLimits(sol));
      // Documented choice: theta6 from the seed (up to the polish on the URDF, which may move it ~1e-4 there),
      // unless the elbow cannot reach with it or another branch is nearer to the seed.
      if (kind <= 2 && std::abs(std::sin(sol[4])) < 1e-3) {
        ++singular_solutions;
        if (std::abs(wrapToPi(sol[5] - s[5])) <= 1e-3) ++theta6_from_seed;
      }
    }
    const IkStatus st_all = solver.solveAll(X, sols);
    CHECK(st_all != IkStatus::kInvalidInput);
    CHECK(st_all != IkStatus::kUnreachable);
    if (st_all == IkStatus::kSolved) ++all_solved;
    for (int i = 0; i < sols.size; ++i) {
      CHECK(sols.q[static_cast<std::size_t>(i)].allFinite());
      CHECK(poseError(model->forwardKinematics(sols.q[static_cast<std::size_t>(i)]), X) <= 1e-10);
    }
  }
  INFO("solve solved " << solved << " solveAll solved " << all_solved << " of " << n_samples);
  CHECK(solved >= n_samples * 95 / 100);
  CHECK(all_solved >= n_samples * 90 / 100);
  INFO("theta6 from the seed in " << theta6_from_seed << " of " << singular_solutions << " singular solutions");
  CHECK(theta6_from_seed >= singular_solutions * 8 / 10);
}

TEST_CASE("UR5 targets out of reach are unreachable and non-finite inputs are invalid") {
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  IkWorkspace ws(1);
  IkSolutions sols;
  VectorX sol;
  const VectorX q0 = VectorX::Zero(6);
  std::mt19937_64 rng(3004);
  for (int n = 0; n < 200; ++n) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = so3Exp(Eigen::Vector3d::Random() * 3.0);
    const Eigen::Vector3d dir = Eigen::Vector3d::Random().normalized();
    X.translation() = dir * (1.2 + static_cast<double>(n) * 0.01);  // beyond the 1.0 m reach
    CHECK(solver.solve(X, q0, ws, sol) == IkStatus::kUnreachable);
    CHECK(solver.solveAll(X, sols) == IkStatus::kUnreachable);
    CHECK(sols.size == 0);
  }
  // Wrist point on the base axis: inside the d4 cylinder.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() << 0.0, 0.0, 0.5 - solver.dh().d6;
  CHECK(solver.solve(X, q0, ws, sol) == IkStatus::kUnreachable);
  X.translation().y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(solver.solve(X, q0, ws, sol) == IkStatus::kInvalidInput);
  CHECK(solver.solveAll(X, sols) == IkStatus::kInvalidInput);
  VectorX bad = q0;
  bad[1] = std::numeric_limits<double>::infinity();
  CHECK(solver.solve(model->forwardKinematics(q0), bad, ws, sol) == IkStatus::kInvalidInput);
}

TEST_CASE("the UR5 solver identifies other base and tip links and the factory picks it from the kinematics") {
  const std::uint64_t seed = 3005;
  std::mt19937_64 rng(seed);
  for (const auto& [base, tip] : {std::pair{"base_link", "flange"}, std::pair{"base_link_inertia", "tool0"},
                                  std::pair{"base_link", "wrist_3_link"}}) {
    const auto model = loadUr5(base, tip);
    REQUIRE(Ur5IkSolver::matches(*model));
    const Ur5IkSolver solver(model);
    IkSolutions sols;
    for (int n = 0; n < 500; ++n) {
      const VectorX q = randomPrincipal(rng);
      const Eigen::Isometry3d X = model->forwardKinematics(q);
      CHECK(poseError(solver.analyticFk(q), X) <= 1e-8);  // the URDF's rounded pi/2
      REQUIRE(solver.solveAll(X, sols) == IkStatus::kSolved);
      for (int i = 0; i < sols.size; ++i)
        CHECK(poseError(model->forwardKinematics(sols.q[static_cast<std::size_t>(i)]), X) <= 1e-10);
    }
  }
  CHECK(std::string(makeIkSolver(loadUr5())->method()) == "ur5_analytic");
  auto gen3 = RobotModel::fromUrdfFile(test::robotsPath("urdf/kinova_gen3.urdf"), "base_link", "end_effector_link");
  REQUIRE(gen3.ok());
  const auto gen3_model = std::make_shared<const RobotModel>(std::move(gen3).value());
  CHECK_FALSE(Ur5IkSolver::matches(*gen3_model));
  CHECK(std::string(makeIkSolver(gen3_model)->method()) == "dls");
  // A chain that is not the full arm does not match.
  CHECK_FALSE(Ur5IkSolver::matches(*loadUr5("base_link", "wrist_2_link")));
  CHECK_THROWS_AS(Ur5IkSolver(loadUr5("base_link", "wrist_2_link")), std::invalid_argument);
}

TEST_CASE("UR5 analytic solves make no heap allocation") {
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  IkWorkspace ws(1);
  IkSolutions sols;
  VectorX sol;
  const VectorX q = (VectorX(6) << 0.3, -1.2, 1.5, -0.8, 1.1, -0.4).finished();
  const Eigen::Isometry3d X = model->forwardKinematics(q);
  (void)solver.solve(X, q, ws, sol);
  test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    (void)solver.solve(X, q, ws, sol);
    (void)solver.solveAll(X, sols);
    (void)solver.branchOf(q);
  }
  const std::size_t allocations = scope.allocations();
  CHECK(allocations == 0);
}

TEST_CASE("the UR5 closed form on the URDF's identified twists is exact to 1e-12 without a polish") {
  // The shipped URDF rounds pi/2 in three joint origins: the solver identifies those twists and needs no iteration.
  const auto model = loadUr5();
  const Ur5IkSolver solver(model);
  CHECK_FALSE(solver.polishes());
  CHECK(solver.geometryDeviation() <= 1e-13);
  const DlsIkSolver dls(model);
  const std::uint64_t seed = 3006;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  IkSolutions sols;
  IkWorkspace ws(seed);
  double worst = 0.0;
  double worst_move = 0.0;
  for (int n = 0; n < 10000; ++n) {
    const VectorX q = randomPrincipal(rng);
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    INFO("seed " << seed << " sample " << n);
    // The identified DH form is the model's FK.
    CHECK(poseError(solver.analyticFk(q), X) <= 1e-13);
    REQUIRE(solver.solveAll(X, sols) == IkStatus::kSolved);
    for (int i = 0; i < sols.size; ++i) {
      const VectorX& qi = sols.q[static_cast<std::size_t>(i)];
      const double e = poseError(model->forwardKinematics(qi), X);
      worst = std::max(worst, e);
      CHECK(e <= 1e-12);
      // Already the model's solution: Newton steps on the model move it by no more than round-off allows.
      VectorX qp = qi;
      (void)dls.polish(X, qp, 4);
      worst_move = std::max(worst_move, (qp - qi).cwiseAbs().maxCoeff());
      if (std::abs(std::sin(qi[4])) > 1e-3 && std::abs(std::sin(qi[2])) > 1e-3) CHECK((qp - qi).cwiseAbs().maxCoeff() <= 1e-10);
    }
    VectorX s = q;
    for (int i = 0; i < 6; ++i) s[i] += noise(rng);
    VectorX sol;
    if (solver.solve(X, s, ws, sol) == IkStatus::kSolved) CHECK(poseError(model->forwardKinematics(sol), X) <= 1e-12);
  }
  INFO("worst pose error " << worst << ", largest polish move " << worst_move);
  CHECK(worst <= 1e-12);
}
