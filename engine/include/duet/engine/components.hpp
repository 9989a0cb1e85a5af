#pragma once
/// Connected components of the closed chain's configurations, told apart without a search.
///
/// The planner moves every bounded joint continuously and never re-reads it modulo 2 pi: a configuration is a
/// point of R^n (the joint values as a controller reads them), not of the torus. Each arm's tool rotation has a
/// lift to the unit quaternions that is continuous in those values (RobotModel::rotationLift; a 2 pi turn of
/// one joint flips its sign). On the constraint the two tools' world rotations differ by a fixed rotation, so
/// their lifts differ by a fixed quaternion up to a sign, and along a continuous motion the sign cannot jump:
/// it is the same at every state of a connected component (the closed chain's Z2 class). Two states with
/// different signs are joined by no continuous motion on the constraint, whatever the obstacles: proven, not
/// searched. The invariant holds for every system whose joints are all bounded (revolute or prismatic); a
/// continuous (unbounded) joint is read modulo 2 pi, so a full turn of it is a motion and the sign is no
/// invariant there (the Gen3).
#include <string>

#include "duet/engine/bimanual_system.hpp"

namespace duet {

/// The lift class of full states: +1 / -1 relative to a reference state, or 0 when the system has none.
class LiftClass {
 public:
  explicit LiftClass(const BimanualSystem& sys);
  /// True when the class separates components (no continuous joint on either arm).
  [[nodiscard]] bool defined() const { return defined_; }
  /// The relative lift of a full state (system order): left tool lift^-1 * right tool lift, in the world.
  [[nodiscard]] Eigen::Quaterniond relativeLift(const VectorX& q) const;
  /// +1 when a and b have the same class, -1 when no continuous motion on the constraint joins them, 0 when
  /// the class is not defined. Both must satisfy the constraint (the lifts are then equal up to sign).
  [[nodiscard]] int compare(const VectorX& a, const VectorX& b) const;
  /// The invariant that differs, in words (for a message).
  static const char* const kReason;
  /// Why a goal configuration `b` is not connected to a start of the other class, for a message: kReason and
  /// the single joints of `b` whose reading 2 pi away (within its limits) would put it in the start's class.
  [[nodiscard]] std::string explain(const VectorX& b) const;

 private:
  const BimanualSystem& sys_;
  bool defined_ = false;
};

}  // namespace duet
