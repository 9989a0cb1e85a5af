#pragma once
/// From a planning query to an executable, verified trajectory (paper III-H): RRT-Connect on the manifold,
/// shortcutting with constraint-aware connections, discontinuity detection and correction (role swap, then
/// continuation), the executed path (executed_path.hpp) and its TOPP-RA retiming, samples on the control grid
/// each put exactly on the constraint, and the acceptance on those samples as exported (acceptance.hpp). Only
/// a trajectory that passes every check is returned as kVerified.
///
/// Thread-safety: one Pipeline per thread; the Problem (setup, world, system) is shared as const.
#include <memory>
#include <string>
#include <vector>

#include "duet/engine/acceptance.hpp"
#include "duet/engine/planner.hpp"
#include "duet/engine/executable_trajectory.hpp"
#include "duet/engine/executed_path.hpp"
#include "duet/engine/route_search.hpp"
#include "duet/engine/problem.hpp"
#include "duet/trajectory/toppra.hpp"
#include "duet/trajectory/trajectory.hpp"

namespace duet {

struct PipelineSettings {
  PlannerSettings planner;
  bool simplify = true;              ///< shortcutting on/off (the paper's ablation)
  /// Simplify by tightenPath (path_tightening.hpp: shortcuts, greedy reach, an elastic band of corners)
  /// instead of random shortcuts, within shortcut_time_limit (a wall-time budget: the one stage whose result
  /// depends on the machine's speed). It spends its whole budget (docs/engine.md, "Path tightening", has what it
  /// gains). Its edges are made at the planner's step; refine() then checks and repairs them at the fine step.
  bool tighten = false;
  /// Route search (route_search.hpp) on the planner's path before simplification: an informed lazy roadmap
  /// between its ends replaces it by a cheaper way around the obstacles, which shortcutting cannot reach.
  /// On by default where it pays (route_search_everywhere), the result the benchmarks report; its budget is
  /// `route.max_edge_checks`, its cap `route.time_limit`. Joint sampler only (ignored in Cartesian mode); its
  /// interpolation is the planner's.
  bool route_search = true;
  /// Route search also on systems where it was not measured to pay. Off: it runs only where the follower has
  /// the analytic arm-angle IK (the iiwa, routeSearchPays; docs/engine.md, "Route search", has the cost and the
  /// gain on each setup).
  bool route_search_everywhere = false;
  RouteSearchSettings route;  ///< its interpolation and cost are set from `planner` and `cost`
  /// Clearance (m) that post-processing keeps (route search, tightening, shortcuts, the segment check and its
  /// repairs): they validate on a copy of the collision world padded by this (Problem::route_system, or one the
  /// pipeline builds), so that their taut paths leave the acceptance its clearance plus the motion between
  /// samples (docs/engine.md, "Acceptance"). When the
  /// path's ends are closer than this to something, they validate on the problem's own world. 0: always the
  /// problem's own. Keep it above acceptance.clearance.
  double route_clearance = 0.002;
  /// The length that route search and shortcutting minimise (tightenPath always measures C-space). kArmAngle
  /// (iiwa followers only; others measure kCSpace) is Cohn et al.'s 8-D measure, the one IK-GCS optimises.
  PathCost cost = PathCost::kCSpace;
  int shortcut_attempts = 150;       ///< random shortcut attempts
  /// Shortcutting stops after this many attempts in a row found nothing shorter (the path is taut: the rest of
  /// the attempts would cost time for nothing); a work budget, so results do not depend on the machine.
  int shortcut_patience = 40;
  /// s, wall-time cap of shortcutting (and of tightening). The attempts are the budget: the cap only stops a
  /// run on a machine far slower than expected, and a run that hits it says so (PipelineResult::capped).
  double shortcut_time_limit = 2.0;
  double control_rate = kDefaultControlRate;  ///< Hz of the exported samples
  /// Hz: the acceptance always runs at least this finely, whatever the control rate: on the executable trajectory
  /// sampled at the smallest integer multiple of control_rate that reaches it (every exported sample is one of
  /// the verified ones, and the exported finite differences are averages of verified ones). A 100 Hz or a 1 Hz
  /// export is verified at 1 kHz, with the between-sample guarantee of the acceptance at that rate.
  double verify_rate = 1000.0;
  /// Largest number of samples a trajectory may have (600 000 = 10 min at 1 kHz, ~200 MB for 14 joints):
  /// a longer one (e.g. from absurdly small velocity limits) is refused with kRetimingFailed before any
  /// sample storage is allocated.
  int max_samples = 600000;
  /// The retimer. Its limits are scaled by 0.999: TOPP-RA meets them at its gridpoints, and the finite
  /// differences of the exported positions (the executed path resampled every 2 cm of chord) stay below 1 in
  /// most runs; the others are retimed slower by their measured excess (a slowdown retimes, samples and verifies
  /// again). docs/results.md has the factors compared.
  ToppraSettings toppra{.velocity_scale = 0.999, .acceleration_scale = 0.999};
  /// The final acceptance (acceptance.hpp), run on the samples exactly as exported: residual, position limits,
  /// finite-difference velocity and acceleration, per-sample steps, derivative consistency, and collision at
  /// every sample with the motion between samples covered. Its `clearance` (m, default 0: no contact anywhere
  /// along the executed motion, proven between the samples) is the distance every configuration of the motion
  /// keeps; the iiwa shelves' endpoints are 2.8 mm from the table, so more than that cannot be asked there.
  AcceptanceSettings acceptance;
  /// Resampling step (rad of path chord length) of the executed path (executed_path.hpp): the spline the retimer
  /// bounds runs through the projected motion at least this densely.
  double resample_step = 0.02;
  /// TOPP-RA gridpoints per knot of the executed path when toppra.num_gridpoints is 0 (automatic): TOPP-RA's
  /// guard slows the whole trajectory by the worst excess between two gridpoints, so the grid must resolve the
  /// executed path's curvature (at 8 the guard's slow-down stays within ~1 %).
  int gridpoints_per_knot = 8;
  /// When the sampled trajectory collides or passes a position limit (the spline cuts a corner or
  /// overshoots), the path is re-interpolated with half the step and retimed, up to this many times.
  int densify_retries = 3;
  /// Replans (with derived seeds, within the planner's time limit) after a trajectory failed the final check.
  int replans = 2;
  /// Segment check before retiming: every step of the processed path is walked again with the planner's
  /// joint step divided by this (1 = off). The planner validates states, not the motion between them; a
  /// step that grazes an obstacle between its two valid states is found here, before any retiming.
  int segment_check_subdivisions = 4;
  /// A blocked step is repaired by a fine walk between nearby states on either side of it (up to 6 steps
  /// apart), else by planning locally at the fine step between path states on either side of it (windows of
  /// 4, 16 and 64 states), each local plan within repair_iterations RRT-Connect iterations (the budget) and
  /// this wall time (s, the outer cap).
  double repair_time_limit = 1.0;
  int repair_iterations = 4000;

};

enum class PipelineStatus {
  kVerified,          ///< every sample passed every check
  kPlanningFailed,    ///< see plan.status
  kDiscontinuity,     ///< a C-space jump that correction could not remove (see message)
  kRetimingFailed,    ///< TOPP-RA failed (see message)
  kResidualViolated,  ///< a sample's residual above tolerance (follower re-solve failed)
  kLimitViolated,     ///< a position limit, a finite-difference velocity or acceleration, a step or the
                      ///< derivative consistency failed the acceptance (see acceptance, message)
  kCollision,         ///< a sample in collision, closer than the clearance, or not clear by enough to cover
                      ///< the motion to its neighbours (see acceptance, message)
};
const char* to_string(PipelineStatus s);

/// A trajectory sampled at the control rate: columns are samples; rows the full state [leader; follower].
struct SampledTrajectory {
  std::vector<double> time;
  Eigen::MatrixXd q, qd, qdd;
  [[nodiscard]] int size() const { return static_cast<int>(time.size()); }
};

struct PipelineTimes {
  double plan = 0, route = 0, simplify = 0, correct = 0, refine = 0, retime = 0, sample = 0, verify = 0, total = 0;  ///< s
};

struct PipelineResult {
  PipelineStatus status = PipelineStatus::kPlanningFailed;
  std::string message;
  PlanResult plan;                  ///< raw planner output (path, statistics)
  std::vector<VectorX> path;        ///< the processed path (full states) that was retimed
  SampledTrajectory trajectory;     ///< samples (positions with the follower re-solved)
  /// The trajectory the samples come from, to sample at any time (a controller's clock, another rate): its
  /// samples at trajectory.time are trajectory's, bit for bit. Empty unless the run got as far as sampling.
  ExecutableTrajectory executable;
  double duration = 0.0;            ///< s
  double raw_length = 0.0, length = 0.0;  ///< C-space lengths of the raw and processed paths
  double max_residual_position = 0.0, max_residual_rotation = 0.0;  ///< over all samples (m, rad)
  /// Over all samples, of the exported positions' finite differences (the acceptance's).
  double max_velocity_ratio = 0.0, max_acceleration_ratio = 0.0;
  int discontinuities_found = 0, discontinuities_fixed = 0;
  int shortcuts = 0;
  RouteSearchStats route;           ///< what route search did (status kNoBudget when it was off)
  bool route_padded = false;        ///< post-processing validated on the padded world (route_clearance)
  int replans = 0;                  ///< replans after failed final checks
  /// Why each replanned attempt failed, in order ("<status>: <message>"); size() == replans.
  std::vector<std::string> failed_attempts;
  int densify_retries = 0;          ///< re-interpolations done after a collision of the sampled trajectory
  int blocked_steps = 0;            ///< path steps whose fine segment check failed (see segment_check_subdivisions)
  int repairs = 0;                  ///< of those, steps replaced by a local plan
  int repairs_padded = 0;           ///< of those, made on the padded world (after route search there)
  int slowdowns = 0;                ///< retimings with scaled limits after a sampled limit excess
  double time_scale = 1.0;          ///< the uniform slow-down that put the end on the control grid (<= 1)
  /// Hz the acceptance ran at (a multiple of the control rate, >= verify_rate; 0 at rest). What it proved holds
  /// at every verify_rate sample; the exported samples are every (verify_rate / control_rate)-th of them.
  double verify_rate = 0.0;
  AcceptanceReport acceptance;      ///< the final acceptance at verify_rate (the last attempt's)
  ExecutedPathReport executed;      ///< the spline of the executed motion the retimer bounded
  /// A wall-clock cap (planner time limit, shortcut or repair caps) stopped a stage: the result then depends on
  /// the machine's speed. Names the stages.
  std::string capped;
  /// The last check failed where the spline left the path's states: a sample in collision or beyond a
  /// position limit (cured by re-interpolating the path denser, densify_retries).
  bool spline_deviation = false;
  PipelineTimes times;
};

/// Discontinuity detection: indices k such that the step path[k-1] -> path[k] breaks the continuity bound.
std::vector<int> findDiscontinuities(const BimanualSystem& sys, const std::vector<VectorX>& path,
                                     const InterpolationSettings& s);


class Pipeline {
 public:
  Pipeline(const Problem& problem, PipelineSettings settings = {});
  [[nodiscard]] const PipelineSettings& settings() const { return settings_; }
  PipelineSettings& settings() { return settings_; }

  [[nodiscard]] PipelineResult run(const Endpoint& start, const Endpoint& goal);
  /// One planning attempt and its post-processing.
  [[nodiscard]] PipelineResult runOnce(const Endpoint& start, const Endpoint& goal, std::uint64_t seed, double time_limit);
  /// The post-processing and retiming stages alone, on a given path of valid states.
  [[nodiscard]] PipelineResult process(std::vector<VectorX> path);
  /// The same with the stages' random choices (route search, shortcuts) seeded by `seed`.
  [[nodiscard]] PipelineResult process(std::vector<VectorX> path, std::uint64_t seed);

  /// Shortcutting (in place); returns the number of accepted shortcuts.
  int simplify(std::vector<VectorX>& path);
  /// Detects and corrects discontinuities (in place); false with a message when one cannot be fixed.
  bool correct(std::vector<VectorX>& path, PipelineResult& r);
  /// The segment check and local repair (PipelineSettings::segment_check_subdivisions); false with a
  /// message (status kCollision) when a blocked step could not be repaired.
  bool refine(std::vector<VectorX>& path, PipelineResult& r);
  /// Retimes, samples and verifies `path` into r.
  void retimeAndVerify(const std::vector<VectorX>& path, PipelineResult& r);

 private:
  [[nodiscard]] const BimanualSystem* dual() const;  // the second chart when the planner walks both
  // True when the padded world (route_clearance) exists and both ends of `path` keep its clearance.
  bool paddedEnds(const std::vector<VectorX>& path);
  // What a stage validates on: the padded world (route_sys_ must exist) or the problem's own, with the second
  // chart when the planner walks both and a workspace on that world.
  struct CheckWorld {
    const std::shared_ptr<const BimanualSystem>& sys;
    const BimanualSystem* swapped;
    SystemWorkspace& ws;
  };
  [[nodiscard]] CheckWorld checkWorld(bool padded);
  // The planner's interpolation in joint mode with its step divided by segment_check_subdivisions.
  [[nodiscard]] InterpolationSettings fineSettings() const;
  // True when every step first -> states[0] -> states[1] ... passes the fine segment check (on the padded
  // world when `padded`).
  bool stepsFree(const VectorX& first, const std::vector<VectorX>& states, bool padded);
  // Random shortcuts made with `is` (each also passing the fine segment check when `fine_check`), on the padded
  // world when `padded` (route_sys_ must exist); returns the accepted count.
  int shortcut(std::vector<VectorX>& path, const InterpolationSettings& is, bool fine_check, int attempts,
               double time_limit, bool padded);
  void retimeSlowerIfOverLimits(const PathSpline& executed, PipelineResult& r);
  // Repairs of a blocked step k-1 -> k (k moves to the last state of the replacement): a fine walk between
  // states on either side, on the padded world or on the problem's own one keeping min_distance (m, 0: none)
  // at its states; or a local RRT-Connect plan between states 4, 16 or 64 steps away.
  bool bridgeStep(std::vector<VectorX>& path, std::size_t& k, bool padded, double min_distance);
  // The fine walk a -> b on the padded or the problem's own world, reaching b with every state at least
  // min_distance (m, 0: no test) from everything; its states are appended to `states` when given.
  bool fineWalk(const VectorX& a, const VectorX& b, bool padded, double min_distance, std::vector<VectorX>* states);
  bool planAroundStep(std::vector<VectorX>& path, std::size_t& k, bool padded, std::string& last_failure);
  // Retimes the executed-path spline, samples it on the control grid, projects every sample and runs the
  // acceptance into r.
  void retimeSpline(const PathSpline& executed, PipelineResult& r);

  Problem problem_;
  std::shared_ptr<const BimanualSystem> swapped_;  // the same problem with the other arm leading
  PipelineSettings settings_;
  SystemWorkspace ws_;
  // Route search on the padded world (route_clearance): its system, its role swap and a workspace on it.
  std::shared_ptr<const BimanualSystem> route_sys_, route_swapped_;
  std::unique_ptr<SystemWorkspace> route_ws_;
  std::mt19937_64 rng_;
  ToppraWorkspace toppra_ws_;
  SampledTrajectory verified_;  // the acceptance's samples when they are finer than the exported ones
  TrajectoryVerifier verifier_;
  std::string capped_;  // stages of the current process() stopped by a wall-clock cap
  void noteCap(const char* stage);
};

}  // namespace duet
