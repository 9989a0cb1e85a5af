// TOPP-RA retiming and trajectory sampling benchmarks (stable names: BM_Toppra/<dof>/<gridpoints>,
// BM_TrajectorySampleRaw/<dof>). Setup (path build, workspace reserve, warm-up) is outside the timed loop.
#include <benchmark/benchmark.h>

#include <random>

#include <Eigen/Core>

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

void BM_Toppra(benchmark::State& state) {
  const int dof = static_cast<int>(state.range(0));
  const int grid = static_cast<int>(state.range(1));
  duet::PathSpline path;
  if (path.build(benchWaypoints(dof, 30, 42)) != duet::PathStatus::kOk) {
    state.SkipWithError("path build failed");
    return;
  }
  duet::ToppraSettings st;
  st.num_gridpoints = grid;
  const duet::Toppra toppra(benchLimits(dof), st);
  duet::ToppraWorkspace ws(grid);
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
}
BENCHMARK(BM_Toppra)->Args({14, 100})->Args({14, 1000})->Unit(benchmark::kMicrosecond);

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

}  // namespace
