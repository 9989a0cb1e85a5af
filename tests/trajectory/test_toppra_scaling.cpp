// Scale invariance of the retimer: TOPP-RA with positive limits is always feasible (x = sdot^2 = 0 is admissible
// at every stage, so rest-to-rest is), and the discrete problem is homogeneous: velocity limits times k and
// acceleration limits times k^2 scale x and u by k^2 and divide the duration by k. Any tolerance that is absolute
// instead of relative to the limits breaks one of these laws at small or large k.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "duet/trajectory/toppra.hpp"
#include "trajectory_test_util.hpp"

using duet::Discretization;
using duet::GridMode;
using duet::PathSpline;
using duet::PathStatus;
using duet::RetimingLimits;
using duet::Toppra;
using duet::ToppraResult;
using duet::ToppraSettings;
using duet::ToppraStatus;
using duet::ToppraWorkspace;

namespace {

ToppraSettings randomSettings(std::mt19937_64& rng) {
  ToppraSettings st;
  st.grid = rng() % 2 == 0 ? GridMode::kKnots : GridMode::kUniform;
  st.discretization = rng() % 4 == 0 ? Discretization::kCollocation : Discretization::kInterpolation;
  st.num_gridpoints = rng() % 3 == 0 ? 0 : 3 + static_cast<int>(rng() % 600);
  return st;
}

}  // namespace

TEST_CASE("limits scaled by k (velocity) and k^2 (acceleration) from 1e-8 to 1e3 retime and divide the duration "
          "by k",
          "[toppra][scaling]") {
  ToppraWorkspace ws(16);
  int compared = 0;
  for (std::uint64_t seed = 1; seed <= 120; ++seed) {
    std::mt19937_64 rng(seed * 104729);
    const int n = 1 + static_cast<int>(rng() % 16);
    const int count = 2 + static_cast<int>(rng() % 40);
    const double step = 0.05 + 0.5 * static_cast<double>(rng() % 100) / 100.0;
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, count, step)) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    ToppraSettings st = randomSettings(rng);
    for (const bool guard : {true, false}) {
      for (const bool hull : {true, false}) {
        st.guard_between_gridpoints = guard;
        st.bound_acceleration_between_gridpoints = hull;
        INFO("seed " << seed << ", dof " << n << ", grid " << to_string(st.grid) << ", B " << st.num_gridpoints
                     << ", " << to_string(st.discretization) << ", guard " << guard << ", hull " << hull);
        const Toppra base(lim, st);
        ws.reserve(base.gridpointCount(p));
        const ToppraResult r0 = base.retime(p, ws);
        if (r0.status != ToppraStatus::kOk) continue;  // (the unscaled retiming is the premise of the law)
        const double t0 = r0.duration;
        for (const double k : {1e-8, 3e-7, 1e-6, 1e-4, 0.01, 0.3, 7.0, 1e3}) {
          RetimingLimits scaled = lim;
          scaled.velocity *= k;
          scaled.acceleration *= k * k;
          const ToppraResult r = Toppra(scaled, st).retime(p, ws);
          INFO("k " << k << ": " << to_string(r.status) << " at stage " << r.stage);
          REQUIRE(r.status == ToppraStatus::kOk);
          CHECK(r.duration * k == Approx(t0).epsilon(1e-8));
          ++compared;
        }
      }
    }
  }
  CHECK(compared >= 120 * 4 * 8 * 9 / 10);
}

TEST_CASE("tiny acceleration limits under ordinary velocity limits still retime, and never faster",
          "[toppra][scaling]") {
  // The failure seen in the pipeline: acceleration limits of 1e-6 rad/s^2 or less under ordinary velocity
  // limits, so that the acceleration rows and the velocity bound are many orders of magnitude apart. The
  // monotonicity is a law of the grid problem without the guard (whose uniform factor can shrink when a limit
  // tightens), as in "tighter limits never give a shorter duration".
  ToppraWorkspace ws(16);
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    std::mt19937_64 rng(seed * 15485863);
    const int n = 1 + static_cast<int>(rng() % 16);
    const int count = 2 + static_cast<int>(rng() % 40);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, count)) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    ToppraSettings st = randomSettings(rng);
    st.bound_acceleration_between_gridpoints = rng() % 2 == 0;
    for (const bool guard : {false, true}) {
      st.guard_between_gridpoints = guard;
      INFO("seed " << seed << ", dof " << n << ", grid " << to_string(st.grid) << ", B " << st.num_gridpoints
                   << ", " << to_string(st.discretization) << ", guard " << guard << ", hull "
                   << st.bound_acceleration_between_gridpoints);
      const Toppra base(lim, st);
      ws.reserve(base.gridpointCount(p));
      const ToppraResult r0 = base.retime(p, ws);
      REQUIRE(r0.status == ToppraStatus::kOk);
      double prev = r0.duration;
      for (const double k : {1e-3, 1e-6, 1e-9, 1e-12}) {
        RetimingLimits tiny = lim;
        tiny.acceleration *= k;
        const ToppraResult r = Toppra(tiny, st).retime(p, ws);
        INFO("acceleration times " << k << ": " << to_string(r.status) << " at stage " << r.stage);
        REQUIRE(r.status == ToppraStatus::kOk);
        if (!guard) CHECK(r.duration >= prev * (1.0 - 1e-9));
        prev = r.duration;
      }
    }
  }
}
