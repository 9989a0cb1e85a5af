#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "duet/trajectory/trajectory.hpp"
#include "trajectory_test_util.hpp"

using duet::Discretization;
using duet::LimitCheckStatus;
using duet::PathSpline;
using duet::PathStatus;
using duet::RetimingLimits;
using duet::Toppra;
using duet::ToppraSettings;
using duet::ToppraStatus;
using duet::ToppraWorkspace;
using duet::Trajectory;
using duet::TrajectoryStatus;

namespace {

struct Samples {
  std::vector<double> t;
  Eigen::MatrixXd q, qd, qdd;
};

Samples sampleAll(const Trajectory& traj, double rate = duet::kDefaultControlRate) {
  Samples s;
  const int count = traj.sampleCount(rate);
  s.t.resize(static_cast<std::size_t>(count));
  s.q.resize(traj.dof(), count);
  s.qd.resize(traj.dof(), count);
  s.qdd.resize(traj.dof(), count);
  REQUIRE(traj.sampleAtRate(s.t, s.q, s.qd, s.qdd, rate) == TrajectoryStatus::kOk);
  return s;
}

// A random 14-joint path retimed with the given settings.
struct Case {
  PathSpline path;
  RetimingLimits limits;
  Trajectory traj;
  Eigen::MatrixXd waypoints;
};

void makeCase(std::uint64_t seed, const ToppraSettings& st, Case& c, int dof = 14) {
  std::mt19937_64 rng(seed);
  c.waypoints = duet::test::randomWalkWaypoints(rng, dof, 5 + static_cast<int>(rng() % 46));
  REQUIRE(c.path.build(c.waypoints) == PathStatus::kOk);
  c.limits = duet::test::randomLimits(rng, dof);
  ToppraWorkspace ws;
  const auto res = Toppra(c.limits, st).retime(c.path, ws);
  REQUIRE(res.status == ToppraStatus::kOk);
  REQUIRE(c.traj.assign(c.path, res) == TrajectoryStatus::kOk);
  REQUIRE(c.traj.duration() == Approx(res.duration));
}

}  // namespace

TEST_CASE("sampled positions lie on the path and the trajectory is rest to rest", "[trajectory]") {
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    INFO("seed " << seed);
    Case c;
    makeCase(seed, {}, c);
    const Samples s = sampleAll(c.traj);
    const auto count = static_cast<Eigen::Index>(s.t.size());
    CHECK(s.t.back() == c.traj.duration());
    CHECK((s.q.col(0) - c.waypoints.col(0)).norm() < 1e-9);
    CHECK((s.q.col(count - 1) - c.waypoints.col(c.waypoints.cols() - 1)).norm() < 1e-9);
    CHECK(s.qd.col(0).norm() == 0.0);
    CHECK(s.qd.col(count - 1).norm() < 1e-12);
    CHECK(c.traj.s(0.0) == 0.0);
    CHECK(c.traj.s(c.traj.duration()) == Approx(c.path.length()).epsilon(1e-12));
    Eigen::VectorXd q(14);
    double prev_s = -1.0;
    for (Eigen::Index k = 0; k < count; ++k) {
      const double sk = c.traj.s(s.t[k]);
      CHECK(sk >= prev_s);
      CHECK(c.traj.sdot(s.t[k]) >= 0.0);
      prev_s = sk;
      c.path.position(sk, q);
      CHECK((q - s.q.col(k)).norm() < 1e-12);
    }
    // Times: k / rate, then exactly T, strictly increasing.
    for (Eigen::Index k = 1; k < count; ++k) {
      CHECK(s.t[k] > s.t[k - 1]);
      if (k + 1 < count) CHECK(s.t[k] == Approx(static_cast<double>(k) / duet::kDefaultControlRate).epsilon(1e-12));
    }
    CHECK(s.t[count - 1] - s.t[count - 2] <= 1.0 / duet::kDefaultControlRate + 1e-12);
  }
}

TEST_CASE("sampled velocities and accelerations are the time derivatives of sampled positions", "[trajectory]") {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    INFO("seed " << seed);
    Case c;
    makeCase(seed, {}, c);
    const auto grid = c.traj.gridTimes();
    Eigen::VectorXd q0(14), q1(14), qd(14), qdd(14), qd0(14), qd1(14), tmp(14);
    std::mt19937_64 rng(seed);
    for (int trial = 0; trial < 100; ++trial) {
      // Midpoint of a random grid interval, where s(t) is a smooth quadratic.
      const auto i = static_cast<std::size_t>(rng() % (grid.size() - 1));
      const double t = 0.5 * (grid[i] + grid[i + 1]);
      const double h = 1e-3 * (grid[i + 1] - grid[i]);
      c.traj.sample(t, tmp, qd, qdd);
      c.traj.sample(t - h, q0, qd0, tmp);
      c.traj.sample(t + h, q1, qd1, tmp);
      CHECK(((q1 - q0) / (2 * h) - qd).norm() <= 1e-5 * (1.0 + qd.norm()));
      CHECK(((qd1 - qd0) / (2 * h) - qdd).norm() <= 1e-4 * (1.0 + qdd.norm()));
    }
  }
}

TEST_CASE("sampled trajectories respect the limits within the documented tolerance", "[trajectory]") {
  // With the guard on (default), every 1 kHz sample is within the limits up to rounding, for both
  // discretizations and even on a coarse grid. Without the guard the excess between gridpoints is measured and
  // must stay small for the default interpolation scheme on the default grid.
  // Measured unguarded worst on these seeds (14 joints, default 1001+ gridpoints): about 1 % (velocity);
  // docs/trajectory.md lists it. 2 % leaves margin.
  constexpr double kUnguardedTolerance = 0.02;
  double worst_default = 0.0;
  double worst_coarse = 0.0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    INFO("seed " << seed);
    Case c;
    makeCase(seed, {}, c);
    const Samples s = sampleAll(c.traj);
    const auto rep = duet::checkSampledLimits(s.t, s.qd, s.qdd, c.limits);
    INFO("first violation: joint " << rep.joint << " t " << rep.time << " value " << rep.value);
    CHECK(rep.status == LimitCheckStatus::kOk);
    worst_default = std::max({worst_default, rep.max_velocity_ratio, rep.max_acceleration_ratio});

    CHECK(rep.max_velocity_ratio <= 1.0 + 1e-9);
    CHECK(rep.max_acceleration_ratio <= 1.0 + 1e-9);

    ToppraSettings coarse;
    coarse.num_gridpoints = 200;
    coarse.discretization = seed % 2 == 0 ? Discretization::kCollocation : Discretization::kInterpolation;
    Case cc;
    makeCase(seed, coarse, cc);
    const Samples sc = sampleAll(cc.traj);
    // Coarse grid: the velocity guard samples 3 points per interval, so a small residual remains.
    const auto rc = duet::checkSampledLimits(sc.t, sc.qd, sc.qdd, cc.limits);
    CHECK(rc.status == LimitCheckStatus::kOk);

    ToppraSettings raw;
    raw.guard_between_gridpoints = false;
    Case cr;
    makeCase(seed, raw, cr);
    const Samples sr = sampleAll(cr.traj);
    const auto rr = duet::checkSampledLimits(sr.t, sr.qd, sr.qdd, cr.limits, kUnguardedTolerance);
    CHECK(rr.status == LimitCheckStatus::kOk);
    worst_coarse = std::max({worst_coarse, rr.max_velocity_ratio, rr.max_acceleration_ratio});
  }
  WARN("max sampled limit ratio: guarded " << worst_default << ", unguarded " << worst_coarse);
  CHECK(worst_default <= 1.0 + 1e-9);
  CHECK(worst_coarse <= 1.0 + kUnguardedTolerance);
}

TEST_CASE("a safety factor keeps every 1 kHz sample strictly within the limits", "[trajectory]") {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    INFO("seed " << seed);
    ToppraSettings st;
    st.velocity_scale = 0.999;
    st.acceleration_scale = 0.995;
    Case c;
    makeCase(seed, st, c);
    const Samples s = sampleAll(c.traj);
    const auto rep = duet::checkSampledLimits(s.t, s.qd, s.qdd, c.limits, 0.0);
    CHECK(rep.status == LimitCheckStatus::kOk);
  }
}

TEST_CASE("the limit check reports the first violation with joint, time and value", "[trajectory]") {
  RetimingLimits lim;
  lim.velocity = duet::VectorX::Constant(3, 1.0);
  lim.acceleration = duet::VectorX::Constant(3, 2.0);
  std::vector<double> t = {0.0, 0.1, 0.2, 0.3};
  Eigen::MatrixXd qd = Eigen::MatrixXd::Zero(3, 4);
  Eigen::MatrixXd qdd = Eigen::MatrixXd::Zero(3, 4);
  CHECK(duet::checkSampledLimits(t, qd, qdd, lim).status == LimitCheckStatus::kOk);
  qdd(1, 3) = -2.5;
  qd(2, 2) = 1.2;
  auto rep = duet::checkSampledLimits(t, qd, qdd, lim);
  CHECK(rep.status == LimitCheckStatus::kVelocityExceeded);
  CHECK(rep.joint == 2);
  CHECK(rep.sample == 2);
  CHECK(rep.time == 0.2);
  CHECK(rep.value == 1.2);
  CHECK(rep.max_acceleration_ratio == Approx(1.25));
  qd(2, 2) = 1.0005;  // within the default tolerance
  rep = duet::checkSampledLimits(t, qd, qdd, lim);
  CHECK(rep.status == LimitCheckStatus::kAccelerationExceeded);
  CHECK(rep.joint == 1);
  CHECK(rep.time == 0.3);
  qdd(0, 1) = std::nan("");
  CHECK(duet::checkSampledLimits(t, qd, qdd, lim).status == LimitCheckStatus::kNonFinite);
  lim.acceleration[0] = 0.0;
  CHECK(duet::checkSampledLimits(t, qd, qdd, lim).status == LimitCheckStatus::kBadInput);
  for (auto st : {LimitCheckStatus::kOk, LimitCheckStatus::kVelocityExceeded, LimitCheckStatus::kAccelerationExceeded,
                  LimitCheckStatus::kNonFinite, LimitCheckStatus::kBadInput}) {
    CHECK(std::string(duet::to_string(st)).size() > 1);
  }
}

TEST_CASE("a zero-length path gives a zero-duration trajectory with one sample at rest", "[trajectory]") {
  Eigen::MatrixXd w(3, 4);
  w.colwise() = Eigen::Vector3d(0.5, 0.25, -1.0);
  PathSpline p;
  REQUIRE(p.build(w) == PathStatus::kZeroLength);
  RetimingLimits lim;
  lim.velocity = duet::VectorX::Constant(3, 1.0);
  lim.acceleration = duet::VectorX::Constant(3, 1.0);
  ToppraWorkspace ws;
  const auto res = Toppra(lim).retime(p, ws);
  REQUIRE(res.status == ToppraStatus::kZeroLengthPath);
  Trajectory traj;
  REQUIRE(traj.assign(p, res) == TrajectoryStatus::kOk);
  CHECK(traj.duration() == 0.0);
  REQUIRE(traj.sampleCount() == 1);
  const Samples s = sampleAll(traj);
  CHECK(s.t[0] == 0.0);
  CHECK((s.q.col(0) - w.col(0)).norm() == 0.0);
  CHECK(s.qd.norm() == 0.0);
  CHECK(s.qdd.norm() == 0.0);
}

TEST_CASE("trajectory misuse gives a status, not a crash", "[trajectory]") {
  Case c;
  makeCase(3, {}, c, 4);
  Trajectory traj;
  duet::ToppraResult failed;  // default: kInvalidInput
  CHECK(traj.assign(c.path, failed) == TrajectoryStatus::kNotRetimed);
  CHECK_FALSE(traj.valid());
  std::vector<double> t(3);
  Eigen::MatrixXd q(4, 3), qd(4, 3), qdd(4, 3);
  CHECK(traj.sampleAtRate(t, q, qd, qdd) == TrajectoryStatus::kNotRetimed);
  CHECK(c.traj.sampleAtRate(t, q, qd, qdd) == TrajectoryStatus::kStorageTooSmall);
  CHECK(c.traj.sampleAtRate(t, q, qd, qdd, 0.0) == TrajectoryStatus::kBadRate);
  CHECK(c.traj.sampleAtRate(t, q, qd, qdd, std::nan("")) == TrajectoryStatus::kBadRate);
  // A result for a different path.
  PathSpline other;
  Eigen::MatrixXd w = c.waypoints * 2.0;
  REQUIRE(other.build(w) == PathStatus::kOk);
  ToppraWorkspace ws;
  const auto res = Toppra(c.limits).retime(c.path, ws);
  CHECK(traj.assign(other, res) == TrajectoryStatus::kPathMismatch);
  for (auto st : {TrajectoryStatus::kOk, TrajectoryStatus::kNotRetimed, TrajectoryStatus::kPathMismatch,
                  TrajectoryStatus::kStorageTooSmall, TrajectoryStatus::kBadRate}) {
    CHECK(std::string(duet::to_string(st)).size() > 1);
  }
}

TEST_CASE("sampling and re-assigning within capacity allocate nothing", "[trajectory][alloc]") {
  Case c;
  makeCase(9, {}, c);
  const int count = c.traj.sampleCount(500.0);
  std::vector<double> t(static_cast<std::size_t>(count));
  Eigen::MatrixXd q(14, count), qd(14, count), qdd(14, count);
  duet::VectorX q1(14), qd1(14), qdd1(14);
  ToppraWorkspace ws;
  const Toppra toppra(c.limits);
  const auto res = toppra.retime(c.path, ws);
  REQUIRE(c.traj.assign(c.path, res) == TrajectoryStatus::kOk);  // warm-up: capacities already there
  duet::test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) c.traj.sample(c.traj.duration() * k / 100.0, q1, qd1, qdd1);
  CHECK(c.traj.sampleAtRate(t, q, qd, qdd, 500.0) == TrajectoryStatus::kOk);
  const auto rep = duet::checkSampledLimits(t, qd, qdd, c.limits);
  const auto again = toppra.retime(c.path, ws);
  CHECK(scope.allocations() == 0);
  CHECK(rep.status == LimitCheckStatus::kOk);
  CHECK(again.status == ToppraStatus::kOk);
}

TEST_CASE("grid sampling puts every sample one period apart, ends at the end at rest, and is the same motion only "
          "slower by a factor in (1 - 1/N, 1]", "[trajectory]") {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Case c;
    makeCase(seed, ToppraSettings{}, c);
    for (const double rate : {1000.0, 250.0, 37.0}) {
      const int count = c.traj.sampleCount(rate);
      const double lambda = c.traj.gridTimeScale(rate);
      INFO("seed " << seed << " rate " << rate << " lambda " << lambda);
      REQUIRE(lambda <= 1.0);
      REQUIRE(lambda >= 1.0 - 1.0 / std::max(1, count - 1) - 1e-12);
      Samples s;
      s.t.resize(static_cast<std::size_t>(count));
      s.q.resize(c.traj.dof(), count);
      s.qd.resize(c.traj.dof(), count);
      s.qdd.resize(c.traj.dof(), count);
      REQUIRE(c.traj.sampleOnGrid(s.t, s.q, s.qd, s.qdd, rate) == TrajectoryStatus::kOk);
      Eigen::VectorXd q(c.traj.dof()), qd(c.traj.dof()), qdd(c.traj.dof());
      for (int k = 0; k < count; ++k) {
        REQUIRE(s.t[static_cast<std::size_t>(k)] == static_cast<double>(k) / rate);
        c.traj.sample(k + 1 == count ? c.traj.duration() : lambda * (static_cast<double>(k) / rate), q, qd, qdd);
        REQUIRE(s.q.col(k) == q);
        REQUIRE((s.qd.col(k) - lambda * qd).cwiseAbs().maxCoeff() <= 1e-15 * (1.0 + qd.cwiseAbs().maxCoeff()));
        REQUIRE((s.qdd.col(k) - lambda * lambda * qdd).cwiseAbs().maxCoeff() <= 1e-14 * (1.0 + qdd.cwiseAbs().maxCoeff()));
      }
      // The last sample is the end of the path, at rest; every velocity and acceleration only shrinks.
      c.path.position(c.path.length(), q);
      REQUIRE(s.q.col(count - 1) == q);
      REQUIRE(s.qd.col(count - 1).cwiseAbs().maxCoeff() <= 1e-9);
      const auto lim = duet::checkSampledLimits(s.t, s.qd, s.qdd, c.limits);
      REQUIRE(lim.status == LimitCheckStatus::kOk);
    }
  }
}
