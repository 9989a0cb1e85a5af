#pragma once
/// The final acceptance of a trajectory (paper III-H, the verification step), run on the samples exactly as
/// they are exported: what a controller executes is what is checked. At every sample: the constraint residual,
/// the position limits, the velocity and acceleration of the exported positions themselves (3-point finite
/// differences on the sample times), the per-sample step |q[k+1] - q[k]| <= v_max (t[k+1] - t[k]), the
/// consistency of the exported velocities and accelerations with those differences, and collision with a
/// guarantee between samples:
///
///   every sample k keeps a distance d_k > clearance + m_k to everything, where m_k is the larger of the bounds
///   on how far any body point moves from sample k to its neighbours. Between two samples the pair distance is
///   then >= (d_k + d_{k+1}) / 2 - m > clearance (each body moves at most m, two moving bodies 2 m).
///
/// The motion bound of a step is exact kinematics, not a guess: for every moving shape, the displacement of its
/// bounding sphere |dc| + r |dR|_F / sqrt 2 between the two samples' poses, plus the largest deviation of any
/// body point from that chord along the step, R_arm (sum |dq_j|)^2 / 4 + R_arm sum a_j dt^2 / 8 (R_arm bounds the
/// distance of any body point from any joint axis of its arm). The motion between samples is taken as the
/// joint-space line between them, or any motion within a_j dt^2 / 8 of it per joint (a spline through them at
/// the acceleration limits). See docs/engine.md, "Acceptance".
///
/// Thread-safety: a TrajectoryVerifier is one thread's (it owns collision contexts); the system is shared const.
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "duet/engine/bimanual_system.hpp"

namespace duet {

/// What the acceptance demands. Plain aggregate; copy freely.
struct AcceptanceSettings {
  /// Residual accepted at every sample (m and rad).
  double residual_tolerance = 1e-10;
  /// Excess over a position limit accepted at a sample (rad or m), the independent checker's default.
  double position_tolerance = 1e-9;
  /// Relative excess accepted on the finite-difference velocity and acceleration ratios and the step ratio:
  /// 0 = |v| <= v_max exactly, as an independent checker computes them from the exported positions.
  double limit_tolerance = 0.0;
  /// Distance (m) every configuration of the executed motion keeps to every obstacle and between bodies
  /// (at the samples and between them). 0 = no contact.
  double clearance = 0.0;
  /// |qd_k - v_k| <= velocity_consistency * v_max per joint, v_k the central difference of the positions.
  /// TOPP-RA's path acceleration is piecewise constant, so qd has kinks: the difference is O(dt a_max).
  double velocity_consistency = 1e-2;
  /// The second difference a_k (a weighted mean of the acceleration over [t_{k-1}, t_{k+1}]) lies within the
  /// range of the exported qdd at k-1, k, k+1 widened by acceleration_consistency * a_max per joint. TOPP-RA's
  /// path acceleration switches between its bounds from one gridpoint to the next, several times within two
  /// periods where the grid is dense, so qdd at three samples can miss the mean by up to the limit itself.
  double acceleration_consistency = 1.0;
};

/// Which check a trajectory failed (kPassed when none).
enum class AcceptanceCheck {
  kPassed,
  kInvalidInput,             ///< sizes disagree, a time not increasing, a non-finite value
  kResidual,                 ///< a sample off the constraint
  kPositionLimit,            ///< a sample beyond a position limit
  kVelocity,                 ///< finite-difference velocity above its limit
  kAcceleration,             ///< finite-difference acceleration above its limit
  kStep,                     ///< one sample step above v_max dt
  kVelocityConsistency,      ///< the exported qd disagrees with the positions' differences
  kAccelerationConsistency,  ///< the exported qdd disagrees with the positions' second differences
  kCollision,                ///< a sample in contact (distance 0)
  kClearance,                ///< a sample closer than the clearance
  kBetweenSamples,           ///< a sample clear, but not by enough to cover the motion to its neighbours
};
/// Short name of an AcceptanceCheck.
const char* to_string(AcceptanceCheck c);

/// The outcome: the first failed check (in the order of the enum) with where it failed, and the figures of
/// every check that ran.
struct AcceptanceReport {
  AcceptanceCheck failed = AcceptanceCheck::kPassed;
  int sample = -1;           ///< the failing sample (its first one, for a check over a step)
  int joint = -1;            ///< the failing joint (index into the full state), or -1
  double time = 0.0;         ///< time of the failing sample (s)
  double value = 0.0;        ///< the failing value (ratio, distance in m, residual, ...)
  double limit = 0.0;        ///< what it was compared with
  std::string pair;          ///< collision checks: the closest pair "a vs b"
  std::string message;       ///< one sentence naming the check, joint or pair, sample and time
  double max_residual_position = 0.0, max_residual_rotation = 0.0;  ///< m, rad
  double max_velocity_ratio = 0.0;      ///< max |v|/v_max of the finite differences
  double max_acceleration_ratio = 0.0;  ///< max |a|/a_max of the finite differences
  double max_step_ratio = 0.0;          ///< max |dq| / (v_max dt)
  double max_velocity_mismatch = 0.0;      ///< max |qd - v| / v_max
  double max_acceleration_mismatch = 0.0;  ///< max distance of a from the qdd range, / a_max
  double max_sample_motion = 0.0;  ///< m: the largest bound on a body point's motion over one sample step
  int collision_checks = 0;        ///< clearance tests made (one per sample unless a check failed earlier)
  [[nodiscard]] bool passed() const { return failed == AcceptanceCheck::kPassed; }
};

/// Samples of a trajectory: times[k] (s, increasing) and column k of q, qd, qdd (full states [leader; follower]).
struct SampleView {
  std::span<const double> time;
  const Eigen::MatrixXd& q;
  const Eigen::MatrixXd& qd;
  const Eigen::MatrixXd& qdd;
};

/// The acceptance of one system. Construction allocates (collision contexts); verify allocates only for a
/// message or when a trajectory is longer than any before.
class TrajectoryVerifier {
 public:
  /// Throws std::invalid_argument on settings out of range (negative or non-finite tolerances).
  TrajectoryVerifier(const BimanualSystem& sys, const AcceptanceSettings& settings);
  [[nodiscard]] const AcceptanceSettings& settings() const { return settings_; }
  /// Runs every check on the samples.
  [[nodiscard]] AcceptanceReport verify(const SampleView& samples, SystemWorkspace& ws);
  /// R_arm of `arm` (m): a bound on the distance from any point of its collision geometry (links, gripper, held
  /// object) to any of its joint origins.
  [[nodiscard]] double armReach(Arm arm) const { return reach_[index(arm)]; }

 private:
  void checkJoints(const SampleView& s, AcceptanceReport& r) const;
  void checkCollisions(const SampleView& s, AcceptanceReport& r, SystemWorkspace& ws);
  // The bound on a body point's motion between two samples (full states qa, qb; their poses in a and b).
  double stepMotion(const CollisionContext& a, const CollisionContext& b, const Eigen::Ref<const Eigen::VectorXd>& qa,
                    const Eigen::Ref<const Eigen::VectorXd>& qb, double dt) const;

  // The motion of shape b relative to shape a (two bodies of the same arm) between two posed samples: b's
  // bounding-sphere chord in a's frame plus the arm's deviation bound (the joints between them move it; the
  // arm's whole chain bounds them).
  double relativeStepMotion(int a, int b, const CollisionContext& ca, const CollisionContext& cb,
                            const Eigen::Ref<const Eigen::VectorXd>& qa, const Eigen::Ref<const Eigen::VectorXd>& qb,
                            double dt) const;
  // The deviation term of stepMotion for one arm (0 left, 1 right).
  double armDeviation(int arm, const Eigen::Ref<const Eigen::VectorXd>& qa, const Eigen::Ref<const Eigen::VectorXd>& qb,
                      double dt) const;
  // The test of sample k by pair class, for a sample the uniform test refused: obstacles keep clearance + m/2,
  // the other arm and the object clearance + m, and two bodies of one arm clearance + half their relative motion
  // (they move together: their relative motion is that of the joints between them). cur: sample k's poses;
  // prev/next: its neighbours' (null where there is none).
  bool clearByPairClass(const SampleView& s, int k, const CollisionContext* prev, const CollisionContext& cur,
                        const CollisionContext* next, double m, SystemWorkspace& ws);

  const BimanualSystem& sys_;
  AcceptanceSettings settings_;
  std::vector<CandidatePair> self_pairs_;  // candidate shape pairs of two bodies of the same arm
  std::vector<double> self_motion_;         // their relative motion to a refused sample's neighbours (scratch)
  double reach_[2] = {0.0, 0.0};
  double spline_slack_[2] = {0.0, 0.0};  // sum_j a_j / 8 per arm (rad/s^2), times dt^2 for a step
  std::vector<int> moving_;              // shapes that move with an arm
  CollisionContext ctx_[3];  // poses of samples k-1, k, k+1 (rotating)
};

}  // namespace duet
