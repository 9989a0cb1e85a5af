#include "duet/engine/kd_tree.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

// Run-time dispatched AVX-512 kernels (GCC/clang on x86-64 only; the portable kernels are always built).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define DUET_KD_AVX512 1
// GCC 12's AVX-512 intrinsics self-initialise their "undefined" pass-through operands, which
// -Wmaybe-uninitialized reports wherever they are inlined (fixed in GCC 13): silenced for that header only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#else
#include <immintrin.h>
#endif
#define DUET_KD_AVX512_TARGET __attribute__((target("avx512f")))
#else
#define DUET_KD_AVX512 0
#endif
#if defined(__GNUC__) || defined(__clang__)
#define DUET_KD_ALWAYS_INLINE __attribute__((always_inline)) inline
#define DUET_KD_NOINLINE __attribute__((noinline))
#else
#define DUET_KD_ALWAYS_INLINE inline
#define DUET_KD_NOINLINE
#endif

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

// What a search visited: NoCount (every query; its calls compile to nothing) or Count (nearest(q, stats)).
struct NoCount {
  void wide(std::uint32_t /*slots*/, int /*rows*/) {}
  void leaf(int /*rows*/) {}
  void exact() {}
  void pushes(std::uint32_t /*n*/) {}
  void popPruned() {}
};
struct Count {
  KdTree::QueryStats* stats;
  void wide(std::uint32_t slots, int rows) {
    ++stats->wide_steps;
    stats->wide_slots += slots;
    stats->wide_rows += static_cast<std::uint64_t>(rows);
  }
  void leaf(int rows) {
    ++stats->leaves;
    stats->leaf_rows += static_cast<std::uint64_t>(rows);
  }
  void exact() { ++stats->exact_checks; }
  void pushes(std::uint32_t n) { stats->pushes += n; }
  void popPruned() { ++stats->pops_pruned; }
};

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
// exact computation: normalised coordinates c and q (or c + 2π, q + 2π in frame 1), box ends lo and hi, 2π. On
// dimension j let A_j = max(1, |q_j|, M_j), M_j the largest |normalised coordinate| ever inserted there. Each float
// difference |c - q|, lo - q, q - hi, and the wrapped alternatives 2π - |c - q| and 2π - (hi - lo) - gap, is then
// within 50 u A_j of its exact value (u = 2^-24: a few roundings of magnitudes <= 2 A_j + 4π each), far below the
// slack kSlack * A_j that is subtracted (clamped at 0) before squaring: the per-dimension terms never exceed the
// exact ones. The weighted sum of those non-negative terms has relative error <= 20 u with weights rounded toward
// zero (subnormal results add an absolute error < 2^-140). So a float bound lb satisfies
// lb <= exact * scale_ * (1 + 1.2e-6) + 2^-140, and threshold() maps the exact pruning radius w to a float
// >= w * scale_ * (1 + 1e-5) + 1e-37: a point or box whose exact bound is <= w is never pruned. Coordinates,
// queries or weights outside the range where this holds (|value| > 1e18, w² not finite) disable the float
// bounds (they become 0: everything is checked exactly).
//
// Frames (wrapped dimensions only). A box end is a float image of a stored normalised coordinate x in frame 0
// (x itself, in [-π, π]) or in frame 1 (x + 2π if x < 0, else x: in [0, 2π)). Each node chooses its frame per
// wrapped dimension when it is created from known points (leaf split, rebuild): the one giving the shorter
// interval, so a cluster straddling ±π (short in frame 1) no longer gets a whole-circle box. Insertion then only
// grows the interval by min/max in that fixed frame (vector min/max; wrapped lanes of a frame-1 node shifted
// first). Queries need no frame bits: for any real q and interval [lo, hi] of width w < 2π, with
// g = max(lo - q, q - hi, 0), the value min(g, 2π - w - g), clamped at 0, never exceeds the circular distance from
// q to the arc the interval represents (the k = 0 image of q gives g; an image q ± 2π beyond the far end gives
// 2π - w - g; one inside the interval makes 2π - w - g <= 0). It is exact when q and the interval lie in one
// window of width 2π, which holds for frame 0 and, in practice, for frame 1 (a frame-1 interval starts at a
// non-negative point, and q < 0 then reads as q + 2π >= π).

namespace {

constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr double kSlack = 1e-4;          // per-dimension absolute slack, times A_j (see above)
constexpr double kThresholdRel = 1e-5;   // relative margin of threshold()
constexpr double kThresholdAbs = 1e-37;  // absolute margin of threshold() (subnormal roundings)
constexpr double kFloatRange = 1e18;     // |values| beyond this disable the float pass
constexpr float kTwoPiF = static_cast<float>(kTwoPi);
using Dims = Eigen::Array<float, kMaxDof, 1>;  // fixed size: Eigen emits unrolled packet code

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

}  // namespace

KdTree::KdTree(const WeightedWrappedMetric& metric)
    : metric_(metric), dim_(metric.dimension()), kernel_(bestKernel()) {
  std::array<double, kMaxDof> period{};
  metricArrays(metric_, w2_.data(), period.data());
  double max_w2 = 0.0;
  for (int j = 0; j < dim_; ++j) max_w2 = std::max(max_w2, w2_[static_cast<std::size_t>(j)]);
  if (std::isfinite(max_w2) && max_w2 > 0.0) {
    int e = 0;
    (void)std::frexp(max_w2, &e);     // max_w2 = m * 2^e, m in [0.5, 1)
    scale_ = std::ldexp(1.0, 1 - e);  // max_w2 * scale_ in [1, 2)
  } else {
    weights_ok_ = false;
  }
  float_ok_ = weights_ok_;
  for (int j = 0; j < kMaxDof; ++j) {
    const auto u = static_cast<std::size_t>(j);
    w2f_[u] = weights_ok_ ? floatTowardZero(w2_[u] * scale_) : 0.0F;
    periodf_[u] = period[u] < kInf ? kTwoPiF : kInfF;
    shiftf_[u] = period[u] < kInf ? kTwoPiF : 0.0F;
    if (period[u] < kInf) wrap_bits_ |= 1U << static_cast<unsigned>(j);
  }
}

const char* to_string(NeighborKernel kernel) {
  switch (kernel) {
    case NeighborKernel::kPortable:
      return "portable";
    case NeighborKernel::kAvx512:
      return "avx512";
  }
  return "unknown";
}

bool KdTree::kernelAvailable(NeighborKernel kernel) {
  switch (kernel) {
    case NeighborKernel::kPortable:
      return true;
    case NeighborKernel::kAvx512:
#if DUET_KD_AVX512
    {
      static const bool kHas = [] {
        __builtin_cpu_init();  // also valid before static constructors have run
        return __builtin_cpu_supports("avx512f") != 0;
      }();
      return kHas;
    }
#else
      return false;
#endif
  }
  return false;
}

NeighborKernel KdTree::bestKernel() {
  return kernelAvailable(NeighborKernel::kAvx512) ? NeighborKernel::kAvx512 : NeighborKernel::kPortable;
}

void KdTree::setKernel(NeighborKernel kernel) {
  if (!kernelAvailable(kernel)) {
    throw std::invalid_argument(std::string("KdTree::setKernel: kernel ") + to_string(kernel) +
                                " is not available on this CPU or build");
  }
  kernel_ = kernel;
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
  // has at most max(1, 2n / kLeafCapacity) leaves; nodes come in sibling pairs (the root in a pair of its own).
  const std::size_t leaves = std::max<std::size_t>(1, 2 * capacity / kLeafCapacity + 1);
  const std::size_t pairs = leaves + 1;
  points_.reserve(capacity * static_cast<std::size_t>(dim_));
  normalised_.reserve(capacity * static_cast<std::size_t>(dim_));
  pointsf_.reserve(capacity);
  nodes_.reserve(2 * pairs);
  boxes_.reserve(2 * pairs);
  free_pairs_.reserve(pairs);
  blocks_.reserve(leaves);
  free_blocks_.reserve(leaves);
  scratch_.reserve(capacity);
  // A wide node with s frontier slots covers s - 1 internal nodes (s >= 2), so there are fewer wide nodes than
  // leaves.
  wides_.reserve(leaves);
  free_wides_.reserve(leaves);
}

void KdTree::clear() {
  points_.clear();
  normalised_.clear();
  pointsf_.clear();
  nodes_.clear();
  boxes_.clear();
  free_pairs_.clear();
  blocks_.clear();
  free_blocks_.clear();
  scratch_.clear();
  wides_.clear();
  free_wides_.clear();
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

std::uint32_t KdTree::allocPair() {
  if (!free_pairs_.empty()) {
    const std::uint32_t id = free_pairs_.back();
    free_pairs_.pop_back();
    nodes_[id] = Node{};
    nodes_[id + 1] = Node{};
    return id;
  }
  nodes_.emplace_back();
  nodes_.emplace_back();
  boxes_.emplace_back();
  boxes_.emplace_back();
  return static_cast<std::uint32_t>(nodes_.size() - 2);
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

std::uint32_t KdTree::allocWide() {
  if (!free_wides_.empty()) {
    const std::uint32_t id = free_wides_.back();
    free_wides_.pop_back();
    return id;
  }
  Wide& w = wides_.emplace_back();
  w.lo.fill(0.0F);
  w.hi.fill(0.0F);
  return static_cast<std::uint32_t>(wides_.size() - 1);
}

void KdTree::writeMirror(std::uint32_t node) {
  const std::uint32_t mirror = nodes_[node].mirror;
  if (mirror == kNone) return;
  Wide& w = wides_[mirror / kWideSlots];
  const std::size_t slot = mirror % kWideSlots;
  const Box& b = boxes_[node];
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    w.lo[u * kWideSlots + slot] = b.lo[u];
    w.hi[u * kWideSlots + slot] = b.hi[u];
  }
}

void KdTree::makeWide(std::uint32_t node) {
  const std::uint32_t w = allocWide();
  wides_[w].slots = 0;
  nodes_[node].wide = w;
  refreshWide(node);
}

void KdTree::refreshWide(std::uint32_t node) {
  const std::uint32_t w = nodes_[node].wide;
  // The previous frontier loses its mirrors first (some of its nodes may now be interior or freed).
  for (std::uint32_t s = 0; s < wides_[w].slots; ++s) nodes_[wides_[w].child[s]].mirror = kNone;
  // The frontier: a cut of the subtree found breadth first, expanding every internal node that is not itself a
  // wide node while the cut has room (a node's expansion adds one slot). Wide nodes below stay frontier nodes, so
  // their own frontiers remain valid.
  std::array<std::uint32_t, kWideSlots> front{};
  std::array<std::uint32_t, kWideSlots> next{};
  std::size_t count = 1;
  front[0] = node;
  for (bool expanded = true; expanded && count < static_cast<std::size_t>(kWideSlots);) {
    expanded = false;
    std::size_t m = 0;
    std::size_t room = static_cast<std::size_t>(kWideSlots) - count;
    for (std::size_t i = 0; i < count; ++i) {
      const Node& n = nodes_[front[i]];
      if (n.children != kNone && (n.wide == kNone || front[i] == node) && room > 0) {
        next[m++] = n.children;
        next[m++] = n.children + 1;
        --room;
        expanded = true;
      } else {
        next[m++] = front[i];
      }
    }
    front = next;
    count = m;
  }
  wides_[w].slots = static_cast<std::uint32_t>(count);
  for (std::size_t s = 0; s < count; ++s) {
    wides_[w].child[s] = front[s];
    nodes_[front[s]].mirror = w * static_cast<std::uint32_t>(kWideSlots) + static_cast<std::uint32_t>(s);
    writeMirror(front[s]);
  }
  for (std::size_t s = 0; s < count; ++s) {
    const Node& n = nodes_[front[s]];
    if (n.children != kNone && n.wide == kNone) makeWide(front[s]);
  }
}

void KdTree::writeSlot(LeafBlock& block, int slot, std::uint32_t index) const {
  const float* x = pointsf_[index].data();
  for (int j = 0; j < kMaxDof; ++j) {
    block.coords[static_cast<std::size_t>(j) * kLeafCapacity + static_cast<std::size_t>(slot)] = x[j];
  }
  block.index[static_cast<std::size_t>(slot)] = index;
}

void KdTree::boxOfRange(std::uint32_t node, const std::uint32_t* idx, std::size_t count) {
  // Frame 0 over all lanes in vector form; frame 1 only on the wrapped dimensions (plain lanes: the same).
  std::array<int, kMaxDof> wrapped;
  int nw = 0;
  for (int j = 0; j < dim_; ++j) {
    if (shiftf_[static_cast<std::size_t>(j)] != 0.0F) wrapped[static_cast<std::size_t>(nw++)] = j;
  }
  Dims lo0 = Dims::Constant(kInfF);
  Dims hi0 = Dims::Constant(-kInfF);
  FloatPoint lo1;
  FloatPoint hi1;
  lo1.fill(kInfF);
  hi1.fill(-kInfF);
  for (std::size_t i = 0; i < count; ++i) {
    const FloatPoint& p = pointsf_[idx[i]];
    const Eigen::Map<const Dims> x(p.data());
    lo0 = lo0.min(x);
    hi0 = hi0.max(x);
    for (int k = 0; k < nw; ++k) {
      const auto u = static_cast<std::size_t>(wrapped[static_cast<std::size_t>(k)]);
      const float x1 = p[u] < 0.0F ? p[u] + kTwoPiF : p[u];
      lo1[u] = std::min(lo1[u], x1);
      hi1[u] = std::max(hi1[u], x1);
    }
  }
  Box& box = boxes_[node];
  Eigen::Map<Dims>(box.lo.data()) = lo0;
  Eigen::Map<Dims>(box.hi.data()) = hi0;
  std::uint16_t frames = 0;
  for (int k = 0; k < nw; ++k) {
    const auto u = static_cast<std::size_t>(wrapped[static_cast<std::size_t>(k)]);
    if (hi1[u] - lo1[u] < box.hi[u] - box.lo[u]) {  // ties: frame 0
      box.lo[u] = lo1[u];
      box.hi[u] = hi1[u];
      frames = static_cast<std::uint16_t>(frames | (1U << u));
    }
  }
  nodes_[node].frames = frames;
}

void KdTree::setLeafBox(std::uint32_t node) {
  const LeafBlock& block = blocks_[nodes_[node].block];
  boxOfRange(node, block.index.data(), nodes_[node].count);
}

double KdTree::splitKey(std::uint32_t node, double x) const {
  // Routing only: correctness never depends on it. Wrapped dimensions: the coordinate in the node's frame.
  const Node& n = nodes_[node];
  return n.split_frame != 0 && x < 0.0 ? x + kTwoPi : x;
}

int KdTree::widestDimension(std::uint32_t node) const {
  const Box& b = boxes_[node];
  int dim = 0;
  double spread = -1.0;
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const double s = metric_.weight(j) * (static_cast<double>(b.hi[u]) - static_cast<double>(b.lo[u]));
    if (s > spread) {
      spread = s;
      dim = j;
    }
  }
  return dim;
}

void KdTree::setSplit(std::uint32_t node, int dim) {
  Node& n = nodes_[node];
  n.split_dim = static_cast<std::uint8_t>(dim);
  n.split_frame = static_cast<std::uint8_t>((n.frames >> static_cast<unsigned>(dim)) & 1U);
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
  FloatPoint& xf = pointsf_.emplace_back();
  for (int j = 0; j < kMaxDof; ++j) {
    const auto u = static_cast<std::size_t>(j);
    xf[u] = static_cast<float>(xn[u]);
    const double a = std::abs(xn[u]);
    coord_max_[u] = std::max(coord_max_[u], a);
    if (!(a <= kFloatRange)) float_ok_ = false;
  }
  const Eigen::Map<const Dims> x0(xf.data());

  if (root_ == kNone) {
    root_ = allocPair();
    nodes_[root_].block = allocBlock();
    boxes_[root_].lo = xf;
    boxes_[root_].hi = xf;
  }

  std::array<std::uint32_t, kMaxDepth> path;
  int depth = 0;
  std::uint32_t id = root_;
  for (;;) {
    Node& n = nodes_[id];
    Eigen::Map<Dims> lo(boxes_[id].lo.data());
    Eigen::Map<Dims> hi(boxes_[id].hi.data());
    if (n.frames == 0) {
      lo = lo.min(x0);
      hi = hi.max(x0);
    } else {
      FloatPoint xs = xf;  // the point in this node's frames
      for (unsigned f = n.frames; f != 0; f &= f - 1) {
        const auto u = static_cast<std::size_t>(std::countr_zero(f));
        if (xs[u] < 0.0F) xs[u] += kTwoPiF;
      }
      const Eigen::Map<const Dims> x(xs.data());
      lo = lo.min(x);
      hi = hi.max(x);
    }
    writeMirror(id);  // the frontier copy of the box, if any (a plain copy is cheaper than copying changes only)
    ++n.count;
    if (n.children == kNone) break;
    require(depth < kMaxDepth, "depth bound exceeded on insert");
    path[static_cast<std::size_t>(depth++)] = id;
    const double key = splitKey(id, xn[n.split_dim]);
    const std::uint32_t l = n.children;
    if (key < n.split_value) {
      id = l;
    } else if (key > n.split_value) {
      id = l + 1;
    } else {
      id = nodes_[l].count <= nodes_[l + 1].count ? l : l + 1;
    }
  }

  // The wide node whose frontier region holds the node at path depth d: the nearest wide node above it (the root,
  // when internal, is one).
  auto wideAbove = [&](int d) {
    int i = d - 1;
    while (nodes_[path[static_cast<std::size_t>(i)]].wide == kNone) {
      --i;
      require(i >= 0, "internal root without a wide node");
    }
    return path[static_cast<std::size_t>(i)];
  };
  Node& leaf = nodes_[id];
  if (leaf.count <= static_cast<std::uint32_t>(kLeafCapacity)) {
    writeSlot(blocks_[leaf.block], static_cast<int>(leaf.count - 1), index);
  } else {
    splitLeaf(id, index);
    const std::uint32_t mirror = nodes_[id].mirror;  // kNone only for the root
    const std::uint32_t wid = mirror == kNone ? kNone : mirror / kWideSlots;
    if (wid == kNone || wides_[wid].slots == static_cast<std::uint32_t>(kWideSlots)) {
      makeWide(id);  // a new wide node with the two new leaves; its slot in the wide node above is unchanged
    } else {
      // The leaf's slot becomes its two children.
      const std::uint32_t left = nodes_[id].children;
      nodes_[id].mirror = kNone;
      wides_[wid].child[mirror % kWideSlots] = left;
      nodes_[left].mirror = mirror;
      const std::uint32_t added = wides_[wid].slots++;
      wides_[wid].child[added] = left + 1;
      nodes_[left + 1].mirror = wid * static_cast<std::uint32_t>(kWideSlots) + added;
      writeMirror(left);
      writeMirror(left + 1);
    }
  }

  // Scapegoat rule: rebuild the highest subtree on the path whose larger child is too heavy.
  for (int i = 0; i < depth; ++i) {
    const std::uint32_t node = path[static_cast<std::size_t>(i)];
    const Node& n = nodes_[node];
    if (n.count < kMinBalancedSize) break;  // counts only decrease down the path
    const std::uint32_t heavier = std::max(nodes_[n.children].count, nodes_[n.children + 1].count);
    if (static_cast<double>(heavier) > kBalance * static_cast<double>(n.count)) {
      const bool was_wide = n.wide != kNone;
      rebuild(node);  // frees the wide nodes inside the subtree, the node's own included
      if (was_wide) {
        makeWide(node);
        writeMirror(node);  // its box was recomputed
      } else {
        refreshWide(wideAbove(i));  // that wide node's frontier changed shape
      }
      break;
    }
  }
  return index;
}

void KdTree::splitLeaf(std::uint32_t node, std::uint32_t index) {
  constexpr int kTotal = kLeafCapacity + 1;
  // The full leaf plus the new point: indices and (double, normalised) split keys.
  std::array<std::uint32_t, kTotal> idx;
  {
    const LeafBlock& b = blocks_[nodes_[node].block];
    for (int s = 0; s < kLeafCapacity; ++s) idx[static_cast<std::size_t>(s)] = b.index[static_cast<std::size_t>(s)];
    idx[kLeafCapacity] = index;
  }
  // Dimension of largest weighted spread (the node box already includes the new point).
  const int dim = widestDimension(node);
  setSplit(node, dim);
  std::array<double, kTotal> key;
  for (int s = 0; s < kTotal; ++s) key[static_cast<std::size_t>(s)] = splitKey(node, normalisedPoint(idx[static_cast<std::size_t>(s)])[dim]);
  // Rank split: sort slots by that coordinate (insertion sort), lower half left.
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

  const std::uint32_t left = allocPair();
  const std::uint32_t left_block = nodes_[node].block;  // reused: its indices are gathered above
  const std::uint32_t right_block = allocBlock();
  auto fill = [&](std::uint32_t child, std::uint32_t block, int from, int to) {
    LeafBlock& b = blocks_[block];
    for (int s = from; s < to; ++s) writeSlot(b, s - from, idx[static_cast<std::size_t>(order[static_cast<std::size_t>(s)])]);
    Node& n = nodes_[child];
    n.block = block;
    n.count = static_cast<std::uint32_t>(to - from);
    setLeafBox(child);
  };
  fill(left, left_block, 0, kLeft);
  fill(left + 1, right_block, kLeft, kTotal);
  Node& n = nodes_[node];
  n.block = kNone;
  n.children = left;
  n.split_value = key[static_cast<std::size_t>(order[kLeft])];
}

void KdTree::collect(std::uint32_t node) {
  const Node& n = nodes_[node];
  if (n.children == kNone) {
    const LeafBlock& b = blocks_[n.block];
    for (std::uint32_t s = 0; s < n.count; ++s) scratch_.push_back(b.index[s]);
    free_blocks_.push_back(n.block);
  } else {
    const std::uint32_t l = n.children;
    if (n.wide != kNone) {
      free_wides_.push_back(n.wide);
      nodes_[node].wide = kNone;
    }
    collect(l);
    collect(l + 1);
    free_pairs_.push_back(l);
  }
}

void KdTree::rebuild(std::uint32_t node) {
  ++rebuilds_;
  scratch_.clear();
  collect(node);
  const std::size_t n = scratch_.size();
  build(node, 0, n);
}

void KdTree::build(std::uint32_t node, std::size_t begin, std::size_t end) {
  const std::size_t m = end - begin;
  Node& n0 = nodes_[node];
  n0.count = static_cast<std::uint32_t>(m);
  if (m <= static_cast<std::size_t>(kLeafCapacity)) {
    const std::uint32_t block = allocBlock();
    LeafBlock& b = blocks_[block];
    for (std::size_t i = begin; i < end; ++i) writeSlot(b, static_cast<int>(i - begin), scratch_[i]);
    Node& n = nodes_[node];
    n.children = kNone;
    n.block = block;
    setLeafBox(node);
    return;
  }
  boxOfRange(node, scratch_.data() + begin, m);
  const int dim = widestDimension(node);
  setSplit(node, dim);
  const std::size_t mid = begin + m / 2;
  const bool frame1 = nodes_[node].split_frame != 0;
  const double* base = normalised_.data() + dim;
  const auto stride = static_cast<std::size_t>(dim_);
  auto coord = [base, stride, frame1](std::uint32_t i) {
    const double x = base[static_cast<std::size_t>(i) * stride];
    return frame1 && x < 0.0 ? x + kTwoPi : x;
  };
  const auto first = scratch_.begin() + static_cast<std::ptrdiff_t>(begin);
  std::nth_element(first, scratch_.begin() + static_cast<std::ptrdiff_t>(mid),
                   scratch_.begin() + static_cast<std::ptrdiff_t>(end),
                   [&](std::uint32_t a, std::uint32_t b) { return coord(a) < coord(b); });
  const double split = coord(scratch_[mid]);
  const std::uint32_t left = allocPair();
  {
    Node& n = nodes_[node];
    n.children = left;
    n.block = kNone;
    n.split_value = split;
  }
  build(left, begin, mid);
  build(left + 1, mid, end);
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
    if (n.children != kNone) {
      require(sp + 2 <= stack.size(), "depth bound exceeded");
      stack[sp++] = {n.children, d + 1};
      stack[sp++] = {n.children + 1, d + 1};
    }
  }
  return deepest;
}

void KdTree::wideBounds(const Wide& w, const FloatQuery& fq, float* lb) const {
  // Per frontier slot, the box bound: on a wrapped dimension the circular distance min(gap, 2π - (hi - lo) - gap)
  // to the interval, valid for any frame (see above; a negative value, q inside the interval shifted by 2π, is
  // clamped to 0); plain: the period is +inf and the min is a no-op. Lanes beyond w.slots are finite garbage.
  using Lanes = Eigen::Array<float, kWideSlots, 1>;  // fixed size: Eigen emits unrolled packet code
  Lanes acc = Lanes::Zero();
  for (int j = 0; j < dim_; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const Eigen::Map<const Lanes> lo(w.lo.data() + u * kWideSlots);
    const Eigen::Map<const Lanes> hi(w.hi.data() + u * kWideSlots);
    const Lanes gap = (lo - fq.q[u]).max(fq.q[u] - hi).max(0.0F);
    const Lanes circular = gap.min(periodf_[u] - (hi - lo) - gap);
    acc += w2f_[u] * (circular - fq.slack[u]).max(0.0F).square();
  }
  Eigen::Map<Lanes> out(lb);
  out = acc;
}

bool KdTree::leafBounds(const LeafBlock& block, const FloatQuery& fq, float thr, float* lb) const {
  using Lanes = Eigen::Array<float, kLeafCapacity, 1>;  // fixed size: Eigen emits unrolled packet code
  Eigen::Map<Lanes> out(lb);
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

DUET_KD_NOINLINE double KdTree::exactSquaredDistance(std::uint32_t index, const double* qn) const {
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

// The search loop, written once over a kernel type that supplies:
//   wideBounds(tree, ctx, wide, fq, thr, wb): the frontier box bounds into wb and the mask of slots < wide.slots
//     whose bound is <= thr;
//   widePick(wb, mask, wide, stack_node, stack_bound, sp): the slot of mask with the smallest bound (lowest slot on
//     ties) is returned, the others are pushed in slot order;
//   leafBounds(tree, block, count, fq, thr, lb): the slot bounds into lb and the mask of slots < count whose
//     bound is <= thr (0: none; the caller then skips the leaf);
//   exact(tree, index, qn): the exact squared distance, bit-identical to LinearScan's.
// Kernel functions for a wider instruction set carry its target attribute; run() is inlined into a wrapper with
// the same attribute, so the whole loop is compiled for that set. The portable exact re-check
// (exactSquaredDistance) is never inlined: it stays compiled for the baseline, where no contraction to fused
// multiply-adds can change its result; the AVX-512 one computes the same per-dimension terms with vector
// instructions (fusion blocked) and sums them in the same order, so every kernel returns LinearScan's bits.
struct KdTree::Search {
  struct Portable {
    struct Context {};
    static Context context(const KdTree& /*t*/, const FloatQuery& /*fq*/) { return {}; }
    static std::uint32_t wideBounds(const KdTree& t, const Context& /*ctx*/, const Wide& w, const FloatQuery& fq,
                                    float thr, float* wb, int& rows) {
      t.wideBounds(w, fq, wb);
      rows = t.dim_;
      std::uint32_t mask = 0;
      for (std::uint32_t s = 0; s < w.slots; ++s) mask |= static_cast<std::uint32_t>(!(wb[s] > thr)) << s;
      return mask;
    }
    // Continues into the slot of smallest bound (the lowest such slot) and pushes the other slots of `mask` ordered
    // so that they pop by ascending (bound, slot): slot i goes to position #{j : (b_j, j) > (b_i, i)}.
    static std::uint32_t widePick(const float* wb, std::uint32_t mask, const Wide& w, std::uint32_t* stack_node,
                                  float* stack_bound, std::size_t& sp) {
      int best = std::countr_zero(mask);
      for (std::uint32_t m = mask & (mask - 1U); m != 0; m &= m - 1U) {
        const int s = std::countr_zero(m);
        if (wb[s] < wb[best]) best = s;
      }
      const std::uint32_t rest = mask & ~(1U << static_cast<unsigned>(best));
      for (std::uint32_t m = rest; m != 0; m &= m - 1U) {
        const int i = std::countr_zero(m);
        std::size_t pos = 0;
        for (std::uint32_t o = rest; o != 0; o &= o - 1U) {
          const int j = std::countr_zero(o);
          pos += static_cast<std::size_t>(wb[j] > wb[i] || (wb[j] == wb[i] && j > i));
        }
        stack_node[sp + pos] = w.child[static_cast<std::size_t>(i)];
        stack_bound[sp + pos] = wb[i];
      }
      sp += static_cast<std::size_t>(std::popcount(rest));
      return w.child[static_cast<std::size_t>(best)];
    }
    static std::uint32_t leafBounds(const KdTree& t, const LeafBlock& block, std::uint32_t count,
                                    const FloatQuery& fq, float thr, float* lb, int& rows) {
      rows = t.dim_ / 2;
      if (!t.leafBounds(block, fq, thr, lb)) return 0;
      rows = t.dim_;
      std::uint32_t mask = 0;
      for (std::uint32_t s = 0; s < count; ++s) mask |= static_cast<std::uint32_t>(!(lb[s] > thr)) << s;
      return mask;
    }
    static double exact(const KdTree& t, std::uint32_t index, const double* qn) {
      return t.exactSquaredDistance(index, qn);
    }
  };
#if DUET_KD_AVX512
  struct Avx512 {
    struct Context {};
    DUET_KD_AVX512_TARGET static Context context(const KdTree& /*t*/, const FloatQuery& /*fq*/) { return {}; }
    // The float pass of wideBounds on 16 slots at once (one register per frontier row), two accumulators.
    DUET_KD_AVX512_TARGET static std::uint32_t wideBounds(const KdTree& t, const Context& /*ctx*/, const Wide& w,
                                                          const FloatQuery& fq, float thr, float* wb, int& rows) {
      rows = t.dim_;
      static_assert(kWideSlots == 16, "the AVX-512 wide kernel holds one frontier row per register");
      const __m512 zero = _mm512_setzero_ps();
      __m512 acc0 = zero;
      __m512 acc1 = zero;
      for (int j = 0; j < t.dim_; ++j) {
        const auto u = static_cast<std::size_t>(j);
        const __m512 lo = _mm512_load_ps(w.lo.data() + u * kWideSlots);
        const __m512 hi = _mm512_load_ps(w.hi.data() + u * kWideSlots);
        const __m512 q = _mm512_set1_ps(fq.q[u]);
        const __m512 gap = _mm512_max_ps(_mm512_max_ps(_mm512_sub_ps(lo, q), _mm512_sub_ps(q, hi)), zero);
        const __m512 other = _mm512_sub_ps(_mm512_sub_ps(_mm512_set1_ps(t.periodf_[u]), _mm512_sub_ps(hi, lo)), gap);
        const __m512 safe =
            _mm512_max_ps(_mm512_sub_ps(_mm512_min_ps(gap, other), _mm512_set1_ps(fq.slack[u])), zero);
        const __m512 term = _mm512_mul_ps(_mm512_set1_ps(t.w2f_[u]), _mm512_mul_ps(safe, safe));
        if ((j & 1) != 0) {
          acc1 = _mm512_add_ps(acc1, term);
        } else {
          acc0 = _mm512_add_ps(acc0, term);
        }
      }
      const __m512 acc = _mm512_add_ps(acc0, acc1);
      _mm512_storeu_ps(wb, acc);
      const std::uint32_t slots = w.slots >= 32U ? 0xFFFFFFFFU : (1U << w.slots) - 1U;
      return static_cast<std::uint32_t>(_mm512_cmp_ps_mask(acc, _mm512_set1_ps(thr), _CMP_LE_OQ)) & slots;
    }
    // As Portable::widePick (same choice and order): ranks by vector compares, pushes as two scatters.
    DUET_KD_AVX512_TARGET static std::uint32_t widePick(const float* wb, std::uint32_t mask, const Wide& w,
                                                        std::uint32_t* stack_node, float* stack_bound,
                                                        std::size_t& sp) {
      const __m512 bounds = _mm512_loadu_ps(wb);
      const auto live = static_cast<__mmask16>(mask);
      const float smallest = _mm512_mask_reduce_min_ps(live, bounds);
      const auto at =
          static_cast<std::uint32_t>(_mm512_mask_cmp_ps_mask(live, bounds, _mm512_set1_ps(smallest), _CMP_EQ_OQ));
      const std::uint32_t first = at & (0U - at);
      const std::uint32_t rest = mask & ~first;
      if (rest != 0) {
        alignas(64) std::array<std::int32_t, kWideSlots> rank{};
        for (std::uint32_t m = rest; m != 0; m &= m - 1U) {
          const int i = std::countr_zero(m);
          const __m512 bi = _mm512_set1_ps(wb[i]);
          const auto greater = static_cast<std::uint32_t>(_mm512_cmp_ps_mask(bounds, bi, _CMP_GT_OQ));
          const auto equal = static_cast<std::uint32_t>(_mm512_cmp_ps_mask(bounds, bi, _CMP_EQ_OQ));
          const std::uint32_t above = ~((2U << static_cast<unsigned>(i)) - 1U);  // slots j > i
          rank[static_cast<std::size_t>(i)] = std::popcount(rest & (greater | (equal & above)));
        }
        const __m512i positions = _mm512_load_si512(rank.data());
        const auto push = static_cast<__mmask16>(rest);
        _mm512_mask_i32scatter_ps(stack_bound + sp, push, positions, bounds, 4);
        _mm512_mask_i32scatter_epi32(stack_node + sp, push, positions, _mm512_loadu_si512(w.child.data()), 4);
        sp += static_cast<std::size_t>(std::popcount(rest));
      }
      return w.child[static_cast<std::size_t>(std::countr_zero(first))];
    }
    // Bit s: slot s's accumulated bound is <= limit.
    DUET_KD_AVX512_TARGET static std::uint32_t below(const __m512* acc, int groups, __m512 limit) {
      std::uint32_t m = 0;
      for (int g = 0; g < groups; ++g) {
        m |= static_cast<std::uint32_t>(_mm512_cmp_ps_mask(acc[g], limit, _CMP_LE_OQ)) << (16 * g);
      }
      return m;
    }
    DUET_KD_AVX512_TARGET static std::uint32_t leafBounds(const KdTree& t, const LeafBlock& block,
                                                          std::uint32_t count, const FloatQuery& fq, float thr,
                                                          float* lb, int& rows) {
      // kLeafCapacity / 16 independent 16-lane accumulators (one per group of slots).
      constexpr int kGroups = kLeafCapacity / 16;
      static_assert(kLeafCapacity % 16 == 0 && kLeafCapacity <= 32, "the AVX-512 leaf kernel needs 16 or 32 slots");
      const __m512 zero = _mm512_setzero_ps();
      const __m512 limit = _mm512_set1_ps(thr);
      __m512 acc[kGroups];  // NOLINT(*-avoid-c-arrays): std::array drops the vector type's attributes
      for (int g = 0; g < kGroups; ++g) acc[g] = zero;
      const int half = t.dim_ / 2;
      rows = half;
      for (int j = 0; j < t.dim_; ++j) {
        if (j == half && below(acc, kGroups, limit) == 0) return 0;
        const auto u = static_cast<std::size_t>(j);
        const __m512 qj = _mm512_set1_ps(fq.q[u]);
        const __m512 sj = _mm512_set1_ps(fq.slack[u]);
        const __m512 wj = _mm512_set1_ps(t.w2f_[u]);
        const bool wraps = t.periodf_[u] < kInfF;
        const __m512 pj = _mm512_set1_ps(t.periodf_[u]);
        for (int g = 0; g < kGroups; ++g) {
          const __m512 c = _mm512_load_ps(block.coords.data() + u * kLeafCapacity + 16 * static_cast<std::size_t>(g));
          __m512 d = _mm512_abs_ps(_mm512_sub_ps(c, qj));
          if (wraps) d = _mm512_min_ps(d, _mm512_sub_ps(pj, d));
          const __m512 e = _mm512_max_ps(_mm512_sub_ps(d, sj), zero);
          __m512& a = acc[g];
          a = _mm512_add_ps(a, _mm512_mul_ps(wj, _mm512_mul_ps(e, e)));
        }
      }
      rows = t.dim_;
      for (int g = 0; g < kGroups; ++g) _mm512_storeu_ps(lb + 16 * g, acc[g]);
      const std::uint32_t slots = count >= 32U ? 0xFFFFFFFFU : (1U << count) - 1U;
      return below(acc, kGroups, limit) & slots;
    }
    // The exact re-check: the per-dimension terms w_j² m_j² in vector form (the same operations and roundings as
    // exactSquaredDistance; the empty asm keeps the compiler from fusing a product into the sum), then summed in
    // dimension order as a scalar chain, so the result is bit-identical to LinearScan's.
    DUET_KD_AVX512_TARGET static double exact(const KdTree& t, std::uint32_t index, const double* qn) {
      const double* x = t.normalisedPoint(index);
      alignas(64) std::array<double, kMaxDof> terms;
      const __m512d two_pi = _mm512_set1_pd(kTwoPi);
      for (int h = 0; h < kMaxDof / 8; ++h) {
        const int rows = std::clamp(t.dim_ - 8 * h, 0, 8);
        const auto rows_mask = static_cast<__mmask8>((1U << static_cast<unsigned>(rows)) - 1U);
        const __m512d xv = _mm512_maskz_loadu_pd(rows_mask, x + 8 * h);
        const __m512d qv = _mm512_loadu_pd(qn + 8 * h);
        const __m512d d = _mm512_abs_pd(_mm512_sub_pd(xv, qv));
        const auto wraps = static_cast<__mmask8>(t.wrap_bits_ >> static_cast<unsigned>(8 * h));
        const __m512d m = _mm512_mask_min_pd(d, wraps, d, _mm512_sub_pd(two_pi, d));
        __m512d term = _mm512_mul_pd(_mm512_loadu_pd(t.w2_.data() + 8 * h), _mm512_mul_pd(m, m));
        __asm__("" : "+v"(term));
        _mm512_store_pd(terms.data() + 8 * h, term);
      }
      double sum = 0.0;
      for (int j = 0; j < t.dim_; ++j) sum += terms[static_cast<std::size_t>(j)];
      return sum;
    }
  };
#endif

  // Depth-first branch and bound over the wide nodes: at a wide node all frontier boxes are bounded in one kernel
  // call; the search continues into the frontier node of smallest bound and pushes the other ones whose bound is
  // <= thr; popped entries are re-checked against the current thr. At a leaf the float slot bounds select the
  // points that get an exact distance. Correctness never depends on the order: a node is skipped only when its
  // float bound exceeds thr.
  template <class Kernel, class ResultSet, class Counter>
  DUET_KD_ALWAYS_INLINE static void run(const KdTree& t, const double* qn, ResultSet& results, Counter& counter) {
    FloatQuery fq;
    t.prepareQuery(qn, fq);
    float thr = t.threshold(results.worst(), fq);
    const typename Kernel::Context ctx = Kernel::context(t, fq);
    // Pending nodes: at most kWideSlots - 1 per wide node on the current path, which descends >= 1 level per wide
    // node.
    constexpr std::size_t kStack = static_cast<std::size_t>(kWideSlots - 1) * kMaxDepth + kWideSlots;
    std::array<std::uint32_t, kStack> stack_node;
    std::array<float, kStack> stack_bound;
    std::size_t sp = 0;
    std::uint32_t id = t.root_;
    for (;;) {
      const Node& n = t.nodes_[id];
      if (n.children != kNone) {
        const Wide& w = t.wides_[n.wide];
        std::array<float, kWideSlots> wb;
        std::uint32_t mask = 0;
        int rows = 0;
        if (fq.usable) {
          mask = Kernel::wideBounds(t, ctx, w, fq, thr, wb.data(), rows);
        } else {
          wb.fill(0.0F);
          mask = (1U << w.slots) - 1U;  // slots <= kWideSlots = 16
        }
        counter.wide(w.slots, rows);
        if (mask != 0) {
          require(sp + kWideSlots <= kStack, "depth bound exceeded on query");
          counter.pushes(static_cast<std::uint32_t>(std::popcount(mask)) - 1U);
          id = Kernel::widePick(wb.data(), mask, w, stack_node.data(), stack_bound.data(), sp);
          continue;
        }
      } else {
        const LeafBlock& b = t.blocks_[n.block];
        std::array<float, kLeafCapacity> lb;
        std::uint32_t mask = 0;
        int rows = 0;
        if (fq.usable) {
          mask = Kernel::leafBounds(t, b, n.count, fq, thr, lb.data(), rows);
        } else {
          lb.fill(0.0F);
          mask = n.count >= 32U ? 0xFFFFFFFFU : (1U << n.count) - 1U;  // count <= kLeafCapacity <= 32
        }
        counter.leaf(rows);
        for (; mask != 0; mask &= mask - 1U) {
          const auto s = static_cast<std::size_t>(std::countr_zero(mask));
          if (lb[s] > thr) continue;  // thr shrinks as results improve
          const std::uint32_t i = b.index[s];
          counter.exact();
          const double d2 = Kernel::exact(t, i, qn);
          if (d2 <= results.worst() && d2 < kInf) {
            results.offer(i, d2);
            thr = t.threshold(results.worst(), fq);
          }
        }
      }
      bool more = false;
      while (sp > 0) {
        --sp;
        if (!(stack_bound[sp] > thr)) {
          id = stack_node[sp];
          more = true;
          break;
        }
        counter.popPruned();
      }
      if (!more) return;
    }
  }

  template <class ResultSet, class Counter>
  static void portable(const KdTree& t, const double* qn, ResultSet& results, Counter& counter) {
    run<Portable>(t, qn, results, counter);
  }
#if DUET_KD_AVX512
  template <class ResultSet, class Counter>
  DUET_KD_AVX512_TARGET static void avx512(const KdTree& t, const double* qn, ResultSet& results, Counter& counter) {
    run<Avx512>(t, qn, results, counter);
  }
#endif
};

template <class ResultSet, class Counter>
void KdTree::search(const double* qn, ResultSet& results, Counter& counter) const {
  if (root_ == kNone) return;
#if DUET_KD_AVX512
  if (kernel_ == NeighborKernel::kAvx512) {
    Search::avx512(*this, qn, results, counter);
    return;
  }
#endif
  Search::portable(*this, qn, results, counter);
}

Neighbor KdTree::nearest(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  checkPoint(q, "nearest", false);
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  NearestSet set;
  NoCount counter;
  search(qn.data(), set, counter);
  return {set.index, std::sqrt(set.best)};
}

Neighbor KdTree::nearest(const Eigen::Ref<const Eigen::VectorXd>& q, QueryStats& stats) const {
  checkPoint(q, "nearest", false);
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  NearestSet set;
  Count counter{&stats};
  ++stats.queries;
  search(qn.data(), set, counter);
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
  NoCount counter;
  search(qn.data(), set, counter);
  set.finish();
}

void KdTree::radius(const Eigen::Ref<const Eigen::VectorXd>& q, double r, std::vector<Neighbor>& out) const {
  checkPoint(q, "radius", false);
  out.clear();
  std::array<double, kMaxDof> qn;
  normalise(q.data(), qn.data());
  RadiusSet set{&out, radiusBound(r)};
  NoCount counter;
  search(qn.data(), set, counter);
  set.finish();
}

}  // namespace duet
