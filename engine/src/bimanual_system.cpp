#include "duet/engine/bimanual_system.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <random>
#include <stdexcept>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_factory.hpp"
#include "duet/kinematics/jacobian_rate.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"

namespace duet {

const char* to_string(StateStatus s) {
  switch (s) {
    case StateStatus::kValid: return "valid";
    case StateStatus::kInvalidInput: return "invalid input";
    case StateStatus::kIkFailed: return "ik failed";
    case StateStatus::kJointLimits: return "joint limits";
    case StateStatus::kSingular: return "singular";
    case StateStatus::kCollision: return "collision";
    case StateStatus::kConstraint: return "constraint violated";
    case StateStatus::kOutsideWorkspace: return "outside workspace";
    case StateStatus::kJump: return "jump";
  }
  return "?";
}

namespace {
WeightedWrappedMetric makeMetric(const BimanualSetup& setup, Arm leader, double follower_weight) {
  const RobotModel& L = *setup.arm(leader).model;
  const RobotModel& F = *setup.arm(other(leader)).model;
  const int n = L.dof() + F.dof();
  Eigen::VectorXd w(n);
  std::uint32_t mask = 0;
  for (int i = 0; i < n; ++i) {
    const bool is_leader = i < L.dof();
    w[i] = is_leader ? 1.0 : follower_weight;
    const bool cont = is_leader ? L.continuousMask()[i] : F.continuousMask()[i - L.dof()];
    if (cont) mask |= std::uint32_t{1} << static_cast<unsigned>(i);
  }
  return WeightedWrappedMetric(w, mask);
}
}  // namespace

BimanualSystem::BimanualSystem(std::shared_ptr<const BimanualSetup> setup, std::shared_ptr<const CollisionWorld> world,
                               const Eigen::Isometry3d& X_LR, Arm leader, const SystemSettings& settings)
    : setup_(std::move(setup)),
      world_(std::move(world)),
      X_LR_(X_LR),
      T_LF_(leaderToFollower(X_LR, leader)),
      leader_(leader),
      settings_(settings),
      metric_(setup_ ? makeMetric(*setup_, leader, settings.follower_weight) : WeightedWrappedMetric(1)) {
  if (!setup_ || !world_) throw std::invalid_argument("BimanualSystem: setup and collision world are required");
  if (!(settings.follower_weight > 0.0) || !(settings.singularity_margin >= 0.0))
    throw std::invalid_argument("BimanualSystem: follower_weight must be > 0 and singularity_margin >= 0");
  if (settings.step_ik_evaluations < 1)
    throw std::invalid_argument("BimanualSystem: step_ik_evaluations = " + std::to_string(settings.step_ik_evaluations) +
                                " must be >= 1");
  for (Arm a : {Arm::kLeft, Arm::kRight}) {
    const ArmSetup& arm = setup_->arm(a);
    if (arm.ee_link != arm.model->tipLink())
      throw std::invalid_argument(std::string("BimanualSystem: the ") + to_string(a) +
                                  " arm's ee link must be the tip of its model chain");
    ik_[index(a)] = makeIkSolver(arm.model);
    corrector_[index(a)] = std::make_shared<const DlsIkSolver>(arm.model);
    DlsSettings step;
    step.max_iterations = settings.step_ik_evaluations;
    step_corrector_[index(a)] = std::make_shared<const DlsIkSolver>(arm.model, step);
  }
  if (std::string(followerIk().method()) == "dls") {
    DlsSettings quick;
    quick.max_iterations = 12;
    sampling_ik_ = std::make_shared<const DlsIkSolver>(setup_->arm(follower()).model, quick);
  }
  n_leader_ = leaderModel().dof();
  n_follower_ = followerModel().dof();
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  velocity_.resize(n);
  acceleration_.resize(n);
  lower_ << leaderModel().lowerLimits(), followerModel().lowerLimits();
  upper_ << leaderModel().upperLimits(), followerModel().upperLimits();
  velocity_ << leaderModel().velocityLimits(), followerModel().velocityLimits();
  acceleration_ << leaderModel().accelerationLimits(), followerModel().accelerationLimits();
  const ArmSetup& L = setup_->arm(leader_);
  const ArmSetup& F = setup_->arm(follower());
  X_WBL_ = L.X_WB;
  X_WBL_inv_ = L.X_WB.inverse();
  X_LeeT_ = L.X_EeT;
  X_TEeL_ = L.X_EeT.inverse();
  X_BFW_ = F.X_WB.inverse();
  X_TEeF_ = F.X_EeT.inverse();
  Ad_BFBL_ = adjoint(X_BFW_ * X_WBL_);
  buildReachabilityBox();
}

Eigen::Isometry3d BimanualSystem::leaderToolPose(const Eigen::Ref<const VectorX>& q_L) const {
  return X_WBL_ * leaderModel().forwardKinematics(q_L) * X_LeeT_;
}

Eigen::Isometry3d BimanualSystem::leaderTipTarget(const Eigen::Isometry3d& X_WT) const {
  return X_WBL_inv_ * X_WT * X_TEeL_;
}

Eigen::Isometry3d BimanualSystem::followerTipTarget(const Eigen::Ref<const VectorX>& q_L) const {
  return X_BFW_ * leaderToolPose(q_L) * T_LF_ * X_TEeF_;
}

IkStatus BimanualSystem::lift(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                              SystemWorkspace& ws, VectorX& q_F) const {
  return followerCorrector().solve(followerTipTarget(q_L), seed_F, ws.ik, q_F);
}

void BimanualSystem::refineLift(const Eigen::Ref<const VectorX>& q_L, VectorX& q_F, SystemWorkspace& ws) const {
  const Eigen::Isometry3d target = followerTipTarget(q_L);
  Eigen::Isometry3d X;
  followerModel().forwardKinematicsAndJacobian(q_F, X, ws.J, JacobianFrame::kBody);
  Eigen::Isometry3d E;
  const Eigen::Matrix3d Rt = X.linear().transpose();
  E.linear().noalias() = Rt * target.linear();
  E.translation().noalias() = Rt * (target.translation() - X.translation());
  E.makeAffine();
  const Vector6 e = se3Log(E);
  Matrix6 A;
  A.noalias() = ws.J * ws.J.transpose();
  A.diagonal().array() += 1e-24;
  const Eigen::LLT<Matrix6> llt(A);
  if (llt.info() != Eigen::Success) return;
  const Vector6 y = llt.solve(e);
  VectorX step(q_F.size());
  step.noalias() = ws.J.transpose() * y;
  if (step.allFinite()) q_F += step;
}

IkStatus BimanualSystem::liftStep(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                                  SystemWorkspace& ws, VectorX& q_F) const {
  const Eigen::Isometry3d target = followerTipTarget(q_L);
  if (followerIk().outsideWorkspace(target)) {
    ws.ik.iterations = 0;
    return IkStatus::kUnreachable;
  }
  return step_corrector_[index(follower())]->solve(target, seed_F, ws.ik, q_F);
}

namespace {
using Matrix6Xt = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::ColMajor, kMaxDof, 6>;

// J^+ = J^T G of a full-rank 6 x m Jacobian, and G = (J J^T)^-1. False when J J^T is not positive definite (J
// singular).
bool pseudoInverse(const Matrix6X& J, Matrix6Xt& J_pinv, Matrix6& G) {
  Matrix6 A;
  A.noalias() = J * J.transpose();
  const Eigen::LLT<Matrix6> llt(A);
  if (llt.info() != Eigen::Success) return false;
  Matrix6 L_inv = Matrix6::Identity();
  llt.matrixL().solveInPlace(L_inv);
  G.noalias() = L_inv.transpose() * L_inv;
  J_pinv.noalias() = J.transpose() * G;
  return true;
}
}  // namespace

bool BimanualSystem::liftMotion(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& qd_L,
                                const Eigen::Ref<const VectorX>& qdd_L, const Eigen::Ref<const VectorX>& q_F,
                                const Eigen::Ref<const VectorX>& s_F, const Eigen::Ref<const VectorX>& sd_F,
                                const Eigen::Ref<const VectorX>& sdd_F, VectorX& qd_F, VectorX& qdd_F) const {
  const int m = static_cast<int>(q_F.size());
  // The leader's spatial twist and acceleration carried to the follower's base frame: those of the follower's
  // tip, which the constraint holds rigidly to the leader's.
  Matrix6X J, J_rate;
  leaderModel().jacobian(q_L, J, JacobianFrame::kSpatial);
  spatialJacobianRate(J, qd_L, J_rate);
  Vector6 twist, accel;
  twist.noalias() = J * qd_L;
  accel.noalias() = J * qdd_L;
  accel.noalias() += J_rate * qd_L;
  const Vector6 V = Ad_BFBL_ * twist;
  const Vector6 A = Ad_BFBL_ * accel;

  followerModel().jacobian(q_F, J, JacobianFrame::kSpatial);
  Matrix6Xt J_pinv;
  Matrix6 G;
  if (!pseudoInverse(J, J_pinv, G)) return false;
  // N v = v - J^+ J v: the part of v in J's null space.
  const auto addNullPart = [&](const VectorX& v, VectorX& out) {
    Vector6 Jv;
    Jv.noalias() = J * v;
    out += v;
    out.noalias() -= J_pinv * Jv;
  };
  // The task part: J qd = V; the null-space part the seed's (all of it for a 6-joint arm).
  Vector6 r = V;
  r.noalias() -= J * sd_F;
  qd_F = sd_F;
  qd_F.noalias() += J_pinv * r;
  // A redundant arm: the lift lands where the correction c = q_F - s has no part in the null space, N c = 0 (to
  // second order in |c|: warm DLS steps are minimum-norm). With P = J^+ J = I - N, differentiating N c = 0
  // gives N (qd - sd) = Pdot c and N (qdd - sdd) = Pddot c + 2 Pdot (qd - sd), where
  // Pdot = N Jdot^T G J + J^T G Jdot N; on c (P c = c) and in N's range these reduce to
  //   N Pdot v = N Jdot^T G J v, and
  //   N Pddot c = N (Jddot^T y + Jdot^T G (Jdot c - Jdot J^T y - 2 J Jdot^T y)), y = G J c.
  // Jdot for the velocity term along the task-part velocity: its O(|c|) error moves the term by O(|c|^2).
  const bool redundant = m > 6;
  VectorX c(m);
  Vector6 y = Vector6::Zero();
  if (redundant) {
    c = q_F - s_F;
    y.noalias() = J_pinv.transpose() * c;
    spatialJacobianRate(J, qd_F, J_rate);
    VectorX v(m);
    v.noalias() = J_rate.transpose() * y;
    addNullPart(v, qd_F);
  }
  // The acceleration: J qdd = A - Jdot qd, the seed's acceleration in the null space.
  spatialJacobianRate(J, qd_F, J_rate);
  r = A;
  r.noalias() -= J_rate * qd_F;
  r.noalias() -= J * sdd_F;
  qdd_F = sdd_F;
  qdd_F.noalias() += J_pinv * r;
  if (redundant) {
    const VectorX w = qd_F - sd_F;
    Matrix6X J_second;
    spatialJacobianSecondRate(J, qd_F, qdd_F, J_second);
    VectorX Jty(m), JdotT_y(m), turn(m);
    Jty.noalias() = J.transpose() * y;
    JdotT_y.noalias() = J_rate.transpose() * y;
    Vector6 u;
    u.noalias() = J_rate * (c - Jty);
    u.noalias() -= 2.0 * (J * JdotT_y);
    Vector6 y_w;
    y_w.noalias() = J_pinv.transpose() * w;
    // 2 Jdot^T G J w + Jddot^T y + Jdot^T G u
    Vector6 g = 2.0 * y_w;
    g.noalias() += G * u;
    turn.noalias() = J_rate.transpose() * g;
    turn.noalias() += J_second.transpose() * y;
    addNullPart(turn, qdd_F);
  }
  return true;
}

IkStatus BimanualSystem::liftRandom(const Eigen::Ref<const VectorX>& q_L, std::mt19937_64& rng, SystemWorkspace& ws,
                                    VectorX& q_F) const {
  const Eigen::Isometry3d target = followerTipTarget(q_L);
  const RobotModel& F = followerModel();
  if (!sampling_ik_) {
    const IkStatus st = followerIk().solveAll(target, ws.ik, ws.solutions);
    if (st != IkStatus::kSolved || ws.solutions.size == 0) return st == IkStatus::kSolved ? IkStatus::kUnreachable : st;
    q_F = ws.solutions.q[static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(ws.solutions.size))];
    return IkStatus::kSolved;
  }
  return sampling_ik_->solve(target, randomConfiguration(F, rng), ws.ik, q_F);
}

bool BimanualSystem::randomValidState(std::mt19937_64& rng, SystemWorkspace& ws, VectorX& q, long max_attempts) const {
  VectorX q_F(n_follower_);
  for (long attempt = 0; attempt < max_attempts; ++attempt) {
    const VectorX q_L = randomConfiguration(leaderModel(), rng);
    if (liftRandom(q_L, rng, ws, q_F) != IkStatus::kSolved) continue;
    q.resize(dof());
    q << q_L, q_F;
    if (check(q, ws) == StateStatus::kValid) return true;
  }
  return false;
}

double BimanualSystem::followerSigmaMin(const Eigen::Ref<const VectorX>& q_F, SystemWorkspace& ws) const {
  followerModel().jacobian(q_F, ws.J, JacobianFrame::kBody);
  const Matrix6 JJt = ws.J * ws.J.transpose();
  Eigen::SelfAdjointEigenSolver<Matrix6> eig(JJt, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
}

bool BimanualSystem::followerWithinSingularMargin(const Eigen::Ref<const VectorX>& q_F, double margin,
                                                  SystemWorkspace& ws) const {
  followerModel().jacobian(q_F, ws.J, JacobianFrame::kBody);
  Matrix6 A = ws.J * ws.J.transpose();
  A.diagonal().array() -= margin * margin;
  const Eigen::LLT<Matrix6> llt(A);
  return llt.info() != Eigen::Success;
}

StateStatus BimanualSystem::check(const Eigen::Ref<const VectorX>& q, SystemWorkspace& ws) const {
  const auto qL = q.head(n_leader_);
  const auto qF = q.tail(n_follower_);
  if (!leaderModel().withinLimits(qL) || !followerModel().withinLimits(qF)) return StateStatus::kJointLimits;
  if (settings_.singularity_margin > 0.0 && followerWithinSingularMargin(qF, settings_.singularity_margin, ws))
    return StateStatus::kSingular;
  toLeftRight(q, ws.q_left, ws.q_right);
  if (!world_->isValid(ws.q_left, ws.q_right, ws.collision)) return StateStatus::kCollision;
  return StateStatus::kValid;
}

StateStatus BimanualSystem::checkExternal(const Eigen::Ref<const VectorX>& q, SystemWorkspace& ws) const {
  if (q.size() != dof() || !q.allFinite()) return StateStatus::kInvalidInput;
  if (!leaderModel().withinLimits(q.head(n_leader_)) || !followerModel().withinLimits(q.tail(n_follower_)))
    return StateStatus::kJointLimits;
  const ConstraintResidual r = residual(q);
  if (r.position_error > 1e-6 || r.rotation_error > 1e-6) return StateStatus::kConstraint;
  return check(q, ws);
}

bool BimanualSystem::inReachabilityBox(const Eigen::Ref<const VectorX>& q_L) const {
  if (!box_enabled_) return true;
  return reach_box_.contains(leaderToolPose(q_L).translation());
}

ConstraintResidual BimanualSystem::residual(const Eigen::Ref<const VectorX>& q) const {
  const Eigen::Isometry3d X_WF = setup_->arm(follower()).toolPose(q.tail(n_follower_));
  return constraintResidual(leaderToolPose(q.head(n_leader_)), X_WF, T_LF_);
}

void BimanualSystem::toLeftRight(const Eigen::Ref<const VectorX>& q, VectorX& q_left, VectorX& q_right) const {
  if (leader_ == Arm::kLeft) {
    q_left = q.head(n_leader_);
    q_right = q.tail(n_follower_);
  } else {
    q_right = q.head(n_leader_);
    q_left = q.tail(n_follower_);
  }
}

VectorX BimanualSystem::fromLeftRight(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right) const {
  VectorX q(dof());
  if (leader_ == Arm::kLeft) q << q_left, q_right;
  else q << q_right, q_left;
  return q;
}

std::string BimanualSystem::jointName(int i) const {
  const Arm a = i < n_leader_ ? leader_ : follower();
  const RobotModel& m = *setup_->arm(a).model;
  const int k = i < n_leader_ ? i : i - n_leader_;
  return std::string(to_string(a)) + "/" + m.joints()[static_cast<std::size_t>(k)].name;
}

void BimanualSystem::buildReachabilityBox() {
  // Necessary condition for a valid state: the follower can reach the target X_F* = X_L(q_L) T with some
  // configuration. Sample leader configurations, try a small cold follower IK budget, and bound the leader tool
  // positions that succeeded. The box is inflated so that it only rejects what is clearly unreachable.
  box_enabled_ = false;
  reach_box_.setEmpty();
  if (settings_.reachability_samples <= 0) return;
  DlsSettings quick;
  quick.cold_restarts = 3;
  quick.cold_iterations = 30;
  quick.position_tolerance = 1e-6;
  quick.rotation_tolerance = 1e-6;
  const DlsIkSolver probe(setup_->arm(follower()).model, quick);
  IkWorkspace ws(settings_.reachability_seed);
  std::mt19937_64 rng(settings_.reachability_seed);
  VectorX q_L(n_leader_), q_F(n_follower_);
  int hits = 0;
  for (int s = 0; s < settings_.reachability_samples; ++s) {
    q_L = randomConfiguration(leaderModel(), rng);
    const Eigen::Isometry3d target = followerTipTarget(q_L);
    if (probe.solveCold(target, ws, q_F) != IkStatus::kSolved) continue;
    reach_box_.extend(leaderToolPose(q_L).translation());
    ++hits;
  }
  if (hits < 20) return;  // too few to bound anything reliably: keep the box disabled
  const Eigen::Vector3d margin = 0.15 * reach_box_.sizes() + Eigen::Vector3d::Constant(0.05);
  reach_box_.min() -= margin;
  reach_box_.max() += margin;
  box_enabled_ = true;
}

std::shared_ptr<const BimanualSystem> makeRoleSwapped(const BimanualSystem& sys) {
  SystemSettings ss = sys.settings();
  ss.reachability_samples = 0;
  return std::make_shared<const BimanualSystem>(sys.setupPtr(), sys.worldPtr(), sys.X_LR(), sys.follower(), ss);
}

void swapRoles(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& q, VectorX& out) {
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  out.resize(nL + nF);
  out.head(nF) = q.tail(nF);
  out.tail(nL) = q.head(nL);
}

}  // namespace duet
