#pragma once
/// SO(3) and SE(3) exponential and logarithm maps. Twists are ordered [v; w] (linear first), matching the row
/// order of every Jacobian in duet. All functions are pure, allocation-free and thread-safe.
///
/// Numerical care: near angle 0 the closed forms are replaced by Taylor series; near angle pi the SO(3) log is
/// computed from the symmetric part of R (the antisymmetric part vanishes there), so log(exp(w)) = w holds for
/// |w| up to pi (at exactly pi the axis sign is the one with a non-negative largest component).
#include "duet/kinematics/types.hpp"

namespace duet {

/// The skew-symmetric matrix [w]x such that [w]x v = w x v.
Eigen::Matrix3d skew(const Eigen::Vector3d& w);

/// exp: so(3) -> SO(3) (Rodrigues). |w| is the rotation angle in rad.
Eigen::Matrix3d so3Exp(const Eigen::Vector3d& w);

/// log: SO(3) -> so(3); the result has norm in [0, pi]. Precondition: R is a rotation matrix (orthonormal,
/// det +1) to about 1e-9; the input is not re-orthonormalized.
Eigen::Vector3d so3Log(const Eigen::Matrix3d& R);

/// exp: se(3) -> SE(3) for the twist xi = [v; w].
Eigen::Isometry3d se3Exp(const Vector6& xi);

/// log: SE(3) -> se(3), returning [v; w] with |w| in [0, pi].
Vector6 se3Log(const Eigen::Isometry3d& X);

/// The 6x6 adjoint of X for twists ordered [v; w]: Ad_X xi = (X [xi]^ X^-1)^v.
Matrix6 adjoint(const Eigen::Isometry3d& X);

/// Rotation from URDF roll-pitch-yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rpyToRotation(const Eigen::Vector3d& rpy);
/// Inverse of rpyToRotation; pitch in [-pi/2, pi/2].
Eigen::Vector3d rotationToRpy(const Eigen::Matrix3d& R);
/// A pose from a translation and URDF roll-pitch-yaw angles.
Eigen::Isometry3d poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

}  // namespace duet
