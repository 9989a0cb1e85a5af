#include "duet/engine/kd_tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace duet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Always-on invariant check (a broken tree must never answer silently).
void require(bool ok, const char* message) {
  if (!ok) {
    std::fprintf(stderr, "duet::KdTree invariant violated: %s\n", message);
    std::abort();
  }
}

bool lessByDistance(const Neighbor& a, const Neighbor& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
}

// Result sets hold squared distances while searching; worst() is the pruning radius (exclusive).
struct NearestSet {
  double best = kInf;
  std::uint32_t index = kNoNeighbor;
  [[nodiscard]] double worst() const { return best; }
  void add(std::uint32_t i, double d2) {
    best = d2;
    index = i;
  }
};

struct KNearestSet {
  std::vector<Neighbor>* out;  // max-heap on distance while size == k
  std::size_t k;
  double bound = kInf;
  [[nodiscard]] double worst() const { return bound; }
  void add(std::uint32_t i, double d2) {
    std::vector<Neighbor>& h = *out;
    if (h.size() < k) {
      h.push_back({i, d2});
      std::push_heap(h.begin(), h.end(), lessByDistance);
    } else {
      std::pop_heap(h.begin(), h.end(), lessByDistance);
      h.back() = {i, d2};
      std::push_heap(h.begin(), h.end(), lessByDistance);
    }
    if (h.size() == k) bound = h.front().distance;
  }
  void finish() {
    std::sort_heap(out->begin(), out->end(), lessByDistance);
    for (Neighbor& n : *out) n.distance = std::sqrt(n.distance);
  }
};

struct RadiusSet {
  std::vector<Neighbor>* out;
  double bound;  // smallest double > r², so that d² <= r² is kept
  [[nodiscard]] double worst() const { return bound; }
  void add(std::uint32_t i, double d2) { out->push_back({i, d2}); }
  void finish() {
    std::sort(out->begin(), out->end(), lessByDistance);
    for (Neighbor& n : *out) n.distance = std::sqrt(n.distance);
  }
};

double radiusBound(double r) {
  if (!(r >= 0.0)) return 0.0;  // negative or NaN radius: nothing qualifies
  return std::nextafter(r * r, kInf);
}

// Squared distances from the normalised query qn to the kBlock points of a structure-of-arrays block
// (coords[j * kBlock + slot], normalised coordinates) into d2. w2: squared weights; period: 2π on wrapped
// dimensions (|Δ| -> min(|Δ|, 2π - |Δ|)), +inf elsewhere. Returns false, leaving d2 unset, when after half of
// the dimensions no slot is below `worst` (partial sums only grow). The slot loop has a fixed trip count so it
// vectorises; sums are over dimensions in order, so results do not depend on the slot.
constexpr int kBlock = KdTree::kLeafCapacity;
bool blockDistances(const double* coords, const double* qn, const double* w2, const double* period, int dim,
                    double worst, double* d2) {
  using Lanes = Eigen::Array<double, kBlock, 1>;  // fixed size: Eigen emits unrolled packet code
  Lanes acc = Lanes::Zero();
  auto accumulate = [&](int from, int to) {
    for (int j = from; j < to; ++j) {
      const Eigen::Map<const Lanes> c(coords + static_cast<std::size_t>(j) * kBlock);
      if (period[j] < kInf) {
        const Lanes d = (c - qn[j]).abs();
        acc += w2[j] * d.min(kTwoPi - d).square();
      } else {
        acc += w2[j] * (c - qn[j]).square();
      }
    }
  };
  const int half = dim / 2;
  accumulate(0, half);
  if (!(acc.minCoeff() < worst)) return false;
  accumulate(half, dim);
  Eigen::Map<Lanes> out(d2);
  out = acc;
  return true;
}

// Weights and periods of a metric, zero / +inf padded to kMaxDof.
void metricArrays(const WeightedWrappedMetric& m, double* w2, double* period) {
  for (int j = 0; j < kMaxDof; ++j) {
    w2[j] = j < m.dimension() ? m.squaredWeight(j) : 0.0;
    period[j] = j < m.dimension() && m.wraps(j) ? kTwoPi : kInf;
  }
}

void normaliseWith(const WeightedWrappedMetric& m, const double* x, double* out) {
  for (int j = 0; j < m.dimension(); ++j) out[j] = m.wraps(j) ? wrapAngle(x[j]) : x[j];
  for (int j = m.dimension(); j < kMaxDof; ++j) out[j] = 0.0;
}

}  // namespace

// ---------------------------------------------------------------------------------------------- LinearScan

void LinearScan::checkSize(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what) const {
  if (q.size() != metric_.dimension()) {
    throw std::invalid_argument(std::string("LinearScan::") + what + ": point of size " + std::to_string(q.size()) +
                                ", expected " + std::to_string(metric_.dimension()));
  }
}

LinearScan::LinearScan(const WeightedWrappedMetric& metric) : metric_(metric) {
  metricArrays(metric_, w2_.data(), period_.data());
}

void LinearScan::reserve(std::size_t capacity) {
  const auto d = static_cast<std::size_t>(metric_.dimension());
  points_.reserve(capacity * d);
  blocks_.reserve((capacity + kBlock - 1) / kBlock * kBlock * d);
}

std::uint32_t LinearScan::insert(const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkSize(q, "insert");
  if (size_ >= kNoNeighbor - 1) throw std::invalid_argument("LinearScan::insert: more than 2^32 - 2 points");
  const auto d = static_cast<std::size_t>(metric_.dimension());
  points_.insert(points_.end(), q.data(), q.data() + q.size());
  const std::size_t slot = size_ % kBlock;
  if (slot == 0) blocks_.resize(blocks_.size() + kBlock * d, 0.0);
  std::array<double, kMaxDof> xn;
  normaliseWith(metric_, q.data(), xn.data());
  double* block = blocks_.data() + blocks_.size() - kBlock * d;
  for (std::size_t j = 0; j < d; ++j) block[j * kBlock + slot] = xn[j];
  return static_cast<std::uint32_t>(size_++);
}

template <class ResultSet>
void LinearScan::scan(const Eigen::Ref<const Eigen::VectorXd>& q, ResultSet& results) const {
  std::array<double, kMaxDof> qn;
  normaliseWith(metric_, q.data(), qn.data());
  const auto d = static_cast<std::size_t>(metric_.dimension());
  std::array<double, kBlock> d2;
  for (std::size_t first = 0; first < size_; first += kBlock) {
    const double* block = blocks_.data() + first * d;
    if (!blockDistances(block, qn.data(), w2_.data(), period_.data(), metric_.dimension(), results.worst(),
                        d2.data())) {
      continue;
    }
    const std::size_t count = std::min<std::size_t>(kBlock, size_ - first);
    for (std::size_t s = 0; s < count; ++s) {
      if (d2[s] < results.worst()) results.add(static_cast<std::uint32_t>(first + s), d2[s]);
    }
  }
}

Neighbor LinearScan::nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  checkSize(q, "nearest");
  NearestSet set;
  scan(q, set);
  return {set.index, std::sqrt(set.best)};
}

void LinearScan::kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const {
  checkSize(q, "kNearest");
  out.clear();
  const std::size_t kk = std::min<std::size_t>(k < 0 ? 0 : static_cast<std::size_t>(k), size_);
  if (kk == 0) return;
  out.reserve(kk);
  KNearestSet set{&out, kk};
  scan(q, set);
  set.finish();
}

void LinearScan::radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const {
  checkSize(q, "radius");
  out.clear();
  RadiusSet set{&out, radiusBound(r)};
  scan(q, set);
  set.finish();
}

// ---------------------------------------------------------------------------------------------- KdTree

KdTree::KdTree(const WeightedWrappedMetric& metric) : metric_(metric), dim_(metric.dimension()) {
  metricArrays(metric_, w2_.data(), period_.data());
}

void KdTree::checkPoint(const Eigen::Ref<const Eigen::VectorXd>& q, const char* what, bool finite) const {
  if (q.size() != dim_) {
    throw std::invalid_argument(std::string("KdTree::") + what + ": point of size " + std::to_string(q.size()) +
                                ", expected " + std::to_string(dim_));
  }
  if (finite && !q.allFinite()) {
    throw std::invalid_argument(std::string("KdTree::") + what + ": point has a non-finite coordinate");
  }
}

void KdTree::reserve(std::size_t capacity) {
  // Every leaf holds >= kLeafCapacity / 2 points (splits and rebuilds cut at the median), so a tree of n points
  // has at most max(1, 2n / kLeafCapacity) leaves and one fewer internal nodes.
  const std::size_t leaves = std::max<std::size_t>(1, 2 * capacity / kLeafCapacity + 1);
  points_.reserve(capacity * static_cast<std::size_t>(dim_));
  nodes_.reserve(2 * leaves);
  free_nodes_.reserve(2 * leaves);
  blocks_.reserve(leaves);
  free_blocks_.reserve(leaves);
  scratch_.reserve(capacity);
}

void KdTree::clear() {
  points_.clear();
  nodes_.clear();
  free_nodes_.clear();
  blocks_.clear();
  free_blocks_.clear();
  scratch_.clear();
  root_ = kNone;
  size_ = 0;
  rebuilds_ = 0;
}

void KdTree::normalise(const double* x, double* out) const { normaliseWith(metric_, x, out); }

std::uint32_t KdTree::allocNode() {
  if (!free_nodes_.empty()) {
    const std::uint32_t id = free_nodes_.back();
    free_nodes_.pop_back();
    nodes_[id] = Node{};
    return id;
  }
  nodes_.emplace_back();
  return static_cast<std::uint32_t>(nodes_.size() - 1);
}

std::uint32_t KdTree::allocBlock() {
  if (!free_blocks_.empty()) {
    const std::uint32_t id = free_blocks_.back();
    free_blocks_.pop_back();
    return id;
  }
  blocks_.emplace_back();
  blocks_.back().coords.fill(0.0);
  return static_cast<std::uint32_t>(blocks_.size() - 1);
}

void KdTree::setLeafBox(Node& node, const LeafBlock& block) const {
  node.lo.fill(0.0);
  node.hi.fill(0.0);
  for (int j = 0; j < dim_; ++j) {
    const double* c = block.coords.data() + static_cast<std::size_t>(j) * kLeafCapacity;
    double lo = kInf;
    double hi = -kInf;
    for (std::uint32_t s = 0; s < node.count; ++s) {
      lo = std::min(lo, c[s]);
      hi = std::max(hi, c[s]);
    }
    node.lo[static_cast<std::size_t>(j)] = lo;
    node.hi[static_cast<std::size_t>(j)] = hi;
  }
}

std::uint32_t KdTree::insert(const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkPoint(q, "insert", true);
  if (size_ >= kNoNeighbor - 1) throw std::invalid_argument("KdTree::insert: more than 2^32 - 2 points");
  const auto index = static_cast<std::uint32_t>(size_);
  points_.insert(points_.end(), q.data(), q.data() + dim_);
  ++size_;
  std::array<double, kMaxDof> xn;
  normalise(q.data(), xn.data());

  if (root_ == kNone) {
    root_ = allocNode();
    Node& root = nodes_[root_];
    root.block = allocBlock();
    root.lo = xn;
    root.hi = xn;
  }

  std::array<std::uint32_t, kMaxDepth> path;
  int depth = 0;
  std::uint32_t id = root_;
  for (;;) {
    Node& n = nodes_[id];
    for (int j = 0; j < dim_; ++j) {
      const auto u = static_cast<std::size_t>(j);
      n.lo[u] = std::min(n.lo[u], xn[u]);
      n.hi[u] = std::max(n.hi[u], xn[u]);
    }
    ++n.count;
    if (n.left == kNone) break;
    require(depth < kMaxDepth, "depth bound exceeded on insert");
    path[static_cast<std::size_t>(depth++)] = id;
    const double x = xn[static_cast<std::size_t>(n.split_dim)];
    if (x < n.split_value) {
      id = n.left;
    } else if (x > n.split_value) {
      id = n.right;
    } else {
      id = nodes_[n.left].count <= nodes_[n.right].count ? n.left : n.right;
    }
  }

  Node& leaf = nodes_[id];
  if (leaf.count <= static_cast<std::uint32_t>(kLeafCapacity)) {
    LeafBlock& b = blocks_[leaf.block];
    const std::uint32_t slot = leaf.count - 1;
    for (int j = 0; j < kMaxDof; ++j) {
      b.coords[static_cast<std::size_t>(j) * kLeafCapacity + slot] = xn[static_cast<std::size_t>(j)];
    }
    b.index[slot] = index;
  } else {
    splitLeaf(id, index, xn.data());
  }

  // Scapegoat rule: rebuild the highest subtree on the path whose larger child is too heavy.
  for (int i = 0; i < depth; ++i) {
    const Node& n = nodes_[path[static_cast<std::size_t>(i)]];
    if (n.count < kMinBalancedSize) break;  // counts only decrease down the path
    const std::uint32_t heavier = std::max(nodes_[n.left].count, nodes_[n.right].count);
    if (static_cast<double>(heavier) > kBalance * static_cast<double>(n.count)) {
      rebuild(path[static_cast<std::size_t>(i)]);
      break;
    }
  }
  return index;
}

void KdTree::splitLeaf(std::uint32_t node, std::uint32_t index, const double* xn) {
  constexpr int kTotal = kLeafCapacity + 1;
  // Gather the full leaf plus the new point (rows: dimension, columns: slot).
  std::array<std::array<double, kTotal>, kMaxDof> c;
  std::array<std::uint32_t, kTotal> idx;
  {
    const LeafBlock& b = blocks_[nodes_[node].block];
    for (int j = 0; j < kMaxDof; ++j) {
      for (int s = 0; s < kLeafCapacity; ++s) {
        c[static_cast<std::size_t>(j)][static_cast<std::size_t>(s)] =
            b.coords[static_cast<std::size_t>(j) * kLeafCapacity + static_cast<std::size_t>(s)];
      }
      c[static_cast<std::size_t>(j)][kLeafCapacity] = xn[j];
    }
    for (int s = 0; s < kLeafCapacity; ++s) idx[static_cast<std::size_t>(s)] = b.index[static_cast<std::size_t>(s)];
    idx[kLeafCapacity] = index;
  }
  // Dimension of largest weighted spread (the node box already includes the new point).
  int dim = 0;
  double spread = -1.0;
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const double s = metric_.weight(j) * (nodes_[node].hi[u] - nodes_[node].lo[u]);
    if (s > spread) {
      spread = s;
      dim = j;
    }
  }
  // Rank split: sort slots by that coordinate (insertion sort, 17 elements), lower half left.
  std::array<int, kTotal> order;
  for (int s = 0; s < kTotal; ++s) order[static_cast<std::size_t>(s)] = s;
  const auto& key = c[static_cast<std::size_t>(dim)];
  for (int a = 1; a < kTotal; ++a) {
    const int v = order[static_cast<std::size_t>(a)];
    int b = a - 1;
    while (b >= 0 && key[static_cast<std::size_t>(order[static_cast<std::size_t>(b)])] > key[static_cast<std::size_t>(v)]) {
      order[static_cast<std::size_t>(b + 1)] = order[static_cast<std::size_t>(b)];
      --b;
    }
    order[static_cast<std::size_t>(b + 1)] = v;
  }
  constexpr int kLeft = kTotal / 2;

  const std::uint32_t left = allocNode();
  const std::uint32_t right = allocNode();
  const std::uint32_t left_block = nodes_[node].block;  // reused: its content is gathered above
  const std::uint32_t right_block = allocBlock();
  auto fill = [&](std::uint32_t child, std::uint32_t block, int from, int to) {
    LeafBlock& b = blocks_[block];
    for (int s = from; s < to; ++s) {
      const auto src = static_cast<std::size_t>(order[static_cast<std::size_t>(s)]);
      const auto dst = static_cast<std::size_t>(s - from);
      for (int j = 0; j < kMaxDof; ++j) b.coords[static_cast<std::size_t>(j) * kLeafCapacity + dst] = c[static_cast<std::size_t>(j)][src];
      b.index[dst] = idx[src];
    }
    Node& n = nodes_[child];
    n.block = block;
    n.count = static_cast<std::uint32_t>(to - from);
    setLeafBox(n, b);
  };
  fill(left, left_block, 0, kLeft);
  fill(right, right_block, kLeft, kTotal);
  Node& n = nodes_[node];
  n.block = kNone;
  n.left = left;
  n.right = right;
  n.split_dim = dim;
  n.split_value = key[static_cast<std::size_t>(order[kLeft])];
}

void KdTree::collect(std::uint32_t node, bool keep_root, std::uint32_t root) {
  Node& n = nodes_[node];
  if (n.left == kNone) {
    const LeafBlock& b = blocks_[n.block];
    for (std::uint32_t s = 0; s < n.count; ++s) scratch_.push_back(b.index[s]);
    free_blocks_.push_back(n.block);
  } else {
    const std::uint32_t l = n.left;
    const std::uint32_t r = n.right;
    collect(l, keep_root, root);
    collect(r, keep_root, root);
  }
  if (!(keep_root && node == root)) free_nodes_.push_back(node);
}

void KdTree::rebuild(std::uint32_t node) {
  ++rebuilds_;
  scratch_.clear();
  collect(node, true, node);
  const std::size_t n = scratch_.size();
  build(node, 0, n);
}

void KdTree::build(std::uint32_t node, std::size_t begin, std::size_t end) {
  const std::size_t m = end - begin;
  // Tight box of the range.
  std::array<double, kMaxDof> lo;
  std::array<double, kMaxDof> hi;
  lo.fill(kInf);
  hi.fill(-kInf);
  std::array<double, kMaxDof> xn;
  for (std::size_t i = begin; i < end; ++i) {
    normalise(points_.data() + static_cast<std::size_t>(scratch_[i]) * static_cast<std::size_t>(dim_), xn.data());
    for (int j = 0; j < dim_; ++j) {
      const auto u = static_cast<std::size_t>(j);
      lo[u] = std::min(lo[u], xn[u]);
      hi[u] = std::max(hi[u], xn[u]);
    }
  }
  for (int j = dim_; j < kMaxDof; ++j) lo[static_cast<std::size_t>(j)] = hi[static_cast<std::size_t>(j)] = 0.0;

  if (m <= static_cast<std::size_t>(kLeafCapacity)) {
    const std::uint32_t block = allocBlock();
    LeafBlock& b = blocks_[block];
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t s = i - begin;
      normalise(points_.data() + static_cast<std::size_t>(scratch_[i]) * static_cast<std::size_t>(dim_), xn.data());
      for (int j = 0; j < kMaxDof; ++j) b.coords[static_cast<std::size_t>(j) * kLeafCapacity + s] = xn[static_cast<std::size_t>(j)];
      b.index[s] = scratch_[i];
    }
    Node& n = nodes_[node];
    n.lo = lo;
    n.hi = hi;
    n.left = n.right = kNone;
    n.block = block;
    n.count = static_cast<std::uint32_t>(m);
    return;
  }

  int dim = 0;
  double spread = -1.0;
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const double s = metric_.weight(j) * (hi[u] - lo[u]);
    if (s > spread) {
      spread = s;
      dim = j;
    }
  }
  const std::size_t mid = begin + m / 2;
  auto coord = [&](std::uint32_t i) {
    const double x = points_[static_cast<std::size_t>(i) * static_cast<std::size_t>(dim_) + static_cast<std::size_t>(dim)];
    return metric_.wraps(dim) ? wrapAngle(x) : x;
  };
  const auto first = scratch_.begin() + static_cast<std::ptrdiff_t>(begin);
  std::nth_element(first, scratch_.begin() + static_cast<std::ptrdiff_t>(mid),
                   scratch_.begin() + static_cast<std::ptrdiff_t>(end),
                   [&](std::uint32_t a, std::uint32_t b) { return coord(a) < coord(b); });
  const double split = coord(scratch_[mid]);
  const std::uint32_t left = allocNode();
  const std::uint32_t right = allocNode();
  {
    Node& n = nodes_[node];
    n.lo = lo;
    n.hi = hi;
    n.left = left;
    n.right = right;
    n.block = kNone;
    n.count = static_cast<std::uint32_t>(m);
    n.split_dim = dim;
    n.split_value = split;
  }
  build(left, begin, mid);
  build(right, mid, end);
}

int KdTree::depth() const {
  if (root_ == kNone) return 0;
  std::array<std::pair<std::uint32_t, int>, kMaxDepth + 1> stack;
  std::size_t sp = 0;
  stack[sp++] = {root_, 0};
  int deepest = 0;
  while (sp > 0) {
    const auto [id, d] = stack[--sp];
    deepest = std::max(deepest, d);
    const Node& n = nodes_[id];
    if (n.left != kNone) {
      require(sp + 2 <= stack.size(), "depth bound exceeded");
      stack[sp++] = {n.left, d + 1};
      stack[sp++] = {n.right, d + 1};
    }
  }
  return deepest;
}

double KdTree::boxBound(const Node& node, const double* qn) const {
  // Fixed size kMaxDof (padding contributes 0) so Eigen emits unrolled packet code.
  using Dims = Eigen::Array<double, kMaxDof, 1>;
  const Eigen::Map<const Dims> lo(node.lo.data());
  const Eigen::Map<const Dims> hi(node.hi.data());
  const Eigen::Map<const Dims> q(qn);
  const Dims gap = (lo - q).max(q - hi).max(0.0);
  // Wrapped dimension: going the other way round the circle costs period - width - gap (>= 0 since the box and
  // q lie in [-π, π]); on plain dimensions period is +inf and the min is a no-op.
  const Dims circular = gap.min(Eigen::Map<const Dims>(period_.data()) - (hi - lo) - gap);
  return (Eigen::Map<const Dims>(w2_.data()) * circular.square()).sum();
}

bool KdTree::leafDistances(const LeafBlock& block, const double* qn, double worst, double* d2) const {
  return blockDistances(block.coords.data(), qn, w2_.data(), period_.data(), dim_, worst, d2);
}

template <class ResultSet>
void KdTree::search(const double* qn, ResultSet& results) const {
  if (root_ == kNone) return;
  struct Pending {
    std::uint32_t node;
    double bound;
  };
  std::array<Pending, kMaxDepth + 1> stack;
  std::size_t sp = 0;
  std::uint32_t id = root_;
  for (;;) {
    const Node* n = &nodes_[id];
    while (n != nullptr && n->left != kNone) {
      const double bl = boxBound(nodes_[n->left], qn);
      const double br = boxBound(nodes_[n->right], qn);
      // Equal bounds (typically both 0: q inside both boxes): the split plane decides.
      const bool left_first = bl < br || (bl == br && qn[n->split_dim] < n->split_value);
      const std::uint32_t near = left_first ? n->left : n->right;
      const std::uint32_t far = left_first ? n->right : n->left;
      const double b_near = left_first ? bl : br;
      const double b_far = left_first ? br : bl;
      if (b_far < results.worst()) {
        require(sp < stack.size(), "depth bound exceeded on query");
        stack[sp++] = {far, b_far};
      }
      n = b_near < results.worst() ? &nodes_[near] : nullptr;
    }
    if (n != nullptr) {
      const LeafBlock& b = blocks_[n->block];
      std::array<double, kLeafCapacity> d2;
      if (leafDistances(b, qn, results.worst(), d2.data())) {
        for (std::uint32_t s = 0; s < n->count; ++s) {
          if (d2[s] < results.worst()) results.add(b.index[s], d2[s]);
        }
      }
    }
    bool more = false;
    while (sp > 0) {
      const Pending p = stack[--sp];
      if (p.bound < results.worst()) {
        id = p.node;
        more = true;
        break;
      }
    }
    if (!more) return;
  }
}

Neighbor KdTree::nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  checkPoint(q, "nearest", false);
  QueryPoint qn;
  normalise(q.data(), qn.q.data());
  NearestSet set;
  search(qn.q.data(), set);
  return {set.index, std::sqrt(set.best)};
}

void KdTree::kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const {
  checkPoint(q, "kNearest", false);
  out.clear();
  const std::size_t kk = std::min<std::size_t>(k < 0 ? 0 : static_cast<std::size_t>(k), size_);
  if (kk == 0) return;
  out.reserve(kk);
  QueryPoint qn;
  normalise(q.data(), qn.q.data());
  KNearestSet set{&out, kk};
  search(qn.q.data(), set);
  set.finish();
}

void KdTree::radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const {
  checkPoint(q, "radius", false);
  out.clear();
  QueryPoint qn;
  normalise(q.data(), qn.q.data());
  RadiusSet set{&out, radiusBound(r)};
  search(qn.q.data(), set);
  set.finish();
}

}  // namespace duet
