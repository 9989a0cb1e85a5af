// Laws of the weighted wrapped metric (paper eq. 8) and of the exact nearest-neighbour containers: the k-d tree
// must agree with a brute-force scan written here, for every query, under interleaved inserts and queries.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "duet/engine/kd_tree.hpp"
#include "duet/engine/metric.hpp"

namespace {

using duet::KdTree;
using duet::LinearScan;
using duet::Neighbor;
using duet::NeighborKernel;
using duet::WeightedWrappedMetric;
constexpr double kPi = std::numbers::pi;

// Distances agree to this (relative to max(1, d)); the tree normalises wrapped coordinates, so it may differ
// from the reference in the last bits.
constexpr double kTol = 1e-12;

bool close(double a, double b) { return std::abs(a - b) <= kTol * std::max(1.0, std::abs(b)); }

struct Config {
  int dim;
  bool weighted;
  bool wrapped;
};

WeightedWrappedMetric makeMetric(const Config& c, std::mt19937_64& rng) {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(c.dim);
  std::uint32_t mask = 0;
  std::uniform_real_distribution<double> wdist(0.2, 3.0);
  if (c.weighted) {
    for (int i = 0; i < c.dim; ++i) w[i] = wdist(rng);
  }
  if (c.wrapped) {
    // Roughly a third of the dimensions wrap, always including the first and the last.
    for (int i = 0; i < c.dim; ++i) {
      if (i == 0 || i == c.dim - 1 || rng() % 3 == 0) mask |= std::uint32_t{1} << i;
    }
  }
  return WeightedWrappedMetric(w, mask);
}

// Mixed data: uniform in a box, clusters, exact duplicates, values exactly on ±π and (wrapped dims) whole turns
// away from the principal range.
class PointSource {
 public:
  PointSource(int dim, std::mt19937_64& rng) : dim_(dim), rng_(rng) {}

  Eigen::VectorXd next() {
    Eigen::VectorXd q(dim_);
    const std::uint64_t kind = rng_() % 10;
    std::uniform_real_distribution<double> box(-kPi, kPi);
    if (kind == 0 && !history_.empty()) {
      return history_[rng_() % history_.size()];  // exact duplicate
    }
    if (kind <= 3 && !history_.empty()) {
      // Short step from an earlier point (tree-like growth).
      std::normal_distribution<double> step(0.0, 0.05);
      q = history_[rng_() % history_.size()];
      for (int i = 0; i < dim_; ++i) q[i] += step(rng_);
    } else {
      for (int i = 0; i < dim_; ++i) q[i] = box(rng_);
    }
    if (kind == 4) {
      for (int i = 0; i < dim_; ++i) {
        const std::uint64_t r = rng_() % 4;
        if (r == 0) q[i] = kPi;
        if (r == 1) q[i] = -kPi;
        if (r == 2) q[i] += 2.0 * kPi * static_cast<double>(static_cast<int>(rng_() % 5) - 2);
      }
    }
    history_.push_back(q);
    return q;
  }

 private:
  int dim_;
  std::mt19937_64& rng_;
  std::vector<Eigen::VectorXd> history_;
};

std::vector<double> bruteDistances(const std::vector<Eigen::VectorXd>& pts, const WeightedWrappedMetric& m,
                                   const Eigen::VectorXd& q) {
  std::vector<double> d;
  d.reserve(pts.size());
  for (const auto& p : pts) d.push_back(m.distance(q, p));
  std::sort(d.begin(), d.end());
  return d;
}

// The tree's answers must be exactly LinearScan's (same indices, same distance bits, ties by the lowest index), and
// both must match a plain brute force written here (to rounding: the containers normalise wrapped coordinates).
void requireSameNeighbors(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i, a[i].index, b[i].index, a[i].distance, b[i].distance);
    REQUIRE(a[i].index == b[i].index);
    REQUIRE(a[i].distance == b[i].distance);
  }
}

// Every query kernel this CPU can run (the portable one always; the others are checked where available).
std::vector<NeighborKernel> availableKernels() {
  std::vector<NeighborKernel> kernels;
  for (const NeighborKernel k : {NeighborKernel::kPortable, NeighborKernel::kAvx512}) {
    if (KdTree::kernelAvailable(k)) kernels.push_back(k);
  }
  return kernels;
}

void checkOneKernel(const KdTree& tree, const LinearScan& scan, const std::vector<Eigen::VectorXd>& pts,
                    const Eigen::VectorXd& q, int k, double r, std::vector<Neighbor>& out) {
  const WeightedWrappedMetric& m = tree.metric();
  const std::vector<double> brute = bruteDistances(pts, m, q);

  const Neighbor nn = tree.nearest(q);
  const Neighbor ls = scan.nearest(q);
  REQUIRE(nn.index == ls.index);
  REQUIRE(nn.distance == ls.distance);
  if (pts.empty()) {
    REQUIRE(nn.index == duet::kNoNeighbor);
    REQUIRE(std::isinf(nn.distance));
  } else {
    REQUIRE(nn.index < pts.size());
    REQUIRE(close(nn.distance, brute.front()));
    REQUIRE(close(m.distance(q, pts[nn.index]), nn.distance));
  }

  const std::size_t expected = std::min<std::size_t>(static_cast<std::size_t>(k), pts.size());
  tree.kNearest(q, k, out);
  REQUIRE(out.size() == expected);
  for (std::size_t i = 0; i < out.size(); ++i) {
    REQUIRE(close(out[i].distance, brute[i]));
    REQUIRE(close(m.distance(q, pts[out[i].index]), out[i].distance));
    if (i > 0) REQUIRE(out[i - 1].distance <= out[i].distance);
  }
  std::vector<std::uint32_t> seen;
  for (const Neighbor& n : out) seen.push_back(n.index);
  std::sort(seen.begin(), seen.end());
  REQUIRE(std::adjacent_find(seen.begin(), seen.end()) == seen.end());  // no index reported twice
  std::vector<Neighbor> reference;
  scan.kNearest(q, k, reference);
  requireSameNeighbors(out, reference);

  const auto within = static_cast<std::size_t>(std::upper_bound(brute.begin(), brute.end(), r) - brute.begin());
  tree.radius(q, r, out);
  REQUIRE(out.size() == within);
  for (std::size_t i = 0; i < out.size(); ++i) REQUIRE(close(out[i].distance, brute[i]));
  scan.radius(q, r, reference);
  requireSameNeighbors(out, reference);
}

// The checks above with every available query kernel (the tree's kernel is restored afterwards).
void checkAgainstBruteForce(KdTree& tree, const LinearScan& scan, const std::vector<Eigen::VectorXd>& pts,
                            const Eigen::VectorXd& q, int k, double r, std::vector<Neighbor>& out) {
  const NeighborKernel kept = tree.kernel();
  for (const NeighborKernel kernel : availableKernels()) {
    CAPTURE(duet::to_string(kernel));
    tree.setKernel(kernel);
    checkOneKernel(tree, scan, pts, q, k, r, out);
  }
  tree.setKernel(kept);
}

}  // namespace

TEST_CASE("the wrapped weighted metric is symmetric, satisfies the triangle inequality and ignores whole turns "
          "only on wrapped dimensions",
          "[engine][metric]") {
  const std::uint64_t seed = GENERATE(11U, 12U, 13U);
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-3.0 * kPi, 3.0 * kPi);
  for (int dim = 6; dim <= 16; ++dim) {
    CAPTURE(dim);
    const WeightedWrappedMetric m = makeMetric({dim, true, true}, rng);
    for (int trial = 0; trial < 200; ++trial) {
      Eigen::VectorXd a(dim), b(dim), c(dim);
      for (int i = 0; i < dim; ++i) {
        a[i] = u(rng);
        b[i] = u(rng);
        c[i] = u(rng);
      }
      const double ab = m.distance(a, b);
      REQUIRE(m.distance(a, a) == 0.0);
      REQUIRE(ab >= 0.0);
      REQUIRE(ab == Approx(m.distance(b, a)).epsilon(1e-14));
      REQUIRE(m.distance(a, c) <= ab + m.distance(b, c) + 1e-12);
      REQUIRE(ab * ab == Approx(m.squaredDistance(a, b)).epsilon(1e-12));

      // difference(): wrapped components in (-π, π], weighted norm equals the distance, b = a + diff (mod 2π).
      Eigen::VectorXd diff(dim);
      m.difference(a, b, diff);
      double sum = 0.0;
      for (int i = 0; i < dim; ++i) {
        sum += m.squaredWeight(i) * diff[i] * diff[i];
        if (m.wraps(i)) {
          REQUIRE(diff[i] > -kPi);
          REQUIRE(diff[i] <= kPi);
          REQUIRE(std::abs(duet::wrapAngle(a[i] + diff[i] - b[i])) < 1e-12);
        } else {
          REQUIRE(diff[i] == b[i] - a[i]);
        }
      }
      REQUIRE(std::sqrt(sum) == Approx(ab).epsilon(1e-12));

      // q + 2πn on a wrapped dimension is the same configuration; on a plain one it is 2π|n| w_i away.
      const int i = static_cast<int>(rng() % static_cast<std::uint64_t>(dim));
      const double turns = static_cast<double>(static_cast<int>(rng() % 5) - 2);
      Eigen::VectorXd shifted = a;
      shifted[i] += 2.0 * kPi * turns;
      if (m.wraps(i)) {
        REQUIRE(m.distance(shifted, b) == Approx(ab).margin(1e-12));
        REQUIRE(m.distance(shifted, a) < 1e-12);
      } else {
        REQUIRE(m.distance(shifted, a) == Approx(2.0 * kPi * std::abs(turns) * m.weight(i)).margin(1e-12));
      }
    }
  }
}

TEST_CASE("wrapAngle maps into (-pi, pi] and keeps in-range angles bit-exact", "[engine][metric]") {
  REQUIRE(duet::wrapAngle(kPi) == kPi);
  REQUIRE(duet::wrapAngle(-kPi) == Approx(kPi));
  REQUIRE(duet::wrapAngle(0.5) == 0.5);
  REQUIRE(duet::wrapAngle(-0.5) == -0.5);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  for (int i = 0; i < 10000; ++i) {
    const double x = u(rng);
    const double w = duet::wrapAngle(x);
    REQUIRE(w > -kPi);
    REQUIRE(w <= kPi);
    const double turns = (x - w) / duet::kTwoPi;
    REQUIRE(std::abs(turns - std::round(turns)) < 1e-12);
  }
}

TEST_CASE("the metric rejects bad dimensions, weights and wrap masks", "[engine][metric]") {
  REQUIRE_THROWS_AS(WeightedWrappedMetric(0), std::invalid_argument);
  REQUIRE_THROWS_AS(WeightedWrappedMetric(duet::kMaxDof + 1), std::invalid_argument);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(6);
  REQUIRE_NOTHROW(WeightedWrappedMetric(w, duet::wrapMaskOf({0, 5})));
  REQUIRE_THROWS_AS(WeightedWrappedMetric(w, duet::wrapMaskOf({6})), std::invalid_argument);
  w[2] = 0.0;
  REQUIRE_THROWS_AS(WeightedWrappedMetric(w, 0), std::invalid_argument);
  w[2] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_AS(WeightedWrappedMetric(w, 0), std::invalid_argument);
}

TEST_CASE("the k-d tree returns exactly the linear scan's nearest, k-nearest and radius results, and those of brute "
          "force, across dimensions, weights and wrapping under interleaved inserts and queries",
          "[engine][kd_tree]") {
  const bool weighted = GENERATE(false, true);
  const bool wrapped = GENERATE(false, true);
  const std::uint64_t seed = GENERATE(101U, 202U);
  for (int dim = 6; dim <= 16; dim += (dim < 14 ? 2 : 1)) {
    const std::uint64_t run_seed = seed * 1000U + static_cast<std::uint64_t>(dim);
    CAPTURE(dim, weighted, wrapped, run_seed);
    std::mt19937_64 rng(run_seed);
    const WeightedWrappedMetric m = makeMetric({dim, weighted, wrapped}, rng);
    KdTree tree(m);
    LinearScan scan(m);
    PointSource source(dim, rng);
    std::vector<Eigen::VectorXd> pts;
    std::vector<Neighbor> out;
    std::uniform_real_distribution<double> radius_scale(0.0, 1.5);

    auto query = [&](const Eigen::VectorXd& q) {
      const int k = 1 + static_cast<int>(rng() % 24);
      // Radius relative to the nearest distance, so results are neither always empty nor everything.
      const double r = pts.empty() ? 1.0 : radius_scale(rng) * (m.distance(q, pts[rng() % pts.size()]) * 0.5 + 0.1);
      checkAgainstBruteForce(tree, scan, pts, q, k, r, out);
    };

    query(source.next());  // empty containers
    const int n = 1200;
    for (int i = 0; i < n; ++i) {
      const Eigen::VectorXd p = source.next();
      REQUIRE(tree.insert(p) == static_cast<std::uint32_t>(i));
      REQUIRE(scan.insert(p) == static_cast<std::uint32_t>(i));
      pts.push_back(p);
      if (i < 40 || i % 20 == 0) {
        query(source.next());      // fresh query point (may itself be a duplicate or on ±π)
        query(pts[rng() % pts.size()]);  // exactly a stored point
      }
    }
    REQUIRE(tree.size() == static_cast<std::size_t>(n));
    for (int i = 0; i < n; i += 97) REQUIRE(tree.point(static_cast<std::uint32_t>(i)) == pts[static_cast<std::size_t>(i)]);
  }
}

TEST_CASE("k larger than the tree returns every point, and k = 0 or an empty tree returns nothing",
          "[engine][kd_tree]") {
  std::mt19937_64 rng(7);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  KdTree tree(m);
  std::vector<Neighbor> out;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(14);
  tree.kNearest(q, 5, out);
  REQUIRE(out.empty());
  tree.radius(q, 100.0, out);
  REQUIRE(out.empty());
  REQUIRE(tree.nearest(q).index == duet::kNoNeighbor);
  REQUIRE(tree.depth() == 0);

  PointSource source(14, rng);
  std::vector<Eigen::VectorXd> pts;
  for (int i = 0; i < 50; ++i) {
    pts.push_back(source.next());
    tree.insert(pts.back());
  }
  tree.kNearest(q, 80, out);
  REQUIRE(out.size() == 50);
  const std::vector<double> brute = bruteDistances(pts, m, q);
  for (std::size_t i = 0; i < out.size(); ++i) REQUIRE(close(out[i].distance, brute[i]));
  tree.kNearest(q, 0, out);
  REQUIRE(out.empty());
  tree.kNearest(q, -3, out);
  REQUIRE(out.empty());
  tree.radius(q, -1.0, out);
  REQUIRE(out.empty());

  tree.clear();
  REQUIRE(tree.empty());
  REQUIRE(tree.nearest(q).index == duet::kNoNeighbor);
  REQUIRE(tree.insert(pts[0]) == 0U);
  REQUIRE(tree.nearest(pts[0]).distance == 0.0);
}

TEST_CASE("many identical points and points inserted along a line keep the tree exact and shallow",
          "[engine][kd_tree]") {
  const std::uint64_t seed = GENERATE(31U, 32U);
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  KdTree tree(m);
  LinearScan scan(m);
  std::vector<Eigen::VectorXd> pts;
  std::vector<Neighbor> out;
  std::uniform_real_distribution<double> u(-kPi, kPi);
  Eigen::VectorXd same(14);
  for (int i = 0; i < 14; ++i) same[i] = u(rng);
  same[0] = kPi;  // a duplicate sitting exactly on the wrap boundary
  // 300 copies of one point, then 6000 points marching monotonically along a line (the worst insertion order
  // for an unbalanced incremental k-d tree), then duplicates again.
  for (int i = 0; i < 300; ++i) pts.push_back(same);
  Eigen::VectorXd dir(14);
  for (int i = 0; i < 14; ++i) dir[i] = u(rng) * 0.001;
  for (int i = 0; i < 6000; ++i) pts.push_back(same + dir * static_cast<double>(i));
  for (int i = 0; i < 300; ++i) pts.push_back(same);
  std::vector<Eigen::VectorXd> inserted;
  for (const auto& p : pts) {
    tree.insert(p);
    scan.insert(p);
    inserted.push_back(p);
    if (inserted.size() % 400 == 0) {
      for (int t = 0; t < 3; ++t) {
        Eigen::VectorXd q = inserted[rng() % inserted.size()];
        for (int i = 0; i < 14; ++i) q[i] += 0.01 * u(rng);
        checkAgainstBruteForce(tree, scan, inserted, q, 1 + static_cast<int>(rng() % 20), 0.05, out);
      }
    }
  }
  // Balanced: far below the 6600 / 8 = 825 levels of a chain; the scapegoat rule (0.8) gives <= ~log_1.25(n).
  REQUIRE(tree.depth() <= 40);
  REQUIRE(tree.rebuildCount() > 0);
  tree.kNearest(same, 700, out);
  REQUIRE(out.size() == 700);
  for (std::size_t i = 0; i < 601; ++i) REQUIRE(out[i].distance == 0.0);  // 600 copies plus the line's start
  REQUIRE(out[601].distance > 0.0);
  // The radius is inclusive: r = 0 returns exactly the copies.
  tree.radius(same, 0.0, out);
  REQUIRE(out.size() == 601);
  scan.radius(same, 0.0, out);
  REQUIRE(out.size() == 601);
}

TEST_CASE("inserting within the reserved capacity and querying allocate nothing", "[engine][kd_tree][alloc]") {
  std::mt19937_64 rng(77);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  PointSource source(14, rng);
  const int n = 5000;
  std::vector<Eigen::VectorXd> pts;
  for (int i = 0; i < n; ++i) pts.push_back(source.next());
  // Queries passed as the engine's inline-storage vector type must bind without a temporary copy.
  std::vector<duet::VectorX> queries;
  for (int i = 0; i < 200; ++i) queries.emplace_back(source.next());

  KdTree tree(m);
  LinearScan scan(m);
  tree.reserve(n);
  scan.reserve(n);
  std::vector<Neighbor> out;
  out.reserve(64);
  double checksum = 0.0;
  {
    duet::test::AllocationScope scope;
    for (int i = 0; i < n; ++i) {
      tree.insert(pts[static_cast<std::size_t>(i)]);
      scan.insert(pts[static_cast<std::size_t>(i)]);
      if (i % 50 == 0) {  // interleaved queries, as the planner does
        checksum += tree.nearest(queries[static_cast<std::size_t>(i) % queries.size()]).distance;
      }
    }
    REQUIRE(scope.allocations() == 0);
  }
  REQUIRE(tree.rebuildCount() > 0);  // the rebuild path ran inside the scope too
  for (const NeighborKernel kernel : availableKernels()) {
    CAPTURE(duet::to_string(kernel));
    tree.setKernel(kernel);
    duet::test::AllocationScope scope;
    for (const auto& q : queries) {
      checksum += tree.nearest(q).distance + scan.nearest(q).distance;
      tree.kNearest(q, 10, out);
      scan.kNearest(q, 10, out);
      tree.radius(q, 0.3, out);
      scan.radius(q, 0.3, out);
    }
    REQUIRE(scope.allocations() == 0);
  }
  REQUIRE(std::isfinite(checksum));
}

TEST_CASE("concurrent queries on a shared tree give the serial answers", "[engine][kd_tree][threads]") {
  std::mt19937_64 rng(99);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  PointSource source(14, rng);
  KdTree tree(m);
  for (int i = 0; i < 3000; ++i) tree.insert(source.next());
  std::vector<Eigen::VectorXd> queries;
  for (int i = 0; i < 400; ++i) queries.push_back(source.next());
  for (const NeighborKernel kernel : availableKernels()) {
    CAPTURE(duet::to_string(kernel));
    tree.setKernel(kernel);
    std::vector<double> serial;
    for (const auto& q : queries) serial.push_back(tree.nearest(q).distance);
    std::vector<double> a(queries.size()), b(queries.size());
    const KdTree& shared = tree;
    std::thread t1([&] {
      for (std::size_t i = 0; i < queries.size(); ++i) a[i] = shared.nearest(queries[i]).distance;
    });
    std::thread t2([&] {
      for (std::size_t i = queries.size(); i-- > 0;) b[i] = shared.nearest(queries[i]).distance;
    });
    t1.join();
    t2.join();
    REQUIRE(a == serial);
    REQUIRE(b == serial);
  }
}

TEST_CASE("the query kernel is selectable where available, the portable one always, and kernels agree bit for bit",
          "[engine][kd_tree]") {
  REQUIRE(KdTree::kernelAvailable(NeighborKernel::kPortable));
  REQUIRE(KdTree::kernelAvailable(KdTree::bestKernel()));
  REQUIRE(std::string(duet::to_string(NeighborKernel::kPortable)) == "portable");
  REQUIRE(std::string(duet::to_string(NeighborKernel::kAvx512)) == "avx512");
  std::mt19937_64 rng(41);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  KdTree tree(m);
  REQUIRE(tree.kernel() == KdTree::bestKernel());
  if (!KdTree::kernelAvailable(NeighborKernel::kAvx512)) {
    REQUIRE_THROWS_AS(tree.setKernel(NeighborKernel::kAvx512), std::invalid_argument);
  }
  // Every kernel gives the same nearest, k-nearest and radius answers (indices and distance bits) on a grown tree,
  // for dimensions below, at and above half the padded width (the kernels work on 16 lanes).
  for (const int dim : {6, 9, 14, 16}) {
    CAPTURE(dim);
    const WeightedWrappedMetric md = makeMetric({dim, true, true}, rng);
    KdTree t(md);
    PointSource source(dim, rng);
    for (int i = 0; i < 4000; ++i) t.insert(source.next());
    std::vector<Neighbor> first, other;
    for (int trial = 0; trial < 100; ++trial) {
      const Eigen::VectorXd q = source.next();
      t.setKernel(NeighborKernel::kPortable);
      const Neighbor a = t.nearest(q);
      t.kNearest(q, 7, first);
      for (const NeighborKernel kernel : availableKernels()) {
        CAPTURE(duet::to_string(kernel));
        t.setKernel(kernel);
        const Neighbor b = t.nearest(q);
        REQUIRE(a.index == b.index);
        REQUIRE(a.distance == b.distance);
        t.kNearest(q, 7, other);
        requireSameNeighbors(first, other);
      }
    }
  }
}

TEST_CASE("the counting query returns the plain query's answer bit for bit, and its counts are consistent",
          "[engine][kd_tree]") {
  std::mt19937_64 rng(43);
  for (const int dim : {6, 14}) {
    CAPTURE(dim);
    const WeightedWrappedMetric m = makeMetric({dim, true, true}, rng);
    KdTree t(m);
    LinearScan scan(m);
    PointSource source(dim, rng);
    for (int i = 0; i < 3000; ++i) {
      const Eigen::VectorXd p = source.next();
      t.insert(p);
      scan.insert(p);
      if (i % 3 != 0) continue;
      const Eigen::VectorXd q = source.next();
      for (const NeighborKernel kernel : availableKernels()) {
        CAPTURE(duet::to_string(kernel), i);
        t.setKernel(kernel);
        KdTree::QueryStats s;
        const Neighbor a = t.nearest(q);
        const Neighbor b = t.nearest(q, s);
        const Neighbor c = scan.nearest(q);
        REQUIRE(a.index == b.index);
        REQUIRE(a.distance == b.distance);
        REQUIRE(b.index == c.index);
        REQUIRE(b.distance == c.distance);
        REQUIRE(s.queries == 1);
        REQUIRE(s.exact_checks >= 1);  // the answer's distance was computed
        REQUIRE(s.leaves >= 1);
        REQUIRE(s.wide_slots <= static_cast<std::uint64_t>(KdTree::kWideSlots) * s.wide_steps);
        REQUIRE(s.wide_rows <= static_cast<std::uint64_t>(dim) * s.wide_steps);
        REQUIRE(s.leaf_rows >= static_cast<std::uint64_t>(dim / 2) * s.leaves);
        REQUIRE(s.leaf_rows <= static_cast<std::uint64_t>(dim) * s.leaves);
        REQUIRE(s.exact_checks <= static_cast<std::uint64_t>(KdTree::kLeafCapacity) * s.leaves);
        REQUIRE(s.pops_pruned <= s.pushes);
        if (t.size() <= static_cast<std::size_t>(KdTree::kLeafCapacity)) {
          REQUIRE(s.wide_steps == 0);
          REQUIRE(s.leaves == 1);
        } else {
          REQUIRE(s.wide_steps >= 1);  // the root is a wide node
        }
      }
    }
  }
}

TEST_CASE("points of the wrong size or with non-finite coordinates are rejected", "[engine][kd_tree]") {
  const WeightedWrappedMetric m(8);
  KdTree tree(m);
  LinearScan scan(m);
  const Eigen::VectorXd wrong = Eigen::VectorXd::Zero(7);
  REQUIRE_THROWS_AS(tree.insert(wrong), std::invalid_argument);
  REQUIRE_THROWS_AS(scan.insert(wrong), std::invalid_argument);
  REQUIRE_THROWS_AS((void)tree.nearest(wrong), std::invalid_argument);
  Eigen::VectorXd nan = Eigen::VectorXd::Zero(8);
  nan[3] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_AS(tree.insert(nan), std::invalid_argument);
  REQUIRE(tree.empty());
}

TEST_CASE("distances closer than float resolution and exact ties are resolved exactly, ties by the lowest index",
          "[engine][kd_tree]") {
  // The tree prunes with float bounds; candidates are decided in double. Points whose distances to the query
  // differ by far less than a float ulp (and exact ties, reached in any tree order) must still give the linear
  // scan's answer bit for bit.
  const std::uint64_t seed = GENERATE(5U, 6U, 7U);
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  const WeightedWrappedMetric m = makeMetric({14, true, true}, rng);
  KdTree tree(m);
  LinearScan scan(m);
  std::vector<Eigen::VectorXd> pts;
  std::vector<Neighbor> out;
  std::uniform_real_distribution<double> u(-kPi, kPi);
  std::uniform_int_distribution<int> tiny(-3, 3);
  std::vector<Eigen::VectorXd> centres;
  for (int c = 0; c < 6; ++c) {
    Eigen::VectorXd x(14);
    for (int i = 0; i < 14; ++i) x[i] = u(rng);
    centres.push_back(x);
  }
  auto add = [&](const Eigen::VectorXd& p) {
    tree.insert(p);
    scan.insert(p);
    pts.push_back(p);
  };
  // Around each centre: shells of points at (almost) the same distance, differing by a few double ulps in one
  // coordinate, mirrored pairs (exact ties) and exact duplicates, interleaved with unrelated points.
  for (int round = 0; round < 40; ++round) {
    for (const Eigen::VectorXd& c : centres) {
      Eigen::VectorXd dir(14);
      for (int i = 0; i < 14; ++i) dir[i] = u(rng) * 0.1;
      Eigen::VectorXd p = c + dir;
      const int j = static_cast<int>(rng() % 14);
      p[j] += static_cast<double>(tiny(rng)) * 1e-15;
      add(p);
      add(c - dir);  // mirrored: the same distance to c up to rounding (often exactly)
      if (round % 5 == 0) add(p);  // duplicate: an exact tie, the earlier index must win
      Eigen::VectorXd x(14);
      for (int i = 0; i < 14; ++i) x[i] = u(rng);
      add(x);
    }
  }
  for (int t = 0; t < 300; ++t) {
    Eigen::VectorXd q = centres[rng() % centres.size()];
    if (t % 3 == 1) q = pts[rng() % pts.size()];                            // a stored point (distance 0, ties)
    if (t % 3 == 2) q[static_cast<int>(rng() % 14)] += 1e-9 * u(rng);  // nearly a centre
    checkAgainstBruteForce(tree, scan, pts, q, 1 + static_cast<int>(rng() % 30), 0.15, out);
  }
}

TEST_CASE("clusters straddling the wrap seam of wrapped dimensions are searched exactly", "[engine][kd_tree]") {
  // Boxes on wrapped dimensions are arcs that may cross ±π; clusters centred on the seam, walks that cross it
  // repeatedly and queries on either side must all agree with the linear scan.
  const std::uint64_t seed = GENERATE(11U, 12U);
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (const int dim : {6, 12, 14}) {
    CAPTURE(dim);
    const WeightedWrappedMetric m = makeMetric({dim, true, true}, rng);
    KdTree tree(m);
    LinearScan scan(m);
    std::vector<Eigen::VectorXd> pts;
    std::vector<Neighbor> out;
    std::normal_distribution<double> near_seam(0.0, 0.3);
    std::normal_distribution<double> step(0.0, 0.02);
    std::uniform_real_distribution<double> u(-kPi, kPi);
    Eigen::VectorXd walk(dim);
    for (int i = 0; i < dim; ++i) walk[i] = kPi;
    for (int n = 0; n < 3000; ++n) {
      Eigen::VectorXd p(dim);
      if (n % 3 == 0) {
        for (int i = 0; i < dim; ++i) p[i] = kPi + near_seam(rng);  // straddles ±π (stored as given, > π too)
      } else if (n % 3 == 1) {
        for (int i = 0; i < dim; ++i) walk[i] += step(rng);  // a densified edge wandering across the seam
        p = walk;
      } else {
        for (int i = 0; i < dim; ++i) p[i] = u(rng);
      }
      tree.insert(p);
      scan.insert(p);
      pts.push_back(p);
      if (n % 60 == 0) {
        for (int t = 0; t < 4; ++t) {
          Eigen::VectorXd q(dim);
          for (int i = 0; i < dim; ++i) q[i] = (t % 2 == 0 ? kPi : -kPi) + near_seam(rng) * 0.5;
          checkAgainstBruteForce(tree, scan, pts, q, 1 + static_cast<int>(rng() % 12), 0.4, out);
        }
      }
    }
  }
}

TEST_CASE("extreme weights and huge coordinates, outside the float pass's range, still give exact results",
          "[engine][kd_tree]") {
  // Weights spanning 1e-30..1e30 (the float pass is scaled; tiny weights underflow to a zero bound) and plain
  // coordinates beyond 1e18 (the float pass is switched off) must not change any answer.
  std::mt19937_64 rng(23);
  Eigen::VectorXd w(10);
  w << 1e-30, 1.0, 1e30, 3.0, 1e-3, 1e15, 0.5, 1.0, 2.0, 1e-20;
  const WeightedWrappedMetric m(w, duet::wrapMaskOf({0, 2, 7}));
  for (const bool huge : {false, true}) {
    CAPTURE(huge);
    KdTree tree(m);
    LinearScan scan(m);
    PointSource source(10, rng);
    std::vector<Eigen::VectorXd> pts;
    std::vector<Neighbor> out;
    for (int n = 0; n < 1500; ++n) {
      Eigen::VectorXd p = source.next();
      if (huge && n == 700) p[1] = 3e18;  // from here on the tree answers without float bounds
      tree.insert(p);
      scan.insert(p);
      pts.push_back(p);
      if (n % 50 == 0) {
        Eigen::VectorXd q = source.next();
        if (n % 100 == 0) q[3] = -2e19;  // a query outside the float range
        checkAgainstBruteForce(tree, scan, pts, q, 1 + static_cast<int>(rng() % 10), 1.0, out);
        checkAgainstBruteForce(tree, scan, pts, pts[rng() % pts.size()], 5, 1e-3, out);
      }
    }
  }
}

TEST_CASE("wide query nodes stay exact in deep trees through leaf splits and rebuilds at every depth, for every "
          "kernel",
          "[engine][kd_tree]") {
  // Queries step through wide nodes whose frontier boxes are copies kept current by insertion (box growth, leaf
  // splits, subtree rebuilds at any depth). Deep trees (several wide levels) grown in orders that force many
  // rebuilds: points along a slowly turning curve through the ±π seam (sorted), then scattered around earlier
  // points; queries between inserts must match LinearScan and brute force exactly.
  const int dim = GENERATE(6, 14, 16);
  const std::uint64_t seed = GENERATE(7U, 8U);
  CAPTURE(dim, seed);
  std::mt19937_64 rng(seed * 100U + static_cast<std::uint64_t>(dim));
  const WeightedWrappedMetric m = makeMetric({dim, true, true}, rng);
  KdTree tree(m);
  LinearScan scan(m);
  std::vector<Eigen::VectorXd> pts;
  std::vector<Neighbor> out;
  std::normal_distribution<double> jitter(0.0, 0.02);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  Eigen::VectorXd a(dim);
  Eigen::VectorXd b(dim);
  for (int j = 0; j < dim; ++j) {
    a[j] = u(rng);
    b[j] = u(rng);
  }
  auto add = [&](const Eigen::VectorXd& p) {
    REQUIRE(tree.insert(p) == scan.insert(p));
    pts.push_back(p);
    if (pts.size() % 61 == 0) {
      Eigen::VectorXd q = pts[rng() % pts.size()];
      for (int j = 0; j < dim; ++j) q[j] += 5.0 * jitter(rng);
      checkAgainstBruteForce(tree, scan, pts, q, 1 + static_cast<int>(rng() % 12), 0.1, out);
      for (int j = 0; j < dim; ++j) q[j] = u(rng);
      checkAgainstBruteForce(tree, scan, pts, q, 1, 0.0, out);
    }
  };
  constexpr int kCurve = 3000;
  for (int i = 0; i < kCurve; ++i) {
    const double t = 4.0 * static_cast<double>(i) / kCurve;
    Eigen::VectorXd p(dim);
    for (int j = 0; j < dim; ++j) p[j] = a[j] + std::sin(t * (1.0 + 0.1 * j)) * b[j] + 0.001 * jitter(rng);
    add(p);
  }
  for (int i = 0; i < 2000; ++i) {
    Eigen::VectorXd p = pts[rng() % pts.size()];
    for (int j = 0; j < dim; ++j) p[j] += jitter(rng);
    add(p);
  }
  REQUIRE(tree.rebuildCount() > 0);
  REQUIRE(tree.depth() >= 10);  // deep enough for several wide levels (each frontier holds <= 16 nodes)
}
