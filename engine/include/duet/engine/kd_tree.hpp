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
/// - Leaves hold up to kLeafCapacity points (a structure-of-arrays copy, so a leaf is scanned with vector code);
///   a full leaf splits at the median of its dimension of largest weighted spread. Every node keeps the tight
///   bounding box of its points; the lower bound on the distance to a box uses, on a wrapped dimension, the
///   circular distance to the interval (coordinates of wrapped dimensions are normalised to (-π, π] inside the
///   tree; the stored originals are untouched).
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
  /// Points per leaf (8 and 32 measured no better at d = 14; docs/nearest_neighbor.md).
  static constexpr int kLeafCapacity = 16;
  /// Largest allowed fraction of a subtree's points in one child before that subtree is rebuilt.
  static constexpr double kBalance = 0.8;
  /// Subtrees smaller than this are never rebuilt (their depth is bounded by their size anyway).
  static constexpr std::uint32_t kMinBalancedSize = 4 * kLeafCapacity;
  /// Bound on the depth (root = depth 0) guaranteed by the balance rule for fewer than 2^32 points.
  static constexpr int kMaxDepth = 128;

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

  /// The stored point nearest to q; {kNoNeighbor, +inf} if empty. Exact. No allocation.
  [[nodiscard]] Neighbor nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The min(k, size()) nearest points, ascending by distance, into `out` (cleared first; allocates only if
  /// out.capacity() < k). Exact. k < 0 is treated as 0.
  void kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const;
  /// Every point with distance <= r, ascending by distance, into `out` (cleared first; allocates only if the
  /// result outgrows out.capacity()). Exact.
  void radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const;

 private:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFU;

  struct Node {
    std::array<double, kMaxDof> lo;  // tight box of the normalised coordinates below this node
    std::array<double, kMaxDof> hi;  // (entries >= dimension are 0)
    double split_value = 0.0;        // insert routing: x < split -> left, x > split -> right, tie -> smaller
    std::uint32_t left = kNone;      // kNone for a leaf
    std::uint32_t right = kNone;
    std::uint32_t block = kNone;  // leaf only: its LeafBlock
    std::uint32_t count = 0;      // points in this subtree
    int split_dim = 0;
  };
  struct alignas(64) LeafBlock {
    std::array<double, kMaxDof * kLeafCapacity> coords;  // SoA: coords[j * kLeafCapacity + slot], normalised
    std::array<std::uint32_t, kLeafCapacity> index;
  };
  struct QueryPoint {
    std::array<double, kMaxDof> q;  // normalised, zero-padded
  };

  void checkPoint(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what, bool finite) const;
  void normalise(const double* x, double* out) const;
  std::uint32_t allocNode();
  std::uint32_t allocBlock();
  void splitLeaf(std::uint32_t node, std::uint32_t index, const double* xn);
  void rebuild(std::uint32_t node);
  void collect(std::uint32_t node, bool keep_root, std::uint32_t root);
  void build(std::uint32_t node, std::size_t begin, std::size_t end);
  void setLeafBox(Node& node, const LeafBlock& block) const;
  [[nodiscard]] double boxBound(const Node& node, const double* qn) const;
  // Squared distances from qn to the 16 slots of `block` into d2; false (d2 unset) if none can be < worst.
  bool leafDistances(const LeafBlock& block, const double* qn, double worst, double* d2) const;
  template <class ResultSet>
  void search(const double* qn, ResultSet& results) const;

  WeightedWrappedMetric metric_;
  int dim_;
  std::array<double, kMaxDof> w2_{};      // squared weights, 0 beyond dim_
  std::array<double, kMaxDof> period_{};  // 2π on wrapped dimensions, +inf elsewhere
  std::vector<double> points_;            // AoS originals, stride dim_, insertion order
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> free_nodes_;
  std::vector<LeafBlock> blocks_;
  std::vector<std::uint32_t> free_blocks_;
  std::vector<std::uint32_t> scratch_;  // point indices of a subtree being rebuilt
  std::uint32_t root_ = kNone;
  std::size_t size_ = 0;
  std::size_t rebuilds_ = 0;
};

}  // namespace duet
