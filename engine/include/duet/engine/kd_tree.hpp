#pragma once
/// Exact nearest-neighbour search under the planner's weighted, wrapped metric (paper eq. 8; see metric.hpp).
///
/// KdTree: an incremental k-d tree with bucket leaves, tight bounding boxes and scapegoat-style partial rebuilds;
/// LinearScan: the brute-force reference with the same interface. Both store points in insertion order, so the
/// index a point gets from insert() (0, 1, 2, ...) is the planner's node id. Design notes and measured figures:
/// docs/nearest_neighbor.md.
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "duet/engine/metric.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

/// Index returned by nearest() on an empty container.
inline constexpr std::uint32_t kNoNeighbor = 0xFFFFFFFFU;

/// One search result: the insertion index of a stored point and its distance to the query (weighted rad).
struct Neighbor {
  std::uint32_t index = kNoNeighbor;
  double distance = 0.0;
};

/// Instruction set of KdTree's float first pass (the answers never depend on it: the exact re-check decides).
enum class NeighborKernel {
  kPortable,  ///< the build's baseline vector code (SSE2 on x86-64); always available
  kAvx512,    ///< 512-bit kernels, compiled for AVX-512F and selected at run time on CPUs that have it
};
/// Name of a kernel ("portable", "avx512").
[[nodiscard]] const char* to_string(NeighborKernel kernel);

/// Brute-force search over all stored points: blocks of 16 points in structure-of-arrays layout (wrapped
/// coordinates normalised to (-π, π]), scanned with vector code, a block abandoned when its partial sums over half
/// of the dimensions already exceed the best distance. The reference for KdTree and its benchmark baseline.
/// Thread-safety: const queries may run concurrently; insert/reserve/clear need exclusive access.
class LinearScan {
 public:
  /// An empty container using `metric`.
  explicit LinearScan(const WeightedWrappedMetric& metric);

  /// Reserves storage for `capacity` points: insertions up to that size do not allocate.
  void reserve(std::size_t capacity);
  /// Stores q (size = dimension(), else std::invalid_argument) and returns its index (= previous size()).
  std::uint32_t insert(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Removes every point; keeps the reserved storage.
  void clear() {
    points_.clear();
    blocks_.clear();
    size_ = 0;
  }

  /// Number of stored points.
  [[nodiscard]] std::size_t size() const { return size_; }
  /// True if no point is stored.
  [[nodiscard]] bool empty() const { return size_ == 0; }
  /// The metric used by every query.
  [[nodiscard]] const WeightedWrappedMetric& metric() const { return metric_; }
  /// The point stored at `index` (< size()), exactly as inserted.
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> point(std::uint32_t index) const {
    return {points_.data() + static_cast<std::size_t>(index) * static_cast<std::size_t>(metric_.dimension()),
            metric_.dimension()};
  }

  /// The stored point nearest to q; {kNoNeighbor, +inf} if empty. Ties: the lowest index wins. No allocation.
  [[nodiscard]] Neighbor nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The min(k, size()) nearest points, ascending by distance, into `out` (cleared first; allocates only if
  /// out.capacity() < k). k < 0 is treated as 0.
  void kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const;
  /// Every point with distance <= r, ascending by distance, into `out` (cleared first; allocates only if the
  /// result outgrows out.capacity()).
  void radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const;

 private:
  void checkSize(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const;
  template <class ResultSet>
  void scan(const Eigen::Ref<const Eigen::VectorXd>& q, ResultSet& results) const;

  WeightedWrappedMetric metric_;
  std::array<double, kMaxDof> w2_{};      // squared weights, 0 beyond the dimension
  std::array<double, kMaxDof> period_{};  // 2π on wrapped dimensions, +inf elsewhere
  std::vector<double> points_;            // AoS originals, stride dimension(), insertion order
  std::vector<double> blocks_;            // blocks of 16 points, SoA [j * 16 + slot], normalised
  std::size_t size_ = 0;
};

/// Incremental k-d tree for exact nearest, k-nearest and radius queries under WeightedWrappedMetric.
///
/// - Leaves hold up to kLeafCapacity points (a structure-of-arrays float copy, so a leaf is scanned with vector
///   code); a full leaf splits at the median of its dimension of largest weighted spread. Every node keeps the
///   tight bounding box of its points (float); the lower bound on the distance to a box uses, on a wrapped
///   dimension, the circular distance to the interval (coordinates of wrapped dimensions are normalised to
///   (-π, π] inside the tree; the stored originals are untouched).
/// - Two passes, exact answers: boxes and leaf points are first bounded from below in float, with a proven
///   margin for every rounding error (docs/nearest_neighbor.md), and only points whose float bound does not
///   exclude them get their exact double distance, computed from the stored originals exactly as LinearScan does.
///   Results (indices and distances) are therefore bit-identical to LinearScan's.
/// - Wide query nodes: queries do not walk the binary tree level by level. Some internal nodes (the root among them)
///   are wide nodes holding, in structure-of-arrays form, copies of the boxes of their frontier (a breadth-first cut
///   of up to kWideSlots nodes below, each a leaf or a wide node): one query step bounds them all at once and
///   continues into the nearest. Insertion keeps the copies equal to the binary tree's boxes.
/// - Query kernels: the float pass runs either portable vector code or, selected at run time on CPUs with
///   AVX-512F (GCC/clang on x86-64), 512-bit kernels (one register per 16-lane frontier row or leaf row); see
///   NeighborKernel. The exact re-check gives the same bits in both, so the answers do not depend on the kernel.
/// - Scapegoat balance: after an insertion the highest subtree whose larger child holds more than kBalance of its
///   points (subtrees of >= kMinBalancedSize points) is rebuilt by medians, so depth stays O(log n) for any
///   insertion order (a planner inserting along straight edges would otherwise grow chains).
/// - While size() <= kLeafCapacity the tree is a single leaf, i.e. a linear scan.
/// - Memory: insert() does not allocate while size() < the capacity given to reserve() (every leaf holds at
///   least kLeafCapacity / 2 points, so node and leaf pools have a hard bound). Beyond it the arrays grow
///   geometrically (amortised). Queries never allocate, except kNearest/radius growing the caller's vector.
/// Thread-safety: const queries may run concurrently; insert/reserve/clear need exclusive access.
class KdTree {
 public:
  /// Points per leaf (a multiple of 4, the float lanes; 16 rather than 12 keeps insertion as cheap as the double tree,
  /// docs/nearest_neighbor.md).
  static constexpr int kLeafCapacity = 16;
  /// Largest allowed fraction of a subtree's points in one child before that subtree is rebuilt.
  static constexpr double kBalance = 0.8;
  /// Subtrees smaller than this are never rebuilt (their depth is bounded by their size anyway).
  static constexpr std::uint32_t kMinBalancedSize = 4 * kLeafCapacity;
  /// Bound on the depth (root = depth 0) guaranteed by the balance rule for fewer than 2^32 points.
  static constexpr int kMaxDepth = 128;
  /// Box slots of a wide query node (the size of its frontier at most).
  static constexpr int kWideSlots = 16;

  /// An empty tree using `metric`.
  explicit KdTree(const WeightedWrappedMetric& metric);

  /// Reserves storage for `capacity` points: insertions up to that size do not allocate.
  void reserve(std::size_t capacity);
  /// Stores q (size = dimension(), finite, else std::invalid_argument) and returns its index (= previous size()).
  std::uint32_t insert(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Removes every point; keeps the reserved storage.
  void clear();

  /// Number of stored points.
  [[nodiscard]] std::size_t size() const { return size_; }
  /// True if no point is stored.
  [[nodiscard]] bool empty() const { return size_ == 0; }
  /// The metric used by every query.
  [[nodiscard]] const WeightedWrappedMetric& metric() const { return metric_; }
  /// The point stored at `index` (< size()), exactly as inserted (not normalised).
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> point(std::uint32_t index) const {
    return {points_.data() + static_cast<std::size_t>(index) * static_cast<std::size_t>(dim_), dim_};
  }
  /// Depth of the deepest leaf (0 for a single leaf or an empty tree). O(nodes); for tests and statistics.
  [[nodiscard]] int depth() const;
  /// Number of subtree rebuilds done by the balance rule since construction or clear().
  [[nodiscard]] std::size_t rebuildCount() const { return rebuilds_; }

  /// The fastest query kernel this build provides and this CPU supports (detected once, at run time).
  [[nodiscard]] static NeighborKernel bestKernel();
  /// True if `kernel` can run here (kPortable always; kAvx512 on x86-64 builds with GCC/clang, AVX-512F CPUs).
  [[nodiscard]] static bool kernelAvailable(NeighborKernel kernel);
  /// Selects the query kernel (default: bestKernel()); std::invalid_argument if !kernelAvailable(kernel). Answers
  /// are identical for every kernel; for tests and benchmarks.
  void setKernel(NeighborKernel kernel);
  /// The query kernel in use.
  [[nodiscard]] NeighborKernel kernel() const { return kernel_; }

  /// The stored point nearest to q; {kNoNeighbor, +inf} if empty. Exact; ties: the lowest index wins (the same
  /// index and distance, bit for bit, as LinearScan::nearest). No allocation.
  [[nodiscard]] Neighbor nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// What one or more queries visited (summed over the queries of nearest(q, stats)); for benchmarks and tests.
  struct QueryStats {
    std::uint64_t queries = 0;
    std::uint64_t wide_steps = 0;     ///< wide nodes whose frontier boxes were bounded
    std::uint64_t wide_slots = 0;     ///< frontier slots in those wide nodes (the boxes bounded)
    std::uint64_t wide_rows = 0;      ///< dimension rows of frontier boxes read (each 2 x 64 bytes)
    std::uint64_t leaves = 0;         ///< leaves whose slots were bounded
    std::uint64_t leaf_rows = 0;      ///< dimension rows of leaf slots read (each 64 bytes)
    std::uint64_t exact_checks = 0;   ///< exact double distances computed
    std::uint64_t pushes = 0;         ///< frontier nodes pushed for later
    std::uint64_t pops_pruned = 0;    ///< pushed nodes dropped when popped (their bound no longer beats the best)
  };
  /// As nearest(q) (the same answer, bit for bit), adding to `stats` what the search visited. A separate
  /// instantiation of the search: nearest(q) does not count.
  [[nodiscard]] Neighbor nearest(const Eigen::Ref<const Eigen::VectorXd>& q, QueryStats& stats) const;
  /// The min(k, size()) nearest points, ascending by (distance, index), into `out` (cleared first; allocates
  /// only if out.capacity() < k). Exact; ties at the k-th distance keep the lowest indices (as LinearScan). k < 0
  /// is treated as 0.
  void kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const;
  /// Every point with distance <= r, ascending by (distance, index), into `out` (cleared first; allocates only if
  /// the result outgrows out.capacity()). Exact.
  void radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const;

 private:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFU;
  using FloatPoint = std::array<float, kMaxDof>;

  // A node's box as queries see it: per dimension the interval [lo, hi] of the float images of its points'
  // normalised coordinates, on a wrapped dimension in the node's frame (frame 0: x; frame 1: x + 2π for x < 0), so a
  // cluster straddling ±π gets a short interval (queries use one formula for both frames). Entries >=
  // dimension are 0. Kept apart from Node and allocated in sibling pairs, so a query reads both children's boxes
  // from one contiguous 256-byte run.
  struct alignas(64) Box {
    FloatPoint lo;
    FloatPoint hi;
  };
  struct Node {
    double split_value = 0.0;        // insert routing: key < split -> left, key > split -> right, tie -> smaller
    std::uint32_t children = kNone;  // the left child (the right one is children + 1); kNone for a leaf
    std::uint32_t block = kNone;     // leaf only: its LeafBlock
    std::uint32_t count = 0;         // points in this subtree
    std::uint32_t wide = kNone;      // a wide node: its Wide
    std::uint32_t mirror = kNone;    // frontier node of a Wide: that Wide * kWideSlots + slot (its box's copy)
    std::uint16_t frames = 0;        // bit j: wrapped dimension j of the box is in frame 1
    std::uint8_t split_dim = 0;
    std::uint8_t split_frame = 0;  // the split key is the coordinate in this frame
  };
  // A wide query node: copies of the boxes of its frontier (a cut of its subtree, each node a leaf or a wide node),
  // structure of arrays [j * kWideSlots + slot], kept current by insertion. Lanes >= slots are ignored by queries.
  struct alignas(64) Wide {
    std::array<float, kMaxDof * kWideSlots> lo;
    std::array<float, kMaxDof * kWideSlots> hi;
    std::array<std::uint32_t, kWideSlots> child;  // the frontier's node ids
    std::uint32_t slots = 0;
  };
  struct alignas(64) LeafBlock {
    std::array<float, kMaxDof * kLeafCapacity> coords;  // SoA: coords[j * kLeafCapacity + slot], float, normalised
    std::array<std::uint32_t, kLeafCapacity> index;
  };
  // A query as the float pass sees it.
  struct FloatQuery {
    FloatPoint q;      // float of the normalised query, 0 beyond the dimension
    FloatPoint slack;  // per dimension: bound on the rounding error of a float difference
    bool usable = true;  // false: float bounds not trusted (huge values); all bounds are 0
  };

  void checkPoint(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what, bool finite) const;
  void normalise(const double* x, double* out) const;
  void prepareQuery(const double* qn, FloatQuery& fq) const;
  [[nodiscard]] float threshold(double worst, const FloatQuery& fq) const;
  std::uint32_t allocPair();
  std::uint32_t allocBlock();
  void writeSlot(LeafBlock& block, int slot, std::uint32_t index) const;
  void splitLeaf(std::uint32_t node, std::uint32_t index);
  void rebuild(std::uint32_t node);
  void collect(std::uint32_t node);
  void build(std::uint32_t node, std::size_t begin, std::size_t end);
  void setLeafBox(std::uint32_t node);
  // Makes internal node `node` a wide node (frontier: refreshWide).
  void makeWide(std::uint32_t node);
  // Recomputes the frontier of wide node `node` from the binary tree (mirrors included); frontier nodes that need
  // a wide node and have none get one (makeWide).
  void refreshWide(std::uint32_t node);
  // Copies the box of `node` into its mirror slot, if it has one.
  void writeMirror(std::uint32_t node);
  std::uint32_t allocWide();
  // Box of the points idx[0..count) with the shorter frame per wrapped dimension.
  void boxOfRange(std::uint32_t node, const std::uint32_t* idx, std::size_t count);
  void setSplit(std::uint32_t node, int dim);
  [[nodiscard]] double splitKey(std::uint32_t node, double x) const;
  [[nodiscard]] int widestDimension(std::uint32_t node) const;
  // Float lower bounds of the squared distances (scaled by scale_) from the query to the frontier boxes of `w`
  // into lb[0..kWideSlots) (the portable kernel).
  void wideBounds(const Wide& w, const FloatQuery& fq, float* lb) const;
  // Float lower bounds of the squared distances (scaled by scale_) from the query to the slots of `block` into
  // lb; false (lb unset) if none can be <= thr.
  bool leafBounds(const LeafBlock& block, const FloatQuery& fq, float thr, float* lb) const;
  [[nodiscard]] double exactSquaredDistance(std::uint32_t index, const double* qn) const;
  [[nodiscard]] const double* normalisedPoint(std::uint32_t index) const {
    return normalised_.data() + static_cast<std::size_t>(index) * static_cast<std::size_t>(dim_);
  }
  template <class ResultSet, class Counter>
  void search(const double* qn, ResultSet& results, Counter& counter) const;
  struct Search;  // the search loop and its kernels (kd_tree.cpp)

  WeightedWrappedMetric metric_;
  int dim_;
  std::array<double, kMaxDof> w2_{};      // squared weights, 0 beyond dim_
  FloatPoint w2f_{};                      // w2_ * scale_, rounded toward zero
  FloatPoint periodf_{};                  // float 2π on wrapped dimensions, +inf elsewhere
  FloatPoint shiftf_{};                   // float 2π on wrapped dimensions, 0 elsewhere (frame 1)
  std::array<double, kMaxDof> coord_max_{};  // largest |normalised coordinate| inserted, per dimension
  double scale_ = 1.0;      // power of two bringing the largest w_j² into [1, 2) for the float pass
  bool weights_ok_ = true;  // every w_j² finite: the float pass can be scaled
  bool float_ok_ = true;    // weights_ok_ and every inserted coordinate within the float pass's range
  std::vector<double> points_;         // AoS originals, stride dim_, insertion order
  std::vector<double> normalised_;     // the same, wrapped coordinates normalised to (-π, π] (exact re-checks)
  std::vector<FloatPoint> pointsf_;    // float images of normalised_, zero-padded (splits and rebuilds)
  std::vector<Node> nodes_;
  std::vector<Box> boxes_;                 // parallel to nodes_
  std::vector<std::uint32_t> free_pairs_;  // first ids of free sibling pairs
  std::vector<LeafBlock> blocks_;
  std::vector<std::uint32_t> free_blocks_;
  std::vector<std::uint32_t> scratch_;  // point indices of a subtree being rebuilt
  std::vector<Wide> wides_;
  std::vector<std::uint32_t> free_wides_;
  std::uint32_t wrap_bits_ = 0;  // bit j: dimension j wraps
  std::uint32_t root_ = kNone;
  std::size_t size_ = 0;
  std::size_t rebuilds_ = 0;
  NeighborKernel kernel_ = NeighborKernel::kPortable;
};

}  // namespace duet
