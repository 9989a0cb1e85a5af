// The laws of isValid's fast path (lazy poses, the greedy prefix, the obstacle hierarchy, the local-box
// filter in front of the GJK): it answers exactly what the plain pair loop answers, on seeded random states
// and on states bisected to the contact boundary, for every benchmark scene, with and without padding.
#include <algorithm>
#include <cmath>

#include "collision_test_util.hpp"

using namespace duet;
using duet::test::loadWorld;
using duet::test::randomConfiguration;

namespace {

// The reference: every candidate shape pair, in stored order, on eagerly computed poses, with the plain narrow
// phase (the shape's bounding-sphere / box pre-test and the kernel; no body pre-tests, no hierarchy, no
// local-box filter, no early-exit order).
bool plainLoopValid(const CollisionWorld& world, const VectorX& ql, const VectorX& qr, CollisionContext& ctx) {
  world.updatePoses(ql, qr, ctx);
  bool valid = true;
  for (const CandidatePair& p : world.candidatePairs()) valid = valid && !world.pairCollidesUnfiltered(p, ctx);
  return valid;
}

struct BenchScene {
  const char* setup;
  const char* scene;
  const char* held;
  double padding;
};

// The benchmark scenes (bm_collision.cpp), and two of them padded.
const BenchScene kScenes[] = {{"dual_ur5", "ur5_none", "T1", 0.0},
                         {"dual_ur5", "ur5_sparse", "T1", 0.0},
                         {"dual_ur5", "ur5_dense", "T1", 0.0},
                         {"dual_gen3", "gen3_none", "T1", 0.0},
                         {"dual_gen3", "gen3_sparse", "T1", 0.0},
                         {"dual_gen3", "gen3_dense", "T1", 0.0},
                         {"dual_iiwa14_shelves", "iiwa_shelves", "", 0.0},
                         {"dual_gen3", "gen3_dense", "T1", 0.02},
                         {"dual_iiwa14_shelves", "iiwa_shelves", "", 0.02}};

}  // namespace

TEST_CASE("isValid equals the plain pair loop on 10^4 seeded random states and on states within 1e-6 m of contact",
          "[collision][fast_path]") {
  const int kStates = 10000 / duet::test::kTestScale;
  const int kSegments = 1000 / duet::test::kTestScale;
  for (const BenchScene& sc : kScenes) {
    CollisionWorldOptions options;
    options.held_transform = sc.held;
    options.padding = sc.padding;
    auto f = loadWorld(sc.setup, sc.scene, options);
    const CollisionWorld& world = *f.world;
    INFO(sc.setup << " / " << sc.scene << " padding " << sc.padding);
    CollisionContext ctx(world);      // one context over all calls: the move-to-front entry and the lazy marks
    CollisionContext ref_ctx(world);  // carry over from state to state as in a planner
    std::mt19937_64 rng(4242);
    std::vector<std::pair<VectorX, VectorX>> free_states, colliding_states;
    int mismatches = 0;
    CheckCounts counts;
    // 10^4 draws, continued (up to 2 x 10^5) until there are kSegments free states: the UR5 with its object
    // collides in ~96 % of uniform draws.
    int drawn = 0;
    for (; drawn < kStates || (static_cast<int>(free_states.size()) < kSegments && drawn < 200000); ++drawn) {
      const VectorX ql = randomConfiguration(*f.setup.arms[0].model, rng);
      const VectorX qr = randomConfiguration(*f.setup.arms[1].model, rng);
      const bool expected = plainLoopValid(world, ql, qr, ref_ctx);
      const bool got = world.isValid(ql, qr, ctx);
      const bool counted = world.isValidCounted(ql, qr, ctx, counts);
      mismatches += (got != expected || counted != expected) ? 1 : 0;
      (expected ? free_states : colliding_states).emplace_back(ql, qr);
    }
    CHECK(mismatches == 0);
    // Both outcomes are well represented, and the counted run did count.
    INFO(drawn << " states drawn, " << free_states.size() << " free");
    CHECK(free_states.size() >= static_cast<std::size_t>(kSegments));
    CHECK(colliding_states.size() >= static_cast<std::size_t>(kSegments));
    CHECK(counts.body_pretests > 0);

    // Near contact: bisect the segment from a free state to a colliding one (by the reference) 44 times; both
    // ends of the last bracket are then within ~1e-12 of the segment's length from the boundary. Each end is
    // asked in a different context order (after a full updatePoses and after another query), and every shape
    // pair there is held to the unfiltered narrow phase.
    int near_mismatches = 0;
    int pair_mismatches = 0;
    int within_1um = 0;
    const int segments = std::min<int>(kSegments, static_cast<int>(std::min(free_states.size(), colliding_states.size())));
    for (int s = 0; s < segments; ++s) {
      const auto& a = free_states[static_cast<std::size_t>(s)];
      const auto& b = colliding_states[static_cast<std::size_t>(s)];
      double lo = 0.0, hi = 1.0;
      auto at = [&](double t, VectorX& ql, VectorX& qr) {
        ql = a.first + t * (b.first - a.first);
        qr = a.second + t * (b.second - a.second);
      };
      VectorX ql, qr;
      for (int it = 0; it < 44; ++it) {
        const double mid = 0.5 * (lo + hi);
        at(mid, ql, qr);
        (plainLoopValid(world, ql, qr, ref_ctx) ? lo : hi) = mid;
      }
      for (const double t : {lo, hi}) {
        at(t, ql, qr);
        const bool expected = plainLoopValid(world, ql, qr, ref_ctx);
        near_mismatches += world.isValid(ql, qr, ctx) != expected ? 1 : 0;
        world.updatePoses(ql, qr, ctx);
        for (const CandidatePair& p : world.candidatePairs())
          pair_mismatches += world.pairCollides(p, ctx) != world.pairCollidesUnfiltered(p, ctx) ? 1 : 0;
        near_mismatches += world.isValid(ql, qr, ctx) != expected ? 1 : 0;
        if (t == lo) {
          CHECK(expected);
          // Geometric distance at the free end: within 1 um of contact (or of the padding).
          const double d = world.minimumDistance(ql, qr, ctx).distance;
          within_1um += d <= sc.padding + 1e-6 ? 1 : 0;
        } else {
          CHECK_FALSE(expected);
        }
      }
    }
    INFO(within_1um << " of " << segments << " free ends within 1e-6 m of contact");
    CHECK(near_mismatches == 0);
    CHECK(pair_mismatches == 0);
    CHECK(segments == kSegments);
    // Most brackets end at a contact of the geometry (some at a pair whose distance minimumDistance reads with
    // a GJK tolerance on cylinders): the near-contact states are what they claim to be.
    CHECK(within_1um >= segments * 9 / 10);
  }
}

TEST_CASE("the counted isValid does the work the broad phase promises", "[collision][fast_path]") {
  auto f = loadWorld("dual_gen3", "gen3_dense", [] {
    CollisionWorldOptions o;
    o.held_transform = "T1";
    return o;
  }());
  const CollisionWorld& world = *f.world;
  CollisionContext ctx(world);
  std::mt19937_64 rng(5);
  const int n_body_pairs = static_cast<int>(world.candidateBodyPairs().size());
  for (int s = 0; s < 500; ++s) {
    const VectorX ql = randomConfiguration(*f.setup.arms[0].model, rng);
    const VectorX qr = randomConfiguration(*f.setup.arms[1].model, rng);
    CheckCounts c;
    const bool valid = world.isValidCounted(ql, qr, ctx, c);
    // Never more exact pre-tests than candidate pairs; every pair that passed had its shape pairs looked at;
    // kernels only behind passed shape pre-tests.
    CHECK(c.body_pretests <= n_body_pairs);
    CHECK(c.body_passed <= c.body_pretests);
    CHECK(c.narrow_tests <= c.shape_pretests);
    CHECK(c.gjk_tests <= c.narrow_tests);
    CHECK(c.bodies_posed <= static_cast<int>(world.bodies().size()));
    if (!valid) {
      CHECK(c.narrow_tests >= 1);
    }
  }
}
