// Exact nearest-neighbour queries under the planner metric (paper eq. 8), k-d tree vs linear scan.
//
// Datasets:
//  - planner trees (BM_NearestNeighbor/<dim>/<n>, BM_NearestNeighborLinear/<dim>/<n>, the planner case): full
//    bimanual states grown by the engine itself on a real setup, as the planner grows a tree: extend the nearest
//    state toward a random valid state (at most the planner's range), every constraint-aware interpolation step
//    inserted (densification). 14-D: two Kinova Gen3 (gen3_sparse, T1); 12-D: two UR5 (ur5_sparse, T1). The
//    metric is the system's (follower weighted 2x, continuous joints wrapped). Queries: half random valid states
//    (the planner's samples), half states of further extensions (connect steps). One tree of 10^5 states per
//    setup is grown once; n = 10^3 and 10^4 use its first n states (an RRT prefix is an RRT).
//  - synthetic manifold (BM_NearestNeighborSynthetic*, the former BM_NearestNeighbor data, dimension 14, follower
//    half weighted 2x, 4 wrapped dimensions): points on a smooth 8-D manifold embedded in 14-D, grown like an RRT:
//    each new point is a short step (in the 8 intrinsic coordinates) from an existing point chosen as the nearest
//    of 16 random candidates to a uniform random target. Queries are manifold points with uniform intrinsic
//    coordinates or near existing nodes.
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
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "duet/engine/interpolation.hpp"
#include "duet/engine/kd_tree.hpp"
#include "duet/engine/metric.hpp"
#include "duet/engine/problem.hpp"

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
  std::unique_ptr<WeightedWrappedMetric> metric;  // set for planner-tree data (the system's metric)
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

constexpr std::size_t kTreeStates = 100000;

// A tree of kTreeStates states grown by the engine on a real setup (see the file comment), plus queries.
Dataset growPlannerTree(const char* setup, const char* scene, std::uint64_t seed) {
  duet::ProblemSpec spec;
  spec.setup_file = std::string(DUET_ROBOTS_DIR) + "/setups/" + setup + ".json";
  spec.scene_file = std::string(DUET_ROBOTS_DIR) + "/scenes/" + scene + ".json";
  spec.transform = "T1";
  auto p = duet::loadProblem(spec);
  if (!p.ok()) throw std::runtime_error(p.error().describe());
  const duet::BimanualSystem& sys = *p.value().system;
  duet::SystemWorkspace ws(sys.world(), seed);
  std::mt19937_64 rng(seed);
  duet::InterpolationSettings is;
  duet::InterpolationCounters counters;
  constexpr double kRange = 1.2;  // rad, PlannerSettings::range
  Dataset data;
  data.metric = std::make_unique<WeightedWrappedMetric>(sys.metric());
  KdTree tree(sys.metric());
  tree.reserve(kTreeStates + kQueryCount);
  std::vector<duet::VectorX> states;
  states.reserve(kTreeStates + kQueryCount);
  duet::VectorX q;
  if (!sys.randomValidState(rng, ws, q)) throw std::runtime_error("no valid root state");
  states.push_back(q);
  tree.insert(q);
  const std::size_t total = kTreeStates + kQueryCount / 2;
  const int nL = sys.leaderDof();
  while (states.size() < total) {
    duet::VectorX target;
    if (!sys.randomValidState(rng, ws, target, 200)) continue;
    if (data.queries.size() < kQueryCount / 2) data.queries.emplace_back(target);  // a planner sample
    const duet::VectorX from = states[tree.nearest(target).index];
    duet::VectorX d;
    duet::detail::leaderDelta(sys, from.head(nL), target.head(nL), d);  // continuous joints wrapped
    const double dist = d.norm();
    const double fraction = dist > kRange ? kRange / dist : 1.0;
    (void)duet::interpolate(sys, from, target, fraction, is, ws, counters, [&](const duet::VectorX& x) {
      if (states.size() >= total) return;
      states.push_back(x);
      if (states.size() <= kTreeStates) tree.insert(x);
    });
  }
  for (std::size_t i = 0; i < kTreeStates; ++i) data.points.emplace_back(states[i]);
  for (std::size_t i = kTreeStates; i < states.size(); ++i) data.queries.emplace_back(states[i]);  // connect steps
  return data;
}

// The grown tree of a dimension (14: Gen3, 12: UR5), built once.
const Dataset& plannerTree(int dim) {
  static std::map<int, Dataset> cache;
  auto it = cache.find(dim);
  if (it == cache.end()) {
    Dataset d = dim == 12 ? growPlannerTree("dual_ur5", "ur5_sparse", 77) : growPlannerTree("dual_gen3", "gen3_sparse", 77);
    it = cache.emplace(dim, std::move(d)).first;
  }
  return it->second;
}

template <class Index>
struct PlannerBuilt {
  const Dataset* data = nullptr;
  std::unique_ptr<Index> index;
};

// An index over the first n states of the planner tree of dimension dim.
template <class Index>
const PlannerBuilt<Index>& plannerBuilt(int dim, std::size_t n) {
  static std::map<std::pair<int, std::size_t>, PlannerBuilt<Index>> cache;
  const auto key = std::make_pair(dim, n);
  auto it = cache.find(key);
  if (it == cache.end()) {
    PlannerBuilt<Index> b;
    b.data = &plannerTree(dim);
    b.index = std::make_unique<Index>(*b.data->metric);
    b.index->reserve(n);
    for (std::size_t i = 0; i < n && i < b.data->points.size(); ++i) b.index->insert(b.data->points[i]);
    it = cache.emplace(key, std::move(b)).first;
  }
  return it->second;
}

template <class Index>
void runPlannerQueries(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const PlannerBuilt<Index>& b = plannerBuilt<Index>(dim, n);
  const std::vector<Eigen::VectorXd>& queries = b.data->queries;
  std::size_t q = 0;
  for (auto _ : state) {
    const duet::Neighbor nn = b.index->nearest(queries[q]);
    benchmark::DoNotOptimize(nn);
    q = (q + 1) % queries.size();
  }
  state.counters["tree_size"] = static_cast<double>(n);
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

// Where a k-d tree query's time goes, on the planner trees: per query, the wide nodes stepped through (and their
// frontier slots), leaves scanned, exact distances, pushes and pushed nodes dropped when popped, and the bytes of
// boxes, leaf rows and stored points read (counted by the instrumented search, nearest(q, stats): the same answers;
// its time is not the plain query's).
void BM_NearestNeighborVisits(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const PlannerBuilt<KdTree>& b = plannerBuilt<KdTree>(dim, n);
  const std::vector<Eigen::VectorXd>& queries = b.data->queries;
  KdTree::QueryStats stats;
  std::size_t q = 0;
  for (auto _ : state) {
    const duet::Neighbor nn = b.index->nearest(queries[q], stats);
    benchmark::DoNotOptimize(nn);
    q = (q + 1) % queries.size();
  }
  const auto per = [&](std::uint64_t x) { return static_cast<double>(x) / static_cast<double>(stats.queries); };
  state.counters["wide_steps"] = per(stats.wide_steps);
  state.counters["wide_slots"] = per(stats.wide_slots);
  state.counters["leaves"] = per(stats.leaves);
  state.counters["exact"] = per(stats.exact_checks);
  state.counters["pushes"] = per(stats.pushes);
  state.counters["pops_pruned"] = per(stats.pops_pruned);
  state.counters["kB_read"] = per(stats.wide_rows * 2 * 64 + stats.leaf_rows * 64 +
                                  stats.exact_checks * static_cast<std::uint64_t>(dim) * 8) / 1000.0;
}

// The same queries, each repeated 64 times in a row: the nodes it visits are cache-hot and its branches trained, so
// this is about the compute cost of the visits alone (compare BM_NearestNeighbor: the rest is memory and branch
// misses).
void BM_NearestNeighborRepeat(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const auto n = static_cast<std::size_t>(state.range(1));
  const PlannerBuilt<KdTree>& b = plannerBuilt<KdTree>(dim, n);
  const std::vector<Eigen::VectorXd>& queries = b.data->queries;
  std::size_t i = 0;
  for (auto _ : state) {
    const duet::Neighbor nn = b.index->nearest(queries[(i / 64) % queries.size()]);
    benchmark::DoNotOptimize(nn);
    ++i;
  }
}

void BM_NearestNeighbor(benchmark::State& state) { runPlannerQueries<KdTree>(state); }
void BM_NearestNeighborLinear(benchmark::State& state) { runPlannerQueries<LinearScan>(state); }
void BM_NearestNeighborSynthetic(benchmark::State& state) { runQueries<KdTree>(state, true); }
void BM_NearestNeighborSyntheticLinear(benchmark::State& state) { runQueries<LinearScan>(state, true); }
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

void plannerSizes(benchmark::internal::Benchmark* b) {
  for (const std::int64_t dim : {12, 14})
    for (const std::int64_t n : {1000, 10000, 100000}) b->Args({dim, n});
}

}  // namespace

BENCHMARK(BM_NearestNeighbor)->Apply(plannerSizes);
BENCHMARK(BM_NearestNeighborLinear)->Apply(plannerSizes);
BENCHMARK(BM_NearestNeighborVisits)->Apply(plannerSizes);
BENCHMARK(BM_NearestNeighborRepeat)->Apply(plannerSizes);
BENCHMARK(BM_NearestNeighborSynthetic)->Apply(sizes);
BENCHMARK(BM_NearestNeighborSyntheticLinear)->Apply(sizes);
BENCHMARK(BM_NearestNeighborUniform)->Apply(sizes);
BENCHMARK(BM_NearestNeighborUniformLinear)->Apply(sizes);
BENCHMARK(BM_NearestNeighborK10)->Apply(sizes);
BENCHMARK(BM_KdTreeInsert)->Arg(14)->Unit(benchmark::kMillisecond);
