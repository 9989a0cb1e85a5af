#pragma once
/// The hard relative-pose constraint and its residual (paper eq. 3):
///   F(q) = log((X_WL(q_L) * T)^-1 * X_WF(q_F))^v in R^6, ordered [v; w],
/// where X_WL, X_WF are the world poses of the leader and follower tool frames (base poses and tool offsets
/// included) and T = X_{T_L T_F}. Pure functions, thread-safe, allocation-free.
#include "duet/kinematics/setup.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

struct ConstraintResidual {
  Vector6 twist = Vector6::Zero();  ///< log((X_WL T)^-1 X_WF)^v
  double position_error = 0.0;      ///< m: distance between the follower tool origin and its target
  double rotation_error = 0.0;      ///< rad: angle of the rotation between the follower tool and its target
};

/// Residual from the two tool poses and T_LF = X_{T_L T_F}.
ConstraintResidual constraintResidual(const Eigen::Isometry3d& X_WL, const Eigen::Isometry3d& X_WF,
                                      const Eigen::Isometry3d& T_LF);

/// Residual of a bimanual configuration of a setup: q_left, q_right in URDF chain order, T = X_LR of the setup
/// (left to right). The residual is measured at the right arm (left as leader); its norms do not depend on
/// which arm leads.
ConstraintResidual constraintResidual(const BimanualSetup& setup, const Eigen::Ref<const VectorX>& q_left,
                                      const Eigen::Ref<const VectorX>& q_right, const Eigen::Isometry3d& X_LR);

}  // namespace duet
