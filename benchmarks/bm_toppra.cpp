// TOPP-RA retiming and trajectory sampling benchmarks (stable names: BM_Toppra/<dof>/<gridpoints>,
// BM_TrajectorySampleRaw/<dof>). Setup (path build, workspace reserve, warm-up) is outside the timed loop.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <tuple>

#include <Eigen/Core>

#include "bm_support.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/kinematics/lie.hpp"

#include "duet/trajectory/toppra.hpp"
#include "duet/trajectory/trajectory.hpp"

namespace {

// A random smooth path: ~30 waypoints of a random walk (steps <= 0.3 rad per joint), fixed seed.
Eigen::MatrixXd benchWaypoints(int dof, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> start(-1.5, 1.5);
  std::uniform_real_distribution<double> step(-0.3, 0.3);
  Eigen::MatrixXd w(dof, count);
  for (int j = 0; j < dof; ++j) w(j, 0) = start(rng);
  for (int k = 1; k < count; ++k) {
    for (int j = 0; j < dof; ++j) w(j, k) = w(j, k - 1) + step(rng);
  }
  return w;
}

duet::RetimingLimits benchLimits(int dof) {
  duet::RetimingLimits lim;
  lim.velocity.resize(dof);
  lim.acceleration.resize(dof);
  for (int j = 0; j < dof; ++j) {
    lim.velocity[j] = 1.5 + 0.1 * j;
    lim.acceleration[j] = 4.0 + 0.3 * j;
  }
  return lim;
}

// BM_Toppra: the default knot grid (B = the argument; the count N is larger: every knot plus at least two
// intervals per segment, reported as `gridpoints`); BM_ToppraUniform: exactly the argument's gridpoints, the
// count the peer figures (the toppra C++ library at 100 / 1000 gridpoints) are given for. The *Plain variants turn
// the hull rows off (ToppraSettings::bound_acceleration_between_gridpoints: the paper's rows, what the retimer
// solved before them). Counter vs_plain: the duration over the plain rows' unguarded one on the same grid (plain
// TOPP-RA, which exceeds the limits between gridpoints).
void runToppra(benchmark::State& state, duet::GridMode mode, bool hull = true) {
  const int dof = static_cast<int>(state.range(0));
  const int grid = static_cast<int>(state.range(1));
  duet::PathSpline path;
  if (path.build(benchWaypoints(dof, 30, 42)) != duet::PathStatus::kOk) {
    state.SkipWithError("path build failed");
    return;
  }
  duet::ToppraSettings st;
  st.num_gridpoints = grid;
  st.grid = mode;
  st.bound_acceleration_between_gridpoints = hull;
  const duet::Toppra toppra(benchLimits(dof), st);
  duet::ToppraWorkspace ws(toppra.gridpointCount(path));
  duet::ToppraSettings plain = st;
  plain.bound_acceleration_between_gridpoints = false;
  plain.guard_between_gridpoints = false;
  const double plain_duration = duet::Toppra(benchLimits(dof), plain).retime(path, ws).duration;
  double duration = toppra.retime(path, ws).duration;  // warm-up
  for (auto _ : state) {
    const duet::ToppraResult res = toppra.retime(path, ws);
    benchmark::DoNotOptimize(res.duration);
    if (res.status != duet::ToppraStatus::kOk) {
      state.SkipWithError("retime failed");
      return;
    }
    duration = res.duration;
  }
  state.counters["duration_s"] = duration;
  state.counters["vs_plain"] = duration / plain_duration;
  state.counters["gridpoints"] = toppra.gridpointCount(path);
}
void BM_Toppra(benchmark::State& state) { runToppra(state, duet::GridMode::kKnots); }
void BM_ToppraUniform(benchmark::State& state) { runToppra(state, duet::GridMode::kUniform); }
void BM_ToppraPlain(benchmark::State& state) { runToppra(state, duet::GridMode::kKnots, false); }
void BM_ToppraUniformPlain(benchmark::State& state) { runToppra(state, duet::GridMode::kUniform, false); }
BENCHMARK(BM_Toppra)->Args({14, 100})->Args({14, 1000})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ToppraUniform)->Args({14, 100})->Args({14, 1000})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ToppraPlain)->Args({14, 100})->Args({14, 1000})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ToppraUniformPlain)->Args({14, 100})->Args({14, 1000})->Unit(benchmark::kMicrosecond);

void BM_TrajectorySampleRaw(benchmark::State& state) {
  const int dof = static_cast<int>(state.range(0));
  duet::PathSpline path;
  if (path.build(benchWaypoints(dof, 30, 42)) != duet::PathStatus::kOk) {
    state.SkipWithError("path build failed");
    return;
  }
  duet::ToppraWorkspace ws;
  const auto res = duet::Toppra(benchLimits(dof)).retime(path, ws);
  duet::Trajectory traj;
  if (res.status != duet::ToppraStatus::kOk || traj.assign(path, res) != duet::TrajectoryStatus::kOk) {
    state.SkipWithError("retime failed");
    return;
  }
  // Pre-generated sample times spread over the whole trajectory.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ut(0.0, traj.duration());
  std::vector<double> times(1024);
  for (double& t : times) t = ut(rng);
  duet::VectorX q(dof), qd(dof), qdd(dof);
  std::size_t k = 0;
  for (auto _ : state) {
    traj.sample(times[k++ & 1023], q, qd, qdd);
    benchmark::DoNotOptimize(q.data());
    benchmark::DoNotOptimize(qd.data());
    benchmark::DoNotOptimize(qdd.data());
  }
}
BENCHMARK(BM_TrajectorySampleRaw)->Arg(14)->Unit(benchmark::kNanosecond);

// ---- TOPP-RA on real engine paths ----
// BM_ToppraEnginePaths/<grid>: the processed paths of real plans (Pipeline::run, seeds 1..3, shortcutting bounded
// by its attempt count only): iiwa shelves top -> middle, and the first sparse-scene T1 query of
// robots/queries/platforms.json for the Gen3 and the UR5 (from its leader tool poses). Planning is outside the
// timed loop; one iteration retimes every path with the default settings and the given grid (0 = kKnots,
// 1 = kUniform). Counters (over the paths): paths, knots_mean, gridpoints_mean, guard_vel_max / guard_acc_max
// (worst ToppraResult::guard_*_ratio, the excess between gridpoints before the uniform slow-down),
// duration_sum_s (guard on), raw_excess_max (worst sampled 1 kHz |qd|/v or |qdd|/a minus 1 with the guard off),
// over_tol_guarded (paths whose guarded 1 kHz samples exceed the pipeline's 1e-3 limit tolerance: the retimings
// the pipeline's slower retry would redo), pipeline_slowdowns (PipelineResult::slowdowns of the plans, summed).
namespace engine_paths {

const std::string kRobots = DUET_ROBOTS_DIR;

duet::VectorX jsonVector(const nlohmann::json& a) {
  duet::VectorX v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

struct Planned {
  duet::RetimingLimits limits;
  Eigen::MatrixXd waypoints;
  int slowdowns = 0;
};

void planScenario(const duet::Problem& problem, const duet::Endpoint& start, const duet::Endpoint& goal,
                  std::vector<Planned>& out) {
  const duet::BimanualSystem& sys = *problem.system;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    duet::PipelineSettings ps;
    ps.planner.seed = seed;
    ps.planner.time_limit = 10.0;
    ps.shortcut_time_limit = std::numeric_limits<double>::infinity();
    duet::Pipeline pipe(problem, ps);
    const duet::PipelineResult r = pipe.run(start, goal);
    if (r.path.size() < 2) continue;
    Planned p;
    p.limits = duet::RetimingLimits{sys.velocityLimits(), sys.accelerationLimits()};
    p.waypoints.resize(sys.dof(), static_cast<Eigen::Index>(r.path.size()));
    for (std::size_t k = 0; k < r.path.size(); ++k) p.waypoints.col(static_cast<Eigen::Index>(k)) = r.path[k];
    p.slowdowns = r.slowdowns;
    out.push_back(std::move(p));
  }
}

const std::vector<Planned>& enginePaths() {
  static const std::vector<Planned> paths = [] {
    std::vector<Planned> out;
    {
      const duet::Problem p = duet::bench::loadRobotsProblem("dual_iiwa14_shelves", "iiwa_shelves", "T1");
      std::ifstream in(p.setup->file);
      const auto keys = nlohmann::json::parse(in).at("key_configurations");
      auto endpoint = [&](const char* name) {
        const duet::VectorX q = jsonVector(keys.at(name));
        return duet::Endpoint::configuration(q.head(7), q.tail(7));
      };
      planScenario(p, endpoint("top"), endpoint("middle"), out);
    }
    std::ifstream in(kRobots + "/queries/platforms.json");
    const auto set = nlohmann::json::parse(in);
    for (const auto& [platform, setup, scene] :
         {std::tuple<std::string, std::string, std::string>{"kinova_gen3", "dual_gen3", "gen3_sparse"},
          std::tuple<std::string, std::string, std::string>{"ur5", "dual_ur5", "ur5_sparse"}}) {
      for (const auto& cell : set.at("cells")) {
        if (cell.at("platform") != platform || cell.at("constraint") != "T1" || cell.at("scene_kind") != "sparse")
          continue;
        const duet::Problem p = duet::bench::loadRobotsProblem(setup, scene, "T1");
        const auto& q = cell.at("queries").at(0);
        auto pose = [&](const char* key) {
          const auto& tool = q.at(key).at("leader_tool");
          return duet::Endpoint::pose(duet::poseFromXyzRpy(jsonVector(tool.at("xyz")), jsonVector(tool.at("rpy"))));
        };
        planScenario(p, pose("start"), pose("goal"), out);
        break;
      }
    }
    return out;
  }();
  return paths;
}

}  // namespace engine_paths

void BM_ToppraEnginePaths(benchmark::State& state) {
  const auto grid = state.range(0) == 0 ? duet::GridMode::kKnots : duet::GridMode::kUniform;
  std::vector<engine_paths::Planned> planned;
  try {
    planned = engine_paths::enginePaths();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  if (planned.empty()) {
    state.SkipWithError("no plan");
    return;
  }
  std::vector<duet::PathSpline> splines(planned.size());
  for (std::size_t k = 0; k < planned.size(); ++k) {
    if (splines[k].build(planned[k].waypoints) != duet::PathStatus::kOk) {
      state.SkipWithError("path build failed");
      return;
    }
  }
  duet::ToppraSettings st;
  st.grid = grid;
  duet::ToppraSettings raw = st;
  raw.guard_between_gridpoints = false;
  duet::ToppraWorkspace ws(16001);
  double guard_vel = 0.0, guard_acc = 0.0, duration = 0.0, raw_excess = 0.0, knots = 0.0, gridpoints = 0.0;
  int over_tol = 0, slowdowns = 0;
  for (std::size_t k = 0; k < planned.size(); ++k) {
    const duet::Toppra toppra(planned[k].limits, st);
    const duet::ToppraResult res = toppra.retime(splines[k], ws);
    if (res.status != duet::ToppraStatus::kOk) {
      state.SkipWithError("retime failed");
      return;
    }
    guard_vel = std::max(guard_vel, res.guard_velocity_ratio);
    guard_acc = std::max(guard_acc, res.guard_acceleration_ratio);
    duration += res.duration;
    knots += static_cast<double>(splines[k].knots().size());
    gridpoints += res.num_gridpoints;
    slowdowns += planned[k].slowdowns;
    for (const bool guarded : {true, false}) {
      const duet::ToppraResult rr = duet::Toppra(planned[k].limits, guarded ? st : raw).retime(splines[k], ws);
      duet::Trajectory traj;
      if (rr.status != duet::ToppraStatus::kOk || traj.assign(splines[k], rr) != duet::TrajectoryStatus::kOk) {
        state.SkipWithError("retime failed");
        return;
      }
      const int count = traj.sampleCount(1000.0);
      std::vector<double> t(static_cast<std::size_t>(count));
      Eigen::MatrixXd q(traj.dof(), count), qd(traj.dof(), count), qdd(traj.dof(), count);
      if (traj.sampleAtRate(t, q, qd, qdd, 1000.0) != duet::TrajectoryStatus::kOk) {
        state.SkipWithError("sampling failed");
        return;
      }
      const auto rep = duet::checkSampledLimits(t, qd, qdd, planned[k].limits, 1e-3);
      if (guarded) {
        if (rep.status != duet::LimitCheckStatus::kOk) ++over_tol;
      } else {
        raw_excess = std::max({raw_excess, rep.max_velocity_ratio - 1.0, rep.max_acceleration_ratio - 1.0});
      }
    }
  }
  for (auto _ : state) {
    for (std::size_t k = 0; k < planned.size(); ++k) {
      const duet::ToppraResult res = duet::Toppra(planned[k].limits, st).retime(splines[k], ws);
      benchmark::DoNotOptimize(res.duration);
    }
  }
  const auto count = static_cast<double>(planned.size());
  state.counters["paths"] = count;
  state.counters["knots_mean"] = knots / count;
  state.counters["gridpoints_mean"] = gridpoints / count;
  state.counters["guard_vel_max"] = guard_vel;
  state.counters["guard_acc_max"] = guard_acc;
  state.counters["duration_sum_s"] = duration;
  state.counters["raw_excess_max"] = raw_excess;
  state.counters["over_tol_guarded"] = over_tol;
  state.counters["pipeline_slowdowns"] = slowdowns;
}
BENCHMARK(BM_ToppraEnginePaths)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
