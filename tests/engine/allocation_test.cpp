// Allocation guards of the engine's hot paths (DESIGN: no heap allocation after warm-up): state checks,
// follower lifts, one interpolation step, whole constraint-aware edges in both predictor modes, and the
// pipeline's per-sample work (trajectory sampling with the follower re-solved, residual, limits, collision).
// The guards of FK, Jacobians, the IK solvers, collision checks, k-d tree queries and TOPP-RA live with their
// modules' tests (docs/errors.md lists them all).
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>

#include "alloc_counter.hpp"
#include "duet/engine/pipeline.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

struct Cell {
  const char* setup;
  const char* scene;
  const char* transform;
};
// One cell per IK situation: iiwa (analytic follower), Gen3 (numeric follower), UR5 (analytic, T2).
const Cell kCells[] = {{"dual_iiwa14_shelves", "iiwa_shelves", "T1"}, {"dual_gen3", "gen3_sparse", "T1"}, {"dual_ur5", "ur5_sparse", "T2"}};

Problem load(const Cell& c) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath(std::string("setups/") + c.setup + ".json");
  spec.scene_file = test::robotsPath(std::string("scenes/") + c.scene + ".json");
  spec.transform = c.transform;
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

std::vector<VectorX> validStates(const BimanualSystem& sys, std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  SystemWorkspace ws(sys.world());
  std::vector<VectorX> out;
  VectorX q;
  while (static_cast<int>(out.size()) < count) {
    REQUIRE(sys.randomValidState(rng, ws, q));
    out.push_back(q);
  }
  return out;
}

}  // namespace

TEST_CASE("state checks, follower lifts and random lifts allocate nothing after warm-up", "[engine][alloc]") {
  for (const Cell& c : kCells) {
    const Problem p = load(c);
    const BimanualSystem& sys = *p.system;
    const int nL = sys.leaderDof(), nF = sys.followerDof();
    const std::vector<VectorX> states = validStates(sys, 11, 30);
    SystemWorkspace ws(sys.world(), 3);
    std::mt19937_64 rng(5);
    VectorX q_F(nF), q_L(nL);
    // warm-up: every call once
    (void)sys.check(states[0], ws);
    (void)sys.checkExternal(states[0], ws);
    (void)sys.lift(states[0].head(nL), states[0].tail(nF), ws, q_F);
    (void)sys.liftRandom(states[0].head(nL), rng, ws, q_F);
    int valid = 0, lifted = 0, random_lifted = 0;
    double residual = 0.0;
    test::AllocationScope scope;
    for (const VectorX& q : states) {
      valid += sys.check(q, ws) == StateStatus::kValid ? 1 : 0;
      valid += sys.checkExternal(q, ws) == StateStatus::kValid ? 1 : 0;
      q_L = q.head(nL);
      q_L.array() += 1e-3;
      lifted += sys.lift(q_L, q.tail(nF), ws, q_F) == IkStatus::kSolved ? 1 : 0;
      random_lifted += sys.liftRandom(q.head(nL), rng, ws, q_F) == IkStatus::kSolved ? 1 : 0;
      residual = std::max(residual, sys.residual(q).position_error);
      (void)sys.followerSigmaMin(q.tail(nF), ws);
      (void)sys.inReachabilityBox(q.head(nL));
    }
    const std::size_t allocations = scope.allocations();
    INFO(c.setup);
    CHECK(allocations == 0);
    CHECK(valid == 60);          // the guard covered the full check, collision included
    CHECK(lifted >= 25);         // and real IK solves
    CHECK(random_lifted >= 5);  // numeric followers: a short-budget solve from a random seed often fails
    CHECK(residual <= 1e-10);
  }
}

TEST_CASE("an interpolation step and whole constraint-aware edges allocate nothing after warm-up in both predictor modes",
          "[engine][alloc]") {
  for (const Cell& c : kCells) {
    const Problem p = load(c);
    const BimanualSystem& sys = *p.system;
    const int nL = sys.leaderDof(), nF = sys.followerDof();
    const std::vector<VectorX> states = validStates(sys, 12, 21);
    for (const PredictorMode mode : {PredictorMode::kJoint, PredictorMode::kCartesian}) {
      InterpolationSettings is;
      is.mode = mode;
      SystemWorkspace ws(sys.world(), 4);
      InterpolationCounters counters;
      int emitted = 0;
      VectorX last(sys.dof()), out(sys.dof()), q_L(nL);
      const auto emit = [&](const VectorX& q) {
        last = q;
        ++emitted;
      };
      (void)interpolate(sys, states[0], states[1], 1.0, is, ws, counters, emit);  // warm-up
      (void)interpolationStep(sys, states[0], states[0].head(nL), states[0].tail(nF), is, ws, counters, out);
      emitted = 0;
      int steps_valid = 0;
      test::AllocationScope scope;
      for (std::size_t k = 1; k + 1 < states.size(); ++k) {
        const EdgeOutcome full = interpolate(sys, states[k], states[k + 1], 1.0, is, ws, counters, emit);
        const EdgeOutcome part = interpolate(sys, states[k], states[k + 1], 0.3, is, ws, counters, emit);
        steps_valid += full.steps_valid + part.steps_valid;
        q_L = states[k].head(nL);
        q_L.array() += 0.01;
        steps_valid += interpolationStep(sys, states[k], q_L, states[k].tail(nF), is, ws, counters, out) ==
                               StateStatus::kValid ? 1 : 0;
      }
      const std::size_t allocations = scope.allocations();
      INFO(c.setup << " " << to_string(mode));
      CHECK(allocations == 0);
      CHECK(emitted > 0);
      CHECK(steps_valid >= emitted);
      CHECK(counters.collision_checks > 0);
    }
  }
}

TEST_CASE("sampling a retimed path with the follower re-solved and checked at every sample allocates nothing",
          "[engine][alloc]") {
  const Problem p = load(kCells[0]);
  const BimanualSystem& sys = *p.system;
  const int n = sys.dof(), nL = sys.leaderDof(), nF = sys.followerDof();
  std::ifstream in(p.setup->file);
  const auto keys = nlohmann::json::parse(in).at("key_configurations");
  const auto endpoint = [&](const char* name) {
    VectorX l(7), r(7);
    for (int i = 0; i < 7; ++i) {
      l[i] = keys.at(name)[static_cast<std::size_t>(i)].get<double>();
      r[i] = keys.at(name)[static_cast<std::size_t>(7 + i)].get<double>();
    }
    return Endpoint::configuration(l, r);
  };
  // The pipeline's processed path (shortcut, discontinuities corrected), as retimeAndVerify gets it.
  PipelineSettings ps;
  ps.planner.time_limit = 30.0 * test::kTimeScale;
  Pipeline pipe(p, ps);
  const PipelineResult run = pipe.run(endpoint("top"), endpoint("middle"));
  REQUIRE(run.status == PipelineStatus::kVerified);
  Eigen::MatrixXd W(n, static_cast<Eigen::Index>(run.path.size()));
  for (std::size_t k = 0; k < run.path.size(); ++k) W.col(static_cast<Eigen::Index>(k)) = run.path[k];
  PathSpline spline;
  REQUIRE(spline.build(W) == PathStatus::kOk);
  ToppraWorkspace tws;
  const Toppra toppra(RetimingLimits{sys.velocityLimits(), sys.accelerationLimits()});
  const ToppraResult res = toppra.retime(spline, tws);
  REQUIRE(res.status == ToppraStatus::kOk);
  Trajectory traj;
  REQUIRE(traj.assign(spline, res) == TrajectoryStatus::kOk);
  const double rate = 1000.0;
  const int count = traj.sampleCount(rate);
  std::vector<double> t(static_cast<std::size_t>(count));
  Eigen::MatrixXd q(n, count), qd(n, count), qdd(n, count);
  SystemWorkspace ws(sys.world(), 9);
  VectorX q_F(nF);
  REQUIRE(traj.sampleAtRate(t, q, qd, qdd, rate) == TrajectoryStatus::kOk);  // warm-up
  const auto swapped = makeRoleSwapped(sys);  // the planner's paths run on both charts
  (void)sys.lift(q.col(0).head(nL), q.col(0).tail(nF), ws, q_F);
  int solved = 0, collision_free = 0, checked = 0;
  double residual = 0.0;
  test::AllocationScope scope;
  // The pipeline's per-sample work (Pipeline::retimeSpline): sample on the grid, put the sample back on the
  // constraint (projectOnManifold on either chart), then residual, position limits and (every 10th sample) a
  // clearance test at a distance (the acceptance's).
  CHECK(traj.sampleOnGrid(t, q, qd, qdd, rate) == TrajectoryStatus::kOk);
  ProjectionChart chart = ProjectionChart::kFollower;
  for (int k = 0; k < count; ++k) {
    if (projectOnManifold(sys, swapped.get(), q.col(k), ws, chart, 0.02, kExecutedSingularMargin)) ++solved;
    const VectorX state = q.col(k);
    residual = std::max(residual, sys.residual(state).position_error);
    (void)sys.leaderModel().withinLimits(state.head(nL), 1e-9);
    if (k % 10 == 0) {
      ++checked;
      sys.toLeftRight(state, ws.q_left, ws.q_right);
      collision_free += sys.world().isValid(ws.q_left, ws.q_right, ws.collision) ? 1 : 0;
      (void)sys.world().isClear(ws.q_left, ws.q_right, ws.collision, 1e-3, 5e-4);
    }
  }
  const std::size_t allocations = scope.allocations();
  CHECK(allocations == 0);
  CHECK(count > 100);
  CHECK(solved == count);
  CHECK(residual <= 1e-10);
  CHECK(checked > 10);
  CHECK(collision_free > 0);
}
