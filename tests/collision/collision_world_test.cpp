#include <algorithm>
#include <set>
#include <thread>

#include "alloc_counter.hpp"
#include "collision_test_util.hpp"
#include "duet/collision/fcl_reference.hpp"

using namespace duet;
using duet::test::loadWorld;
using duet::test::randomConfiguration;

namespace {

struct Case {
  const char* setup;
  const char* scene;
  const char* held;
  int states;
};

// The three iiwa shelves key configurations (shared/reference/scenes/iiwa_shelves.json configurations.<name>.q14).
struct KeyConfiguration {
  const char* name;
  double q14[14];
  double clearance_mm;
};
const KeyConfiguration kIiwaKeys[3] = {
    {"bottom",
     {-0.643091010291, 1.915612102459, -1.796825466782, 1.294544714119, -0.023834531306, -0.876966810663,
      -1.704164316083, 0.713705790608, 1.967510464569, 1.72862128962, 1.297295659493, 0.163509044166,
      -0.933993999347, -0.755538871172},
     2.85},
    {"middle",
     {-0.599731252057, 1.489780849655, -1.473967982736, 1.290536608179, -0.044210619068, -0.879371257272,
      -1.160346171551, 0.647808550705, 1.542018295367, 1.401203361543, 1.293142865141, 0.146914169008,
      -0.934872770232, -1.276886907387},
     28.72},
    {"top",
     {-0.199499421608, 0.914073995119, -2.236618320862, 0.52388791959, 0.799844191361, -1.357539800694,
      -1.015309281631, 0.241607502144, 0.902266536215, 2.289741350744, 0.528685425418, -0.86368159691,
      -1.41231344961, -1.345402700609},
     7.28},
};

VectorX leftOf(const KeyConfiguration& k) { return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(k.q14); }
VectorX rightOf(const KeyConfiguration& k) { return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(k.q14 + 7); }

}  // namespace

TEST_CASE("the world agrees with a brute-force all-pairs FCL check on seeded random states", "[collision]") {
  const Case cases[] = {{"dual_ur5", "ur5_sparse", "", 4000},
                        {"dual_gen3", "gen3_dense", "T2", 4000},
                        {"dual_iiwa14_shelves", "iiwa_shelves", "", 3000}};
  for (const Case& c : cases) {
    CollisionWorldOptions options;
    options.held_transform = c.held;
    auto f = loadWorld(c.setup, c.scene, options);
    const CollisionWorld& world = *f.world;
    FclReferenceChecker reference(world);
    CollisionContext ctx(world);
    CollisionReport report;
    const std::uint64_t seed = 1000 + static_cast<std::uint64_t>(c.states);
    const int states = c.states / duet::test::kTestScale;
    std::mt19937_64 rng(seed);
    int collisions = 0;
    int mismatches = 0;
    for (int s = 0; s < states; ++s) {
      const VectorX ql = randomConfiguration(*f.setup.arms[0].model, rng);
      const VectorX qr = randomConfiguration(*f.setup.arms[1].model, rng);
      const auto expected = reference.collidingBodies(ql, qr);
      world.check(ql, qr, ctx, report, ReportMode::kAll);
      std::vector<std::pair<int, int>> got;
      for (const auto& p : report.pairs) {
        int a = world.bodyIndex(p.first);
        int b = world.bodyIndex(p.second);
        if (a > b) std::swap(a, b);
        got.emplace_back(a, b);
      }
      std::sort(got.begin(), got.end());
      got.erase(std::unique(got.begin(), got.end()), got.end());
      const bool valid = world.isValid(ql, qr, ctx);
      collisions += expected.empty() ? 0 : 1;
      if (got != expected || valid != expected.empty()) {
        ++mismatches;
        if (mismatches <= 3) {
          std::string e, g;
          for (auto& p : expected) e += world.bodies()[p.first].name + "~" + world.bodies()[p.second].name + " ";
          for (auto& p : got) g += world.bodies()[p.first].name + "~" + world.bodies()[p.second].name + " ";
          UNSCOPED_INFO(c.setup << " seed " << seed << " state " << s << ": fcl {" << e << "} world {" << g << "}");
        }
      }
    }
    INFO(c.setup << "/" << c.scene << ": " << collisions << " of " << states << " states collide");
    CHECK(mismatches == 0);
    // Both outcomes must be represented for the comparison to mean something.
    CHECK(collisions > states / 20);
    CHECK(collisions < states * 19 / 20);
  }
}

TEST_CASE("the iiwa key configurations are collision-free with the clearances of the reference", "[collision]") {
  auto f = loadWorld("dual_iiwa14_shelves", "iiwa_shelves");
  const CollisionWorld& world = *f.world;
  CollisionContext ctx(world);
  FclReferenceChecker reference(world);
  for (const auto& k : kIiwaKeys) {
    INFO(k.name);
    const VectorX ql = leftOf(k);
    const VectorX qr = rightOf(k);
    CHECK(world.isValid(ql, qr, ctx));
    const DistanceReport d = world.minimumDistance(ql, qr, ctx, mask(PairClass::kScene));
    INFO("closest pair " << d.pair.first << " ~ " << d.pair.second << " at " << d.distance * 1e3 << " mm");
    CHECK(d.valid);
    CHECK(std::abs(d.distance * 1e3 - k.clearance_mm) < 1.0);
    // The GJK distance agrees with FCL's exact triangle-mesh distance.
    CHECK(std::abs(reference.meshDistance(ql, qr, mask(PairClass::kScene)) - d.distance) < 1e-6);
  }
}

TEST_CASE("a configuration pushed into a shelf collides and the report names the pair", "[collision]") {
  auto f = loadWorld("dual_iiwa14_shelves", "iiwa_shelves");
  const CollisionWorld& world = *f.world;
  CollisionContext ctx(world);
  const auto& middle = kIiwaKeys[1];
  const VectorX ql = leftOf(middle);
  VectorX qr = rightOf(middle);
  // Lower the right arm's elbow (joint 4) step by step: the forearm comes down onto shelf_1.
  CollisionReport report;
  double previous_clearance = world.minimumDistance(ql, qr, ctx, mask(PairClass::kScene)).distance;
  bool hit = false;
  for (int step = 1; step <= 200 && !hit; ++step) {
    qr[1] = rightOf(middle)[1] + 0.005 * step;
    world.check(ql, qr, ctx, report);
    hit = report.in_collision;
    if (!hit) {
      const double d = world.minimumDistance(ql, qr, ctx, mask(PairClass::kScene)).distance;
      previous_clearance = d;
    }
  }
  REQUIRE(hit);
  CHECK_FALSE(world.isValid(ql, qr, ctx));
  REQUIRE(report.pairs.size() == 1);
  INFO(report.pairs[0].first << " ~ " << report.pairs[0].second << " (clearance one step before: "
                             << previous_clearance * 1e3 << " mm)");
  CHECK(report.pairs[0].first.rfind("right/", 0) == 0);
  CHECK(report.pairs[0].second.rfind("scene/shelf", 0) == 0);
  CHECK(report.pairs[0].cls == PairClass::kScene);
  CHECK(previous_clearance < 0.02);  // the step before contact was close: the contact is where the arm moved
}

TEST_CASE("two threads sharing one world give the same results as one thread", "[collision]") {
  auto f = loadWorld("dual_gen3", "gen3_dense", [] {
    CollisionWorldOptions o;
    o.held_transform = "T1";
    return o;
  }());
  const CollisionWorld& world = *f.world;
  std::mt19937_64 rng(42);
  std::vector<std::pair<VectorX, VectorX>> states;
  for (int i = 0; i < 2000 / duet::test::kTestScale; ++i)
    states.emplace_back(randomConfiguration(*f.setup.arms[0].model, rng), randomConfiguration(*f.setup.arms[1].model, rng));
  auto run = [&](std::vector<int>& out) {
    CollisionContext ctx(world);
    out.clear();
    for (const auto& s : states) {
      const bool v = world.isValid(s.first, s.second, ctx);
      const double d = world.minimumDistance(s.first, s.second, ctx).distance;
      out.push_back(v ? 1 + static_cast<int>(d * 1e6) : 0);
    }
  };
  std::vector<int> serial, t1, t2;
  run(serial);
  std::thread a([&] { run(t1); });
  std::thread b([&] { run(t2); });
  a.join();
  b.join();
  CHECK(t1 == serial);
  CHECK(t2 == serial);
  CHECK(std::count(serial.begin(), serial.end(), 0) > static_cast<long>(states.size() / 20));
}

TEST_CASE("isValid allocates nothing after warm-up", "[collision]") {
  for (const char* setup : {"dual_ur5", "dual_iiwa14_shelves"}) {
    auto f = loadWorld(setup, std::string(setup) == "dual_ur5" ? "ur5_dense" : "iiwa_shelves");
    CollisionContext ctx(*f.world);
    std::mt19937_64 rng(7);
    std::vector<std::pair<VectorX, VectorX>> states;
    for (int i = 0; i < 500; ++i)
      states.emplace_back(randomConfiguration(*f.setup.arms[0].model, rng), randomConfiguration(*f.setup.arms[1].model, rng));
    int invalid = 0;
    (void)f.world->isValid(states[0].first, states[0].second, ctx);
    duet::test::AllocationScope scope;
    for (const auto& s : states) invalid += f.world->isValid(s.first, s.second, ctx) ? 0 : 1;
    CHECK(scope.allocations() == 0);
    CHECK(invalid > 0);
    CHECK(invalid < 500);
  }
}

TEST_CASE("padding p makes a state invalid exactly when its minimum distance is at most p", "[collision]") {
  for (const char* setup : {"dual_gen3", "dual_iiwa14_shelves"}) {
    const bool iiwa = std::string(setup) == "dual_iiwa14_shelves";
    const std::string scene = iiwa ? "iiwa_shelves" : "gen3_sparse";
    CollisionWorldOptions padded;
    padded.padding = 0.03;
    auto plain = loadWorld(setup, scene);
    auto pad = loadWorld(setup, scene, padded);
    CollisionContext c0(*plain.world);
    CollisionContext c1(*pad.world);
    FclReferenceChecker reference(*plain.world);
    std::mt19937_64 rng(99);
    int only_padded = 0;
    int checked_distances = 0;
    for (int i = 0; i < 800 / duet::test::kTestScale; ++i) {
      const VectorX ql = randomConfiguration(*plain.setup.arms[0].model, rng);
      const VectorX qr = randomConfiguration(*plain.setup.arms[1].model, rng);
      const double d = plain.world->minimumDistance(ql, qr, c0).distance;
      const bool v0 = plain.world->isValid(ql, qr, c0);
      const bool v1 = pad.world->isValid(ql, qr, c1);
      INFO(setup << " state " << i << " distance " << d);
      REQUIRE(v0 == (d > 0.0));
      REQUIRE(v1 == (d > padded.padding));
      only_padded += (v0 && !v1) ? 1 : 0;
      // Hulls and boxes only: the GJK distance equals FCL's exact triangle-mesh distance.
      if (iiwa && v0 && checked_distances < 40 / duet::test::kTestScale) {
        ++checked_distances;
        REQUIRE(std::abs(reference.meshDistance(ql, qr) - d) < 1e-6);
      }
    }
    CHECK(only_padded > 0);  // the padding made a difference
  }
}
