#pragma once
/// A time-parameterized path: a PathSpline plus a TOPP-RA result (piecewise-constant path acceleration).
/// Within grid interval i: s(t) = s_i + sdot_i tau + u_i tau^2 / 2 (tau = t - t_i), q = path(s),
/// qd = q'(s) sdot, qdd = q'(s) sddot + q''(s) sdot^2.
#include <span>
#include <vector>

#include <Eigen/Core>

#include "duet/trajectory/path_spline.hpp"
#include "duet/trajectory/tolerances.hpp"
#include "duet/trajectory/toppra.hpp"

namespace duet {

/// Outcome of Trajectory::assign and Trajectory::sampleAtRate.
enum class TrajectoryStatus {
  kOk,
  kNotRetimed,       ///< the ToppraResult is neither kOk nor kZeroLengthPath
  kPathMismatch,     ///< the path is invalid or its length differs from the result's last gridpoint
  kStorageTooSmall,  ///< sampleAtRate: outputs have fewer columns than sampleCount() or wrong row count
  kBadRate,          ///< sampleAtRate: rate is not finite and positive
};
/// Short name of a TrajectoryStatus.
const char* to_string(TrajectoryStatus s);

/// Default control rate of sampleAtRate (Hz).
inline constexpr double kDefaultControlRate = 1000.0;

/// A retimed path. Owns a copy of the path and of the grid (assign allocates unless capacities suffice);
/// sampling is allocation-free. Thread-safety: const methods are safe concurrently; assign is not.
class Trajectory {
 public:
  /// Copies path and the per-gridpoint arrays of result. result must come from retiming this path.
  [[nodiscard]] TrajectoryStatus assign(const PathSpline& path, const ToppraResult& result);

  /// Total time T (s); 0 for a zero-length path or an unassigned trajectory.
  [[nodiscard]] double duration() const { return t_.empty() ? 0.0 : t_.back(); }
  /// Joints n.
  [[nodiscard]] int dof() const { return path_.dof(); }
  /// True after a successful assign.
  [[nodiscard]] bool valid() const { return !t_.empty(); }
  /// The geometric path.
  [[nodiscard]] const PathSpline& path() const { return path_; }
  /// Gridpoint times (s), increasing, first 0, last duration().
  [[nodiscard]] std::span<const double> gridTimes() const { return t_; }

  /// Path parameter s(t) (t clamped to [0, T]). Allocation-free.
  [[nodiscard]] double s(double t) const;
  /// Path speed sdot(t) >= 0 (t clamped to [0, T]). Allocation-free.
  [[nodiscard]] double sdot(double t) const;
  /// s, sdot and sddot at t in one lookup.
  void pathState(double t, double& s, double& sdot, double& sddot) const;

  /// Joint positions (rad), velocities (rad/s), accelerations (rad/s^2) at t (clamped to [0, T]). Outputs must
  /// have size dof(). Allocation-free (binary search over the grid). Precondition: valid().
  void sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
              Eigen::Ref<Eigen::VectorXd> qdd) const;

  /// Samples at times k / rate_hz, k = 0, 1, ..., plus a last sample exactly at T (no duplicate if T is a
  /// multiple of the period): sampleCount(rate_hz) samples, saturated at INT_MAX (check before allocating).
  [[nodiscard]] int sampleCount(double rate_hz = kDefaultControlRate) const;
  /// Writes sampleCount(rate_hz) samples into caller storage: times[k], and column k of q, qd, qdd (each
  /// dof() x >= count). Allocation-free.
  [[nodiscard]] TrajectoryStatus sampleAtRate(std::span<double> times, Eigen::Ref<Eigen::MatrixXd> q,
                                              Eigen::Ref<Eigen::MatrixXd> qd, Eigen::Ref<Eigen::MatrixXd> qdd,
                                              double rate_hz = kDefaultControlRate) const;

  /// The uniform slow-down lambda = T / T_grid <= 1 that makes the duration land on the control grid:
  /// T_grid = (sampleCount(rate_hz) - 1) / rate_hz >= T. 1 for a zero-length trajectory or a bad rate.
  [[nodiscard]] double gridTimeScale(double rate_hz = kDefaultControlRate) const;
  /// Samples on the uniform grid t_k = k / rate_hz, k = 0 .. sampleCount(rate_hz) - 1, of the trajectory slowed
  /// uniformly by gridTimeScale(rate_hz) = lambda: q(lambda t_k), lambda qd(lambda t_k), lambda^2 qdd(lambda t_k).
  /// Every time step is exactly one period (a controller's clock), the last sample is the end at rest, and the
  /// limits still hold (the motion is only slower). Storage as sampleAtRate. Allocation-free.
  [[nodiscard]] TrajectoryStatus sampleOnGrid(std::span<double> times, Eigen::Ref<Eigen::MatrixXd> q,
                                              Eigen::Ref<Eigen::MatrixXd> qd, Eigen::Ref<Eigen::MatrixXd> qdd,
                                              double rate_hz = kDefaultControlRate) const;

 private:
  [[nodiscard]] int interval(double t) const;
  // The rate, the assignment and the storage of a sampling call (kOk when all fit).
  [[nodiscard]] TrajectoryStatus checkSampling(std::span<double> times, const Eigen::Ref<Eigen::MatrixXd>& q,
                                               const Eigen::Ref<Eigen::MatrixXd>& qd,
                                               const Eigen::Ref<Eigen::MatrixXd>& qdd, double rate_hz) const;
  PathSpline path_;
  std::vector<double> s_, sd_, u_, t_;
};

/// Which limit a sampled trajectory broke.
enum class LimitCheckStatus { kOk, kVelocityExceeded, kAccelerationExceeded, kNonFinite, kBadInput };
/// Short name of a LimitCheckStatus.
const char* to_string(LimitCheckStatus s);

/// Report of checkSampledLimits. The first violation in time order (then joint order) is reported.
struct LimitCheckReport {
  LimitCheckStatus status = LimitCheckStatus::kOk;
  int sample = -1;   ///< index of the first violating sample
  int joint = -1;    ///< its joint
  double time = 0.0;   ///< its time (s)
  double value = 0.0;  ///< the offending velocity or acceleration
  double limit = 0.0;  ///< the limit it exceeded (unscaled)
  double max_velocity_ratio = 0.0;      ///< max over samples and joints of |qd| / v_max
  double max_acceleration_ratio = 0.0;  ///< max over samples and joints of |qdd| / a_max
};

/// Checks samples (columns of qd and qdd, times[k]) against |qd_j| <= (1 + tol) v_j and |qdd_j| <= (1 + tol) a_j.
/// The default tol is documented in docs/trajectory.md ("Tolerances"). Allocation-free.
/// Thread-safety: pure function.
[[nodiscard]] LimitCheckReport checkSampledLimits(std::span<const double> times,
                                                  const Eigen::Ref<const Eigen::MatrixXd>& qd,
                                                  const Eigen::Ref<const Eigen::MatrixXd>& qdd,
                                                  const RetimingLimits& limits,
                                                  double tol = trajectory_tol::kDefaultLimitCheck);

}  // namespace duet
