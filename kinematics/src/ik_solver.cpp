#include "duet/kinematics/ik_solver.hpp"

#include <cmath>

namespace duet {

const char* to_string(IkStatus s) {
  switch (s) {
    case IkStatus::kSolved: return "solved";
    case IkStatus::kUnreachable: return "unreachable";
    case IkStatus::kJointLimits: return "joint_limits";
    case IkStatus::kNotConverged: return "not_converged";
    case IkStatus::kInvalidInput: return "invalid_input";
  }
  return "?";
}

bool IkSolutions::push(const Eigen::Ref<const VectorX>& qi, int branch_id, double psi_value) {
  if (full()) return false;
  const auto i = static_cast<std::size_t>(size);
  q[i] = qi;
  branch[i] = branch_id;
  psi[i] = psi_value;
  ++size;
  return true;
}

bool isValidTarget(const Eigen::Isometry3d& X) {
  if (!X.matrix().topRows<3>().allFinite()) return false;
  const Eigen::Matrix3d& R = X.linear();
  const Eigen::Matrix3d E = R.transpose() * R - Eigen::Matrix3d::Identity();
  return E.cwiseAbs().maxCoeff() <= 1e-6 && R.determinant() > 0.0;
}

double wrapToPi(double a) {
  constexpr double kTwoPi = 2.0 * M_PI;
  double w = std::remainder(a, kTwoPi);  // [-pi, pi]
  if (w <= -M_PI) w += kTwoPi;
  return w;
}

namespace {

// The representative theta + 2 pi k within [lo - tol, hi + tol] nearest to ref; false when there is none.
bool nearestInRange(double theta, double ref, double lo, double hi, double tol, double& out) {
  constexpr double kTwoPi = 2.0 * M_PI;
  const double kmin = std::ceil((lo - tol - theta) / kTwoPi);
  const double kmax = std::floor((hi + tol - theta) / kTwoPi);
  if (kmin > kmax) return false;
  double k = std::round((ref - theta) / kTwoPi);
  k = std::min(std::max(k, kmin), kmax);
  out = std::min(std::max(theta + kTwoPi * k, lo), hi);
  return true;
}

}  // namespace

bool nearestRepresentative(const RobotModel& model, const Eigen::Ref<const VectorX>& reference, VectorX& q,
                           double tol) {
  const auto& joints = model.joints();
  for (int i = 0; i < model.dof(); ++i) {
    const JointInfo& j = joints[static_cast<std::size_t>(i)];
    if (j.type == JointType::kContinuous) {
      q[i] += 2.0 * M_PI * std::round((reference[i] - q[i]) / (2.0 * M_PI));
    } else if (j.type == JointType::kPrismatic) {
      if (q[i] < j.lower - tol || q[i] > j.upper + tol) return false;
      q[i] = std::min(std::max(q[i], j.lower), j.upper);
    } else if (!nearestInRange(q[i], reference[i], j.lower, j.upper, tol, q[i])) {
      return false;
    }
  }
  return true;
}

bool principalRepresentative(const RobotModel& model, VectorX& q, double tol) {
  const auto& joints = model.joints();
  for (int i = 0; i < model.dof(); ++i) {
    const JointInfo& j = joints[static_cast<std::size_t>(i)];
    if (j.type == JointType::kPrismatic) {
      if (q[i] < j.lower - tol || q[i] > j.upper + tol) return false;
      q[i] = std::min(std::max(q[i], j.lower), j.upper);
      continue;
    }
    q[i] = wrapToPi(q[i]);
    if (j.type == JointType::kContinuous) continue;
    if (q[i] >= j.lower - tol && q[i] <= j.upper + tol) {
      q[i] = std::min(std::max(q[i], j.lower), j.upper);
      continue;
    }
    if (!nearestInRange(q[i], 0.0, j.lower, j.upper, tol, q[i])) return false;
  }
  return true;
}

}  // namespace duet
