#include "duet/kinematics/ik_chart.hpp"

#include <stdexcept>
#include <string>

#include "duet/kinematics/ik_iiwa.hpp"

namespace duet {

const char* to_string(FollowerMode m) {
  switch (m) {
    case FollowerMode::kSolver: return "solver";
    case FollowerMode::kDlsWarm: return "dls_warm";
  }
  return "?";
}

namespace {

void checkArm(const ArmSetup& arm, const char* which) {
  if (!arm.model) throw std::invalid_argument(std::string("FollowerChart: ") + which + " arm has no model");
  if (arm.ee_link != arm.model->tipLink())
    throw std::invalid_argument(std::string("FollowerChart: ") + which + " arm's ee_link (link " +
                                std::to_string(arm.ee_link) + ") is not its model's tip link");
}

}  // namespace

FollowerChart::FollowerChart(const BimanualSetup& setup, Arm leader, const Eigen::Isometry3d& X_LR,
                             std::shared_ptr<const IkSolver> follower_ik, std::shared_ptr<const IkSolver> leader_ik,
                             FollowerMode mode, const DlsSettings& dls)
    : leader_(leader), mode_(mode), follower_ik_(std::move(follower_ik)), leader_ik_(std::move(leader_ik)) {
  const ArmSetup& L = setup.arm(leader);
  const ArmSetup& F = setup.arm(other(leader));
  checkArm(L, "leader");
  checkArm(F, "follower");
  if (!follower_ik_) throw std::invalid_argument("FollowerChart: null follower solver");
  if (&follower_ik_->model() != F.model.get())
    throw std::invalid_argument("FollowerChart: the follower solver's model is not the setup's follower model");
  if (leader_ik_ && &leader_ik_->model() != L.model.get())
    throw std::invalid_argument("FollowerChart: the leader solver's model is not the setup's leader model");
  leader_model_ = L.model;
  T_LF_ = leaderToFollower(X_LR, leader);
  A_ = F.X_WB.inverse() * L.X_WB;
  B_ = L.X_EeT * T_LF_ * F.X_EeT.inverse();
  X_WB_L_ = L.X_WB;
  X_EeT_L_ = L.X_EeT;
  if (mode_ == FollowerMode::kDlsWarm) follower_dls_ = std::make_shared<const DlsIkSolver>(F.model, dls);
  follower_iiwa_ = dynamic_cast<const IiwaIkSolver*>(follower_ik_.get());
}

FollowerChart::FollowerChart(const BimanualSetup& setup, Arm leader, const Eigen::Isometry3d& X_LR, FollowerMode mode,
                             const IkFactorySettings& factory)
    : FollowerChart(setup, leader, X_LR, makeIkSolver(setup.arm(other(leader)).model, factory),
                    makeIkSolver(setup.arm(leader).model, factory), mode, factory.dls) {}

Eigen::Isometry3d FollowerChart::leaderToolPose(const Eigen::Ref<const VectorX>& q_L) const {
  return X_WB_L_ * leader_model_->forwardKinematics(q_L) * X_EeT_L_;
}

Eigen::Isometry3d FollowerChart::followerTarget(const Eigen::Ref<const VectorX>& q_L) const {
  return A_ * leader_model_->forwardKinematics(q_L) * B_;
}

IkStatus FollowerChart::follower(const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                                 IkWorkspace& ws, VectorX& q_F) const {
  if (q_L.size() != leader_model_->dof() || !q_L.allFinite()) return IkStatus::kInvalidInput;
  const Eigen::Isometry3d target = followerTarget(q_L);
  if (follower_dls_) return follower_dls_->solveWarm(target, seed_F, ws, q_F);
  return follower_ik_->solve(target, seed_F, ws, q_F);
}

IkStatus FollowerChart::followerAt(const Eigen::Ref<const VectorX>& q_L, double psi, int branch, VectorX& q_F) const {
  if (!follower_iiwa_ || q_L.size() != leader_model_->dof() || !q_L.allFinite()) return IkStatus::kInvalidInput;
  return follower_iiwa_->solve(followerTarget(q_L), psi, branch, q_F);
}

IkStatus FollowerChart::leaderPreimages(const Eigen::Isometry3d& X_WT, int n, IkWorkspace& ws, IkSolutions& out) const {
  out.clear();
  if (!leader_ik_ || n < 1 || !isValidTarget(X_WT)) return IkStatus::kInvalidInput;
  out.limit = std::min(n, kMaxIkSolutions);
  const Eigen::Isometry3d target = X_WB_L_.inverse() * X_WT * X_EeT_L_.inverse();
  return leader_ik_->solveAll(target, ws, out);
}

}  // namespace duet
