#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "duet/engine/path_tightening.hpp"
#include "duet/engine/planner.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/lie.hpp"
#include "engine_fixtures.hpp"
#include "test_paths.hpp"

using namespace duet;
using duet::test::keyConfiguration;
using duet::test::loadSetup;
using duet::test::rawPaths;
using duet::test::requireInvariants;

namespace {

// A machine-independent budget: the step cap binds, the wall-time limit only guards against a hang.
TighteningSettings stepBudget(std::uint64_t steps) {
  TighteningSettings s;
  s.time_limit = 60.0 * test::kTimeScale;
  s.max_steps = steps;
  return s;
}

}  // namespace

TEST_CASE("tightened paths keep every state valid, on the constraint and continuous, the ends exact, and are never longer") {
  struct Setup {
    const char* setup;
    const char* scene;
    const char* platform;  // null: the iiwa shelves
  };
  const Setup setups[] = {{"dual_iiwa14_shelves", "iiwa_shelves", nullptr}, {"dual_gen3", "gen3_sparse", "kinova_gen3"},
                          {"dual_ur5", "ur5_sparse", "ur5"}};
  for (const Setup& su : setups) {
    const Problem p = loadSetup(su.setup, su.scene);
    const BimanualSystem& sys = *p.system;
    const auto swapped = makeRoleSwapped(sys);
    const auto raws = rawPaths(p, su.platform, 3, 11);
    INFO(su.setup);
    REQUIRE(!raws.empty());
    SystemWorkspace ws(sys.world(), 5);
    for (std::size_t k = 0; k < raws.size(); ++k) {
      INFO("path " << k);
      std::vector<VectorX> path = raws[k];
      std::mt19937_64 rng(100 + k);
      const TighteningSettings s = stepBudget(3000);
      const TighteningStats st = tightenPath(sys, swapped.get(), path, s, ws, rng);
      INFO(to_string(st.status) << ", " << st.initial_length << " -> " << st.length);
      REQUIRE(st.status != TighteningStatus::kInvalidInput);
      requireInvariants(sys, *swapped, raws[k], path, s.interpolation);
      REQUIRE(st.length <= st.initial_length);
      REQUIRE(st.initial_length == Approx(pathLength(sys, raws[k])).epsilon(1e-12));
      REQUIRE(st.length == Approx(pathLength(sys, path)).epsilon(1e-12));
      REQUIRE(st.steps <= s.max_steps + 2000);  // the cap is checked between edges: one edge may overrun it
      // raw RRT paths are jagged: the iiwa ones always lose a large part of their length
      if (!su.platform) REQUIRE(st.length < 0.8 * st.initial_length);
    }
  }
}

TEST_CASE("the same inputs and RNG seed give a bitwise-identical tightened path") {
  const Problem p = loadSetup("dual_gen3", "gen3_sparse");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, "kinova_gen3", 2, 21);
  REQUIRE(!raws.empty());
  for (const auto& raw : raws) {
    std::vector<VectorX> a = raw, b = raw;
    SystemWorkspace ws_a(sys.world(), 1), ws_b(sys.world(), 1);
    std::mt19937_64 rng_a(7), rng_b(7);
    const TighteningSettings s = stepBudget(2000);
    const TighteningStats sa = tightenPath(sys, swapped.get(), a, s, ws_a, rng_a);
    const TighteningStats sb = tightenPath(sys, swapped.get(), b, s, ws_b, rng_b);
    REQUIRE(sa.steps == sb.steps);
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) REQUIRE((a[k].array() == b[k].array()).all());
  }
}

TEST_CASE("a zero, negative or NaN budget, a passed deadline or a path of two states returns the path unchanged") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 1, 31);
  REQUIRE(!raws.empty());
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(1);
  auto same = [](const std::vector<VectorX>& x, const std::vector<VectorX>& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (!(x[k].array() == y[k].array()).all()) return false;
    return true;
  };
  for (double budget : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    std::vector<VectorX> path = raws[0];
    TighteningSettings s;
    s.time_limit = budget;
    const TighteningStats st = tightenPath(sys, swapped.get(), path, s, ws, rng);
    REQUIRE(st.status == TighteningStatus::kNoBudget);
    REQUIRE(same(path, raws[0]));
    REQUIRE(st.length == st.initial_length);
  }
  {
    std::vector<VectorX> path = raws[0];
    TighteningSettings s;
    s.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
    REQUIRE(tightenPath(sys, swapped.get(), path, s, ws, rng).status == TighteningStatus::kNoBudget);
    REQUIRE(same(path, raws[0]));
    s = TighteningSettings{};
    s.max_steps = 0;
    REQUIRE(tightenPath(sys, swapped.get(), path, s, ws, rng).status == TighteningStatus::kNoBudget);
    REQUIRE(same(path, raws[0]));
  }
  {
    std::vector<VectorX> two{raws[0].front(), raws[0][1]};
    const std::vector<VectorX> copy = two;
    const TighteningStats st = tightenPath(sys, swapped.get(), two, TighteningSettings{}, ws, rng);
    REQUIRE(st.status == TighteningStatus::kTooShort);
    REQUIRE(same(two, copy));
    std::vector<VectorX> one{raws[0].front()};
    REQUIRE(tightenPath(sys, swapped.get(), one, TighteningSettings{}, ws, rng).status == TighteningStatus::kTooShort);
    REQUIRE(one.size() == 1);
  }
  {
    // a state of the wrong size is refused before anything is done
    std::vector<VectorX> bad = raws[0];
    bad[1] = VectorX::Zero(3);
    REQUIRE(tightenPath(sys, swapped.get(), bad, TighteningSettings{}, ws, rng).status == TighteningStatus::kInvalidInput);
    REQUIRE(bad[1].size() == 3);
  }
}

TEST_CASE("a small step budget stops tightening early with a valid path that is not longer") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 2, 41);
  REQUIRE(!raws.empty());
  SystemWorkspace ws(sys.world());
  for (const auto& raw : raws) {
    std::vector<VectorX> small = raw;
    std::mt19937_64 rng(3);
    const TighteningSettings s = stepBudget(200);
    const TighteningStats st = tightenPath(sys, swapped.get(), small, s, ws, rng);
    REQUIRE(st.status == TighteningStatus::kStepLimit);
    requireInvariants(sys, *swapped, raw, small, s.interpolation);
    REQUIRE(st.length <= st.initial_length);
  }
}
