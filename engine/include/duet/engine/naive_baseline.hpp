#pragma once
/// The reference paper's naive baseline (paper IV-B, "Kinova Gen3 and UR5 simulation experiments"): plan a
/// collision-free path for the leader arm alone, ignoring the relative-pose constraint, then compute the
/// follower by IK at every state of the densely interpolated leader path. It exists to be compared against
/// RrtConnectPlanner on the same queries (`duet bench platforms --baseline`).
///
/// 1. Leader planning: bidirectional RRT-Connect (extend / connect, OMPL-style: a motion is added only when it
///    is valid as a whole) in the leader's joint space, with the project's KdTree under the leader part of the
///    planner metric (unit weights, continuous joints wrapped). Validity: leader joint limits, the leader's
///    collisions with the scene and with itself (links and gripper). The follower, arm-arm contacts and the
///    held object are not looked at.
/// 2. Follower pass: the leader path is interpolated with the interpolation joint step (rad, infinity norm);
///    at each state the follower comes from its warm-started IK corrector (seeded with the previous follower
///    state) for the leader's tool pose times T. The pass fails at the first state where the IK fails or the
///    follower leaves its limits or the singularity margin (unreachable), where the step breaks the engine's
///    continuity bound (a jump, InterpolationSettings::jump_ratio / jump_floor), or where the full bimanual
///    state collides (follower, arm-arm, held object).
/// A solved result is a path of valid, continuous chart states that Pipeline::process can retime and verify.
///
/// Thread-safety: a planner instance owns its RNG, trees and workspace and is used by one thread at a time;
/// several instances may share one const BimanualSystem. The same seed and inputs give the same result.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "duet/engine/kd_tree.hpp"
#include "duet/engine/planner.hpp"

namespace duet {

/// Why the baseline stopped.
enum class BaselineStatus {
  kSolved,               ///< a full bimanual path from a start state to a goal state
  kTimeout,              ///< the time limit ran out (leader planning or follower pass)
  kCancelled,            ///< the cancellation flag was set
  kIterationLimit,       ///< leader RRT-Connect iteration limit
  kNodeLimit,            ///< leader RRT-Connect node limit (both trees)
  kInvalidStart,         ///< a start configuration is invalid (see message)
  kInvalidGoal,
  kNoStartPreimage,      ///< a start pose has no valid bimanual preimage
  kNoGoalPreimage,
  kInvalidInput,         ///< settings or endpoints malformed
  kFollowerJump,         ///< the follower's IK solution jumped between two adjacent path states
  kFollowerUnreachable,  ///< follower IK failed, or its solution is outside the limits or singularity margin
  kFollowerCollision,    ///< a bimanual state of the path collides (follower, arm-arm or held object)
  kGoalMismatch,         ///< the follower reached the goal's leader configuration on another branch than
                         ///< the goal configuration's (only for goals given as configurations)
};
const char* to_string(BaselineStatus s);

/// The failure class of a status as counted by the benchmarks: "jump", "unreachable", "collision",
/// "timeout" (also iteration/node limits and cancellation: the leader planner gave up), "branch"
/// (kGoalMismatch), "endpoint" (invalid or unreachable start/goal) or "" for kSolved.
const char* failureClass(BaselineStatus s);

/// Statistics of one baseline run, filled even on failure.
struct BaselineStats {
  std::uint64_t iterations = 0;        ///< leader RRT-Connect iterations
  std::uint64_t samples = 0;           ///< uniform leader samples
  std::size_t start_tree = 0, goal_tree = 0;    ///< leader tree node counts
  std::size_t start_roots = 0, goal_roots = 0;  ///< distinct leader configurations of the endpoint sets
  std::uint64_t nn_queries = 0;
  std::uint64_t leader_checks = 0;     ///< leader states validity-checked (limits + leader collisions)
  std::uint64_t leader_collisions = 0;
  std::size_t leader_path_states = 0;  ///< nodes of the leader path
  std::size_t dense_states = 0;        ///< states of the densely interpolated leader path
  int follower_attempts = 0;           ///< start follower configurations tried for the follower pass
  std::uint64_t follower_ik_calls = 0;
  double time_total = 0.0, time_endpoints = 0.0, time_leader = 0.0, time_follower = 0.0;  ///< s
};

/// Result of NaiveBaselinePlanner::plan.
struct BaselineResult {
  BaselineStatus status = BaselineStatus::kInvalidInput;
  /// On success: full states [leader; follower], start first, continuous joints unwrapped; consecutive states
  /// obey the continuity bound and every state passes BimanualSystem::check. Empty otherwise.
  std::vector<VectorX> path;
  /// The leader path (tree nodes, unwrapped) once the leader planning has succeeded, also on follower failures.
  std::vector<VectorX> leader_path;
  /// For follower failures: index into the dense leader path (0 = the start state) of the first failing state,
  /// -1 otherwise. With several start follower configurations tried, the attempt that got furthest.
  int failure_index = -1;
  /// For follower failures: the detailed cause at failure_index (kIkFailed, kJointLimits, kSingular, kJump,
  /// kCollision); kValid otherwise (also for kGoalMismatch).
  StateStatus failure_cause = StateStatus::kValid;
  BaselineStats stats;
  std::string message;  ///< detail for failures (which endpoint, where the follower failed)
};

/// The naive baseline planner (see the file comment). Uses from PlannerSettings: seed, time_limit,
/// max_iterations, max_nodes, reserve_nodes, range (leader joint 2-norm of one extend), goal_bias,
/// interpolation.joint_step / jump_ratio / jump_floor / reach_tolerance, max_preimages, preimage_distinct and
/// cancel. The sampler mode and the orientation constraint are ignored (the baseline plans in joint space and
/// does not know the constraint); given endpoints are still checked against the orientation constraint in
/// Cartesian mode, as for the planner.
class NaiveBaselinePlanner {
 public:
  /// Throws std::invalid_argument on a null system.
  explicit NaiveBaselinePlanner(std::shared_ptr<const BimanualSystem> system, PlannerSettings settings = {});
  [[nodiscard]] const PlannerSettings& settings() const { return settings_; }
  PlannerSettings& settings() { return settings_; }
  [[nodiscard]] const BimanualSystem& system() const { return *sys_; }

  /// Plans from start to goal (start/goal sets as for RrtConnectPlanner: a checked configuration, or up to N
  /// valid preimages of a leader tool pose). A goal pose accepts whatever follower configuration the pass
  /// arrives with; a goal configuration requires its own follower (else kGoalMismatch). Resets the RNG from
  /// settings().seed, so the same call gives the same result.
  [[nodiscard]] BaselineResult plan(const Endpoint& start, const Endpoint& goal);
  /// Plans between prepared sets of valid full states. With `any_goal_follower` false the path must end on
  /// one of the goal states (its follower within the reach tolerance); with true, any valid follower at the
  /// leader part of a goal state is accepted.
  [[nodiscard]] BaselineResult plan(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals,
                                    bool any_goal_follower);

  /// The follower pass alone on a given leader path (leader configurations, continuous joints unwrapped; the
  /// first one the leader part of a start state, the last one a goal's leader part up to 2 pi wraps): the path
  /// is densified and the follower lifted from every start state on its first configuration, with the result
  /// reported as by plan(). The leader path itself is not checked. Exposed for tests and tools; the time limit
  /// and cancel flag of settings() apply.
  [[nodiscard]] BaselineResult followLeaderPath(const std::vector<VectorX>& leader_path, const std::vector<VectorX>& starts,
                                                const std::vector<VectorX>& goals, bool any_goal_follower);

  /// True when the leader configuration q_L (leader dof) is within its limits and free of leader-scene and
  /// leader self collisions. The follower is not looked at. No allocation.
  [[nodiscard]] bool leaderValid(const Eigen::Ref<const VectorX>& q_L);

 private:
  struct Tree {
    explicit Tree(const WeightedWrappedMetric& m) : kd(m) {}
    std::vector<VectorX> states;  // leader configurations
    std::vector<std::int32_t> parent;
    KdTree kd;
    std::int32_t add(const VectorX& q, std::int32_t par);
    void clear();
  };
  enum class Grow { kTrapped, kAdvanced, kReached };
  bool motionValid(const VectorX& a, const VectorX& b, BaselineResult& r);
  Grow grow(Tree& t, const VectorX& target, bool connect, BaselineResult& r, std::int32_t& last);
  void followLeaderPath(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals, bool any_goal_follower,
                        BaselineResult& r);
  // The follower pass from one start state along the dense leader path; fills r on failure, path on success.
  BaselineStatus followerPass(const std::vector<VectorX>& dense, const VectorX& start, const std::vector<VectorX>& goals,
                              bool any_goal_follower, BaselineResult& r, std::vector<VectorX>& path, int& fail_index,
                              StateStatus& fail_cause);

  std::shared_ptr<const BimanualSystem> sys_;
  PlannerSettings settings_;
  WeightedWrappedMetric leader_metric_;
  std::mt19937_64 rng_;
  SystemWorkspace ws_;
  std::vector<std::uint32_t> leader_pairs_;  // candidate body pairs of the leader alone (scene, self)
  VectorX follower_fill_;                    // follower configuration used for the leader-only pose update
  Tree trees_[2];
  std::chrono::steady_clock::time_point deadline_{};
};

}  // namespace duet
