#pragma once
/// Named tolerances and caps of the trajectory module, in one place (see docs/trajectory.md, "Tolerances").

namespace duet::trajectory_tol {

/// Consecutive waypoints closer than this (Euclidean joint distance, rad) are duplicates and dropped.
inline constexpr double kDuplicateWaypoint = 1e-12;
/// A path whose total chord length is below this (rad) is a zero-length path.
inline constexpr double kZeroLength = 1e-12;
/// Cap on the squared path speed x = sdot^2 (path units^2/s^2) where no limit bounds it (q'(s) = q''(s) = 0).
inline constexpr double kMaxSquaredPathSpeed = 1e12;
/// Feasibility tolerance of the 2-variable LP, relative to |bound| + |p u| + |q x| of each row (no absolute floor:
/// x = sdot^2 scales with the limits squared, and an absolute floor made tiny limits infeasible).
inline constexpr double kLpFeasibility = 1e-10;
/// A row whose normal is shorter than this is treated as constant (0 * y in [lo, hi]).
inline constexpr double kLpTinyNormal = 1e-300;
/// A forward-pass step may violate a (normalized) stage row by this much, or step below x = 0 by this much relative
/// to x_i + hi_{i+1}, before the stage is called infeasible.
inline constexpr double kForwardSlack = 1e-7;
/// Default relative tolerance of checkSampledLimits. With the between-gridpoint guard on (default) the measured
/// excess at 1 kHz samples is < 1e-9 on the default grid and stays below 1e-3 on coarse (200-point) grids, where
/// the velocity check between gridpoints is sampled (tests/trajectory/test_trajectory.cpp measures both).
inline constexpr double kDefaultLimitCheck = 1e-3;
/// Relative excess of |qd| / v_max and |qdd| / a_max between gridpoints WITHOUT the guard's slow-down, on the
/// automatic knot grid (GridMode::kKnots), on sharp-corner 14-joint paths (measured worst 2.5e-3;
/// tests/trajectory/test_toppra_grid.cpp): velocity is bounded on every interval (ends, interior peaks, midpoint
/// row) up to the curvature of v^2 / q'^2; acceleration, a quadratic per interval, can bulge between its ends.
/// Paths whose consecutive segments differ 10^4 in length exceed it (several times a_max): only the guard holds.
inline constexpr double kUnguardedBetweenGridpoints = 5e-3;

}  // namespace duet::trajectory_tol
