#pragma once
/// A C2 geometric path q(s) through joint-space waypoints: a natural cubic spline parameterized by cumulative
/// chord length s (rad of joint-space Euclidean distance). Built once (allocates), evaluated many times
/// allocation-free. See docs/trajectory.md for why natural end conditions and chord length.
#include <span>
#include <vector>

#include <Eigen/Core>

#include "duet/kinematics/types.hpp"

namespace duet {

/// Outcome of PathSpline::build.
enum class PathStatus {
  kOk,                 ///< A path of positive length.
  kZeroLength,         ///< Every waypoint equals the first: a valid constant path of length 0 (usable).
  kTooFewWaypoints,    ///< Fewer than 2 waypoints: a path needs a start and an end (not usable).
  kBadDimension,       ///< Zero joints or more than kMaxDof joints (not usable).
  kNonFiniteWaypoint,  ///< A waypoint has a NaN or infinite coordinate (not usable).
};
/// Short name of a PathStatus, for messages.
const char* to_string(PathStatus s);

/// Natural cubic spline through waypoints, parameterized by cumulative chord length, with duplicate consecutive
/// waypoints dropped. q''(0) = q''(L) = 0; the spline reproduces straight lines exactly.
/// Thread-safety: const methods are safe to call concurrently; build() must not race with anything.
class PathSpline {
 public:
  /// Builds from waypoints given as the columns of an n x N matrix (n joints, N waypoints). Allocates.
  /// On a not-usable status the spline is left empty (valid() is false).
  [[nodiscard]] PathStatus build(const Eigen::Ref<const Eigen::MatrixXd>& waypoints);

  /// True after a build that returned kOk or kZeroLength.
  [[nodiscard]] bool valid() const { return dof_ > 0; }
  /// Number of joints n (0 if not valid).
  [[nodiscard]] int dof() const { return dof_; }
  /// Total chord length L (rad); s ranges over [0, L].
  [[nodiscard]] double length() const { return knots_.empty() ? 0.0 : knots_.back(); }
  /// Path parameter of each kept waypoint (duplicates dropped), increasing, first 0, last length().
  [[nodiscard]] std::span<const double> knots() const { return knots_; }
  /// Number of waypoints dropped as duplicates by the last build.
  [[nodiscard]] int droppedWaypoints() const { return dropped_; }

  /// Index of the cubic segment containing s (clamped to [0, L]); binary search. Precondition: valid().
  [[nodiscard]] int findSegment(double s) const;
  /// Same, starting a linear walk from hint (fast for monotone sweeps). Precondition: valid().
  [[nodiscard]] int findSegment(double s, int hint) const;

  /// q(s), q'(s), q''(s) (rad, rad/rad, rad/rad^2); s is clamped to [0, L]. Outputs must have size dof().
  /// Allocation-free. Precondition: valid().
  void evaluate(double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                Eigen::Ref<Eigen::VectorXd> ddq) const;
  /// q(s) only. Output must have size dof(). Allocation-free. Precondition: valid().
  void position(double s, Eigen::Ref<Eigen::VectorXd> q) const;
  /// Low-level evaluation inside a given segment (from findSegment); any output pointer may be null; each
  /// non-null pointer addresses dof() doubles. Allocation-free; used by the retimer's sweeps.
  void evaluateInSegment(int segment, double s, double* q, double* dq, double* ddq) const;

 private:
  int dof_ = 0;
  int dropped_ = 0;
  std::vector<double> knots_;  // K knots
  // Per segment k (K-1 of them, at least 1): 4 blocks of dof_ doubles: a, b, c, d with
  // q(s) = a + b*t + c*t^2 + d*t^3, t = s - knots_[k].
  std::vector<double> coeffs_;
};

}  // namespace duet
