// The retimer against its frozen pre-rewrite copy (toppra_reference.hpp) on the same grid: controllable sets,
// velocity profile and duration agree within 1e-9 relative over many seeded random paths, dof, grids, grid modes,
// discretizations, guard and hull-row settings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "duet/trajectory/toppra.hpp"
#include "toppra_reference.hpp"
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

// Worst relative difference of the controllable sets hi_i, the squared speeds x_i = sdot_i^2 and the duration;
// entries near 0 (the ends, stops) are compared on the scale of the largest entry (1e-12 of it).
double worstDifference(const ToppraResult& r, const duet::test::ReferenceRetiming& ref) {
  double hmax = 0.0;
  double xmax = 0.0;
  for (std::size_t i = 0; i < ref.hi.size(); ++i) {
    hmax = std::max(hmax, ref.hi[i]);
    xmax = std::max(xmax, ref.x[i]);
  }
  double worst = std::abs(r.duration - ref.duration) / ref.duration;
  for (std::size_t i = 0; i < ref.hi.size(); ++i) {
    worst = std::max(worst, std::abs(r.controllable_hi[i] - ref.hi[i]) / (std::abs(ref.hi[i]) + 1e-12 * hmax));
    const double x = r.sdot[i] * r.sdot[i];
    worst = std::max(worst, std::abs(x - ref.x[i]) / (std::abs(ref.x[i]) + 1e-12 * xmax));
  }
  return worst;
}

}  // namespace

TEST_CASE("the retimer matches the reference solver within 1e-9 on random paths and settings", "[toppra][reference]") {
  ToppraWorkspace ws(16);
  int compared = 0;
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 1500; ++seed) {
    std::mt19937_64 rng(seed * 7919);
    const int n = 1 + static_cast<int>(rng() % 16);
    const int count = 2 + static_cast<int>(rng() % 40);
    const double step = 0.05 + 0.5 * static_cast<double>(rng() % 100) / 100.0;
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, count, step)) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    ToppraSettings st;
    st.grid = rng() % 2 == 0 ? GridMode::kKnots : GridMode::kUniform;
    st.discretization = rng() % 4 == 0 ? Discretization::kCollocation : Discretization::kInterpolation;
    st.num_gridpoints = rng() % 3 == 0 ? 0 : 3 + static_cast<int>(rng() % 400);
    st.guard_between_gridpoints = rng() % 3 != 0;
    st.bound_acceleration_between_gridpoints = rng() % 2 == 0;
    INFO("seed " << seed << ", dof " << n << ", grid " << to_string(st.grid) << ", B " << st.num_gridpoints << ", "
                 << to_string(st.discretization) << ", guard " << st.guard_between_gridpoints << ", hull "
                 << st.bound_acceleration_between_gridpoints);
    const Toppra toppra(lim, st);
    ws.reserve(toppra.gridpointCount(p));
    const ToppraResult r = toppra.retime(p, ws);
    const auto ref = duet::test::referenceRetime(p, lim, st, r.s, st.bound_acceleration_between_gridpoints);
    REQUIRE(ref.ok == (r.status == ToppraStatus::kOk));
    if (!ref.ok) continue;
    const double d = worstDifference(r, ref);
    CHECK(d <= 1e-9);
    worst = std::max(worst, d);
    ++compared;
  }
  CHECK(compared >= 1400);
  WARN("worst relative difference to the reference: " << worst << " over " << compared << " retimings");
}
