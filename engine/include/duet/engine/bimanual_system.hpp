#pragma once
/// The bimanual system the planner works on: the two arms of a setup with one of them leading, the relative
/// transform, the follower chart sigma (paper eq. 6-7), state validity (paper III-C) and the wrapped,
/// follower-weighted metric (paper eq. 8).
///
/// A state is the full bimanual configuration [q_leader; q_follower], each part in URDF chain order. Every
/// state the planner stores satisfies the constraint by construction: its follower part comes from the
/// follower's IK for the leader's tool pose times T.
///
/// Thread-safety: immutable after construction, shareable as const; every method takes the caller's
/// per-thread SystemWorkspace.
#include <memory>
#include <random>
#include <string>

#include "duet/collision/collision_world.hpp"
#include "duet/engine/metric.hpp"
#include "duet/kinematics/constraint.hpp"
#include "duet/kinematics/ik_solver.hpp"
#include "duet/kinematics/setup.hpp"

namespace duet {

/// Why a state (or a step) is not valid.
enum class StateStatus {
  kValid,
  kInvalidInput,      ///< wrong size or non-finite entries
  kIkFailed,          ///< the follower (or, in Cartesian mode, the leader) IK did not converge
  kJointLimits,       ///< a joint outside its position limits
  kSingular,          ///< the follower within the singularity margin
  kCollision,         ///< a collision (self, arm-arm, scene, held object)
  kConstraint,        ///< the relative-pose residual above tolerance (only for states given from outside)
  kOutsideWorkspace,  ///< the leader's tool outside the bimanual reachability box
  kJump,              ///< a step whose follower motion is out of proportion to the leader's (continuity bound)
};
const char* to_string(StateStatus s);

/// Settings of the system (all documented in docs/engine.md).
struct SystemSettings {
  /// Smallest singular value of the follower's 6 x n spatial Jacobian below which a state is rejected
  /// (m/rad mixed units; the Jacobian's linear rows dominate). Paper III-C.
  double singularity_margin = 0.005;
  /// Metric weight of the follower joints relative to the leader's (paper eq. 8: follower emphasised).
  double follower_weight = 2.0;
  /// Residual tolerance of every stored state (m and rad).
  double residual_tolerance = 1e-10;
  /// Collision padding (m), passed to the collision world at creation.
  double padding = 0.0;
  /// Number of leader samples used to build the reachability box; 0 disables the box.
  int reachability_samples = 4000;
  std::uint64_t reachability_seed = 0xb0c5;
  /// FK+Jacobian evaluations allowed to the corrector of one interpolation step (liftStep). A step of up to
  /// joint_step from a valid state converges in 4 to 6 of them (iiwa, 0.02 rad): a corrector still short of
  /// the target after 12 is walking toward an unreachable one, and the general budget (40) only wastes time
  /// there. Must be >= 1.
  int step_ik_evaluations = 12;
};

/// Per-thread scratch of one planner (or one user) of a BimanualSystem. Not thread-safe.
struct SystemWorkspace {
  explicit SystemWorkspace(const CollisionWorld& world, std::uint64_t seed = 1) : ik(seed), collision(world) {}
  IkWorkspace ik;
  CollisionContext collision;
  Matrix6X J;
  VectorX q_left, q_right;
  IkSolutions solutions;
};

class BimanualSystem {
 public:
  /// Builds the system. `X_LR` is T in the setup's left->right convention; `leader` picks the leading arm.
  /// Throws std::invalid_argument on inconsistent inputs (null pointers, IK solver/model mismatch).
  BimanualSystem(std::shared_ptr<const BimanualSetup> setup, std::shared_ptr<const CollisionWorld> world,
                 const Eigen::Isometry3d& X_LR, Arm leader, const SystemSettings& settings = {});

  [[nodiscard]] const BimanualSetup& setup() const { return *setup_; }
  [[nodiscard]] std::shared_ptr<const BimanualSetup> setupPtr() const { return setup_; }
  [[nodiscard]] const CollisionWorld& world() const { return *world_; }
  [[nodiscard]] std::shared_ptr<const CollisionWorld> worldPtr() const { return world_; }
  [[nodiscard]] const SystemSettings& settings() const { return settings_; }
  [[nodiscard]] Arm leader() const { return leader_; }
  [[nodiscard]] Arm follower() const { return other(leader_); }
  [[nodiscard]] const Eigen::Isometry3d& X_LR() const { return X_LR_; }
  /// T_LF = X_{T_leader T_follower}.
  [[nodiscard]] const Eigen::Isometry3d& T_LF() const { return T_LF_; }
  [[nodiscard]] int leaderDof() const { return n_leader_; }
  [[nodiscard]] int followerDof() const { return n_follower_; }
  [[nodiscard]] int dof() const { return n_leader_ + n_follower_; }
  [[nodiscard]] const RobotModel& leaderModel() const { return *setup_->arm(leader_).model; }
  [[nodiscard]] const RobotModel& followerModel() const { return *setup_->arm(follower()).model; }
  /// The arms' IK solvers: analytic where the kinematics allow (used for all-solutions queries: start/goal
  /// preimages, sample lifts), and the warm-started DLS correctors used along edges (the more continuous
  /// choice: an analytic solve keeps the seed's branch / arm angle and cannot follow the self-motion).
  [[nodiscard]] const IkSolver& leaderIk() const { return *ik_[index(leader_)]; }
  [[nodiscard]] const IkSolver& followerIk() const { return *ik_[index(follower())]; }
  [[nodiscard]] const IkSolver& leaderCorrector() const { return *corrector_[index(leader_)]; }
  [[nodiscard]] const IkSolver& followerCorrector() const { return *corrector_[index(follower())]; }
  [[nodiscard]] std::shared_ptr<const IkSolver> ikSolver(Arm a) const { return ik_[index(a)]; }
  /// The metric of paper eq. 8 over full states.
  [[nodiscard]] const WeightedWrappedMetric& metric() const { return metric_; }
  /// Wrap flags over full states (continuous joints).
  [[nodiscard]] bool wraps(int i) const { return metric_.wraps(i); }
  /// Lower/upper position limits of full states (+-inf for continuous joints) and sampling bounds.
  [[nodiscard]] const VectorX& lower() const { return lower_; }
  [[nodiscard]] const VectorX& upper() const { return upper_; }
  [[nodiscard]] const VectorX& velocityLimits() const { return velocity_; }
  [[nodiscard]] const VectorX& accelerationLimits() const { return acceleration_; }

  /// World pose of the leader's tool for leader joints q_L.
  [[nodiscard]] Eigen::Isometry3d leaderToolPose(const Eigen::Ref<const VectorX>& q_L) const;
  /// IK target of the leader model's tip (in its base frame) for a world pose of the leader's tool.
  [[nodiscard]] Eigen::Isometry3d leaderTipTarget(const Eigen::Isometry3d& X_WT) const;
  /// The follower model's tip target X_BE* (in the follower base frame) for a leader configuration.
  [[nodiscard]] Eigen::Isometry3d followerTipTarget(const Eigen::Ref<const VectorX>& q_L) const;
  /// The chart sigma: the follower configuration for q_L by the follower's IK warm-started from seed_F.
  [[nodiscard]] IkStatus lift(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                              SystemWorkspace& ws, VectorX& q_F) const;
  /// lift() for one interpolation step (seed_F one step from the solution): the same corrector with the
  /// budget of SystemSettings::step_ik_evaluations, so that steps toward unreachable targets fail fast; a
  /// target the follower's closed form proves unreachable (IkSolver::outsideWorkspace) fails with no solve.
  /// One Gauss-Newton step (minimum-norm, damped only against round-off) of q_F (in/out) towards
  /// followerTipTarget(q_L): a solution lift() accepted at its tolerance (1e-12) lands within round-off of the
  /// constraint, so that nearby re-solves differ as smoothly as the constraint does (the exported positions'
  /// finite differences match liftMotion's derivatives). q_F unchanged when the step is not finite. No allocation.
  void refineLift(const Eigen::Ref<const VectorX>& q_L, VectorX& q_F, SystemWorkspace& ws) const;
  [[nodiscard]] IkStatus liftStep(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                                  SystemWorkspace& ws, VectorX& q_F) const;
  /// The velocity and acceleration of the lifted follower, t -> lift(q_L(t), s(t)) for a leader moving with
  /// (qd_L, qdd_L) and a seed s_F moving with (sd_F, sdd_F), at q_F = lift(q_L, s_F) (refined or not). The
  /// follower's spatial twist is the leader's carried by the fixed base-to-base transform, and its derivative
  /// the leader's spatial acceleration carried the same way (J qd = V, J qdd + Jdot qd = A; Jdot and Jddot from
  /// the Jacobians' columns, kinematics/jacobian_rate.hpp). A follower with more joints than the task keeps the
  /// lift's redundancy rule: warm DLS steps are minimum-norm, so the lift lands where the correction q_F - s_F
  /// has no part in J's null space (to second order in the correction), and the null-space parts of qd_F and
  /// qdd_F follow from differentiating that condition. Exact for a 6-joint follower; for a redundant one up to
  /// terms of the second order in the correction. False (outputs unspecified) where the follower is singular.
  /// No allocation.
  bool liftMotion(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& qd_L,
                  const Eigen::Ref<const VectorX>& qdd_L, const Eigen::Ref<const VectorX>& q_F,
                  const Eigen::Ref<const VectorX>& s_F, const Eigen::Ref<const VectorX>& sd_F,
                  const Eigen::Ref<const VectorX>& sdd_F,
                  VectorX& qd_F, VectorX& qdd_F) const;

  /// The chart for a sample: the follower for q_L on a random branch / redundancy (analytic followers: a
  /// random one of all IK solutions; numeric followers: a short-budget solve from a random seed, so that the
  /// many unreachable samples fail fast).
  [[nodiscard]] IkStatus liftRandom(const Eigen::Ref<const VectorX>& q_L, std::mt19937_64& rng, SystemWorkspace& ws,
                                    VectorX& q_F) const;

  /// A valid state drawn at random: leader uniform within its sampling bounds, follower by liftRandom, kept
  /// when check() accepts it; up to `max_attempts` draws. False when none was found.
  [[nodiscard]] bool randomValidState(std::mt19937_64& rng, SystemWorkspace& ws, VectorX& q,
                                      long max_attempts = 20000) const;

  /// Validity of a state built by the chart (limits, singularity margin, collision). Does not recheck the
  /// residual (it holds by construction); use checkExternal for states from outside.
  [[nodiscard]] StateStatus check(const Eigen::Ref<const VectorX>& q, SystemWorkspace& ws) const;
  /// Like check, plus the residual and finiteness: for start/goal states given by a user.
  [[nodiscard]] StateStatus checkExternal(const Eigen::Ref<const VectorX>& q, SystemWorkspace& ws) const;
  /// Smallest singular value of the follower's spatial Jacobian at q_F.
  [[nodiscard]] double followerSigmaMin(const Eigen::Ref<const VectorX>& q_F, SystemWorkspace& ws) const;
  /// followerSigmaMin(q_F) < margin, decided without an eigen-decomposition: J J^T - margin^2 I fails a
  /// Cholesky factorization exactly when its smallest eigenvalue is not positive (about 5x cheaper).
  [[nodiscard]] bool followerWithinSingularMargin(const Eigen::Ref<const VectorX>& q_F, double margin,
                                                  SystemWorkspace& ws) const;
  /// True if the leader tool position of q_L lies in the reachability box (always true when disabled).
  [[nodiscard]] bool inReachabilityBox(const Eigen::Ref<const VectorX>& q_L) const;
  [[nodiscard]] const Eigen::AlignedBox3d& reachabilityBox() const { return reach_box_; }
  /// Residual of a full state (m, rad).
  [[nodiscard]] ConstraintResidual residual(const Eigen::Ref<const VectorX>& q) const;

  /// Splits a full state into left/right arm configurations (and back).
  void toLeftRight(const Eigen::Ref<const VectorX>& q, VectorX& q_left, VectorX& q_right) const;
  [[nodiscard]] VectorX fromLeftRight(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right) const;
  /// Joint names of a full state, "<arm>/<urdf joint>".
  [[nodiscard]] std::string jointName(int i) const;

 private:
  void buildReachabilityBox();

  std::shared_ptr<const BimanualSetup> setup_;
  std::shared_ptr<const CollisionWorld> world_;
  std::shared_ptr<const IkSolver> ik_[2];
  std::shared_ptr<const IkSolver> corrector_[2];
  std::shared_ptr<const IkSolver> step_corrector_[2];  // corrector_ with the step budget
  std::shared_ptr<const IkSolver> sampling_ik_;  // short-budget DLS for numeric followers, else null
  Eigen::Isometry3d X_LR_, T_LF_;
  Arm leader_;
  SystemSettings settings_;
  int n_leader_ = 0, n_follower_ = 0;
  WeightedWrappedMetric metric_;
  VectorX lower_, upper_, velocity_, acceleration_;
  // Follower target chain: X_BF_E* = X_BF_W * X_WBL * FK_L(q_L) * X_L_EeT * T_LF * X_F_TEe
  Eigen::Isometry3d X_WBL_, X_LeeT_, X_BFW_, X_TEeF_, X_WBL_inv_, X_TEeL_;
  Matrix6 Ad_BFBL_;  // spatial twists from the leader's base frame to the follower's: adjoint(X_BFW * X_WBL)
  Eigen::AlignedBox3d reach_box_;
  bool box_enabled_ = false;
};

/// The same system with the other arm leading (same setup, world, T and settings; no reachability box, the
/// second chart of the manifold: it is regular where this system's follower is singular). States of one are
/// the other's with the two parts exchanged (swapRoles).
std::shared_ptr<const BimanualSystem> makeRoleSwapped(const BimanualSystem& sys);

/// A full state of `sys` ([leader; follower]) in the ordering of its role-swapped system ([follower; leader]).
void swapRoles(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& q, VectorX& out);

}  // namespace duet
