// BM_PathTightening/iiwa_shelves/<query>/budget_ms:<B>: tightenPath on the unwrapped raw planner paths of
// the query for seeds 1..10 (planned once, outside the timed loop), with a B ms time budget per call.
// B = 1000 is the converged reference (most calls end before it).
// Counters (medians over the 10 seeds): ms (time per call), length (14-D C-space length after), qtilde
// (length in the 8-D space of leader joints + follower arm angle psi, the IK-GCS measure, when the follower
// is an iiwa), raw_length / raw_qtilde (the planner's path), simplify_length / simplify_qtilde (today's
// Pipeline::simplify on the same raw path, default settings), corners.
// BM_PathTightening/<platform>_<scene>_<T>/budget_ms:<B>: the same over the first 6 queries of that cell of
// robots/queries/platforms.json, planned from their leader tool poses (seed 1; queries without a plan are
// skipped, counted in `planned`).
// BM_RouteSearch/iiwa_shelves/<query>: searchRoute (default settings, arm-angle cost, on the world padded by the
// pipeline's 2 mm, as the pipeline runs it) on the same raw paths of seeds 1..10. Counters (medians): ms per
// call, qtilde (8-D length after it), raw_qtilde, improved (share of calls that replaced the path).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "bm_support.hpp"
#include "duet/engine/path_tightening.hpp"
#include "duet/engine/route_search.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/lie.hpp"

namespace {

const std::string kRobots = DUET_ROBOTS_DIR;

duet::VectorX jsonVector(const nlohmann::json& a) {
  duet::VectorX v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// IK-GCS's 8-D length (leader joints + follower arm angle), 0 where the follower has no arm angle.
double qtildeLength(const duet::BimanualSystem& sys, const std::vector<duet::VectorX>& path) {
  return std::max(0.0, duet::armAngleSpaceLength(sys, path));
}

struct Case {
  std::shared_ptr<duet::Problem> problem;
  std::vector<std::vector<duet::VectorX>> raw;  // unwrapped raw paths
  std::vector<std::uint64_t> seeds;
  int attempted = 0;
};

duet::Endpoint keyEndpoint(const duet::Problem& p, const std::string& name) {
  std::ifstream in(p.setup->file);
  const duet::VectorX q = jsonVector(nlohmann::json::parse(in).at("key_configurations").at(name));
  return duet::Endpoint::configuration(q.head(7), q.tail(7));
}

void addPlan(Case& c, const duet::Endpoint& a, const duet::Endpoint& b, std::uint64_t seed) {
  duet::PlannerSettings ps;
  ps.seed = seed;
  ps.time_limit = 10.0;
  duet::RrtConnectPlanner planner(c.problem->system, ps);
  ++c.attempted;
  const auto r = planner.plan(a, b);
  if (r.status != duet::PlanStatus::kSolved) return;
  std::vector<duet::VectorX> path = r.path;
  duet::unwrapPath(*c.problem->system, path);
  c.raw.push_back(std::move(path));
  c.seeds.push_back(seed);
}

const Case& iiwaCase(const std::string& from, const std::string& to) {
  static std::map<std::string, Case> cache;
  const std::string key = from + "/" + to;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Case c;
  c.problem = std::make_shared<duet::Problem>(duet::bench::loadRobotsProblem("dual_iiwa14_shelves", "iiwa_shelves", "T1"));
  for (std::uint64_t seed = 1; seed <= 10; ++seed) addPlan(c, keyEndpoint(*c.problem, from), keyEndpoint(*c.problem, to), seed);
  return cache.emplace(key, std::move(c)).first->second;
}

const Case& platformCase(const std::string& platform, const std::string& scene_kind, const std::string& constraint) {
  static std::map<std::string, Case> cache;
  const std::string key = platform + scene_kind + constraint;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  std::ifstream in(kRobots + "/queries/platforms.json");
  const auto set = nlohmann::json::parse(in);
  Case c;
  for (const auto& cell : set.at("cells")) {
    if (cell.at("platform") != platform || cell.at("scene_kind") != scene_kind || cell.at("constraint") != constraint)
      continue;
    auto stem = [](const std::string& file) {
      const auto slash = file.find_last_of('/');
      const std::string base = file.substr(slash + 1);
      return base.substr(0, base.size() - 5);  // ".json"
    };
    c.problem = std::make_shared<duet::Problem>(duet::bench::loadRobotsProblem(
        stem(cell.at("setup").get<std::string>()), stem(cell.at("scene").get<std::string>()), constraint));
    const auto& queries = cell.at("queries");
    for (std::size_t k = 0; k < std::min<std::size_t>(6, queries.size()); ++k) {
      auto pose = [&](const char* end) {
        const auto& tool = queries[k].at(end).at("leader_tool");
        return duet::Endpoint::pose(duet::poseFromXyzRpy(jsonVector(tool.at("xyz")), jsonVector(tool.at("rpy"))));
      };
      addPlan(c, pose("start"), pose("goal"), 1);
    }
    break;
  }
  if (!c.problem) throw std::runtime_error("platforms.json has no cell " + key);
  return cache.emplace(key, std::move(c)).first->second;
}

void run(benchmark::State& state, const Case& c) {
  const duet::BimanualSystem& sys = *c.problem->system;
  const auto swapped = duet::makeRoleSwapped(sys);
  if (c.raw.empty()) {
    state.SkipWithError("no planned path");
    return;
  }
  // Today's shortcutting on the same raw paths (outside the timed loop).
  std::vector<double> raw_len, raw_qt, simp_len, simp_qt;
  for (std::size_t k = 0; k < c.raw.size(); ++k) {
    duet::PipelineSettings ps;
    ps.planner.seed = c.seeds[k];
    duet::Pipeline pipe(*c.problem, ps);
    std::vector<duet::VectorX> p = c.raw[k];
    (void)pipe.simplify(p);
    raw_len.push_back(duet::pathLength(sys, c.raw[k]));
    raw_qt.push_back(qtildeLength(sys, c.raw[k]));
    simp_len.push_back(duet::pathLength(sys, p));
    simp_qt.push_back(qtildeLength(sys, p));
  }
  duet::TighteningSettings ts;
  ts.time_limit = static_cast<double>(state.range(0)) * 1e-3;
  duet::SystemWorkspace ws(sys.world());
  std::vector<double> ms, len, qt, corners;
  for (auto _ : state) {
    ms.clear();
    len.clear();
    qt.clear();
    corners.clear();
    for (std::size_t k = 0; k < c.raw.size(); ++k) {
      state.PauseTiming();
      std::vector<duet::VectorX> p = c.raw[k];
      std::mt19937_64 rng(c.seeds[k]);
      state.ResumeTiming();
      const auto t0 = std::chrono::steady_clock::now();
      const duet::TighteningStats st = duet::tightenPath(sys, swapped.get(), p, ts, ws, rng);
      ms.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
      state.PauseTiming();
      len.push_back(st.length);
      qt.push_back(qtildeLength(sys, p));
      corners.push_back(st.corners);
      state.ResumeTiming();
    }
  }
  state.counters["planned"] = static_cast<double>(c.raw.size()) / std::max(1, c.attempted);
  state.counters["ms"] = median(ms);
  state.counters["length"] = median(len);
  state.counters["raw_length"] = median(raw_len);
  state.counters["simplify_length"] = median(simp_len);
  state.counters["corners"] = median(corners);
  if (qtildeLength(sys, c.raw.front()) > 0.0) {
    state.counters["qtilde"] = median(qt);
    state.counters["raw_qtilde"] = median(raw_qt);
    state.counters["simplify_qtilde"] = median(simp_qt);
  }
}

void runRoute(benchmark::State& state, const Case& c) {
  if (c.raw.empty()) {
    state.SkipWithError("no planned path");
    return;
  }
  const auto padded = duet::withExtraPadding(*c.problem, duet::PipelineSettings{}.route_clearance);
  const auto swapped = duet::makeRoleSwapped(*padded);
  duet::SystemWorkspace ws(padded->world());
  duet::RouteSearchSettings rs;
  rs.cost = duet::PathCost::kArmAngle;
  std::vector<double> ms, qt, raw_qt;
  double improved = 0.0;
  for (auto _ : state) {
    ms.clear();
    qt.clear();
    raw_qt.clear();
    improved = 0.0;
    for (std::size_t k = 0; k < c.raw.size(); ++k) {
      state.PauseTiming();
      std::vector<duet::VectorX> p = c.raw[k];
      std::mt19937_64 rng(c.seeds[k]);
      state.ResumeTiming();
      const auto t0 = std::chrono::steady_clock::now();
      const duet::RouteSearchStats st = duet::searchRoute(*padded, swapped.get(), p, rs, ws, rng);
      ms.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
      state.PauseTiming();
      qt.push_back(qtildeLength(*padded, p));
      raw_qt.push_back(qtildeLength(*padded, c.raw[k]));
      if (st.status == duet::RouteSearchStatus::kImproved) improved += 1.0;
      state.ResumeTiming();
    }
  }
  state.counters["ms"] = median(ms);
  state.counters["qtilde"] = median(qt);
  state.counters["raw_qtilde"] = median(raw_qt);
  state.counters["improved"] = improved / static_cast<double>(c.raw.size());
}

int registerAll() {
  const char* queries[][3] = {{"top", "middle", "top_to_middle"}, {"middle", "bottom", "middle_to_bottom"},
                              {"bottom", "top", "bottom_to_top"}};
  for (const auto& q : queries) {
    const std::string from = q[0], to = q[1];
    benchmark::RegisterBenchmark((std::string("BM_PathTightening/iiwa_shelves/") + q[2]).c_str(),
                                 [from, to](benchmark::State& st) { run(st, iiwaCase(from, to)); })
        ->ArgName("budget_ms")->Arg(25)->Arg(50)->Arg(100)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark((std::string("BM_RouteSearch/iiwa_shelves/") + q[2]).c_str(),
                                 [from, to](benchmark::State& st) { runRoute(st, iiwaCase(from, to)); })
        ->Iterations(1)->Unit(benchmark::kMillisecond);
  }
  const char* cells[][3] = {{"kinova_gen3", "sparse", "T1"}, {"kinova_gen3", "dense", "T2"}, {"ur5", "sparse", "T1"},
                            {"ur5", "dense", "T3"}};
  for (const auto& cell : cells) {
    const std::string platform = cell[0], scene = cell[1], constraint = cell[2];
    benchmark::RegisterBenchmark(("BM_PathTightening/" + platform + "_" + scene + "_" + constraint).c_str(),
                                 [platform, scene, constraint](benchmark::State& st) {
                                   run(st, platformCase(platform, scene, constraint));
                                 })
        ->ArgName("budget_ms")->Arg(50)->Arg(100)->Iterations(1)->Unit(benchmark::kMillisecond);
  }
  return 0;
}
const int kRegistered = registerAll();

}  // namespace
