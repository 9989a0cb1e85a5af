// Exact nearest-neighbour queries under the planner metric (paper eq. 8), k-d tree vs linear scan.
//
// Datasets (dimension 14, follower half weighted 2x, 4 wrapped dimensions):
//  - manifold (BM_NearestNeighbor*, the planner case): points on a smooth 8-D manifold embedded in 14-D, grown
//    like an RRT: each new point is a short step (in the 8 intrinsic coordinates) from an existing point chosen
//    as the nearest of 16 random candidates to a uniform random target. Queries are manifold points with
//    uniform intrinsic coordinates (like the planner's samples) or near existing nodes (like connect steps).
//  - uniform (BM_NearestNeighborUniform*): uniform in [-π, π]^14, queries uniform too (the hard case).
// Setup (data, tree) is built once per (dataset, n) outside the timed loop; queries cycle through a buffer.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include "duet/engine/kd_tree.hpp"
#include "duet/engine/metric.hpp"

namespace {

using duet::KdTree;
using duet::LinearScan;
using duet::WeightedWrappedMetric;

constexpr int kIntrinsicDim = 8;
constexpr std::size_t kQueryCount = 4096;

WeightedWrappedMetric benchMetric(int dim) {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(dim);
  w.tail(dim / 2).setConstant(2.0);  // follower joints weighted 2x
  // Last wrist joint of each arm, and one more per arm, are continuous.
  const int half = dim / 2;
  return WeightedWrappedMetric(w, duet::wrapMaskOf({half - 2, half - 1, dim - 2, dim - 1}));
}

struct Dataset {
  std::vector<Eigen::VectorXd> points;
  std::vector<Eigen::VectorXd> queries;
};

// Smooth embedding R^8 -> R^dim: linear part plus sinusoidal bending.
class Embedding {
 public:
  Embedding(int dim, std::mt19937_64& rng) : a_(dim, kIntrinsicDim), b_(dim, kIntrinsicDim), c_(dim) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < dim; ++i) {
      for (int j = 0; j < kIntrinsicDim; ++j) {
        a_(i, j) = n(rng) / std::sqrt(static_cast<double>(kIntrinsicDim));
        b_(i, j) = n(rng) * 0.7;
      }
      c_[i] = n(rng);
    }
  }
  [[nodiscard]] Eigen::VectorXd map(const Eigen::VectorXd& u) const {
    const Eigen::ArrayXd bend = (b_ * u + c_).array().sin();
    return a_ * u + 0.4 * bend.matrix();
  }

 private:
  Eigen::MatrixXd a_, b_;
  Eigen::VectorXd c_;
};

Dataset makeManifold(int dim, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Embedding f(dim, rng);
  std::uniform_real_distribution<double> box(-std::numbers::pi, std::numbers::pi);
  std::uniform_int_distribution<std::size_t> pick;
  constexpr double kStep = 0.15;  // intrinsic step length (rad)
  std::vector<Eigen::VectorXd> u;
  u.reserve(n);
  u.emplace_back(Eigen::VectorXd::Zero(kIntrinsicDim));
  Eigen::VectorXd target(kIntrinsicDim);
  while (u.size() < n) {
    for (int j = 0; j < kIntrinsicDim; ++j) target[j] = box(rng);
    // Approximate RRT extension: nearest of 16 random nodes to the target, one step towards it.
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 16; ++c) {
      const std::size_t i = pick(rng) % u.size();
      const double d = (u[i] - target).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    Eigen::VectorXd dir = target - u[best];
    u.emplace_back(u[best] + kStep * dir / dir.norm());
  }
  Dataset data;
  data.points.reserve(n);
  for (const auto& x : u) data.points.push_back(f.map(x));
  std::normal_distribution<double> jitter(0.0, kStep);
  for (std::size_t q = 0; q < kQueryCount; ++q) {
    Eigen::VectorXd x(kIntrinsicDim);
    if (q % 2 == 0) {
      for (int j = 0; j < kIntrinsicDim; ++j) x[j] = box(rng);  // planner sample on the manifold
    } else {
      x = u[pick(rng) % u.size()];  // near an existing node (connect / extend steps)
      for (int j = 0; j < kIntrinsicDim; ++j) x[j] += jitter(rng);
    }
    data.queries.push_back(f.map(x));
  }
  return data;
}

Dataset makeUniform(int dim, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> box(-std::numbers::pi, std::numbers::pi);
  auto draw = [&] {
    Eigen::VectorXd x(dim);
    for (int j = 0; j < dim; ++j) x[j] = box(rng);
    return x;
  };
  Dataset data;
  for (std::size_t i = 0; i < n; ++i) data.points.push_back(draw());
  for (std::size_t q = 0; q < kQueryCount; ++q) data.queries.push_back(draw());
  return data;
}

template <class Index>
struct Built {
  Dataset data;
  std::unique_ptr<Index> index;
};

template <class Index>
const Built<Index>& built(bool manifold, int dim, std::size_t n) {
  static std::map<std::tuple<bool, int, std::size_t>, Built<Index>> cache;
  const auto key = std::make_tuple(manifold, dim, n);
  auto it = cache.find(key);
  if (it == cache.end()) {
    Built<Index> b;
    b.data = manifold ? makeManifold(dim, n, 1234) : makeUniform(dim, n, 1234);
    b.index = std::make_unique<Index>(benchMetric(dim));
    b.index->reserve(n);
    for (const auto& p : b.data.points) b.index->insert(p);
    it = cache.emplace(key, std::move(b)).first;
  }
  return it->second;
}

template <class Index>
void runQueries(benchmark::State& state, bool manifold) {
  const int dim = static_cast<int>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const Built<Index>& b = built<Index>(manifold, dim, n);
  std::size_t q = 0;
  for (auto _ : state) {
    const duet::Neighbor nn = b.index->nearest(b.data.queries[q]);
    benchmark::DoNotOptimize(nn);
    q = (q + 1) % b.data.queries.size();
  }
  state.counters["tree_size"] = static_cast<double>(n);
}

void BM_NearestNeighbor(benchmark::State& state) { runQueries<KdTree>(state, true); }
void BM_NearestNeighborLinear(benchmark::State& state) { runQueries<LinearScan>(state, true); }
void BM_NearestNeighborUniform(benchmark::State& state) { runQueries<KdTree>(state, false); }
void BM_NearestNeighborUniformLinear(benchmark::State& state) { runQueries<LinearScan>(state, false); }

// k = 10 nearest on manifold data (RRT* style rewiring uses k-nearest).
void BM_NearestNeighborK10(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const Built<KdTree>& b = built<KdTree>(true, dim, n);
  std::vector<duet::Neighbor> out;
  out.reserve(10);
  std::size_t q = 0;
  for (auto _ : state) {
    b.index->kNearest(b.data.queries[q], 10, out);
    benchmark::DoNotOptimize(out.data());
    q = (q + 1) % b.data.queries.size();
  }
}

// Incremental insertion of a 10^4-point manifold tree into a reserved tree (includes balance rebuilds).
void BM_KdTreeInsert(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  constexpr std::size_t kN = 10000;
  const Dataset data = makeManifold(dim, kN, 99);
  KdTree tree(benchMetric(dim));
  tree.reserve(kN);
  for (auto _ : state) {
    tree.clear();
    for (const auto& p : data.points) benchmark::DoNotOptimize(tree.insert(p));
  }
  // Time per iteration / 10^4 = time per insertion; items_per_second = insertions per second.
  state.SetItemsProcessed(static_cast<std::int64_t>(kN) * static_cast<std::int64_t>(state.iterations()));
  state.counters["depth"] = static_cast<double>(tree.depth());
}

void sizes(benchmark::internal::Benchmark* b) {
  for (const std::int64_t n : {1000, 10000, 100000}) b->Args({14, n});
}

}  // namespace

BENCHMARK(BM_NearestNeighbor)->Apply(sizes);
BENCHMARK(BM_NearestNeighborLinear)->Apply(sizes);
BENCHMARK(BM_NearestNeighborUniform)->Apply(sizes);
BENCHMARK(BM_NearestNeighborUniformLinear)->Apply(sizes);
BENCHMARK(BM_NearestNeighborK10)->Apply(sizes);
BENCHMARK(BM_KdTreeInsert)->Arg(14)->Unit(benchmark::kMillisecond);
