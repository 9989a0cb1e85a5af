#pragma once
/// Named tolerances and caps of the trajectory module, in one place (see docs/trajectory.md, "Tolerances").

namespace duet::trajectory_tol {

/// Consecutive waypoints closer than this (Euclidean joint distance, rad) are duplicates and dropped.
inline constexpr double kDuplicateWaypoint = 1e-12;
/// A path whose total chord length is below this (rad) is a zero-length path.
inline constexpr double kZeroLength = 1e-12;
/// Cap on the squared path speed x = sdot^2 (path units^2/s^2) where no limit bounds it (q'(s) = q''(s) = 0).
inline constexpr double kMaxSquaredPathSpeed = 1e12;
/// Feasibility tolerance of the 2-variable LP, relative to (1 + |bound|) of each two-sided row.
inline constexpr double kLpFeasibility = 1e-10;
/// A row whose normal is shorter than this is treated as constant (0 * y in [lo, hi]).
inline constexpr double kLpTinyNormal = 1e-300;
/// A forward-pass step may violate a stage row by this much (relative) before the stage is called infeasible.
inline constexpr double kForwardSlack = 1e-7;
/// Default relative tolerance of checkSampledLimits. With the between-gridpoint guard on (default) the measured
/// excess at 1 kHz samples is < 1e-9 on the default grid and stays below 1e-3 on coarse (200-point) grids, where
/// the velocity check between gridpoints is sampled (tests/trajectory/test_trajectory.cpp measures both).
inline constexpr double kDefaultLimitCheck = 1e-3;

}  // namespace duet::trajectory_tol
