// A minimal controller-side use of an installed duet: load a shipped setup from the package's robots
// directory (duet_ROBOTS_DIR, compiled in by CMakeLists.txt), plan a motion from a configuration to a pose, and
// run the controller's loops on the executable trajectory at 1 kHz and at 250 Hz: no allocation in the loop,
// every sample on the constraint, the velocities and accelerations those of the positions (within 1e-6 of the
// limits). Prints the per-sample times.
#include <duet/engine/executable_trajectory.hpp>
#include <duet/engine/pipeline.hpp>
#include <duet/engine/problem.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <new>
#include <random>
#include <utility>
#include <vector>

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

// One controller loop at rate_hz over the whole motion. Returns false on a failed check.
bool controlLoop(duet::ExecutableTrajectory& traj, double rate_hz) {
  const duet::BimanualSystem& sys = traj.system();
  const int n = traj.dof();
  const int count = traj.sampleCount(rate_hz);
  Eigen::VectorXd q(n), qd(n), qdd(n), q_prev(n), v(n);
  std::vector<double> ns(static_cast<std::size_t>(count));
  double worst_residual = 0.0, worst_velocity = 0.0;
  long allocations = 0;
  for (int k = 0; k < count; ++k) {
    const double t = k + 1 == count ? traj.duration() : k / rate_hz;
    const long before = g_allocations.load();
    const auto t0 = std::chrono::steady_clock::now();
    const bool sampled = traj.sample(t, q, qd, qdd);
    const auto t1 = std::chrono::steady_clock::now();
    allocations += g_allocations.load() - before;
    if (!sampled) {
      std::cerr << "duet consumer: sample at t = " << t << " failed\n";
      return false;
    }
    ns[static_cast<std::size_t>(k)] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    const duet::ConstraintResidual r = sys.residual(q);
    worst_residual = std::max({worst_residual, r.position_error, r.rotation_error});
    if (k > 0 && k + 1 < count) {  // the last step is shorter than a period
      v = (q - q_prev) * rate_hz;
      worst_velocity = std::max(worst_velocity, ((v - qd).array().abs() /
                                                 sys.velocityLimits().array()).maxCoeff());
    }
    q_prev = q;
  }
  std::sort(ns.begin(), ns.end());
  const double median = ns[ns.size() / 2], p99 = ns[std::min(ns.size() - 1, ns.size() * 99 / 100)];
  std::printf("duet consumer: %g Hz, %d samples over %.3f s: per sample median %.2f us, p99 %.2f us, max %.2f us; "
              "allocations %ld; largest residual %.2e; velocity vs one-sided differences %.2e of v_max\n",
              rate_hz, count, traj.duration(), median * 1e-3, p99 * 1e-3, ns.back() * 1e-3, allocations,
              worst_residual, worst_velocity);
  // A one-sided difference lags the velocity by half a period: |v - qd| <= a_max dt / 2 (+ the consistency).
  const double lag = (sys.accelerationLimits().array() / sys.velocityLimits().array()).maxCoeff() * 0.5 / rate_hz;
  return allocations == 0 && worst_residual <= 1e-10 && worst_velocity <= lag + 1e-2;
}

// qd and qdd against the derivatives of the positions themselves: fourth-order central differences (h = 0.2 ms)
// wherever the stencil stays inside one TOPP-RA interval (the path acceleration switches at gridpoints). Returns
// the worst |qd - q'| / v_max and |qdd - q''| / a_max.
std::pair<double, double> derivativeConsistency(duet::ExecutableTrajectory& traj, int draws) {
  const duet::BimanualSystem& sys = traj.system();
  const int n = traj.dof();
  const double h = 2e-4, lambda = traj.timeScale();
  const auto grid = traj.retimed().gridTimes();
  const auto interval = [&](double t) { return std::upper_bound(grid.begin(), grid.end(), lambda * t) - grid.begin(); };
  Eigen::VectorXd q(n), qd(n), qdd(n), scratch(n), st[5];
  for (auto& v : st) v.resize(n);
  double worst_v = 0.0, worst_a = 0.0;
  for (int i = 0; i < draws; ++i) {
    const double t = 2.0 * h + (traj.duration() - 4.0 * h) * (i + 0.5) / draws;
    if (interval(t - 2.0 * h) != interval(t + 2.0 * h)) continue;
    if (!traj.sample(t, q, qd, qdd)) return {1e9, 1e9};
    for (int k = 0; k < 5; ++k)
      if (!traj.sample(t + (k - 2) * h, st[k], scratch, scratch)) return {1e9, 1e9};
    const Eigen::VectorXd v = (st[0] - 8.0 * st[1] + 8.0 * st[3] - st[4]) / (12.0 * h);
    const Eigen::VectorXd a = (-st[0] + 16.0 * st[1] - 30.0 * st[2] + 16.0 * st[3] - st[4]) / (12.0 * h * h);
    worst_v = std::max(worst_v, ((v - qd).array().abs() / sys.velocityLimits().array()).maxCoeff());
    worst_a = std::max(worst_a, ((a - qdd).array().abs() / sys.accelerationLimits().array()).maxCoeff());
  }
  return {worst_v, worst_a};
}

}  // namespace

int main() {
  const std::string robots = CONSUMER_ROBOTS_DIR;
  duet::ProblemSpec spec;
  spec.setup_file = robots + "/setups/dual_ur5.json";
  spec.scene_file = robots + "/scenes/ur5_none.json";
  spec.transform = "T1";
  auto problem = duet::loadProblem(spec);
  if (!problem.ok()) {
    std::cerr << problem.error().describe() << "\n";
    return 1;
  }
  const duet::Problem& p = problem.value();
  const duet::BimanualSystem& sys = *p.system;
  std::cout << "duet consumer: robots " << robots << ", " << sys.dof() << " joints, leader "
            << duet::to_string(sys.leader()) << "\n";
  if (sys.dof() != 12) return 1;

  // Where the robot is (a valid state, as a controller reads it) to a tool pose.
  std::mt19937_64 rng(7);
  duet::SystemWorkspace ws(sys.world(), 7);
  duet::VectorX start, other;
  if (!sys.randomValidState(rng, ws, start) || !sys.randomValidState(rng, ws, other)) return 1;
  duet::VectorX left, right;
  sys.toLeftRight(start, left, right);
  const auto goal = duet::Endpoint::pose(sys.leaderToolPose(other.head(sys.leaderDof())));
  duet::Pipeline pipeline(p);
  duet::PipelineResult result = pipeline.run(duet::Endpoint::configuration(left, right), goal);
  if (result.status != duet::PipelineStatus::kVerified) {
    std::cerr << "duet consumer: " << duet::to_string(result.status) << ": " << result.message << "\n";
    return 1;
  }
  duet::ExecutableTrajectory& traj = result.executable;
  std::cout << "duet consumer: planned " << traj.duration() << " s, exported " << result.trajectory.size()
            << " samples at " << traj.controlRate() << " Hz\n";
  const bool ok_1k = controlLoop(traj, 1000.0);
  const bool ok_250 = controlLoop(traj, 250.0);
  const auto [dv, da] = derivativeConsistency(traj, 2000);
  std::printf("duet consumer: qd vs the positions' derivative %.2e of v_max, qdd %.2e of a_max\n", dv, da);
  return ok_1k && ok_250 && dv <= 1e-6 && da <= 1e-6 ? 0 : 1;
}
