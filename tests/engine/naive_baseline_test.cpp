#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "duet/engine/naive_baseline.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

Problem platformProblem(const std::string& setup, const std::string& scene, const std::string& transform) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/" + setup + ".json");
  if (!scene.empty()) spec.scene_file = scene.find('/') == std::string::npos ? test::robotsPath("scenes/" + scene + ".json") : scene;
  spec.transform = transform;
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

// A copy of a shipped scene with one more sphere, in the test's temporary directory.
std::string sphereScene(const std::string& base, const Eigen::Vector3d& p, double radius) {
  const auto dir = std::filesystem::temp_directory_path() / "duet_naive_baseline_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / (base + "_ball.json");
  std::ifstream in(test::robotsPath("scenes/" + base + ".json"));
  nlohmann::json j = nlohmann::json::parse(in);
  j["obstacles"].push_back({{"name", "ball"}, {"type", "sphere"}, {"radius", radius},
                            {"pose", {{"xyz", {p.x(), p.y(), p.z()}}, {"rpy", {0.0, 0.0, 0.0}}}}});
  std::ofstream(file) << j.dump(1);
  return file.string();
}

// Every state of a solved baseline path: residual <= 1e-10, valid, continuous under the engine's bound.
void requireValidPath(const BimanualSystem& sys, const BaselineResult& r, const InterpolationSettings& is) {
  REQUIRE(r.status == BaselineStatus::kSolved);
  REQUIRE(!r.path.empty());
  REQUIRE(r.path.size() == r.stats.dense_states);
  SystemWorkspace ws(sys.world());
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    const ConstraintResidual res = sys.residual(r.path[k]);
    REQUIRE(res.position_error <= 1e-10);
    REQUIRE(res.rotation_error <= 1e-10);
    REQUIRE(sys.check(r.path[k], ws) == StateStatus::kValid);
    if (k > 0) {
      REQUIRE(detail::continuous(sys, r.path[k - 1], r.path[k], is, 1e300));
      REQUIRE(detail::wrappedMaxAbs(sys, r.path[k - 1].head(sys.leaderDof()), r.path[k].head(sys.leaderDof())) <=
              is.joint_step + 1e-12);
    }
  }
}

// The cause reported with a follower failure belongs to its status.
void requireConsistentFailure(const BaselineResult& r) {
  switch (r.status) {
    case BaselineStatus::kFollowerJump: REQUIRE(r.failure_cause == StateStatus::kJump); break;
    case BaselineStatus::kFollowerCollision: REQUIRE(r.failure_cause == StateStatus::kCollision); break;
    case BaselineStatus::kFollowerUnreachable:
      REQUIRE((r.failure_cause == StateStatus::kIkFailed || r.failure_cause == StateStatus::kJointLimits ||
               r.failure_cause == StateStatus::kSingular));
      break;
    default: REQUIRE(r.failure_index == -1); return;
  }
  REQUIRE(r.failure_index >= 1);
  REQUIRE(static_cast<std::size_t>(r.failure_index) < r.stats.dense_states);
  REQUIRE(r.path.empty());
  REQUIRE(r.message.find(std::to_string(r.failure_index)) != std::string::npos);
}

// A goal state at leader configuration q_L (its follower part taken from `any`): for any-follower goals.
VectorX goalAt(const VectorX& q_L, const VectorX& any) {
  VectorX g = any;
  g.head(q_L.size()) = q_L;
  return g;
}

}  // namespace

TEST_CASE("baseline paths on obstacle-free UR5 and Gen3 pose queries satisfy the constraint at every state") {
  const char* cells[][3] = {{"dual_ur5", "ur5_none", "T1"}, {"dual_ur5", "ur5_none", "T3"},
                            {"dual_gen3", "gen3_none", "T2"}, {"dual_gen3", "gen3_none", "T3"}};
  std::mt19937_64 rng(2024);
  int solved = 0, total = 0;
  for (const auto& c : cells) {
    const Problem p = platformProblem(c[0], c[1], c[2]);
    const BimanualSystem& sys = *p.system;
    SystemWorkspace ws(sys.world());
    for (int n = 0; n < 5; ++n) {
      VectorX a, b;
      REQUIRE(sys.randomValidState(rng, ws, a));
      REQUIRE(sys.randomValidState(rng, ws, b));
      const Eigen::Isometry3d Xa = sys.leaderToolPose(a.head(sys.leaderDof()));
      const Eigen::Isometry3d Xb = sys.leaderToolPose(b.head(sys.leaderDof()));
      PlannerSettings s;
      s.seed = static_cast<std::uint64_t>(n + 1);
      s.time_limit = 2.0 * test::kTimeScale;
      NaiveBaselinePlanner baseline(p.system, s);
      const BaselineResult r = baseline.plan(Endpoint::pose(Xa), Endpoint::pose(Xb));
      ++total;
      INFO(c[0] << "/" << c[2] << " query " << n << ": " << to_string(r.status) << " " << r.message);
      REQUIRE(r.stats.start_roots >= 1);
      REQUIRE(r.stats.goal_roots >= 1);
      // The leader path is valid for the leader alone.
      for (const VectorX& qL : r.leader_path) REQUIRE(baseline.leaderValid(qL));
      if (r.status != BaselineStatus::kSolved) {
        requireConsistentFailure(r);
        continue;
      }
      ++solved;
      requireValidPath(sys, r, s.interpolation);
      const Eigen::Isometry3d X0 = sys.leaderToolPose(r.path.front().head(sys.leaderDof()));
      const Eigen::Isometry3d X1 = sys.leaderToolPose(r.path.back().head(sys.leaderDof()));
      REQUIRE((X0.matrix() - Xa.matrix()).cwiseAbs().maxCoeff() <= 1e-9);
      REQUIRE((X1.matrix() - Xb.matrix()).cwiseAbs().maxCoeff() <= 1e-6);
      // A solved baseline path is something the normal pipeline can retime and verify.
      if (solved <= 2) {
        PipelineSettings ps;
        ps.planner = s;
        Pipeline pipe(p, ps);
        const PipelineResult pr = pipe.process(r.path);
        INFO("pipeline: " << to_string(pr.status) << " " << pr.message);
        CHECK(pr.status == PipelineStatus::kVerified);
      }
    }
  }
  WARN("baseline solved " << solved << " of " << total << " obstacle-free pose queries");
  REQUIRE(solved >= 1);
}

TEST_CASE("the baseline reports a follower that must collide, with the cause and the first colliding index") {
  const Problem free = platformProblem("dual_ur5", "ur5_none", "T3");
  const BimanualSystem& sys = *free.system;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(7);
  int constructed = 0;
  for (int attempt = 0; attempt < 40 && constructed < 3; ++attempt) {
    VectorX a;
    REQUIRE(sys.randomValidState(rng, ws, a));
    // A short leader motion on the first joint; the follower pass must succeed without obstacles.
    VectorX bL = a.head(nL);
    bL[0] += 0.3;
    NaiveBaselinePlanner clear(free.system, PlannerSettings{});
    const BaselineResult ok = clear.followLeaderPath({a.head(nL), bL}, {a}, {goalAt(bL, a)}, true);
    if (ok.status != BaselineStatus::kSolved) continue;
    // A ball on the follower's tool at the end of the motion, away from the leader's path and from the start.
    const Eigen::Vector3d p = sys.setup().arm(sys.follower()).toolPose(ok.path.back().tail(nF)).translation();
    const Problem blocked = platformProblem("dual_ur5", sphereScene("ur5_none", p, 0.03), "T3");
    NaiveBaselinePlanner baseline(blocked.system, PlannerSettings{});
    SystemWorkspace ws2(blocked.system->world());
    bool leader_clear = blocked.system->check(a, ws2) == StateStatus::kValid;
    for (const VectorX& q : ok.path) leader_clear = leader_clear && baseline.leaderValid(q.head(nL));
    if (!leader_clear) continue;
    const BaselineResult r = baseline.followLeaderPath({a.head(nL), bL}, {a}, {goalAt(bL, a)}, true);
    INFO(to_string(r.status) << " " << r.message);
    REQUIRE(r.status == BaselineStatus::kFollowerCollision);
    REQUIRE(r.failure_cause == StateStatus::kCollision);
    requireConsistentFailure(r);
    // Law: the reported index is the first state of the obstacle-free pass that collides with the ball.
    int first = -1;
    for (std::size_t k = 0; k < ok.path.size() && first < 0; ++k)
      if (blocked.system->check(ok.path[k], ws2) == StateStatus::kCollision) first = static_cast<int>(k);
    REQUIRE(r.failure_index == first);
    ++constructed;
  }
  REQUIRE(constructed >= 1);
}

TEST_CASE("the baseline reports follower jumps, unreachable followers and goal branch mismatches with their index") {
  const Problem p = platformProblem("dual_ur5", "ur5_none", "T1");
  const BimanualSystem& sys = *p.system;
  const int nL = sys.leaderDof();
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(11);
  VectorX a;
  VectorX bL;
  BaselineResult ok;
  for (int attempt = 0; attempt < 50; ++attempt) {
    REQUIRE(sys.randomValidState(rng, ws, a));
    bL = a.head(nL);
    bL[0] += 0.2;
    NaiveBaselinePlanner clear(p.system, PlannerSettings{});
    ok = clear.followLeaderPath({a.head(nL), bL}, {a}, {goalAt(bL, a)}, true);
    if (ok.status == BaselineStatus::kSolved) break;
  }
  REQUIRE(ok.status == BaselineStatus::kSolved);

  SECTION("a continuity bound that no motion meets makes the first step a jump") {
    PlannerSettings s;
    s.interpolation.jump_ratio = 0.0;
    s.interpolation.jump_floor = 1e-9;
    NaiveBaselinePlanner baseline(p.system, s);
    const BaselineResult r = baseline.followLeaderPath({a.head(nL), bL}, {a}, {goalAt(bL, a)}, true);
    REQUIRE(r.status == BaselineStatus::kFollowerJump);
    REQUIRE(r.failure_index == 1);
    requireConsistentFailure(r);
  }
  SECTION("a leader motion that carries the follower's target out of reach is unreachable where it leaves") {
    // Walk the leader's shoulder lift far: the follower target leaves the follower's workspace (or limits).
    VectorX far = a.head(nL);
    far[1] += 3.0;
    NaiveBaselinePlanner baseline(p.system, PlannerSettings{});
    const BaselineResult r = baseline.followLeaderPath({a.head(nL), far}, {a}, {goalAt(far, a)}, true);
    INFO(to_string(r.status) << " " << r.message);
    REQUIRE(r.status != BaselineStatus::kSolved);
    requireConsistentFailure(r);
    // Every state before the failure index was accepted: the same pass on the path cut just before it succeeds.
    const double frac = static_cast<double>(r.failure_index - 1) / static_cast<double>(r.stats.dense_states - 1);
    const VectorX cut = a.head(nL) + frac * (far - a.head(nL));
    if (r.failure_index > 1) {
      const BaselineResult prefix = baseline.followLeaderPath({a.head(nL), cut}, {a}, {goalAt(cut, a)}, true);
      INFO("prefix: " << to_string(prefix.status) << " " << prefix.message);
      CHECK(prefix.status == BaselineStatus::kSolved);
    }
  }
  SECTION("a goal configuration on another follower branch is a mismatch, its own branch a success") {
    // The goal: the end of the leader motion with the follower on another valid analytic branch.
    const VectorX end = ok.path.back();
    REQUIRE(sys.followerIk().solveAll(sys.followerTipTarget(bL), ws.ik, ws.solutions) == IkStatus::kSolved);
    VectorX other_goal;
    for (int i = 0; i < ws.solutions.size && other_goal.size() == 0; ++i) {
      VectorX g(sys.dof());
      g << bL, ws.solutions.q[static_cast<std::size_t>(i)];
      if (detail::wrappedMaxAbs(sys, g, end) > 0.1 && sys.check(g, ws) == StateStatus::kValid) other_goal = g;
    }
    NaiveBaselinePlanner baseline(p.system, PlannerSettings{});
    const BaselineResult same = baseline.followLeaderPath({a.head(nL), bL}, {a}, {end}, false);
    REQUIRE(same.status == BaselineStatus::kSolved);
    REQUIRE(same.path.back() == end);
    REQUIRE(other_goal.size() > 0);  // a UR5 target has up to 8 branches
    const BaselineResult r = baseline.followLeaderPath({a.head(nL), bL}, {a}, {other_goal}, false);
    REQUIRE(r.status == BaselineStatus::kGoalMismatch);
    REQUIRE(r.failure_index == static_cast<int>(r.stats.dense_states) - 1);
    REQUIRE(std::string(failureClass(r.status)) == "branch");
  }
}

TEST_CASE("the same seed gives the same baseline result, also from a reused instance") {
  const Problem p = platformProblem("dual_gen3", "gen3_sparse", "T3");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(5);
  for (int n = 0; n < 3; ++n) {
    VectorX a, b;
    REQUIRE(sys.randomValidState(rng, ws, a));
    REQUIRE(sys.randomValidState(rng, ws, b));
    const Endpoint s = Endpoint::pose(sys.leaderToolPose(a.head(sys.leaderDof())));
    const Endpoint g = Endpoint::pose(sys.leaderToolPose(b.head(sys.leaderDof())));
    PlannerSettings ps;
    ps.seed = static_cast<std::uint64_t>(10 + n);
    ps.time_limit = 5.0 * test::kTimeScale;
    NaiveBaselinePlanner b1(p.system, ps), b2(p.system, ps);
    const BaselineResult r1 = b1.plan(s, g);
    const BaselineResult r2 = b2.plan(s, g);
    const BaselineResult r3 = b1.plan(s, g);
    INFO("query " << n << ": " << to_string(r1.status) << " " << r1.message);
    if (r1.status == BaselineStatus::kTimeout) continue;  // wall-clock limits are not deterministic
    for (const BaselineResult* r : {&r2, &r3}) {
      REQUIRE(r->status == r1.status);
      REQUIRE(r->failure_index == r1.failure_index);
      REQUIRE(r->stats.iterations == r1.stats.iterations);
      REQUIRE(r->leader_path.size() == r1.leader_path.size());
      for (std::size_t k = 0; k < r1.leader_path.size(); ++k) REQUIRE(r->leader_path[k] == r1.leader_path[k]);
      REQUIRE(r->path.size() == r1.path.size());
      for (std::size_t k = 0; k < r1.path.size(); ++k) REQUIRE(r->path[k] == r1.path[k]);
    }
  }
}

TEST_CASE("bad baseline inputs get the invalid-input status and cancellation stops the leader search") {
  const Problem p = platformProblem("dual_ur5", "ur5_dense", "T1");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(3);
  VectorX a, b;
  REQUIRE(sys.randomValidState(rng, ws, a));
  REQUIRE(sys.randomValidState(rng, ws, b));
  NaiveBaselinePlanner baseline(p.system, PlannerSettings{});
  CHECK(baseline.plan({}, {b}, true).status == BaselineStatus::kInvalidInput);
  CHECK(baseline.plan({VectorX::Zero(3)}, {b}, true).status == BaselineStatus::kInvalidInput);
  CHECK(baseline.followLeaderPath({b.head(sys.leaderDof())}, {a}, {b}, true).status == BaselineStatus::kInvalidInput);
  VectorX al, ar;
  sys.toLeftRight(a, al, ar);
  al[0] = std::nan("");
  CHECK(baseline.plan(Endpoint::configuration(al, ar), Endpoint::pose(sys.leaderToolPose(b.head(sys.leaderDof())))).status ==
        BaselineStatus::kInvalidStart);
  std::atomic<bool> cancel{true};
  PlannerSettings s;
  s.cancel = &cancel;
  NaiveBaselinePlanner cancelled(p.system, s);
  const BaselineResult r = cancelled.plan({a}, {b}, true);
  REQUIRE(r.status == BaselineStatus::kCancelled);
  REQUIRE(std::string(failureClass(r.status)) == "timeout");
}
