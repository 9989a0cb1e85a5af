#pragma once
/// Constrained bimanual RRT-Connect on the constraint manifold (paper III-D to III-G).
///
/// Every state in either tree is a chart state (residual at IK tolerance), valid (limits, singularity margin,
/// collision) and joined to its parent by a constraint-aware edge that passed the continuity bound. Every
/// intermediate state of an edge is inserted into the tree (densification, paper III-F).
///
/// Thread-safety: a planner instance owns its RNG, trees and workspace and is used by one thread at a time;
/// several planners may share one const BimanualSystem. The same seed and inputs give the same path.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "duet/engine/interpolation.hpp"
#include "duet/engine/kd_tree.hpp"

namespace duet {

enum class SamplerMode { kJoint, kCartesian };
const char* to_string(SamplerMode m);

/// An absolute orientation of the leader's tool in the world, held by every state (Cartesian mode).
struct OrientationConstraint {
  bool enabled = false;
  Eigen::Matrix3d R_WT = Eigen::Matrix3d::Identity();  ///< required world orientation of the leader tool
  bool free_yaw = false;                               ///< allow any rotation about world z on top of R_WT
  double tolerance = 1e-6;                             ///< rad, for checking given start/goal poses
  /// Angle (rad) between R and the constraint set.
  [[nodiscard]] double violation(const Eigen::Matrix3d& R) const;
};

/// A start or goal: a bimanual configuration (left/right, URDF order) or a world pose of the leader's tool.
struct Endpoint {
  enum class Kind { kConfiguration, kPose };
  Kind kind = Kind::kConfiguration;
  VectorX q_left, q_right;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  static Endpoint configuration(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right) {
    Endpoint e;
    e.kind = Kind::kConfiguration;
    e.q_left = q_left;
    e.q_right = q_right;
    return e;
  }
  static Endpoint pose(const Eigen::Isometry3d& X_WT) {
    Endpoint e;
    e.kind = Kind::kPose;
    e.X_WT = X_WT;
    return e;
  }
};

struct PlannerSettings {
  std::uint64_t seed = 1;
  double time_limit = 10.0;                 ///< s of wall time
  std::uint64_t max_iterations = 10000000;  ///< RRT-Connect iterations
  std::size_t max_nodes = 1500000;          ///< both trees together (~300 B per node: 1.5 M ~ 450 MB)
  std::size_t reserve_nodes = 20000;        ///< arena reservation per tree
  double range = 1.2;                       ///< rad: leader joint distance (2-norm) of one extend (joint mode)
  double cartesian_range = 0.3;             ///< m: leader tool distance of one extend (Cartesian mode)
  double goal_bias = 0.05;                  ///< probability of sampling a root of the other tree
  /// Use leader samples whose follower lift failed as extension directions (follower part uniform) instead
  /// of discarding them. The tree stays on the manifold either way.
  bool unlifted_samples = true;
  /// Joint mode: walk edges on both charts of the manifold (interpolateDual): where the follower nears its
  /// singular set the other arm drives, so the trees cross the follower's branch boundaries instead of
  /// stopping at them.
  bool dual_chart = true;
  /// Extend the smaller tree in each iteration (ties alternate), and connect the other one toward it. With
  /// plain alternation a tree whose root sits in a pocket (the shelves) stays small while the other one
  /// floods the free space with densified edges; balancing sends the samples to the trapped tree until it
  /// is out (docs/engine.md has the effect on the iiwa shelves).
  bool balance_trees = true;
  SamplerMode sampler = SamplerMode::kJoint;
  OrientationConstraint orientation;        ///< Cartesian mode only
  /// Workspace box of the Cartesian sampler (world frame); empty = the system's reachability box.
  Eigen::AlignedBox3d cartesian_box;
  InterpolationSettings interpolation;
  int max_preimages = 64;                   ///< N valid start/goal states generated from a pose (UR5: 8 x 8 branches)
  double preimage_distinct = 0.1;           ///< rad (inf norm): preimages closer than this are one state
  /// Root pose endpoints also at every 2 pi representative of each arm's tool-side long joint (the last
  /// revolute joint whose range exceeds 2 pi, e.g. the UR5's wrist 3) within its limits, not only at the
  /// IK's principal one: up to 4x the preimages (beyond max_preimages). The representatives are the same
  /// physical configuration, but on a closed chain with finite joint ranges they can lie in different
  /// connected components of the valid manifold (docs/engine.md, "Joint representatives"). No effect on
  /// systems without such joints (Gen3: continuous joints; iiwa: ranges below 2 pi) or on configurations.
  bool joint_representatives = true;
  /// Drop the start and goal states that lie in another connected component than every state of the other end
  /// (components.hpp: the closed chain's lift class, a proof, no search) and report kDisconnected when none
  /// is left, instead of searching until the time limit. Off only to check the proof against a search.
  bool component_check = true;
  const std::atomic<bool>* cancel = nullptr;  ///< set from another thread to stop
};

enum class PlanStatus {
  kSolved,
  kTimeout,
  kCancelled,
  kIterationLimit,
  kNodeLimit,
  kInvalidStart,     ///< a start configuration is invalid (see message)
  kInvalidGoal,
  kNoStartPreimage,  ///< a start pose has no valid bimanual preimage
  kNoGoalPreimage,
  kInvalidInput,     ///< settings or endpoints malformed (sizes, NaN, contradictory orientation)
  /// Proven infeasible before any search: no start state and goal state lie in one connected component of the
  /// closed chain's configurations (components.hpp); the message names the invariant and the joints.
  kDisconnected,
};
const char* to_string(PlanStatus s);

struct PlannerStats {
  std::uint64_t iterations = 0;
  std::uint64_t samples = 0;
  std::uint64_t sample_failures = 0;      ///< samples rejected (box, IK)
  std::uint64_t box_rejections = 0;       ///< leader samples outside the reachability box
  std::size_t start_tree = 0, goal_tree = 0;  ///< node counts
  std::size_t start_roots = 0, goal_roots = 0;
  /// Start and goal states dropped before the search because no state of the other end is in their component.
  std::size_t start_roots_dropped = 0, goal_roots_dropped = 0;
  std::uint64_t nn_queries = 0;
  InterpolationCounters interpolation;
  double time_total = 0.0, time_sampling = 0.0, time_nn = 0.0, time_extend = 0.0, time_connect = 0.0,
         time_endpoints = 0.0;  ///< s
};

struct PlanResult {
  PlanStatus status = PlanStatus::kInvalidInput;
  std::vector<VectorX> path;  ///< full states [leader; follower], start first
  PlannerStats stats;
  std::string message;        ///< detail for failures (which endpoint, why)
};

/// Builds the start or goal set of a system for an endpoint: the state itself (checked) or up to N distinct
/// valid states from the leader's IK preimages of the pose, each lifted by every follower IK branch.
struct EndpointSet {
  std::vector<VectorX> states;
  StateStatus failure = StateStatus::kValid;  ///< for a configuration: why it is invalid
  bool malformed = false;  ///< the endpoint itself is malformed (sizes, not a rigid pose, contradicts the orientation)
  std::string message;
};
EndpointSet makeEndpointSet(const BimanualSystem& sys, const Endpoint& e, const PlannerSettings& s, SystemWorkspace& ws);

/// The joints (indices into full states of `sys`) whose 2 pi representatives PlannerSettings::joint_representatives
/// adds: per arm, the last revolute joint whose range exceeds 2 pi; empty when neither arm has one.
std::vector<int> representativeJoints(const BimanualSystem& sys);

/// Appends to `states` their copies with any subset of `joints` shifted by 2 pi toward the other side of zero
/// (x - 2 pi for x > 0, else x + 2 pi), each kept when the shifted joints stay within their limits. The copies
/// are the same physical configurations (same validity); the original states keep their order at the front.
void addJointRepresentatives(const BimanualSystem& sys, const std::vector<int>& joints, std::vector<VectorX>& states);

/// Puts in front of `states` their copies with every bounded revolute joint whose range exceeds 2 pi read at
/// the representative (x + 2 pi k within its limits) nearest that joint in `reference` (a configuration at
/// the other end of the query), where that differs from the state. A configuration start fixes the readings
/// the motion starts from: a pose goal's preimages read near them are the ones a short motion can reach.
void alignJointRepresentatives(const BimanualSystem& sys, const VectorX& reference, std::vector<VectorX>& states);


class RrtConnectPlanner {
 public:
  explicit RrtConnectPlanner(std::shared_ptr<const BimanualSystem> system, PlannerSettings settings = {});
  [[nodiscard]] const PlannerSettings& settings() const { return settings_; }
  PlannerSettings& settings() { return settings_; }
  [[nodiscard]] const BimanualSystem& system() const { return *sys_; }

  /// Plans from start to goal. Resets the RNG from settings().seed, so the same call gives the same path.
  [[nodiscard]] PlanResult plan(const Endpoint& start, const Endpoint& goal);
  /// Plans between prepared endpoint sets.
  [[nodiscard]] PlanResult plan(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals);

 private:
  struct Tree {
    explicit Tree(const WeightedWrappedMetric& m) : kd(m) {}
    std::vector<VectorX> states;
    std::vector<std::int32_t> parent;
    std::vector<std::int32_t> root;  // index of the root each node descends from
    KdTree kd;
    void clear() {
      states.clear();
      parent.clear();
      root.clear();
      kd.clear();
    }
    std::int32_t add(const VectorX& q, std::int32_t par);
  };
  enum class Grow { kTrapped, kAdvanced, kReached };
  bool sample(VectorX& q, PlanResult& r);
  Grow grow(Tree& t, const VectorX& target, bool connect, PlanResult& r, std::int32_t& last);
  void extractPath(const Tree& a, std::int32_t ia, const Tree& b, std::int32_t ib, bool a_is_start, PlanResult& r) const;

  std::shared_ptr<const BimanualSystem> sys_;
  std::shared_ptr<const BimanualSystem> swapped_;  // the other chart (dual_chart)
  PlannerSettings settings_;
  std::mt19937_64 rng_;
  SystemWorkspace ws_;
  Tree trees_[2];
};

/// Makes continuous joints continuous along the path (removes 2 pi wraps between consecutive states, e.g.
/// where the two trees meet). The planner's paths are returned unwrapped.
void unwrapPath(const BimanualSystem& sys, std::vector<VectorX>& path);

/// Length of a path of full states in C-space: the sum of the 2-norms of consecutive wrapped differences
/// (unweighted), as in the paper's tables.
double pathLength(const BimanualSystem& sys, const std::vector<VectorX>& path);
/// The same over path[first..last] (inclusive indices).
double pathLength(const BimanualSystem& sys, const std::vector<VectorX>& path, std::size_t first, std::size_t last);
/// Unweighted C-space distance of two full states (2-norm of the wrapped difference).
double stateDistance(const BimanualSystem& sys, const VectorX& a, const VectorX& b);
/// Length of a path in the space of the leader joints and the follower's arm angle psi (Cohn et al.'s 8-D
/// q-tilde, the measure of IK-GCS and IK-PRM in the paper's Table I): the sum of the 2-norms of consecutive
/// differences, psi wrapped. Only for a follower with the analytic iiwa solver; -1 otherwise.
double armAngleSpaceLength(const BimanualSystem& sys, const std::vector<VectorX>& path);

}  // namespace duet
