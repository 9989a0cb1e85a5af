// The final acceptance checks what is exported, exactly as exported, and the pipeline's trajectories pass it.
// The laws here are computed independently of TrajectoryVerifier where they concern the pipeline (finite
// differences written out again, collisions by the world's own queries on dense interpolations).
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "duet/engine/acceptance.hpp"
#include "duet/engine/executed_path.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/kinematics/sampling.hpp"
#include "engine_fixtures.hpp"

using namespace duet;
using duet::test::keyConfiguration;
using duet::test::loadSetup;
using duet::test::robotsPath;

namespace {
// The largest |v|/v_max, |a|/a_max and |dq|/(v_max dt) of the positions' finite differences, and the largest
// |qd - v|/v_max, written independently of the verifier (central differences on the sample times).
struct Differences {
  double velocity = 0.0, acceleration = 0.0, step = 0.0, velocity_mismatch = 0.0;
};
Differences differences(const BimanualSystem& sys, const SampledTrajectory& t) {
  Differences d;
  const int N = t.size();
  for (int j = 0; j < sys.dof(); ++j) {
    const double vmax = sys.velocityLimits()[j], amax = sys.accelerationLimits()[j];
    for (int k = 0; k + 1 < N; ++k) {
      const double h = t.time[k + 1] - t.time[k];
      d.step = std::max(d.step, std::abs(t.q(j, k + 1) - t.q(j, k)) / (vmax * h));
      if (k == 0) continue;
      const double h0 = t.time[k] - t.time[k - 1];
      const double s0 = (t.q(j, k) - t.q(j, k - 1)) / h0, s1 = (t.q(j, k + 1) - t.q(j, k)) / h;
      const double v = (s1 * h0 + s0 * h) / (h0 + h);
      d.velocity = std::max(d.velocity, std::abs(v) / vmax);
      d.acceleration = std::max(d.acceleration, std::abs(2.0 * (s1 - s0) / (h0 + h)) / amax);
      d.velocity_mismatch = std::max(d.velocity_mismatch, std::abs(t.qd(j, k) - v) / vmax);
    }
  }
  return d;
}

// The smallest distance over `steps` points of the joint-space line between every two consecutive samples.
double denseClearance(const BimanualSystem& sys, const SampledTrajectory& t, int steps, SystemWorkspace& ws) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k + 1 < t.size(); ++k) {
    for (int i = 0; i <= steps; ++i) {
      const VectorX q = t.q.col(k) + (t.q.col(k + 1) - t.q.col(k)) * (static_cast<double>(i) / steps);
      sys.toLeftRight(q, ws.q_left, ws.q_right);
      best = std::min(best, sys.world().minimumDistance(ws.q_left, ws.q_right, ws.collision).distance);
    }
  }
  return best;
}
}  // namespace

TEST_CASE("what the pipeline exports on the iiwa shelves passes its own limits as finite differences, with no "
          "blip where the follower crosses its singular set, qd consistent with the positions, every sample clear") {
  // The three committed queries as `duet plan` runs them (seed 1 of bottom->top crossed the follower's elbow
  // singularity q4 = 0 with a 217x acceleration spike on the re-solved follower before the executed path).
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  int verified = 0;
  for (const auto& [from, to] : queries) {
    for (std::uint64_t seed : {1u, 2u}) {
      PipelineSettings s;
      s.planner.seed = seed;
      s.planner.time_limit = 30.0 * test::kTimeScale;
      Pipeline pipe(p, s);
      const PipelineResult r = pipe.run(keyConfiguration(p, from), keyConfiguration(p, to));
      INFO(from << " -> " << to << " seed " << seed << ": " << to_string(r.status) << " " << r.message);
      REQUIRE(r.status == PipelineStatus::kVerified);
      ++verified;
      const SampledTrajectory& t = r.trajectory;
      const Differences d = differences(sys, t);
      CHECK(d.velocity <= 1.0);
      CHECK(d.acceleration <= 1.0);
      CHECK(d.step <= 1.0);
      CHECK(d.velocity_mismatch <= s.acceptance.velocity_consistency);
      // A uniform control grid: every step exactly one period.
      for (int k = 0; k + 1 < t.size(); ++k) REQUIRE(t.time[k + 1] - t.time[k] == Approx(1e-3).epsilon(1e-9));
      // Every sample keeps the clearance, and so does the motion between samples (checked densely).
      CHECK(denseClearance(sys, t, 4, ws) >= s.acceptance.clearance);
      // Both ends are exact and at rest.
      REQUIRE(t.qd.col(0).cwiseAbs().maxCoeff() == 0.0);
      REQUIRE(t.qd.col(t.size() - 1).cwiseAbs().maxCoeff() <= 1e-12);
    }
  }
  REQUIRE(verified == 6);
}

TEST_CASE("the acceptance accepts a trajectory only when the motion between its samples keeps the clearance; "
          "sparser samples of the same motion are refused, naming the check, the pair and the sample") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  PipelineSettings s;
  s.planner.seed = 3;
  Pipeline pipe(p, s);
  const PipelineResult r = pipe.run(keyConfiguration(p, "middle"), keyConfiguration(p, "bottom"));
  REQUIRE(r.status == PipelineStatus::kVerified);
  // Only the geometry is under test here: limits and derivative consistency are switched off.
  AcceptanceSettings a;
  a.limit_tolerance = 1e9;
  a.velocity_consistency = a.acceleration_consistency = 1e9;
  // Below what post-processing leaves (route search and the shortcuts keep 2 mm, a repaired step 0.3 mm).
  a.clearance = 0.0001;
  TrajectoryVerifier verifier(sys, a);
  int refused = 0, accepted = 0;
  for (int stride : {1, 5, 20, 60, 150}) {
    SampledTrajectory t;
    const int n = (r.trajectory.size() - 1) / stride + 1;
    t.time.resize(n);
    t.q.resize(sys.dof(), n);
    for (int k = 0; k < n; ++k) {
      t.time[k] = 1e-3 * k;
      t.q.col(k) = r.trajectory.q.col(k * stride);
    }
    t.qd = Eigen::MatrixXd::Zero(sys.dof(), n);
    t.qdd = Eigen::MatrixXd::Zero(sys.dof(), n);
    const AcceptanceReport rep = verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
    INFO("stride " << stride << ": " << to_string(rep.failed) << " " << rep.message);
    if (rep.passed()) {
      ++accepted;
      CHECK(denseClearance(sys, t, 8, ws) >= a.clearance);
    } else {
      ++refused;
      REQUIRE((rep.failed == AcceptanceCheck::kBetweenSamples || rep.failed == AcceptanceCheck::kCollision ||
               rep.failed == AcceptanceCheck::kClearance));
      REQUIRE(rep.sample >= 0);
      REQUIRE(!rep.pair.empty());
      REQUIRE(rep.message.find("sample " + std::to_string(rep.sample)) != std::string::npos);
    }
  }
  REQUIRE(accepted >= 1);  // the exported samples themselves
  REQUIRE(refused >= 1);   // far enough apart, the samples no longer cover the motion past the shelves
}

TEST_CASE("the acceptance finds each defect of the exported samples where it is: a position spike, time "
          "compression, a joint beyond its limit, a residual, inconsistent velocities") {
  const Problem p = loadSetup("dual_gen3", "gen3_sparse");
  const BimanualSystem& sys = *p.system;
  SystemWorkspace ws(sys.world());
  PipelineSettings s;
  s.planner.seed = 5;
  Pipeline pipe(p, s);
  std::mt19937_64 rng(11);
  VectorX a, b;
  REQUIRE(sys.randomValidState(rng, ws, a));
  REQUIRE(sys.randomValidState(rng, ws, b));
  const PipelineResult r = pipe.run(Endpoint::configuration(a.head(7), a.tail(7)), Endpoint::configuration(b.head(7), b.tail(7)));
  INFO(to_string(r.status) << ": " << r.message);
  REQUIRE(r.status == PipelineStatus::kVerified);
  TrajectoryVerifier verifier(sys, s.acceptance);
  AcceptanceSettings lenient_settings = s.acceptance;
  lenient_settings.residual_tolerance = 1e3;  // single-joint edits break the constraint: look past it
  TrajectoryVerifier lenient(sys, lenient_settings);
  const SampledTrajectory& good = r.trajectory;
  const AcceptanceReport base = verifier.verify(SampleView{good.time, good.q, good.qd, good.qdd}, ws);
  REQUIRE(base.passed());
  const int N = good.size();
  for (int trial = 0; trial < 20; ++trial) {
    const int k = 2 + static_cast<int>(rng() % static_cast<std::uint64_t>(N - 4));
    const int j = static_cast<int>(rng() % static_cast<std::uint64_t>(sys.dof()));
    INFO("trial " << trial << " sample " << k << " joint " << j);
    {  // a 0.1 mrad spike: an acceleration far above the limit at that joint and sample (velocity below its)
      SampledTrajectory t = good;
      t.q(j, k) += 1e-4;
      REQUIRE(verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws).failed == AcceptanceCheck::kResidual);
      const AcceptanceReport rep = lenient.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
      // The acceleration, or the velocity where the joint already runs near its limit.
      REQUIRE((rep.failed == AcceptanceCheck::kAcceleration || rep.failed == AcceptanceCheck::kVelocity));
      REQUIRE(rep.joint == j);
      REQUIRE(std::abs(rep.sample - k) <= 1);
    }
    {  // beyond the upper limit by 1e-3 rad at one sample
      SampledTrajectory t = good;
      if (std::isfinite(sys.upper()[j])) {
        t.q(j, k) = sys.upper()[j] + 1e-3;
        const AcceptanceReport rep = lenient.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
        REQUIRE(rep.failed == AcceptanceCheck::kPositionLimit);
        REQUIRE(rep.joint == j);
        REQUIRE(rep.sample == k);
        REQUIRE(rep.value == Approx(1e-3));
      }
    }
    {  // the exported velocity off by 5 % of the limit at one sample
      SampledTrajectory t = good;
      t.qd(j, k) += 0.05 * sys.velocityLimits()[j];
      const AcceptanceReport rep = verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
      REQUIRE(rep.failed == AcceptanceCheck::kVelocityConsistency);
      REQUIRE(rep.joint == j);
      REQUIRE(rep.sample == k);
    }
  }
  {  // time compressed to 0.3x: velocity above its limit, named with its joint
    SampledTrajectory t = good;
    for (double& x : t.time) x *= 0.3;
    const AcceptanceReport rep = verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
    REQUIRE(rep.failed == AcceptanceCheck::kVelocity);
    REQUIRE(rep.joint >= 0);
    REQUIRE(rep.message.find(sys.jointName(rep.joint)) != std::string::npos);
  }
  {  // sizes that disagree: refused as invalid, never read out of bounds
    SampledTrajectory t = good;
    t.time.pop_back();
    REQUIRE(verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws).failed == AcceptanceCheck::kInvalidInput);
  }
}

TEST_CASE("two bodies of one arm are judged by their relative motion: a fast motion near self-contact is accepted "
          "only where a dense check of it finds every pair clear") {
  const Problem p = loadSetup("dual_ur5", "ur5_none");
  const BimanualSystem& sys = *p.system;
  const CollisionWorld& world = sys.world();
  SystemWorkspace ws(sys.world());
  CollisionContext ca(world), cb(world);
  AcceptanceSettings a;  // the geometry alone: the right arm moves without the left, off the constraint
  a.residual_tolerance = a.position_tolerance = a.limit_tolerance = 1e9;
  a.velocity_consistency = a.acceleration_consistency = 1e9;
  TrajectoryVerifier verifier(sys, a);
  std::mt19937_64 rng(23);
  VectorX q0(sys.dof());
  REQUIRE(sys.randomValidState(rng, ws, q0));
  VectorX left, right;
  sys.toLeftRight(q0, left, right);
  const RobotModel& R = *sys.setup().arm(Arm::kRight).model;
  auto selfDistance = [&](const VectorX& r) {
    return world.minimumDistance(left, r, ws.collision, mask(PairClass::kSelf)).distance;
  };
  int near = 0, accepted = 0, accepted_beyond_uniform = 0, refused = 0;
  for (int draw = 0; draw < 3000 && near < 40; ++draw) {
    // A right-arm configuration 0.1-0.5 mm from its own contact: bisect between a free and a self-colliding one.
    VectorX free_r = randomConfiguration(R, rng), hit = randomConfiguration(R, rng);
    if (selfDistance(free_r) <= 1e-3 || selfDistance(hit) > 0.0) continue;
    for (int it = 0; it < 60; ++it) {
      const VectorX mid = 0.5 * (free_r + hit);
      (selfDistance(mid) > 0.0 ? free_r : hit) = mid;
      const double d = selfDistance(free_r);
      if (d >= 1e-4 && d <= 5e-4) break;
    }
    const double d_self = selfDistance(free_r);
    if (d_self < 1e-4 || d_self > 5e-4) continue;
    if (world.minimumDistance(left, free_r, ws.collision).distance < d_self) continue;  // the self pair is nearest
    ++near;
    for (double speed : {0.5, 3.0}) {  // rad/s along a random joint direction, samples 1 ms apart
      VectorX u = randomConfiguration(R, rng);
      u /= u.cwiseAbs().maxCoeff();
      const int n = 21;
      SampledTrajectory t;
      t.time.resize(n);
      t.q.resize(sys.dof(), n);
      for (int k = 0; k < n; ++k) {
        t.time[k] = 1e-3 * k;
        t.q.col(k) = sys.fromLeftRight(left, free_r + (k - n / 2) * speed * 1e-3 * u);
      }
      t.qd = Eigen::MatrixXd::Zero(sys.dof(), n);
      t.qdd = Eigen::MatrixXd::Zero(sys.dof(), n);
      const AcceptanceReport rep = verifier.verify(SampleView{t.time, t.q, t.qd, t.qdd}, ws);
      if (!rep.passed()) {
        ++refused;
        continue;
      }
      ++accepted;
      INFO("draw " << draw << " speed " << speed << " self distance " << d_self);
      CHECK(denseClearance(sys, t, 40, ws) > 0.0);
      // The world motion of the fastest body over one step, independently: beyond twice the self distance, a
      // rule that bounds every pair by it would have refused the middle sample.
      double world_motion = 0.0;
      VectorX l, r;
      sys.toLeftRight(t.q.col(n / 2), l, r);
      world.updatePoses(l, r, ca);
      sys.toLeftRight(t.q.col(n / 2 + 1), l, r);
      world.updatePoses(l, r, cb);
      for (std::size_t i = 0; i < world.shapes().size(); ++i)
        if (world.shapes()[i].arm >= 0)
          world_motion = std::max(world_motion, (world.shapePose(cb, static_cast<int>(i)).translation() -
                                                 world.shapePose(ca, static_cast<int>(i)).translation()).norm());
      if (world_motion > 2.0 * d_self) ++accepted_beyond_uniform;
    }
  }
  INFO(near << " near-contact configurations, " << accepted << " motions accepted (" << accepted_beyond_uniform
            << " beyond a uniform bound), " << refused << " refused");
  REQUIRE(near >= 10);
  CHECK(accepted_beyond_uniform >= 1);
  CHECK(refused >= 1);
}

TEST_CASE("the executed path runs through the planner's states bit for bit and through projected points on the "
          "constraint in between; projection keeps the follower's chart off the singular sets") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  SystemWorkspace ws(sys.world());
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    PlannerSettings ps;
    ps.seed = seed;
    RrtConnectPlanner planner(p.system, ps);
    const PlanResult plan = planner.plan(keyConfiguration(p, "bottom"), keyConfiguration(p, "top"));
    REQUIRE(plan.status == PlanStatus::kSolved);
    Eigen::MatrixXd W(sys.dof(), static_cast<Eigen::Index>(plan.path.size()));
    for (std::size_t k = 0; k < plan.path.size(); ++k) W.col(static_cast<Eigen::Index>(k)) = plan.path[k];
    PathSpline exec;
    const ExecutedPathReport rep = buildExecutedPath(sys, swapped.get(), W, 0.01, ws, exec);
    INFO("seed " << seed << ": " << rep.message);
    REQUIRE(rep.ok());
    REQUIRE(rep.samples >= static_cast<int>(plan.path.size()));
    REQUIRE(rep.max_correction < 0.02);
    // Every knot of the executed spline is on the constraint; the planner's states are among them exactly.
    VectorX q(sys.dof());
    for (const double s : exec.knots()) {
      exec.position(s, q);
      const ConstraintResidual res = sys.residual(q);
      REQUIRE(res.position_error <= 1e-10);
      REQUIRE(res.rotation_error <= 1e-10);
    }
    exec.position(0.0, q);
    REQUIRE(q == plan.path.front());
    exec.position(exec.length(), q);
    REQUIRE(q == plan.path.back());
  }
}

TEST_CASE("between the knots of the executed path, its chart moves the spline by at most ten times the midpoint "
          "tolerance, on long UR5 and Gen3 paths with their singular passages") {
  const char* platform = GENERATE("ur5", "kinova_gen3");
  const Problem p = loadSetup(std::string("dual_") + (std::string(platform) == "ur5" ? "ur5" : "gen3"),
                              std::string(platform) == "ur5" ? "ur5_sparse" : "gen3_sparse");
  const BimanualSystem& sys = *p.system;
  const auto swapped = makeRoleSwapped(sys);
  SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto paths = duet::test::rawPaths(p, platform, 6, 31);
  REQUIRE(paths.size() >= 4);
  double worst = 0.0;
  int refined = 0;
  for (const auto& path : paths) {
    Eigen::MatrixXd W(sys.dof(), static_cast<Eigen::Index>(path.size()));
    for (std::size_t k = 0; k < path.size(); ++k) W.col(static_cast<Eigen::Index>(k)) = path[k];
    PathSpline exec;
    const ExecutedPathReport rep = buildExecutedPath(sys, swapped.get(), W, 0.02, ws, exec);
    REQUIRE(rep.ok());
    refined += rep.refined_knots;
    const auto knots = exec.knots();
    REQUIRE(rep.charts.size() == knots.size());
    VectorX x(sys.dof());
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      for (int i = 0; i < 3; ++i) {  // anywhere in the segment, not only at the midpoints the builder tests
        exec.position(knots[k] + (knots[k + 1] - knots[k]) * unit(rng), x);
        VectorX q = x;
        ProjectionChart chart = rep.charts[k];
        REQUIRE(projectOnChart(sys, swapped.get(), q, ws, chart));
        REQUIRE(chart == rep.charts[k]);
        worst = std::max(worst, (q - x).cwiseAbs().maxCoeff());
      }
    }
  }
  INFO(platform << ": " << paths.size() << " paths, " << refined << " knots added, worst correction " << worst);
  CHECK(worst <= 10.0 * kExecutedMidpointCorrection);
}

TEST_CASE("the same query and seed give bitwise the same trajectory on an idle and on a loaded machine") {
  const Problem iiwa = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  PipelineSettings s;
  s.planner.seed = 4;
  // Only the work budgets bind: the wall-clock caps are lifted, as a slow (sanitizer) build would hit them.
  s.shortcut_time_limit = 1e6;
  s.repair_time_limit = 1e6;
  s.route.time_limit = 1e6;
  s.planner.time_limit = 1e3;
  const bool route = GENERATE(false, true);  // route search's budget is its edge checks, not its wall time
  s.route_search = route;
  s.cost = PathCost::kArmAngle;
  auto run = [&] {
    Pipeline pipe(iiwa, s);
    return pipe.run(keyConfiguration(iiwa, route ? "middle" : "top"), keyConfiguration(iiwa, route ? "bottom" : "middle"));
  };
  INFO("route search " << route);
  const PipelineResult idle = run();
  REQUIRE(idle.status == PipelineStatus::kVerified);
  REQUIRE(idle.capped.empty());
  std::atomic<bool> stop{false};
  std::vector<std::thread> load;
  for (int i = 0; i < 3; ++i)
    load.emplace_back([&] {
      volatile double x = 0.0;
      while (!stop.load()) x = x + std::sqrt(x + 1.0);
    });
  const PipelineResult loaded = run();
  stop = true;
  for (auto& t : load) t.join();
  REQUIRE(loaded.status == PipelineStatus::kVerified);
  REQUIRE(loaded.capped.empty());
  REQUIRE(loaded.trajectory.q.cols() == idle.trajectory.q.cols());
  REQUIRE(loaded.trajectory.q == idle.trajectory.q);
  REQUIRE(loaded.trajectory.qd == idle.trajectory.qd);
}

TEST_CASE("a low control rate is verified at 1 kHz or finer: the exported samples are every m-th verified one, and "
          "their differences stay within the limits the verified ones keep", "[acceptance][rate]") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const BimanualSystem& sys = *p.system;
  for (const double rate : {100.0, 7.0, 1.0}) {
    PipelineSettings s;
    s.control_rate = rate;
    s.planner.time_limit = 30.0;
    Pipeline pipe(p, s);
    const PipelineResult r = pipe.run(keyConfiguration(p, "bottom"), keyConfiguration(p, "top"));
    INFO(rate << " Hz: " << to_string(r.status) << " " << r.message);
    REQUIRE(r.status == PipelineStatus::kVerified);
    // The verification rate: the smallest multiple of the control rate at or above 1 kHz.
    const double m = std::ceil(1000.0 / rate - 1e-9);
    CHECK(r.verify_rate == rate * m);
    CHECK(r.verify_rate >= 1000.0);
    // The exported samples are the executable trajectory's at k / rate, the end on the grid.
    ExecutableTrajectory exec = r.executable;
    REQUIRE(r.trajectory.size() == exec.sampleCount(rate));
    const int n = sys.dof();
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int k = 0; k < r.trajectory.size(); ++k) {
      REQUIRE(r.trajectory.time[static_cast<std::size_t>(k)] == (k + 1 == r.trajectory.size() ? exec.duration() : k / rate));
      REQUIRE(exec.sample(r.trajectory.time[static_cast<std::size_t>(k)], q, qd, qdd));
      REQUIRE(q == r.trajectory.q.col(k));
    }
    // What the acceptance proved is what a fresh verifier finds on the executable trajectory at verify_rate
    // (written out independently of the pipeline's sampling loop).
    const int count = exec.sampleCount(r.verify_rate);
    REQUIRE(count == static_cast<int>((r.trajectory.size() - 1) * m) + 1);
    SampledTrajectory fine;
    fine.time.resize(static_cast<std::size_t>(count));
    fine.q.resize(n, count);
    fine.qd.resize(n, count);
    fine.qdd.resize(n, count);
    for (int j = 0; j < count; ++j) {
      const double t = j % static_cast<int>(m) == 0 ? (j / static_cast<int>(m)) / rate : j / r.verify_rate;
      fine.time[static_cast<std::size_t>(j)] = t;
      REQUIRE(exec.sample(t, fine.q.col(j), fine.qd.col(j), fine.qdd.col(j)));
    }
    SystemWorkspace ws(sys.world());
    TrajectoryVerifier verifier(sys, s.acceptance);
    const AcceptanceReport fresh = verifier.verify(SampleView{fine.time, fine.q, fine.qd, fine.qdd}, ws);
    CHECK(fresh.failed == AcceptanceCheck::kPassed);
    CHECK(fresh.max_velocity_ratio == r.max_velocity_ratio);
    CHECK(fresh.max_acceleration_ratio == r.max_acceleration_ratio);
    // The exported samples' own differences (each an average of verified ones) stay within the limits.
    const Differences d = differences(sys, r.trajectory);
    CHECK(d.velocity <= 1.0);
    CHECK(d.acceleration <= 1.0);
    CHECK(d.step <= 1.0);
    const Differences df = differences(sys, fine);
    CHECK(d.velocity <= df.velocity + 1e-9);
    CHECK(d.acceleration <= df.acceleration + 1e-9);
  }
}
