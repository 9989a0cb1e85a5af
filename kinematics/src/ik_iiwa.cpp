#include "duet/kinematics/ik_iiwa.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "duet/kinematics/lie.hpp"

namespace duet {

namespace {

// Relative slack of the elbow reachability condition; wider when the model deviates from the ideal geometry.
constexpr double kReachSlack = 1e-12;
constexpr double kReachSlackPolished = 1e-7;
// Horizontal shoulder-wrist distance (m) below which the reference plane is undefined (t1 = 0 is used).
constexpr double kVerticalWrist = 1e-12;
constexpr double kMatchTolerance = 1e-7;
constexpr double kPolishAbove = 1e-13;
constexpr int kPolishEvaluations = 40;
constexpr double kAnalyticTolerance = 1e-10;
constexpr double kSameSolution = 1e-9;
constexpr double kAlpha[7] = {-M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, M_PI / 2, 0.0};

Eigen::Isometry3d dhFk(const IiwaDh& dh, const Eigen::Ref<const VectorX>& q) {
  const double d[7] = {dh.d_bs, 0.0, dh.d_se, 0.0, dh.d_ew, 0.0, dh.d_wf};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    const double ct = std::cos(q[i]);
    const double st = std::sin(q[i]);
    const double ca = std::cos(kAlpha[i]);
    const double sa = std::sin(kAlpha[i]);
    Eigen::Isometry3d A;
    A.matrix() << ct, -st * ca, st * sa, 0.0, st, ct * ca, -ct * sa, 0.0, 0.0, sa, ca, d[i], 0.0, 0.0, 0.0, 1.0;
    T = T * A;
  }
  return T;
}

inline Eigen::Matrix3d rotZ(double a) {
  const double c = std::cos(a);
  const double s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}
inline Eigen::Matrix3d rotY(double a) {
  const double c = std::cos(a);
  const double s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return R;
}

inline double clampUnit(double x) { return std::min(1.0, std::max(-1.0, x)); }

// Z-Y-Z angles of R = Rz(a) Ry(b) Rz(c) for both signs of b: (a, b, c) with b >= 0 and (a2, b2, c2) = (a +- pi,
// -b, c +- pi) with b2 <= 0 (Rz(pi) Ry(-b) Rz(pi) = Ry(b)). b from atan2 (accurate at 0); c from Rz(-a) and Ry(-b)
// applied to R with a's and b's cosines and sines taken from the matrix entries that define them, so c absorbs the
// round-off of a (exact recomposition even at b = 0). 3 atan2, 2 sqrt.
inline void zyzBoth(const Eigen::Matrix3d& R, double* pos, double* neg) {
  const double x = R(0, 2);
  const double y = R(1, 2);
  const double h = std::sqrt(x * x + y * y);
  const double b = std::atan2(h, R(2, 2));
  const double a = std::atan2(y, x);
  double ca = 1.0;
  double sa = 0.0;
  if (h > 1e-150) {
    ca = x / h;
    sa = y / h;
  } else {
    ca = std::cos(a);
    sa = std::sin(a);
  }
  const double nb = std::sqrt(h * h + R(2, 2) * R(2, 2));
  const double cb = R(2, 2) / nb;
  const double sb = h / nb;
  // N = Rz(-a) R, M = Ry(-b) N = Rz(c): c = atan2(M(1,0), M(0,0)).
  const double n00 = ca * R(0, 0) + sa * R(1, 0);
  const double n10 = -sa * R(0, 0) + ca * R(1, 0);
  const double m00 = cb * n00 - sb * R(2, 0);
  const double c = std::atan2(n10, m00);
  pos[0] = a;
  pos[1] = b;
  pos[2] = c;
  neg[0] = a > 0.0 ? a - M_PI : a + M_PI;
  neg[1] = -b;
  neg[2] = c > 0.0 ? c - M_PI : c + M_PI;
}

// Reference shoulder rotations R_S0 = Rz(t1) Ry(t2) for the shoulder-wrist vector x and elbow angles +t4 (R0p) and
// -t4 (R0n), given cos t4 and sin t4 >= 0: t1 = azimuth of x, t2 = atan2(rho, x_z) - atan2(v_x, v_z) with
// v = (-d_ew sin t4, 0, d_se + d_ew cos t4) the wrist in the shoulder frame (v_x flips with t4).
inline void referenceShoulders(const IiwaDh& dh, const Eigen::Vector3d& x, double c4, double s4, Eigen::Matrix3d& R0p,
                               Eigen::Matrix3d& R0n) {
  const double rho = std::sqrt(x.x() * x.x() + x.y() * x.y());
  double c1 = 1.0;
  double s1 = 0.0;
  if (!(rho < kVerticalWrist)) {
    c1 = x.x() / rho;
    s1 = x.y() / rho;
  }
  const double nx = std::sqrt(rho * rho + x.z() * x.z());
  const double cbeta = x.z() / nx;  // beta = atan2(rho, x_z)
  const double sbeta = rho / nx;
  const double vx = -dh.d_ew * s4;
  const double vz = dh.d_se + dh.d_ew * c4;
  const double nv = std::sqrt(vx * vx + vz * vz);
  const double cgam = vz / nv;  // gamma = atan2(v_x, v_z) for +t4, -gamma for -t4
  const double sgam = vx / nv;
  for (int g = 0; g < 2; ++g) {
    const double sg = g == 0 ? sgam : -sgam;
    const double c2 = cbeta * cgam + sbeta * sg;  // cos(beta - gamma)
    const double s2 = sbeta * cgam - cbeta * sg;  // sin(beta - gamma)
    Eigen::Matrix3d& R = g == 0 ? R0p : R0n;
    R << c1 * c2, -s1, c1 * s2,  //
        s1 * c2, c1, s1 * s2,    //
        -s2, 0.0, c2;
  }
}

// Reference shoulder rotation R_S0 = Rz(t1) Ry(t2) for the shoulder-wrist vector x and elbow angle t4.
inline Eigen::Matrix3d referenceShoulder(const IiwaDh& dh, const Eigen::Vector3d& x, double t4) {
  Eigen::Matrix3d R0p;
  Eigen::Matrix3d R0n;
  const double s4 = std::sin(t4);
  referenceShoulders(dh, x, std::cos(t4), std::abs(s4), R0p, R0n);
  return s4 >= 0.0 ? R0p : R0n;
}

}  // namespace

bool IiwaIkSolver::matches(const RobotModel& model, const IiwaDh& dh, Eigen::Isometry3d* C_out, double* deviation_out) {
  if (model.dof() != 7) return false;
  for (const auto& j : model.joints())
    if (j.type == JointType::kPrismatic) return false;
  const double test_q[5][7] = {{0.3, -1.2, 1.5, -0.8, 1.1, -0.4, 0.9},
                               {-2.1, 0.7, -0.4, 1.9, -1.6, 2.0, -2.5},
                               {1.0, 2.0, -2.5, 0.5, 0.2, -1.9, 0.1},
                               {-0.5, -1.8, 0.9, -2.0, 2.7, 0.8, 3.0},
                               {2.6, 1.4, 2.2, 1.3, -0.9, -1.4, -1.1}};
  const VectorX zero = VectorX::Zero(7);
  const Eigen::Isometry3d C = dhFk(dh, zero).inverse() * model.forwardKinematics(zero);
  double deviation = 0.0;
  for (const auto& tq : test_q) {
    const VectorX q = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(tq);
    const Eigen::Isometry3d D = dhFk(dh, q) * C;
    deviation = std::max(deviation, (D.matrix() - model.forwardKinematics(q).matrix()).cwiseAbs().maxCoeff());
  }
  if (!(deviation <= kMatchTolerance)) return false;
  if (C_out) *C_out = C;
  if (deviation_out) *deviation_out = deviation;
  return true;
}

IiwaIkSolver::IiwaIkSolver(std::shared_ptr<const RobotModel> model, int psi_samples, const IiwaDh& dh)
    : model_(std::move(model)), dh_(dh), psi_samples_(psi_samples) {
  if (!model_) throw std::invalid_argument("IiwaIkSolver: null model");
  if (psi_samples_ < 1) throw std::invalid_argument("IiwaIkSolver: psi_samples must be >= 1");
  double deviation = 0.0;
  if (!matches(*model_, dh_, &C_, &deviation))
    throw std::invalid_argument("IiwaIkSolver: model '" + model_->name() + "' does not have iiwa14 kinematics");
  C_inv_ = C_.inverse();
  if (deviation > kPolishAbove) {
    DlsSettings polish;
    polish.damping_min = 1e-10;
    polish_ = std::make_unique<const DlsIkSolver>(model_, polish);
  }
}

Eigen::Isometry3d IiwaIkSolver::analyticFk(const Eigen::Ref<const VectorX>& q) const { return dhFk(dh_, q) * C_; }

void IiwaIkSolver::prepare(const Eigen::Isometry3d& X_BT, Prepared& p) const {
  const Eigen::Isometry3d T07 = X_BT * C_inv_;
  p.R07 = T07.linear();
  const Eigen::Vector3d x =
      T07.translation() - dh_.d_wf * p.R07.col(2) - Eigen::Vector3d(0.0, 0.0, dh_.d_bs);  // shoulder -> wrist
  const double L2 = x.squaredNorm();
  const double L = std::sqrt(L2);
  p.c4 = (L2 - dh_.d_se * dh_.d_se - dh_.d_ew * dh_.d_ew) / (2.0 * dh_.d_se * dh_.d_ew);
  const double slack = polish_ ? kReachSlackPolished : kReachSlack;
  p.reachable = std::abs(p.c4) <= 1.0 + slack && L > 0.0;
  if (!p.reachable) return;
  p.u = x / L;
  const double c4 = clampUnit(p.c4);
  const double t4 = std::acos(c4);
  p.t4[0] = t4;
  p.t4[1] = -t4;
  p.cos4 = c4;
  p.sin4 = std::sqrt(std::max(0.0, 1.0 - c4 * c4));
  referenceShoulders(dh_, x, c4, p.sin4, p.R0[0], p.R0[1]);
}

void IiwaIkSolver::solveBranches(const Prepared& p, double psi, double (*q)[7]) const {
  const Eigen::Matrix3d Rpsi = Eigen::AngleAxisd(psi, p.u).toRotationMatrix();
  for (int g4 = 0; g4 < 2; ++g4) {
    const Eigen::Matrix3d RS = Rpsi * p.R0[g4];
    const double t4 = p.t4[g4];
    // R_W = Rz5 Ry6 Rz7 = (R_S Ry(-t4))^T R07 = Ry(t4) R_S^T R07.
    const double s4 = g4 == 0 ? p.sin4 : -p.sin4;
    Eigen::Matrix3d Ry4;
    Ry4 << p.cos4, 0.0, s4, 0.0, 1.0, 0.0, -s4, 0.0, p.cos4;
    const Eigen::Matrix3d RW = Ry4 * (RS.transpose() * p.R07);
    double sh[2][3];
    double wr[2][3];
    zyzBoth(RS, sh[0], sh[1]);
    zyzBoth(RW, wr[0], wr[1]);
    for (int g2 = 0; g2 < 2; ++g2) {
      for (int g6 = 0; g6 < 2; ++g6) {
        double* qb = q[g2 * kGc2Bit + g4 * kGc4Bit + g6 * kGc6Bit];
        qb[0] = sh[g2][0];
        qb[1] = sh[g2][1];
        qb[2] = sh[g2][2];
        qb[3] = t4;
        qb[4] = wr[g6][0];
        qb[5] = wr[g6][1];
        qb[6] = wr[g6][2];
      }
    }
  }
}

IkStatus IiwaIkSolver::finish(const Eigen::Isometry3d& X_BT, VectorX& q) const {
  if (!model_->withinLimits(q, 0.0)) return IkStatus::kJointLimits;
  if (!polish_) return IkStatus::kSolved;
  if (polish_->polish(X_BT, q, kPolishEvaluations) == IkStatus::kSolved) return IkStatus::kSolved;
  const Eigen::Isometry3d X = model_->forwardKinematics(q);
  const double dp = (X.translation() - X_BT.translation()).norm();
  const double dr = so3Log(X.linear().transpose() * X_BT.linear()).norm();
  return dp <= kAnalyticTolerance && dr <= kAnalyticTolerance ? IkStatus::kSolved : IkStatus::kNotConverged;
}

bool IiwaIkSolver::outsideWorkspace(const Eigen::Isometry3d& X_BT) const {
  if (!isValidTarget(X_BT)) return false;
  const Eigen::Isometry3d T07 = X_BT * C_inv_;
  const Eigen::Vector3d x = T07.translation() - dh_.d_wf * T07.linear().col(2) - Eigen::Vector3d(0.0, 0.0, dh_.d_bs);
  const double c4 = (x.squaredNorm() - dh_.d_se * dh_.d_se - dh_.d_ew * dh_.d_ew) / (2.0 * dh_.d_se * dh_.d_ew);
  const double slack = polish_ ? 1e-6 : 1e-9;
  if (!(std::abs(c4) <= 1.0 + slack)) return std::isfinite(c4);
  // Both elbow branches q4 = +-acos(c4) beyond joint 4's limits.
  const double t4 = std::acos(clampUnit(c4));
  const double reach4 = std::max(model_->upperLimits()[3], -model_->lowerLimits()[3]);
  return t4 > reach4 + slack;
}

IkStatus IiwaIkSolver::solve(const Eigen::Isometry3d& X_BT, double psi, int branch, VectorX& q_out) const {
  if (branch < 0 || branch >= kNumBranches || !std::isfinite(psi) || !isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  Prepared p;
  prepare(X_BT, p);
  if (!p.reachable) return IkStatus::kUnreachable;
  double q[kNumBranches][7];
  solveBranches(p, psi, q);
  q_out = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(q[branch]);
  return finish(X_BT, q_out);
}

IkStatus IiwaIkSolver::solveAllBranches(const Eigen::Isometry3d& X_BT, double psi, IkSolutions& out) const {
  out.clear();
  if (!std::isfinite(psi) || !isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  Prepared p;
  prepare(X_BT, p);
  if (!p.reachable) return IkStatus::kUnreachable;
  double q[kNumBranches][7];
  solveBranches(p, psi, q);
  VectorX cand(7);
  IkStatus worst = IkStatus::kJointLimits;
  for (int b = 0; b < kNumBranches && !out.full(); ++b) {
    cand = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(q[b]);
    const IkStatus st = finish(X_BT, cand);
    if (st != IkStatus::kSolved) {
      if (st == IkStatus::kNotConverged) worst = st;
      continue;
    }
    bool duplicate = false;
    for (int k = 0; k < out.size && !duplicate; ++k)
      duplicate = (out.q[static_cast<std::size_t>(k)] - cand).cwiseAbs().maxCoeff() < kSameSolution;
    if (!duplicate) out.push(cand, b, psi);
  }
  return out.size > 0 ? IkStatus::kSolved : worst;
}

PsiBranch IiwaIkSolver::psiAndBranchOf(const Eigen::Ref<const VectorX>& q) const {
  PsiBranch r;
  if (q.size() != 7 || !q.allFinite()) return r;
  const Eigen::Matrix3d RS = rotZ(q[0]) * rotY(q[1]) * rotZ(q[2]);
  const Eigen::Vector3d v(-dh_.d_ew * std::sin(q[3]), 0.0, dh_.d_se + dh_.d_ew * std::cos(q[3]));
  const Eigen::Vector3d x = RS * v;
  const Eigen::Vector3d u = x.normalized();
  const Eigen::Matrix3d Rpsi = RS * referenceShoulder(dh_, x, q[3]).transpose();
  const Eigen::Vector3d axis(Rpsi(2, 1) - Rpsi(1, 2), Rpsi(0, 2) - Rpsi(2, 0), Rpsi(1, 0) - Rpsi(0, 1));
  r.psi = wrapToPi(std::atan2(0.5 * u.dot(axis), 0.5 * (Rpsi.trace() - 1.0)));
  r.branch = (q[1] < 0.0 ? kGc2Bit : 0) | (q[3] < 0.0 ? kGc4Bit : 0) | (q[5] < 0.0 ? kGc6Bit : 0);
  return r;
}

std::vector<PsiInterval> IiwaIkSolver::reachablePsiIntervals(const Eigen::Isometry3d& X_BT, int branch,
                                                             int samples) const {
  std::vector<PsiInterval> out;
  if (samples < 1 || branch < 0 || branch >= kNumBranches || !isValidTarget(X_BT)) return out;
  Prepared p;
  prepare(X_BT, p);
  if (!p.reachable) return out;
  double q[kNumBranches][7];
  VectorX cand(7);
  bool open = false;
  for (int k = 0; k < samples; ++k) {
    const double psi = -M_PI + 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(samples);
    solveBranches(p, psi, q);
    cand = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(q[branch]);
    const bool ok = model_->withinLimits(cand, 0.0);
    if (ok && !open) out.push_back({psi, psi});
    if (ok) out.back().hi = psi;
    open = ok;
  }
  return out;
}

IkStatus IiwaIkSolver::solve(const Eigen::Isometry3d& X_BT, const Eigen::Ref<const VectorX>& seed, IkWorkspace& ws,
                             VectorX& q_out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  if (seed.size() != 7 || !seed.allFinite()) return IkStatus::kInvalidInput;
  const PsiBranch pb = psiAndBranchOf(seed);
  return solve(X_BT, pb.psi, pb.branch, q_out);
}

IkStatus IiwaIkSolver::solveAll(const Eigen::Isometry3d& X_BT, IkWorkspace& ws, IkSolutions& out) const {
  ws.iterations = 0;
  ws.restarts = 0;
  out.clear();
  if (!isValidTarget(X_BT)) return IkStatus::kInvalidInput;
  Prepared p;
  prepare(X_BT, p);
  if (!p.reachable) return IkStatus::kUnreachable;
  double q[kNumBranches][7];
  VectorX cand(7);
  IkStatus worst = IkStatus::kJointLimits;
  // A smaller limit gets a coarser grid over the whole circle (8 branches per psi), not the first few psi.
  const int n_psi = std::max(1, std::min(psi_samples_, (std::min(out.limit, kMaxIkSolutions) + kNumBranches - 1) / kNumBranches));
  for (int k = 0; k < n_psi && !out.full(); ++k) {
    const double psi = -M_PI + 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(n_psi);
    solveBranches(p, psi, q);
    for (int b = 0; b < kNumBranches && !out.full(); ++b) {
      cand = Eigen::Map<const Eigen::Matrix<double, 7, 1>>(q[b]);
      const IkStatus st = finish(X_BT, cand);
      if (st != IkStatus::kSolved) {
        if (st == IkStatus::kNotConverged) worst = st;
        continue;
      }
      bool duplicate = false;
      for (int j = 0; j < out.size && !duplicate; ++j)
        duplicate = (out.q[static_cast<std::size_t>(j)] - cand).cwiseAbs().maxCoeff() < kSameSolution;
      if (!duplicate) out.push(cand, b, psi);
    }
  }
  return out.size > 0 ? IkStatus::kSolved : worst;
}

}  // namespace duet
