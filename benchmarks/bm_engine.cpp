// BM_Plan/iiwa_shelves/<query>: planning (RRT-Connect only) over 10 fixed seeds per iteration, with the
// median planning time and the success rate as counters. BM_Pipeline/iiwa_shelves/<query>: the whole
// pipeline (plan, shortcut, retime, 1 kHz samples, verification), same layout.
// BM_InterpolationStep/<setup>: one predictor-corrector step with its validity check.
// BM_ExecutableSample/<setup>, BM_ExecutablePositions/<setup>: sampling the executable trajectory (below).
// BM_Simplify/iiwa_shelves/<query>: the pipeline's shortcutting (Pipeline::simplify, default attempts) on the
// unwrapped raw planner path of the query (seed 1); a fresh pipeline per iteration (untimed) and no wall-time
// budget (shortcut attempts only), so every iteration makes the same attempts whatever the machine's load.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "bm_support.hpp"
#include "duet/engine/executable_trajectory.hpp"
#include "duet/engine/pipeline.hpp"

namespace {


duet::Problem load(const std::string& setup, const std::string& scene, const std::string& transform) {
  return duet::bench::loadRobotsProblem(setup, scene, transform);
}

duet::Endpoint key(const duet::Problem& p, const std::string& name) {
  std::ifstream in(p.setup->file);
  const auto q = nlohmann::json::parse(in).at("key_configurations").at(name);
  duet::VectorX l(7), r(7);
  for (int i = 0; i < 7; ++i) {
    l[i] = q[static_cast<std::size_t>(i)].get<double>();
    r[i] = q[static_cast<std::size_t>(7 + i)].get<double>();
  }
  return duet::Endpoint::configuration(l, r);
}

const duet::Problem& iiwa() {
  static const duet::Problem p = load("dual_iiwa14_shelves", "iiwa_shelves", "T1");
  return p;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void bmPlan(benchmark::State& state, const char* from, const char* to, bool pipeline) {
  const duet::Problem& p = iiwa();
  const duet::Endpoint a = key(p, from), b = key(p, to);
  std::vector<double> times, durations;
  int ok = 0, total = 0;
  for (auto _ : state) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      ++total;
      if (pipeline) {
        duet::PipelineSettings s;
        s.planner.seed = seed;
        s.planner.time_limit = 10.0;
        duet::Pipeline pipe(p, s);
        const auto r = pipe.run(a, b);
        if (r.status == duet::PipelineStatus::kVerified) {
          ++ok;
          times.push_back(r.times.total);
          durations.push_back(r.duration);
        }
      } else {
        duet::PlannerSettings s;
        s.seed = seed;
        s.time_limit = 10.0;
        duet::RrtConnectPlanner planner(p.system, s);
        const auto r = planner.plan(a, b);
        if (r.status == duet::PlanStatus::kSolved) {
          ++ok;
          times.push_back(r.stats.time_total);
        }
      }
    }
  }
  state.counters["median_ms"] = median(times) * 1e3;
  state.counters["success_rate"] = total ? static_cast<double>(ok) / total : 0.0;
  if (pipeline) state.counters["median_duration_s"] = median(durations);
}

void bmInterpolationStep(benchmark::State& state, const char* setup, const char* scene) {
  const duet::Problem p = load(setup, scene, "T1");
  const duet::BimanualSystem& sys = *p.system;
  duet::SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(3);
  // Valid states and a leader step of 0.02 rad from each.
  std::vector<duet::VectorX> states, targets;
  duet::VectorX q;
  while (states.size() < 256) {
    if (!sys.randomValidState(rng, ws, q)) throw std::runtime_error("no valid state found");
    states.push_back(q);
    duet::VectorX t = q.head(sys.leaderDof());
    for (int i = 0; i < t.size(); ++i) t[i] += std::uniform_real_distribution<double>(-0.02, 0.02)(rng);
    targets.push_back(t);
  }
  duet::InterpolationSettings is;
  duet::InterpolationCounters counters;
  duet::VectorX out;
  std::size_t k = 0;
  int valid = 0, n = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & 255;
    const auto st = duet::interpolationStep(sys, states[i], targets[i], states[i].tail(sys.followerDof()), is, ws, counters, out);
    valid += st == duet::StateStatus::kValid;
    ++n;
  }
  state.counters["valid_fraction"] = n ? static_cast<double>(valid) / n : 0.0;
}

void bmSimplify(benchmark::State& state, const char* from, const char* to) {
  const duet::Problem& p = iiwa();
  duet::PlannerSettings ps;
  ps.seed = 1;
  ps.time_limit = 10.0;
  duet::RrtConnectPlanner planner(p.system, ps);
  const auto plan = planner.plan(key(p, from), key(p, to));
  if (plan.status != duet::PlanStatus::kSolved) {
    state.SkipWithError("planning failed");
    return;
  }
  std::vector<duet::VectorX> raw = plan.path;
  duet::unwrapPath(*p.system, raw);
  const double raw_length = duet::pathLength(*p.system, raw);
  duet::PipelineSettings settings;
  settings.planner = ps;
  settings.shortcut_time_limit = std::numeric_limits<double>::infinity();
  std::vector<duet::VectorX> path;
  int shortcuts = 0;
  double length = raw_length;
  for (auto _ : state) {
    state.PauseTiming();
    duet::Pipeline pipe(p, settings);
    path = raw;
    state.ResumeTiming();
    shortcuts = pipe.simplify(path);
    benchmark::DoNotOptimize(path.data());
    state.PauseTiming();
    length = duet::pathLength(*p.system, path);
    state.ResumeTiming();
  }
  state.counters["raw_states"] = static_cast<double>(raw.size());
  state.counters["states"] = static_cast<double>(path.size());
  state.counters["shortcuts"] = shortcuts;
  state.counters["length_ratio"] = raw_length > 0.0 ? length / raw_length : 1.0;
}

// A verified trajectory of each platform: iiwa shelves bottom -> top; UR5 and Gen3 between two random valid
// states of the obstacle-free scene (the first seed whose plan verifies).
duet::ExecutableTrajectory executable(const std::string& setup) {
  if (setup == "dual_iiwa14_shelves") {
    duet::Pipeline pipe(iiwa());
    auto r = pipe.run(key(iiwa(), "bottom"), key(iiwa(), "top"));
    if (r.status != duet::PipelineStatus::kVerified) throw std::runtime_error("iiwa bottom -> top did not verify");
    return r.executable;
  }
  const duet::Problem p = load(setup, setup == "dual_ur5" ? "ur5_none" : "gen3_none", "T1");
  const duet::BimanualSystem& sys = *p.system;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    duet::SystemWorkspace ws(sys.world(), seed);
    duet::VectorX a, b, al, ar, bl, br;
    if (!sys.randomValidState(rng, ws, a) || !sys.randomValidState(rng, ws, b)) continue;
    sys.toLeftRight(a, al, ar);
    sys.toLeftRight(b, bl, br);
    duet::Pipeline pipe(p);
    auto r = pipe.run(duet::Endpoint::configuration(al, ar), duet::Endpoint::configuration(bl, br));
    if (r.status == duet::PipelineStatus::kVerified) return r.executable;
  }
  throw std::runtime_error("no verified trajectory on " + setup);
}

// BM_ExecutableSample/<setup>: one ExecutableTrajectory::sample (positions, velocities, accelerations) at times
// stepping through the whole motion at 1 kHz; BM_ExecutablePositions/<setup>: samplePositions alone.
void bmExecutable(benchmark::State& state, const char* setup, bool derivatives) {
  duet::ExecutableTrajectory traj = executable(setup);
  const int n = traj.dof(), count = traj.sampleCount(1000.0);
  Eigen::VectorXd q(n), qd(n), qdd(n);
  int k = 0;
  for (auto _ : state) {
    const double t = k / 1000.0;
    const bool ok = derivatives ? traj.sample(t, q, qd, qdd) : traj.samplePositions(t, q);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(q.data());
    if (++k == count) k = 0;
  }
}

int registerAll() {
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  const char* names[] = {"top_to_middle", "middle_to_bottom", "bottom_to_top"};
  for (int i = 0; i < 3; ++i) {
    benchmark::RegisterBenchmark((std::string("BM_Plan/iiwa_shelves/") + names[i]).c_str(), bmPlan, queries[i].first,
                                 queries[i].second, false)
        ->Iterations(1)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("BM_Pipeline/iiwa_shelves/") + names[i]).c_str(), bmPlan,
                                 queries[i].first, queries[i].second, true)
        ->Iterations(1)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("BM_Simplify/iiwa_shelves/") + names[i]).c_str(), bmSimplify,
                                 queries[i].first, queries[i].second)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_InterpolationStep/dual_iiwa14_shelves", bmInterpolationStep, "dual_iiwa14_shelves", "iiwa_shelves");
  benchmark::RegisterBenchmark("BM_InterpolationStep/dual_gen3", bmInterpolationStep, "dual_gen3", "gen3_sparse");
  benchmark::RegisterBenchmark("BM_InterpolationStep/dual_ur5", bmInterpolationStep, "dual_ur5", "ur5_sparse");
  for (const char* setup : {"dual_iiwa14_shelves", "dual_ur5", "dual_gen3"}) {
    benchmark::RegisterBenchmark((std::string("BM_ExecutableSample/") + setup).c_str(), bmExecutable, setup, true)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("BM_ExecutablePositions/") + setup).c_str(), bmExecutable, setup, false)
        ->Unit(benchmark::kMicrosecond);
  }
  return 0;
}
const int kRegistered = registerAll();

}  // namespace
