#pragma once
/// Constraint-aware interpolation (paper III-F): a predictor-corrector walk on the constraint manifold.
/// The predictor moves the leader (linearly in joints, or along an SE(3) interpolation of its tool pose in
/// Cartesian mode, so that an absolute tool orientation holds along the edge); the corrector is the follower's
/// IK warm-started from the previous step. Every step is validity-checked, and a step whose motion is out of
/// proportion to its leader step ends the edge (continuity bound): a C-space jump never becomes an edge.
///
/// Thread-safety: stateless functions over a const BimanualSystem and the caller's workspace.
#include <cstdint>

#include "duet/engine/bimanual_system.hpp"

namespace duet {

enum class PredictorMode { kJoint, kCartesian };
const char* to_string(PredictorMode m);

struct InterpolationSettings {
  PredictorMode mode = PredictorMode::kJoint;
  /// Largest leader joint change per step (rad, infinity norm) in joint mode; also the largest leader joint
  /// change accepted per step in Cartesian mode.
  double joint_step = 0.02;
  /// Largest tool translation (m) and rotation (rad) per step in Cartesian mode.
  double cartesian_step = 0.01;
  double cartesian_rotation_step = 0.03;
  /// Continuity bound of one step: |dq_F|_inf <= jump_ratio * |dq_L|_inf + jump_floor (rad). With the
  /// singularity margin in place, the follower-to-leader ratio of valid steps stays well below this
  /// (docs/engine.md gives the measured distribution).
  double jump_ratio = 5.0;
  double jump_floor = 0.01;
  /// An edge reaches its target when its last state equals the target state within this (rad, inf norm).
  double reach_tolerance = 1e-6;
};

/// Counters of interpolation work, accumulated (never reset by the interpolator).
struct InterpolationCounters {
  std::uint64_t steps = 0;           ///< predictor-corrector steps attempted
  std::uint64_t ik_calls = 0;
  std::uint64_t ik_failures = 0;     ///< follower (or leader) IK did not converge
  std::uint64_t ik_evaluations = 0;  ///< FK+Jacobian evaluations of the step correctors (numeric IK only)
  std::uint64_t limit_failures = 0;
  std::uint64_t singular_failures = 0;
  std::uint64_t collision_checks = 0;
  std::uint64_t collisions = 0;
  std::uint64_t jumps = 0;           ///< steps refused by the continuity bound
};

/// Outcome of one edge.
struct EdgeOutcome {
  int steps_valid = 0;        ///< states emitted (each one valid and continuous with its predecessor)
  bool reached = false;       ///< the last emitted state is the target state (same branch, within tolerance)
  StateStatus stop = StateStatus::kValid;  ///< why the edge stopped early (kValid when it was not stopped)
};

/// The number of steps of an edge in joint mode between leader configurations a and b.
int jointSteps(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& a_L, const Eigen::Ref<const VectorX>& b_L,
               const InterpolationSettings& s);

/// Walks from the valid state `from` toward the leader part of `to` (full state; its follower part is the
/// target for the reach test; `fraction` in (0,1] stops the predictor at that fraction of the way). Calls
/// emit(const VectorX& state) for each valid step (the last one may be the target) and returns why it stopped.
/// No allocation.
template <class Emit>
EdgeOutcome interpolate(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& from, const Eigen::Ref<const VectorX>& to,
                        double fraction, const InterpolationSettings& s, SystemWorkspace& ws,
                        InterpolationCounters& counters, Emit&& emit);

/// The same walk on both charts of the manifold: it starts on `sys`'s chart (its leader driving) and, when
/// a step is refused for a reason the other chart may not have — the follower near its singularity, moving
/// out of proportion to the leader (both are the chart's breakdown, not the manifold's), or its IK failing —
/// it continues from the last state on `swapped`'s chart (the other arm driving, the first one solved by
/// IK), and back, up to `max_switches` times. The target stays the same full state; with `fraction` < 1 the
/// walk heads for the point at that fraction of the full joint-space way. States are emitted in `sys`'s
/// ordering. Joint mode only: with `swapped` null or in Cartesian mode (whose predictor holds the leader's
/// absolute orientation) this is interpolate(). No allocation.
template <class Emit>
EdgeOutcome interpolateDual(const BimanualSystem& sys, const BimanualSystem* swapped, const Eigen::Ref<const VectorX>& from,
                            const Eigen::Ref<const VectorX>& to, double fraction, const InterpolationSettings& s,
                            SystemWorkspace& ws, InterpolationCounters& counters, Emit&& emit, int max_switches = 4);

/// Continuity of a step of a path made on either chart: some arm drove (its step within the driving bound
/// of the mode) and the other moved at most jump_ratio times as much plus jump_floor. A branch switch of
/// either arm breaks it. Used to find discontinuities in finished paths.
bool continuousOnEitherChart(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& prev,
                             const Eigen::Ref<const VectorX>& next, const InterpolationSettings& s);

/// One corrector step with its validity check: the state at leader configuration q_L after `prev`, the
/// follower solved by IK warm-started from the predicted follower `seed_F`. Writes the state into `out`.
/// Exposed for benchmarks.
StateStatus interpolationStep(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& prev,
                              const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                              const InterpolationSettings& s, SystemWorkspace& ws, InterpolationCounters& counters,
                              VectorX& out);

}  // namespace duet

#include "duet/engine/interpolation_impl.hpp"
