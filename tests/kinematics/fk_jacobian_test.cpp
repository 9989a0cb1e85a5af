#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "alloc_counter.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/robot_model.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

using test::RobotCase;
const auto& kRobots = test::kShippedArms;

RobotModel load(const std::string& path, const std::string& base, const std::string& tip) {
  auto m = RobotModel::fromUrdfFile(path, base, tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::move(m).value();
}


}  // namespace

TEST_CASE("forward kinematics matches every independent reference value in fk_checks.json") {
  std::ifstream in(test::sourcePath("tests/data/fk_checks.json"));
  REQUIRE(in.good());
  const auto checks = nlohmann::json::parse(in).at("checks");
  int count = 0;
  for (const auto& c : checks) {
    const std::string robot = c.at("robot");
    std::string urdf;
    if (robot == "ur5") urdf = test::robotsPath("urdf/ur5.urdf");
    else if (robot == "kinova_gen3") urdf = test::robotsPath("urdf/kinova_gen3.urdf");
    else if (robot == "ur5e") urdf = test::sourcePath("tests/data/ur5e.urdf");
    else FAIL("unknown robot in fk_checks.json: " << robot);
    const std::string tip = robot == "kinova_gen3" ? "end_effector_link" : "tool0";
    const RobotModel m = load(urdf, c.at("base"), tip);
    const int link = m.linkIndex(c.at("link").get<std::string>());
    REQUIRE(link >= 0);
    const auto names = c.at("joint_names");
    REQUIRE(static_cast<int>(names.size()) == m.dof());
    for (int i = 0; i < m.dof(); ++i) REQUIRE(m.joints()[static_cast<std::size_t>(i)].name == names[static_cast<std::size_t>(i)].get<std::string>());
    VectorX q(m.dof());
    for (int i = 0; i < m.dof(); ++i) q[i] = c.at("q")[static_cast<std::size_t>(i)].get<double>();
    const Eigen::Isometry3d X = m.forwardKinematics(q, link);
    INFO(robot << " " << c.at("link").get<std::string>() << " config " << c.at("config").get<std::string>());
    for (int r = 0; r < 3; ++r) {
      CHECK(std::abs(X.translation()[r] - c.at("position")[static_cast<std::size_t>(r)].get<double>()) <= 1e-9);
      for (int k = 0; k < 3; ++k)
        CHECK(std::abs(X.linear()(r, k) - c.at("rotation")[static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].get<double>()) <= 1e-9);
    }
    ++count;
  }
  REQUIRE(count == 27);
}

TEST_CASE("iiwa14 forward kinematics equals the standard DH chain of its analytic IK") {
  // alpha and d of the shelves benchmark's analytic IK (a_i = 0): T_i = Rz(theta_i) Tz(d_i) Rx(alpha_i).
  const double alpha[7] = {-M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, M_PI / 2, 0.0};
  const double d[7] = {0.36, 0, 0.42, 0, 0.4, 0, 0.081};
  const RobotModel m = load(test::robotsPath("urdf/iiwa14_convex.urdf"), "base", "iiwa_link_7");
  REQUIRE(m.dof() == 7);
  std::mt19937_64 rng(21);
  for (int n = 0; n < 1000; ++n) {
    const VectorX q = randomConfiguration(m, rng);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 7; ++i) {
      X = X * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]) *
          Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
    }
    const Eigen::Isometry3d Y = m.forwardKinematics(q);
    REQUIRE((X.matrix() - Y.matrix()).cwiseAbs().maxCoeff() <= 1e-12);
  }
}

TEST_CASE("iiwa14 forward kinematics reproduces the shelves benchmark's leader pose at the bottom configuration") {
  const RobotModel m = load(test::robotsPath("urdf/iiwa14_convex.urdf"), "base", "iiwa_link_7");
  VectorX q(7);
  q << -0.6430910102907225, 1.9156121024586796, -1.7968254667817805, 1.2945447141185198, -0.023834531305537934,
      -0.876966810663043, -1.7041643160834519;
  const Eigen::Isometry3d X = m.forwardKinematics(q);
  Eigen::Matrix3d R;
  R << 0.25785, 0.966185, -0.000769, -0.0, 0.000796, 1.0, 0.966185, -0.25785, 0.000205;
  CHECK((X.translation() - Eigen::Vector3d(0.6, 0.1, 0.1)).norm() <= 2e-6);
  CHECK((X.linear() - R).cwiseAbs().maxCoeff() <= 2e-6);
}

TEST_CASE("analytic Jacobians match central differences on random configurations of every robot") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(test::robotsPath(rc.urdf), rc.base, rc.tip);
    std::mt19937_64 rng(31);
    const double h = 1e-6;
    for (int n = 0; n < 1000; ++n) {
      const VectorX q = randomConfiguration(m, rng);
      const int link = n % 3 == 0 ? m.tipLink() : static_cast<int>(rng() % static_cast<std::uint64_t>(m.numLinks()));
      Matrix6X Js, Jb, Jw;
      m.jacobian(q, Js, JacobianFrame::kSpatial, link);
      m.jacobian(q, Jb, JacobianFrame::kBody, link);
      m.jacobian(q, Jw, JacobianFrame::kWorldAligned, link);
      for (int i = 0; i < m.dof(); ++i) {
        VectorX qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Eigen::Isometry3d Xp = m.forwardKinematics(qp, link), Xm = m.forwardKinematics(qm, link);
        const Eigen::Isometry3d X = m.forwardKinematics(q, link);
        const Vector6 spatial = (se3Log(Xp * X.inverse()) - se3Log(Xm * X.inverse())) / (2 * h);
        const Vector6 body = (se3Log(X.inverse() * Xp) - se3Log(X.inverse() * Xm)) / (2 * h);
        Vector6 world;
        world.head<3>() = (Xp.translation() - Xm.translation()) / (2 * h);
        world.tail<3>() = spatial.tail<3>();
        INFO(rc.name << " sample " << n << " link " << m.links()[static_cast<std::size_t>(link)].name << " joint " << i);
        REQUIRE((Js.col(i) - spatial).norm() <= 1e-6);
        REQUIRE((Jb.col(i) - body).norm() <= 1e-6);
        REQUIRE((Jw.col(i) - world).norm() <= 1e-6);
      }
    }
  }
}

TEST_CASE("forward kinematics of all links agrees with single-link FK and allocates nothing") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(test::robotsPath(rc.urdf), rc.base, rc.tip);
    std::mt19937_64 rng(41);
    std::vector<Eigen::Isometry3d> all(static_cast<std::size_t>(m.numLinks()));
    Matrix6X J;
    Eigen::Isometry3d X;
    for (int n = 0; n < 200; ++n) {
      const VectorX q = randomConfiguration(m, rng);
      test::AllocationScope scope;
      m.forwardKinematicsAll(q, all.data());
      m.jacobian(q, J, JacobianFrame::kBody);
      m.forwardKinematicsAndJacobian(q, X, J, JacobianFrame::kSpatial);
      const Eigen::Isometry3d tip = m.forwardKinematics(q);
      REQUIRE(scope.allocations() == 0);
      REQUIRE((tip.matrix() - X.matrix()).norm() <= 1e-14);
      for (int l = 0; l < m.numLinks(); ++l)
        REQUIRE((all[static_cast<std::size_t>(l)].matrix() - m.forwardKinematics(q, l).matrix()).norm() <= 1e-14);
    }
  }
}

TEST_CASE("limits come from the URDF and continuous joints are unbounded") {
  const RobotModel gen3 = load(test::robotsPath("urdf/kinova_gen3.urdf"), "base_link", "end_effector_link");
  REQUIRE(gen3.dof() == 7);
  CHECK(gen3.continuousMask()[0]);
  CHECK_FALSE(gen3.continuousMask()[1]);
  CHECK(gen3.upperLimits()[1] == Approx(2.24));
  CHECK(std::isinf(gen3.upperLimits()[0]));
  CHECK(gen3.samplingUpper()[0] == Approx(M_PI));
  CHECK(gen3.velocityLimits()[0] == Approx(1.3963));
  VectorX q = VectorX::Zero(7);
  q[0] = 100.0;  // continuous: any value is within limits
  CHECK(gen3.withinLimits(q));
  q[1] = 2.3;
  CHECK_FALSE(gen3.withinLimits(q));
  q[1] = std::nan("");
  CHECK_FALSE(gen3.withinLimits(q));
  const RobotModel ur5 = load(test::robotsPath("urdf/ur5.urdf"), "base_link", "tool0");
  REQUIRE(ur5.dof() == 6);
  CHECK_FALSE(ur5.continuousMask().any());
  CHECK(ur5.upperLimits()[2] == Approx(M_PI));
}
