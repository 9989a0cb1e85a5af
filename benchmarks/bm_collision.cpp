// Collision checking of a bimanual state (FK of both arms included): CollisionWorld::isValid over pre-generated
// seeded random states, half collision-free and half colliding (when a setup has too few of one kind, the
// buffer holds what 200k draws gave; the counter `collision_fraction` reports the actual mix).
//   BM_CollisionCheck/<setup>/<scene>     the module's checker (pre-tests, own narrow phase, early exit)
//   BM_CollisionCheckFree/<setup>/<scene> the same on the collision-free half only (no early exit: every pair)
//   BM_CollisionCheckFcl/<setup>/<scene>  the plain-FCL baseline (same candidate pairs and order, FCL AABB
//                                         pre-test, fcl::collide with libccd, Convexd hulls)
//   BM_CollisionFk/<setup>/<scene>        the two forwardKinematicsAll passes alone on the same states (the FK
//                                         share of BM_CollisionCheck; kinematics/ owns it)
// BM_CollisionCheck* report the work of one check, mean over their states (CollisionWorld::isValidCounted):
// body_pretests (exact body-pair pre-tests), body_passed, shape_pretests, narrow (kernels run), gjk, bvh_nodes,
// posed (moving bodies whose shapes were posed).
// UR5 and Gen3 carry their T1 held object (attached to the left tool); the iiwa shelves setup has none.
// Run: build/benchmarks/duet_benchmarks --benchmark_filter=Collision --benchmark_repetitions=10
//      --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "duet/collision/collision_world.hpp"
#include "duet/collision/fcl_reference.hpp"
#include "duet/collision/scene.hpp"
#include "duet/kinematics/setup.hpp"
#include "duet/kinematics/sampling.hpp"

namespace {

constexpr std::size_t kStatesPerKind = 512;
constexpr int kMaxDraws = 200000;

struct CollisionBench {
  duet::BimanualSetup setup;
  duet::Scene scene;
  std::unique_ptr<duet::CollisionWorld> world;
  std::vector<std::pair<duet::VectorX, duet::VectorX>> states;
  double collision_fraction = 0.0;
};

std::shared_ptr<CollisionBench> makeBench(const std::string& setup_name, const std::string& scene_name,
                                          const std::string& held) {
  auto b = std::make_shared<CollisionBench>();
  const std::string dir = DUET_ROBOTS_DIR;
  auto s = duet::loadBimanualSetup(dir + "/setups/" + setup_name + ".json");
  auto sc = duet::loadScene(dir + "/scenes/" + scene_name + ".json");
  if (!s.ok() || !sc.ok()) return nullptr;
  b->setup = std::move(s).value();
  b->scene = std::move(sc).value();
  duet::CollisionWorldOptions options;
  options.held_transform = held;
  auto w = duet::CollisionWorld::create(b->setup, b->scene, options);
  if (!w.ok()) return nullptr;
  b->world = std::make_unique<duet::CollisionWorld>(std::move(w).value());
  duet::CollisionContext ctx(*b->world);
  std::mt19937_64 rng(777);
  std::vector<std::pair<duet::VectorX, duet::VectorX>> valid, invalid;
  auto draw = [&](const duet::RobotModel& m) { return duet::randomConfiguration(m, rng); };
  for (int i = 0; i < kMaxDraws && (valid.size() < kStatesPerKind || invalid.size() < kStatesPerKind); ++i) {
    duet::VectorX ql = draw(*b->setup.arms[0].model);
    duet::VectorX qr = draw(*b->setup.arms[1].model);
    auto& bucket = b->world->isValid(ql, qr, ctx) ? valid : invalid;
    if (bucket.size() < kStatesPerKind) bucket.emplace_back(ql, qr);
  }
  b->states = valid;
  b->states.insert(b->states.end(), invalid.begin(), invalid.end());
  std::shuffle(b->states.begin(), b->states.end(), rng);
  b->collision_fraction = static_cast<double>(invalid.size()) / static_cast<double>(b->states.size());
  return b;
}

void bmCheck(benchmark::State& state, std::shared_ptr<CollisionBench> b, bool free_only) {
  if (!b) {
    state.SkipWithError("cannot load setup/scene");
    return;
  }
  duet::CollisionContext ctx(*b->world);
  std::vector<std::pair<duet::VectorX, duet::VectorX>> free_states;
  if (free_only)
    for (const auto& s : b->states)
      if (b->world->isValid(s.first, s.second, ctx)) free_states.push_back(s);
  const auto& states = free_only ? free_states : b->states;
  if (states.empty()) {
    state.SkipWithError("no states");
    return;
  }
  std::size_t i = 0;
  int collisions = 0;
  for (auto _ : state) {
    const auto& s = states[i];
    const bool v = b->world->isValid(s.first, s.second, ctx);
    collisions += v ? 0 : 1;
    benchmark::DoNotOptimize(v);
    i = (i + 1) % states.size();
  }
  state.counters["collision_fraction"] = free_only ? 0.0 : b->collision_fraction;
  state.counters["pairs"] = static_cast<double>(b->world->candidatePairs().size());
  state.counters["body_pairs"] = static_cast<double>(b->world->candidateBodyPairs().size());
  // The work of one check, mean over the states in the order the loop visits them (a fresh context, as above).
  duet::CollisionContext count_ctx(*b->world);
  duet::CheckCounts counts;
  for (const auto& s : states) benchmark::DoNotOptimize(b->world->isValidCounted(s.first, s.second, count_ctx, counts));
  const double n = static_cast<double>(states.size());
  state.counters["body_pretests"] = counts.body_pretests / n;
  state.counters["body_passed"] = counts.body_passed / n;
  state.counters["shape_pretests"] = counts.shape_pretests / n;
  state.counters["narrow"] = counts.narrow_tests / n;
  state.counters["gjk"] = counts.gjk_tests / n;
  state.counters["bvh_nodes"] = counts.bvh_nodes / n;
  state.counters["posed"] = counts.bodies_posed / n;
  benchmark::DoNotOptimize(collisions);
}

void bmFk(benchmark::State& state, std::shared_ptr<CollisionBench> b) {
  if (!b) {
    state.SkipWithError("cannot load setup/scene");
    return;
  }
  std::vector<Eigen::Isometry3d> X[2];
  for (int a = 0; a < 2; ++a)
    X[a].resize(static_cast<std::size_t>(b->setup.arms[a].model->numLinks()));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& s = b->states[i];
    b->setup.arms[0].model->forwardKinematicsAll(s.first, X[0].data());
    b->setup.arms[1].model->forwardKinematicsAll(s.second, X[1].data());
    benchmark::DoNotOptimize(X[0].data());
    benchmark::DoNotOptimize(X[1].data());
    benchmark::ClobberMemory();
    i = (i + 1) % b->states.size();
  }
}

void bmCheckFcl(benchmark::State& state, std::shared_ptr<CollisionBench> b) {
  if (!b) {
    state.SkipWithError("cannot load setup/scene");
    return;
  }
  duet::FclReferenceChecker fcl(*b->world);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& s = b->states[i];
    benchmark::DoNotOptimize(fcl.isValidBaseline(s.first, s.second));
    i = (i + 1) % b->states.size();
  }
  state.counters["collision_fraction"] = b->collision_fraction;
}

struct Registration {
  Registration() {
    const struct {
      const char* setup;
      const char* scene;
      const char* held;
    } cases[] = {{"dual_ur5", "ur5_none", "T1"},        {"dual_ur5", "ur5_sparse", "T1"},
                 {"dual_ur5", "ur5_dense", "T1"},       {"dual_gen3", "gen3_none", "T1"},
                 {"dual_gen3", "gen3_sparse", "T1"},    {"dual_gen3", "gen3_dense", "T1"},
                 {"dual_iiwa14_shelves", "iiwa_shelves", ""}};
    for (const auto& c : cases) {
      // Loaded lazily on first use so that filtering other benchmarks costs nothing.
      auto holder = std::make_shared<std::shared_ptr<CollisionBench>>();
      const std::string setup = c.setup, scene = c.scene, held = c.held;
      auto get = [holder, setup, scene, held]() {
        if (!*holder) *holder = makeBench(setup, scene, held);
        return *holder;
      };
      const std::string suffix = setup + "/" + scene;
      benchmark::RegisterBenchmark(("BM_CollisionCheck/" + suffix).c_str(),
                                   [get](benchmark::State& st) { bmCheck(st, get(), false); });
      benchmark::RegisterBenchmark(("BM_CollisionCheckFree/" + suffix).c_str(),
                                   [get](benchmark::State& st) { bmCheck(st, get(), true); });
      benchmark::RegisterBenchmark(("BM_CollisionCheckFcl/" + suffix).c_str(),
                                   [get](benchmark::State& st) { bmCheckFcl(st, get()); });
      benchmark::RegisterBenchmark(("BM_CollisionFk/" + suffix).c_str(), [get](benchmark::State& st) { bmFk(st, get()); });
    }
  }
};
const Registration kRegistration;

}  // namespace
