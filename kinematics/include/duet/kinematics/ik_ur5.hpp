#pragma once
/// Closed-form inverse kinematics of the Universal Robots UR5 (CB series), all 8 branches.
///
/// Model: standard DH (UR convention) d1, a2, a3, d4, d5, d6 with alpha = [pi/2, 0, 0, pi/2, -pi/2, 0] and
/// X_BT(q) = A DH(q) C, where A = Rz(pi) for the ROS base_link (A = I for a chain rooted at the DH base frame)
/// and C is the constant pose of the model's tip in DH frame 6 (identity for tool0); both are identified and
/// verified numerically against the RobotModel at construction.
///
/// Branch bits (stable): kShoulderBit set when cos(theta1 - phi) < 0 (phi = azimuth of the wrist point o5 in
/// the DH base; "shoulder right/back"), kWristBit set when sin(theta5) < 0, kElbowBit set when sin(theta3) < 0.
/// Singular sets: the wrist (sin theta5 = 0: theta4 and theta6 rotate about parallel axes, only their sum is
/// determined) — theta6 is taken from the seed (solve) or 0 (solveAll) and theta4 absorbs the rest, so the pose
/// is still reproduced; the shoulder (wrist point at distance d4 from the base axis: both shoulder branches
/// coincide) and the stretched / folded elbow (cos theta3 = +-1: both elbow branches coincide). Targets beyond
/// them by more than 1e-12 (relative) are kUnreachable for that branch.
/// Rounded axes: the shipped URDF rounds pi/2 to 1.570796327 in three joint origins (its 1e-11 m offsets are that
/// same rotation applied to d5 and d6), which is exactly a DH arm with alpha_1, alpha_4, alpha_5 off by ~2e-10 rad.
/// The constructor identifies those three twists (Gauss-Newton on the FK of fixed configurations) and the closed
/// form is derived for arbitrary alpha_1, alpha_4, alpha_5 (joints 2-4 parallel), so its solutions reproduce the
/// model itself to round-off, with no iteration. Only where that is not enough is a solution polished by damped
/// Newton steps on the model (DlsIkSolver::polish, to 1e-12 m / rad, or 1e-10 where it stalls at a singular set):
/// every solution when the model deviates from the identified geometry by more than 1e-13 (polishes()), and, with
/// tilted twists, the wrist-singular ones (|sin theta5| < 1e-8: theta6 is then only determined by the 1e-10
/// deviations, and the free choice below is kept). Branch ids are those of the closed form.
/// Representatives: every joint has range 4 pi (elbow 2 pi), so an angle has two representatives in range;
/// solve() picks, per joint, the one nearest the seed; solveAll() returns the principal values in (-pi, pi].
#include <memory>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_solver.hpp"

namespace duet {

/// UR DH lengths in m (defaults: UR5 CB series, ur_description default_kinematics.yaml).
struct Ur5Dh {
  double d1 = 0.089159;
  double a2 = -0.425;
  double a3 = -0.39225;
  double d4 = 0.10915;
  double d5 = 0.09465;
  double d6 = 0.0823;
};

/// The analytic UR5 solver. Immutable, thread-safe, allocation-free.
class Ur5IkSolver final : public IkSolver {
 public:
  static constexpr int kNumBranches = 8;
  static constexpr int kShoulderBit = 1;
  static constexpr int kWristBit = 2;
  static constexpr int kElbowBit = 4;

  /// Throws std::invalid_argument when the model does not have these kinematics (see matches()).
  explicit Ur5IkSolver(std::shared_ptr<const RobotModel> model, const Ur5Dh& dh = {});
  /// True when the model's FK equals A DH(q) C on fixed test configurations (1e-9) for A in {Rz(pi), I} and some
  /// constant C; then *A_out and *C_out (if given) receive them.
  static bool matches(const RobotModel& model, const Ur5Dh& dh = {}, Eigen::Isometry3d* A_out = nullptr,
                      Eigen::Isometry3d* C_out = nullptr, double* deviation_out = nullptr);
  /// True when every solution is polished on the model (it deviates from the identified DH geometry by > 1e-13).
  [[nodiscard]] bool polishes() const { return polish_all_; }
  /// Largest FK deviation (m, rotation entries) of the model from the identified DH form on the test configurations.
  [[nodiscard]] double geometryDeviation() const { return deviation_; }

  [[nodiscard]] int dof() const override { return 6; }
  [[nodiscard]] const RobotModel& model() const override { return *model_; }
  [[nodiscard]] const char* method() const override { return "ur5_analytic"; }
  [[nodiscard]] const Ur5Dh& dh() const { return dh_; }

  /// The branch of q nearest the seed: all branches, joint representatives nearest the seed, the solution with
  /// the smallest Euclidean joint distance to the seed. kUnreachable when no branch reaches the target,
  /// kJointLimits when none is within limits. ws is not used.
  [[nodiscard]] IkStatus solve(const Eigen::Isometry3d& X_BT_target, const Eigen::Ref<const VectorX>& seed,
                               IkWorkspace& ws, VectorX& q_out) const override;
  /// Every reachable branch within limits (principal angles, deduplicated at the singular sets), in increasing
  /// branch id; entries carry their branch bits.
  [[nodiscard]] IkStatus solveAll(const Eigen::Isometry3d& X_BT_target, IkWorkspace& ws,
                                  IkSolutions& out) const override;
  /// Same without a workspace.
  [[nodiscard]] IkStatus solveAll(const Eigen::Isometry3d& X_BT_target, IkSolutions& out) const;
  /// IkSolver: the wrist point lies inside the cylinder of radius d4 about joint 1's axis, where no branch
  /// exists (slack 1e-9, 1e-6 when polishing). Only this first condition of the closed form is tested: the
  /// elbow's needs the whole shoulder/wrist solution, as costly as a solve.
  [[nodiscard]] bool outsideWorkspace(const Eigen::Isometry3d& X_BT_target) const override;
  /// One branch of the closed form on the identified geometry (principal angles, not limit-checked, not
  /// polished); theta6_free is used at the wrist singularity.
  [[nodiscard]] IkStatus solveBranch(const Eigen::Isometry3d& X_BT_target, int branch, double theta6_free,
                                     VectorX& q_out) const;
  /// Branch bits of a configuration (the inverse of solveBranch's branch argument).
  [[nodiscard]] int branchOf(const Eigen::Ref<const VectorX>& q) const;
  /// X_BT of the DH model (A DH(q) C): equals model().forwardKinematics(q).
  [[nodiscard]] Eigen::Isometry3d analyticFk(const Eigen::Ref<const VectorX>& q) const;

 private:
  // All 8 branches at once (sharing the computation); valid[b] tells whether branch b reaches the target,
  // singular[b] whether it took the free theta6 of the wrist singularity.
  void solveBranches(const Eigen::Isometry3d& X_BT, double theta6_free, double (*q)[6], bool* valid,
                     bool* singular) const;

  // Polishes q (in/out) when polishes(), or when it is wrist-singular on tilted twists; returns kSolved when the
  // pose is reproduced to the tolerance.
  IkStatus finish(const Eigen::Isometry3d& X_BT, bool singular, VectorX& q) const;

  std::shared_ptr<const RobotModel> model_;
  std::unique_ptr<const DlsIkSolver> polish_;
  Ur5Dh dh_;
  double ca_[6] = {};  // cos / sin of the identified twists alpha_i
  double sa_[6] = {};
  bool tilted_ = false;      // alpha_1, alpha_4 or alpha_5 differ from +-pi/2
  bool polish_all_ = false;  // the model deviates from the identified form by > 1e-13
  bool principal_in_limits_ = false;  // every joint revolute with limits holding [-pi, pi]
  double deviation_ = 0.0;
  Eigen::Isometry3d A_inv_;  // DH base in the model base, inverted
  Eigen::Isometry3d C_inv_;  // model tip in DH frame 6, inverted
  Eigen::Isometry3d A_;
  Eigen::Isometry3d C_;
};

}  // namespace duet
