#pragma once
/// The trajectory a controller executes, as an object it can sample at any time (paper III-H, the output of
/// retiming): the TOPP-RA trajectory of the executed path, the chart each stretch of it is projected with, and the
/// uniform slow-down that puts its end on the control grid. `sample(t)` gives both arms' positions exactly on the
/// constraint (one arm re-solved from the spline's point by the stretch's chart, as the exported samples are),
/// and the velocities and accelerations of those positions (the kept arm's from the spline, the re-solved
/// arm's those of its lift: projectMotion). The pipeline samples its exported trajectory through this object:
/// sampling at the exported times reproduces every exported sample bit for bit.
///
/// Real-time contract of `sample` (either arm order): no allocation, no lock, no system call; its work is one
/// binary search over the TOPP-RA grid (O(log G), G gridpoints), one over the executed spline's knots
/// (O(log K)), one evaluation of a cubic of 2n joints, one re-solve of one arm by warm IK (the damped least
/// squares corrector's bounded iterations) followed by one Gauss-Newton step (FK + Jacobian + a 6x6 Cholesky
/// solve), and for the derivatives two spatial Jacobians (one per arm), the re-solved arm's pseudo-inverse
/// (one 6x6 Cholesky factor) and O(n) twist brackets (BimanualSystem::liftMotion). The re-solve keeps the
/// stretch's chart (projectOnChart) and tries the other one only where it fails: a switch between two samples
/// would add the charts' difference as a step. `samplePositions` does the re-solve alone.
/// docs/engine.md "Executable trajectory" has the measured figures.
///
/// Thread-safety: one object is one thread's (sampling uses its own IK workspace); copies are independent
/// (copying allocates). The systems are shared const.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "duet/engine/bimanual_system.hpp"
#include "duet/engine/executed_path.hpp"
#include "duet/trajectory/trajectory.hpp"

namespace duet {

/// The order of a full state's joints.
enum class JointOrder {
  kLeaderFollower,  ///< the leader's joints, then the follower's (the engine's order; PipelineResult::trajectory)
  kLeftRight,       ///< the left arm's joints, then the right arm's (the exported files' order)
};

class ExecutableTrajectory {
 public:
  /// An empty trajectory (valid() false).
  ExecutableTrajectory() = default;
  /// A trajectory at rest (a zero-length path): every sample is q put on the constraint (the follower
  /// re-solved) with zero velocity and acceleration. Allocates. Throws std::invalid_argument when sys is null or
  /// q's size is not sys->dof().
  ExecutableTrajectory(std::shared_ptr<const BimanualSystem> sys, const Eigen::Ref<const Eigen::VectorXd>& q);
  /// A moving trajectory: `trajectory` retimes the executed path whose stretch between knots k and k+1 is
  /// projected on charts[k] (buildExecutedPath), `swapped` the role-swapped system of the leader chart (null:
  /// every sample re-solves the follower), `rate_hz` the control rate whose grid the end is put on
  /// (Trajectory::gridTimeScale). Allocates. Throws std::invalid_argument when sys is null, the trajectory is
  /// not valid or its joints differ from sys, or the rate is not finite and positive.
  ExecutableTrajectory(std::shared_ptr<const BimanualSystem> sys, std::shared_ptr<const BimanualSystem> swapped,
                       Trajectory trajectory, std::vector<ProjectionChart> charts, double rate_hz);
  ExecutableTrajectory(const ExecutableTrajectory& other);
  ExecutableTrajectory& operator=(const ExecutableTrajectory& other);
  ExecutableTrajectory(ExecutableTrajectory&&) noexcept = default;
  ExecutableTrajectory& operator=(ExecutableTrajectory&&) noexcept = default;

  [[nodiscard]] bool valid() const { return sys_ != nullptr; }
  /// Joints of a full state (both arms).
  [[nodiscard]] int dof() const { return sys_ == nullptr ? 0 : sys_->dof(); }
  /// The executed duration (s): the retimed duration slowed down by timeScale() so that it ends on the control
  /// grid, (sampleCount(controlRate()) - 1) / controlRate(). 0 at rest.
  [[nodiscard]] double duration() const { return duration_; }
  /// The control rate the end was put on the grid of (Hz); 0 at rest.
  [[nodiscard]] double controlRate() const { return rate_hz_; }
  /// The uniform slow-down lambda <= 1 of the retimed trajectory (sample(t) evaluates it at lambda t).
  [[nodiscard]] double timeScale() const { return lambda_; }
  /// Samples of a uniform grid at rate_hz over [0, duration()]: the times k / rate_hz before the end, then
  /// duration() itself (at controlRate() the exported count; 1 at rest); 0 for a bad rate or an empty object.
  [[nodiscard]] int sampleCount(double rate_hz) const;
  /// The system the samples belong to (leader/follower roles, limits, constraint).
  [[nodiscard]] const BimanualSystem& system() const { return *sys_; }
  /// The retimed trajectory of the executed path (before the projection and the slow-down).
  [[nodiscard]] const Trajectory& retimed() const { return traj_; }
  /// Joint names of a full state in `order`: "<arm>/<URDF joint>". Allocates.
  [[nodiscard]] std::vector<std::string> jointNames(JointOrder order = JointOrder::kLeaderFollower) const;

  /// Positions (on the constraint), velocities and accelerations of both arms at time t (s; clamped to
  /// [0, duration()]), in `order`. Outputs must have size dof(). False (outputs unspecified) when t is not a
  /// number, the object is empty, or neither chart puts the point on the constraint (never at a sample the
  /// pipeline verified). Allocation-free; see the real-time contract above.
  bool sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
              Eigen::Ref<Eigen::VectorXd> qdd, JointOrder order = JointOrder::kLeaderFollower);
  /// The positions of sample(t) alone, bit for bit, for a position-controlled loop (no velocities or
  /// accelerations). Same contract and failures as sample().
  bool samplePositions(double t, Eigen::Ref<Eigen::VectorXd> q, JointOrder order = JointOrder::kLeaderFollower);

 private:
  // Writes the leader/follower sample at t into the given outputs.
  bool sampleLeaderFollower(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
                            Eigen::Ref<Eigen::VectorXd> qdd);
  // The executed spline's point, velocity and acceleration at t (x_, xd_, xdd_) projected on its chart into q
  // (refined to round-off except at the two ends); the chart in `chart`. False when neither chart projects it.
  bool project(double t, Eigen::Ref<Eigen::VectorXd> q, ProjectionChart& chart);
  // Permutes a leader/follower vector into left/right order in place (BimanualSystem::toLeftRight).
  void toLeftRight(Eigen::Ref<Eigen::VectorXd> v);

  std::shared_ptr<const BimanualSystem> sys_, swapped_;
  Trajectory traj_;
  std::vector<ProjectionChart> charts_;
  Eigen::VectorXd rest_;  // the state of a zero-length trajectory
  double rate_hz_ = 0.0, lambda_ = 1.0, duration_ = 0.0;
  std::unique_ptr<SystemWorkspace> ws_;
  VectorX left_, right_;  // the arms' parts of a permuted vector
  VectorX x_, xd_, xdd_;  // the executed spline's point, velocity and acceleration before the projection
};

}  // namespace duet
