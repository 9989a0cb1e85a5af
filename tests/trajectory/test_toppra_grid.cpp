// Laws of the knot grid (GridMode::kKnots): every spline knot is a gridpoint, the grid is strictly increasing with
// intervals no longer than the uniform spacing, its size within the documented bound, and the limits hold between
// gridpoints (dense samples) even without the uniform slow-down of the guard.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "alloc_counter.hpp"
#include "duet/trajectory/tolerances.hpp"
#include "duet/trajectory/toppra.hpp"
#include "trajectory_test_util.hpp"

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

// Waypoints drawn independently in [-2, 2] per joint: a path of sharp corners (the worst case for the spline's
// curvature and its third-derivative jumps at the knots).
Eigen::MatrixXd cornerWaypoints(std::mt19937_64& rng, int dof, int count) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd w(dof, count);
  for (int k = 0; k < count; ++k)
    for (int j = 0; j < dof; ++j) w(j, k) = u(rng);
  return w;
}

// Waypoints of a random walk whose step length varies by orders of magnitude (clustered knots, as in the
// engine's densified paths next to long shortcut segments).
Eigen::MatrixXd clusteredWaypoints(std::mt19937_64& rng, int dof, int count) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> logstep(-4.0, 0.0);
  Eigen::MatrixXd w(dof, count);
  for (int j = 0; j < dof; ++j) w(j, 0) = u(rng);
  for (int k = 1; k < count; ++k) {
    const double step = std::pow(10.0, logstep(rng));
    for (int j = 0; j < dof; ++j) w(j, k) = w(j, k - 1) + step * u(rng);
  }
  return w;
}

// Worst |qd_j| / v_j and |qdd_j| / a_j over `per` evenly spaced samples inside every interval (ends included), from
// the result's piecewise-constant path acceleration: x(s) = x_i + 2 u_i (s - s_i), qd = q' sdot, qdd = q' u + q'' x.
std::pair<double, double> denseRatios(const PathSpline& p, const ToppraResult& r, const RetimingLimits& lim, int per) {
  const int n = p.dof();
  Eigen::VectorXd q(n), dq(n), ddq(n);
  double worst_v = 0.0, worst_a = 0.0;
  for (std::size_t i = 0; i + 1 < r.s.size(); ++i) {
    const double ds = r.s[i + 1] - r.s[i];
    const double x0 = r.sdot[i] * r.sdot[i];
    const double u = r.sddot[i];
    for (int k = 0; k <= per; ++k) {
      const double tau = ds * k / per;
      const double x = std::max(0.0, x0 + 2.0 * u * tau);
      // Evaluate inside interval i's own cubic (at the right end, the left limit).
      const int seg = p.findSegment(r.s[i] + 0.5 * ds);
      p.evaluateInSegment(seg, r.s[i] + tau, q.data(), dq.data(), ddq.data());
      for (int j = 0; j < n; ++j) {
        worst_v = std::max(worst_v, std::abs(dq[j]) * std::sqrt(x) / lim.velocity[j]);
        worst_a = std::max(worst_a, std::abs(dq[j] * u + ddq[j] * x) / lim.acceleration[j]);
      }
    }
  }
  return {worst_v, worst_a};
}

}  // namespace

TEST_CASE("every knot is a gridpoint, the grid strictly increases and its size is within the documented bound",
          "[toppra][grid]") {
  ToppraWorkspace ws;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(rng() % 14);
    // Up to 4500 waypoints: beyond the automatic cap of 4001 the grid is the knots alone.
    const int count = seed % 8 == 0 ? 3000 + static_cast<int>(rng() % 1500) : 2 + static_cast<int>(rng() % 200);
    PathSpline p;
    const Eigen::MatrixXd w = seed % 2 == 0 ? clusteredWaypoints(rng, n, count) : cornerWaypoints(rng, n, count);
    REQUIRE(p.build(w) == PathStatus::kOk);
    ToppraSettings st;
    st.num_gridpoints = seed % 3 == 0 ? 3 + static_cast<int>(rng() % 2000) : 0;
    const Toppra toppra(duet::test::randomLimits(rng, n), st);
    const ToppraResult r = toppra.retime(p, ws);
    REQUIRE(r.status == ToppraStatus::kOk);
    const auto knots = p.knots();
    const auto K = static_cast<int>(knots.size());
    const int N = r.num_gridpoints;
    CHECK(N == toppra.gridpointCount(p));
    REQUIRE(r.s.size() == static_cast<std::size_t>(N));
    CHECK(r.s.front() == 0.0);
    CHECK(r.s.back() == p.length());
    for (std::size_t i = 0; i + 1 < r.s.size(); ++i) REQUIRE(r.s[i] < r.s[i + 1]);
    // Every knot appears exactly (merge walk over both increasing sequences).
    std::size_t g = 0;
    int found = 0;
    for (const double k : knots) {
      while (g < r.s.size() && r.s[g] < k) ++g;
      if (g < r.s.size() && r.s[g] == k) ++found;
    }
    CHECK(found == K);
    // Count bound and spacing: explicit B gives B <= N <= B + K - 1 and spacing <= L / (B - 1); automatic mode
    // gives N <= max(kAutoMaxGridpoints, K).
    double max_ds = 0.0;
    for (std::size_t i = 0; i + 1 < r.s.size(); ++i) max_ds = std::max(max_ds, r.s[i + 1] - r.s[i]);
    if (st.num_gridpoints > 0) {
      const int b = st.num_gridpoints;
      CHECK(N >= b);
      CHECK(N <= b + K - 1);
      CHECK(max_ds <= p.length() / (b - 1) * (1.0 + 1e-9));
    } else {
      CHECK(N <= std::max(ToppraSettings::kAutoMaxGridpoints, K));
      CHECK(N >= std::min(ToppraSettings::kAutoMinGridpoints, ToppraSettings::kAutoMaxGridpoints - K));
      if (K >= ToppraSettings::kAutoMaxGridpoints) CHECK(N == K);
    }
  }
}

TEST_CASE("without the guard's slow-down the limits hold between gridpoints within the documented tolerance",
          "[toppra][grid]") {
  // Dense samples (20 per interval) of unguarded results on sharp-corner paths: the velocity bound covers every
  // interval (ends, interior peaks, midpoints), the acceleration is a quadratic per interval whose interior
  // bulge is what remains (trajectory_tol::kUnguardedBetweenGridpoints). With the guard the excess is rounding.
  ToppraWorkspace ws;
  double worst_raw = 0.0;
  double worst_guarded = 0.0;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed + 100);
    const int n = 14;
    PathSpline p;
    const int count = 3 + static_cast<int>(rng() % 30);
    REQUIRE(p.build(seed % 2 == 0 ? cornerWaypoints(rng, n, count) : clusteredWaypoints(rng, n, 20 * count)) ==
            PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    ToppraSettings raw;
    raw.guard_between_gridpoints = false;
    const ToppraResult rr = Toppra(lim, raw).retime(p, ws);
    REQUIRE(rr.status == ToppraStatus::kOk);
    const auto [rv, ra] = denseRatios(p, rr, lim, 20);
    // On the corner paths. On the clustered paths (consecutive segments differing 10^4 in length) the
    // acceleration bulge inside short intervals reaches several times the limit unguarded (velocity ~0.7 %;
    // docs/trajectory.md): there only the guard keeps the limits.
    if (seed % 2 == 0) {
      CHECK(rv <= 1.0 + duet::trajectory_tol::kUnguardedBetweenGridpoints);
      CHECK(ra <= 1.0 + duet::trajectory_tol::kUnguardedBetweenGridpoints);
      CHECK(rr.guard_acceleration_ratio <= 1.0 + duet::trajectory_tol::kUnguardedBetweenGridpoints);
      worst_raw = std::max({worst_raw, rv, ra});
    }

    const ToppraResult rg = Toppra(lim).retime(p, ws);
    REQUIRE(rg.status == ToppraStatus::kOk);
    // The guard's acceleration and velocity maxima are exact on the knot grid (the vertex and the roots of each
    // interval's acceleration quadratic).
    const auto [gv, ga] = denseRatios(p, rg, lim, 20);
    CHECK(ga <= 1.0 + 1e-9);
    CHECK(gv <= 1.0 + 1e-6);
    worst_guarded = std::max({worst_guarded, gv, ga});
  }
  WARN("worst dense-sampled limit ratio: unguarded (corner paths) " << worst_raw << ", guarded " << worst_guarded);
}

TEST_CASE("with the hull rows the acceleration holds between gridpoints without any slow-down, at little cost",
          "[toppra][grid]") {
  // Knot grid, guard off: every interval lies in one cubic, so the hull rows bound its whole acceleration
  // quadratic; 50 samples per interval on sharp-corner and clustered paths (where the bulge without them reaches
  // several times the limit), coarse and automatic grids. On average its duration is far closer to the plain
  // rows' unguarded one (which exceeds the limits in between) than the guard's uniform slow-down of it.
  ToppraWorkspace ws;
  double worst_a = 0.0;
  double sum_hull = 0.0;
  double sum_guard = 0.0;
  int cases = 0;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed + 300);
    const int n = 1 + static_cast<int>(rng() % 16);
    PathSpline p;
    const int count = 3 + static_cast<int>(rng() % 30);
    REQUIRE(p.build(seed % 2 == 0 ? cornerWaypoints(rng, n, count) : clusteredWaypoints(rng, n, 20 * count)) ==
            PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    for (const int b : {0, 100}) {
      ToppraSettings st;
      st.num_gridpoints = b;
      st.guard_between_gridpoints = false;
      const ToppraResult rh = Toppra(lim, st).retime(p, ws);
      REQUIRE(rh.status == ToppraStatus::kOk);
      const double t_hull = rh.duration;
      const auto [hv, ha] = denseRatios(p, rh, lim, 50);
      CHECK(ha <= 1.0 + 1e-9);
      worst_a = std::max(worst_a, ha);
      st.bound_acceleration_between_gridpoints = false;
      const double t_plain = Toppra(lim, st).retime(p, ws).duration;
      st.guard_between_gridpoints = true;
      const double t_guard = Toppra(lim, st).retime(p, ws).duration;
      sum_hull += t_hull / t_plain;
      sum_guard += t_guard / t_plain;
      ++cases;
    }
  }
  CHECK(sum_hull / cases < 1.0 + 0.25 * (sum_guard / cases - 1.0));
  WARN("hull rows: worst dense acceleration ratio " << worst_a << ", mean duration over the plain rows' "
                                                    << sum_hull / cases << " (guard's uniform slow-down "
                                                    << sum_guard / cases << ")");
}

TEST_CASE("the knot grid is not slower than the uniform grid on average", "[toppra][grid]") {
  ToppraWorkspace ws;
  double sum_ratio = 0.0;
  const int cases = 20;
  for (std::uint64_t seed = 1; seed <= cases; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed + 300);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, 14, 5 + static_cast<int>(rng() % 40))) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, 14);
    ToppraSettings uniform;
    uniform.grid = GridMode::kUniform;
    const ToppraResult ru = Toppra(lim, uniform).retime(p, ws);
    REQUIRE(ru.status == ToppraStatus::kOk);
    const double tu = ru.duration;
    CHECK(ru.num_gridpoints == Toppra(lim, uniform).gridpointCount(p));
    const ToppraResult rk = Toppra(lim).retime(p, ws);
    REQUIRE(rk.status == ToppraStatus::kOk);
    sum_ratio += rk.duration / tu;
  }
  CHECK(sum_ratio / cases <= 1.0);
}

TEST_CASE("retiming on the knot grid within the reserved gridpoint count allocates nothing", "[toppra][grid][alloc]") {
  std::mt19937_64 rng(12);
  PathSpline p;
  REQUIRE(p.build(clusteredWaypoints(rng, 14, 600)) == PathStatus::kOk);
  for (const int b : {0, 300, 2000}) {
    INFO("num_gridpoints " << b);
    ToppraSettings st;
    st.num_gridpoints = b;
    const Toppra toppra(duet::test::randomLimits(rng, 14), st);
    ToppraWorkspace ws(toppra.gridpointCount(p));
    const int capacity = ws.capacity();
    REQUIRE(toppra.retime(p, ws).status == ToppraStatus::kOk);
    duet::test::AllocationScope scope;
    double total = 0.0;
    for (int k = 0; k < 3; ++k) total += toppra.retime(p, ws).duration;
    CHECK(scope.allocations() == 0);
    CHECK(ws.capacity() == capacity);
    CHECK(total > 0.0);
  }
}

TEST_CASE("a short last or first segment after a turn-back is crossed in bounded time on the knot grid",
          "[toppra][grid]") {
  // The path turns back just before its end (or just after its start): the spline nearly stops at that knot.
  // The greedy forward pass used to arrive at rest (sdot ~ 0) at the gridpoint before the last, and the last
  // interval, at rest at both ends, took 2 h / (sdot_i + sdot_i+1) = unbounded time (a UR5 path retimed to
  // 9.6e6 s). With the interior reach rule of the backward pass the duration must stay close to the uniform
  // grid's.
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 6);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd d(n);
    for (int i = 0; i < n; ++i) d[i] = u(rng);
    d.normalize();
    const double back = 0.005 + 0.02 * std::abs(u(rng));
    Eigen::MatrixXd w(n, 3);
    if (trial % 2 == 0) {  // out, then a short way back at the end
      w.col(0).setZero();
      w.col(1) = d;
      w.col(2) = d * (1.0 - back);
    } else {  // a short way out at the start, then back and on
      w.col(0).setZero();
      w.col(1) = d * back;
      w.col(2) = -d;
    }
    PathSpline p;
    REQUIRE(p.build(w) == PathStatus::kOk);
    const RetimingLimits limits = duet::test::randomLimits(rng, n);
    double duration[2] = {0.0, 0.0};
    for (int mode = 0; mode < 2; ++mode) {
      ToppraSettings st;
      st.grid = mode == 0 ? GridMode::kKnots : GridMode::kUniform;
      st.num_gridpoints = 4;  // coarse: the short segment is a single interval
      ToppraWorkspace ws(Toppra(limits, st).gridpointCount(p));
      const ToppraResult r = Toppra(limits, st).retime(p, ws);
      REQUIRE(r.status == ToppraStatus::kOk);
      duration[mode] = r.time.back();
    }
    INFO("trial " << trial << ": knots " << duration[0] << " s, uniform " << duration[1] << " s");
    CHECK(std::isfinite(duration[0]));
    CHECK(duration[0] < 3.0 * duration[1]);
  }
}
