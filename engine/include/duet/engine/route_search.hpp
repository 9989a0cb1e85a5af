#pragma once
/// Route search: a shorter way between the two ends of a planned path, found by an informed lazy roadmap on
/// the constraint manifold (beyond the paper).
///
/// RRT-Connect returns the first route it finds, and shortcutting or tightening only shortens a path within
/// its own way around the obstacles (its homotopy class). Route search looks for a better way: it samples
/// valid states in the prolate hyperspheroid of C-space whose foci are the path's ends (the informed set of
/// Gammell et al. 2014: every state of a path at most `informed_factor` times the straight distance long lies
/// in it), lifts each sampled leader configuration by the follower chart (warm from the sample's follower
/// part), joins every state to its k nearest under the cost metric, and finds the cheapest start–goal route
/// by lazy A* (Bohlin & Kavraki 2000): edges are checked only when they lie on the current best route, by the
/// planner's constraint-aware interpolation (interpolateDual), and refused edges are dropped until a route
/// holds. The found route replaces the path when it is cheaper under the cost.
///
/// Every state of the result was emitted by interpolateDual (valid on its chart, on the constraint manifold,
/// continuous with its predecessor); the first and last states are the input's, bitwise.
///
/// Thread-safety: a stateless function over const systems and the caller's workspace and RNG.
#include <chrono>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "duet/engine/bimanual_system.hpp"
#include "duet/engine/interpolation.hpp"

namespace duet {

/// What a path's length is measured in.
enum class PathCost {
  kCSpace,    ///< the full C-space: sum of 2-norms of consecutive wrapped differences (pathLength)
  kArmAngle,  ///< leader joints + the follower's arm angle psi (armAngleSpaceLength; Cohn et al.'s 8-D q-tilde).
              ///< Only for a follower with the analytic iiwa solver; others fall back to kCSpace.
};
const char* to_string(PathCost c);

class IiwaIkSolver;

/// Distances and lengths under a PathCost for one system (kArmAngle falls back to kCSpace where the follower
/// has no arm angle). Holds a reference to the system; cheap to copy.
class CostMeter {
 public:
  CostMeter(const BimanualSystem& sys, PathCost cost);
  /// The cost actually measured (after the fallback).
  [[nodiscard]] PathCost cost() const;
  /// Cost of the straight step a -> b: the 2-norm of the wrapped difference in the cost's coordinates.
  [[nodiscard]] double distance(const VectorX& a, const VectorX& b) const;
  /// Cost of path[first..last] (inclusive indices).
  [[nodiscard]] double length(const std::vector<VectorX>& path, std::size_t first, std::size_t last) const;
  [[nodiscard]] double length(const std::vector<VectorX>& path) const;

 private:
  const BimanualSystem* sys_;
  const IiwaIkSolver* iiwa_;  // null: C-space
};

/// True where route search was measured to pay for its time by default (PipelineSettings::route_search_everywhere):
/// the follower has the analytic iiwa solver, whose arm angle gives route search its 8-D chart.
bool routeSearchPays(const BimanualSystem& sys);

/// Length of `path` under `cost` (kArmAngle falls back to kCSpace where the follower has no arm angle).
double pathCost(const BimanualSystem& sys, const std::vector<VectorX>& path, PathCost cost);

/// Settings of searchRoute (documented in docs/engine.md, "Route search").
struct RouteSearchSettings {
  /// Edges: the planner's interpolation (joint mode; route search is not used in Cartesian mode).
  InterpolationSettings interpolation;
  /// The cost the route minimises and that decides whether it replaces the input.
  PathCost cost = PathCost::kCSpace;
  /// Valid states sampled per round (besides the two ends).
  int samples = 1000;
  /// Draws allowed per wanted sample before sampling stops short.
  int attempts_per_sample = 30;
  /// Neighbours per state in the roadmap (the graph joins each state to its k nearest under the cost).
  int neighbors = 14;
  /// Transverse diameter of the informed set, relative to the straight C-space distance of the ends (> 1).
  /// Capped at the input path's C-space length (no shorter route leaves that set).
  double informed_factor = 1.45;
  /// When a round's roadmap holds no route, the next round adds `samples` more states drawn from an informed
  /// set `growth` times larger (at most the input path's length), up to `rounds` rounds in all.
  int rounds = 3;
  double growth = 1.6;
  /// Wall-time cap (s): an outer limit only, the edge checks below are the budget (on a loaded machine a 1 s
  /// budget bound and the same seed gave different routes). <= 0 (or NaN) returns the path unchanged.
  double time_limit = 10.0;
  /// Edge checks allowed (each one an interpolateDual walk): a machine-independent effort cap.
  int max_edge_checks = 10000;
  /// The input path joins the roadmap as a state every this much cost (rad), joined by the stored stretches of
  /// the path: the search then always has a route (the input, relaxed at worst) and may mix it with samples.
  /// <= 0 leaves it out.
  double path_spacing = 0.1;
  /// Shorten the route found within its way around the obstacles (greedy corner shortcuts and an elastic
  /// band of corners in the cost's coordinates, as tightenPath does in C-space), within the same budgets.
  bool relax = true;
  /// Band: the first step is the whole way to the chord, halved on each refusal down to this.
  double min_relax_step = 1.0 / 16.0;
  /// Times every edge is split at its middle state when the band has settled.
  int max_subdivisions = 3;
  /// Deformation of the cheapest relaxed route (0 edge checks = none): runs of its corners shifted together by
  /// random vectors tapered to 0 at the run's ends, each kept when the run's edges hold and the cost drops (the
  /// band only pulls corners toward their chords; this lets a route slide along the obstacles it rests on).
  /// Runs have half-widths 1, 2, 4, ... up to deform_max_half_width corners; the shift is deform_scale times
  /// half the run's cost and halves whenever fewer than 1 in 10 of the last deform_patience tries were kept,
  /// down to deform_min_scale; at most deform_checks edge checks (within max_edge_checks).
  int deform_checks = 3000;
  double deform_scale = 0.5;
  double deform_min_scale = 0.002;
  int deform_max_half_width = 8;
  int deform_patience = 200;
  /// A change is kept only when it lowers the cost by more than this (rad).
  double min_gain = 1e-6;
  /// Routes relaxed in all: after the first, each next one is the cheapest route whose edges at the interior
  /// vertices of the routes found so far cost alternative_penalty times more (another way around, as far as
  /// the roadmap has one); the cheapest relaxed route is kept. Relaxation, not the roadmap's cost, tells the
  /// ways apart: the roadmap's routes zigzag between samples.
  int alternatives = 3;
  double alternative_penalty = 3.0;
  /// Valid states added to the roadmap before each alternative (from the last round's informed set).
  int alternative_samples = 0;
};

/// Why searchRoute returned.
enum class RouteSearchStatus {
  kImproved,      ///< a cheaper route was found; the path is replaced
  kNotShorter,    ///< a route was found but it is not cheaper than the input; the path is unchanged
  kNoRoute,       ///< the roadmap holds no valid route between the ends; the path is unchanged
  kTimeLimit,     ///< the budget ran out before a route held; the path is unchanged
  kEdgeLimit,     ///< max_edge_checks ran out before a route held; the path is unchanged
  kNoBudget,      ///< time_limit <= 0: the path is unchanged
  kTooShort,      ///< fewer than 2 states, or the ends coincide: the path is unchanged
  kInvalidInput,  ///< a state of the wrong size or non-finite, bad settings, or swapped not sys role-swapped
};
const char* to_string(RouteSearchStatus s);

/// What searchRoute did.
struct RouteSearchStats {
  RouteSearchStatus status = RouteSearchStatus::kTooShort;
  PathCost cost = PathCost::kCSpace;  ///< the cost actually used (after the fallback)
  double initial_cost = 0.0, cost_found = 0.0;  ///< of the input, and of the route found (0 when none)
  int samples = 0;                ///< valid states sampled into the roadmap (besides the ends and the path's)
  int path_vertices = 0;          ///< states of the input path in the roadmap (besides the ends)
  long attempts = 0;              ///< draws made
  long outside_limits = 0, lift_failures = 0, invalid = 0;  ///< draws refused: leader limits, chart, check()
  int edges = 0;                  ///< directed roadmap edges
  int edge_checks = 0, edges_refused = 0;
  int searches = 0;               ///< A* runs
  int rounds = 0;                 ///< sampling rounds made
  double factor = 0.0;            ///< informed-set diameter of the last round, relative to the straight distance
  int route_edges = 0;            ///< edges of the route found
  double cost_graph = 0.0;        ///< cost of the route as the roadmap found it, before relaxation
  int relax_shortcuts = 0, relax_moves = 0, subdivisions = 0;
  int deform_tried = 0, deform_moves = 0;  ///< deformations tried and kept
  int alternatives = 0, alternatives_kept = 0;  ///< further routes relaxed, and 1 when one of them won
  double time_sampling = 0.0, time_graph = 0.0, time_search = 0.0, time_relax = 0.0;  ///< s (search: A* + edge checks)
  InterpolationCounters interpolation;
};

/// Replaces `path` (a valid, continuous path from the planner or the pipeline, states in sys's ordering) by a
/// cheaper route between its first and last states when one is found (see the file comment). `swapped` is
/// makeRoleSwapped(sys) for dual-chart edges, or null. The result's continuous joints are unwrapped along it.
/// With the time budget not binding, the same inputs and RNG state give the same path.
RouteSearchStats searchRoute(const BimanualSystem& sys, const BimanualSystem* swapped, std::vector<VectorX>& path,
                             const RouteSearchSettings& s, SystemWorkspace& ws, std::mt19937_64& rng);

}  // namespace duet
