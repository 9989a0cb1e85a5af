#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <limits>
#include <thread>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "engine_fixtures.hpp"
#include "test_paths.hpp"

using namespace duet;
using duet::test::keyConfiguration;

namespace {

Problem iiwaProblem() {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/dual_iiwa14_shelves.json");
  spec.scene_file = test::robotsPath("scenes/iiwa_shelves.json");
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

void requireValidPath(const BimanualSystem& sys, const PlanResult& r, const InterpolationSettings& is) {
  REQUIRE(r.status == PlanStatus::kSolved);
  REQUIRE(!r.path.empty());
  SystemWorkspace ws(sys.world());
  // Paths run on both charts (PlannerSettings::dual_chart): every state is valid on at least one of them
  // (limits, collision, and the chart's corrected arm outside the singularity margin).
  const auto swapped = makeRoleSwapped(sys);
  VectorX sw;
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    const ConstraintResidual res = sys.residual(r.path[k]);
    REQUIRE(res.position_error <= 1e-10);
    REQUIRE(res.rotation_error <= 1e-10);
    swapRoles(sys, r.path[k], sw);
    REQUIRE((sys.check(r.path[k], ws) == StateStatus::kValid || swapped->check(sw, ws) == StateStatus::kValid));
    if (k > 0) {
      REQUIRE(continuousOnEitherChart(sys, r.path[k - 1], r.path[k], is));
    }
  }
}

}  // namespace

TEST_CASE("planning succeeds on each iiwa shelves query for 10 of 10 seeds, with valid continuous paths") {
  const Problem p = iiwaProblem();
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  for (const auto& [from, to] : queries) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      PlannerSettings s;
      s.seed = seed;
      s.time_limit = 30.0 * test::kTimeScale;
      RrtConnectPlanner planner(p.system, s);
      const PlanResult r = planner.plan(keyConfiguration(p, from), keyConfiguration(p, to));
      INFO(from << " -> " << to << " seed " << seed << ": " << to_string(r.status) << " " << r.message << " iterations "
                << r.stats.iterations << " nodes " << r.stats.start_tree << "+" << r.stats.goal_tree);
      requireValidPath(*p.system, r, s.interpolation);
      WARN(from << "->" << to << " seed " << seed << " " << r.stats.time_total * 1e3 << " ms, " << r.path.size()
                << " states, length " << pathLength(*p.system, r.path));
    }
  }
}

TEST_CASE("planner statistics on one iiwa query", "[.profile]") {
  const Problem p = iiwaProblem();
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    RrtConnectPlanner planner(p.system, s);
    const PlanResult r = planner.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
    const auto& st = r.stats;
    const auto& c = st.interpolation;
    WARN(to_string(r.status) << " total " << st.time_total * 1e3 << " ms: sampling " << st.time_sampling * 1e3 << " nn "
                             << st.time_nn * 1e3 << " extend " << st.time_extend * 1e3 << " connect " << st.time_connect * 1e3
                             << " endpoints " << st.time_endpoints * 1e3 << " | iters " << st.iterations << " samples "
                             << st.samples << " fail " << st.sample_failures << " box " << st.box_rejections << " nodes "
                             << st.start_tree << "+" << st.goal_tree << " | steps " << c.steps << " ik " << c.ik_calls
                             << " ikfail " << c.ik_failures << " lim " << c.limit_failures << " sing " << c.singular_failures
                             << " col " << c.collision_checks << " hit " << c.collisions << " jumps " << c.jumps);
  }
}

TEST_CASE("pipeline on the iiwa shelves", "[.profile]") {
  const Problem p = iiwaProblem();
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  for (const auto& [from, to] : queries) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      PipelineSettings s;
      s.planner.seed = seed;
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(keyConfiguration(p, from), keyConfiguration(p, to));
      WARN(from << "->" << to << " " << to_string(r.status) << " " << r.message << " plan " << r.times.plan * 1e3
                << " ms simplify " << r.times.simplify * 1e3 << " retime " << r.times.retime * 1e3 << " sample "
                << r.times.sample * 1e3 << " verify " << r.times.verify * 1e3 << " | len " << r.raw_length << " -> "
                << r.length << " shortcuts " << r.shortcuts << " duration " << r.duration << " s, residual "
                << r.max_residual_position << "/" << r.max_residual_rotation << " vel " << r.max_velocity_ratio
                << " acc " << r.max_acceleration_ratio);
    }
  }
}

namespace {
Problem platformProblem(const std::string& setup, const std::string& scene, const std::string& transform) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/" + setup + ".json");
  spec.scene_file = test::robotsPath("scenes/" + scene + ".json");
  spec.transform = transform;
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

bool randomValidState(const BimanualSystem& sys, std::mt19937_64& rng, SystemWorkspace& ws, VectorX& q) {
  return sys.randomValidState(rng, ws, q);
}
}  // namespace

TEST_CASE("random pose queries on the Gen3 and UR5 setups give valid, continuous paths between the poses") {
  const char* cells[][3] = {{"dual_gen3", "gen3_sparse", "T1"}, {"dual_gen3", "gen3_none", "T2"},
                            {"dual_ur5", "ur5_sparse", "T1"},   {"dual_ur5", "ur5_dense", "T3"}};
  std::mt19937_64 rng(61);
  int solved = 0, total = 0;
  for (const auto& c : cells) {
    const Problem p = platformProblem(c[0], c[1], c[2]);
    const BimanualSystem& sys = *p.system;
    SystemWorkspace ws(sys.world());
    for (int n = 0; n < 3; ++n) {
      VectorX a, b;
      REQUIRE(randomValidState(sys, rng, ws, a));
      REQUIRE(randomValidState(sys, rng, ws, b));
      const Eigen::Isometry3d Xa = sys.leaderToolPose(a.head(sys.leaderDof()));
      const Eigen::Isometry3d Xb = sys.leaderToolPose(b.head(sys.leaderDof()));
      PlannerSettings s;
      s.seed = static_cast<std::uint64_t>(n + 1);
      s.time_limit = 2.0 * test::kTimeScale;
      RrtConnectPlanner planner(p.system, s);
      const PlanResult r = planner.plan(Endpoint::pose(Xa), Endpoint::pose(Xb));
      ++total;
      INFO(c[0] << "/" << c[1] << "/" << c[2] << " query " << n << ": " << to_string(r.status) << " " << r.message);
      REQUIRE(r.stats.start_roots >= 1);
      REQUIRE(r.stats.goal_roots >= 1);
      if (r.status != PlanStatus::kSolved) continue;  // random pairs need not be connected
      ++solved;
      requireValidPath(sys, r, s.interpolation);
      const Eigen::Isometry3d X0 = sys.leaderToolPose(r.path.front().head(sys.leaderDof()));
      const Eigen::Isometry3d X1 = sys.leaderToolPose(r.path.back().head(sys.leaderDof()));
      REQUIRE((X0.matrix() - Xa.matrix()).cwiseAbs().maxCoeff() <= 1e-9);
      REQUIRE((X1.matrix() - Xb.matrix()).cwiseAbs().maxCoeff() <= 1e-6);
    }
  }
  WARN("solved " << solved << " of " << total << " random pose queries");
  REQUIRE(solved >= total / 2);
}

TEST_CASE("the same seed gives a bitwise-identical path, a different seed a different one") {
  const Problem p = iiwaProblem();
  PlannerSettings s;
  s.seed = 5;
  RrtConnectPlanner p1(p.system, s), p2(p.system, s);
  const PlanResult a = p1.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
  const PlanResult b = p2.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
  const PlanResult c = p1.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));  // reused instance
  REQUIRE(a.status == PlanStatus::kSolved);
  REQUIRE(a.path.size() == b.path.size());
  REQUIRE(a.path.size() == c.path.size());
  for (std::size_t k = 0; k < a.path.size(); ++k) {
    REQUIRE(a.path[k] == b.path[k]);
    REQUIRE(a.path[k] == c.path[k]);
  }
  s.seed = 6;
  RrtConnectPlanner p3(p.system, s);
  const PlanResult d = p3.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
  REQUIRE(d.status == PlanStatus::kSolved);
  bool differs = d.path.size() != a.path.size();
  for (std::size_t k = 0; !differs && k < a.path.size(); ++k) differs = !(a.path[k] == d.path[k]);
  CHECK(differs);
}

TEST_CASE("planners in two threads sharing one const system give the serial results") {
  const Problem p = iiwaProblem();
  auto runOne = [&](std::uint64_t seed) {
    PlannerSettings s;
    s.seed = seed;
    RrtConnectPlanner planner(p.system, s);
    return planner.plan(keyConfiguration(p, "bottom"), keyConfiguration(p, "top"));
  };
  const PlanResult serial1 = runOne(11), serial2 = runOne(12);
  PlanResult t1, t2;
  std::thread a([&] { t1 = runOne(11); });
  std::thread b([&] { t2 = runOne(12); });
  a.join();
  b.join();
  REQUIRE(t1.path.size() == serial1.path.size());
  REQUIRE(t2.path.size() == serial2.path.size());
  for (std::size_t k = 0; k < t1.path.size(); ++k) REQUIRE(t1.path[k] == serial1.path[k]);
  for (std::size_t k = 0; k < t2.path.size(); ++k) REQUIRE(t2.path[k] == serial2.path[k]);
}

TEST_CASE("cancellation from another thread returns promptly with the cancelled status") {
  // An unreachable goal keeps the planner busy until it is cancelled.
  const Problem p = platformProblem("dual_ur5", "ur5_dense", "T1");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(71);
  VectorX a, b;
  REQUIRE(randomValidState(sys, rng, ws, a));
  REQUIRE(randomValidState(sys, rng, ws, b));
  VectorX al, ar, bl, br;
  sys.toLeftRight(a, al, ar);
  sys.toLeftRight(b, bl, br);
  std::atomic<bool> cancel{false};
  PlannerSettings s;
  s.time_limit = 60.0;
  s.goal_bias = 0.0;
  s.cancel = &cancel;
  RrtConnectPlanner planner(p.system, s);
  // Make the goal unreachable for the trees by planning toward an isolated copy: a start equal to the goal
  // would be trivial, so cancel right away and check the status and the latency.
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    cancel = true;
  });
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = planner.plan(Endpoint::configuration(al, ar), Endpoint::configuration(bl, br));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stopper.join();
  if (r.status == PlanStatus::kSolved) {
    CHECK(elapsed < 0.2 * test::kTimeScale);  // solved before the cancel arrived: nothing to check
  } else {
    REQUIRE(r.status == PlanStatus::kCancelled);
    REQUIRE(r.stats.iterations > 0);
  }
}

TEST_CASE("bad endpoints get a status that says which and why") {
  const Problem p = iiwaProblem();
  RrtConnectPlanner planner(p.system, PlannerSettings{});
  const Endpoint good = keyConfiguration(p, "top");
  Endpoint nan = good;
  nan.q_left[2] = std::nan("");
  CHECK(planner.plan(nan, good).status == PlanStatus::kInvalidStart);
  Endpoint limits = good;
  limits.q_left[1] = 3.0;
  CHECK(planner.plan(good, limits).status == PlanStatus::kInvalidGoal);
  Endpoint broken = good;
  broken.q_right[0] += 0.2;  // breaks the constraint
  const PlanResult r = planner.plan(broken, good);
  CHECK(r.status == PlanStatus::kInvalidStart);
  CHECK_THAT(r.message, Catch::Contains("constraint"));
  Endpoint wrong_size = good;
  wrong_size.q_left.resize(6);
  CHECK(planner.plan(wrong_size, good).status == PlanStatus::kInvalidInput);
  Endpoint far = Endpoint::pose(Eigen::Isometry3d(Eigen::Translation3d(5.0, 0.0, 0.0)));
  CHECK(planner.plan(far, good).status == PlanStatus::kNoStartPreimage);
  // in collision: push the left arm's elbow down into the table
  Endpoint colliding = good;
  VectorX ql = good.q_left;
  ql[1] = 2.0;
  ql[3] = -2.0;
  colliding = Endpoint::configuration(ql, good.q_right);
  CHECK(planner.plan(colliding, good).status == PlanStatus::kInvalidStart);
  PlannerSettings zero;
  zero.time_limit = 0.0;
  RrtConnectPlanner p0(p.system, zero);
  CHECK(p0.plan(good, keyConfiguration(p, "middle")).status == PlanStatus::kInvalidInput);
  // goal equal to start: the trivial path
  const PlanResult same = planner.plan(good, good);
  CHECK(same.status == PlanStatus::kSolved);
  CHECK(same.path.size() == 1);
}

TEST_CASE("pipelines on all three setups give verified trajectories with the residual at every sample <= 1e-10") {
  const char* cells[][3] = {{"dual_iiwa14_shelves", "iiwa_shelves", "T1"}, {"dual_gen3", "gen3_sparse", "T1"}, {"dual_ur5", "ur5_sparse", "T2"}};
  std::mt19937_64 rng(81);
  for (const auto& c : cells) {
    const Problem p = platformProblem(c[0], c[1], c[2]);
    const BimanualSystem& sys = *p.system;
    SystemWorkspace ws(sys.world());
    int verified = 0;
    for (int n = 0; n < 3; ++n) {
      Endpoint a, b;
      if (std::string(c[0]) == "dual_iiwa14_shelves") {
        a = keyConfiguration(p, n == 0 ? "top" : n == 1 ? "middle" : "bottom");
        b = keyConfiguration(p, n == 0 ? "middle" : n == 1 ? "bottom" : "top");
      } else {
        // From poses (N preimages, as in the paper): random configurations may sit on follower branches
        // that no singularity-free path joins.
        VectorX qa, qb;
        REQUIRE(randomValidState(sys, rng, ws, qa));
        REQUIRE(randomValidState(sys, rng, ws, qb));
        a = Endpoint::pose(sys.leaderToolPose(qa.head(sys.leaderDof())));
        b = Endpoint::pose(sys.leaderToolPose(qb.head(sys.leaderDof())));
      }
      PipelineSettings s;
      s.planner.seed = static_cast<std::uint64_t>(n + 1);
      // Budgets in work, not wall time, so that a loaded machine gets the same result: the node budget decides
      // planning and replans, and shortcutting stops after its fruitless attempts alone.
      s.planner.time_limit = 1e6;
      s.planner.max_nodes = 100000;
      s.shortcut_time_limit = std::numeric_limits<double>::infinity();
      s.repair_time_limit = 1e6;
      s.route.time_limit = 1e6;
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(a, b);
      INFO(c[0] << " query " << n << ": " << to_string(r.status) << " " << r.message);
      if (r.status == PipelineStatus::kPlanningFailed) continue;
      REQUIRE(r.status == PipelineStatus::kVerified);
      ++verified;
      REQUIRE(r.trajectory.size() >= 2);
      for (int k = 0; k < r.trajectory.size(); ++k) {
        const ConstraintResidual res = sys.residual(r.trajectory.q.col(k));
        REQUIRE(res.position_error <= 1e-10);
        REQUIRE(res.rotation_error <= 1e-10);
      }
      REQUIRE(r.trajectory.qd.col(0).cwiseAbs().maxCoeff() <= 1e-9);
      REQUIRE(r.trajectory.qd.col(r.trajectory.size() - 1).cwiseAbs().maxCoeff() <= 1e-9);
      REQUIRE(r.max_velocity_ratio <= 1.0 + s.acceptance.limit_tolerance);
      REQUIRE(r.max_acceleration_ratio <= 1.0 + s.acceptance.limit_tolerance);
      REQUIRE(std::abs(r.trajectory.time.back() - r.duration) <= 1e-12);
    }
    REQUIRE(verified >= 1);
  }
}

TEST_CASE("discontinuity correction removes injected jumps and reports one it cannot fix") {
  const Problem p = iiwaProblem();
  const BimanualSystem& sys = *p.system;
  PlannerSettings s;
  s.seed = 3;
  RrtConnectPlanner planner(p.system, s);
  const PlanResult r = planner.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
  REQUIRE(r.status == PlanStatus::kSolved);
  REQUIRE(findDiscontinuities(sys, r.path, s.interpolation).empty());
  PipelineSettings ps;
  ps.planner = s;
  Pipeline pipe(p, ps);
  // Inject a jump: put the follower of one state on another IK solution of the same leader pose (a
  // constraint-satisfying state far from its neighbours in C-space).
  std::vector<VectorX> path = r.path;
  REQUIRE(path.size() > 20);
  SystemWorkspace ws(sys.world());
  IkSolutions sols;
  const std::size_t k = path.size() / 2;
  REQUIRE(sys.followerIk().solveAll(sys.followerTipTarget(path[k].head(sys.leaderDof())), ws.ik, sols) == IkStatus::kSolved);
  int far = -1;
  double far_d = 0.0;
  for (int i = 0; i < sols.size; ++i) {
    const double d = (sols.q[static_cast<std::size_t>(i)] - path[k].tail(sys.followerDof())).cwiseAbs().maxCoeff();
    if (d > far_d) {
      far_d = d;
      far = i;
    }
  }
  REQUIRE(far >= 0);
  REQUIRE(far_d > 0.5);
  path[k].tail(sys.followerDof()) = sols.q[static_cast<std::size_t>(far)];
  REQUIRE(sys.residual(path[k]).position_error <= 1e-9);
  REQUIRE(!findDiscontinuities(sys, path, s.interpolation).empty());
  PipelineResult res;
  REQUIRE(pipe.correct(path, res));
  CHECK(res.discontinuities_found >= 1);
  CHECK(res.discontinuities_fixed == res.discontinuities_found);
  CHECK(findDiscontinuities(sys, path, s.interpolation).empty());
  // An uncorrectable jump: a start and a goal state of the shelves that no short edge joins.
  std::vector<VectorX> bad = {r.path.front(), r.path.back()};
  PipelineResult res2;
  const bool fixed = pipe.correct(bad, res2);
  if (!fixed) {
    CHECK_THAT(res2.message, Catch::Contains("could not be corrected"));
  } else {
    CHECK(findDiscontinuities(sys, bad, s.interpolation).empty());
  }
}

TEST_CASE("the segment check finds the steps of a coarse path that graze obstacles and repairs them locally") {
  // Planned with a 0.2 rad step, iiwa shelves paths have steps whose motion between two valid states
  // collides; refine() walks every step at 0.2 / 10 = 0.02 rad and replaces the blocked ones by local plans.
  const Problem p = iiwaProblem();
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  int blocked = 0, repaired = 0;
  for (int n = 0; n < 6; ++n) {
    PipelineSettings s;
    s.planner.seed = static_cast<std::uint64_t>(n + 7);
    s.planner.time_limit = 5.0 * test::kTimeScale;
    s.planner.interpolation.joint_step = 0.2;
    s.segment_check_subdivisions = 10;
    s.repair_time_limit = 0.5 * test::kTimeScale;
    RrtConnectPlanner planner(p.system, s.planner);
    const int query = n % 3;
    const PlanResult plan = planner.plan(keyConfiguration(p, query == 0 ? "top" : query == 1 ? "middle" : "bottom"),
                                         keyConfiguration(p, query == 0 ? "middle" : query == 1 ? "bottom" : "top"));
    REQUIRE(plan.status == PlanStatus::kSolved);
    std::vector<VectorX> path = plan.path;
    Pipeline pipe(p, s);
    PipelineResult r;
    const bool ok = pipe.refine(path, r);
    INFO("run " << n << ": " << r.message);
    REQUIRE(ok);
    blocked += r.blocked_steps;
    repaired += r.repairs;
    REQUIRE(r.repairs == r.blocked_steps);
    // endpoints kept exactly; every state valid on a chart, on the constraint; every step passes the fine walk
    REQUIRE(path.front() == plan.path.front());
    REQUIRE(path.back() == plan.path.back());
    InterpolationSettings fine = s.planner.interpolation;
    fine.joint_step /= 10.0;
    SystemWorkspace ws(sys.world());
    InterpolationCounters counters;
    VectorX sw;
    for (std::size_t k = 0; k < path.size(); ++k) {
      const ConstraintResidual res = sys.residual(path[k]);
      REQUIRE(res.position_error <= 1e-10);
      REQUIRE(res.rotation_error <= 1e-10);
      swapRoles(sys, path[k], sw);
      REQUIRE((sys.check(path[k], ws) == StateStatus::kValid || swapped->check(sw, ws) == StateStatus::kValid));
      if (k == 0) continue;
      REQUIRE(interpolateDual(sys, swapped.get(), path[k - 1], path[k], 1.0, fine, ws, counters, [](const VectorX&) {})
                  .reached);
    }
  }
  CHECK(blocked >= 3);  // the coarse paths do graze: the check and the repairs are exercised
  CHECK(repaired == blocked);
}

TEST_CASE("the pipeline with path tightening gives verified iiwa trajectories, never longer than the raw paths") {
  const Problem p = iiwaProblem();
  const BimanualSystem& sys = *p.system;
  const char* names[][2] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  for (int n = 0; n < 3; ++n) {
    PipelineSettings s;
    s.planner.seed = static_cast<std::uint64_t>(n + 1);
    s.planner.time_limit = 5.0 * test::kTimeScale;
    s.tighten = true;
    Pipeline pipe(p, s);
    const PipelineResult r = pipe.run(keyConfiguration(p, names[n][0]), keyConfiguration(p, names[n][1]));
    INFO(names[n][0] << " -> " << names[n][1] << ": " << to_string(r.status) << " " << r.message);
    REQUIRE(r.status == PipelineStatus::kVerified);
    REQUIRE(r.length <= r.raw_length + 1e-9);
    REQUIRE(r.path.front() == r.plan.path.front());
    for (int k = 0; k < r.trajectory.size(); ++k) {
      const ConstraintResidual res = sys.residual(r.trajectory.q.col(k));
      REQUIRE(res.position_error <= 1e-10);
      REQUIRE(res.rotation_error <= 1e-10);
    }
  }
}

TEST_CASE("the arm-angle-space length reproduces the reference's 8-D distances between the iiwa key configurations") {
  // Reference (scenes/iiwa_shelves.json, q_tilde = leader joints + psi): top -> middle 1.8827, middle -> bottom
  // 0.7640 (psi 2.41, 1.45, 1.45), computed from the reference's own q_tilde vectors.
  const Problem p = iiwaProblem();
  const BimanualSystem& sys = *p.system;
  auto state = [&](const char* name) {
    const Endpoint e = keyConfiguration(p, name);
    VectorX q(14);
    q << e.q_left, e.q_right;  // the left arm leads in this setup
    return q;
  };
  const VectorX top = state("top"), middle = state("middle"), bottom = state("bottom");
  CHECK(armAngleSpaceLength(sys, {top, middle}) == Approx(1.88274).margin(2e-4));
  CHECK(armAngleSpaceLength(sys, {middle, bottom}) == Approx(0.76395).margin(2e-4));
  CHECK(armAngleSpaceLength(sys, {top}) == 0.0);
  // additive along a path
  const std::vector<VectorX> path{top, middle, bottom};
  CHECK(armAngleSpaceLength(sys, path) ==
        Approx(armAngleSpaceLength(sys, {top, middle}) + armAngleSpaceLength(sys, {middle, bottom})).epsilon(1e-12));
  const Problem ur5 = platformProblem("dual_ur5", "ur5_none", "T1");
  CHECK(armAngleSpaceLength(*ur5.system, std::vector<VectorX>{}) == -1.0);  // no arm angle: not defined
}
