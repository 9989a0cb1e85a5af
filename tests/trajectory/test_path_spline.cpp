#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "duet/trajectory/path_spline.hpp"
#include "trajectory_test_util.hpp"

using duet::PathSpline;
using duet::PathStatus;

namespace {

struct Eval {
  Eigen::VectorXd q, dq, ddq;
  explicit Eval(int n) : q(n), dq(n), ddq(n) {}
};

Eval at(const PathSpline& p, double s) {
  Eval e(p.dof());
  p.evaluate(s, e.q, e.dq, e.ddq);
  return e;
}

}  // namespace

TEST_CASE("the spline passes through every waypoint at its chord-length knot", "[path_spline]") {
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(seed % 16);
    const int count = 2 + static_cast<int>(rng() % 49);
    const Eigen::MatrixXd w = duet::test::randomWalkWaypoints(rng, n, count);
    PathSpline p;
    REQUIRE(p.build(w) == PathStatus::kOk);
    REQUIRE(static_cast<int>(p.knots().size()) == count);
    double chord = 0.0;
    for (int k = 0; k < count; ++k) {
      if (k > 0) chord += (w.col(k) - w.col(k - 1)).norm();
      CHECK(p.knots()[k] == Approx(chord).epsilon(1e-12));
      CHECK((at(p, p.knots()[k]).q - w.col(k)).norm() < 1e-9);
    }
    CHECK(p.length() == Approx(chord).epsilon(1e-12));
  }
}

TEST_CASE("the spline is C2 at interior knots and has natural ends", "[path_spline]") {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(seed % 16);
    const int count = 3 + static_cast<int>(rng() % 30);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, count)) == PathStatus::kOk);
    // One-sided values at each interior knot, from the segments on either side.
    Eigen::VectorXd ql(n), dql(n), ddql(n), qr(n), dqr(n), ddqr(n);
    for (int k = 1; k + 1 < count; ++k) {
      const double s = p.knots()[k];
      p.evaluateInSegment(k - 1, s, ql.data(), dql.data(), ddql.data());
      p.evaluateInSegment(k, s, qr.data(), dqr.data(), ddqr.data());
      CHECK((ql - qr).norm() < 1e-10);
      CHECK((dql - dqr).norm() < 1e-9 * (1.0 + dqr.norm()));
      CHECK((ddql - ddqr).norm() < 1e-8 * (1.0 + ddqr.norm()));
    }
    CHECK(at(p, 0.0).ddq.norm() < 1e-12);
    CHECK(at(p, p.length()).ddq.norm() < 1e-9);
  }
}

TEST_CASE("spline derivatives agree with central differences of the spline", "[path_spline]") {
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(seed % 16);
    PathSpline p;
    REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, n, 2 + static_cast<int>(rng() % 20))) == PathStatus::kOk);
    std::uniform_real_distribution<double> us(0.01, 0.99);
    for (int trial = 0; trial < 20; ++trial) {
      const double s = us(rng) * p.length();
      const double h = 1e-5;
      const Eval c = at(p, s);
      const Eval m = at(p, s - h);
      const Eval pl = at(p, s + h);
      CHECK(((pl.q - m.q) / (2 * h) - c.dq).norm() < 1e-5 * (1.0 + c.dq.norm()));
      CHECK(((pl.dq - m.dq) / (2 * h) - c.ddq).norm() < 1e-4 * (1.0 + c.ddq.norm()));
    }
  }
}

TEST_CASE("collinear monotone waypoints give the straight line at unit speed", "[path_spline]") {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 1 + trial % 16;
    Eigen::VectorXd dir = Eigen::VectorXd::Random(n).normalized();
    Eigen::VectorXd start = Eigen::VectorXd::Random(n);
    const int count = 2 + trial;
    Eigen::MatrixXd w(n, count);
    double s = 0.0;
    std::uniform_real_distribution<double> step(0.05, 1.0);
    for (int k = 0; k < count; ++k) {
      if (k > 0) s += step(rng);
      w.col(k) = start + s * dir;
    }
    PathSpline p;
    REQUIRE(p.build(w) == PathStatus::kOk);
    for (int i = 0; i <= 50; ++i) {
      const double si = p.length() * i / 50.0;
      const Eval e = at(p, si);
      CHECK((e.q - (start + si * dir)).norm() < 1e-9);
      CHECK((e.dq - dir).norm() < 1e-9);
      CHECK(e.ddq.norm() < 1e-8);
    }
  }
}

TEST_CASE("duplicate consecutive waypoints are dropped and do not change the spline", "[path_spline]") {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    const int n = 1 + static_cast<int>(seed % 16);
    const Eigen::MatrixXd w = duet::test::randomWalkWaypoints(rng, n, 8);
    Eigen::MatrixXd dup(n, 12);
    const int src[12] = {0, 0, 1, 2, 2, 2, 3, 4, 5, 6, 7, 7};
    for (int k = 0; k < 12; ++k) dup.col(k) = w.col(src[k]);
    PathSpline a, b;
    REQUIRE(a.build(w) == PathStatus::kOk);
    REQUIRE(b.build(dup) == PathStatus::kOk);
    CHECK(b.droppedWaypoints() == 4);
    CHECK(b.length() == Approx(a.length()));
    for (int i = 0; i <= 20; ++i) {
      const double s = a.length() * i / 20.0;
      CHECK((at(a, s).q - at(b, s).q).norm() < 1e-12);
    }
  }
}

TEST_CASE("bad waypoints give a clear status and an unusable spline", "[path_spline]") {
  PathSpline p;
  Eigen::MatrixXd w = Eigen::MatrixXd::Random(3, 5);
  w(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK(p.build(w) == PathStatus::kNonFiniteWaypoint);
  CHECK_FALSE(p.valid());
  w(1, 2) = std::numeric_limits<double>::infinity();
  CHECK(p.build(w) == PathStatus::kNonFiniteWaypoint);
  CHECK(p.build(Eigen::MatrixXd::Random(3, 1)) == PathStatus::kTooFewWaypoints);
  CHECK(p.build(Eigen::MatrixXd::Random(3, 0)) == PathStatus::kTooFewWaypoints);
  CHECK(p.build(Eigen::MatrixXd::Random(0, 4)) == PathStatus::kBadDimension);
  CHECK(p.build(Eigen::MatrixXd::Random(17, 4)) == PathStatus::kBadDimension);
  CHECK_FALSE(p.valid());
  for (auto st : {PathStatus::kOk, PathStatus::kZeroLength, PathStatus::kTooFewWaypoints, PathStatus::kBadDimension,
                  PathStatus::kNonFiniteWaypoint}) {
    CHECK(std::string(duet::to_string(st)).size() > 1);
  }
}

TEST_CASE("all-duplicate waypoints build a usable constant path of length zero", "[path_spline]") {
  Eigen::MatrixXd w(4, 6);
  w.colwise() = Eigen::Vector4d(0.1, -0.2, 0.3, 1.0);
  PathSpline p;
  REQUIRE(p.build(w) == PathStatus::kZeroLength);
  REQUIRE(p.valid());
  CHECK(p.length() == 0.0);
  const Eval e = at(p, 0.5);
  CHECK((e.q - w.col(0)).norm() == 0.0);
  CHECK(e.dq.norm() == 0.0);
  CHECK(e.ddq.norm() == 0.0);
}

TEST_CASE("spline evaluation allocates nothing", "[path_spline][alloc]") {
  std::mt19937_64 rng(3);
  PathSpline p;
  REQUIRE(p.build(duet::test::randomWalkWaypoints(rng, 14, 30)) == PathStatus::kOk);
  duet::VectorX q(14), dq(14), ddq(14);
  double sum = 0.0;
  duet::test::AllocationScope scope;
  for (int i = 0; i <= 100; ++i) {
    p.evaluate(p.length() * i / 100.0, q, dq, ddq);
    p.position(p.length() * i / 100.0, q);
    sum += q[0] + dq[0] + ddq[0];
  }
  CHECK(scope.allocations() == 0);
  CHECK(std::isfinite(sum));
}
