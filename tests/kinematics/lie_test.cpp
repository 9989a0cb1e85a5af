#include <catch2/catch.hpp>
#include <random>

#include "duet/kinematics/lie.hpp"

using namespace duet;

namespace {
Eigen::Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}
double rotationDistance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) { return so3Log(A.transpose() * B).norm(); }
}  // namespace

TEST_CASE("so3 log inverts exp for angles from 0 to pi, including near 0 and near pi") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, M_PI);
  const double special[] = {0.0, 1e-12, 1e-8, 1e-5, 1e-4, 2e-4, 1e-3, 1.0, M_PI - 1e-2, M_PI - 1e-3, M_PI - 1e-4,
                            M_PI - 1e-6, M_PI - 1e-9};
  for (int i = 0; i < 20000; ++i) {
    const double angle = i < 13 * 50 ? special[i % 13] : u(rng);
    const Eigen::Vector3d w = angle * randomUnit(rng);
    const Eigen::Vector3d back = so3Log(so3Exp(w));
    INFO("seed 11, i " << i << " angle " << angle);
    REQUIRE((back - w).norm() <= 1e-9);
    REQUIRE(back.allFinite());
  }
}

TEST_CASE("so3 exp inverts log on random rotations, and at exactly pi the rotation is reproduced") {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Matrix3d R = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    REQUIRE(rotationDistance(so3Exp(so3Log(R)), R) <= 1e-12);
  }
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d a = randomUnit(rng);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, a).toRotationMatrix();
    const Eigen::Vector3d w = so3Log(R);
    REQUIRE(std::abs(w.norm() - M_PI) <= 1e-12);
    REQUIRE((so3Exp(w) - R).norm() <= 1e-12);
  }
}

TEST_CASE("se3 exp and log are inverse and exp matches the matrix exponential") {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> ang(0.0, M_PI - 1e-6);
  for (int i = 0; i < 10000; ++i) {
    Vector6 xi;
    xi.head<3>() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const double a = (i % 5 == 0) ? 1e-7 * ang(rng) : ang(rng);
    xi.tail<3>() = a * randomUnit(rng);
    const Vector6 back = se3Log(se3Exp(xi));
    INFO("i " << i);
    REQUIRE((back - xi).norm() <= 1e-8);
    // matrix exponential of the 4x4 twist, by scaling and squaring of a Taylor series
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    M.topLeftCorner<3, 3>() = skew(xi.tail<3>());
    M.topRightCorner<3, 1>() = xi.head<3>();
    const Eigen::Matrix4d Ms = M / 1024.0;
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 20; ++k) {
      term = term * Ms / k;
      E += term;
    }
    for (int k = 0; k < 10; ++k) E = E * E;
    REQUIRE((se3Exp(xi).matrix() - E).norm() <= 1e-9);
  }
}

TEST_CASE("the adjoint maps body twists to spatial twists") {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    Vector6 xi;
    for (int k = 0; k < 6; ++k) xi[k] = 0.3 * u(rng);
    // X exp(xi) X^-1 = exp(Ad_X xi)
    const Eigen::Isometry3d lhs = X * se3Exp(xi) * X.inverse();
    const Eigen::Isometry3d rhs = se3Exp(adjoint(X) * xi);
    REQUIRE((lhs.matrix() - rhs.matrix()).norm() <= 1e-12);
  }
}

TEST_CASE("rpy conversions follow the URDF convention and round trip") {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> r(-M_PI, M_PI), p(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d rpy(r(rng), p(rng), r(rng));
    const Eigen::Matrix3d R = rpyToRotation(rpy);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                     Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                     Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()).toRotationMatrix();
    REQUIRE((R - expected).norm() <= 1e-14);
    REQUIRE((rpyToRotation(rotationToRpy(R)) - R).norm() <= 1e-12);
  }
}
