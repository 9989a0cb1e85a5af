#include "duet/kinematics/lie.hpp"

#include <algorithm>
#include <cmath>

namespace duet {
namespace {
// Below this angle the closed forms lose digits to cancellation; their Taylor series are exact to double
// precision there (the next term is below theta^6 ~ 1e-24).
constexpr double kSmallAngle = 1e-4;
// Above pi - kNearPi the antisymmetric part of R carries too little information for the axis.
constexpr double kNearPi = 1e-3;
}  // namespace

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Eigen::Matrix3d so3Exp(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a;  // sin(theta)/theta
  double b;  // (1-cos(theta))/theta^2
  if (theta < kSmallAngle) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Eigen::Matrix3d W = skew(w);
  return Eigen::Matrix3d::Identity() + a * W + b * W * W;
}

Eigen::Vector3d so3Log(const Eigen::Matrix3d& R) {
  const double cos_theta = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const Eigen::Vector3d vee(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(theta) axis
  const double sin_theta = 0.5 * vee.norm();
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < kSmallAngle) {
    // theta / sin(theta) = 1 + theta^2/6 + 7 theta^4/360
    const double t2 = theta * theta;
    return 0.5 * (1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0) * vee;
  }
  if (theta < M_PI - kNearPi) return (0.5 * theta / sin_theta) * vee;
  // Near pi: R + R^T = 2 I cos + 2 (1 - cos) a a^T. Take the column with the largest diagonal entry.
  const Eigen::Matrix3d S = 0.5 * (R + R.transpose()) - cos_theta * Eigen::Matrix3d::Identity();
  int k = 0;
  S.diagonal().maxCoeff(&k);
  Eigen::Vector3d axis = S.col(k) / std::sqrt(std::max(S(k, k), 1e-300));
  axis.normalize();
  // The sign comes from the antisymmetric part where it still carries information.
  if (axis.dot(vee) < 0.0) axis = -axis;
  return theta * axis;
}

Eigen::Isometry3d se3Exp(const Vector6& xi) {
  const Eigen::Vector3d v = xi.head<3>();
  const Eigen::Vector3d w = xi.tail<3>();
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double b;  // (1-cos)/theta^2
  double c;  // (theta - sin)/theta^3
  if (theta < kSmallAngle) {
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
    c = 1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0;
  } else {
    b = (1.0 - std::cos(theta)) / theta2;
    c = (theta - std::sin(theta)) / (theta2 * theta);
  }
  const Eigen::Matrix3d W = skew(w);
  const Eigen::Matrix3d V = Eigen::Matrix3d::Identity() + b * W + c * W * W;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = so3Exp(w);
  X.translation() = V * v;
  return X;
}

Vector6 se3Log(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d w = so3Log(X.linear());
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double d;  // (1 - theta sin / (2 (1 - cos))) / theta^2
  if (theta < kSmallAngle) {
    d = 1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0;
  } else {
    d = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / theta2;
  }
  const Eigen::Matrix3d W = skew(w);
  const Eigen::Matrix3d V_inv = Eigen::Matrix3d::Identity() - 0.5 * W + d * W * W;
  Vector6 xi;
  xi.head<3>() = V_inv * X.translation();
  xi.tail<3>() = w;
  return xi;
}

Matrix6 adjoint(const Eigen::Isometry3d& X) {
  Matrix6 A = Matrix6::Zero();
  const Eigen::Matrix3d& R = X.linear();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = skew(X.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Eigen::Matrix3d rpyToRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rotationToRpy(const Eigen::Matrix3d& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  if (std::abs(std::abs(pitch) - M_PI / 2) < 1e-9) {
    // Gimbal lock: roll and yaw share one axis; put it all in yaw.
    const double yaw_locked = std::atan2(-R(0, 1), R(1, 1));
    return {0.0, pitch, yaw_locked};
  }
  return {roll, pitch, yaw};
}

Eigen::Isometry3d poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rpyToRotation(rpy);
  X.translation() = xyz;
  return X;
}

}  // namespace duet
