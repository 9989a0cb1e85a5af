// The Cholesky form of the follower's singularity test agrees with the smallest singular value.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <utility>

#include "duet/engine/problem.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

TEST_CASE("the singular-margin test equals sigma_min < margin on random follower configurations of all setups") {
  const std::pair<const char*, const char*> cases[] = {{"setups/dual_ur5.json", "scenes/ur5_none.json"},
                                                       {"setups/dual_gen3.json", "scenes/gen3_none.json"},
                                                       {"setups/dual_iiwa14_shelves.json", "scenes/iiwa_shelves.json"}};
  for (const auto& [setup, scene] : cases) {
    ProblemSpec spec;
    spec.setup_file = test::robotsPath(setup);
    spec.scene_file = test::robotsPath(scene);
    auto p = loadProblem(spec);
    if (!p.ok()) FAIL(p.error().describe());
    const BimanualSystem& sys = *p.value().system;
    SystemWorkspace ws(sys.world(), 1);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int agree = 0, near_singular = 0, compared = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      VectorX q_F = randomConfiguration(sys.followerModel(), rng);
      // a third of the draws are pushed onto the wrist/elbow singular sets (joint 5 or 4 near 0)
      if (trial % 3 == 1) q_F[4] = 1e-3 * (u(rng) - 0.5);
      if (trial % 3 == 2) q_F[3] = 1e-3 * (u(rng) - 0.5);
      const double sigma = sys.followerSigmaMin(q_F, ws);
      const double margin = trial % 2 == 0 ? 0.005 : 2.0 * sigma * u(rng);
      if (std::abs(sigma - margin) <= 1e-9 * (1.0 + margin)) continue;  // a tie within rounding
      ++compared;
      if (sigma < margin) ++near_singular;
      agree += sys.followerWithinSingularMargin(q_F, margin, ws) == (sigma < margin) ? 1 : 0;
    }
    INFO(setup);
    CHECK(agree == compared);
    CHECK(near_singular > compared / 10);  // both outcomes are exercised
    CHECK(compared > 2900);
  }
}
