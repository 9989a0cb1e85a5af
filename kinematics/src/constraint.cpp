#include "duet/kinematics/constraint.hpp"

#include "duet/kinematics/lie.hpp"

namespace duet {

ConstraintResidual constraintResidual(const Eigen::Isometry3d& X_WL, const Eigen::Isometry3d& X_WF,
                                      const Eigen::Isometry3d& T_LF) {
  const Eigen::Isometry3d E = (X_WL * T_LF).inverse() * X_WF;
  ConstraintResidual r;
  r.twist = se3Log(E);
  r.position_error = E.translation().norm();
  r.rotation_error = r.twist.tail<3>().norm();
  return r;
}

ConstraintResidual constraintResidual(const BimanualSetup& setup, const Eigen::Ref<const VectorX>& q_left,
                                      const Eigen::Ref<const VectorX>& q_right, const Eigen::Isometry3d& X_LR) {
  return constraintResidual(setup.arm(Arm::kLeft).toolPose(q_left), setup.arm(Arm::kRight).toolPose(q_right), X_LR);
}

}  // namespace duet
