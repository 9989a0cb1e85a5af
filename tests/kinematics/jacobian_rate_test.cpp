// jacobian_rate.hpp: the spatial Jacobian's first and second rates along a motion, from the Jacobian's own
// columns, against differences of the Jacobian itself along the motion's Taylor curve.
#include <catch2/catch.hpp>
#include <random>

#include "duet/kinematics/jacobian_rate.hpp"
#include "duet/kinematics/robot_model.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {
VectorX randomVector(int n, std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  VectorX v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}
}  // namespace

TEST_CASE("Jdot and Jddot from the spatial Jacobian's columns match differences of the Jacobian along the "
          "motion, on every shipped arm") {
  std::mt19937_64 rng(77);
  for (const auto& arm : test::kShippedArms) {
    auto loaded = RobotModel::fromUrdfFile(test::robotsPath(arm.urdf), arm.base, arm.tip);
    REQUIRE(loaded.ok());
    const RobotModel m = std::move(loaded).value();
    const int n = m.dof();
    double worst_rate = 0.0, worst_second = 0.0;
    for (int trial = 0; trial < 300; ++trial) {
      const VectorX q = randomConfiguration(m, rng);
      const VectorX qd = randomVector(n, rng, 2.0), qdd = randomVector(n, rng, 5.0), x = randomVector(n, rng, 1.0);
      // J(t) x along q(t) = q + t qd + t^2 / 2 qdd: fourth-order differences at h = 1e-3 s (truncation ~h^4,
      // rounding ~1e-16 / h^2 = 1e-10).
      const double h = 1e-3;
      Vector6 Jx[5];
      Matrix6X J;
      for (int k = 0; k < 5; ++k) {
        const double t = (k - 2) * h;
        m.jacobian(q + t * qd + (0.5 * t * t) * qdd, J, JacobianFrame::kSpatial);
        Jx[k] = J * x;
      }
      const Vector6 rate = (Jx[0] - 8.0 * Jx[1] + 8.0 * Jx[3] - Jx[4]) / (12.0 * h);
      const Vector6 second = (-Jx[0] + 16.0 * Jx[1] - 30.0 * Jx[2] + 16.0 * Jx[3] - Jx[4]) / (12.0 * h * h);
      m.jacobian(q, J, JacobianFrame::kSpatial);
      Matrix6X J_rate, J_second;
      spatialJacobianRate(J, qd, J_rate);
      spatialJacobianSecondRate(J, qd, qdd, J_second);
      worst_rate = std::max(worst_rate, (J_rate * x - rate).cwiseAbs().maxCoeff());
      worst_second = std::max(worst_second, (J_second * x - second).cwiseAbs().maxCoeff());
    }
    INFO(arm.name << ": worst |Jdot x - differences| " << worst_rate << ", |Jddot x - differences| " << worst_second);
    CHECK(worst_rate <= 1e-8);
    CHECK(worst_second <= 1e-7);
  }
}

TEST_CASE("the twist bracket is ad: antisymmetric, and the rate of a column is its bracket with the joints "
          "before it") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    Vector6 a, b;
    for (int i = 0; i < 6; ++i) a[i] = u(rng), b[i] = u(rng);
    CHECK((twistBracket(a, b) + twistBracket(b, a)).cwiseAbs().maxCoeff() <= 1e-15);
    CHECK(twistBracket(a, a).cwiseAbs().maxCoeff() == 0.0);
  }
  // A one-joint motion moves no column: Jdot x = 0 when only the last joint moves.
  auto loaded = RobotModel::fromUrdfFile(test::robotsPath("urdf/ur5.urdf"), "base_link", "tool0");
  REQUIRE(loaded.ok());
  const RobotModel m = std::move(loaded).value();
  Matrix6X J;
  VectorX q = VectorX::Zero(6), qd = VectorX::Zero(6), x = VectorX::Ones(6);
  qd[5] = 1.0;
  m.jacobian(q, J, JacobianFrame::kSpatial);
  Matrix6X J_rate;
  spatialJacobianRate(J, qd, J_rate);
  CHECK((J_rate * x).cwiseAbs().maxCoeff() == 0.0);
}
