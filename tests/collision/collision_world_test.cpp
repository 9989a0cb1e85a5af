#include <algorithm>
#include <set>
#include <thread>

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
    std::mt19937_64 rng(seed);
    int collisions = 0;
    int mismatches = 0;
    for (int s = 0; s < c.states; ++s) {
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
    INFO(c.setup << "/" << c.scene << ": " << collisions << " of " << c.states << " states collide");
    CHECK(mismatches == 0);
    // Both outcomes must be represented for the comparison to mean something.
    CHECK(collisions > c.states / 20);
    CHECK(collisions < c.states * 19 / 20);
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
