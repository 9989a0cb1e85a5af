#include "duet/engine/executable_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace duet {

ExecutableTrajectory::ExecutableTrajectory(std::shared_ptr<const BimanualSystem> sys,
                                           const Eigen::Ref<const Eigen::VectorXd>& q)
    : sys_(std::move(sys)) {
  if (sys_ == nullptr) throw std::invalid_argument("ExecutableTrajectory: null system");
  if (q.size() != sys_->dof()) throw std::invalid_argument("ExecutableTrajectory: state size differs from the system's");
  rest_ = q;
  ws_ = std::make_unique<SystemWorkspace>(sys_->world());
}

ExecutableTrajectory::ExecutableTrajectory(std::shared_ptr<const BimanualSystem> sys,
                                           std::shared_ptr<const BimanualSystem> swapped, Trajectory trajectory,
                                           std::vector<ProjectionChart> charts, double rate_hz)
    : sys_(std::move(sys)), swapped_(std::move(swapped)), traj_(std::move(trajectory)), charts_(std::move(charts)) {
  if (sys_ == nullptr) throw std::invalid_argument("ExecutableTrajectory: null system");
  if (!traj_.valid() || traj_.dof() != sys_->dof())
    throw std::invalid_argument("ExecutableTrajectory: the trajectory is not valid or not of the system's joints");
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0))
    throw std::invalid_argument("ExecutableTrajectory: the control rate must be finite and positive");
  rate_hz_ = rate_hz;
  x_.resize(sys_->dof());
  xd_.resize(sys_->dof());
  xdd_.resize(sys_->dof());
  lambda_ = traj_.gridTimeScale(rate_hz);
  // The exported grid's last time, computed as the grid computes it (k / rate for k = count - 1).
  duration_ = static_cast<double>(traj_.sampleCount(rate_hz) - 1) / rate_hz;
  ws_ = std::make_unique<SystemWorkspace>(sys_->world());
}

ExecutableTrajectory::ExecutableTrajectory(const ExecutableTrajectory& other)
    : sys_(other.sys_),
      swapped_(other.swapped_),
      traj_(other.traj_),
      charts_(other.charts_),
      rest_(other.rest_),
      rate_hz_(other.rate_hz_),
      lambda_(other.lambda_),
      duration_(other.duration_),
      ws_(other.sys_ == nullptr ? nullptr : std::make_unique<SystemWorkspace>(other.sys_->world())),
      x_(other.x_),
      xd_(other.xd_),
      xdd_(other.xdd_) {}

ExecutableTrajectory& ExecutableTrajectory::operator=(const ExecutableTrajectory& other) {
  if (this != &other) *this = ExecutableTrajectory(other);
  return *this;
}

int ExecutableTrajectory::sampleCount(double rate_hz) const {
  if (sys_ == nullptr || !(std::isfinite(rate_hz) && rate_hz > 0.0)) return 0;
  if (!traj_.valid()) return 1;
  // Grid points k / rate strictly before the end, plus the end itself.
  const double steps = std::ceil(duration_ * rate_hz - 1e-9);
  if (!(steps < 2147483646.0)) return 0;
  return static_cast<int>(std::max(0.0, steps)) + 1;
}

std::vector<std::string> ExecutableTrajectory::jointNames(JointOrder order) const {
  std::vector<std::string> names;
  if (sys_ == nullptr) return names;
  names.reserve(static_cast<std::size_t>(sys_->dof()));
  for (int i = 0; i < sys_->dof(); ++i) names.push_back(sys_->jointName(i));
  if (order == JointOrder::kLeftRight && sys_->leader() != Arm::kLeft) {
    // [right; left] -> [left; right]: the follower's (left) block goes first.
    std::rotate(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(sys_->leaderDof()), names.end());
  }
  return names;
}

bool ExecutableTrajectory::sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
                                  Eigen::Ref<Eigen::VectorXd> qdd, JointOrder order) {
  if (sys_ == nullptr || std::isnan(t) || q.size() != dof() || qd.size() != dof() || qdd.size() != dof())
    return false;
  if (!sampleLeaderFollower(t, q, qd, qdd)) return false;
  if (order == JointOrder::kLeftRight) {
    toLeftRight(q);
    toLeftRight(qd);
    toLeftRight(qdd);
  }
  return true;
}

bool ExecutableTrajectory::samplePositions(double t, Eigen::Ref<Eigen::VectorXd> q, JointOrder order) {
  if (sys_ == nullptr || std::isnan(t) || q.size() != dof()) return false;
  ProjectionChart chart = ProjectionChart::kFollower;
  if (!project(t, q, chart)) return false;
  if (order == JointOrder::kLeftRight) toLeftRight(q);
  return true;
}

bool ExecutableTrajectory::project(double t, Eigen::Ref<Eigen::VectorXd> q, ProjectionChart& chart) {
  chart = ProjectionChart::kFollower;
  if (!traj_.valid()) {
    q = rest_;
    return projectOnManifold(*sys_, swapped_.get(), q, *ws_, chart);
  }
  // The end exactly (at rest), else the slowed-down time; the same arithmetic as Trajectory::sampleOnGrid.
  const double tau = t >= duration_ ? traj_.duration() : lambda_ * std::max(0.0, t);
  traj_.sample(tau, x_, xd_, xdd_);
  xd_ *= lambda_;
  xdd_ *= lambda_ * lambda_;
  // The chart the executed path used around this point: the other one would amplify the spline's tiny
  // deviation near its singular set.
  if (!charts_.empty()) {
    const int segment = traj_.path().findSegment(traj_.s(tau));
    chart = charts_[std::min(static_cast<std::size_t>(segment), charts_.size() - 1)];
  }
  q = x_;
  if (!projectOnChart(*sys_, swapped_.get(), q, *ws_, chart)) return false;
  // The ends stay the path's end states as the re-solve leaves them (the robot's readings as given stay bit for
  // bit); every other point is refined to round-off.
  if (tau > 0.0 && tau < traj_.duration()) refineProjection(*sys_, swapped_.get(), chart, q, *ws_);
  return true;
}

bool ExecutableTrajectory::sampleLeaderFollower(double t, Eigen::Ref<Eigen::VectorXd> q,
                                                Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd) {
  ProjectionChart chart = ProjectionChart::kFollower;
  if (!project(t, q, chart)) return false;
  if (!traj_.valid()) {
    qd.setZero();
    qdd.setZero();
    return true;
  }
  // The re-solved arm's velocity and acceleration are those of its positions, not of the spline's coordinate.
  return projectMotion(*sys_, swapped_.get(), chart, x_, xd_, xdd_, q, qd, qdd);
}

void ExecutableTrajectory::toLeftRight(Eigen::Ref<Eigen::VectorXd> v) {
  sys_->toLeftRight(v, left_, right_);  // fixed-capacity vectors: no allocation
  v.head(left_.size()) = left_;
  v.tail(right_.size()) = right_;
}

}  // namespace duet
