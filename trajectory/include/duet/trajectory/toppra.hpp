#pragma once
/// Time-optimal path parameterization by reachability analysis (TOPP-RA):
/// H. Pham, Q.-C. Pham, "A New Approach to Time-Optimal Path Parameterization based on Reachability Analysis",
/// IEEE T-RO 34(3), 2018. Per-joint velocity and acceleration limits, in the variables x = sdot^2 and u = sddot
/// (u constant on each grid interval, x_{i+1} = x_i + 2 Delta u_i). A backward pass computes the controllable
/// sets K_i = [0, hi_i] with one 2-variable LP per stage (solveLp2), a forward pass picks the largest u_i that
/// keeps x_{i+1} in K_{i+1}. Starts and ends at rest. See docs/trajectory.md.
#include <span>
#include <utility>
#include <vector>

#include "duet/kinematics/types.hpp"
#include "duet/trajectory/path_spline.hpp"

namespace duet {

/// Symmetric per-joint limits |qd_j| <= velocity(j) (rad/s), |qdd_j| <= acceleration(j) (rad/s^2).
struct RetimingLimits {
  VectorX velocity;
  VectorX acceleration;
};

/// Where the stage constraints are imposed (paper, section VI "discretization").
enum class Discretization {
  kCollocation,    ///< acceleration limits at s_i with (u_i, x_i) only
  kInterpolation,  ///< also at s_{i+1} with (u_i, x_i + 2 Delta u_i): both one-sided accelerations at each
                   ///< gridpoint are within limits (default; the sampled trajectory then stays much closer)
};
/// Short name of a Discretization.
const char* to_string(Discretization d);

/// How the gridpoints are laid out (docs/trajectory.md, "Gridpoints").
enum class GridMode {
  /// Every knot of the path spline is a gridpoint; each segment between knots is split uniformly into
  /// ceil(h_k / Delta) intervals, Delta = L / (num_gridpoints - 1), so every interval is <= Delta and lies inside
  /// one cubic piece (default). Count: see ToppraSettings::num_gridpoints.
  kKnots,
  /// Exactly num_gridpoints points uniform in s; the gridpoint nearest to each interior knot is moved onto it
  /// (if two knots share a cell only the first one). Intervals can contain knots.
  kUniform,
};
/// Short name of a GridMode.
const char* to_string(GridMode g);

/// Settings of a retiming. Plain aggregate; copy freely.
struct ToppraSettings {
  /// Grid resolution B (>= 3), or 0 for automatic: B = clamp(kAutoPerSegment * segments + 1, kAutoMinGridpoints,
  /// kAutoMaxGridpoints). kUniform: exactly B gridpoints. kKnots: spacing <= L / (B - 1) with every knot on the
  /// grid, so B <= count <= B + knots - 1 for an explicit B; in automatic mode the fill spacing is widened where
  /// needed so that count <= max(kAutoMaxGridpoints, knots) (a path with more knots than that gets its knots only).
  /// Toppra::gridpointCount gives the exact count (reserve the workspace with it to retime without allocating).
  int num_gridpoints = 0;
  GridMode grid = GridMode::kKnots;
  Discretization discretization = Discretization::kInterpolation;
  /// Safety factors in (0, 1]: the retimer uses velocity_scale * v_max and acceleration_scale * a_max, leaving a
  /// margin for the small excess between gridpoints (docs/trajectory.md, "Tolerances").
  double velocity_scale = 1.0;
  double acceleration_scale = 1.0;
  /// Between gridpoints the spline's q' and q'' vary, so limits met at gridpoints can be exceeded in between.
  /// The velocity bound at each gridpoint already uses the largest |q'| over both adjacent intervals (exact with
  /// kKnots, so velocity holds between gridpoints by construction); the acceleration, a quadratic in s inside an
  /// interval, can still peak between its ends. When true, the retimer computes the worst ratio inside every
  /// interval (exactly with kKnots: the acceleration quadratic's vertex, the velocity at its roots) and slows the
  /// whole result uniformly by the factor that brings it back to 1.
  bool guard_between_gridpoints = true;
  /// With kInterpolation: one more LP row per joint and stage, the middle Bernstein coefficient of the interval's
  /// acceleration quadratic, |(alpha + 3/2 ds beta) u + (beta + beta') / 2 x| <= 1. With both ends' rows it puts
  /// the whole quadratic (its convex hull) within the limit, so on intervals inside one cubic (all of them with
  /// kKnots) the acceleration holds between gridpoints by construction, only where that bound is active, and the
  /// guard's uniform slow-down is left with rounding, the velocity's small excess (the curvature of v^2 / q'^2)
  /// and intervals that contain a knot (kUniform). False: the plain rows of the paper (the guard then pays for
  /// the bulge with the whole result).
  bool bound_acceleration_between_gridpoints = true;

  static constexpr int kAutoPerSegment = 8;
  static constexpr int kAutoMinGridpoints = 1001;
  static constexpr int kAutoMaxGridpoints = 4001;
};

/// Outcome of a retiming.
enum class ToppraStatus {
  kOk,                  ///< time-optimal (on the grid) rest-to-rest parameterization found
  kZeroLengthPath,      ///< the path has length 0: one gridpoint, duration 0 (Trajectory accepts it)
  kInvalidInput,        ///< see ToppraResult::reason
  kInfeasibleAtStage,   ///< an LP (backward) or the step (forward) at ToppraResult::stage had no solution
  kStalledAtStage,      ///< sdot = 0 at both ends of interval ToppraResult::stage (infinite time)
};
/// Short name of a ToppraStatus.
const char* to_string(ToppraStatus s);

/// Why an input was rejected (kInvalidInput).
enum class InvalidInputReason {
  kNone,
  kPathNotBuilt,       ///< the PathSpline is not valid (build failed or never called)
  kDimensionMismatch,  ///< limit vectors do not have path.dof() entries
  kNonFiniteLimit,     ///< a limit is NaN or infinite
  kNonPositiveLimit,   ///< a limit is <= 0
  kTooFewGridpoints,   ///< settings.num_gridpoints is 1, 2 or negative
  kBadSafetyFactor,    ///< a scale is not in (0, 1]
};
/// Short name of an InvalidInputReason.
const char* to_string(InvalidInputReason r);

/// Result of Toppra::retime. The spans view the workspace and stay valid until its next retime or reserve.
struct ToppraResult {
  ToppraStatus status = ToppraStatus::kInvalidInput;
  InvalidInputReason reason = InvalidInputReason::kNone;
  int stage = -1;            ///< gridpoint index of an infeasible/stalled stage, else -1
  int joint = -1;            ///< on kNonFiniteLimit / kNonPositiveLimit: the offending joint
  int num_gridpoints = 0;
  double duration = 0.0;     ///< seconds (kOk or kZeroLengthPath)
  double time_scale = 1.0;   ///< uniform slow-down applied by the guard (>= 1; 1 if none was needed)
  double guard_velocity_ratio = 1.0;      ///< worst |qd|/v_max found between gridpoints before the slow-down
  double guard_acceleration_ratio = 1.0;  ///< worst |qdd|/a_max found between gridpoints before the slow-down
  std::span<const double> s;      ///< gridpoints (path units)
  std::span<const double> sdot;   ///< path speed at each gridpoint (>= 0, 0 at both ends)
  std::span<const double> sddot;  ///< constant path acceleration on [s_i, s_{i+1}] (entry N-1 is 0)
  std::span<const double> time;   ///< time at each gridpoint (s), time[0] = 0
  std::span<const double> controllable_hi;  ///< backward-pass upper bound of K_i (x units); K_i = [0, hi_i]
};

/// Caller-owned scratch of a retiming; one per thread. A retiming with at most the reserved gridpoints and
/// joints does not allocate. Thread-safety: not shareable between concurrent retimings.
class ToppraWorkspace {
 public:
  /// Reserves for max_gridpoints gridpoints and kMaxDof joints (allocates).
  explicit ToppraWorkspace(int max_gridpoints = ToppraSettings::kAutoMaxGridpoints) { reserve(max_gridpoints); }
  /// Grows the reservation to max_gridpoints (allocates; never shrinks).
  void reserve(int max_gridpoints);
  /// Largest gridpoint count that retimes without allocating.
  [[nodiscard]] int capacity() const { return capacity_; }

 private:
  friend class Toppra;
  void resize(int gridpoints, int dof);
  int capacity_ = 0;
  std::vector<double> alpha_, beta_;  // gridpoints x kMaxDof (row per gridpoint, 0 past dof): q'/a, q''/a
  std::vector<double> s_, xv_, xm_, hi_, x_, u_, sdot_, t_;  // xm_: velocity bound at interval midpoints
  std::vector<double> rp_, rq_, rlo_, rhi_;  // LP rows of one stage (3 dof + 2 at most)
  std::vector<int> rid_;
};

/// The retimer: immutable limits and settings. Thread-safety: const, shareable; each thread its own workspace.
class Toppra {
 public:
  /// Stores limits and settings; they are validated by retime (which reports kInvalidInput), never thrown.
  Toppra(RetimingLimits limits, ToppraSettings settings = {}) : limits_(std::move(limits)), settings_(settings) {}

  /// Rest-to-rest time-optimal parameterization of path within the limits. Allocation-free when the gridpoint
  /// count is within ws.capacity(); never throws, never loops unboundedly (one LP per stage).
  [[nodiscard]] ToppraResult retime(const PathSpline& path, ToppraWorkspace& ws) const;

  /// Gridpoint count retime uses for path (positive length, valid settings): the grid rule of settings().grid
  /// applied to num_gridpoints or the automatic B. O(knots); allocation-free. Precondition: path.valid().
  [[nodiscard]] int gridpointCount(const PathSpline& path) const;

  [[nodiscard]] const RetimingLimits& limits() const { return limits_; }
  [[nodiscard]] const ToppraSettings& settings() const { return settings_; }

 private:
  RetimingLimits limits_;
  [[nodiscard]] int resolution(const PathSpline& path) const;  // B
  [[nodiscard]] double fillDensity(const PathSpline& path) const;  // kKnots: intervals per unit of s (1 / Delta)
  ToppraSettings settings_;
};

}  // namespace duet
