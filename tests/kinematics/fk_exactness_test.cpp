// The specialised FK / Jacobian chain against two references (tests/support/fk_reference.hpp): the routine the
// model used before (LegacyKinematics) and the plain chain product, over 10^4 seeded random configurations per
// robot. Every entry of the pose and of the Jacobian must agree to 1e-14.
#include <catch2/catch.hpp>
#include <random>
#include <string>
#include <vector>

#include "fk_reference.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

using test::RobotCase;
// The shipped arms and the made-up chain below (urdf null).
const RobotCase kRobots[] = {test::kShippedArms[0], test::kShippedArms[1], test::kShippedArms[2],
                             {"odd", nullptr, "b", "tip"}};

// A made-up chain for the paths no shipped robot takes: axes other than +z (x, -z, a skew axis), a prismatic
// joint, a dense origin rotation, a one-plane rotation about y, and a fixed tip whose rotation is a signed
// permutation.
const char* const kOddUrdf = R"(<robot name="odd">
  <link name="b"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="l5"/>
  <link name="l6"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="b"/><child link="l1"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.25 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.05 0 0.2" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 -1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.15" rpy="0 0.4 0"/><axis xyz="0.6 0.8 0"/><limit effort="1" velocity="1"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0.1 0.02 0.1" rpy="0 0.7 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0 0 0.1" rpy="0.2 0.3 -0.4"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="l6"/><child link="tip"/>
    <origin xyz="0.01 0.02 0.03" rpy="3.141592653589793 0 1.5707963267948966"/></joint>
</robot>)";

constexpr int kSamples = 10000;
constexpr double kTol = 1e-14;

RobotModel load(const RobotCase& rc) {
  auto m = rc.urdf == nullptr ? RobotModel::fromUrdfString(kOddUrdf, rc.base, rc.tip, "odd.urdf", ".")
                              : RobotModel::fromUrdfFile(test::robotsPath(rc.urdf), rc.base, rc.tip);
  if (!m.ok()) FAIL(m.error().describe());
  return std::move(m).value();
}

// Within the sampling bounds; every fourth sample draws every revolute joint from [-40, 40] rad instead (FK is
// defined beyond the limits, and continuous joints have none), and every sixteenth from [-2e5, 2e5], so the
// sines and cosines are checked beyond one turn and on both sides of the fast path's argument bound (1e5).
// Prismatic joints stay within their limits (a 1e5 m slide would turn the absolute tolerance into a relative one).
VectorX sample(const RobotModel& m, std::mt19937_64& rng, int n) {
  VectorX q = randomConfiguration(m, rng);
  const double wide = n % 16 == 15 ? 2e5 : n % 4 == 3 ? 40.0 : 0.0;
  if (wide > 0.0)
    for (int i = 0; i < m.dof(); ++i)
      if (m.joints()[static_cast<std::size_t>(i)].type != JointType::kPrismatic)
        q[i] = std::uniform_real_distribution<double>(-wide, wide)(rng);
  return q;
}

double maxDiff(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

}  // namespace

TEST_CASE("tip FK equals the previous routine and the plain chain product on 10^4 random configurations",
          "[fk_exactness]") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(rc);
    const test::LegacyKinematics legacy(m);
    std::mt19937_64 rng(20261222);
    for (int n = 0; n < kSamples; ++n) {
      const VectorX q = sample(m, rng, n);
      const Eigen::Isometry3d X = m.forwardKinematics(q);
      const double dl = maxDiff(X, legacy.forwardKinematics(q));
      const double dp = maxDiff(X, test::plainForwardKinematics(m, q, m.tipLink()));
      INFO(rc.name << " sample " << n);
      REQUIRE(dl <= kTol);
      REQUIRE(dp <= kTol);
      // The pose is a rigid transform with an exactly homogeneous last row.
      REQUIRE(X.matrix().row(3) == Eigen::RowVector4d(0, 0, 0, 1));
    }
  }
}

TEST_CASE("the spatial Jacobian equals the previous routine and the plain axis construction on 10^4 random "
          "configurations", "[fk_exactness]") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(rc);
    const test::LegacyKinematics legacy(m);
    std::mt19937_64 rng(20261223);
    Matrix6X J, Jl;
    for (int n = 0; n < kSamples; ++n) {
      const VectorX q = sample(m, rng, n);
      m.jacobian(q, J, JacobianFrame::kSpatial);
      legacy.jacobian(q, Jl, JacobianFrame::kSpatial);
      const Matrix6X Jp = test::plainSpatialJacobian(m, q, m.tipLink());
      REQUIRE(J.cols() == m.dof());
      const double dl = (J - Jl).cwiseAbs().maxCoeff();
      const double dp = (J - Jp).cwiseAbs().maxCoeff();
      INFO(rc.name << " sample " << n);
      REQUIRE(dl <= kTol);
      REQUIRE(dp <= kTol);
    }
  }
}

TEST_CASE("FK of every link and the body / world-aligned Jacobians of every link equal the previous routine",
          "[fk_exactness]") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(rc);
    const test::LegacyKinematics legacy(m);
    std::mt19937_64 rng(20261224);
    std::vector<Eigen::Isometry3d> all(static_cast<std::size_t>(m.numLinks()));
    Matrix6X J, Jl;
    for (int n = 0; n < kSamples; ++n) {
      const VectorX q = sample(m, rng, n);
      const int link = static_cast<int>(rng() % static_cast<std::uint64_t>(m.numLinks()));
      INFO(rc.name << " sample " << n << " link " << m.links()[static_cast<std::size_t>(link)].name);
      REQUIRE(maxDiff(m.forwardKinematics(q, link), legacy.forwardKinematics(q, link)) <= kTol);
      REQUIRE(maxDiff(m.forwardKinematics(q, link), test::plainForwardKinematics(m, q, link)) <= kTol);
      for (const JacobianFrame frame : {JacobianFrame::kSpatial, JacobianFrame::kBody, JacobianFrame::kWorldAligned}) {
        m.jacobian(q, J, frame, link);
        legacy.jacobian(q, Jl, frame, link);
        REQUIRE((J - Jl).cwiseAbs().maxCoeff() <= kTol);
      }
      if (n % 10 == 0) {
        m.forwardKinematicsAll(q, all.data());
        for (int l = 0; l < m.numLinks(); ++l)
          REQUIRE(maxDiff(all[static_cast<std::size_t>(l)], legacy.forwardKinematics(q, l)) <= kTol);
      }
    }
  }
}

TEST_CASE("the one-pass FK + Jacobian is bitwise the separate FK and Jacobian", "[fk_exactness]") {
  for (const auto& rc : kRobots) {
    const RobotModel m = load(rc);
    std::mt19937_64 rng(20261225);
    Matrix6X J1, J2;
    Eigen::Isometry3d X;
    for (int n = 0; n < kSamples; ++n) {
      const VectorX q = sample(m, rng, n);
      const JacobianFrame frame = n % 2 == 0 ? JacobianFrame::kSpatial : JacobianFrame::kBody;
      m.forwardKinematicsAndJacobian(q, X, J1, frame);
      m.jacobian(q, J2, frame);
      INFO(rc.name << " sample " << n);
      REQUIRE(X.matrix() == m.forwardKinematics(q).matrix());
      REQUIRE(J1 == J2);
    }
  }
}
