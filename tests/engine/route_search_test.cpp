#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/route_search.hpp"
#include "engine_fixtures.hpp"
#include "test_paths.hpp"

using namespace duet;
using duet::test::keyConfiguration;
using duet::test::loadSetup;
using duet::test::rawPaths;
using duet::test::requireInvariants;

namespace {

// A machine-independent budget: the edge-check cap binds, the wall-time limit only guards against a hang.
RouteSearchSettings budget(PathCost cost, int samples, int edge_checks) {
  RouteSearchSettings s;
  s.cost = cost;
  s.samples = samples;
  s.max_edge_checks = edge_checks;
  s.time_limit = 60.0 * test::kTimeScale;
  return s;
}

// Pipeline settings with route search in the 8-D cost under a binding edge-check cap.
PipelineSettings routePipeline(int samples, int edge_checks) {
  PipelineSettings s;
  s.route_search = true;
  s.cost = PathCost::kArmAngle;
  s.route.samples = samples;
  s.route.max_edge_checks = edge_checks;
  s.route.time_limit = 60.0 * test::kTimeScale;
  return s;
}

bool samePath(const std::vector<VectorX>& a, const std::vector<VectorX>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (!(a[k].array() == b[k].array()).all()) return false;
  return true;
}

}  // namespace

TEST_CASE("routes found on the iiwa shelves keep every state valid, on the constraint and continuous, the ends exact, "
          "and cost what they report, less than the input") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 3, 21);
  REQUIRE(raws.size() == 3);
  SystemWorkspace ws(sys.world(), 3);
  int improved = 0;
  for (const PathCost cost : {PathCost::kArmAngle, PathCost::kCSpace}) {
    for (std::size_t q = 0; q < raws.size(); ++q) {
      INFO("query " << q << " cost " << to_string(cost));
      std::vector<VectorX> path = raws[q];
      std::mt19937_64 rng(7 + q);
      const RouteSearchStats st = searchRoute(sys, swapped.get(), path, budget(cost, 300, 400), ws, rng);
      INFO(to_string(st.status) << ": " << st.initial_cost << " -> " << st.cost_found << ", " << st.samples << " samples, "
                                << st.edge_checks << " checks");
      REQUIRE(st.cost == cost);  // the iiwa follower has an arm angle: no fallback
      REQUIRE((st.status == RouteSearchStatus::kImproved || st.status == RouteSearchStatus::kNotShorter ||
               st.status == RouteSearchStatus::kEdgeLimit));
      REQUIRE(st.initial_cost == Approx(pathCost(sys, raws[q], cost)).epsilon(1e-12));
      if (st.status != RouteSearchStatus::kImproved) {
        REQUIRE(samePath(path, raws[q]));
        continue;
      }
      ++improved;
      requireInvariants(sys, *swapped, raws[q], path, InterpolationSettings{});
      const double found = pathCost(sys, path, cost);
      REQUIRE(found == Approx(st.cost_found).epsilon(1e-9));
      REQUIRE(found < st.initial_cost);
    }
  }
  // The raw RRT paths wander: the roadmap finds a cheaper way for most of them.
  REQUIRE(improved >= 4);
}

TEST_CASE("route search is deterministic for the same inputs and seed when the edge-check cap binds") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 1, 5);
  REQUIRE(!raws.empty());
  std::vector<VectorX> a = raws[0], b = raws[0];
  SystemWorkspace ws1(sys.world(), 1), ws2(sys.world(), 2);
  std::mt19937_64 r1(99), r2(99);
  const auto s1 = searchRoute(sys, swapped.get(), a, budget(PathCost::kArmAngle, 200, 150), ws1, r1);
  const auto s2 = searchRoute(sys, swapped.get(), b, budget(PathCost::kArmAngle, 200, 150), ws2, r2);
  REQUIRE(s1.status == s2.status);
  REQUIRE(s1.edge_checks == s2.edge_checks);
  REQUIRE(samePath(a, b));
}

TEST_CASE("with no samples route search still relaxes the input path, never making it longer") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 2, 31);
  REQUIRE(!raws.empty());
  SystemWorkspace ws(sys.world(), 4);
  for (const auto& raw : raws) {
    std::vector<VectorX> path = raw;
    std::mt19937_64 rng(3);
    const auto st = searchRoute(sys, swapped.get(), path, budget(PathCost::kArmAngle, 0, 300), ws, rng);
    INFO(to_string(st.status) << " " << st.initial_cost << " -> " << st.cost_found);
    REQUIRE(st.samples == 0);
    REQUIRE(st.path_vertices > 0);  // the input path is the roadmap
    REQUIRE((st.status == RouteSearchStatus::kImproved || st.status == RouteSearchStatus::kNotShorter));
    if (st.status == RouteSearchStatus::kImproved) {
      requireInvariants(sys, *swapped, raw, path, InterpolationSettings{});
      REQUIRE(pathCost(sys, path, PathCost::kArmAngle) < st.initial_cost);
    }
    // Without the input path in the roadmap and without samples, only the direct edge could be a route.
    std::vector<VectorX> bare = raw;
    RouteSearchSettings none = budget(PathCost::kArmAngle, 0, 300);
    none.path_spacing = 0.0;
    const auto st2 = searchRoute(sys, swapped.get(), bare, none, ws, rng);
    REQUIRE(st2.path_vertices == 0);
    REQUIRE((st2.status == RouteSearchStatus::kNoRoute || st2.status == RouteSearchStatus::kImproved));
    if (st2.status == RouteSearchStatus::kNoRoute) {
      REQUIRE(st2.edge_checks == 1);  // the direct edge, refused
      REQUIRE(samePath(bare, raw));
    }
  }
}

TEST_CASE("route search measures C-space on followers without an arm angle and keeps the invariants there") {
  const Problem p = loadSetup("dual_gen3", "gen3_sparse");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, "kinova_gen3", 2, 41);
  REQUIRE(!raws.empty());
  SystemWorkspace ws(sys.world(), 6);
  for (const auto& raw : raws) {
    std::vector<VectorX> path = raw;
    std::mt19937_64 rng(11);
    const auto st = searchRoute(sys, swapped.get(), path, budget(PathCost::kArmAngle, 150, 200), ws, rng);
    INFO(to_string(st.status) << " " << st.initial_cost << " -> " << st.cost_found);
    REQUIRE(st.cost == PathCost::kCSpace);
    REQUIRE(st.initial_cost == Approx(pathLength(sys, raw)).epsilon(1e-12));
    if (st.status == RouteSearchStatus::kImproved) {
      requireInvariants(sys, *swapped, raw, path, InterpolationSettings{});
      REQUIRE(pathLength(sys, path) < pathLength(sys, raw));
    } else {
      REQUIRE(samePath(path, raw));
    }
  }
}

TEST_CASE("route search refuses bad input and settings (deformation's too) and leaves the path unchanged") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 1, 51);
  REQUIRE(!raws.empty());
  const std::vector<VectorX> raw = raws[0];
  SystemWorkspace ws(sys.world(), 1);
  std::mt19937_64 rng(1);
  auto run = [&](std::vector<VectorX> path, const RouteSearchSettings& s, const BimanualSystem* sw) {
    const auto st = searchRoute(sys, sw, path, s, ws, rng);
    REQUIRE(samePath(path, raw));
    return st.status;
  };
  RouteSearchSettings s = budget(PathCost::kArmAngle, 50, 50);
  RouteSearchSettings bad = s;
  bad.informed_factor = 1.0;
  REQUIRE(run(raw, bad, swapped.get()) == RouteSearchStatus::kInvalidInput);
  bad = s;
  bad.neighbors = 0;
  REQUIRE(run(raw, bad, swapped.get()) == RouteSearchStatus::kInvalidInput);
  bad = s;
  bad.time_limit = std::nan("");
  REQUIRE(run(raw, bad, swapped.get()) == RouteSearchStatus::kInvalidInput);
  bad = s;
  bad.time_limit = 0.0;
  REQUIRE(run(raw, bad, swapped.get()) == RouteSearchStatus::kNoBudget);
  for (int k = 0; k < 6; ++k) {  // deformation
    bad = s;
    if (k == 0) bad.deform_checks = -1;
    if (k == 1) bad.deform_scale = 0.0;
    if (k == 2) bad.deform_scale = std::nan("");
    if (k == 3) bad.deform_min_scale = std::nan("");
    if (k == 4) bad.deform_max_half_width = 0;
    if (k == 5) bad.deform_patience = 0;
    INFO("deformation case " << k);
    REQUIRE(run(raw, bad, swapped.get()) == RouteSearchStatus::kInvalidInput);
  }
  REQUIRE(run(raw, s, p.system.get()) == RouteSearchStatus::kInvalidInput);  // not the role-swapped system
  std::vector<VectorX> nan_path = raw;
  nan_path[1][0] = std::nan("");
  {
    std::vector<VectorX> copy = nan_path;
    REQUIRE(searchRoute(sys, swapped.get(), copy, s, ws, rng).status == RouteSearchStatus::kInvalidInput);
    REQUIRE(std::isnan(copy[1][0]));
  }
  std::vector<VectorX> one{raw.front()};
  REQUIRE(searchRoute(sys, swapped.get(), one, s, ws, rng).status == RouteSearchStatus::kTooShort);
  std::vector<VectorX> still{raw.front(), raw.front()};
  REQUIRE(searchRoute(sys, swapped.get(), still, s, ws, rng).status == RouteSearchStatus::kTooShort);
}

TEST_CASE("path costs: the arm-angle meter equals the 8-D length on iiwa followers and falls back to C-space elsewhere") {
  const Problem iiwa = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const Problem ur5 = loadSetup("dual_ur5", "ur5_sparse");
  for (const Problem* p : {&iiwa, &ur5}) {
    const BimanualSystem& sys = *p->system;
    SystemWorkspace ws(sys.world(), 2);
    std::mt19937_64 rng(17);
    std::vector<VectorX> path;
    VectorX q;
    for (int k = 0; k < 12; ++k) {
      REQUIRE(sys.randomValidState(rng, ws, q));
      path.push_back(q);
    }
    const CostMeter arm(sys, PathCost::kArmAngle), cs(sys, PathCost::kCSpace);
    REQUIRE(cs.cost() == PathCost::kCSpace);
    REQUIRE(cs.length(path) == Approx(pathLength(sys, path)).epsilon(1e-12));
    if (p == &iiwa) {
      REQUIRE(arm.cost() == PathCost::kArmAngle);
      REQUIRE(arm.length(path) == Approx(armAngleSpaceLength(sys, path)).epsilon(1e-12));
    } else {
      REQUIRE(arm.cost() == PathCost::kCSpace);
      REQUIRE(arm.length(path) == Approx(pathLength(sys, path)).epsilon(1e-12));
    }
    // A metric: symmetric, zero on equal states, the triangle inequality over consecutive triples.
    for (std::size_t k = 0; k + 2 < path.size(); ++k) {
      REQUIRE(arm.distance(path[k], path[k]) == 0.0);
      REQUIRE(arm.distance(path[k], path[k + 1]) == Approx(arm.distance(path[k + 1], path[k])).epsilon(1e-12));
      REQUIRE(arm.distance(path[k], path[k + 2]) <= arm.distance(path[k], path[k + 1]) + arm.distance(path[k + 1], path[k + 2]) + 1e-12);
    }
  }
}

TEST_CASE("a padded copy of the system is stricter: every state it accepts the problem's system accepts") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const auto padded = withExtraPadding(p, 0.02);
  REQUIRE(padded->world().padding() == Approx(p.world->padding() + 0.02));
  REQUIRE_THROWS_AS(withExtraPadding(p, -0.001), std::invalid_argument);
  REQUIRE_THROWS_AS(withExtraPadding(p, std::nan("")), std::invalid_argument);
  SystemWorkspace ws(p.system->world(), 1), wp(padded->world(), 1);
  std::mt19937_64 rng(23);
  int stricter = 0;
  VectorX q;
  for (int k = 0; k < 300; ++k) {
    REQUIRE(p.system->randomValidState(rng, ws, q));
    const StateStatus st = padded->check(q, wp);
    REQUIRE((st == StateStatus::kValid || st == StateStatus::kCollision));
    if (st == StateStatus::kCollision) ++stricter;
  }
  // 2 cm of padding refuses some states valid without it in the shelves.
  REQUIRE(stricter > 0);
}

TEST_CASE("the pipeline with route search verifies the iiwa shelves queries on the padded world") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  PipelineSettings s = routePipeline(300, 400);
  s.planner.time_limit = 10.0 * test::kTimeScale;
  s.planner.seed = 3;
  Pipeline pipe(p, s);
  const PipelineResult r = pipe.run(keyConfiguration(p, "middle"), keyConfiguration(p, "bottom"));
  INFO(to_string(r.status) << " " << r.message << " route " << to_string(r.route.status));
  REQUIRE(r.status == PipelineStatus::kVerified);
  REQUIRE(r.route_padded);
  REQUIRE(r.route.status == RouteSearchStatus::kImproved);
  REQUIRE(r.times.route > 0.0);
}

TEST_CASE("alternatives with fresh samples grow the roadmap by alternative_samples each and keep the invariants") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 1, 61);
  REQUIRE(!raws.empty());
  SystemWorkspace ws(sys.world(), 8);
  std::vector<VectorX> path = raws[0];
  std::mt19937_64 rng(5);
  RouteSearchSettings s = budget(PathCost::kArmAngle, 200, 3000);
  s.alternatives = 3;
  s.alternative_samples = 50;
  const auto st = searchRoute(sys, swapped.get(), path, s, ws, rng);
  INFO(to_string(st.status) << " samples " << st.samples << " rounds " << st.rounds << " alternatives " << st.alternatives);
  REQUIRE(st.status == RouteSearchStatus::kImproved);
  REQUIRE(st.alternatives >= 1);
  // Each alternative drew its 50 first (the draw before an alternative that finds no route counts too).
  REQUIRE(st.samples >= st.rounds * 200 + st.alternatives * 50);
  REQUIRE(st.samples <= st.rounds * 200 + (st.alternatives + 1) * 50);
  REQUIRE(st.alternatives_kept <= st.alternatives);
  requireInvariants(sys, *swapped, raws[0], path, InterpolationSettings{});
  REQUIRE(pathCost(sys, path, PathCost::kArmAngle) < st.initial_cost);
}

TEST_CASE("deforming the cheapest route never raises its cost, keeps the invariants, and shortens some routes") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  const auto raws = rawPaths(p, nullptr, 3, 71);
  REQUIRE(raws.size() == 3);
  SystemWorkspace ws(sys.world(), 9);
  int shortened = 0;
  for (std::size_t q = 0; q < raws.size(); ++q) {
    // The same seed: the search and the band consume the RNG identically, so both runs deform the same route.
    RouteSearchSettings off = budget(PathCost::kArmAngle, 300, 20000);  // the band settles within the cap
    off.deform_checks = 0;
    RouteSearchSettings on = off;
    on.deform_checks = 600;
    std::vector<VectorX> a = raws[q], b = raws[q];
    std::mt19937_64 r1(13 + q), r2(13 + q);
    const auto s_off = searchRoute(sys, swapped.get(), a, off, ws, r1);
    const auto s_on = searchRoute(sys, swapped.get(), b, on, ws, r2);
    INFO("query " << q << ": " << to_string(s_off.status) << " " << s_off.cost_found << " / " << to_string(s_on.status)
                  << " " << s_on.cost_found << ", " << s_on.deform_moves << " of " << s_on.deform_tried << " kept");
    REQUIRE(s_off.deform_tried == 0);
    REQUIRE(s_on.deform_moves <= s_on.deform_tried);
    REQUIRE(s_on.edge_checks <= s_off.edge_checks + 600);
    if (s_off.status != RouteSearchStatus::kImproved) continue;
    REQUIRE(s_on.status == RouteSearchStatus::kImproved);
    requireInvariants(sys, *swapped, raws[q], b, InterpolationSettings{});
    REQUIRE(pathCost(sys, b, PathCost::kArmAngle) == Approx(s_on.cost_found).epsilon(1e-9));
    REQUIRE(s_on.cost_found <= s_off.cost_found + 1e-9);
    if (s_on.deform_moves > 0) {
      REQUIRE(s_on.cost_found < s_off.cost_found);
      ++shortened;
    }
  }
  REQUIRE(shortened >= 1);
}

TEST_CASE("after route search on the padded world the pipeline's shortcuts and step repairs keep its clearance") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  PipelineSettings s = routePipeline(300, 1500);
  s.shortcut_time_limit = 60.0 * test::kTimeScale;  // the attempt count binds
  s.repair_time_limit = 60.0 * test::kTimeScale;
  s.densify_retries = 0;                             // no re-interpolation on the problem's own world
  s.replans = 0;
  const auto padded = withExtraPadding(p, s.route_clearance);
  SystemWorkspace wp(padded->world(), 1);
  const char* queries[3][2] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  int shortcut_runs = 0, repairs = 0;
  for (const std::uint64_t seed : {5, 9}) {
    for (const auto& q : queries) {
      s.planner.seed = seed;
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(keyConfiguration(p, q[0]), keyConfiguration(p, q[1]));
      INFO(q[0] << " -> " << q[1] << " seed " << seed << ": " << to_string(r.status) << " " << r.message << ", "
                << r.repairs << " repairs, " << r.repairs_padded << " on the padded world");
      REQUIRE(r.route_padded);
      REQUIRE(r.route.status == RouteSearchStatus::kImproved);
      REQUIRE(r.discontinuities_found == 0);  // the path is route search's, the shortcuts' and the repairs' alone
      REQUIRE(r.repairs_padded <= r.repairs);
      if (r.shortcuts > 0) ++shortcut_runs;
      repairs += r.repairs_padded;
      if (r.repairs_padded < r.repairs) continue;  // a repair on the problem's own world: no clearance promised
      for (std::size_t k = 0; k < r.path.size(); ++k) {
        INFO("state " << k << " of " << r.path.size());
        REQUIRE(padded->check(r.path[k], wp) == StateStatus::kValid);
      }
    }
  }
  REQUIRE(shortcut_runs >= 1);
  REQUIRE(repairs >= 1);  // bottom -> top with seed 9 has a step blocked between two route states
}

TEST_CASE("the pipeline's post-processing seed drives route search: the same seed repeats it, another changes it") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const auto raws = rawPaths(p, nullptr, 1, 91);
  REQUIRE(!raws.empty());
  PipelineSettings s = routePipeline(200, 600);
  s.simplify = false;
  Pipeline pipe(p, s);
  const PipelineResult a = pipe.process(raws[0], 1), b = pipe.process(raws[0], 1), c = pipe.process(raws[0], 2);
  REQUIRE(a.route.status == RouteSearchStatus::kImproved);
  REQUIRE(samePath(a.path, b.path));
  REQUIRE(!samePath(a.path, c.path));
}
