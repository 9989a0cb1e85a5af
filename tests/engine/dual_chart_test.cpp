// Walking the constraint manifold on both charts (interpolateDual), the chart-independent continuity test
// and the projection of spline samples back onto the constraint.
#include <catch2/catch.hpp>
#include <random>

#include "duet/engine/executed_path.hpp"
#include "duet/engine/interpolation.hpp"
#include "duet/engine/problem.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

Problem ur5Problem(const char* scene, const char* transform) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/dual_ur5.json");
  spec.scene_file = test::robotsPath(std::string("scenes/") + scene + ".json");
  spec.transform = transform;
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

bool validOnSomeChart(const BimanualSystem& sys, const BimanualSystem& swapped, const VectorX& q, SystemWorkspace& ws) {
  VectorX sw;
  swapRoles(sys, q, sw);
  return sys.check(q, ws) == StateStatus::kValid || swapped.check(sw, ws) == StateStatus::kValid;
}

}  // namespace

TEST_CASE("continuity on either chart accepts driven steps and refuses branch jumps of either arm") {
  const Problem p = ur5Problem("ur5_none", "T1");
  const BimanualSystem& sys = *p.system;
  InterpolationSettings s;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int nL = sys.leaderDof(), n = sys.dof();
  for (int trial = 0; trial < 2000; ++trial) {
    VectorX a(n), step(n);
    for (int i = 0; i < n; ++i) a[i] = 2.0 * u(rng);
    const bool left_drives = trial % 2 == 0;
    // The driving arm moves at most joint_step, the other at most jump_ratio times that plus jump_floor.
    const double drive = s.joint_step * std::abs(u(rng));
    const double follow = (s.jump_ratio * drive + s.jump_floor) * std::abs(u(rng));
    for (int i = 0; i < n; ++i) {
      const bool driving = (i < nL) == left_drives;
      step[i] = (driving ? drive : follow) * u(rng);
    }
    step[left_drives ? 0 : nL] = drive;  // the bound is attained
    REQUIRE(continuousOnEitherChart(sys, a, a + step, s));
    // A branch jump of one arm (>= 0.5 rad in a joint) while the other moves a regular step: refused.
    VectorX jump = step;
    const int j = left_drives ? nL + trial % (n - nL) : trial % nL;
    jump[j] = (0.5 + std::abs(u(rng))) * (u(rng) < 0 ? -1.0 : 1.0);
    REQUIRE_FALSE(continuousOnEitherChart(sys, a, a + jump, s));
  }
}

TEST_CASE("without a second chart the dual walk is the single-chart walk, state for state") {
  const Problem p = ur5Problem("ur5_sparse", "T2");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world(), 3);
  std::mt19937_64 rng(11);
  InterpolationSettings s;
  for (int trial = 0; trial < 30; ++trial) {
    VectorX a, b;
    REQUIRE(sys.randomValidState(rng, ws, a));
    REQUIRE(sys.randomValidState(rng, ws, b));
    std::vector<VectorX> one, two;
    InterpolationCounters c1, c2;
    const EdgeOutcome e1 = interpolate(sys, a, b, 0.5, s, ws, c1, [&](const VectorX& q) { one.push_back(q); });
    const EdgeOutcome e2 = interpolateDual(sys, nullptr, a, b, 0.5, s, ws, c2, [&](const VectorX& q) { two.push_back(q); });
    REQUIRE(e1.steps_valid == e2.steps_valid);
    REQUIRE(e1.stop == e2.stop);
    REQUIRE(one.size() == two.size());
    for (std::size_t k = 0; k < one.size(); ++k) REQUIRE((one[k] - two[k]).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("dual-chart walks stay on the constraint, valid and continuous, and reach more targets than one chart") {
  const Problem p = ur5Problem("ur5_none", "T1");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  SystemWorkspace ws(sys.world(), 7);
  std::mt19937_64 rng(23);
  InterpolationSettings s;
  int reached_single = 0, reached_dual = 0, switched = 0;
  const int trials = 150;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (int trial = 0; trial < trials; ++trial) {
    // Pairs within reach of one edge: b's leader near a's, b's follower on a random IK branch.
    VectorX a, b(sys.dof()), qL(nL), qF(nF);
    REQUIRE(sys.randomValidState(rng, ws, a));
    for (int attempt = 0;; ++attempt) {
      REQUIRE(attempt < 10000);
      for (int i = 0; i < nL; ++i) qL[i] = a[i] + u(rng);
      if (sys.liftRandom(qL, rng, ws, qF) != IkStatus::kSolved) continue;
      b << qL, qF;
      if (validOnSomeChart(sys, *swapped, b, ws)) break;
    }
    InterpolationCounters c;
    const EdgeOutcome single = interpolate(sys, a, b, 1.0, s, ws, c, [](const VectorX&) {});
    reached_single += single.reached ? 1 : 0;
    std::vector<VectorX> walk{a};
    const EdgeOutcome dual =
        interpolateDual(sys, swapped.get(), a, b, 1.0, s, ws, c, [&](const VectorX& q) { walk.push_back(q); });
    reached_dual += dual.reached ? 1 : 0;
    bool used_other_chart = false;
    for (std::size_t k = 1; k < walk.size(); ++k) {
      const ConstraintResidual res = sys.residual(walk[k]);
      REQUIRE(res.position_error <= 1e-10);
      REQUIRE(res.rotation_error <= 1e-10);
      REQUIRE(validOnSomeChart(sys, *swapped, walk[k], ws));
      REQUIRE(continuousOnEitherChart(sys, walk[k - 1], walk[k], s));
      used_other_chart = used_other_chart || sys.check(walk[k], ws) != StateStatus::kValid;
    }
    if (dual.reached) REQUIRE(detail::wrappedMaxAbs(sys, walk.back(), b) <= s.reach_tolerance);
    switched += used_other_chart ? 1 : 0;
  }
  WARN("reached " << reached_single << " (one chart) vs " << reached_dual << " (two charts) of " << trials
                  << "; walks through states only the other chart validates: " << switched);
  REQUIRE(reached_dual >= reached_single);
  REQUIRE(reached_dual > reached_single);
}

TEST_CASE("spline samples near the manifold are projected onto the constraint within the shift bound") {
  const Problem p = ur5Problem("ur5_none", "T3");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  SystemWorkspace ws(sys.world(), 13);
  std::mt19937_64 rng(29);
  std::normal_distribution<double> noise(0.0, 1e-4);
  const int n = sys.dof();
  int projected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    VectorX q;
    REQUIRE(sys.randomValidState(rng, ws, q));
    Eigen::VectorXd off = q;
    for (int i = 0; i < n; ++i) off[i] += noise(rng);
    const Eigen::VectorXd before = off;
    ProjectionChart chart = ProjectionChart::kFollower;
    if (!projectOnManifold(sys, swapped.get(), off, ws, chart)) {
      REQUIRE((off - before).cwiseAbs().maxCoeff() == 0.0);  // unchanged on failure
      continue;
    }
    ++projected;
    const ConstraintResidual res = sys.residual(VectorX(off));
    REQUIRE(res.position_error <= 1e-10);
    REQUIRE(res.rotation_error <= 1e-10);
    REQUIRE((off - before).cwiseAbs().maxCoeff() <= 0.02);
  }
  REQUIRE(projected >= 290);
}
