#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

Problem iiwaProblem() {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/dual_iiwa14_shelves.json");
  spec.scene_file = test::robotsPath("scenes/iiwa_shelves.json");
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

Endpoint keyConfiguration(const Problem& p, const std::string& name) {
  std::ifstream in(p.setup->file);
  const auto j = nlohmann::json::parse(in);
  const auto q14 = j.at("key_configurations").at(name);
  VectorX l(7), r(7);
  for (int i = 0; i < 7; ++i) {
    l[i] = q14[static_cast<std::size_t>(i)].get<double>();
    r[i] = q14[static_cast<std::size_t>(7 + i)].get<double>();
  }
  return Endpoint::configuration(l, r);
}

void requireValidPath(const BimanualSystem& sys, const PlanResult& r, const InterpolationSettings& is) {
  REQUIRE(r.status == PlanStatus::kSolved);
  REQUIRE(!r.path.empty());
  SystemWorkspace ws(sys.world());
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    const ConstraintResidual res = sys.residual(r.path[k]);
    REQUIRE(res.position_error <= 1e-10);
    REQUIRE(res.rotation_error <= 1e-10);
    REQUIRE(sys.check(r.path[k], ws) == StateStatus::kValid);
    if (k > 0) {
      REQUIRE(detail::continuous(sys, r.path[k - 1], r.path[k], is, 1e300));
    }
  }
}

}  // namespace

TEST_CASE("planning succeeds on each iiwa shelves query for 10 of 10 seeds, with valid continuous paths") {
  const Problem p = iiwaProblem();
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  for (const auto& [from, to] : queries) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      PlannerSettings s;
      s.seed = seed;
      s.time_limit = 30.0;
      RrtConnectPlanner planner(p.system, s);
      const PlanResult r = planner.plan(keyConfiguration(p, from), keyConfiguration(p, to));
      INFO(from << " -> " << to << " seed " << seed << ": " << to_string(r.status) << " " << r.message << " iterations "
                << r.stats.iterations << " nodes " << r.stats.start_tree << "+" << r.stats.goal_tree);
      requireValidPath(*p.system, r, s.interpolation);
      WARN(from << "->" << to << " seed " << seed << " " << r.stats.time_total * 1e3 << " ms, " << r.path.size()
                << " states, length " << pathLength(*p.system, r.path));
    }
  }
}

TEST_CASE("planner statistics on one iiwa query", "[.profile]") {
  const Problem p = iiwaProblem();
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    RrtConnectPlanner planner(p.system, s);
    const PlanResult r = planner.plan(keyConfiguration(p, "top"), keyConfiguration(p, "middle"));
    const auto& st = r.stats;
    const auto& c = st.interpolation;
    WARN(to_string(r.status) << " total " << st.time_total * 1e3 << " ms: sampling " << st.time_sampling * 1e3 << " nn "
                             << st.time_nn * 1e3 << " extend " << st.time_extend * 1e3 << " connect " << st.time_connect * 1e3
                             << " endpoints " << st.time_endpoints * 1e3 << " | iters " << st.iterations << " samples "
                             << st.samples << " fail " << st.sample_failures << " box " << st.box_rejections << " nodes "
                             << st.start_tree << "+" << st.goal_tree << " | steps " << c.steps << " ik " << c.ik_calls
                             << " ikfail " << c.ik_failures << " lim " << c.limit_failures << " sing " << c.singular_failures
                             << " col " << c.collision_checks << " hit " << c.collisions << " jumps " << c.jumps);
  }
}

TEST_CASE("pipeline on the iiwa shelves", "[.profile]") {
  const Problem p = iiwaProblem();
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  for (const auto& [from, to] : queries) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      PipelineSettings s;
      s.planner.seed = seed;
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(keyConfiguration(p, from), keyConfiguration(p, to));
      WARN(from << "->" << to << " " << to_string(r.status) << " " << r.message << " plan " << r.times.plan * 1e3
                << " ms simplify " << r.times.simplify * 1e3 << " retime " << r.times.retime * 1e3 << " sample "
                << r.times.sample * 1e3 << " verify " << r.times.verify * 1e3 << " | len " << r.raw_length << " -> "
                << r.length << " shortcuts " << r.shortcuts << " duration " << r.duration << " s, residual "
                << r.max_residual_position << "/" << r.max_residual_rotation << " vel " << r.max_velocity_ratio
                << " acc " << r.max_acceleration_ratio);
    }
  }
}
