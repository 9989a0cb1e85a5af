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
#include <vector>

#include <Eigen/Core>

#include "duet/engine/bimanual_system.hpp"
#include "duet/trajectory/path_spline.hpp"

namespace duet {

/// The current chart is left only when its correction exceeds this (rad, inf norm) and the other chart's is at
/// most a tenth of it: near an arm's singular set its re-solve amplifies the spline's deviation (or lands on the
/// mirrored branch); elsewhere both corrections are tiny and switching would only add their difference as noise.
/// Below it the other chart is not tried.
inline constexpr double kChartSwitchCorrection = 1e-4;

/// Which arm a projection re-solves.
enum class ProjectionChart {
  kFollower,  ///< the leader's joints are kept, the follower re-solved (sys's own chart)
  kLeader,    ///< the follower's joints are kept, the leader re-solved (the role-swapped chart)
};

/// Puts q, a point near the manifold in `sys`'s ordering, exactly on it, in place, by re-solving one arm with warm
/// IK seeded by q's own values of it: the arm of `chart` (in/out), or the other one (with `swapped` given; chart is
/// then updated) when the current chart's correction is above kChartSwitchCorrection and the other's at most a
/// tenth of it, or the current chart fails. A re-solve that moves q by more than `max_shift` (rad, inf norm) is a
/// branch change, not a correction, and is refused. With `singular_margin` > 0 the chart is also left where the
/// arm it re-solves is within that margin of its singular set (smallest singular value of its Jacobian, as
/// SystemSettings::singularity_margin) and the other arm is not: there the re-solve amplifies any deviation into
/// a non-smooth motion. False when both are refused (q unchanged). No allocation.
bool projectOnManifold(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                       SystemWorkspace& ws, ProjectionChart& chart, double max_shift = 0.02,
                       double singular_margin = 0.0);

/// Puts q on the manifold by re-solving the arm of `chart` (warm, seeded by q's own values), whatever the size of
/// the correction: along a segment of the executed path the chart is fixed, so that the projected motion is as
/// smooth as the path (a switch between two samples would add the two charts' difference as a step). Only where
/// that re-solve fails or moves q by more than `max_shift` (a branch change) is the other chart used (`chart`
/// updated). False when both fail (q unchanged). No allocation.
bool projectOnChart(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                    SystemWorkspace& ws, ProjectionChart& chart, double max_shift = 0.02);

/// q (in/out), projected on `chart` by projectOnManifold, refined to round-off: one Gauss-Newton step of the
/// re-solved arm (BimanualSystem::refineLift), so that nearby projections differ as smoothly as the constraint
/// does. No allocation.
void refineProjection(const BimanualSystem& sys, const BimanualSystem* swapped, ProjectionChart chart,
                      Eigen::Ref<Eigen::VectorXd> q, SystemWorkspace& ws);

/// The motion of a projected point: x, xd, xdd are a point near the manifold and its velocity and acceleration,
/// q = x projected with `chart` (projectOnManifold's result and chart, refined or not). Writes the velocity and
/// acceleration of the projected motion t -> P(x(t)) into qd and qdd: the kept arm's are xd's and xdd's, the
/// re-solved arm's those of its lift (BimanualSystem::liftMotion of the chart's system: the kept arm's spatial
/// twist and acceleration carried to the re-solved arm's tip, the spline's own motion of the re-solved arm in
/// its null space). So qd and qdd are the derivatives of the positions a caller gets at nearby times, not the
/// derivatives of the spline the points were projected from. False (qd, qdd unspecified) where the re-solved
/// arm is singular. No allocation.
bool projectMotion(const BimanualSystem& sys, const BimanualSystem* swapped, ProjectionChart chart,
                   const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& xd,
                   const Eigen::Ref<const Eigen::VectorXd>& xdd, const Eigen::Ref<const Eigen::VectorXd>& q,
                   Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd);

/// The singular margin of the charts along the executed path (m/rad mixed, as SystemSettings): twice the
/// planner's default state margin, so that no projected sample re-solves an arm closer than that to its
/// singular set while the other arm is regular.
inline constexpr double kExecutedSingularMargin = 0.01;

/// Largest correction (rad, inf norm) the projection of the executed spline may make at the midpoint between
/// two of its knots; above it the projected midpoint becomes a knot. The motion between knots is that
/// projection, so its difference from the spline the retimer bounds stays below this times about 8 / h^2 in
/// acceleration per unit path speed squared (h the knot spacing).
inline constexpr double kExecutedMidpointCorrection = 1e-7;
/// Rounds of midpoint insertion, and the knot spacing (rad) below which a segment is not split.
inline constexpr int kExecutedRefinementRounds = 8;
inline constexpr double kExecutedMinKnotSpacing = 1e-5;

/// Why buildExecutedPath failed.
enum class ExecutedPathFailure {
  kNone,
  kSpline,        ///< the waypoints do not make a spline, or the resampling step is not a finite value > 0
  kProjection,    ///< a sample could not be put on the constraint by either chart
  kBranchChange,  ///< a sample's projection moved more than max_shift from its predecessor's
};

/// Outcome of buildExecutedPath.
struct ExecutedPathReport {
  ExecutedPathFailure failure = ExecutedPathFailure::kNone;
  [[nodiscard]] bool ok() const { return failure == ExecutedPathFailure::kNone; }
  int samples = 0;              ///< projected points the spline runs through
  int leader_resolved = 0;      ///< of those, projected by re-solving the leader (the second chart)
  double max_correction = 0.0;  ///< rad, largest projection move from the planner-state spline
  int refined_knots = 0;        ///< projected midpoints added where the executed spline left the constraint
  /// The chart of each knot of the executed spline (the planner's states take their predecessor's): samples of
  /// the spline between knots k and k+1 are projected on charts[k], the chart their neighbours came from.
  std::vector<ProjectionChart> charts;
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
