#include "duet/kinematics/robot_model.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace duet {

const char* to_string(JointType t) {
  switch (t) {
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "?";
}

int RobotModel::linkIndex(std::string_view name) const {
  for (int i = 0; i < numLinks(); ++i)
    if (links_[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

void RobotModel::finalize() {
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  velocity_.resize(n);
  acceleration_.resize(n);
  sampling_lower_.resize(n);
  sampling_upper_.resize(n);
  continuous_.resize(n);
  fast_.clear();
  for (int i = 0; i < n; ++i) {
    const JointInfo& j = joints_[static_cast<std::size_t>(i)];
    lower_[i] = j.lower;
    upper_[i] = j.upper;
    velocity_[i] = j.velocity;
    acceleration_[i] = j.acceleration;
    continuous_[i] = j.type == JointType::kContinuous;
    sampling_lower_[i] = continuous_[i] ? -M_PI : j.lower;
    sampling_upper_[i] = continuous_[i] ? M_PI : j.upper;
    FastJoint f;
    f.R_PJ = j.X_PJ.linear();
    f.p_PJ = j.X_PJ.translation();
    f.axis = j.axis;
    f.identity_rotation = f.R_PJ.isIdentity(0.0);
    f.axis_z = j.axis == Eigen::Vector3d::UnitZ();
    f.prismatic = j.type == JointType::kPrismatic;
    fast_.push_back(f);
  }
}

bool RobotModel::withinLimits(const Eigen::Ref<const VectorX>& q, double tol) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i])) return false;
    if (continuous_[i]) continue;
    if (q[i] < lower_[i] - tol || q[i] > upper_[i] + tol) return false;
  }
  return true;
}

void RobotModel::setAccelerationLimits(const Eigen::Ref<const VectorX>& a) {
  if (a.size() != dof())
    throw std::invalid_argument("RobotModel '" + name_ + "': " + std::to_string(a.size()) +
                                " acceleration limits for " + std::to_string(dof()) + " joints");
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(a[i]) || a[i] <= 0.0)
      throw std::invalid_argument("RobotModel '" + name_ + "': acceleration limit of joint '" +
                                  joints_[static_cast<std::size_t>(i)].name + "' must be finite and > 0, got " +
                                  std::to_string(a[i]));
    joints_[static_cast<std::size_t>(i)].acceleration = a[i];
    acceleration_[i] = a[i];
  }
}

// Output frames (R[i], p[i]) of joints 0..last in the base frame. The axis of joint i in the base frame is
// R[i] * axis_i and passes through p[i].
void RobotModel::jointFrames(const Eigen::Ref<const VectorX>& q, int last, Eigen::Matrix3d* R,
                             Eigen::Vector3d* p) const {
  Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pc = Eigen::Vector3d::Zero();
  for (int i = 0; i <= last; ++i) {
    const FastJoint& f = fast_[static_cast<std::size_t>(i)];
    pc += Rc * f.p_PJ;
    if (!f.identity_rotation) Rc = Rc * f.R_PJ;
    if (f.prismatic) {
      pc += Rc * (f.axis * q[i]);
    } else if (f.axis_z) {
      const double c = std::cos(q[i]);
      const double s = std::sin(q[i]);
      const Eigen::Vector3d c0 = Rc.col(0);
      Rc.col(0) = c * c0 + s * Rc.col(1);
      Rc.col(1) = c * Rc.col(1) - s * c0;
    } else {
      Rc = Rc * Eigen::AngleAxisd(q[i], f.axis).toRotationMatrix();
    }
    R[i] = Rc;
    p[i] = pc;
  }
}

Eigen::Isometry3d RobotModel::forwardKinematics(const Eigen::Ref<const VectorX>& q) const {
  return forwardKinematics(q, tip_link_);
}

Eigen::Isometry3d RobotModel::forwardKinematics(const Eigen::Ref<const VectorX>& q, int link) const {
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  if (L.joint < 0) return L.X_JL;
  Eigen::Matrix3d R[kMaxDof];
  Eigen::Vector3d p[kMaxDof];
  jointFrames(q, L.joint, R, p);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R[L.joint] * L.X_JL.linear();
  X.translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
  return X;
}

Eigen::Quaterniond RobotModel::rotationLift(const Eigen::Ref<const VectorX>& q, int link) const {
  // The fixed rotations' quaternions are any one of their two lifts (the same one on every call); the joint
  // rotations take the half angle of q itself, never reduced modulo 2 pi.
  Eigen::Quaterniond Q = Eigen::Quaterniond::Identity();
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  for (int i = 0; i <= L.joint; ++i) {
    const JointInfo& j = joints_[static_cast<std::size_t>(i)];
    Q = Q * Eigen::Quaterniond(j.X_PJ.linear());
    if (j.type == JointType::kPrismatic) continue;
    const double h = 0.5 * q[i];
    const Eigen::Vector3d v = std::sin(h) * j.axis;
    Q = Q * Eigen::Quaterniond(std::cos(h), v.x(), v.y(), v.z());
  }
  return Q * Eigen::Quaterniond(L.X_JL.linear());
}

void RobotModel::forwardKinematicsAll(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d* X_BL) const {
  Eigen::Matrix3d R[kMaxDof];
  Eigen::Vector3d p[kMaxDof];
  if (dof() > 0) jointFrames(q, dof() - 1, R, p);
  for (int i = 0; i < numLinks(); ++i) {
    const LinkInfo& L = links_[static_cast<std::size_t>(i)];
    if (L.joint < 0) {
      X_BL[i] = L.X_JL;
      continue;
    }
    X_BL[i].linear() = R[L.joint] * L.X_JL.linear();
    X_BL[i].translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
    X_BL[i].makeAffine();
  }
}

void RobotModel::jacobianFromFrames(const Eigen::Matrix3d* R, const Eigen::Vector3d* p, int link,
                                    const Eigen::Isometry3d& X_BL, Matrix6X& J, JacobianFrame frame) const {
  const int n = dof();
  J.setZero(6, n);
  const int last = links_[static_cast<std::size_t>(link)].joint;
  const Eigen::Vector3d& p_L = X_BL.translation();
  const Eigen::Matrix3d R_LB = X_BL.linear().transpose();
  for (int i = 0; i <= last; ++i) {
    const FastJoint& f = fast_[static_cast<std::size_t>(i)];
    const Eigen::Vector3d a = f.axis_z ? Eigen::Vector3d(R[i].col(2)) : Eigen::Vector3d(R[i] * f.axis);
    Eigen::Vector3d v;
    Eigen::Vector3d w;
    if (f.prismatic) {
      v = a;
      w.setZero();
    } else {
      w = a;
      // kSpatial: velocity of the point at the base origin; others: of the link origin.
      v = frame == JacobianFrame::kSpatial ? Eigen::Vector3d(p[i].cross(a)) : Eigen::Vector3d(a.cross(p_L - p[i]));
    }
    if (frame == JacobianFrame::kBody) {
      J.block<3, 1>(0, i) = R_LB * v;
      J.block<3, 1>(3, i) = R_LB * w;
    } else {
      J.block<3, 1>(0, i) = v;
      J.block<3, 1>(3, i) = w;
    }
  }
}

void RobotModel::jacobian(const Eigen::Ref<const VectorX>& q, Matrix6X& J, JacobianFrame frame, int link) const {
  if (link < 0) link = tip_link_;
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  Eigen::Matrix3d R[kMaxDof];
  Eigen::Vector3d p[kMaxDof];
  Eigen::Isometry3d X = L.X_JL;
  if (L.joint >= 0) {
    jointFrames(q, L.joint, R, p);
    X.linear() = R[L.joint] * L.X_JL.linear();
    X.translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
  }
  jacobianFromFrames(R, p, link, X, J, frame);
}

void RobotModel::forwardKinematicsAndJacobian(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d& X_BT, Matrix6X& J,
                                              JacobianFrame frame) const {
  const LinkInfo& L = links_[static_cast<std::size_t>(tip_link_)];
  Eigen::Matrix3d R[kMaxDof];
  Eigen::Vector3d p[kMaxDof];
  X_BT = L.X_JL;
  if (L.joint >= 0) {
    jointFrames(q, L.joint, R, p);
    X_BT.linear() = R[L.joint] * L.X_JL.linear();
    X_BT.translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
  }
  jacobianFromFrames(R, p, tip_link_, X_BT, J, frame);
}

}  // namespace duet
