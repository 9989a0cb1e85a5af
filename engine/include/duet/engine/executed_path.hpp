#pragma once
/// The path a controller executes, as a spline the retimer can bound (paper III-H, retiming).
///
/// A spline through the planner's states interpolates all 2n joints independently; between its knots it leaves
/// the manifold, and the motion that is executed is its projection back onto the constraint. Near an arm's
/// singular set that projection moves much faster than the spline's own coordinate of that arm, so TOPP-RA on the
/// spline would bound a stand-in. buildExecutedPath resamples the spline densely, projects every sample onto
/// the manifold with the better-conditioned chart (projectOnManifold) and builds the spline of those projected
/// points: its derivatives are those of the executed motion within the resampling error, so the retimer bounds
/// the real joint velocities and accelerations, and sampling it needs only a tiny correction.
///
/// Thread-safety: stateless functions over const systems and the caller's workspace.
#include <string>

#include <Eigen/Core>

#include "duet/engine/bimanual_system.hpp"
#include "duet/trajectory/path_spline.hpp"

namespace duet {

/// Corrections up to this (rad, inf norm) are accepted from the first chart without trying the second: they are
/// far below anything the finite-difference checks can see at 1 kHz.
inline constexpr double kNegligibleCorrection = 1e-9;

/// Puts q, a point near the manifold in `sys`'s ordering, exactly on it, in place: the follower re-solved from
/// the leader (warm IK seeded by q's follower) or, with `swapped` given, the leader re-solved from the follower,
/// whichever moves q less (the leader only when it moves q less than half as much: the follower's chart is
/// preferred, so that a path off the singular sets keeps one chart). A re-solve that moves q by more than
/// `max_shift` (rad, inf norm) is a branch change, not a correction, and is refused. False when both are refused
/// (q unchanged). No allocation.
bool projectOnManifold(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                       SystemWorkspace& ws, double max_shift = 0.02);

/// Outcome of buildExecutedPath.
struct ExecutedPathReport {
  bool ok = false;
  int samples = 0;              ///< projected points the spline runs through
  int leader_resolved = 0;      ///< of those, projected by re-solving the leader (the second chart)
  double max_correction = 0.0;  ///< rad, largest projection move from the planner-state spline
  std::string message;          ///< why it failed
};

/// Builds `out`, the spline of the executed motion through the path states (columns of `waypoints`, each on the
/// manifold): the natural spline through them, sampled so that no two consecutive points are more than `step`
/// apart in its parameter (chord length, rad), every sample projected by projectOnManifold (the waypoints are
/// kept exactly). Fails (ok false, `out` invalid) when a sample cannot be projected, or when the projection
/// moves one sample more than `max_shift` away from where it moved the previous one (a branch change between
/// them, which the spline would turn into a jump). Allocates (the spline).
ExecutedPathReport buildExecutedPath(const BimanualSystem& sys, const BimanualSystem* swapped,
                                     const Eigen::Ref<const Eigen::MatrixXd>& waypoints, double step,
                                     SystemWorkspace& ws, PathSpline& out, double max_shift = 0.02);

}  // namespace duet
