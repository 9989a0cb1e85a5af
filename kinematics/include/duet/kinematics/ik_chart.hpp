#pragma once
/// The follower chart sigma of the paper (eqs. 6-7): a leader configuration q_L lifts to the bimanual state
/// (q_L, IK_F(X_WL(q_L) T_LF; seed_F)), and the leader's IK preimages of a tool pose (start/goal sets).
///
/// Frames: X_WL(q_L) = X_WB_L FK_L(q_L) X_EeT_L is the leader tool in the world, T_LF = X_{T_L T_F} =
/// leaderToFollower(X_LR, leader), and the follower IK target is its tip (= setup ee_link) in its base:
///   X_BE_F* = X_WB_F^-1 X_WL(q_L) T_LF X_EeT_F^-1 = A FK_L(q_L) B,  A = X_WB_F^-1 X_WB_L,
///   B = X_EeT_L T_LF X_EeT_F^-1 (both constant, precomputed).
#include <memory>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_factory.hpp"
#include "duet/kinematics/ik_solver.hpp"
#include "duet/kinematics/setup.hpp"

namespace duet {

class IiwaIkSolver;

/// How FollowerChart::follower solves the follower IK.
enum class FollowerMode {
  kSolver,   ///< the follower's own solver (analytic where available: UR5 nearest branch, iiwa seed psi/branch)
  kDlsWarm,  ///< always DLS warm-started from the seed (minimum-norm continuation)
};
const char* to_string(FollowerMode m);

/// The chart for one setup, one leader and one relative transform. Immutable; every const method is
/// thread-safe with a per-thread IkWorkspace; follower() and followerTarget() do not allocate.
class FollowerChart {
 public:
  /// Solvers for both arms (leader_ik may be null: leaderPreimages then returns kInvalidInput).
  /// Throws std::invalid_argument when a solver's model is not the setup arm's model or an arm's ee_link is not
  /// its model's tip link.
  FollowerChart(const BimanualSetup& setup, Arm leader, const Eigen::Isometry3d& X_LR,
                std::shared_ptr<const IkSolver> follower_ik, std::shared_ptr<const IkSolver> leader_ik,
                FollowerMode mode = FollowerMode::kSolver, const DlsSettings& dls = {});
  /// Convenience: solvers from makeIkSolver for both arms.
  FollowerChart(const BimanualSetup& setup, Arm leader, const Eigen::Isometry3d& X_LR,
                FollowerMode mode = FollowerMode::kSolver, const IkFactorySettings& factory = {});

  [[nodiscard]] Arm leader() const { return leader_; }
  [[nodiscard]] Arm follower() const { return other(leader_); }
  [[nodiscard]] FollowerMode mode() const { return mode_; }
  [[nodiscard]] const IkSolver& followerSolver() const { return *follower_ik_; }
  [[nodiscard]] const IkSolver* leaderSolver() const { return leader_ik_.get(); }
  /// T_LF = X_{T_leader, T_follower}.
  [[nodiscard]] const Eigen::Isometry3d& leaderToFollowerTool() const { return T_LF_; }

  /// World pose of the leader tool frame for q_L.
  [[nodiscard]] Eigen::Isometry3d leaderToolPose(const Eigen::Ref<const VectorX>& q_L) const;
  /// The follower's IK target for q_L: its tip link in its base link frame (X_BE_F*).
  [[nodiscard]] Eigen::Isometry3d followerTarget(const Eigen::Ref<const VectorX>& q_L) const;
  /// sigma's follower part: q_F = IK_F(followerTarget(q_L); seed_F) per mode(). kInvalidInput on non-finite or
  /// wrongly sized q_L / seed_F. One IK solve, no allocation.
  [[nodiscard]] IkStatus follower(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                                  IkWorkspace& ws, VectorX& q_F) const;
  /// sigma with explicit redundancy parameters (iiwa follower only: arm angle psi, branch bits; see
  /// ik_iiwa.hpp). kInvalidInput when the follower solver is not IiwaIkSolver.
  [[nodiscard]] IkStatus followerAt(const Eigen::Ref<const VectorX>& q_L, double psi, int branch, VectorX& q_F) const;

  /// The leader's IK preimages of the leader tool pose X_WT (world): at most min(n, kMaxIkSolutions) solutions
  /// (UR5: all branches; iiwa: psi grid x branches; DLS: distinct cold solutions). kSolved when out.size > 0.
  /// Not a hot path.
  [[nodiscard]] IkStatus leaderPreimages(const Eigen::Isometry3d& X_WT, int n, IkWorkspace& ws, IkSolutions& out) const;

 private:
  Arm leader_;
  FollowerMode mode_;
  std::shared_ptr<const RobotModel> leader_model_;
  std::shared_ptr<const IkSolver> follower_ik_;
  std::shared_ptr<const IkSolver> leader_ik_;
  std::shared_ptr<const DlsIkSolver> follower_dls_;  // for kDlsWarm
  const IiwaIkSolver* follower_iiwa_ = nullptr;      // non-null when the follower solver is analytic iiwa
  Eigen::Isometry3d T_LF_;
  Eigen::Isometry3d A_;      // X_WB_F^-1 X_WB_L
  Eigen::Isometry3d B_;      // X_EeT_L T_LF X_EeT_F^-1
  Eigen::Isometry3d X_WB_L_; // leader base in world
  Eigen::Isometry3d X_EeT_L_;
};

}  // namespace duet
