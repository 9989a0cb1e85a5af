#pragma once
/// Path tightening: makes a dense, valid, continuous path on the constraint manifold shorter while every
/// state stays exactly on it. Four stages, all within one budget:
///  0. random shortcuts between states of the dense path (as Pipeline::simplify): the planner's big detours
///     go first, cheaply;
///  1. greedy shortcutting on the dense path: from the current state, the farthest later state that one
///     constraint-aware edge (interpolateDual) reaches, found by exponential then binary search; the path
///     becomes a chain of corners joined by edges;
///  2. corner relaxation (an elastic band on the manifold, cf. Quinlan & Khatib 1993): each corner is moved
///     toward the nearest point of the chord between its neighbours (all joints; the corrected arm re-solved by
///     warm IK from the moved configuration), kept when both new edges reach and the length drops, with step
///     halving; when no corner moves, every edge is split at its middle state (free: its states are stored)
///     and the band relaxes again;
///  3. random shortcuts between corners (Geraerts & Overmars 2007, on the corner chain).
/// The result is the concatenation of the stored edges: dense (the interpolation's step), every state made
/// and checked by interpolateDual. Lengths are the paper's C-space lengths (pathLength).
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

/// Settings of tightenPath (documented in docs/engine.md, "Path tightening").
struct TighteningSettings {
  /// Edges: the pipeline's interpolation settings (mode: joint, or Cartesian for an orientation-constrained
  /// path; corner relaxation runs in joint mode only, since a moved corner would not keep the orientation).
  InterpolationSettings interpolation;
  /// Wall-time budget (s). <= 0 (or NaN) returns the path unchanged.
  double time_limit = 0.05;
  /// Absolute deadline (steady clock), checked with the time budget; the earlier one applies.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  /// Budget in interpolation steps (predictor-corrector steps, each an IK solve and a validity check): a
  /// machine-independent effort cap. With it binding before the time budget the result depends on the seed
  /// and the inputs only.
  std::uint64_t max_steps = std::numeric_limits<std::uint64_t>::max();
  /// Random shortcut attempts between states of the dense input before the greedy stage (stage 0): cheap
  /// removal of the planner's large detours, as Pipeline::simplify does.
  int dense_shortcuts = 150;
  /// Share of the time budget and of max_steps that stage 0 may use at most.
  double dense_share = 0.4;
  /// Stages on/off.
  bool greedy = true;
  bool relax = true;
  /// Greedy stage: the binary search stops when the bracket is below this fraction of the reach found
  /// (in states; at least 1). The relaxation moves the corner afterwards, so precision here is wasted time.
  double greedy_resolution = 0.25;
  /// Random corner-to-corner shortcut attempts after the band has settled (stage 3).
  int random_shortcuts = 20;
  /// Corner relaxation: the first step (fraction of the way to the chord), halved on each refusal down to
  /// min_relax_step; a corner whose step falls below it is settled until the next subdivision.
  double relax_step = 1.0;
  double min_relax_step = 1.0 / 16.0;
  /// Times every edge is split at its middle state when the band has settled.
  int max_subdivisions = 3;
  /// A change is kept only when it shortens the path by more than this (rad).
  double min_gain = 1e-6;
  /// Chart switches of one edge (interpolateDual).
  int max_switches = 4;
};

/// Why tightenPath returned.
enum class TighteningStatus {
  kConverged,     ///< no stage found anything more to shorten
  kTimeLimit,     ///< the time budget or the deadline ran out
  kStepLimit,     ///< max_steps ran out
  kNoBudget,      ///< time_limit <= 0 or the deadline already passed: the path is unchanged
  kTooShort,      ///< fewer than 3 states: nothing to tighten, the path is unchanged
  kInvalidInput,  ///< a state of the wrong size, or swapped not the role-swapped system of sys (lengths 0)
};
const char* to_string(TighteningStatus s);

/// What tightenPath did.
struct TighteningStats {
  TighteningStatus status = TighteningStatus::kConverged;
  double initial_length = 0.0, length = 0.0;  ///< pathLength before and after (rad)
  int corners = 0;          ///< corners of the final chain (start and goal included)
  int shortcuts = 0;        ///< greedy and random shortcuts kept
  int relaxations = 0;      ///< corner moves kept
  int removals = 0;         ///< corners removed (their neighbours joined by one edge)
  int subdivisions = 0;     ///< splitting rounds done
  int sweeps = 0;           ///< relaxation sweeps over all corners
  std::uint64_t edges = 0;  ///< edges attempted
  std::uint64_t steps = 0;  ///< interpolation steps spent
  double time = 0.0;        ///< s
};

/// Tightens `path` in place. Preconditions: `path` is a chain of valid states of `sys` (each valid on its
/// chart: sys, or `swapped` where the other arm drives), continuous on either chart
/// (continuousOnEitherChart under s.interpolation), continuous joints unwrapped along it, as the pipeline
/// hands it over. `swapped` is makeRoleSwapped(sys) for dual-chart edges (joint mode) or null.
///
/// Guarantees: the result has the same first and last state (bitwise); every state it adds was emitted by
/// interpolateDual (valid on its chart, residual at the corrector's tolerance, continuous with its predecessor);
/// its length never exceeds the input's; with the time budget not binding, the same inputs and RNG state give
/// the same path. On kNoBudget, kTooShort and kInvalidInput the path is unchanged.
TighteningStats tightenPath(const BimanualSystem& sys, const BimanualSystem* swapped, std::vector<VectorX>& path,
                            const TighteningSettings& s, SystemWorkspace& ws, std::mt19937_64& rng);

}  // namespace duet
