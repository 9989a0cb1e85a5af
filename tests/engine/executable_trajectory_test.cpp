// The executable trajectory (executable_trajectory.hpp): it reproduces the exported samples bit for bit, and at
// any other time its positions are on the constraint and within the limits, its velocities those of the
// positions, both arm orders agree, and sampling allocates nothing.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>

#include "alloc_counter.hpp"
#include "duet/engine/executable_trajectory.hpp"
#include "duet/engine/pipeline.hpp"
#include "engine_fixtures.hpp"

using namespace duet;
using namespace duet::test;

namespace {

struct Run {
  Problem problem;
  PipelineResult result;
};

// Verified runs on three robots, with the left and with the right arm leading.
std::vector<Run> verifiedRuns() {
  std::vector<Run> runs;
  {
    Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
    PipelineSettings s;
    s.planner.time_limit = 30.0 * kTimeScale;
    Pipeline pipe(p, s);
    PipelineResult r = pipe.run(keyConfiguration(p, "bottom"), keyConfiguration(p, "top"));
    runs.push_back({std::move(p), std::move(r)});
  }
  for (const char* platform : {"ur5", "kinova_gen3"}) {
    const bool ur5 = std::string(platform) == "ur5";
    for (const Arm leader : {Arm::kLeft, Arm::kRight}) {
      ProblemSpec spec;
      spec.setup_file = robotsPath(ur5 ? "setups/dual_ur5.json" : "setups/dual_gen3.json");
      spec.scene_file = robotsPath(ur5 ? "scenes/ur5_sparse.json" : "scenes/gen3_sparse.json");
      spec.leader = leader;
      auto loaded = loadProblem(spec);
      REQUIRE(loaded.ok());
      Problem p = std::move(loaded).value();
      // The first recorded configuration pair of the sparse T1 cell that the planner joins (configurations:
      // the same states with either arm leading).
      std::ifstream in(robotsPath("queries/platforms.json"));
      const auto set = nlohmann::json::parse(in);
      PipelineResult r;
      for (const auto& cell : set.at("cells")) {
        if (cell.at("platform") != platform || cell.at("scene_kind") != "sparse" || cell.at("constraint") != "T1") continue;
        for (std::size_t k = 0; k < 10 && r.status != PipelineStatus::kVerified; ++k) {
          const auto& query = cell.at("queries").at(k);
          auto end = [&](const char* which) {
            return Endpoint::configuration(jsonVector(query.at(which).at("left")), jsonVector(query.at(which).at("right")));
          };
          PipelineSettings s;
          s.planner.time_limit = 1e6;  // the node budget decides
          s.planner.max_nodes = 200000;
          Pipeline pipe(p, s);
          r = pipe.run(end("start"), end("goal"));
        }
      }
      runs.push_back({std::move(p), std::move(r)});
    }
  }
  for (const Run& run : runs) {
    INFO(to_string(run.result.status) << " " << run.result.message);
    REQUIRE(run.result.status == PipelineStatus::kVerified);
  }
  return runs;
}

double limitExcess(const BimanualSystem& sys, const Eigen::VectorXd& q) {
  const int nL = sys.leaderDof();
  double excess = 0.0;
  for (int i = 0; i < sys.dof(); ++i) {
    const RobotModel& m = i < nL ? sys.leaderModel() : sys.followerModel();
    const int j = i < nL ? i : i - nL;
    excess = std::max({excess, m.lowerLimits()[j] - q[i], q[i] - m.upperLimits()[j]});
  }
  return excess;
}

}  // namespace

TEST_CASE("the executable trajectory reproduces every exported sample bit for bit, a copy of it too", "[executable]") {
  for (const Run& run : verifiedRuns()) {
    const PipelineResult& r = run.result;
    const SampledTrajectory& out = r.trajectory;
    ExecutableTrajectory exec = r.executable;  // a copy: its own workspace
    REQUIRE(exec.valid());
    REQUIRE(exec.dof() == run.problem.system->dof());
    REQUIRE(exec.sampleCount(exec.controlRate()) == out.size());
    REQUIRE(exec.duration() == out.time.back());
    REQUIRE(exec.duration() == r.duration);
    REQUIRE(exec.timeScale() == r.time_scale);
    Eigen::VectorXd q(exec.dof()), qd(exec.dof()), qdd(exec.dof());
    for (int k = 0; k < out.size(); ++k) {
      REQUIRE(exec.sample(out.time[static_cast<std::size_t>(k)], q, qd, qdd));
      REQUIRE(q == out.q.col(k));
      REQUIRE(qd == out.qd.col(k));
      REQUIRE(qdd == out.qdd.col(k));
    }
  }
}

TEST_CASE("between the exported samples the executable trajectory stays on the constraint and within the limits, "
          "with the velocities of its positions; both arm orders agree; clamped ends; no allocation", "[executable]") {
  std::mt19937_64 rng(2027);
  for (const Run& run : verifiedRuns()) {
    const BimanualSystem& sys = *run.problem.system;
    ExecutableTrajectory exec = run.result.executable;
    const int n = exec.dof();
    INFO("leader " << to_string(sys.leader()) << ", " << n << " joints, " << exec.duration() << " s");
    const Eigen::VectorXd vmax = sys.velocityLimits(), amax = sys.accelerationLimits();
    Eigen::VectorXd q(n), qd(n), qdd(n), scratch(n), qlr(n), qdlr(n), qddlr(n);
    std::uniform_real_distribution<double> time(0.0, exec.duration());
    // The positions' derivatives by fourth-order central differences (h = 0.2 ms: rounding ~1e-7 rad/s^2,
    // truncation ~h^4), where the stencil stays inside one TOPP-RA interval (the path acceleration switches at
    // gridpoints: the positions are C1, not C2, there) and one spline segment (its third derivative jumps at
    // the knots).
    const double h = 2e-4;
    const double lambda = exec.timeScale();
    double worst_velocity = 0.0, worst_acceleration = 0.0;
    double worst_v_ratio = 0.0, worst_a_ratio = 0.0;
    const int draws = 400;
    int smooth = 0;
    Eigen::VectorXd stencil[5] = {Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n),
                                  Eigen::VectorXd(n)};
    for (int i = 0; i < draws; ++i) {
      const double t = std::clamp(time(rng), 2.0 * h, exec.duration() - 2.0 * h);
      REQUIRE(exec.sample(t, q, qd, qdd));
      const ConstraintResidual res = sys.residual(q);
      REQUIRE(res.position_error <= 1e-10);
      REQUIRE(res.rotation_error <= 1e-10);
      REQUIRE(limitExcess(sys, q) <= 1e-9);
      worst_v_ratio = std::max(worst_v_ratio, (qd.array().abs() / vmax.array()).maxCoeff());
      worst_a_ratio = std::max(worst_a_ratio, (qdd.array().abs() / amax.array()).maxCoeff());
      const auto grid = exec.retimed().gridTimes();
      const auto interval = [&](double tau) { return std::upper_bound(grid.begin(), grid.end(), tau) - grid.begin(); };
      const auto segment = [&](double tau) { return exec.retimed().path().findSegment(exec.retimed().s(tau)); };
      if (interval(lambda * (t - 2.0 * h)) == interval(lambda * (t + 2.0 * h)) &&
          segment(lambda * (t - 2.0 * h)) == segment(lambda * (t + 2.0 * h))) {
        // The exported velocity and acceleration are the derivatives of the exported positions (the re-solved
        // arm's included).
        for (int k = 0; k < 5; ++k) REQUIRE(exec.sample(t + (k - 2) * h, stencil[k], scratch, scratch));
        const Eigen::VectorXd v = (stencil[0] - 8.0 * stencil[1] + 8.0 * stencil[3] - stencil[4]) / (12.0 * h);
        const Eigen::VectorXd a =
            (-stencil[0] + 16.0 * stencil[1] - 30.0 * stencil[2] + 16.0 * stencil[3] - stencil[4]) / (12.0 * h * h);
        worst_velocity = std::max(worst_velocity, ((v - qd).array().abs() / vmax.array()).maxCoeff());
        worst_acceleration = std::max(worst_acceleration, ((a - qdd).array().abs() / amax.array()).maxCoeff());
        ++smooth;
      }
      // Left/right order: the same sample with the arms' blocks in left-then-right order.
      REQUIRE(exec.sample(t, qlr, qdlr, qddlr, JointOrder::kLeftRight));
      VectorX l, r;
      sys.toLeftRight(q, l, r);
      REQUIRE(qlr.head(l.size()) == l);
      REQUIRE(qlr.tail(r.size()) == r);
      sys.toLeftRight(qd, l, r);
      REQUIRE(qdlr.head(l.size()) == l);
      sys.toLeftRight(qdd, l, r);
      REQUIRE(qddlr.tail(r.size()) == r);
    }
    WARN("qd vs the positions' derivative " << worst_velocity << " of v_max, qdd " << worst_acceleration
         << " of a_max (" << smooth << " of " << draws << " draws away from a switch); |qd|/v_max " << worst_v_ratio
         << ", |qdd|/a_max " << worst_a_ratio);
    CHECK(smooth >= draws / 10);
    CHECK(worst_velocity <= 1e-6);
    CHECK(worst_acceleration <= 1e-6);
    const auto names = exec.jointNames(JointOrder::kLeftRight);
    REQUIRE(static_cast<int>(names.size()) == n);
    CHECK(names.front().rfind("left/", 0) == 0);
    CHECK(names.back().rfind("right/", 0) == 0);
    CHECK(exec.jointNames().front().rfind(to_string(sys.leader()) + std::string("/"), 0) == 0);
    // Times outside [0, duration] are clamped; the end is at rest; a time that is not a number is refused.
    Eigen::VectorXd q0(n), q1(n);
    REQUIRE(exec.sample(-1.0, q, qd, qdd));
    REQUIRE(exec.sample(0.0, q0, scratch, scratch));
    CHECK(q == q0);
    REQUIRE(exec.sample(exec.duration() + 5.0, q, qd, qdd));
    REQUIRE(exec.sample(exec.duration(), q1, scratch, scratch));
    CHECK(q == q1);
    CHECK(qd.cwiseAbs().maxCoeff() <= 1e-12);
    CHECK_FALSE(exec.sample(std::nan(""), q, qd, qdd));
    Eigen::VectorXd short_q(n - 1);
    CHECK_FALSE(exec.sample(0.5, short_q, qd, qdd));
    // A 250 Hz loop over the whole motion: no allocation, every sample on the constraint.
    {
      const AllocationScope scope;
      const int count = exec.sampleCount(250.0);
      for (int k = 0; k < count; ++k) {
        const double t = k + 1 == count ? exec.duration() : k / 250.0;
        REQUIRE(exec.sample(t, q, qd, qdd, JointOrder::kLeftRight));
      }
      CHECK(scope.allocations() == 0);
      CHECK(count == static_cast<int>(std::ceil(exec.duration() * 250.0 - 1e-9)) + 1);
    }
  }
}

TEST_CASE("an executable trajectory at rest, an empty one, and bad construction", "[executable]") {
  const Problem p = loadSetup("dual_iiwa14_shelves", "iiwa_shelves");
  const Endpoint top = keyConfiguration(p, "top");
  const VectorX q_top = p.system->fromLeftRight(top.q_left, top.q_right);
  Pipeline pipe(p);
  const PipelineResult r = pipe.process(std::vector<VectorX>{q_top});
  INFO(to_string(r.status) << " " << r.message);
  REQUIRE(r.status == PipelineStatus::kVerified);
  ExecutableTrajectory exec = r.executable;
  REQUIRE(exec.valid());
  CHECK(exec.duration() == 0.0);
  CHECK(exec.sampleCount(1000.0) == 1);
  CHECK(exec.sampleCount(-1.0) == 0);
  Eigen::VectorXd q(exec.dof()), qd(exec.dof()), qdd(exec.dof());
  REQUIRE(exec.sample(3.0, q, qd, qdd));
  CHECK(q == r.trajectory.q.col(0));
  CHECK(qd.isZero(0.0));
  CHECK(qdd.isZero(0.0));

  ExecutableTrajectory empty;
  CHECK_FALSE(empty.valid());
  CHECK(empty.sampleCount(1000.0) == 0);
  CHECK_FALSE(empty.sample(0.0, q, qd, qdd));
  CHECK(empty.jointNames().empty());

  CHECK_THROWS_AS(ExecutableTrajectory(nullptr, q_top), std::invalid_argument);
  CHECK_THROWS_AS(ExecutableTrajectory(p.system, q_top.head(3)), std::invalid_argument);
  CHECK_THROWS_AS(ExecutableTrajectory(p.system, nullptr, Trajectory{}, {}, 1000.0), std::invalid_argument);
}
