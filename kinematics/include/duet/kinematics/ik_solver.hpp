#pragma once
/// The inverse-kinematics seam: a status enum, a caller-owned fixed-capacity solution set, a per-thread
/// workspace and the abstract IkSolver (virtual at this run-time seam only; the hot loops call a concrete
/// solver or go through one virtual call per solve). Design, conventions and singular sets: docs/ik.md.
#include <array>
#include <cstdint>
#include <memory>
#include <random>

#include "duet/kinematics/robot_model.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

/// Outcome of an IK solve.
enum class IkStatus {
  kSolved,         ///< q reproduces the target (solver tolerance) and is within the joint limits
  kUnreachable,    ///< the target is outside the workspace (of the requested branch, for analytic solvers)
  kJointLimits,    ///< geometric solutions exist but none within the joint limits
  kNotConverged,   ///< the numeric solver ran out of iterations / restarts
  kInvalidInput,   ///< non-finite target or seed, wrong seed size, or a non-rigid target rotation
};
const char* to_string(IkStatus s);

/// Largest number of solutions one IkSolutions holds.
inline constexpr int kMaxIkSolutions = 64;

/// A caller-owned, fixed-capacity set of IK solutions (no heap). Each entry carries the branch id of the
/// solver that produced it (analytic solvers: their branch bits; DLS: -1) and the redundancy parameter (iiwa
/// arm angle psi in rad; NaN where the solver has none). Not thread-safe (one per thread).
struct IkSolutions {
  std::array<VectorX, kMaxIkSolutions> q;
  std::array<int, kMaxIkSolutions> branch{};
  std::array<double, kMaxIkSolutions> psi{};
  int size = 0;
  /// Solvers stop adding at this many entries (1..kMaxIkSolutions).
  int limit = kMaxIkSolutions;

  void clear() { size = 0; }
  [[nodiscard]] bool full() const { return size >= limit || size >= kMaxIkSolutions; }
  /// Appends when not full; returns false when full.
  bool push(const Eigen::Ref<const VectorX>& qi, int branch_id, double psi_value);
};

/// Per-thread scratch of an IK solve: the random engine for cold restarts (seeded explicitly) and the
/// statistics of the last solve. Not thread-safe (one per thread); never shared.
struct IkWorkspace {
  explicit IkWorkspace(std::uint64_t seed = 0x5eedULL) : rng(seed) {}
  std::mt19937_64 rng;
  int iterations = 0;  ///< Newton iterations of the last solve (all restarts; 0 for analytic solvers)
  int restarts = 0;    ///< restarts of the last cold solve
};

/// An IK solver for one RobotModel. Immutable after construction; every const method is thread-safe when
/// each thread passes its own IkWorkspace.
///
/// Targets are the pose of the model's tip link in its base link frame (X_BT). Returned joint values are
/// within the position limits; continuous joints take the representative nearest the seed (no 2 pi jump).
class IkSolver {
 public:
  virtual ~IkSolver() = default;
  [[nodiscard]] virtual int dof() const = 0;
  [[nodiscard]] virtual const RobotModel& model() const = 0;
  /// A short name of the method ("dls", "ur5_analytic", "iiwa14_analytic").
  [[nodiscard]] virtual const char* method() const = 0;
  /// The solution nearest to / continuing from `seed` (size dof()). On kSolved q_out is the solution; on any
  /// other status its content is unspecified (numeric solvers leave their last iterate there).
  [[nodiscard]] virtual IkStatus solve(const Eigen::Isometry3d& X_BT_target, const Eigen::Ref<const VectorX>& seed,
                                       IkWorkspace& ws, VectorX& q_out) const = 0;
  /// Up to out.limit distinct solutions (analytic: every branch; redundant: a grid of the redundancy
  /// parameter; numeric: distinct solutions from diverse seeds). kSolved when out.size > 0.
  [[nodiscard]] virtual IkStatus solveAll(const Eigen::Isometry3d& X_BT_target, IkWorkspace& ws,
                                          IkSolutions& out) const = 0;
  /// True only when no configuration within the joint limits reaches the target: a closed-form necessary
  /// condition, far cheaper than a solve, so that a caller can skip a numeric solve that must fail. False
  /// means "may be reachable" (the default claims nothing). Implementations decide with a small slack on the
  /// reachable side, so a target on the boundary of the workspace (a singular configuration) is not claimed.
  [[nodiscard]] virtual bool outsideWorkspace(const Eigen::Isometry3d& X_BT_target) const {
    (void)X_BT_target;
    return false;
  }
};

/// True when every entry of the pose is finite and its rotation is orthonormal with det +1 to 1e-6.
bool isValidTarget(const Eigen::Isometry3d& X);

/// Moves every joint of q to the representative q[i] + 2 pi k nearest to reference[i] that lies within the
/// joint's limits (continuous joints: nearest to reference, unbounded; prismatic joints: unchanged). Returns
/// false when some bounded joint has no representative within its limits (tolerance `tol`; values within
/// tol of a limit are clamped onto it). Allocation-free.
bool nearestRepresentative(const RobotModel& model, const Eigen::Ref<const VectorX>& reference, VectorX& q,
                           double tol = 1e-9);

/// Like nearestRepresentative, but for bounded revolute joints picks the principal value in (-pi, pi] when it
/// is within limits (else the in-limit representative nearest 0), and leaves continuous joints in (-pi, pi].
bool principalRepresentative(const RobotModel& model, VectorX& q, double tol = 1e-9);

/// The angle wrapped to (-pi, pi].
double wrapToPi(double a);

}  // namespace duet
