#pragma once
/// The collision world of a bimanual setup: both arms' link geometry (URDF collision shapes, meshes as exact
/// convex hulls), both grippers (on their ee links), an optional held object (on the left tool frame) and the
/// static obstacles of a scene, with the allowed-collision matrix resolved to a flat list of candidate shape
/// pairs at build time. Queries: isValid (early exit), check (names the colliding pairs), minimumDistance.
///
/// The narrow phase is the module's own: exact closed forms for sphere-sphere, sphere-box and
/// sphere-cylinder, and a boolean / distance GJK on the convex cores otherwise (exact on polytopes: boxes and
/// hulls). A bounding-sphere (moving vs moving) or sphere-vs-box (moving vs static) pre-test runs first.
/// FCL is used only by FclReferenceChecker (fcl_reference.hpp) to cross-check. Design: docs/collision.md.
///
/// Thread-safety: a CollisionWorld is immutable after create() and shared as const across threads; each thread
/// owns its CollisionContext.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "duet/collision/scene.hpp"
#include "duet/kinematics/error.hpp"
#include "duet/kinematics/setup.hpp"

namespace duet {

/// Which kind of body pair a candidate pair belongs to (bit flags for PairClassMask).
enum class PairClass : std::uint8_t {
  kScene = 1,    ///< an arm link, gripper or the held object vs a scene obstacle
  kArmArm = 2,   ///< a left body (link or gripper) vs a right body
  kObject = 4,   ///< the held object vs an arm link
  kSelf = 8,     ///< two bodies of the same arm (links, gripper)
};
const char* to_string(PairClass c);
/// A set of PairClass bits.
using PairClassMask = std::uint8_t;
inline constexpr PairClassMask kAllPairClasses = 1 | 2 | 4 | 8;
inline constexpr PairClassMask mask(PairClass c) { return static_cast<PairClassMask>(c); }

/// Build options of a CollisionWorld.
struct CollisionWorldOptions {
  /// Name of a setup transform whose held_object is attached to the left tool frame ("" = no object).
  std::string held_transform;
  /// Safety distance in m (>= 0): two shapes closer than this count as colliding in isValid / check.
  double padding = 0.0;
  /// Number of seeded random states (uniform in the sampling limits) used at build time to order the candidate
  /// pairs by how often they collide, so that isValid exits early; 0 keeps the static order (scene, arm-arm,
  /// object, self). The order never changes a result, only the time to reach it.
  int ordering_samples = 2000;
  /// Seed of those samples (deterministic build).
  std::uint64_t ordering_seed = 20240611;
};

/// Kind of a collision body (a named group of shapes that moves as one).
enum class BodyKind : std::uint8_t { kLink, kGripper, kObject, kObstacle };
const char* to_string(BodyKind k);

/// A named body: "left/<link>", "right/<link>", "left/gripper", "right/gripper", "object", "scene/<name>".
struct CollisionBody {
  std::string name;
  BodyKind kind = BodyKind::kLink;
  int arm = -1;    ///< 0 left, 1 right, -1 for the object and obstacles
  int link = -1;   ///< link index in the arm's model (the ee link for a gripper, left ee link for the object)
  int joint = -1;  ///< moving joint carrying the body (-1: the base, welded to the world)
  Eigen::Vector3d bound_center = Eigen::Vector3d::Zero();  ///< sphere enclosing all its shapes, parent frame
  double bound_radius = 0.0;                               ///< (m)
};

/// One convex shape of the world, in its parent frame. Cores: a sphere is its centre point plus `margin`.
struct CollisionShape {
  enum class Kind : std::uint8_t { kSphere, kBox, kCylinder, kHull };
  Kind kind = Kind::kSphere;
  int body = -1;                 ///< index into CollisionWorld::bodies()
  std::string name;              ///< the PlacedShape name (may be empty)
  int arm = -1;                  ///< parent frame: link `link` of arm `arm`, or the world when arm == -1
  int link = -1;
  Eigen::Isometry3d X_PS = Eigen::Isometry3d::Identity();  ///< shape in parent frame (world for obstacles)
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  ///< box: half edge lengths
  double radius = 0.0;           ///< sphere, cylinder (m)
  double half_length = 0.0;      ///< cylinder: half length along its z (m)
  int hull_begin = 0;            ///< hull: range in CollisionWorld::hullVertices() / hullTriangles()
  int hull_count = 0;
  int tri_begin = 0;
  int tri_count = 0;
  Eigen::Vector3d bound_center = Eigen::Vector3d::Zero();  ///< bounding sphere centre in the shape frame
  double bound_radius = 0.0;                               ///< bounding sphere radius (m)
  Eigen::Vector3d box_center = Eigen::Vector3d::Zero();    ///< local bounding box (shape frame): centre
  Eigen::Vector3d box_half = Eigen::Vector3d::Zero();      ///< and half extents
};

/// A shape pair that isValid tests (the allowed-collision matrix already applied). `b` may be static.
struct CandidatePair {
  std::uint16_t a = 0;
  std::uint16_t b = 0;
  PairClass cls = PairClass::kScene;
  std::uint8_t narrow = 0;      ///< narrow-phase kernel (internal)
  bool b_static = false;        ///< b is an obstacle: pre-test a's bounding sphere against b's box
  bool swapped = false;         ///< kernel arguments are (b, a)
  double reach2 = 0.0;          ///< squared pre-test threshold (internal)
};

/// A body pair that isValid tests: its bounding-sphere pre-test guards the range [begin, end) of
/// candidatePairs() (all shape pairs of the two bodies). `b` may be an obstacle (a single shape).
struct CandidateBodyPair {
  std::uint16_t a = 0;
  std::uint16_t b = 0;
  PairClass cls = PairClass::kScene;
  bool b_static = false;
  std::uint32_t begin = 0;
  std::uint32_t end = 0;
  double reach2 = 0.0;  ///< squared pre-test threshold (internal)
};

/// One colliding (or closest) body pair, named.
struct BodyPairReport {
  std::string first;   ///< body name, e.g. "right/iiwa_link_5"
  std::string second;  ///< e.g. "scene/shelf_1"
  std::string first_shape;
  std::string second_shape;
  PairClass cls = PairClass::kScene;
};

/// Result of CollisionWorld::check.
struct CollisionReport {
  bool in_collision = false;
  std::vector<BodyPairReport> pairs;  ///< the first colliding pair, or all of them (ReportMode::kAll)
};

enum class ReportMode { kFirst, kAll };

/// What one isValid call did (CollisionWorld::isValidCounted): the work left after each stage of pre-tests.
struct CheckCounts {
  int body_pretests = 0;   ///< exact body-pair pre-tests run (bounding spheres / sphere vs obstacle box)
  int body_passed = 0;     ///< body pairs that passed them (their shape pairs were looked at)
  int shape_pretests = 0;  ///< shape-pair pre-tests run
  int narrow_tests = 0;    ///< narrow-phase kernels run (closed forms and GJK)
  int gjk_tests = 0;       ///< of which GJK
  int bvh_nodes = 0;       ///< obstacle-hierarchy nodes visited (the cheap broad phase before the body pre-tests)
  int bodies_posed = 0;    ///< moving bodies whose shapes were posed (isValid poses lazily)
  void add(const CheckCounts& o) {
    body_pretests += o.body_pretests;
    body_passed += o.body_passed;
    shape_pretests += o.shape_pretests;
    narrow_tests += o.narrow_tests;
    gjk_tests += o.gjk_tests;
    bvh_nodes += o.bvh_nodes;
    bodies_posed += o.bodies_posed;
  }
};

/// Result of CollisionWorld::minimumDistance.
struct DistanceReport {
  double distance = 0.0;  ///< smallest distance over the pairs of the mask (m); 0 when a pair penetrates
  BodyPairReport pair;    ///< the pair that realises it
  bool valid = false;     ///< false when the mask selects no pair
};

class CollisionWorld;

/// Per-thread scratch of the queries: link poses, world poses of every shape. Bound to one world by address:
/// make contexts after the world has reached its final place (do not move the world afterwards).
/// Thread-safety: one context per thread; not shareable.
class CollisionContext {
 public:
  explicit CollisionContext(const CollisionWorld& world);

 private:
  friend class CollisionWorld;
  struct ShapePose {
    Eigen::Matrix3d R;   // R_WS
    Eigen::Vector3d p;   // p_WS
    Eigen::Vector3d c;   // bounding-sphere centre in world
  };
  [[maybe_unused]] const CollisionWorld* world_ = nullptr;  // read only by the assert of the world it came from
  std::vector<Eigen::Isometry3d> X_BL_[2];
  std::vector<ShapePose> poses_;
  std::vector<Eigen::Vector3d> body_c_;  // world centre of every body's bounding sphere
  std::uint32_t last_hit_ = 0;  // body pair that collided last: tested first (move-to-front of one)
  // isValid poses shapes lazily, body by body: body b's shapes are posed when posed_[b] == epoch_.
  // all_posed_: every shape is posed (updatePoses and the queries built on it).
  std::vector<std::uint32_t> posed_;
  std::uint32_t epoch_ = 0;
  bool all_posed_ = true;
};

class CollisionWorld {
 public:
  /// Builds the world. Mesh files are loaded and replaced by their convex hulls. Errors (LoadError): a mesh that
  /// cannot be loaded or hulled (naming the mesh file), an unknown body name in setup.allowed_collisions (naming
  /// the setup file, "allowed_collisions[i][j]" and the value), an unknown options.held_transform. Throws
  /// std::invalid_argument on a negative or non-finite padding. More than 65535 shapes is an error.
  static Expected<CollisionWorld> create(const BimanualSetup& setup, const Scene& scene,
                                         const CollisionWorldOptions& options = {});

  /// True when no candidate pair is closer than the padding. Exits at the first contact. Preconditions:
  /// q_left/q_right sizes equal the arms' dof; ctx made from this world. No heap allocation.
  [[nodiscard]] bool isValid(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                             CollisionContext& ctx) const;
  /// isValid, counting the work done in `counts` (added to it). Same result, same order, a little slower.
  [[nodiscard]] bool isValidCounted(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                                    CollisionContext& ctx, CheckCounts& counts) const;
  /// True when no pair with an obstacle is closer than `scene_distance` and no other candidate pair closer than
  /// `moving_distance` (m, >= 0; used instead of the world's padding), with the same pre-tests and kernels as
  /// isValid: one world answers clearance questions at any distance (the acceptance of a trajectory). Scans the
  /// pairs in their stored order. No heap allocation.
  [[nodiscard]] bool isClear(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                             CollisionContext& ctx, double moving_distance, double scene_distance) const;
  /// isClear on the poses already in ctx (from updatePoses, isClear, check or minimumDistance; isValid poses
  /// only the bodies it needs). No heap allocation.
  [[nodiscard]] bool isClearAt(const CollisionContext& ctx, double moving_distance, double scene_distance) const;
  /// Same test, naming the colliding body pairs in `report` (the first found, or all). Allocates (names).
  void check(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right, CollisionContext& ctx,
             CollisionReport& report, ReportMode mode = ReportMode::kFirst) const;
  /// Smallest geometric distance (padding not applied) over the candidate pairs whose class is in `classes`.
  /// Exact for pairs of spheres, boxes and hulls (up to rounding); GJK to 1e-9 relative with cylinders.
  [[nodiscard]] DistanceReport minimumDistance(const Eigen::Ref<const VectorX>& q_left,
                                               const Eigen::Ref<const VectorX>& q_right, CollisionContext& ctx,
                                               PairClassMask classes = kAllPairClasses) const;

  /// Computes the world poses of every shape for (q_left, q_right) into ctx (done by every query but isValid,
  /// which poses a body's shapes only when a pair of it passes its body pre-test; exposed for tools that draw
  /// the geometry). No heap allocation.
  void updatePoses(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                   CollisionContext& ctx) const;
  /// World pose of shape i after updatePoses / isClear / check / minimumDistance on ctx.
  [[nodiscard]] Eigen::Isometry3d shapePose(const CollisionContext& ctx, int i) const;
  /// Tests one candidate pair on the poses in ctx (with padding; poses from updatePoses). Internal hook for
  /// tests and tools.
  [[nodiscard]] bool pairCollides(const CandidatePair& pair, const CollisionContext& ctx) const;
  /// Geometric distance of one candidate pair on the poses in ctx (padding not applied; 0 when they penetrate),
  /// as minimumDistance measures it. No heap allocation.
  [[nodiscard]] double pairDistanceAt(const CandidatePair& pair, const CollisionContext& ctx) const {
    return pairDistance(pair, ctx);
  }
  /// pairCollides without the local-box filter in front of the GJK: the plain narrow phase the tests hold the
  /// filtered one to.
  [[nodiscard]] bool pairCollidesUnfiltered(const CandidatePair& pair, const CollisionContext& ctx) const;

  [[nodiscard]] const std::vector<CollisionBody>& bodies() const { return bodies_; }
  [[nodiscard]] const std::vector<CollisionShape>& shapes() const { return shapes_; }
  /// Candidate shape pairs, grouped by body pair, in test order.
  [[nodiscard]] const std::vector<CandidatePair>& candidatePairs() const { return pairs_; }
  /// Candidate body pairs in test order (each a range of candidatePairs()).
  [[nodiscard]] const std::vector<CandidateBodyPair>& candidateBodyPairs() const { return body_pairs_; }
  /// Tests one candidate body pair (pre-test, then its shape pairs) on the poses in ctx (from updatePoses).
  [[nodiscard]] bool bodyPairCollides(const CandidateBodyPair& pair, const CollisionContext& ctx) const;
  /// The body pre-test of bodyPairCollides: the two bodies' bounding spheres (a sphere against an obstacle's
  /// box) within the pair's reach. Needs the body centres of ctx current (any query), not the shapes' poses.
  [[nodiscard]] bool bodiesMayTouch(const CandidateBodyPair& pair, const CollisionContext& ctx) const;
  /// True when the body pair (i, j) is never tested (allowed collision, both static, or i == j).
  [[nodiscard]] bool isAllowed(int body_i, int body_j) const {
    return allowed_[static_cast<std::size_t>(body_i) * bodies_.size() + static_cast<std::size_t>(body_j)] != 0;
  }
  /// Index of a body by name, or -1.
  [[nodiscard]] int bodyIndex(const std::string& name) const;
  [[nodiscard]] const std::vector<Eigen::Vector3d>& hullVertices() const { return hull_vertices_; }
  [[nodiscard]] const std::vector<std::array<int, 3>>& hullTriangles() const { return hull_triangles_; }
  [[nodiscard]] double padding() const { return padding_; }
  [[nodiscard]] const BimanualSetup& setup() const { return *setup_; }
  [[nodiscard]] int dof(int arm) const { return setup_->arms[arm].model->dof(); }

 private:
  friend class CollisionContext;
  CollisionWorld() = default;
  BodyPairReport describe(const CandidatePair& p) const;
  double pairDistance(const CandidatePair& pair, const CollisionContext& ctx) const;
  // The narrow phase of one pair with padding `pad`, after its pre-test against the squared threshold reach2.
  bool pairWithin(const CandidatePair& pair, const CollisionContext& ctx, double pad, double reach2) const;
  template <bool kBoxFilter, class Counter>
  bool pairWithinT(const CandidatePair& pair, const CollisionContext& ctx, double pad, double reach2,
                   Counter& count) const;
  void orderPairs(const CollisionWorldOptions& options);
  void rebuildPairs(const std::vector<std::vector<std::uint32_t>>& shape_order);
  // Hot path of isValid (lazy poses, the ordered prefix, then the broad phase over the rest).
  void layoutBodies();
  void buildBroadPhase(int ordering_samples);
  void linkPoses(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                 CollisionContext& ctx) const;
  void poseBody(std::size_t body, CollisionContext& ctx) const;
  template <class Counter>
  bool lazyBodyPair(std::uint32_t k, CollisionContext& ctx, Counter& count) const;
  template <class Counter>
  bool lazyShapePairs(const CandidateBodyPair& bp, CollisionContext& ctx, Counter& count) const;
  template <class Counter>
  bool validImpl(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                 CollisionContext& ctx, Counter& count) const;

  std::shared_ptr<const BimanualSetup> setup_;
  std::vector<CollisionBody> bodies_;
  std::vector<CollisionShape> shapes_;
  std::vector<CandidatePair> pairs_;
  std::vector<CandidateBodyPair> body_pairs_;
  std::vector<std::uint8_t> allowed_;  // bodies x bodies
  std::vector<Eigen::Vector3d> hull_vertices_;
  std::vector<std::array<int, 3>> hull_triangles_;
  // Moving shapes per arm: (shape index, link index) for the pose update, grouped by arm.
  std::vector<std::pair<int, int>> moving_[2];
  int num_static_begin_ = 0;  // shapes [num_static_begin_, size) are obstacles
  double padding_ = 0.0;

  // --- isValid's layout (buildBroadPhase) ---
  // Shapes of body b: [body_shapes_[b], body_shapes_[b + 1]) (shapes are stored body by body).
  std::vector<std::uint32_t> body_shapes_;
  // Body pairs [0, prefix_) of the greedy order are tested first, in order (they cover most colliding
  // samples); the rest through the broad phase below. Every candidate body pair is reached exactly once.
  std::uint32_t prefix_ = 0;
  // The rest of the pairs between two moving bodies, in test order, with what their pre-test reads.
  struct MovingPair {
    std::uint16_t a;
    std::uint16_t b;
    std::uint32_t k;  // body pair index
    double reach2;
  };
  std::vector<MovingPair> moving_rest_;
  // The rest of the pairs with an obstacle: a bounding-volume hierarchy over the obstacles (axis-aligned
  // boxes enclosing each obstacle's pre-test volume, widened by a slack far above rounding), queried with each
  // moving body's sphere; a leaf names an obstacle slot, scene_pair_[row * num_obstacles_ + slot] the body
  // pair (kNoPair when that pair is allowed or in the prefix).
  struct BvhNode {
    double lo[3];
    double hi[3];
    std::int32_t left;   // child index, or -1 - obstacle slot for a leaf
    std::int32_t right;
  };
  static constexpr std::uint32_t kNoPair = 0xffffffffu;
  std::vector<BvhNode> bvh_;
  std::vector<std::uint32_t> scene_pair_;
  struct SceneRow {
    std::uint32_t body;   // moving body
    std::uint32_t row;    // index into scene_pair_ rows
    double reach2;        // (bounding radius + padding + slack)^2
  };
  std::vector<SceneRow> scene_rows_;  // moving bodies with at least one such pair
  std::uint32_t first_obstacle_body_ = 0;
  std::uint32_t num_obstacles_ = 0;
  std::vector<int> greedy_gain_;
  double slack_ = 0.0;  // widening of every filter in front of an exact test (m), see kBroadSlack  // newly covered samples of each body pair of the greedy order (orderPairs)
};

}  // namespace duet
