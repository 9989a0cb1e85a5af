#pragma once
/// Time derivatives of a serial chain's spatial Jacobian (JacobianFrame::kSpatial) along a motion, from the
/// Jacobian itself. Column j is the twist xi_j of joint j in the base frame; it moves only with the joints
/// before it, as d xi_j / dt = [W_j, xi_j] with W_j = sum_{i<j} qd_i xi_i (Murray, Li and Sastry, the Lie bracket
/// of twists). So Jdot and Jddot cost O(n) brackets and are exact: no differences, no second FK pass.
/// Twists are ordered [v; w], as every Jacobian in duet. Pure, allocation-free, thread-safe.
#include "duet/kinematics/types.hpp"

namespace duet {

/// The Lie bracket [a, b] = ad_a b of twists a = [v_a; w_a], b = [v_b; w_b]: [w_a x v_b + v_a x w_b; w_a x w_b].
inline Vector6 twistBracket(const Vector6& a, const Vector6& b) {
  const Eigen::Vector3d va = a.head<3>(), wa = a.tail<3>(), vb = b.head<3>(), wb = b.tail<3>();
  Vector6 out;
  out.head<3>() = wa.cross(vb) + va.cross(wb);
  out.tail<3>() = wa.cross(wb);
  return out;
}

/// Jdot, the rate of the spatial Jacobian J (columns in joint order) along a motion with joint velocity qd
/// (Jdot qd is the acceleration term of J qdd + Jdot qd). Precondition: qd has J's columns.
inline void spatialJacobianRate(const Matrix6X& J, const Eigen::Ref<const VectorX>& qd, Matrix6X& J_rate) {
  J_rate.resize(6, J.cols());
  Vector6 W = Vector6::Zero();
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    const Vector6 xi = J.col(j);
    J_rate.col(j) = twistBracket(W, xi);
    W += qd[j] * xi;
  }
}

/// Jddot, the second rate of J along a motion with joint velocity qd and acceleration qdd.
inline void spatialJacobianSecondRate(const Matrix6X& J, const Eigen::Ref<const VectorX>& qd,
                                      const Eigen::Ref<const VectorX>& qdd, Matrix6X& J_second) {
  J_second.resize(6, J.cols());
  Vector6 W = Vector6::Zero(), W_rate = Vector6::Zero();
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    const Vector6 xi = J.col(j);
    const Vector6 xi_rate = twistBracket(W, xi);
    J_second.col(j) = twistBracket(W_rate, xi) + twistBracket(W, xi_rate);
    W += qd[j] * xi;
    W_rate += qdd[j] * xi + qd[j] * xi_rate;
  }
}

}  // namespace duet
