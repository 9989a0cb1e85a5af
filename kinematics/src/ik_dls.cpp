#include "duet/kinematics/ik_dls.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "duet/kinematics/lie.hpp"

namespace duet {

namespace {

// A joint closer than this to a limit counts as "on the limit" when the iteration stalls.
constexpr double kOnLimit = 1e-9;
// The LM scale beyond which no step can reduce the error any more (the iteration has stalled).
constexpr double kMaxDampingScale = 1e12;

struct Eval {
  Eigen::Isometry3d X;
  Matrix6X J;
  Vector6 e;
  double merit;   // |e|^2
  double pos2;    // |p_target - p|^2
  double rot;     // rotation angle
};

inline void evaluate(const RobotModel& model, const Eigen::Isometry3d& X_t, const VectorX& q, Eval& ev) {
  model.forwardKinematicsAndJacobian(q, ev.X, ev.J, JacobianFrame::kBody);
  Eigen::Isometry3d E;
  const Eigen::Matrix3d Rt = ev.X.linear().transpose();
  E.linear().noalias() = Rt * X_t.linear();
  E.translation().noalias() = Rt * (X_t.translation() - ev.X.translation());
  E.makeAffine();
  ev.e = se3Log(E);
  ev.pos2 = E.translation().squaredNorm();
  ev.rot = ev.e.tail<3>().norm();
  ev.merit = ev.e.squaredNorm();
  if (!std::isfinite(ev.merit)) ev.merit = std::numeric_limits<double>::infinity();
}

}  // namespace

DlsIkSolver::DlsIkSolver(std::shared_ptr<const RobotModel> model, DlsSettings settings)
    : model_(std::move(model)), settings_(settings) {
  if (!model_) throw std::invalid_argument("DlsIkSolver: null model");
  const auto bad = [](const char* what, double v) {
    throw std::invalid_argument(std::string("DlsIkSolver: setting ") + what + " out of range: " + std::to_string(v));
  };
  if (!(settings_.position_tolerance > 0.0)) bad("position_tolerance", settings_.position_tolerance);
  if (!(settings_.rotation_tolerance > 0.0)) bad("rotation_tolerance", settings_.rotation_tolerance);
  if (settings_.max_iterations < 1) bad("max_iterations", settings_.max_iterations);
  if (!(settings_.damping_min >= 0.0)) bad("damping_min", settings_.damping_min);
  if (!(settings_.damping_error_gain >= 0.0)) bad("damping_error_gain", settings_.damping_error_gain);
  if (!(settings_.max_step > 0.0)) bad("max_step", settings_.max_step);
  if (settings_.cold_iterations < 1) bad("cold_iterations", settings_.cold_iterations);
  if (settings_.cold_restarts < 1) bad("cold_restarts", settings_.cold_restarts);
  if (settings_.solve_all_attempts < 1) bad("solve_all_attempts", settings_.solve_all_attempts);
  if (!(settings_.distinct_threshold >= 0.0)) bad("distinct_threshold", settings_.distinct_threshold);
  // Reach bound: the tip origin is p_J0 + R0 (p_1 + R1 (p_2 + ...)), so |tip - p_J0| <= sum |p_i| (i >= 1) plus the
  // tip offset and the prismatic ranges.
  const auto& joints = model_->joints();
  if (!joints.empty()) p_first_joint_ = joints.front().X_PJ.translation();
  for (std::size_t i = 1; i < joints.size(); ++i) reach_ += joints[i].X_PJ.translation().norm();
  for (const auto& j : joints)
    if (j.type == JointType::kPrismatic) reach_ += std::max(std::abs(j.lower), std::abs(j.upper));
  reach_ += model_->links()[static_cast<std::size_t>(model_->tipLink())].X_JL.translation().norm();
  if (joints.empty()) reach_ = 0.0;
}

IkStatus DlsIkSolver::iterate(const Eigen::Isometry3d& X_t, VectorX& q, int budget, bool cold,
                              int& evaluations) const {
  const RobotModel& m = *model_;
  const int n = m.dof();
  const VectorX& lo = m.lowerLimits();  // +-inf for continuous joints: clamping is a no-op there
  const VectorX& hi = m.upperLimits();
  const double tol_p2 = settings_.position_tolerance * settings_.position_tolerance;
  const double tol_r = settings_.rotation_tolerance;
  const double lambda_min2 = settings_.damping_min * settings_.damping_min;
  const double mu = settings_.damping_error_gain;

  Eval best;
  evaluate(m, X_t, q, best);
  ++evaluations;
  Eval trial;
  double scale = 1.0;
  VectorX q_new(n);
  for (int it = 1; it < budget; ++it) {
    if (best.pos2 <= tol_p2 && best.rot <= tol_r) return IkStatus::kSolved;
    if (cold && 2 * it >= budget && best.merit > settings_.cold_stall_error) return IkStatus::kNotConverged;
    const double lambda2 = scale * (lambda_min2 + mu * best.merit);
    Matrix6 A;
    A.noalias() = best.J.lazyProduct(best.J.transpose());
    A.diagonal().array() += lambda2;
    const Eigen::LLT<Matrix6> llt(A);
    if (llt.info() != Eigen::Success) {
      scale *= 10.0;
      if (scale > kMaxDampingScale) break;
      continue;
    }
    const Vector6 y = llt.solve(best.e);
    q_new.noalias() = best.J.transpose().lazyProduct(y);
    const double step = q_new.cwiseAbs().maxCoeff();
    if (!(step <= settings_.max_step)) {
      if (!std::isfinite(step)) break;
      q_new *= settings_.max_step / step;
    }
    q_new = (q + q_new).cwiseMax(lo).cwiseMin(hi);
    evaluate(m, X_t, q_new, trial);
    ++evaluations;
    if (trial.merit < best.merit) {
      q = q_new;
      std::swap(best, trial);
      scale = std::max(1.0, scale * 0.25);
    } else {
      // Also catches a converged iterate whose merit is at round-off level: accept it if it converged.
      if (trial.pos2 <= tol_p2 && trial.rot <= tol_r) {
        q = q_new;
        return IkStatus::kSolved;
      }
      scale *= 8.0;
      if (scale > kMaxDampingScale) break;
    }
  }
  if (best.pos2 <= tol_p2 && best.rot <= tol_r) return IkStatus::kSolved;
  for (int i = 0; i < n; ++i)
    if (q[i] <= lo[i] + kOnLimit || q[i] >= hi[i] - kOnLimit) return IkStatus::kJointLimits;
  return IkStatus::kNotConverged;
}

IkStatus DlsIkSolver::solveWarm(const Eigen::Isometry3d& X_t, const Eigen::Ref<const VectorX>& seed, IkWorkspace& ws,
                                VectorX& q_out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  const int n = model_->dof();
  if (seed.size() != n || !seed.allFinite() || !isValidTarget(X_t)) return IkStatus::kInvalidInput;
  if ((X_t.translation() - p_first_joint_).norm() > reach_) return IkStatus::kUnreachable;
  q_out = seed.cwiseMax(model_->lowerLimits()).cwiseMin(model_->upperLimits());
  return iterate(X_t, q_out, settings_.max_iterations, false, ws.iterations);
}

IkStatus DlsIkSolver::solveCold(const Eigen::Isometry3d& X_t, IkWorkspace& ws, VectorX& q_out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  const RobotModel& m = *model_;
  const int n = m.dof();
  if (!isValidTarget(X_t)) return IkStatus::kInvalidInput;
  if ((X_t.translation() - p_first_joint_).norm() > reach_) return IkStatus::kUnreachable;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const VectorX& slo = m.samplingLower();
  const VectorX& shi = m.samplingUpper();
  q_out.resize(n);
  IkStatus last = IkStatus::kNotConverged;
  bool any_limit = false;
  for (int r = 0; r < settings_.cold_restarts; ++r) {
    ws.restarts = r;
    for (int i = 0; i < n; ++i) q_out[i] = slo[i] + (shi[i] - slo[i]) * u01(ws.rng);
    last = iterate(X_t, q_out, settings_.cold_iterations, true, ws.iterations);
    if (last == IkStatus::kSolved) {
      for (int i = 0; i < n; ++i)
        if (m.continuousMask()[i]) q_out[i] = wrapToPi(q_out[i]);
      return last;
    }
    any_limit = any_limit || last == IkStatus::kJointLimits;
  }
  return any_limit ? IkStatus::kJointLimits : last;
}

IkStatus DlsIkSolver::solveAll(const Eigen::Isometry3d& X_t, IkWorkspace& ws, IkSolutions& out) const {
  out.clear();
  if (!isValidTarget(X_t)) return IkStatus::kInvalidInput;
  VectorX q;
  IkStatus last = IkStatus::kNotConverged;
  int total_iterations = 0;
  for (int a = 0; a < settings_.solve_all_attempts && !out.full(); ++a) {
    last = solveCold(X_t, ws, q);
    total_iterations += ws.iterations;
    if (last == IkStatus::kUnreachable || last == IkStatus::kInvalidInput) break;
    if (last != IkStatus::kSolved) continue;
    bool duplicate = false;
    for (int k = 0; k < out.size && !duplicate; ++k) {
      // Continuous joints compare wrapped.
      double d = 0.0;
      for (int i = 0; i < q.size(); ++i) {
        double di = q[i] - out.q[static_cast<std::size_t>(k)][i];
        if (model_->continuousMask()[i]) di = wrapToPi(di);
        d = std::max(d, std::abs(di));
      }
      duplicate = d < settings_.distinct_threshold;
    }
    if (!duplicate) out.push(q, -1, std::numeric_limits<double>::quiet_NaN());
  }
  ws.iterations = total_iterations;
  return out.size > 0 ? IkStatus::kSolved : last;
}

}  // namespace duet
