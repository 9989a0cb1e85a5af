#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "duet/trajectory/toppra.hpp"
#include "trajectory_test_util.hpp"

using duet::Discretization;
using duet::InvalidInputReason;
using duet::PathSpline;
using duet::PathStatus;
using duet::RetimingLimits;
using duet::Toppra;
using duet::ToppraSettings;
using duet::ToppraStatus;
using duet::ToppraWorkspace;

namespace {

RetimingLimits uniformLimits(int n, double v, double a) {
  RetimingLimits lim;
  lim.velocity = duet::VectorX::Constant(n, v);
  lim.acceleration = duet::VectorX::Constant(n, a);
  return lim;
}

// Rest-to-rest time-optimal duration of a straight move of length L under |v| <= vmax, |a| <= amax.
double bangBangTime(double length, double vmax, double amax) {
  if (length >= vmax * vmax / amax) return length / vmax + vmax / amax;  // accelerate, coast, decelerate
  return 2.0 * std::sqrt(length / amax);                                  // accelerate, decelerate
}

double retimeDuration(const PathSpline& p, const RetimingLimits& lim, ToppraSettings st = {}) {
  ToppraWorkspace ws;
  const auto res = Toppra(lim, st).retime(p, ws);
  REQUIRE(res.status == ToppraStatus::kOk);
  return res.duration;
}

}  // namespace

TEST_CASE("a one-joint straight move takes the analytic bang-bang-coast time within 0.5 percent", "[toppra]") {
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> ul(0.05, 4.0), uv(0.2, 3.0), ua(0.5, 20.0);
    const double length = ul(rng), v = uv(rng), a = ua(rng);
    // Collinear intermediate waypoints (the spline is still the straight line) on odd seeds.
    const int count = seed % 2 == 0 ? 2 : 5;
    Eigen::MatrixXd w(1, count);
    for (int k = 0; k < count; ++k) w(0, k) = 0.3 + length * std::pow(k / (count - 1.0), 1.0);
    PathSpline p;
    REQUIRE(p.build(w) == PathStatus::kOk);
    for (const auto disc : {Discretization::kInterpolation, Discretization::kCollocation}) {
      ToppraSettings st;
      st.discretization = disc;
      const double t = retimeDuration(p, uniformLimits(1, v, a), st);
      const double expect = bangBangTime(length, v, a);
      INFO("L " << length << " v " << v << " a " << a << " T " << t << " expected " << expect);
      CHECK(std::abs(t - expect) <= 0.005 * expect);
      CHECK(t >= expect * (1.0 - 1e-9));  // never faster than the true optimum
    }
  }
}

TEST_CASE("scaling velocity limits by k and acceleration limits by k squared divides the duration by k",
          "[toppra]") {
  // Theory: if q(t) is feasible for (v, a), q(k t) is feasible for (k v, k^2 a) and takes T / k; the discrete
  // problem is homogeneous in the same way (x scales by k^2), so the law holds to rounding.
  // Scaling both by k instead gives a duration between T / k (velocity-bound) and T / sqrt(k) (accel-bound).
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(seed % 14);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, 5 + static_cast<int>(rng() % 20))) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    const double t0 = retimeDuration(p, lim);
    for (const double k : {0.5, 2.0, 3.7}) {
      RetimingLimits exact = lim;
      exact.velocity *= k;
      exact.acceleration *= k * k;
      CHECK(retimeDuration(p, exact) == Approx(t0 / k).epsilon(1e-7));
      RetimingLimits both = lim;
      both.velocity *= k;
      both.acceleration *= k;
      const double tb = retimeDuration(p, both);
      const double fast = t0 / k;
      const double slow = t0 / std::sqrt(k);
      CHECK(tb >= std::min(fast, slow) * (1.0 - 1e-7));
      CHECK(tb <= std::max(fast, slow) * (1.0 + 1e-7));
    }
  }
}

TEST_CASE("every limit holds at every gridpoint of random 14-joint paths, at rest at both ends", "[toppra]") {
  ToppraWorkspace ws;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 14;
    const int count = 5 + static_cast<int>(rng() % 46);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, count)) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, n);
    ToppraSettings st;
    st.discretization = seed % 3 == 0 ? Discretization::kCollocation : Discretization::kInterpolation;
    st.num_gridpoints = seed % 2 == 0 ? 0 : 50 + static_cast<int>(rng() % 500);
    const auto res = Toppra(lim, st).retime(p, ws);
    REQUIRE(res.status == ToppraStatus::kOk);
    const auto num = static_cast<std::size_t>(res.num_gridpoints);
    REQUIRE(res.sdot.size() == num);
    CHECK(res.sdot.front() == 0.0);
    CHECK(res.sdot.back() == 0.0);
    CHECK(res.time.front() == 0.0);
    CHECK(res.duration == res.time.back());
    CHECK(res.duration > 0.0);
    Eigen::VectorXd q(n), dq(n), ddq(n), dq1(n), ddq1(n);
    const double tol = 1e-9;
    for (std::size_t i = 0; i < num; ++i) {
      const double sd = res.sdot[i];
      const double x = sd * sd;
      REQUIRE(std::isfinite(sd));
      REQUIRE(sd >= 0.0);
      CHECK(x <= res.controllable_hi[i] * (1 + 1e-12) + 1e-15);
      if (i > 0) CHECK(res.time[i] > res.time[i - 1]);
      p.evaluate(res.s[i], q, dq, ddq);
      for (int j = 0; j < n; ++j) CHECK(std::abs(dq[j] * sd) <= lim.velocity[j] * (1 + tol));
      if (i + 1 == num) break;
      const double u = res.sddot[i];
      const double sd1 = res.sdot[i + 1];
      // Consistency of the constant-acceleration interval: x_{i+1} = x_i + 2 ds u_i.
      CHECK(sd1 * sd1 == Approx(x + 2.0 * (res.s[i + 1] - res.s[i]) * u).margin(1e-9));
      for (int j = 0; j < n; ++j) CHECK(std::abs(dq[j] * u + ddq[j] * x) <= lim.acceleration[j] * (1 + tol));
      if (st.discretization == Discretization::kInterpolation) {
        p.evaluate(res.s[i + 1], q, dq1, ddq1);  // left limit at s_{i+1}: still u_i
        for (int j = 0; j < n; ++j) {
          CHECK(std::abs(dq1[j] * u + ddq1[j] * sd1 * sd1) <= lim.acceleration[j] * (1 + 1e-7));
        }
      }
    }
  }
}

TEST_CASE("tighter limits never give a shorter duration", "[toppra]") {
  // A law of the TOPP-RA grid problem itself; the between-gridpoint guard (a uniform slow-down computed from the
  // result) is switched off because its factor can shrink when a limit tightens.
  ToppraSettings raw;
  raw.guard_between_gridpoints = false;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 14;
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, 5 + static_cast<int>(rng() % 30))) == PathStatus::kOk);
    RetimingLimits lim = duet::test::randomLimits(rng, n);
    double prev = retimeDuration(p, lim, raw);
    std::uniform_real_distribution<double> shrink(0.5, 1.0);
    for (int step = 0; step < 5; ++step) {
      const auto j = static_cast<int>(rng() % n);
      if (rng() % 2 == 0) {
        lim.velocity[j] *= shrink(rng);
      } else {
        lim.acceleration[j] *= shrink(rng);
      }
      const double t = retimeDuration(p, lim, raw);
      CHECK(t >= prev * (1.0 - 1e-9));
      prev = t;
    }
  }
}

TEST_CASE("a denser grid converges: durations at 1001 and 4001 gridpoints agree within 1 percent", "[toppra]") {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, 14, 30)) == PathStatus::kOk);
    const RetimingLimits lim = duet::test::randomLimits(rng, 14);
    ToppraSettings a, b;
    a.num_gridpoints = 1001;
    b.num_gridpoints = 4001;
    const double ta = retimeDuration(p, lim, a);
    const double tb = retimeDuration(p, lim, b);
    CHECK(std::abs(ta - tb) <= 0.01 * tb);  // grid error O(1/N) plus the guard's slow-down (<= 0.9 %)
  }
}

TEST_CASE("bad retiming inputs give a clear status and reason", "[toppra]") {
  std::mt19937_64 rng(5);
  PathSpline p;
  REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, 3, 6)) == PathStatus::kOk);
  ToppraWorkspace ws;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto reason = [&](RetimingLimits lim, ToppraSettings st = {}) {
    const auto res = Toppra(std::move(lim), st).retime(p, ws);
    CHECK(res.status == ToppraStatus::kInvalidInput);
    return res.reason;
  };
  CHECK(reason(uniformLimits(4, 1, 1)) == InvalidInputReason::kDimensionMismatch);
  CHECK(reason(uniformLimits(2, 1, 1)) == InvalidInputReason::kDimensionMismatch);
  RetimingLimits lim = uniformLimits(3, 1, 1);
  lim.velocity[1] = nan;
  CHECK(reason(lim) == InvalidInputReason::kNonFiniteLimit);
  lim = uniformLimits(3, 1, 1);
  lim.acceleration[2] = std::numeric_limits<double>::infinity();
  CHECK(reason(lim) == InvalidInputReason::kNonFiniteLimit);
  lim = uniformLimits(3, 1, 1);
  lim.velocity[0] = 0.0;
  CHECK(reason(lim) == InvalidInputReason::kNonPositiveLimit);
  lim = uniformLimits(3, 1, 1);
  lim.acceleration[1] = -2.0;
  {
    const auto res = Toppra(lim).retime(p, ws);
    CHECK(res.reason == InvalidInputReason::kNonPositiveLimit);
    CHECK(res.joint == 1);
  }
  ToppraSettings st;
  st.num_gridpoints = 2;
  CHECK(reason(uniformLimits(3, 1, 1), st) == InvalidInputReason::kTooFewGridpoints);
  st.num_gridpoints = -5;
  CHECK(reason(uniformLimits(3, 1, 1), st) == InvalidInputReason::kTooFewGridpoints);
  st = {};
  st.velocity_scale = 1.5;
  CHECK(reason(uniformLimits(3, 1, 1), st) == InvalidInputReason::kBadSafetyFactor);
  st.velocity_scale = nan;
  CHECK(reason(uniformLimits(3, 1, 1), st) == InvalidInputReason::kBadSafetyFactor);
  st = {};
  st.acceleration_scale = 0.0;
  CHECK(reason(uniformLimits(3, 1, 1), st) == InvalidInputReason::kBadSafetyFactor);

  PathSpline empty;  // never built
  CHECK(Toppra(uniformLimits(3, 1, 1)).retime(empty, ws).reason == InvalidInputReason::kPathNotBuilt);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Random(3, 4);
  bad(0, 0) = nan;
  CHECK(empty.build(bad) == PathStatus::kNonFiniteWaypoint);
  CHECK(Toppra(uniformLimits(3, 1, 1)).retime(empty, ws).reason == InvalidInputReason::kPathNotBuilt);
  CHECK(empty.build(Eigen::MatrixXd::Random(3, 1)) == PathStatus::kTooFewWaypoints);
  CHECK(Toppra(uniformLimits(3, 1, 1)).retime(empty, ws).reason == InvalidInputReason::kPathNotBuilt);

  for (auto s : {ToppraStatus::kOk, ToppraStatus::kZeroLengthPath, ToppraStatus::kInvalidInput,
                 ToppraStatus::kInfeasibleAtStage, ToppraStatus::kStalledAtStage}) {
    CHECK(std::string(duet::to_string(s)).size() > 1);
  }
  for (auto r : {InvalidInputReason::kNone, InvalidInputReason::kPathNotBuilt, InvalidInputReason::kDimensionMismatch,
                 InvalidInputReason::kNonFiniteLimit, InvalidInputReason::kNonPositiveLimit,
                 InvalidInputReason::kTooFewGridpoints, InvalidInputReason::kBadSafetyFactor}) {
    CHECK(std::string(duet::to_string(r)).size() > 1);
  }
}

TEST_CASE("a zero-length path retimes to a single gridpoint of zero duration", "[toppra]") {
  Eigen::MatrixXd w(2, 5);
  w.colwise() = Eigen::Vector2d(0.4, -1.0);
  PathSpline p;
  REQUIRE(p.build(w) == PathStatus::kZeroLength);
  ToppraWorkspace ws;
  const auto res = Toppra(uniformLimits(2, 1, 1)).retime(p, ws);
  CHECK(res.status == ToppraStatus::kZeroLengthPath);
  CHECK(res.num_gridpoints == 1);
  CHECK(res.duration == 0.0);
}

TEST_CASE("a one-joint path that reverses direction retimes with a stop at the reversal", "[toppra]") {
  Eigen::MatrixXd w(1, 3);
  w << 0.0, 1.0, 0.0;  // chord length 2; the natural spline overshoots a little and turns back
  PathSpline p;
  REQUIRE(p.build(w) == PathStatus::kOk);
  ToppraWorkspace ws;
  const auto res = Toppra(uniformLimits(1, 1.0, 2.0)).retime(p, ws);
  REQUIRE(res.status == ToppraStatus::kOk);
  CHECK(res.duration > 2.0 * bangBangTime(1.0, 1.0, 2.0) * 0.99);
}

TEST_CASE("retiming within the reserved size allocates nothing", "[toppra][alloc]") {
  std::mt19937_64 rng(11);
  PathSpline p;
  REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, 14, 30)) == PathStatus::kOk);
  ToppraSettings st;
  st.num_gridpoints = 1000;
  const Toppra toppra(duet::test::randomLimits(rng, 14), st);
  ToppraWorkspace ws(toppra.gridpointCount(p));  // the knot grid: 1000 plus up to one point per knot
  REQUIRE(toppra.retime(p, ws).status == ToppraStatus::kOk);  // warm-up
  duet::test::AllocationScope scope;
  double total = 0.0;
  for (int k = 0; k < 5; ++k) total += toppra.retime(p, ws).duration;
  CHECK(scope.allocations() == 0);
  CHECK(total > 0.0);
}
