#include "duet/kinematics/ik_ur5.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "duet/kinematics/lie.hpp"

namespace duet {

namespace {

// Relative slack of the reachability conditions (asin/acos arguments); beyond it the target is unreachable.
// With a model that deviates from the ideal geometry (polish on), targets on the model's workspace boundary may be
// slightly outside the ideal one: the wider slack lets the polish decide.
constexpr double kReachSlack = 1e-12;
constexpr double kReachSlackPolished = 1e-7;
// |sin theta5| below this is the wrist singularity: theta6 is free.
// With a polished (slightly non-ideal) model the ideal-geometry sin theta5 of a singular target is ~1e-10 instead
// of 0, so the wider threshold applies.
constexpr double kWristSingular = 1e-12;
constexpr double kWristSingularPolished = 1e-8;
// Largest FK deviation (m, and rotation-matrix entries) of a model that still "is" this arm.
constexpr double kMatchTolerance = 1e-7;
// Deviation above which solutions are polished on the model.
constexpr double kPolishAbove = 1e-13;
// Pose tolerance (m, rad) of a polished solution that stalled at a singular set.
constexpr double kAnalyticTolerance = 1e-10;
// Evaluations of one polish.
constexpr int kPolishEvaluations = 40;
// theta6 candidates tried at the wrist singularity when theta6_free leaves the elbow out of reach.
constexpr int kWristCandidates = 32;
// Two branch solutions closer than this (max abs, rad) are one solution (singular sets).
constexpr double kSameSolution = 1e-9;

constexpr double kAlpha[6] = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};

// Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha), with alpha given by its cosine and sine.
inline Eigen::Isometry3d dhTransform(double theta, double d, double a, double ca, double sa) {
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  Eigen::Isometry3d T;
  T.matrix() << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,            //
      0.0, sa, ca, d,                           //
      0.0, 0.0, 0.0, 1.0;
  return T;
}

Eigen::Isometry3d dhFk(const Ur5Dh& dh, const Eigen::Ref<const VectorX>& q) {
  const double d[6] = {dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6};
  const double a[6] = {0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) T = T * dhTransform(q[i], d[i], a[i], std::cos(kAlpha[i]), std::sin(kAlpha[i]));
  return T;
}

inline double clampUnit(double x) { return std::min(1.0, std::max(-1.0, x)); }

}  // namespace

bool Ur5IkSolver::matches(const RobotModel& model, const Ur5Dh& dh, Eigen::Isometry3d* A_out, Eigen::Isometry3d* C_out,
                          double* deviation_out) {
  if (model.dof() != 6) return false;
  for (const auto& j : model.joints())
    if (j.type == JointType::kPrismatic) return false;
  const double test_q[5][6] = {{0.3, -1.2, 1.5, -0.8, 1.1, -0.4},
                               {-2.1, 0.7, -0.4, 2.9, -1.6, 3.0},
                               {1.0, 2.0, -2.5, 0.5, 0.2, -1.9},
                               {-0.5, -2.8, 0.9, -2.2, 2.7, 0.8},
                               {2.6, 1.4, 2.2, 1.3, -0.9, -2.4}};
  const VectorX zero = VectorX::Zero(6);
  for (int candidate = 0; candidate < 2; ++candidate) {
    Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
    if (candidate == 0) A.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Isometry3d C = (A * dhFk(dh, zero)).inverse() * model.forwardKinematics(zero);
    double deviation = 0.0;
    for (const auto& tq : test_q) {
      const VectorX q = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(tq);
      const Eigen::Isometry3d D = A * dhFk(dh, q) * C;
      deviation = std::max(deviation, (D.matrix() - model.forwardKinematics(q).matrix()).cwiseAbs().maxCoeff());
    }
    if (deviation <= kMatchTolerance) {
      if (A_out) *A_out = A;
      if (C_out) *C_out = C;
      if (deviation_out) *deviation_out = deviation;
      return true;
    }
  }
  return false;
}

Ur5IkSolver::Ur5IkSolver(std::shared_ptr<const RobotModel> model, const Ur5Dh& dh) : model_(std::move(model)), dh_(dh) {
  if (!model_) throw std::invalid_argument("Ur5IkSolver: null model");
  double deviation = 0.0;
  if (!matches(*model_, dh_, &A_, &C_, &deviation))
    throw std::invalid_argument("Ur5IkSolver: model '" + model_->name() + "' does not have UR5 kinematics");
  if (deviation > kPolishAbove) {
    DlsSettings polish;
    polish.damping_min = 1e-10;  // near the wrist singularity the correction needs almost undamped steps
    polish_ = std::make_unique<const DlsIkSolver>(model_, polish);
  }
  A_inv_ = A_.inverse();
  C_inv_ = C_.inverse();
}

Eigen::Isometry3d Ur5IkSolver::analyticFk(const Eigen::Ref<const VectorX>& q) const { return A_ * dhFk(dh_, q) * C_; }

void Ur5IkSolver::solveBranches(const Eigen::Isometry3d& X_BT, double theta6_free, double (*q)[6], bool* valid) const {
  const Eigen::Isometry3d T06 = A_inv_ * X_BT * C_inv_;
  const Eigen::Matrix3d& R06 = T06.linear();
  const Eigen::Vector3d z6 = R06.col(2);
  const Eigen::Vector3d o5 = T06.translation() - dh_.d6 * z6;
  const double r = std::hypot(o5.x(), o5.y());
  for (int b = 0; b < kNumBranches; ++b) valid[b] = false;
  const double slack = polish_ ? kReachSlackPolished : kReachSlack;
  const double sin_a = dh_.d4 / r;
  if (!(sin_a <= 1.0 + slack)) return;  // wrist point inside the cylinder of radius d4 (or r = 0 / NaN)
  const double phi = std::atan2(o5.y(), o5.x());
  const double alpha = std::asin(clampUnit(sin_a));
  for (int sh = 0; sh < 2; ++sh) {
    const double t1 = wrapToPi(sh == 0 ? phi + alpha : phi + M_PI - alpha);
    const double c1 = std::cos(t1);
    const double s1 = std::sin(t1);
    // z1 = (s1, -c1, 0) is parallel to joints 2-4. In frame 6 it reads w = (s5 c6, -s5 s6, c5): theta5 from
    // atan2 (accurate near 0 and pi, unlike acos), theta6 from the direction of (w_x, -w_y).
    const Eigen::Vector3d w = R06.transpose() * Eigen::Vector3d(s1, -c1, 0.0);
    const double s5_abs = std::hypot(w.x(), w.y());
    const double t5p = std::atan2(s5_abs, w.z());
    const bool wrist_singular = s5_abs < (polish_ ? kWristSingularPolished : kWristSingular);
    const double t6p = wrist_singular ? theta6_free : std::atan2(-w.y(), w.x());
    // Frame 1 (inverse of DH 1).
    const Eigen::Isometry3d T01 = dhTransform(t1, dh_.d1, 0.0, 0.0, 1.0);
    const Eigen::Isometry3d T10 = T01.inverse();
    const Eigen::Isometry3d T16 = T10 * T06;
    for (int wr = 0; wr < 2; ++wr) {
      const double t5 = wr == 0 ? t5p : -t5p;
      // At the wrist singularity theta6 is free but moves the wrist point o4 on a circle of radius d5 (joints 2, 3, 4
      // and 6 are parallel): use theta6_free, or when the elbow cannot reach with it, the one of theta6_free +
      // 2 pi k / kWristCandidates with the largest elbow margin (smallest |cos theta3|).
      const Eigen::Isometry3d T45 = dhTransform(t5, dh_.d5, 0.0, 0.0, -1.0);
      const auto elbowFor = [&](double t6c, Eigen::Isometry3d& T14c) {
        const Eigen::Isometry3d T56 = dhTransform(t6c, dh_.d6, 0.0, 1.0, 0.0);
        T14c = T16 * (T45 * T56).inverse();
        const double x = T14c.translation().x();
        const double y = T14c.translation().y();
        return (x * x + y * y - dh_.a2 * dh_.a2 - dh_.a3 * dh_.a3) / (2.0 * dh_.a2 * dh_.a3);
      };
      double t6 = wrist_singular ? t6p : (wr == 0 ? t6p : t6p + M_PI);  // -theta5 flips the sign of s5
      Eigen::Isometry3d T14;
      double c3raw = elbowFor(t6, T14);
      if (wrist_singular && !(std::abs(c3raw) <= 1.0 + slack)) {
        for (int k = 1; k < kWristCandidates; ++k) {
          Eigen::Isometry3d T14k;
          const double t6k = t6p + k * (2.0 * M_PI / kWristCandidates);
          const double c3k = elbowFor(t6k, T14k);
          if (std::abs(c3k) < std::abs(c3raw)) {
            c3raw = c3k;
            t6 = t6k;
            T14 = T14k;
          }
        }
      }
      if (!(std::abs(c3raw) <= 1.0 + slack)) continue;
      const double px = T14.translation().x();
      const double py = T14.translation().y();
      const double c3 = clampUnit(c3raw);
      const double t3p = std::acos(c3);
      const double s3p = std::sin(t3p);
      const double base = std::atan2(py, px);
      const double off = std::atan2(dh_.a3 * s3p, dh_.a2 + dh_.a3 * c3);  // for +theta3; -off for -theta3
      const double t234 = std::atan2(T14.linear()(1, 0), T14.linear()(0, 0));
      for (int el = 0; el < 2; ++el) {
        const double t3 = el == 0 ? t3p : -t3p;
        const double t2 = base - (el == 0 ? off : -off);
        const int b = sh * kShoulderBit + wr * kWristBit + el * kElbowBit;
        double* qb = q[b];
        qb[0] = t1;
        qb[1] = wrapToPi(t2);
        qb[2] = t3;
        qb[3] = wrapToPi(t234 - t2 - t3);
        qb[4] = t5;
        qb[5] = wrapToPi(t6);
        valid[b] = true;
      }
    }
  }
}

IkStatus Ur5IkSolver::finish(const Eigen::Isometry3d& X_BT, VectorX& q) const {
  if (!polish_) return IkStatus::kSolved;
  if (polish_->polish(X_BT, q, kPolishEvaluations) == IkStatus::kSolved) return IkStatus::kSolved;
  // At the singular sets the polish stalls (the model's exact solution may sit ~1e-5 rad away along a singular
  // direction); accept what is within the analytic tolerance.
  const Eigen::Isometry3d X = model_->forwardKinematics(q);
  const double dp = (X.translation() - X_BT.translation()).norm();
  const double dr = so3Log(X.linear().transpose() * X_BT.linear()).norm();
  return dp <= kAnalyticTolerance && dr <= kAnalyticTolerance ? IkStatus::kSolved : IkStatus::kNotConverged;
}

bool Ur5IkSolver::outsideWorkspace(const Eigen::Isometry3d& X_BT) const {
  if (!isValidTarget(X_BT)) return false;
  const Eigen::Isometry3d T06 = A_inv_ * X_BT * C_inv_;
  const Eigen::Vector3d o5 = T06.translation() - dh_.d6 * T06.linear().col(2);
  const double slack = polish_ ? 1e-6 : 1e-9;
  return std::hypot(o5.x(), o5.y()) * (1.0 + slack) < dh_.d4;
}

IkStatus Ur5IkSolver::solveBranch(const Eigen::Isometry3d& X_BT, int branch, double theta6_free, VectorX& q_out) const {
  if (branch < 0 || branch >= kNumBranches || !std::isfinite(theta6_free) || !isValidTarget(X_BT))
    return IkStatus::kInvalidInput;
  double q[kNumBranches][6];
  bool valid[kNumBranches];
  solveBranches(X_BT, theta6_free, q, valid);
  if (!valid[branch]) return IkStatus::kUnreachable;
  q_out = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q[branch]);
  return IkStatus::kSolved;
}

IkStatus Ur5IkSolver::solve(const Eigen::Isometry3d& X_BT, const Eigen::Ref<const VectorX>& seed, IkWorkspace& ws,
                            VectorX& q_out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  if (seed.size() != 6 || !seed.allFinite() || !isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  double q[kNumBranches][6];
  bool valid[kNumBranches];
  solveBranches(X_BT, seed[5], q, valid);
  double best = std::numeric_limits<double>::infinity();
  bool any = false;
  VectorX cand(6);
  for (int b = 0; b < kNumBranches; ++b) {
    if (!valid[b]) continue;
    any = true;
    cand = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q[b]);
    if (!nearestRepresentative(*model_, seed, cand)) continue;
    const double d = (cand - seed).squaredNorm();
    if (d < best) {
      best = d;
      q_out = cand;
    }
  }
  if (!any) return IkStatus::kUnreachable;
  if (!std::isfinite(best)) return IkStatus::kJointLimits;
  return finish(X_BT, q_out);
}

IkStatus Ur5IkSolver::solveAll(const Eigen::Isometry3d& X_BT, IkSolutions& out) const {
  out.clear();
  if (!isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  double q[kNumBranches][6];
  bool valid[kNumBranches];
  solveBranches(X_BT, 0.0, q, valid);
  bool any = false;
  bool polish_failed = false;
  VectorX cand(6);
  for (int b = 0; b < kNumBranches && !out.full(); ++b) {
    if (!valid[b]) continue;
    any = true;
    cand = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q[b]);
    if (!principalRepresentative(*model_, cand)) continue;
    if (finish(X_BT, cand) != IkStatus::kSolved || !principalRepresentative(*model_, cand)) {
      polish_failed = true;
      continue;
    }
    bool duplicate = false;
    for (int k = 0; k < out.size && !duplicate; ++k)
      duplicate = (out.q[static_cast<std::size_t>(k)] - cand).cwiseAbs().maxCoeff() < kSameSolution;
    if (!duplicate) out.push(cand, b, std::numeric_limits<double>::quiet_NaN());
  }
  if (out.size > 0) return IkStatus::kSolved;
  if (polish_failed) return IkStatus::kNotConverged;
  return any ? IkStatus::kJointLimits : IkStatus::kUnreachable;
}

IkStatus Ur5IkSolver::solveAll(const Eigen::Isometry3d& X_BT, IkWorkspace& ws, IkSolutions& out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  return solveAll(X_BT, out);
}

int Ur5IkSolver::branchOf(const Eigen::Ref<const VectorX>& q) const {
  // Wrist point o5 in the DH base: the frame-5 origin (frame 4 origin + d5 z4).
  const double d[5] = {dh_.d1, 0.0, 0.0, dh_.d4, dh_.d5};
  const double a[5] = {0.0, dh_.a2, dh_.a3, 0.0, 0.0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 5; ++i) T = T * dhTransform(q[i], d[i], a[i], std::cos(kAlpha[i]), std::sin(kAlpha[i]));
  const Eigen::Vector3d& o5 = T.translation();
  const double along_x1 = o5.x() * std::cos(q[0]) + o5.y() * std::sin(q[0]);
  int b = 0;
  if (along_x1 < 0.0) b |= kShoulderBit;
  if (std::sin(q[4]) < 0.0) b |= kWristBit;
  if (std::sin(q[2]) < 0.0) b |= kElbowBit;
  return b;
}

}  // namespace duet
