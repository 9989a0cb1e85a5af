#include "duet/kinematics/ik_ur5.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "duet/kinematics/lie.hpp"

namespace duet {

namespace {

// Relative slack of the reachability conditions (asin/acos arguments); beyond it the target is unreachable.
// With a model that deviates from the identified geometry (polish on), targets on the model's workspace boundary may
// be slightly outside the closed form's: the wider slack lets the polish decide.
constexpr double kReachSlack = 1e-12;
constexpr double kReachSlackPolished = 1e-7;
// |sin theta5| below this is the wrist singularity: theta6 is free. With the rounded axes of a URDF (joints 4 and 6
// then miss being parallel by ~4e-10 rad) theta6 is still determined below it, but only by those ~1e-10 deviations:
// the wider threshold keeps the documented free-theta6 choice there, and such solutions are polished on the model.
constexpr double kWristSingular = 1e-12;
constexpr double kWristSingularTilted = 1e-8;
// |cos alpha| of a twist that the closed form treats as exactly +-pi/2 (the double nearest pi/2 has cos 6e-17).
constexpr double kIdealTwist = 1e-15;
// Largest FK deviation (m, and rotation-matrix entries) of a model that still "is" this arm.
constexpr double kMatchTolerance = 1e-7;
// Deviation from the identified geometry above which every solution is polished on the model.
constexpr double kPolishAbove = 1e-13;
// Pose tolerance (m, rad) of a polished solution that stalled at a singular set.
constexpr double kAnalyticTolerance = 1e-10;
// Evaluations of one polish.
constexpr int kPolishEvaluations = 40;
// theta6 candidates tried at the wrist singularity when theta6_free leaves the elbow out of reach.
constexpr int kWristCandidates = 32;
// Two branch solutions closer than this (max abs, rad) are one solution (singular sets).
constexpr double kSameSolution = 1e-9;

// Ideal UR twists; the solver identifies the model's own alpha_1, alpha_4, alpha_5 (see fitTwists).
constexpr double kAlpha[6] = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};
// The twists the closed form allows to differ from the ideal ones (joints 2, 3, 4 must stay parallel).
constexpr int kFittedTwists[3] = {0, 3, 4};

// Configurations on which the model is compared with the DH form.
constexpr double kTestQ[5][6] = {{0.3, -1.2, 1.5, -0.8, 1.1, -0.4},
                                 {-2.1, 0.7, -0.4, 2.9, -1.6, 3.0},
                                 {1.0, 2.0, -2.5, 0.5, 0.2, -1.9},
                                 {-0.5, -2.8, 0.9, -2.2, 2.7, 0.8},
                                 {2.6, 1.4, 2.2, 1.3, -0.9, -2.4}};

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

Eigen::Isometry3d dhFk(const Ur5Dh& dh, const double* ca, const double* sa, const Eigen::Ref<const VectorX>& q) {
  const double d[6] = {dh.d1, 0.0, 0.0, dh.d4, dh.d5, dh.d6};
  const double a[6] = {0.0, dh.a2, dh.a3, 0.0, 0.0, 0.0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) T = T * dhTransform(q[i], d[i], a[i], ca[i], sa[i]);
  return T;
}

Eigen::Isometry3d dhFk(const Ur5Dh& dh, const double* alpha, const Eigen::Ref<const VectorX>& q) {
  double ca[6];
  double sa[6];
  for (int i = 0; i < 6; ++i) {
    ca[i] = std::cos(alpha[i]);
    sa[i] = std::sin(alpha[i]);
  }
  return dhFk(dh, ca, sa, q);
}

// The model's FK minus A DH(q; alpha) C on the test configurations (top 3 rows, 12 entries each), with C identified
// at q = 0; returns the largest absolute entry.
double twistResidual(const RobotModel& model, const Ur5Dh& dh, const double* alpha, const Eigen::Isometry3d& A,
                     Eigen::Isometry3d& C, Eigen::Matrix<double, 60, 1>& r) {
  const VectorX zero = VectorX::Zero(6);
  C = (A * dhFk(dh, alpha, zero)).inverse() * model.forwardKinematics(zero);
  for (int k = 0; k < 5; ++k) {
    const VectorX q = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(kTestQ[k]);
    const Eigen::Matrix<double, 3, 4> D =
        (model.forwardKinematics(q).matrix() - (A * dhFk(dh, alpha, q) * C).matrix()).topRows<3>();
    r.segment<12>(12 * k) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(D.data());
  }
  return r.cwiseAbs().maxCoeff();
}

// Gauss-Newton on alpha_1, alpha_4, alpha_5 (central differences), from the ideal twists: the shipped URDF rounds
// pi/2 to 1.570796327 in three joint origins (its 1e-11 m offsets are that same rotation applied to d5 and d6), which
// is exactly a DH arm with those three twists off by ~2e-10. Returns the deviation of the fitted form; alpha and C
// receive it.
double fitTwists(const RobotModel& model, const Ur5Dh& dh, const Eigen::Isometry3d& A, double* alpha,
                 Eigen::Isometry3d& C) {
  for (int i = 0; i < 6; ++i) alpha[i] = kAlpha[i];
  Eigen::Matrix<double, 60, 1> r;
  double best = twistResidual(model, dh, alpha, A, C, r);
  constexpr double kStep = 1e-6;
  for (int iteration = 0; iteration < 4 && best > 0.0; ++iteration) {
    Eigen::Matrix<double, 60, 3> J;
    for (int j = 0; j < 3; ++j) {
      double ap[6];
      double am[6];
      for (int i = 0; i < 6; ++i) ap[i] = am[i] = alpha[i];
      ap[kFittedTwists[j]] += kStep;
      am[kFittedTwists[j]] -= kStep;
      Eigen::Isometry3d Cs;
      Eigen::Matrix<double, 60, 1> rp;
      Eigen::Matrix<double, 60, 1> rm;
      (void)twistResidual(model, dh, ap, A, Cs, rp);
      (void)twistResidual(model, dh, am, A, Cs, rm);
      J.col(j) = (rp - rm) / (2.0 * kStep);
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-r);
    double next[6];
    for (int i = 0; i < 6; ++i) next[i] = alpha[i];
    for (int j = 0; j < 3; ++j) next[kFittedTwists[j]] += step[j];
    Eigen::Isometry3d Cn;
    Eigen::Matrix<double, 60, 1> rn;
    const double dev = twistResidual(model, dh, next, A, Cn, rn);
    if (!(dev < best)) break;
    best = dev;
    r = rn;
    C = Cn;
    for (int i = 0; i < 6; ++i) alpha[i] = next[i];
  }
  return best;
}

inline double clampUnit(double x) { return std::min(1.0, std::max(-1.0, x)); }

// a - b - c for a, b, c in [-pi, pi], wrapped to (-pi, pi].
inline double wrapSum(double x) {
  constexpr double kTwoPi = 2.0 * M_PI;
  if (x > M_PI) x -= kTwoPi;
  if (x > M_PI) x -= kTwoPi;
  if (x <= -M_PI) x += kTwoPi;
  if (x <= -M_PI) x += kTwoPi;
  return x;
}

}  // namespace

bool Ur5IkSolver::matches(const RobotModel& model, const Ur5Dh& dh, Eigen::Isometry3d* A_out, Eigen::Isometry3d* C_out,
                          double* deviation_out) {
  if (model.dof() != 6) return false;
  for (const auto& j : model.joints())
    if (j.type == JointType::kPrismatic) return false;
  const VectorX zero = VectorX::Zero(6);
  for (int candidate = 0; candidate < 2; ++candidate) {
    Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
    if (candidate == 0) A.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Isometry3d C = (A * dhFk(dh, kAlpha, zero)).inverse() * model.forwardKinematics(zero);
    double deviation = 0.0;
    for (const auto& tq : kTestQ) {
      const VectorX q = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(tq);
      const Eigen::Isometry3d D = A * dhFk(dh, kAlpha, q) * C;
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
  double alpha[6];
  for (int i = 0; i < 6; ++i) alpha[i] = kAlpha[i];
  if (deviation > 0.0) {
    Eigen::Isometry3d C_fit;
    const double fitted = fitTwists(*model_, dh_, A_, alpha, C_fit);
    if (fitted < deviation) {
      deviation = fitted;
      C_ = C_fit;
    } else {
      for (int i = 0; i < 6; ++i) alpha[i] = kAlpha[i];
    }
  }
  deviation_ = deviation;
  for (int i = 0; i < 6; ++i) {
    ca_[i] = std::cos(alpha[i]);
    sa_[i] = std::sin(alpha[i]);
  }
  tilted_ = std::abs(ca_[0]) > kIdealTwist || std::abs(ca_[3]) > kIdealTwist || std::abs(ca_[4]) > kIdealTwist;
  polish_all_ = deviation > kPolishAbove;
  if (polish_all_ || tilted_) {
    DlsSettings polish;
    polish.damping_min = 1e-10;  // near the wrist singularity the correction needs almost undamped steps
    polish_ = std::make_unique<const DlsIkSolver>(model_, polish);
  }
  principal_in_limits_ = true;
  for (const auto& j : model_->joints())
    principal_in_limits_ = principal_in_limits_ && j.type == JointType::kRevolute && j.lower <= -M_PI && j.upper >= M_PI;
  A_inv_ = A_.inverse();
  C_inv_ = C_.inverse();
}

Eigen::Isometry3d Ur5IkSolver::analyticFk(const Eigen::Ref<const VectorX>& q) const {
  return A_ * dhFk(dh_, ca_, sa_, q) * C_;
}

void Ur5IkSolver::solveBranches(const Eigen::Isometry3d& X_BT, double theta6_free, double (*q)[6], bool* valid,
                                bool* singular) const {
  const Eigen::Isometry3d T06 = A_inv_ * X_BT * C_inv_;
  const Eigen::Matrix3d& R06 = T06.linear();
  const Eigen::Vector3d p06 = T06.translation();
  const Eigen::Vector3d o5 = p06 - dh_.d6 * R06.col(2);
  const double r = std::sqrt(o5.x() * o5.x() + o5.y() * o5.y());
  for (int b = 0; b < kNumBranches; ++b) valid[b] = singular[b] = false;
  const double slack = polish_all_ ? kReachSlackPolished : kReachSlack;
  // Joints 2-4 are parallel (axis z1 = R01 e_z = (s1 sin alpha1, -c1 sin alpha1, cos alpha1)); along z1 the wrist
  // point o5 sits at d4 + d5 cos(alpha4) from the frame-1 origin (0, 0, d1): r sin(theta1 - phi) = h.
  const double ca1 = ca_[0];
  const double sa1 = sa_[0];
  const double h = (dh_.d4 + dh_.d5 * ca_[3] - ca1 * (o5.z() - dh_.d1)) / sa1;
  const double sin_a = h / r;
  if (!(std::abs(sin_a) <= 1.0 + slack)) return;  // wrist point inside the cylinder of radius h (or r = 0 / NaN)
  const double sd = clampUnit(sin_a);
  const double cd = std::sqrt(std::max(0.0, 1.0 - sd * sd));
  const double cphi = o5.x() / r;
  const double sphi = o5.y() / r;
  // Wrist twists: w = R06^T z1 = Rz(-theta6) u with u = Rx(-alpha5) Rz(-theta5) (0, sin alpha4, cos alpha4), i.e.
  // u = (s4 S5, c5 s4 C5 + s5 c4, c5 c4 - s5 s4 C5) (S5, C5 = sin, cos theta5; s4, c4, s5, c5 of alpha4, alpha5).
  const double s4 = sa_[3];
  const double c4 = ca_[3];
  const double s5 = sa_[4];
  const double c5 = ca_[4];
  const double wrist_threshold = tilted_ ? kWristSingularTilted : kWristSingular;
  for (int sh = 0; sh < 2; ++sh) {
    // theta1 - phi = asin(sd) (sh = 0) or pi - asin(sd) (sh = 1).
    const double cdd = sh == 0 ? cd : -cd;
    const double c1 = cphi * cdd - sphi * sd;
    const double s1 = sphi * cdd + cphi * sd;
    const double t1 = std::atan2(s1, c1);
    const Eigen::Vector3d z1(s1 * sa1, -c1 * sa1, ca1);
    const Eigen::Vector3d w = R06.transpose() * z1;
    const double rho2 = w.x() * w.x() + w.y() * w.y();
    const double C5raw = (c5 * c4 - w.z()) / (s5 * s4);
    const double uy = c5 * s4 * C5raw + s5 * c4;
    const double S5raw = std::sqrt(std::max(0.0, rho2 - uy * uy)) / std::abs(s4);
    const double n5 = std::sqrt(S5raw * S5raw + C5raw * C5raw);
    const double S5abs = S5raw / n5;
    const double C5 = C5raw / n5;
    const double t5p = std::atan2(S5abs, C5);
    const bool wrist_singular = S5abs < wrist_threshold;
    // Frame 1 seen from the base: R10 = R01^T, and T16 = T01^-1 T06 (rows 0 and 1 are all the elbow needs).
    Eigen::Matrix3d R01;
    R01 << c1, -s1 * ca1, s1 * sa1, s1, c1 * ca1, -c1 * sa1, 0.0, sa1, ca1;
    const Eigen::Matrix<double, 2, 3> R16 = R01.transpose().topRows<2>() * R06;
    const Eigen::Vector2d p16 = R01.transpose().topRows<2>() * (p06 - Eigen::Vector3d(0.0, 0.0, dh_.d1));
    for (int wr = 0; wr < 2; ++wr) {
      const double S5 = wr == 0 ? S5abs : -S5abs;
      const double t5 = wr == 0 ? t5p : -t5p;
      const double ux = s4 * S5;
      // T14 = T16 T46^-1 with R46 = Rz(theta5) Rx(alpha5) Rz(theta6), p46 = (0, 0, d5) + d6 R45 e_z: returns the
      // elbow cosine and the frame-4 origin (px, py) and x axis (rx, ry) in frame 1.
      const auto elbowFor = [&](double C6, double S6, double& px, double& py, double& rx, double& ry) {
        // M = Rx(alpha5) Rz(theta6); R46 = Rz(theta5) M.
        const double m00 = C6, m01 = -S6, m02 = 0.0;
        const double m10 = c5 * S6, m11 = c5 * C6, m12 = -s5;
        const double m20 = s5 * S6, m21 = s5 * C6, m22 = c5;
        Eigen::Matrix3d R46;
        R46 << C5 * m00 - S5 * m10, C5 * m01 - S5 * m11, C5 * m02 - S5 * m12,  //
            S5 * m00 + C5 * m10, S5 * m01 + C5 * m11, S5 * m02 + C5 * m12,    //
            m20, m21, m22;
        const Eigen::Vector3d p46(dh_.d6 * S5 * s5, -dh_.d6 * C5 * s5, dh_.d5 + dh_.d6 * c5);
        const Eigen::Vector3d v = R46.transpose() * p46;  // -p64
        const Eigen::Vector3d x4 = R46.row(0).transpose();  // R46^T e_x
        const Eigen::Vector2d p14 = p16 - R16 * v;
        const Eigen::Vector2d r14 = R16 * x4;
        px = p14.x();
        py = p14.y();
        rx = r14.x();
        ry = r14.y();
        return (px * px + py * py - dh_.a2 * dh_.a2 - dh_.a3 * dh_.a3) / (2.0 * dh_.a2 * dh_.a3);
      };
      double t6;
      double px;
      double py;
      double rx;
      double ry;
      double c3raw;
      if (!wrist_singular) {
        // (w_x, w_y) = Rz(-theta6) (u_x, u_y).
        const double cc = ux * w.x() + uy * w.y();
        const double ss = uy * w.x() - ux * w.y();
        t6 = std::atan2(ss, cc);
        const double n6 = std::sqrt(cc * cc + ss * ss);
        c3raw = elbowFor(cc / n6, ss / n6, px, py, rx, ry);
      } else {
        // theta6 is free (only determined by the ~1e-10 axis deviations), but it moves o4 on a circle of radius
        // d5 (joints 2, 3, 4 and 6 parallel): theta6_free, or when the elbow cannot reach with it, the one of
        // theta6_free + 2 pi k / kWristCandidates with the largest elbow margin (smallest |cos theta3|).
        t6 = theta6_free;
        c3raw = elbowFor(std::cos(t6), std::sin(t6), px, py, rx, ry);
        if (!(std::abs(c3raw) <= 1.0 + slack)) {
          for (int k = 1; k < kWristCandidates; ++k) {
            const double t6k = theta6_free + k * (2.0 * M_PI / kWristCandidates);
            double pxk;
            double pyk;
            double rxk;
            double ryk;
            const double c3k = elbowFor(std::cos(t6k), std::sin(t6k), pxk, pyk, rxk, ryk);
            if (std::abs(c3k) < std::abs(c3raw)) {
              c3raw = c3k;
              t6 = t6k;
              px = pxk;
              py = pyk;
              rx = rxk;
              ry = ryk;
            }
          }
        }
        t6 = wrapToPi(t6);
      }
      if (!(std::abs(c3raw) <= 1.0 + slack)) continue;
      const double c3 = clampUnit(c3raw);
      const double s3p = std::sqrt(std::max(0.0, 1.0 - c3 * c3));
      const double t3p = std::atan2(s3p, c3);
      const double t234 = std::atan2(ry, rx);
      const double k1 = dh_.a2 + dh_.a3 * c3;
      for (int el = 0; el < 2; ++el) {
        // theta2 = atan2(py, px) - atan2(a3 s3, a2 + a3 c3) in one atan2.
        const double k2 = dh_.a3 * (el == 0 ? s3p : -s3p);
        const double t2 = std::atan2(py * k1 - px * k2, px * k1 + py * k2);
        const double t3 = el == 0 ? t3p : -t3p;
        const int b = sh * kShoulderBit + wr * kWristBit + el * kElbowBit;
        double* qb = q[b];
        qb[0] = t1;
        qb[1] = t2;
        qb[2] = t3;
        qb[3] = wrapSum(t234 - t2 - t3);
        qb[4] = t5;
        qb[5] = t6;
        valid[b] = true;
        singular[b] = wrist_singular;
      }
    }
  }
}

IkStatus Ur5IkSolver::finish(const Eigen::Isometry3d& X_BT, bool singular, VectorX& q) const {
  if (!polish_all_ && !(singular && tilted_)) return IkStatus::kSolved;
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
  const double slack = polish_all_ ? 1e-6 : 1e-9;
  const double h = (dh_.d4 + dh_.d5 * ca_[3] - ca_[0] * (o5.z() - dh_.d1)) / sa_[0];
  return std::hypot(o5.x(), o5.y()) * (1.0 + slack) < std::abs(h);
}

IkStatus Ur5IkSolver::solveBranch(const Eigen::Isometry3d& X_BT, int branch, double theta6_free, VectorX& q_out) const {
  if (branch < 0 || branch >= kNumBranches || !std::isfinite(theta6_free) || !isValidTarget(X_BT))
    return IkStatus::kInvalidInput;
  double q[kNumBranches][6];
  bool valid[kNumBranches];
  bool singular[kNumBranches];
  solveBranches(X_BT, theta6_free, q, valid, singular);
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
  bool singular[kNumBranches];
  solveBranches(X_BT, seed[5], q, valid, singular);
  double best = std::numeric_limits<double>::infinity();
  bool any = false;
  bool best_singular = false;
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
      best_singular = singular[b];
    }
  }
  if (!any) return IkStatus::kUnreachable;
  if (!std::isfinite(best)) return IkStatus::kJointLimits;
  return finish(X_BT, best_singular, q_out);
}

IkStatus Ur5IkSolver::solveAll(const Eigen::Isometry3d& X_BT, IkSolutions& out) const {
  out.clear();
  if (!isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  double q[kNumBranches][6];
  bool valid[kNumBranches];
  bool singular[kNumBranches];
  solveBranches(X_BT, 0.0, q, valid, singular);
  bool any = false;
  bool polish_failed = false;
  VectorX cand(6);
  for (int b = 0; b < kNumBranches && !out.full(); ++b) {
    if (!valid[b]) continue;
    any = true;
    const bool polish = polish_all_ || (singular[b] && tilted_);
    if (principal_in_limits_ && !polish) {
      // The closed form's angles are in [-pi, pi] and every joint's limits hold [-pi, pi]: the principal
      // representative only moves -pi to pi.
      for (int i = 0; i < 6; ++i)
        if (q[b][i] <= -M_PI) q[b][i] = M_PI;
      cand = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q[b]);
    } else {
      cand = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(q[b]);
      if (!principalRepresentative(*model_, cand)) continue;
      if (finish(X_BT, singular[b], cand) != IkStatus::kSolved || !principalRepresentative(*model_, cand)) {
        polish_failed = true;
        continue;
      }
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
  for (int i = 0; i < 5; ++i) T = T * dhTransform(q[i], d[i], a[i], ca_[i], sa_[i]);
  const Eigen::Vector3d& o5 = T.translation();
  const double along_x1 = o5.x() * std::cos(q[0]) + o5.y() * std::sin(q[0]);
  int b = 0;
  if (along_x1 < 0.0) b |= kShoulderBit;
  if (std::sin(q[4]) < 0.0) b |= kWristBit;
  if (std::sin(q[2]) < 0.0) b |= kElbowBit;
  return b;
}

}  // namespace duet
