#pragma once
// Fixtures shared by the engine tests: problems from robots/, the iiwa shelves key configurations, raw planner
// paths, and the invariants every processed path must keep.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "duet/engine/interpolation.hpp"
#include "duet/engine/planner.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/lie.hpp"
#include "test_paths.hpp"

namespace duet::test {

// The problem of robots/setups/<setup>.json in robots/scenes/<scene>.json with the setup's named transform.
inline Problem loadSetup(const std::string& setup, const std::string& scene, const std::string& transform = "T1") {
  ProblemSpec spec;
  spec.setup_file = robotsPath("setups/" + setup + ".json");
  spec.scene_file = robotsPath("scenes/" + scene + ".json");
  spec.transform = transform;
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

// A key configuration of the setup file (iiwa shelves: "top", "middle", "bottom").
inline Endpoint keyConfiguration(const Problem& p, const std::string& name) {
  std::ifstream in(p.setup->file);
  const auto q14 = nlohmann::json::parse(in).at("key_configurations").at(name);
  VectorX l(7), r(7);
  for (int i = 0; i < 7; ++i) {
    l[i] = q14[static_cast<std::size_t>(i)].get<double>();
    r[i] = q14[static_cast<std::size_t>(7 + i)].get<double>();
  }
  return Endpoint::configuration(l, r);
}

inline VectorX jsonVector(const nlohmann::json& a) {
  VectorX v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

// Raw planner paths (unwrapped, as the pipeline hands them over) on one setup: the iiwa shelves key queries,
// or the first pose queries of the platform's sparse T1 cell of robots/queries/platforms.json (queries
// without a plan within the limit are skipped).
inline std::vector<std::vector<VectorX>> rawPaths(const Problem& p, const char* platform, int count, std::uint64_t seed) {
  const BimanualSystem& sys = *p.system;
  std::vector<std::pair<Endpoint, Endpoint>> queries;
  if (!platform) {
    const char* keys[][2] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
    for (const auto& k : keys) queries.emplace_back(keyConfiguration(p, k[0]), keyConfiguration(p, k[1]));
  } else {
    std::ifstream in(robotsPath("queries/platforms.json"));
    const auto set = nlohmann::json::parse(in);
    for (const auto& cell : set.at("cells")) {
      if (cell.at("platform") != platform || cell.at("scene_kind") != "sparse" || cell.at("constraint") != "T1") continue;
      for (std::size_t k = 0; k < 6; ++k) {
        const auto& q = cell.at("queries").at(k);
        auto pose = [&](const char* end) {
          const auto& tool = q.at(end).at("leader_tool");
          return Endpoint::pose(poseFromXyzRpy(jsonVector(tool.at("xyz")), jsonVector(tool.at("rpy"))));
        };
        queries.emplace_back(pose("start"), pose("goal"));
      }
    }
  }
  std::vector<std::vector<VectorX>> out;
  for (std::size_t k = 0; k < queries.size() && static_cast<int>(out.size()) < count; ++k) {
    PlannerSettings ps;
    ps.seed = seed + k;
    ps.time_limit = 1.0 * kTimeScale;
    RrtConnectPlanner planner(p.system, ps);
    PlanResult r = planner.plan(queries[k].first, queries[k].second);
    if (r.status != PlanStatus::kSolved || r.path.size() < 3) continue;
    unwrapPath(sys, r.path);
    out.push_back(std::move(r.path));
  }
  return out;
}

// Every invariant the pipeline relies on, at every state of `path`.
inline void requireInvariants(const BimanualSystem& sys, const BimanualSystem& swapped, const std::vector<VectorX>& before,
                       const std::vector<VectorX>& path, const InterpolationSettings& is) {
  SystemWorkspace ws(sys.world());
  REQUIRE(path.size() >= 2);
  REQUIRE((path.front().array() == before.front().array()).all());
  REQUIRE((path.back().array() == before.back().array()).all());
  VectorX sw;
  for (std::size_t k = 0; k < path.size(); ++k) {
    INFO("state " << k << " of " << path.size());
    const ConstraintResidual res = sys.residual(path[k]);
    REQUIRE(res.position_error <= 1e-10);
    REQUIRE(res.rotation_error <= 1e-10);
    swapRoles(sys, path[k], sw);
    REQUIRE((sys.check(path[k], ws) == StateStatus::kValid || swapped.check(sw, ws) == StateStatus::kValid));
    if (k > 0) {
      REQUIRE(continuousOnEitherChart(sys, path[k - 1], path[k], is));
      // continuous joints stay unwrapped along the path
      for (int i = 0; i < sys.dof(); ++i)
        if (sys.wraps(i)) REQUIRE(std::abs(path[k][i] - path[k - 1][i]) < M_PI);
    }
  }
}

}  // namespace duet::test
