// BM_TrajectorySample/<setup>: one sample of a planned, retimed trajectory at the control rate, as a
// controller loop takes it: Trajectory::sample at t (advancing by one control period per iteration,
// wrapping at the end) and the follower re-solved from the leader's sample by warm-started IK
// (BimanualSystem::lift seeded with the spline's follower value, as Pipeline::retimeAndVerify does).
// The trajectory comes from a real plan (Pipeline::run, fixed seeds): the iiwa shelves top -> middle query,
// and the first sparse-scene T1 query of robots/queries/platforms.json for the Gen3 and the UR5. Shortcutting
// is bounded by its attempt count only, so the trajectory does not depend on the machine's load.
// Planning, retiming and warm-up are outside the timed loop. Counters: solved_fraction (re-solves that
// converged in the timed loop), ik_evaluations (follower FK + Jacobian evaluations per re-solve, mean),
// warmup_failures (samples of one full pass whose re-solve failed), max_residual
// (worst position or rotation residual of the re-solved samples of that pass, m or rad).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "bm_support.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/kinematics/lie.hpp"

namespace {

const std::string kRobots = DUET_ROBOTS_DIR;

duet::Problem loadSetup(const std::string& setup, const std::string& scene, const std::string& transform) {
  return duet::bench::loadRobotsProblem(setup, scene, transform);
}

duet::VectorX jsonVector(const nlohmann::json& a) {
  duet::VectorX v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

// A benchmark scenario: the problem and a start-goal pair of configurations.
struct Scenario {
  duet::Problem problem;
  duet::Endpoint start, goal;
};

Scenario iiwaScenario() {
  Scenario s{loadSetup("dual_iiwa14_shelves", "iiwa_shelves", "T1"), {}, {}};
  std::ifstream in(s.problem.setup->file);
  const auto keys = nlohmann::json::parse(in).at("key_configurations");
  auto endpoint = [&](const char* name) {
    const duet::VectorX q = jsonVector(keys.at(name));
    return duet::Endpoint::configuration(q.head(7), q.tail(7));
  };
  s.start = endpoint("top");
  s.goal = endpoint("middle");
  return s;
}

// The first query of the platforms.json cell (platform, sparse scene, T1), from its recorded leader tool poses
// (the platforms benchmark's default; its recorded configurations can sit on branches with no verified plan).
Scenario platformScenario(const std::string& platform, const std::string& setup, const std::string& scene) {
  std::ifstream in(kRobots + "/queries/platforms.json");
  const auto set = nlohmann::json::parse(in);
  for (const auto& cell : set.at("cells")) {
    if (cell.at("platform") != platform || cell.at("constraint") != "T1" || cell.at("scene_kind") != "sparse") continue;
    const auto& q = cell.at("queries").at(0);
    Scenario s{loadSetup(setup, scene, "T1"), {}, {}};
    auto pose = [&](const char* key) {
      const auto& tool = q.at(key).at("leader_tool");
      return duet::Endpoint::pose(duet::poseFromXyzRpy(jsonVector(tool.at("xyz")), jsonVector(tool.at("rpy"))));
    };
    s.start = pose("start");
    s.goal = pose("goal");
    return s;
  }
  throw std::runtime_error("platforms.json has no " + platform + " sparse T1 cell");
}

// A verified pipeline result for the scenario (first of seeds 1..4 that verifies), retimed again here into a
// Trajectory exactly as the pipeline does (same spline, same TOPP-RA settings and limits).
struct Planned {
  duet::Trajectory trajectory;
  int samples = 0;
};

Planned planAndRetime(const Scenario& sc) {
  const duet::BimanualSystem& sys = *sc.problem.system;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    duet::PipelineSettings ps;
    ps.planner.seed = seed;
    ps.planner.time_limit = 10.0;
    ps.shortcut_time_limit = std::numeric_limits<double>::infinity();
    duet::Pipeline pipe(sc.problem, ps);
    const duet::PipelineResult r = pipe.run(sc.start, sc.goal);
    if (r.status != duet::PipelineStatus::kVerified || r.path.size() < 2) continue;
    Eigen::MatrixXd W(sys.dof(), static_cast<Eigen::Index>(r.path.size()));
    for (std::size_t k = 0; k < r.path.size(); ++k) W.col(static_cast<Eigen::Index>(k)) = r.path[k];
    duet::PathSpline spline;
    if (spline.build(W) != duet::PathStatus::kOk) continue;
    const duet::Toppra toppra(duet::RetimingLimits{sys.velocityLimits(), sys.accelerationLimits()}, ps.toppra);
    duet::ToppraWorkspace tws;
    const duet::ToppraResult res = toppra.retime(spline, tws);
    Planned out;
    if (res.status != duet::ToppraStatus::kOk || out.trajectory.assign(spline, res) != duet::TrajectoryStatus::kOk)
      continue;
    out.samples = r.trajectory.size();
    return out;
  }
  throw std::runtime_error("no verified plan for the benchmark scenario with seeds 1..4");
}

void bmTrajectorySample(benchmark::State& state, Scenario (*make)()) {
  Scenario sc;
  Planned planned;
  try {
    sc = make();
    planned = planAndRetime(sc);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const duet::BimanualSystem& sys = *sc.problem.system;
  const duet::Trajectory& traj = planned.trajectory;
  const int n = sys.dof(), nL = sys.leaderDof(), nF = sys.followerDof();
  duet::SystemWorkspace ws(sys.world());
  Eigen::VectorXd q(n), qd(n), qdd(n);
  duet::VectorX q_L(nL), seed_F(nF), q_F(nF);
  const double period = 1.0 / duet::kDefaultControlRate;
  const double T = traj.duration();
  // One sample: spline state at t, then the follower from the leader's sample (the pipeline's re-solve).
  auto takeSample = [&](double t) {
    traj.sample(t, q, qd, qdd);
    q_L = q.head(nL);
    seed_F = q.tail(nF);
    return sys.lift(q_L, seed_F, ws, q_F) == duet::IkStatus::kSolved;
  };
  // Warm-up: one pass over the whole trajectory; also the worst residual of the re-solved samples.
  double max_residual = 0.0;
  int failures = 0;
  duet::VectorX full(n);
  for (double t = 0.0; t <= T; t += period) {
    if (!takeSample(t)) {
      ++failures;
      continue;
    }
    full << q_L, q_F;
    const duet::ConstraintResidual res = sys.residual(full);
    max_residual = std::max({max_residual, res.position_error, res.rotation_error});
  }
  double t = 0.0;
  long solved = 0, total = 0, evaluations = 0;
  for (auto _ : state) {
    solved += takeSample(t);
    evaluations += ws.ik.iterations;
    benchmark::DoNotOptimize(q_F.data());
    ++total;
    t += period;
    if (t > T) t = 0.0;
  }
  state.counters["solved_fraction"] = total ? static_cast<double>(solved) / static_cast<double>(total) : 0.0;
  state.counters["ik_evaluations"] = total ? static_cast<double>(evaluations) / static_cast<double>(total) : 0.0;
  state.counters["warmup_failures"] = failures;
  state.counters["max_residual"] = max_residual;
  state.counters["duration_s"] = T;
  state.counters["samples"] = planned.samples;
}

int registerAll() {
  benchmark::RegisterBenchmark("BM_TrajectorySample/dual_iiwa14_shelves", bmTrajectorySample, &iiwaScenario);
  benchmark::RegisterBenchmark("BM_TrajectorySample/dual_gen3", bmTrajectorySample,
                               +[] { return platformScenario("kinova_gen3", "dual_gen3", "gen3_sparse"); });
  benchmark::RegisterBenchmark("BM_TrajectorySample/dual_ur5", bmTrajectorySample,
                               +[] { return platformScenario("ur5", "dual_ur5", "ur5_sparse"); });
  return 0;
}
const int kRegistered = registerAll();

}  // namespace
