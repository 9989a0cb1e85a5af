#pragma once
/// Damped least-squares (Levenberg-Marquardt) inverse kinematics for any serial chain.
///
/// Error: the body-frame twist e = log(X(q)^-1 X_target)^v = [v; w] (lie.hpp), body Jacobian J (6 x n).
/// Step: dq = J^T (J J^T + lambda^2 I)^-1 e, solved with a 6x6 inline-storage LLT, lambda^2 = s * (lambda_min^2
/// + mu |e|^2) (error-dependent damping: vanishes at the solution, so the last iterations are Newton steps and
/// convergence is quadratic); s adapts Levenberg-Marquardt style (a step that does not reduce |e|^2 is undone
/// and s grows; an accepted step shrinks s). Steps are clamped to max_step (infinity norm, scaled uniformly),
/// bounded joints are clamped into their limits after each step, continuous joints are unbounded (no wrap, so
/// a warm solve never jumps by 2 pi from its seed).
/// Convergence (both must hold): |p_target - p(q)|_2 <= position_tolerance (m) and the rotation angle of
/// R(q)^T R_target <= rotation_tolerance (rad) — the same two norms as duet::ConstraintResidual.
/// Cf. Nakamura & Hanafusa 1986 (damped inverse), Sugihara 2011 (error-dependent LM damping).
#include <memory>

#include "duet/kinematics/ik_solver.hpp"

namespace duet {

/// Settings of DlsIkSolver. All tolerances in m and rad.
struct DlsSettings {
  double position_tolerance = 1e-12;  ///< m, Euclidean distance of the tip origin to the target origin
  double rotation_tolerance = 1e-12;  ///< rad, angle of the rotation between the tip and the target
  int max_iterations = 40;            ///< FK+Jacobian evaluations of a warm solve
  double damping_min = 1e-6;          ///< lambda_min (m or rad): floor of the damping
  double damping_error_gain = 1e-2;   ///< mu (dimensionless): lambda^2 grows with mu |e|^2 far from the target
  double max_step = 0.4;              ///< rad (or m): largest joint change per iteration (infinity norm)
  // Cold mode.
  int cold_iterations = 60;        ///< evaluations per random restart
  int cold_restarts = 200;         ///< random restarts of one cold solve (the first start is a random sample too)
  double cold_stall_error = 1e-2;  ///< restart early when |e|^2 is still above this after half the iterations
  // solveAll (numeric preimages).
  int solve_all_attempts = 128;       ///< cold solves tried by solveAll
  double distinct_threshold = 0.05;   ///< rad: solutions closer than this (infinity norm) are duplicates
};

/// Damped least-squares IK. Immutable and shareable across threads (each thread passes its own IkWorkspace).
/// No heap allocation in any solve.
class DlsIkSolver final : public IkSolver {
 public:
  /// Throws std::invalid_argument when model is null or a setting is out of range.
  explicit DlsIkSolver(std::shared_ptr<const RobotModel> model, DlsSettings settings = {});

  [[nodiscard]] int dof() const override { return model_->dof(); }
  [[nodiscard]] const RobotModel& model() const override { return *model_; }
  [[nodiscard]] const char* method() const override { return "dls"; }
  [[nodiscard]] const DlsSettings& settings() const { return settings_; }

  /// Warm solve from `seed` (the corrector of the planner): see solveWarm.
  [[nodiscard]] IkStatus solve(const Eigen::Isometry3d& X_BT_target, const Eigen::Ref<const VectorX>& seed,
                               IkWorkspace& ws, VectorX& q_out) const override {
    return solveWarm(X_BT_target, seed, ws, q_out);
  }
  /// Damped Newton iterations from `seed`; stays on the seed's branch for small displacements.
  /// kUnreachable when the target origin is beyond the chain's reach bound; kJointLimits when the iteration
  /// stalls with a joint on a limit; kNotConverged otherwise. ws.iterations = FK+Jacobian evaluations.
  [[nodiscard]] IkStatus solveWarm(const Eigen::Isometry3d& X_BT_target, const Eigen::Ref<const VectorX>& seed,
                                   IkWorkspace& ws, VectorX& q_out) const;
  /// Random restarts (uniform in samplingLower/Upper from ws.rng) until success or the budget; continuous
  /// joints of the result are in (-pi, pi]. ws.iterations = total evaluations, ws.restarts = restarts used.
  [[nodiscard]] IkStatus solveCold(const Eigen::Isometry3d& X_BT_target, IkWorkspace& ws, VectorX& q_out) const;
  /// Distinct solutions (distinct_threshold) from up to solve_all_attempts cold solves; branch = -1, psi = NaN.
  [[nodiscard]] IkStatus solveAll(const Eigen::Isometry3d& X_BT_target, IkWorkspace& ws,
                                  IkSolutions& out) const override;
  /// A few damped Newton steps from q (in/out, assumed valid and near the solution): the polish of the analytic
  /// solvers where the URDF deviates slightly from their ideal geometry. No input checks, no workspace.
  [[nodiscard]] IkStatus polish(const Eigen::Isometry3d& X_BT_target, VectorX& q, int max_evaluations) const {
    int evaluations = 0;
    return iterate(X_BT_target, q, max_evaluations, false, evaluations);
  }
  /// Upper bound (m) of the distance from the first joint's origin to the tip origin.
  [[nodiscard]] double reach() const { return reach_; }

 private:
  // Damped Newton from q (in/out); `budget` evaluations; returns kSolved, kNotConverged or kJointLimits.
  IkStatus iterate(const Eigen::Isometry3d& X_target, VectorX& q, int budget, bool cold, int& evaluations) const;

  std::shared_ptr<const RobotModel> model_;
  DlsSettings settings_;
  double reach_ = 0.0;
  Eigen::Vector3d p_first_joint_ = Eigen::Vector3d::Zero();
};

}  // namespace duet
