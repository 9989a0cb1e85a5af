// Reliability timings of the planner (issue 9, docs/errors.md "Cancellation and time limits"), both on an
// unsolvable query (tests/data/bad/unsolvable_two_windows.json: two UR5 with the T3 bar through window A of a
// wall at the start and through window B at the goal), so that every plan runs until it is stopped:
// BM_CancelLatency/ur5_two_windows: RrtConnectPlanner::plan(start pose, goal pose) in this thread, the cancel
//   flag set from another thread 20-80 ms after the call (varied per run); latency = time from the store to
//   the return. Counters (ms): median, p90, max over the runs; cancelled = runs that returned kCancelled.
// BM_TimeLimit/ur5_two_windows/<limit ms>: plans with that time limit; overshoot = wall time of plan() /
//   limit. Counters: overshoot median, max; timeouts = runs that returned kTimeout; endpoints_ms = median time
//   spent building the start/goal sets (inside the limit).
// Each benchmark runs once (Iterations(1)); its runs use seeds 1..N.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "duet/engine/planner.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/lie.hpp"

namespace {

using Clock = std::chrono::steady_clock;
const std::string kRobots = DUET_ROBOTS_DIR;
const std::string kBadData = kRobots + "/../tests/data/bad/";

struct Unsolvable {
  duet::Problem problem;
  duet::Endpoint start, goal;
};

const Unsolvable& unsolvable() {
  static const Unsolvable u = [] {
    std::ifstream in(kBadData + "unsolvable_two_windows.json");
    if (!in) throw std::runtime_error("missing " + kBadData + "unsolvable_two_windows.json");
    const auto q = nlohmann::json::parse(in);
    const auto pose = [&](const char* key) {
      const auto& p = q.at(key).at("pose");
      const auto v3 = [&](const char* k) {
        return Eigen::Vector3d(p.at(k)[0].get<double>(), p.at(k)[1].get<double>(), p.at(k)[2].get<double>());
      };
      return duet::Endpoint::pose(duet::poseFromXyzRpy(v3("xyz"), v3("rpy")));
    };
    duet::ProblemSpec spec;
    spec.setup_file = kRobots + "/setups/dual_ur5.json";
    spec.scene_file = kBadData + q.at("scene").get<std::string>();
    spec.transform = q.at("constraint").get<std::string>();
    auto p = duet::loadProblem(spec);
    if (!p.ok()) throw std::runtime_error(p.error().describe());
    return Unsolvable{std::move(p).value(), pose("start"), pose("goal")};
  }();
  return u;
}

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

void bmCancelLatency(benchmark::State& state) {
  const Unsolvable& u = unsolvable();
  const int runs = static_cast<int>(state.range(0));
  std::vector<double> latency;
  int cancelled = 0;
  for (auto _ : state) {
    latency.clear();
    cancelled = 0;
    for (int k = 0; k < runs; ++k) {
      std::atomic<bool> cancel{false};
      duet::PlannerSettings s;
      s.seed = static_cast<std::uint64_t>(k + 1);
      s.time_limit = 60.0;
      s.cancel = &cancel;
      duet::RrtConnectPlanner planner(u.problem.system, s);
      Clock::time_point t_set;
      const auto delay = std::chrono::milliseconds(20 + (k * 37) % 61);
      std::thread stopper([&] {
        std::this_thread::sleep_for(delay);
        t_set = Clock::now();
        cancel.store(true);
      });
      const duet::PlanResult r = planner.plan(u.start, u.goal);
      const Clock::time_point t_ret = Clock::now();
      stopper.join();
      if (r.status == duet::PlanStatus::kCancelled) ++cancelled;
      latency.push_back(ms(t_ret - t_set));
    }
  }
  state.counters["runs"] = runs;
  state.counters["cancelled"] = cancelled;
  state.counters["median_ms"] = quantile(latency, 0.5);
  state.counters["p90_ms"] = quantile(latency, 0.9);
  state.counters["max_ms"] = quantile(latency, 1.0);
}

void bmTimeLimit(benchmark::State& state) {
  const Unsolvable& u = unsolvable();
  const double limit = static_cast<double>(state.range(0)) * 1e-3;
  const int runs = static_cast<int>(state.range(1));
  std::vector<double> overshoot, endpoints;
  int timeouts = 0;
  for (auto _ : state) {
    overshoot.clear();
    endpoints.clear();
    timeouts = 0;
    for (int k = 0; k < runs; ++k) {
      duet::PlannerSettings s;
      s.seed = static_cast<std::uint64_t>(k + 1);
      s.time_limit = limit;
      duet::RrtConnectPlanner planner(u.problem.system, s);
      const Clock::time_point t0 = Clock::now();
      const duet::PlanResult r = planner.plan(u.start, u.goal);
      const double elapsed = ms(Clock::now() - t0) * 1e-3;
      if (r.status == duet::PlanStatus::kTimeout) ++timeouts;
      overshoot.push_back(elapsed / limit);
      endpoints.push_back(r.stats.time_endpoints * 1e3);
    }
  }
  state.counters["runs"] = runs;
  state.counters["timeouts"] = timeouts;
  state.counters["overshoot_median"] = quantile(overshoot, 0.5);
  state.counters["overshoot_max"] = quantile(overshoot, 1.0);
  state.counters["endpoints_ms"] = quantile(endpoints, 0.5);
}

int registerAll() {
  benchmark::RegisterBenchmark("BM_CancelLatency/ur5_two_windows", bmCancelLatency)
      ->Args({25})->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
  for (const auto& [limit_ms, runs] : {std::pair<int, int>{50, 20}, {200, 20}, {1000, 10}})
    benchmark::RegisterBenchmark(("BM_TimeLimit/ur5_two_windows/" + std::to_string(limit_ms)).c_str(), bmTimeLimit)
        ->Args({limit_ms, runs})->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
  return 0;
}
const int kRegistered = registerAll();

}  // namespace
