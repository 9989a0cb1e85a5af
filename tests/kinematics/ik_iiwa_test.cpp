#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "alloc_counter.hpp"
#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_factory.hpp"
#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

std::shared_ptr<const RobotModel> loadIiwa(const char* tip = "iiwa_link_7") {
  auto m = RobotModel::fromUrdfFile(test::robotsPath("urdf/iiwa14_convex.urdf"), "base", tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::make_shared<const RobotModel>(std::move(m).value());
}

double poseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max((A.translation() - B.translation()).norm(), so3Log(A.linear().transpose() * B.linear()).norm());
}


// Away from the documented singular sets: GC signs defined (|q2|, |q4|, |q6| >= 0.01), wrist not above the shoulder.
bool regular(const RobotModel& m, const VectorX& q) {
  if (std::abs(q[1]) < 0.01 || std::abs(q[3]) < 0.01 || std::abs(q[5]) < 0.01) return false;
  const Eigen::Isometry3d X = m.forwardKinematics(q);
  const Eigen::Vector3d w = X.translation() - 0.081 * X.linear().col(2);
  return std::hypot(w.x(), w.y()) > 1e-3;
}

}  // namespace

TEST_CASE("every iiwa analytic solution reproduces the pose and solveAllBranches at psiOf(q) contains q") {
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  const std::uint64_t seed = 4001;
  std::mt19937_64 rng(seed);
  IkSolutions sols;
  int checked = 0;
  for (int n = 0; n < 10000; ++n) {
    const VectorX q = randomConfiguration(*model, rng, 0.0);
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    const PsiBranch pb = solver.psiAndBranchOf(q);
    const IkStatus st = solver.solveAllBranches(X, pb.psi, sols);
    INFO("seed " << seed << " sample " << n << " status " << to_string(st));
    REQUIRE(st == IkStatus::kSolved);
    for (int i = 0; i < sols.size; ++i) {
      const auto k = static_cast<std::size_t>(i);
      CHECK(poseError(model->forwardKinematics(sols.q[k]), X) <= 1e-10);
      CHECK(model->withinLimits(sols.q[k]));
      const PsiBranch back = solver.psiAndBranchOf(sols.q[k]);
      CHECK(std::abs(wrapToPi(back.psi - pb.psi)) <= 1e-7);
    }
    if (!regular(*model, q)) continue;
    ++checked;
    bool found = false;
    for (int i = 0; i < sols.size; ++i) {
      if ((sols.q[static_cast<std::size_t>(i)] - q).cwiseAbs().maxCoeff() <= 1e-7) {
        found = true;
        CHECK(sols.branch[static_cast<std::size_t>(i)] == pb.branch);
      }
    }
    CHECK(found);
    VectorX one;
    REQUIRE(solver.solve(X, pb.psi, pb.branch, one) == IkStatus::kSolved);
    CHECK((one - q).cwiseAbs().maxCoeff() <= 1e-7);
  }
  CHECK(checked > 9000);
}

TEST_CASE("the iiwa solve from a seed keeps the seed's arm angle and branch, and agrees with DLS") {
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  const DlsIkSolver dls(model);
  const std::uint64_t seed = 4002;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  IkWorkspace ws(seed);
  int solved = 0;
  int tried = 0;
  int far = 0;
  for (int n = 0; n < 3000; ++n) {
    const VectorX q = randomConfiguration(*model, rng, 0.1);
    if (!regular(*model, q) || std::abs(q[1]) < 0.1 || std::abs(q[3]) < 0.1 || std::abs(q[5]) < 0.1) continue;
    VectorX s = q;
    for (int i = 0; i < 7; ++i) s[i] += noise(rng);
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    VectorX sol;
    const IkStatus st = solver.solve(X, s, ws, sol);
    INFO("seed " << seed << " sample " << n << " status " << to_string(st));
    ++tried;
    if (st != IkStatus::kSolved) {
      CHECK(st == IkStatus::kJointLimits);  // the seed's psi may put a joint beyond its limit
      continue;
    }
    ++solved;
    CHECK(poseError(model->forwardKinematics(sol), X) <= 1e-10);
    const PsiBranch ps = solver.psiAndBranchOf(s);
    const PsiBranch pr = solver.psiAndBranchOf(sol);
    CHECK(std::abs(wrapToPi(pr.psi - ps.psi)) <= 1e-7);
    CHECK(pr.branch == ps.branch);
    // psi near the seed's is not always near q's joints: close to the psi-parameterization's singular sets (upper
    // arm or wrist near vertical) a 0.05 rad seed error moves psi far along the self-motion. Rare.
    if ((sol - q).cwiseAbs().maxCoeff() > 1.0) ++far;
    // DLS from the same seed lands on the self-motion manifold; the analytic solver at DLS's psi and branch
    // reproduces it.
    VectorX qd;
    REQUIRE(dls.solve(X, s, ws, qd) == IkStatus::kSolved);
    const PsiBranch pd = solver.psiAndBranchOf(qd);
    VectorX qa;
    if (solver.solve(X, pd.psi, pd.branch, qa) == IkStatus::kSolved) CHECK((qa - qd).cwiseAbs().maxCoeff() <= 1e-7);
  }
  CHECK(solved >= tried * 9 / 10);
  INFO("far from q: " << far << " of " << solved);
  CHECK(far <= solved / 200);
}

TEST_CASE("iiwa singular sets and joint limits give a status and never a wrong pose") {
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  const std::uint64_t seed = 4003;
  std::mt19937_64 rng(seed);
  IkSolutions sols;
  IkWorkspace ws(seed);
  for (int n = 0; n < 4000; ++n) {
    VectorX q = randomConfiguration(*model, rng, 0.0);
    const int kind = n % 8;
    if (kind == 0) q[3] = 0.0;                                   // stretched elbow
    if (kind == 1) q[1] = 0.0;                                   // GC2 ambiguous
    if (kind == 2) q[5] = 0.0;                                   // GC6 ambiguous
    if (kind == 3) q[3] = 1e-9;                                  // nearly stretched
    if (kind == 4) q[1] = q[3] = q[5] = 0.0;                      // all three
    if (kind == 5) q[0] = model->upperLimits()[0];               // on a limit
    if (kind == 6) q[6] = model->lowerLimits()[6];               // on a limit
    if (kind == 7) { q[1] = 0.0; q[2] = 0.3; }                   // vertical upper arm
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    const PsiBranch pb = solver.psiAndBranchOf(q);
    for (int b = 0; b < IiwaIkSolver::kNumBranches; ++b) {
      VectorX sol;
      const IkStatus st = solver.solve(X, pb.psi, b, sol);
      INFO("seed " << seed << " sample " << n << " kind " << kind << " branch " << b << " status " << to_string(st));
      CHECK(st != IkStatus::kInvalidInput);
      if (st == IkStatus::kSolved) {
        CHECK(sol.allFinite());
        CHECK(poseError(model->forwardKinematics(sol), X) <= 1e-10);
        CHECK(model->withinLimits(sol));
      }
    }
    VectorX sol;
    const IkStatus st = solver.solve(X, q, ws, sol);
    INFO("seed " << seed << " sample " << n << " kind " << kind << " status " << to_string(st));
    CHECK((st == IkStatus::kSolved || st == IkStatus::kJointLimits || st == IkStatus::kNotConverged));
    if (st == IkStatus::kSolved) CHECK(poseError(model->forwardKinematics(sol), X) <= 1e-10);
    (void)solver.solveAll(X, ws, sols);
    for (int i = 0; i < sols.size; ++i)
      CHECK(poseError(model->forwardKinematics(sols.q[static_cast<std::size_t>(i)]), X) <= 1e-10);
  }
}

TEST_CASE("iiwa targets beyond the stretched elbow are unreachable and bad inputs are invalid") {
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  std::mt19937_64 rng(4004);
  IkWorkspace ws(1);
  VectorX sol;
  IkSolutions sols;
  for (int n = 0; n < 300; ++n) {
    VectorX q = randomConfiguration(*model, rng, 0.0);
    q[3] = 0.0;
    Eigen::Isometry3d X = model->forwardKinematics(q);
    // Push the target 1 mm (or more) outward along the shoulder-wrist direction.
    const Eigen::Vector3d w = X.translation() - 0.081 * X.linear().col(2) - Eigen::Vector3d(0, 0, 0.36);
    X.translation() += w.normalized() * (1e-3 + 1e-3 * n);
    for (int b = 0; b < 8; ++b) CHECK(solver.solve(X, 0.3, b, sol) == IkStatus::kUnreachable);
    CHECK(solver.solve(X, q, ws, sol) == IkStatus::kUnreachable);
    CHECK(solver.solveAllBranches(X, 0.0, sols) == IkStatus::kUnreachable);
    CHECK(solver.reachablePsiIntervals(X, 0, 36).empty());
  }
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 0.0;
  CHECK(solver.solve(far, VectorX::Zero(7), ws, sol) == IkStatus::kUnreachable);
  Eigen::Isometry3d X = model->forwardKinematics(VectorX::Constant(7, 0.3));
  CHECK(solver.solve(X, std::numeric_limits<double>::quiet_NaN(), 0, sol) == IkStatus::kInvalidInput);
  CHECK(solver.solve(X, 0.0, 8, sol) == IkStatus::kInvalidInput);
  CHECK(solver.solve(X, 0.0, -1, sol) == IkStatus::kInvalidInput);
  CHECK(solver.solve(X, VectorX::Constant(7, std::numeric_limits<double>::quiet_NaN()), ws, sol) ==
        IkStatus::kInvalidInput);
  X.translation().z() = std::numeric_limits<double>::infinity();
  CHECK(solver.solve(X, 0.0, 0, sol) == IkStatus::kInvalidInput);
  CHECK(solver.solveAll(X, ws, sols) == IkStatus::kInvalidInput);
}

TEST_CASE("iiwa reachable psi intervals contain psiOf(q) and only feasible arm angles") {
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  const std::uint64_t seed = 4005;
  std::mt19937_64 rng(seed);
  const int samples = 360;
  const double h = 2.0 * M_PI / samples;
  for (int n = 0; n < 200; ++n) {
    const VectorX q = randomConfiguration(*model, rng, 0.05);
    if (!regular(*model, q)) continue;
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    const PsiBranch pb = solver.psiAndBranchOf(q);
    const auto intervals = solver.reachablePsiIntervals(X, pb.branch, samples);
    INFO("seed " << seed << " sample " << n << " psi " << pb.psi);
    REQUIRE_FALSE(intervals.empty());
    bool contains = false;
    for (const auto& iv : intervals) {
      CHECK(iv.lo <= iv.hi);
      contains = contains || (pb.psi >= iv.lo - h && pb.psi <= iv.hi + h);
      VectorX sol;
      for (double t : {0.0, 0.5, 1.0}) {
        const double psi = iv.lo + t * (iv.hi - iv.lo);
        if (t == 0.0 || t == 1.0) CHECK(solver.solve(X, psi, pb.branch, sol) == IkStatus::kSolved);
      }
    }
    CHECK(contains);
    // Samples between two intervals are infeasible.
    for (std::size_t i = 1; i < intervals.size(); ++i) {
      VectorX sol;
      const double gap = 0.5 * (intervals[i - 1].hi + intervals[i].lo);
      if (intervals[i].lo - intervals[i - 1].hi > 1.5 * h) CHECK(solver.solve(X, gap, pb.branch, sol) != IkStatus::kSolved);
    }
  }
}

TEST_CASE("the iiwa arm angle follows the reference benchmark's convention on its key configurations") {
  std::ifstream in(test::sourcePath("robots/setups/dual_iiwa14_shelves.json"));
  REQUIRE(in.good());
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  // Follower configurations and psi of the bottom/middle/top key configurations of the shelves benchmark
  // (shared/reference/scenes/iiwa_shelves.json: q14[7:14] and q_tilde[7]).
  const double cases[3][8] = {
      {0.713705790608, 1.967510464569, 1.72862128962, 1.297295659493, 0.163509044166, -0.933993999347, -0.755538871172, 1.45},
      {0.647808550705, 1.542018295367, 1.401203361543, 1.293142865141, 0.146914169008, -0.934872770232, -1.276886907387, 1.45},
      {0.241607502144, 0.902266536215, 2.289741350744, 0.528685425418, -0.86368159691, -1.41231344961, -1.345402700609, 2.41}};
  for (const auto& c : cases) {
    const VectorX q = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(c);
    const PsiBranch pb = solver.psiAndBranchOf(q);
    INFO("psi " << pb.psi << " reference " << c[7]);
    CHECK(pb.branch == IiwaIkSolver::kGc6Bit);  // GC = (+1, +1, -1)
    CHECK(std::abs(wrapToPi(pb.psi - c[7])) <= 1e-6);
  }
}

TEST_CASE("iiwa analytic solves make no heap allocation and the factory picks the iiwa solver") {
  const auto model = loadIiwa();
  CHECK(std::string(makeIkSolver(model)->method()) == "iiwa14_analytic");
  CHECK(IiwaIkSolver::matches(*loadIiwa("iiwa_link_ee")));
  const IiwaIkSolver solver(model);
  IkWorkspace ws(1);
  IkSolutions sols;
  VectorX sol;
  const VectorX q = (VectorX(7) << 0.3, -1.2, 1.5, -0.8, 1.1, -0.4, 0.9).finished();
  const Eigen::Isometry3d X = model->forwardKinematics(q);
  (void)solver.solve(X, q, ws, sol);
  test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    (void)solver.solve(X, q, ws, sol);
    (void)solver.solve(X, 0.2, 3, sol);
    (void)solver.solveAllBranches(X, 0.2, sols);
    (void)solver.solveAll(X, ws, sols);
    (void)solver.psiAndBranchOf(q);
  }
  const std::size_t allocations = scope.allocations();
  CHECK(allocations == 0);
}

TEST_CASE("iiwa solutions at any arm angle reproduce the pose to 1e-12, and the two GC2 / GC6 signs are one rotation") {
  // Laws of the shared Z-Y-Z extraction: the negative-sign triple (a +- pi, -b, c +- pi) is as exact as the positive
  // one, on every branch, including targets with q2 = 0 or q6 = 0 (only a sum determined).
  const auto model = loadIiwa();
  const IiwaIkSolver solver(model);
  const std::uint64_t seed = 4007;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> psi_dist(-M_PI, M_PI);
  IkSolutions sols;
  double worst = 0.0;
  int returned = 0;
  for (int n = 0; n < 10000; ++n) {
    VectorX q = randomConfiguration(*model, rng, 0.0);
    if (n % 10 == 0) q[1] = 0.0;
    if (n % 10 == 1) q[5] = 0.0;
    const Eigen::Isometry3d X = model->forwardKinematics(q);
    const double psi = psi_dist(rng);
    INFO("seed " << seed << " sample " << n);
    const IkStatus st = solver.solveAllBranches(X, psi, sols);
    CHECK((st == IkStatus::kSolved || st == IkStatus::kJointLimits));
    for (int i = 0; i < sols.size; ++i) {
      const VectorX& qi = sols.q[static_cast<std::size_t>(i)];
      const double e = poseError(model->forwardKinematics(qi), X);
      worst = std::max(worst, e);
      CHECK(e <= 1e-12);
      CHECK(model->withinLimits(qi));
      // The arm angle and branch of the solution are the ones asked for (away from the singular sets).
      if (regular(*model, qi)) {
        const PsiBranch pb = solver.psiAndBranchOf(qi);
        CHECK(std::abs(wrapToPi(pb.psi - psi)) <= 1e-7);
        CHECK(pb.branch == sols.branch[static_cast<std::size_t>(i)]);
      }
      ++returned;
    }
  }
  INFO("worst pose error " << worst << " over " << returned << " solutions");
  CHECK(returned > 20000);
  CHECK(worst <= 1e-12);
}
