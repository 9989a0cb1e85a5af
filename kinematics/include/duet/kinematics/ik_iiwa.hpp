#pragma once
/// Closed-form inverse kinematics of the KUKA LBR iiwa 14 R820 (spherical shoulder, elbow, spherical wrist) with
/// the arm angle psi as the redundancy parameter (Shimizu et al. 2008; Faria et al. 2018, the convention of the
/// reference benchmark cohnt/constrained-bimanual-planning-example).
///
/// Model: standard DH, a_i = 0, d = [d_bs, 0, d_se, 0, d_ew, 0, d_wf], alpha = [-1, 1, 1, -1, -1, 1, 0] pi/2,
/// theta_i = q_i; in rotation terms R_07 = Rz(q1) Ry(q2) Rz(q3) Ry(-q4) Rz(q5) Ry(q6) Rz(q7). The model's base
/// is the DH base; its tip is any link rigidly attached to DH frame 7 (constant C identified at construction).
///
/// Arm angle psi (rad, returned in (-pi, pi]): with the shoulder S = (0, 0, d_bs), the wrist W = p_7 - d_wf z_7 and
/// u = (W - S)/|W - S|, the shoulder rotation R_S = Rz(q1) Ry(q2) Rz(q3) equals Rot(u, psi) R_S0, where R_S0 =
/// Rz(t1) Ry(t2) is the reference arm with q3 = 0 that reaches the same wrist with the same q4 (t1 = azimuth of
/// W - S, t2 chosen so that the elbow lies in the vertical plane through S and W). psi = 0 is that reference
/// plane; positive psi rotates the elbow about u by the right-hand rule.
///
/// Branch bits (stable): kGc2Bit set when q2 < 0, kGc4Bit when q4 < 0, kGc6Bit when q6 < 0 (GC_k = -1).
/// Singular sets: q2 = 0, q4 = 0 or q6 = 0 make the GC sign ambiguous (the two branches coincide; the reference
/// requires |q| >= 0.01 for validity); q4 = 0 is the stretched elbow |W - S| = d_se + d_ew: targets beyond it (or
/// closer than |d_se - d_ew|) are kUnreachable, on it both GC4 branches return q4 = 0. |W - S|'s horizontal part
/// = 0 (wrist straight above the shoulder) makes the reference plane, hence psi, undefined: t1 = 0 is used there.
/// With q2 = 0 (or q6 = 0) only q1 + q3 (q5 + q7) is determined: the split follows from atan2 of round-off and
/// q3 (q7) absorbs the rest, so the pose is still reproduced. Never NaN.
#include <memory>
#include <vector>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_solver.hpp"

namespace duet {

/// iiwa DH lengths in m (defaults: LBR iiwa 14 R820 with the tip at iiwa_link_7).
struct IiwaDh {
  double d_bs = 0.36;
  double d_se = 0.42;
  double d_ew = 0.4;
  double d_wf = 0.081;
};

/// A closed interval [lo, hi] of arm angles (rad), lo <= hi, inside [-pi, pi].
struct PsiInterval {
  double lo = 0.0;
  double hi = 0.0;
};

/// Arm angle and branch bits of a configuration.
struct PsiBranch {
  double psi = 0.0;
  int branch = 0;
};

/// The analytic iiwa14 solver. Immutable, thread-safe; every solve is allocation-free (reachablePsiIntervals
/// returns a std::vector: not a hot path).
class IiwaIkSolver final : public IkSolver {
 public:
  static constexpr int kNumBranches = 8;
  static constexpr int kGc2Bit = 1;
  static constexpr int kGc4Bit = 2;
  static constexpr int kGc6Bit = 4;

  /// psi_samples: the psi grid of solveAll (psi_k = -pi + 2 pi k / psi_samples). Throws std::invalid_argument when
  /// the model does not have these kinematics (see matches()) or psi_samples < 1.
  explicit IiwaIkSolver(std::shared_ptr<const RobotModel> model, int psi_samples = 8, const IiwaDh& dh = {});
  /// True when the model's FK equals DH(q) C on fixed test configurations (1e-7) for some constant C.
  static bool matches(const RobotModel& model, const IiwaDh& dh = {}, Eigen::Isometry3d* C_out = nullptr,
                      double* deviation_out = nullptr);

  [[nodiscard]] int dof() const override { return 7; }
  [[nodiscard]] const RobotModel& model() const override { return *model_; }
  [[nodiscard]] const char* method() const override { return "iiwa14_analytic"; }
  [[nodiscard]] const IiwaDh& dh() const { return dh_; }

  /// The solution with arm angle psi on branch `branch`. kUnreachable outside the workspace, kJointLimits when
  /// a joint is out of limits, kInvalidInput on a bad target / psi / branch.
  [[nodiscard]] IkStatus solve(const Eigen::Isometry3d& X_BT_target, double psi, int branch, VectorX& q_out) const;
  /// Every branch at psi (within limits, deduplicated at the singular sets); entries carry branch bits and psi.
  [[nodiscard]] IkStatus solveAllBranches(const Eigen::Isometry3d& X_BT_target, double psi, IkSolutions& out) const;
  /// Arm angle and branch of q: solve(FK(q), psiAndBranchOf(q)) returns q (away from the singular sets).
  [[nodiscard]] PsiBranch psiAndBranchOf(const Eigen::Ref<const VectorX>& q) const;
  /// The psi where `branch` reaches the target within limits, from `samples` equally spaced psi in [-pi, pi):
  /// maximal runs of feasible samples as [first, last] sample (an interval touching -pi and one touching pi
  /// are the two halves of one interval across the wrap).
  [[nodiscard]] std::vector<PsiInterval> reachablePsiIntervals(const Eigen::Isometry3d& X_BT_target, int branch,
                                                               int samples = 720) const;

  /// IkSolver: the seed's psi and branch (psi continuous from the seed).
  [[nodiscard]] IkStatus solve(const Eigen::Isometry3d& X_BT_target, const Eigen::Ref<const VectorX>& seed,
                               IkWorkspace& ws, VectorX& q_out) const override;
  /// IkSolver: every branch on the psi grid psi_k = -pi + 2 pi k / n, n = min(psi_samples, ceil(out.limit / 8)),
  /// up to out.limit solutions.
  [[nodiscard]] IkStatus solveAll(const Eigen::Isometry3d& X_BT_target, IkWorkspace& ws,
                                  IkSolutions& out) const override;
  /// IkSolver: the shoulder-wrist distance |W - S| cannot be made by the elbow within its limits, i.e.
  /// |cos q4| > 1 or acos(cos q4) beyond both limits of joint 4 (slack 1e-9, 1e-6 when polishing).
  [[nodiscard]] bool outsideWorkspace(const Eigen::Isometry3d& X_BT_target) const override;
  /// X_BT of the DH model (DH(q) C).
  [[nodiscard]] Eigen::Isometry3d analyticFk(const Eigen::Ref<const VectorX>& q) const;
  /// True when solutions are polished on the model (it deviates from the ideal geometry by > 1e-13).
  [[nodiscard]] bool polishes() const { return polish_ != nullptr; }

 private:
  // The psi-independent part of a target: DH frame 7 pose, shoulder-wrist geometry for both GC4 signs.
  struct Prepared {
    Eigen::Matrix3d R07;
    Eigen::Vector3d u;
    double c4 = 0.0;
    bool reachable = false;
    Eigen::Matrix3d R0[2];  // reference shoulder rotation for GC4 = +1 (index 0) and -1 (index 1)
    double t4[2] = {0.0, 0.0};
    double cos4 = 1.0;  // cos t4, sin |t4|
    double sin4 = 0.0;
  };
  void prepare(const Eigen::Isometry3d& X_BT, Prepared& p) const;
  // All 8 branches at psi (no limit check); q[b] for branch b.
  void solveBranches(const Prepared& p, double psi, double (*q)[7]) const;
  IkStatus finish(const Eigen::Isometry3d& X_BT, VectorX& q) const;

  std::shared_ptr<const RobotModel> model_;
  std::unique_ptr<const DlsIkSolver> polish_;
  IiwaDh dh_;
  int psi_samples_ = 8;
  Eigen::Isometry3d C_;
  Eigen::Isometry3d C_inv_;
};

}  // namespace duet
