#pragma once
/// Test-only references for RobotModel's forward kinematics and Jacobians, built from the model's public joint
/// and link data (never from its hot-path tables), so the optimised routines can be checked against them:
///  - LegacyKinematics: the routine RobotModel used before its chain was specialised (Eigen 3x3 products with
///    the fixed joint rotations as stored, one 2-column update per z-axis joint, sin and cos apart). The
///    benchmarks time it beside the model in the same run.
///  - plainForwardKinematics / plainSpatialJacobian: the chain product written as plainly as possible
///    (X = X * X_PJ * joint motion, one Isometry3d product per joint; Jacobian columns from the joint axes),
///    with no shortcut at all.
#include <cmath>

#include "duet/kinematics/robot_model.hpp"

namespace duet::test {

class LegacyKinematics {
 public:
  explicit LegacyKinematics(const RobotModel& m) : m_(&m) {
    for (const JointInfo& j : m.joints()) {
      Joint f;
      f.R_PJ = j.X_PJ.linear();
      f.p_PJ = j.X_PJ.translation();
      f.axis = j.axis;
      f.identity_rotation = f.R_PJ.isIdentity(0.0);
      f.axis_z = j.axis == Eigen::Vector3d::UnitZ();
      f.prismatic = j.type == JointType::kPrismatic;
      fast_[n_++] = f;
    }
  }

  /// Pose of link `link` (default: the tip) in the base frame.
  [[nodiscard]] Eigen::Isometry3d forwardKinematics(const Eigen::Ref<const VectorX>& q, int link = -1) const {
    if (link < 0) link = m_->tipLink();
    const LinkInfo& L = m_->links()[static_cast<std::size_t>(link)];
    if (L.joint < 0) return L.X_JL;
    Eigen::Matrix3d R[kMaxDof];
    Eigen::Vector3d p[kMaxDof];
    jointFrames(q, L.joint, R, p);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R[L.joint] * L.X_JL.linear();
    X.translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
    return X;
  }

  /// Jacobian of link `link` (default: the tip) in the requested frame.
  void jacobian(const Eigen::Ref<const VectorX>& q, Matrix6X& J, JacobianFrame frame = JacobianFrame::kSpatial,
                int link = -1) const {
    if (link < 0) link = m_->tipLink();
    const LinkInfo& L = m_->links()[static_cast<std::size_t>(link)];
    Eigen::Matrix3d R[kMaxDof];
    Eigen::Vector3d p[kMaxDof];
    Eigen::Isometry3d X = L.X_JL;
    if (L.joint >= 0) {
      jointFrames(q, L.joint, R, p);
      X.linear() = R[L.joint] * L.X_JL.linear();
      X.translation() = p[L.joint] + R[L.joint] * L.X_JL.translation();
    }
    J.setZero(6, m_->dof());
    const Eigen::Vector3d& p_L = X.translation();
    const Eigen::Matrix3d R_LB = X.linear().transpose();
    for (int i = 0; i <= L.joint; ++i) {
      const Joint& f = fast_[i];
      const Eigen::Vector3d a = f.axis_z ? Eigen::Vector3d(R[i].col(2)) : Eigen::Vector3d(R[i] * f.axis);
      Eigen::Vector3d v;
      Eigen::Vector3d w;
      if (f.prismatic) {
        v = a;
        w.setZero();
      } else {
        w = a;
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

 private:
  struct Joint {
    Eigen::Matrix3d R_PJ;
    Eigen::Vector3d p_PJ;
    Eigen::Vector3d axis;
    bool identity_rotation = true;
    bool axis_z = true;
    bool prismatic = false;
  };

  void jointFrames(const Eigen::Ref<const VectorX>& q, int last, Eigen::Matrix3d* R, Eigen::Vector3d* p) const {
    Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
    Eigen::Vector3d pc = Eigen::Vector3d::Zero();
    for (int i = 0; i <= last; ++i) {
      const Joint& f = fast_[i];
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

  const RobotModel* m_;
  Joint fast_[kMaxDof];
  int n_ = 0;
};

/// The motion of joint i at q_i in its own frame: a rotation about, or a translation along, its axis.
inline Eigen::Isometry3d plainJointMotion(const JointInfo& j, double q) {
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  if (j.type == JointType::kPrismatic) M.translation() = j.axis * q;
  else M.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
  return M;
}

/// X_BL = X_P0J0 M0(q0) X_P1J1 M1(q1) ... X_JL, one product per factor.
inline Eigen::Isometry3d plainForwardKinematics(const RobotModel& m, const Eigen::Ref<const VectorX>& q, int link) {
  const LinkInfo& L = m.links()[static_cast<std::size_t>(link)];
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i <= L.joint; ++i) {
    const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
    X = X * j.X_PJ * plainJointMotion(j, q[i]);
  }
  return X * L.X_JL;
}

/// Spatial Jacobian of link `link`: column i is [p_i x w_i; w_i] (revolute) or [w_i; 0] (prismatic) with w_i the
/// axis of joint i in the base frame and p_i the origin of its frame; zero for joints after the link's joint.
inline Matrix6X plainSpatialJacobian(const RobotModel& m, const Eigen::Ref<const VectorX>& q, int link) {
  const LinkInfo& L = m.links()[static_cast<std::size_t>(link)];
  Matrix6X J = Matrix6X::Zero(6, m.dof());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i <= L.joint; ++i) {
    const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
    X = X * j.X_PJ;  // the joint frame; its motion does not move its own axis
    const Eigen::Vector3d w = X.linear() * j.axis;
    if (j.type == JointType::kPrismatic) {
      J.col(i).head<3>() = w;
    } else {
      J.col(i).head<3>() = X.translation().cross(w);
      J.col(i).tail<3>() = w;
    }
    X = X * plainJointMotion(j, q[i]);
  }
  return J;
}

}  // namespace duet::test
