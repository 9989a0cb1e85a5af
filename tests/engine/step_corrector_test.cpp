// The interpolation step's corrector (BimanualSystem::liftStep) and the planner's tree balancing.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <utility>

#include "duet/engine/planner.hpp"
#include "duet/engine/problem.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

Problem loadCase(const char* setup, const char* scene) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath(setup);
  spec.scene_file = test::robotsPath(scene);
  auto p = loadProblem(spec);
  if (!p.ok()) FAIL(p.error().describe());
  return std::move(p).value();
}

}  // namespace

TEST_CASE("the step corrector gives the general corrector's answer whenever that fits its budget, on all setups") {
  const std::pair<const char*, const char*> cases[] = {{"setups/dual_iiwa14_shelves.json", "scenes/iiwa_shelves.json"},
                                                       {"setups/dual_gen3.json", "scenes/gen3_none.json"},
                                                       {"setups/dual_ur5.json", "scenes/ur5_none.json"}};
  for (const auto& [setup, scene] : cases) {
    INFO(setup);
    const Problem p = loadCase(setup, scene);
    const BimanualSystem& sys = *p.system;
    const int budget = sys.settings().step_ik_evaluations;
    SystemWorkspace ws(sys.world(), 1);
    std::mt19937_64 rng(29);
    VectorX q, q_step(sys.followerDof()), q_lift(sys.followerDof());
    int one_step = 0, one_step_solved = 0, over_budget = 0, far_failed = 0, far = 0;
    for (int trial = 0; trial < 600; ++trial) {
      REQUIRE(sys.randomValidState(rng, ws, q));
      // Most trials: one interpolation step (joint_step per leader joint); every fourth: a 0.6 rad leap, which
      // often leaves the follower's workspace.
      const bool leap = trial % 4 == 3;
      VectorX q_L = q.head(sys.leaderDof());
      for (int i = 0; i < q_L.size(); ++i)
        q_L[i] += std::uniform_real_distribution<double>(-1.0, 1.0)(rng) * (leap ? 0.6 : InterpolationSettings{}.joint_step);
      const IkStatus general = sys.lift(q_L, q.tail(sys.followerDof()), ws, q_lift);
      const int general_evaluations = ws.ik.iterations;
      const IkStatus step = sys.liftStep(q_L, q.tail(sys.followerDof()), ws, q_step);
      REQUIRE(ws.ik.iterations <= budget);
      if (step == IkStatus::kSolved) {
        // the same iteration, stopped earlier at most: the same solution, bit for bit
        REQUIRE(general == IkStatus::kSolved);
        REQUIRE(q_step == q_lift);
      } else if (general == IkStatus::kSolved) {
        REQUIRE(general_evaluations > budget);  // it failed only for want of budget
        over_budget += leap ? 0 : 1;
      }
      if (leap) {
        ++far;
        far_failed += step != IkStatus::kSolved ? 1 : 0;
      } else {
        ++one_step;
        one_step_solved += step == IkStatus::kSolved ? 1 : 0;
      }
    }
    CHECK(over_budget * 100 <= one_step);         // the budget fits >= 99 % of single steps
    CHECK(one_step_solved * 10 >= one_step * 9);  // single steps from valid states mostly converge
    CHECK(far_failed > 0);                        // both outcomes are exercised
    CHECK(far > 0);
  }
}

TEST_CASE("a step budget below one evaluation is rejected when the system is built") {
  const Problem p = loadCase("setups/dual_iiwa14_shelves.json", "scenes/iiwa_shelves.json");
  SystemSettings s;
  s.step_ik_evaluations = 0;
  CHECK_THROWS_AS(BimanualSystem(p.setup, p.system->worldPtr(), p.system->X_LR(), Arm::kLeft, s), std::invalid_argument);
}

TEST_CASE("tree balancing solves the iiwa shelves queries with fewer nodes than plain alternation") {
  const Problem p = loadCase("setups/dual_iiwa14_shelves.json", "scenes/iiwa_shelves.json");
  std::ifstream in(p.setup->file);
  const auto keys = nlohmann::json::parse(in).at("key_configurations");
  const auto key = [&](const char* name) {
    VectorX l(7), r(7);
    for (int i = 0; i < 7; ++i) {
      l[i] = keys.at(name)[static_cast<std::size_t>(i)].get<double>();
      r[i] = keys.at(name)[static_cast<std::size_t>(7 + i)].get<double>();
    }
    return Endpoint::configuration(l, r);
  };
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  std::size_t nodes[2] = {0, 0};
  for (int balanced = 0; balanced < 2; ++balanced) {
    for (const auto& [from, to] : queries) {
      for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        PlannerSettings s;
        s.seed = seed;
        s.time_limit = 30.0;
        s.balance_trees = balanced == 1;
        RrtConnectPlanner planner(p.system, s);
        const PlanResult r = planner.plan(key(from), key(to));
        INFO(from << " -> " << to << ", seed " << seed << ", balanced " << balanced);
        REQUIRE(r.status == PlanStatus::kSolved);
        nodes[balanced] += r.stats.start_tree + r.stats.goal_tree;
      }
    }
  }
  INFO("nodes: alternating " << nodes[0] << ", balanced " << nodes[1]);
  CHECK(nodes[1] * 2 < nodes[0]);
}
