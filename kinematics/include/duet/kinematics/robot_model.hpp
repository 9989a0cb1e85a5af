#pragma once
/// A serial-chain robot model (one arm) loaded from URDF: the chain from a base link to a tip link with fixed
/// joints folded, forward kinematics of any link and Jacobians. Immutable after loading; every const method
/// is thread-safe and allocation-free.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "duet/kinematics/error.hpp"
#include "duet/kinematics/geometry.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

enum class JointType { kRevolute, kContinuous, kPrismatic };
const char* to_string(JointType t);

/// One moving joint of the chain, in chain order (joint i moves with q[i]).
struct JointInfo {
  std::string name;
  JointType type = JointType::kRevolute;
  /// Pose of the joint frame at q = 0 in the output frame of the previous moving joint (or the base link for
  /// the first joint); the fixed joints in between are folded in.
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit axis in the joint frame
  double lower = 0.0;          ///< rad or m; -infinity for continuous joints
  double upper = 0.0;          ///< rad or m; +infinity for continuous joints
  double velocity = 0.0;       ///< rad/s or m/s, > 0
  double acceleration = 0.0;   ///< rad/s^2 or m/s^2; +infinity until set (URDF has no acceleration limits)
  double effort = 0.0;         ///< N m or N (informational)
};

/// A link rigidly attached to the output frame of one moving joint (or to the base when joint == -1).
struct LinkInfo {
  std::string name;
  int joint = -1;                                      ///< index of the moving joint that carries the link
  Eigen::Isometry3d X_JL = Eigen::Isometry3d::Identity();  ///< link frame in that joint's output frame
  std::vector<PlacedShape> collision;                  ///< URDF <collision> shapes, X_PS in the link frame
  bool on_chain = false;                               ///< on the base->tip path (else fixed off-chain link)
};

/// Which frame a Jacobian's twist is expressed in. Rows are [v; w].
enum class JacobianFrame {
  kSpatial,       ///< twist of the link in the base frame at the base origin (Murray-Li-Sastry spatial)
  kBody,          ///< twist in the link frame at the link origin
  kWorldAligned,  ///< base-frame axes, linear velocity of the link origin (hybrid; d p_BL / dt = J_v qdot)
};

class RobotModel {
 public:
  /// Loads the chain base_link -> tip_link of a URDF file. Mesh file names of <collision> elements are
  /// resolved relative to the URDF's directory (absolute paths and file:// also work; package:// does not).
  static Expected<RobotModel> fromUrdfFile(const std::string& path, const std::string& base_link,
                                           const std::string& tip_link);
  /// Same, from URDF text; `source_name` names it in errors and `base_dir` resolves relative mesh paths.
  static Expected<RobotModel> fromUrdfString(const std::string& xml, const std::string& base_link,
                                             const std::string& tip_link, const std::string& source_name,
                                             const std::string& base_dir);

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::string& baseLinkName() const { return links_.front().name; }
  [[nodiscard]] int dof() const { return static_cast<int>(joints_.size()); }
  [[nodiscard]] const std::vector<JointInfo>& joints() const { return joints_; }
  [[nodiscard]] const std::vector<LinkInfo>& links() const { return links_; }
  [[nodiscard]] int numLinks() const { return static_cast<int>(links_.size()); }
  /// Index of a link by name, or -1.
  [[nodiscard]] int linkIndex(std::string_view name) const;
  [[nodiscard]] int tipLink() const { return tip_link_; }

  [[nodiscard]] const VectorX& lowerLimits() const { return lower_; }
  [[nodiscard]] const VectorX& upperLimits() const { return upper_; }
  [[nodiscard]] const VectorX& velocityLimits() const { return velocity_; }
  [[nodiscard]] const VectorX& accelerationLimits() const { return acceleration_; }
  /// 1 for continuous joints (wrapped by metrics and unbounded), else 0.
  [[nodiscard]] const Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxDof, 1>& continuousMask() const { return continuous_; }
  /// Bounds for uniform sampling: the position limits, with [-pi, pi] for continuous joints.
  [[nodiscard]] const VectorX& samplingLower() const { return sampling_lower_; }
  [[nodiscard]] const VectorX& samplingUpper() const { return sampling_upper_; }
  /// True when every bounded joint is within [lower - tol, upper + tol] and every entry is finite.
  [[nodiscard]] bool withinLimits(const Eigen::Ref<const VectorX>& q, double tol = 0.0) const;

  /// Sets the acceleration limits (from the setup file). Throws std::invalid_argument on a wrong size or a
  /// non-positive / non-finite entry.
  void setAccelerationLimits(const Eigen::Ref<const VectorX>& a);

  /// Pose of the tip link in the base link frame. Precondition: q.size() == dof().
  [[nodiscard]] Eigen::Isometry3d forwardKinematics(const Eigen::Ref<const VectorX>& q) const;
  /// Pose of link `link` in the base link frame.
  [[nodiscard]] Eigen::Isometry3d forwardKinematics(const Eigen::Ref<const VectorX>& q, int link) const;
  /// Poses of all links (X_BL[i] for links()[i]) in one pass. X_BL must hold numLinks() entries.
  void forwardKinematicsAll(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d* X_BL) const;
  /// Jacobian of link `link` (default: the tip) in the requested frame; J is resized to 6 x dof() (inline
  /// storage, no allocation). Columns of joints that do not move the link are zero.
  void jacobian(const Eigen::Ref<const VectorX>& q, Matrix6X& J, JacobianFrame frame = JacobianFrame::kSpatial,
                int link = -1) const;
  /// The rotation of link `link` in the base frame as a unit quaternion that is continuous in the joint values
  /// read as real numbers (half-angle products along the chain): it covers forwardKinematics(q, link).linear()
  /// and changes sign under a 2 pi turn of any one revolute joint that moves the link. Along any continuous
  /// motion it is continuous, so its sign relative to another arm's is an invariant of a closed chain
  /// (engine/components.hpp).
  [[nodiscard]] Eigen::Quaterniond rotationLift(const Eigen::Ref<const VectorX>& q, int link) const;
  /// Tip pose and tip Jacobian from one pass (the IK inner loop uses this).
  void forwardKinematicsAndJacobian(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d& X_BT, Matrix6X& J,
                                    JacobianFrame frame) const;

 private:
  RobotModel() = default;
  void finalize();

  // The hot-path form of the chain, built by finalize() (docs/robots.md, "Forward kinematics and Jacobian").
  // Each moving joint is one step on the running frame (R, p): p += R t, then R = R F R_axis(q). The fixed
  // rotation F is stored by its structure, with entries within kSnap of 0 or +-1 taken as exact: a signed
  // permutation fused with the joint's z rotation (no multiplication for F), a rotation in one coordinate
  // plane (a unit column and a 2x2 block), or dense; joints about other axes and prismatic joints take the
  // general path. The translation keeps only its non-zero components.
  enum class RotKind : std::uint8_t {
    kIdentity,  // F = I (links only; joints use kPermZ with the identity permutation)
    kPerm,      // F a signed permutation (links)
    kPermZ,     // F a signed permutation, axis +z: one fused 2-column update
    kPlane,     // F a rotation in one coordinate plane (unit column k0 = +-e_j0), then the z update if a joint
    kDense,     // F dense, then the z update if a joint
    kGeneral,   // F dense, then the joint motion about / along any axis (prismatic too)
  };
  struct ChainStep {
    double t[3] = {0, 0, 0};  // translation, in the running frame
    std::uint8_t t_mask = 0;  // bit k: t[k] != 0
    RotKind kind = RotKind::kIdentity;
    std::uint8_t j0 = 0, k0 = 0;  // kPlane: F.col(k0) = F(j0, k0) e_j0
    std::uint8_t perm[3] = {0, 1, 2};  // kPerm / kPermZ: F.col(k) = sign[k] e_perm[k]
    double sign[3] = {1, 1, 1};
    double F[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // column-major, snapped
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    bool prismatic = false;
  };
  static ChainStep makeStep(const Eigen::Isometry3d& X, const Eigen::Vector3d* axis, bool prismatic);
  // Runs the chain to joint `last` (inclusive); after joint i, visit(i, R, p) sees its output frame.
  template <class Visit>
  void chain(const double* q, int last, double* R, double* p, Visit&& visit) const;
  // X = (R, p) * (the link's fixed transform).
  void linkPose(int link, const double* R, const double* p, Eigen::Isometry3d& X) const;
  void jacobianImpl(const Eigen::Ref<const VectorX>& q, int link, Eigen::Isometry3d& X_BL, Matrix6X& J,
                    JacobianFrame frame) const;

  std::string name_;
  std::vector<JointInfo> joints_;
  std::vector<LinkInfo> links_;  // links_[0] is the base link
  int tip_link_ = 0;
  VectorX lower_, upper_, velocity_, acceleration_, sampling_lower_, sampling_upper_;
  Eigen::Matrix<bool, Eigen::Dynamic, 1, 0, kMaxDof, 1> continuous_;
  // Hot-path copies of the joint and link data (contiguous, no strings).
  std::vector<ChainStep> steps_;       // one per moving joint
  std::vector<ChainStep> link_steps_;  // one per link
};

}  // namespace duet
