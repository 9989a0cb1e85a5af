#pragma once
/// A plain FCL implementation of the same collision world, for cross-checking CollisionWorld and for the
/// benchmark baseline: every shape becomes an fcl::CollisionObjectd (hulls as fcl::Convexd of the same qhull
/// hull), link poses come from one forwardKinematics call per link (not the world's FK pass), and the
/// allowed-collision matrix is read body pair by body pair from CollisionWorld::isAllowed (not the candidate list).
/// FCL stays a private dependency (pimpl). Not a hot path: FCL allocates inside its narrow phase.
/// Thread-safety: an instance holds mutable FCL objects; use one per thread.
#include <memory>
#include <utility>
#include <vector>

#include "duet/collision/collision_world.hpp"

namespace duet {

class FclReferenceChecker {
 public:
  /// `world` must outlive the checker.
  explicit FclReferenceChecker(const CollisionWorld& world);
  ~FclReferenceChecker();
  FclReferenceChecker(FclReferenceChecker&&) noexcept;
  FclReferenceChecker& operator=(FclReferenceChecker&&) noexcept;

  /// Every colliding body pair (i < j, body indices of the world) over all shape pairs of bodies that are not
  /// allowed to touch: no pre-tests, no early exit. Padding must be 0 (FCL's boolean test has none).
  [[nodiscard]] std::vector<std::pair<int, int>> collidingBodies(const Eigen::Ref<const VectorX>& q_left,
                                                                 const Eigen::Ref<const VectorX>& q_right);
  /// The baseline a plain FCL user would write: loop over the world's candidate pairs, FCL AABB pre-test, then
  /// fcl::collide, first contact exits. True when collision-free.
  [[nodiscard]] bool isValidBaseline(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right);
  /// Smallest distance over candidate pairs of the given classes computed with FCL triangle-mesh distance
  /// (hulls and boxes as OBBRSS triangle BVHs, exact on triangles); pairs with a sphere or cylinder use FCL's
  /// primitive distance (libccd). Returns 0 when a pair collides.
  [[nodiscard]] double meshDistance(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                                    PairClassMask classes = kAllPairClasses);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace duet
