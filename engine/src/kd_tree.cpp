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

// Result sets hold squared distances while searching. worst() bounds what can still enter (inclusive: a point at
// exactly worst() may still win a tie by a lower index); offer() decides exactly, by (distance, index), so the
// result does not depend on the order in which points are offered.
struct NearestSet {
  double best = kInf;
  std::uint32_t index = kNoNeighbor;
  [[nodiscard]] double worst() const { return best; }
  void offer(std::uint32_t i, double d2) {
    if (d2 < best || (d2 == best && i < index)) {
      best = d2;
      index = i;
    }
  }
};

struct KNearestSet {
  std::vector<Neighbor>* out;  // max-heap on (distance, index) while size == k
  std::size_t k;
  double bound = kInf;
  [[nodiscard]] double worst() const { return bound; }
  void offer(std::uint32_t i, double d2) {
    std::vector<Neighbor>& h = *out;
    if (h.size() < k) {
      h.push_back({i, d2});
      std::push_heap(h.begin(), h.end(), lessByDistance);
    } else {
      if (!lessByDistance({i, d2}, h.front())) return;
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
  void offer(std::uint32_t i, double d2) {
    if (d2 < bound) out->push_back({i, d2});
  }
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
constexpr int kBlock = 16;  // LinearScan block (independent of the k-d tree leaf size)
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
      if (d2[s] < results.worst()) results.offer(static_cast<std::uint32_t>(first + s), d2[s]);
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
//
// Float pass (a lower bound, never an answer). Every float below is the round-to-nearest image of a double of the
// exact computation: normalised coordinates c and q, box ends lo and hi, 2π. On dimension j let
// A_j = max(1, |q_j|, M_j), M_j the largest |normalised coordinate| ever inserted there. Each float difference
// |c - q|, lo - q, q - hi, and the wrapped alternatives 2π - |c - q| and 2π - (hi - lo) - gap, is then within
// 50 u A_j of its exact value (u = 2^-24: a few roundings of magnitudes <= 2 A_j + 2π each), far below the slack
// kSlack * A_j that is subtracted (clamped at 0) before squaring: the per-dimension terms never exceed the exact
// ones. The weighted sum of those non-negative terms has relative error <= 20 u with weights rounded toward
// zero (subnormal results add an absolute error < 2^-140). So a float bound lb satisfies
// lb <= exact * scale_ * (1 + 1.2e-6) + 2^-140, and threshold() maps the exact pruning radius w to a float
// >= w * scale_ * (1 + 1e-5) + 1e-37: a point or box whose exact bound is <= w is never pruned. Coordinates,
// queries or weights outside the range where this holds (|value| > 1e18, w² not finite) disable the float
// bounds (they become 0: everything is checked exactly).

namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kSlack = 1e-4;          // per-dimension absolute slack, times A_j (see above)
constexpr double kThresholdRel = 1e-5;   // relative margin of threshold()
constexpr double kThresholdAbs = 1e-37;  // absolute margin of threshold() (subnormal roundings)
constexpr double kFloatRange = 1e18;     // |values| beyond this disable the float pass

// x rounded to float toward zero (x >= 0).
float floatTowardZero(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = std::nextafter(f, 0.0F);
  return f;
}

// x rounded to float toward +inf.
float floatUp(double x) {
  if (!(x <= static_cast<double>(std::numeric_limits<float>::max()))) return kInfF;
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, kInfF);
  return f;
}

constexpr float kPiF = static_cast<float>(std::numbers::pi);
constexpr float kTwoPiF = static_cast<float>(kTwoPi);

// Length of the arc from a counter-clockwise to b (both in [-π, π]), in [0, 2π).
float arcLength(float a, float b) {
  const float t = b - a;
  return t < 0.0F ? t + kTwoPiF : t;
}

// Grows the arc [lo, hi] (see Node) to contain x, at its nearer end; false if it already did.
bool extendArc(float& lo, float& hi, float x) {
  if (lo <= hi ? (x >= lo && x <= hi) : (x >= lo || x <= hi)) return false;  // inside (the common case)
  const float w = arcLength(lo, hi);
  const float t = arcLength(lo, x);
  if (t <= w) return false;
  const bool at_end = t - w <= kTwoPiF - t;
  const float intended = at_end ? t : w + (kTwoPiF - t);
  if (at_end) {
    hi = x;
  } else {
    lo = x;
  }
  // An arc of almost 2π can read as a short one after rounding: take the whole circle then.
  if (arcLength(lo, hi) + 1e-3F < intended) {
    lo = -kPiF;
    hi = kPiF;
  }
  return true;
}

// The smaller of the two arcs starting at a_lo or b_lo that contain both arcs, into (a_lo, a_hi).
void uniteArcs(float& a_lo, float& a_hi, float b_lo, float b_hi) {
  const float wa = arcLength(a_lo, a_hi);
  const float wb = arcLength(b_lo, b_hi);
  const float tb = arcLength(a_lo, b_lo);
  const float ta = arcLength(b_lo, a_lo);
  const float w1 = std::max(wa, tb + wb);  // starting at a_lo
  const float w2 = std::max(wb, ta + wa);  // starting at b_lo
  const float intended = std::min(w1, w2);
  if (w1 <= w2) {
    if (wa < tb + wb) a_hi = b_hi;
  } else {
    const float hi = wb >= ta + wa ? b_hi : a_hi;
    a_lo = b_lo;
    a_hi = hi;
  }
  if (intended >= kTwoPiF || arcLength(a_lo, a_hi) + 1e-3F < intended) {
    a_lo = -kPiF;
    a_hi = kPiF;
  }
}

}  // namespace

KdTree::KdTree(const WeightedWrappedMetric& metric) : metric_(metric), dim_(metric.dimension()) {
  std::array<double, kMaxDof> period{};
  metricArrays(metric_, w2_.data(), period.data());
  double max_w2 = 0.0;
  for (int j = 0; j < dim_; ++j) max_w2 = std::max(max_w2, w2_[static_cast<std::size_t>(j)]);
  if (std::isfinite(max_w2) && max_w2 > 0.0) {
    int e = 0;
    (void)std::frexp(max_w2, &e);   // max_w2 = m * 2^e, m in [0.5, 1)
    scale_ = std::ldexp(1.0, 1 - e);  // max_w2 * scale_ in [1, 2)
  } else {
    weights_ok_ = false;
  }
  float_ok_ = weights_ok_;
  for (int j = 0; j < kMaxDof; ++j) {
    const auto u = static_cast<std::size_t>(j);
    w2f_[u] = weights_ok_ ? floatTowardZero(w2_[u] * scale_) : 0.0F;
    periodf_[u] = period[u] < kInf ? kTwoPiF : kInfF;
    if (period[u] < kInf) wrapped_dims_[static_cast<std::size_t>(wrapped_count_++)] = j;
  }
}

double KdTree::splitKey(int dim, double origin, double x) const {
  // Routing only: correctness never depends on it.
  if (!metric_.wraps(dim)) return x;
  double t = x - origin;
  if (t < 0.0) t += kTwoPi;
  if (t >= kTwoPi) t -= kTwoPi;
  return t;
}

bool KdTree::extendBounds(Bounds& b, const float* x) const {
  // Plain dimensions: min/max over all kMaxDof lanes at once (vector code); wrapped lanes are then restored and
  // grown as arcs one by one.
  using Dims = Eigen::Array<float, kMaxDof, 1>;
  std::array<float, kMaxDof> wrapped_lo;
  std::array<float, kMaxDof> wrapped_hi;
  for (int k = 0; k < wrapped_count_; ++k) {
    const auto u = static_cast<std::size_t>(wrapped_dims_[static_cast<std::size_t>(k)]);
    wrapped_lo[static_cast<std::size_t>(k)] = b.lo[u];
    wrapped_hi[static_cast<std::size_t>(k)] = b.hi[u];
  }
  Eigen::Map<Dims> lo(b.lo.data());
  Eigen::Map<Dims> hi(b.hi.data());
  const Eigen::Map<const Dims> xa(x);
  const bool grew = ((xa < lo) || (xa > hi)).any();
  lo = lo.min(xa);
  hi = hi.max(xa);
  bool changed = false;
  for (int k = 0; k < wrapped_count_; ++k) {
    const auto u = static_cast<std::size_t>(wrapped_dims_[static_cast<std::size_t>(k)]);
    b.lo[u] = wrapped_lo[static_cast<std::size_t>(k)];
    b.hi[u] = wrapped_hi[static_cast<std::size_t>(k)];
    changed = extendArc(b.lo[u], b.hi[u], x[u]) || changed;
  }
  return changed || grew;
}

bool KdTree::insideBox(const Node& node, const float* x) const {
  // Vector form of the containment test on the derived box (the common case on insert: x is inside). A point
  // that rounding puts just outside goes through extendBounds, which then finds it inside.
  using Dims = Eigen::Array<float, kMaxDof, 1>;
  const Dims d = (Eigen::Map<const Dims>(x) - Eigen::Map<const Dims>(node.centre.data())).abs();
  const Dims to_centre = d.min(Eigen::Map<const Dims>(periodf_.data()) - d);
  return (to_centre - Eigen::Map<const Dims>(node.half.data())).maxCoeff() <= 0.0F;
}

void KdTree::deriveBox(std::uint32_t node) {
  const Bounds& b = bounds_[node];
  Node& n = nodes_[node];
  n.centre.fill(0.0F);
  n.half.fill(0.0F);
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (metric_.wraps(j)) {
      const float h = 0.5F * arcLength(b.lo[u], b.hi[u]);
      float c = b.lo[u] + h;
      if (c > kPiF) c -= kTwoPiF;
      n.centre[u] = c;
      n.half[u] = h;
    } else {
      n.centre[u] = 0.5F * b.lo[u] + 0.5F * b.hi[u];
      n.half[u] = 0.5F * b.hi[u] - 0.5F * b.lo[u];
    }
  }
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
  normalised_.reserve(capacity * static_cast<std::size_t>(dim_));
  nodes_.reserve(2 * leaves);
  bounds_.reserve(2 * leaves);
  free_nodes_.reserve(2 * leaves);
  blocks_.reserve(leaves);
  free_blocks_.reserve(leaves);
  scratch_.reserve(capacity);
}

void KdTree::clear() {
  points_.clear();
  normalised_.clear();
  nodes_.clear();
  bounds_.clear();
  free_nodes_.clear();
  blocks_.clear();
  free_blocks_.clear();
  scratch_.clear();
  coord_max_.fill(0.0);
  float_ok_ = weights_ok_;
  root_ = kNone;
  size_ = 0;
  rebuilds_ = 0;
}

void KdTree::normalise(const double* x, double* out) const { normaliseWith(metric_, x, out); }

void KdTree::prepareQuery(const double* qn, FloatQuery& fq) const {
  fq.usable = float_ok_;
  for (int j = 0; j < kMaxDof; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (j >= dim_) {
      fq.q[u] = 0.0F;
      fq.slack[u] = 0.0F;
      continue;
    }
    const double a = std::abs(qn[j]);
    if (!(a <= kFloatRange)) fq.usable = false;  // also NaN
    fq.q[u] = static_cast<float>(qn[j]);
    fq.slack[u] = static_cast<float>(kSlack * std::max({1.0, a, coord_max_[u]}));
  }
}

float KdTree::threshold(double worst, const FloatQuery& fq) const {
  if (!fq.usable) return kInfF;
  return floatUp(worst * scale_ * (1.0 + kThresholdRel) + kThresholdAbs);
}

std::uint32_t KdTree::allocNode() {
  if (!free_nodes_.empty()) {
    const std::uint32_t id = free_nodes_.back();
    free_nodes_.pop_back();
    nodes_[id] = Node{};
    return id;
  }
  nodes_.emplace_back();
  bounds_.emplace_back();
  return static_cast<std::uint32_t>(nodes_.size() - 1);
}

std::uint32_t KdTree::allocBlock() {
  if (!free_blocks_.empty()) {
    const std::uint32_t id = free_blocks_.back();
    free_blocks_.pop_back();
    return id;
  }
  blocks_.emplace_back();
  blocks_.back().coords.fill(0.0F);
  return static_cast<std::uint32_t>(blocks_.size() - 1);
}

void KdTree::writeSlot(LeafBlock& block, int slot, const double* xn, std::uint32_t index) const {
  for (int j = 0; j < kMaxDof; ++j) {
    block.coords[static_cast<std::size_t>(j) * kLeafCapacity + static_cast<std::size_t>(slot)] =
        static_cast<float>(xn[j]);
  }
  block.index[static_cast<std::size_t>(slot)] = index;
}

void KdTree::setLeafBox(std::uint32_t node) {
  const LeafBlock& block = blocks_[nodes_[node].block];
  Bounds& b = bounds_[node];
  b.lo.fill(0.0F);
  b.hi.fill(0.0F);
  std::array<float, kMaxDof> x{};
  for (std::uint32_t s = 0; s < nodes_[node].count; ++s) {
    for (int j = 0; j < dim_; ++j) {
      x[static_cast<std::size_t>(j)] = block.coords[static_cast<std::size_t>(j) * kLeafCapacity + s];
    }
    if (s == 0) {
      b.lo = x;
      b.hi = x;
    } else {
      (void)extendBounds(b, x.data());
    }
  }
  deriveBox(node);
}

std::uint32_t KdTree::insert(const Eigen::Ref<const Eigen::VectorXd>& q) {
  checkPoint(q, "insert", true);
  if (size_ >= kNoNeighbor - 1) throw std::invalid_argument("KdTree::insert: more than 2^32 - 2 points");
  const auto index = static_cast<std::uint32_t>(size_);
  points_.insert(points_.end(), q.data(), q.data() + dim_);
  ++size_;
  std::array<double, kMaxDof> xn;
  normalise(q.data(), xn.data());
  normalised_.insert(normalised_.end(), xn.data(), xn.data() + dim_);
  std::array<float, kMaxDof> xf;
  for (int j = 0; j < kMaxDof; ++j) {
    const auto u = static_cast<std::size_t>(j);
    xf[u] = static_cast<float>(xn[u]);
    const double a = std::abs(xn[u]);
    coord_max_[u] = std::max(coord_max_[u], a);
    if (!(a <= kFloatRange)) float_ok_ = false;
  }

  if (root_ == kNone) {
    root_ = allocNode();
    nodes_[root_].block = allocBlock();
    bounds_[root_].lo = xf;
    bounds_[root_].hi = xf;
  }

  std::array<std::uint32_t, kMaxDepth> path;
  int depth = 0;
  std::uint32_t id = root_;
  for (;;) {
    if (nodes_[id].count == 0 || !insideBox(nodes_[id], xf.data())) {
      if (extendBounds(bounds_[id], xf.data())) deriveBox(id);
    }
    Node& n = nodes_[id];
    ++n.count;
    if (n.left == kNone) break;
    require(depth < kMaxDepth, "depth bound exceeded on insert");
    path[static_cast<std::size_t>(depth++)] = id;
    const double x = splitKey(n.split_dim, n.split_origin, xn[static_cast<std::size_t>(n.split_dim)]);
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
    writeSlot(blocks_[leaf.block], static_cast<int>(leaf.count - 1), xn.data(), index);
  } else {
    splitLeaf(id, index);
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

void KdTree::splitLeaf(std::uint32_t node, std::uint32_t index) {
  constexpr int kTotal = kLeafCapacity + 1;
  // The full leaf plus the new point: indices and (double, normalised) split keys, regathered from the originals.
  std::array<std::uint32_t, kTotal> idx;
  {
    const LeafBlock& b = blocks_[nodes_[node].block];
    for (int s = 0; s < kLeafCapacity; ++s) idx[static_cast<std::size_t>(s)] = b.index[static_cast<std::size_t>(s)];
    idx[kLeafCapacity] = index;
  }
  // Dimension of largest weighted spread (the node box already includes the new point).
  const int dim = widestDimension(bounds_[node]);
  const double origin = splitOrigin(bounds_[node], dim);
  std::array<double, kTotal> key;
  for (int s = 0; s < kTotal; ++s) {
    const double x = normalised_[static_cast<std::size_t>(idx[static_cast<std::size_t>(s)]) * static_cast<std::size_t>(dim_) +
                                 static_cast<std::size_t>(dim)];
    key[static_cast<std::size_t>(s)] = splitKey(dim, origin, x);
  }
  // Rank split: sort slots by that coordinate (insertion sort, 17 elements), lower half left.
  std::array<int, kTotal> order;
  for (int s = 0; s < kTotal; ++s) order[static_cast<std::size_t>(s)] = s;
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
  const std::uint32_t left_block = nodes_[node].block;  // reused: its indices are gathered above
  const std::uint32_t right_block = allocBlock();
  auto fill = [&](std::uint32_t child, std::uint32_t block, int from, int to) {
    LeafBlock& b = blocks_[block];
    for (int s = from; s < to; ++s) {
      const std::uint32_t i = idx[static_cast<std::size_t>(order[static_cast<std::size_t>(s)])];
      writeSlot(b, s - from, normalisedPoint(i), i);
    }
    Node& n = nodes_[child];
    n.block = block;
    n.count = static_cast<std::uint32_t>(to - from);
    setLeafBox(child);
  };
  fill(left, left_block, 0, kLeft);
  fill(right, right_block, kLeft, kTotal);
  Node& n = nodes_[node];
  n.block = kNone;
  n.left = left;
  n.right = right;
  n.split_dim = dim;
  n.split_origin = origin;
  n.split_value = key[static_cast<std::size_t>(order[kLeft])];
}

double KdTree::splitOrigin(const Bounds& b, int dim) const {
  // Wrapped: the point opposite the arc's centre, so the arc sits in the middle of the key range [0, 2π) and no
  // point of it (rounded either way) lands at the far end.
  const auto u = static_cast<std::size_t>(dim);
  if (!metric_.wraps(dim)) return 0.0;
  return static_cast<double>(b.lo[u]) + 0.5 * static_cast<double>(arcLength(b.lo[u], b.hi[u])) - std::numbers::pi;
}

int KdTree::widestDimension(const Bounds& node) const {
  int dim = 0;
  double spread = -1.0;
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const double width = metric_.wraps(j) ? static_cast<double>(arcLength(node.lo[u], node.hi[u]))
                                          : static_cast<double>(node.hi[u]) - static_cast<double>(node.lo[u]);
    const double s = metric_.weight(j) * width;
    if (s > spread) {
      spread = s;
      dim = j;
    }
  }
  return dim;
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
  if (m <= static_cast<std::size_t>(kLeafCapacity)) {
    const std::uint32_t block = allocBlock();
    LeafBlock& b = blocks_[block];
    for (std::size_t i = begin; i < end; ++i) writeSlot(b, static_cast<int>(i - begin), normalisedPoint(scratch_[i]), scratch_[i]);
    Node& n = nodes_[node];
    n.left = n.right = kNone;
    n.block = block;
    n.count = static_cast<std::uint32_t>(m);
    setLeafBox(node);
    return;
  }
  // A box of (a sample of at most kSplitSample points of) the range, to choose the split; routing only, so a
  // sample is enough. The node's own box is then the exact union of its children's.
  constexpr std::size_t kSplitSample = 64;
  const std::size_t stride = std::max<std::size_t>(1, m / kSplitSample);
  Bounds range{};
  std::array<float, kMaxDof> xf{};
  for (std::size_t i = begin; i < end; i += stride) {
    const double* xn = normalisedPoint(scratch_[i]);
    for (int j = 0; j < dim_; ++j) xf[static_cast<std::size_t>(j)] = static_cast<float>(xn[j]);
    if (i == begin) {
      range.lo = xf;
      range.hi = xf;
    } else {
      (void)extendBounds(range, xf.data());
    }
  }
  const int dim = widestDimension(range);
  const double origin = splitOrigin(range, dim);
  const std::size_t mid = begin + m / 2;
  auto coord = [&](std::uint32_t i) { return splitKey(dim, origin, normalisedPoint(i)[dim]); };
  const auto first = scratch_.begin() + static_cast<std::ptrdiff_t>(begin);
  std::nth_element(first, scratch_.begin() + static_cast<std::ptrdiff_t>(mid),
                   scratch_.begin() + static_cast<std::ptrdiff_t>(end),
                   [&](std::uint32_t a, std::uint32_t b) { return coord(a) < coord(b); });
  const double split = coord(scratch_[mid]);
  const std::uint32_t left = allocNode();
  const std::uint32_t right = allocNode();
  build(left, begin, mid);
  build(right, mid, end);
  Bounds& nb = bounds_[node];
  nb = bounds_[left];
  const Bounds& r = bounds_[right];
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (metric_.wraps(j)) {
      uniteArcs(nb.lo[u], nb.hi[u], r.lo[u], r.hi[u]);
    } else {
      nb.lo[u] = std::min(nb.lo[u], r.lo[u]);
      nb.hi[u] = std::max(nb.hi[u], r.hi[u]);
    }
  }
  deriveBox(node);
  Node& n = nodes_[node];
  n.left = left;
  n.right = right;
  n.block = kNone;
  n.count = static_cast<std::uint32_t>(m);
  n.split_dim = dim;
  n.split_origin = origin;
  n.split_value = split;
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

float KdTree::boxBound(const Node& node, const FloatQuery& fq) const {
  if (!fq.usable) return 0.0F;
  // Fixed size kMaxDof (padding contributes 0) so Eigen emits unrolled packet code. Wrapped dimension: the
  // circular distance min(d, 2π - d) to the arc's centre; plain: the period is +inf and the min is a no-op.
  using Dims = Eigen::Array<float, kMaxDof, 1>;
  const Eigen::Map<const Dims> centre(node.centre.data());
  const Eigen::Map<const Dims> half(node.half.data());
  const Eigen::Map<const Dims> q(fq.q.data());
  const Dims d = (q - centre).abs();
  const Dims to_centre = d.min(Eigen::Map<const Dims>(periodf_.data()) - d);
  const Dims safe = (to_centre - half - Eigen::Map<const Dims>(fq.slack.data())).max(0.0F);
  return (Eigen::Map<const Dims>(w2f_.data()) * safe.square()).sum();
}

bool KdTree::leafBounds(const LeafBlock& block, const FloatQuery& fq, float thr, float* lb) const {
  using Lanes = Eigen::Array<float, kLeafCapacity, 1>;  // fixed size: Eigen emits unrolled packet code
  Eigen::Map<Lanes> out(lb);
  if (!fq.usable) {
    out.setZero();
    return true;
  }
  Lanes acc = Lanes::Zero();
  auto accumulate = [&](int from, int to) {
    for (int j = from; j < to; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const Eigen::Map<const Lanes> c(block.coords.data() + u * kLeafCapacity);
      Lanes d = (c - fq.q[u]).abs();
      if (periodf_[u] < kInfF) d = d.min(periodf_[u] - d);
      acc += w2f_[u] * (d - fq.slack[u]).max(0.0F).square();
    }
  };
  const int half = dim_ / 2;
  accumulate(0, half);
  if (acc.minCoeff() > thr) return false;
  accumulate(half, dim_);
  out = acc;
  return true;
}

double KdTree::exactSquaredDistance(std::uint32_t index, const double* qn) const {
  // Same operations in the same order as blockDistances (LinearScan), so the result is bit-identical.
  const double* x = normalisedPoint(index);
  double sum = 0.0;
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (metric_.wraps(j)) {
      const double d = std::abs(x[j] - qn[j]);
      const double m = std::min(d, kTwoPi - d);
      sum += w2_[u] * (m * m);
    } else {
      const double d = x[j] - qn[j];
      sum += w2_[u] * (d * d);
    }
  }
  return sum;
}

template <class ResultSet>
void KdTree::search(const double* qn, ResultSet& results) const {
  if (root_ == kNone) return;
  FloatQuery fq;
  prepareQuery(qn, fq);
  float thr = threshold(results.worst(), fq);
  struct Pending {
    std::uint32_t node;
    float bound;
  };
  std::array<Pending, kMaxDepth + 1> stack;
  std::size_t sp = 0;
  std::uint32_t id = root_;
  for (;;) {
    const Node* n = &nodes_[id];
    while (n != nullptr && n->left != kNone) {
      const float bl = boxBound(nodes_[n->left], fq);
      const float br = boxBound(nodes_[n->right], fq);
      // Equal bounds (typically both 0: q inside both boxes): the split plane decides.
      const bool left_first = bl < br || (bl == br && qn[n->split_dim] < n->split_value);
      const std::uint32_t near = left_first ? n->left : n->right;
      const std::uint32_t far = left_first ? n->right : n->left;
      const float b_near = left_first ? bl : br;
      const float b_far = left_first ? br : bl;
      if (!(b_far > thr)) {
        require(sp < stack.size(), "depth bound exceeded on query");
        stack[sp++] = {far, b_far};
      }
      n = !(b_near > thr) ? &nodes_[near] : nullptr;
    }
    if (n != nullptr) {
      const LeafBlock& b = blocks_[n->block];
      std::array<float, kLeafCapacity> lb;
      if (leafBounds(b, fq, thr, lb.data())) {
        for (std::uint32_t s = 0; s < n->count; ++s) {
          if (lb[s] > thr) continue;
          const std::uint32_t i = b.index[s];
          const double d2 = exactSquaredDistance(i, qn);
          if (d2 <= results.worst() && d2 < kInf) {
            results.offer(i, d2);
            thr = threshold(results.worst(), fq);
          }
        }
      }
    }
    bool more = false;
    while (sp > 0) {
      const Pending p = stack[--sp];
      if (!(p.bound > thr)) {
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
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  NearestSet set;
  search(qn.data(), set);
  return {set.index, std::sqrt(set.best)};
}

void KdTree::kNearest(const Eigen::Ref<const Eigen::VectorXd>& q, int k, std::vector<Neighbor>& out) const {
  checkPoint(q, "kNearest", false);
  out.clear();
  const std::size_t kk = std::min<std::size_t>(k < 0 ? 0 : static_cast<std::size_t>(k), size_);
  if (kk == 0) return;
  out.reserve(kk);
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  KNearestSet set{&out, kk};
  search(qn.data(), set);
  set.finish();
}

void KdTree::radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const {
  checkPoint(q, "radius", false);
  out.clear();
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  RadiusSet set{&out, radiusBound(r)};
  search(qn.data(), set);
  set.finish();
}

}  // namespace duet
