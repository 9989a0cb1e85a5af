// Inverse kinematics. Inputs come from pre-generated buffers (seeded), setup is outside the timed loops.
//   BM_IkDlsWarm/<robot>: DLS warm start, seed 0.01 rad (every joint, alternating sign) from the answer.
//   BM_IkDlsCold/<robot>: DLS with random restarts from nothing; counters success_rate, mean_iterations,
//                         mean_restarts.
//   BM_IkAnalytic/ur5: all 8 branches of the UR5 solver (solveAll) on the URDF (closed form on its identified twists).
//   BM_IkAnalyticRaw/ur5: the closed form alone, all 8 branches (solveBranch computes them all).
//   BM_IkAnalytic/iiwa14: all 8 branches of the iiwa14 solver at one arm angle psi (solveAllBranches).
//   BM_IkAnalyticNearest/<robot>: the IkSolver::solve of the analytic solvers (branch/psi of a seed).
//   BM_ChartFollower/<setup>/dls_warm: one evaluation of the engine's chart sigma (BimanualSystem::lift: the
//                                      follower's warm DLS from the previous follower state along a leader path
//                                      with 0.01 rad steps).
#include <benchmark/benchmark.h>

#include <algorithm>

#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "duet/engine/problem.hpp"
#include "duet/kinematics/setup.hpp"
#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/sampling.hpp"
#include "duet/kinematics/ik_factory.hpp"
#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/ik_ur5.hpp"

namespace {

struct Robot {
  const char* name;
  const char* urdf;
  const char* base;
  const char* tip;
};
const Robot kRobots[] = {{"ur5", "/urdf/ur5.urdf", "base_link", "tool0"},
                         {"iiwa14", "/urdf/iiwa14_convex.urdf", "base", "iiwa_link_7"},
                         {"gen3", "/urdf/kinova_gen3.urdf", "base_link", "end_effector_link"}};

std::shared_ptr<const duet::RobotModel> loadRobot(const Robot& r) {
  auto m = duet::RobotModel::fromUrdfFile(std::string(DUET_ROBOTS_DIR) + r.urdf, r.base, r.tip);
  if (!m.ok()) throw std::runtime_error(m.error().describe());
  return std::make_shared<const duet::RobotModel>(std::move(m).value());
}

std::vector<duet::VectorX> configs(const duet::RobotModel& m, std::size_t n, double margin) {
  std::mt19937_64 rng(11);
  std::vector<duet::VectorX> out(n, duet::VectorX(m.dof()));
  for (auto& q : out) q = duet::randomConfiguration(m, rng, margin);
  return out;
}

void bmDlsWarm(benchmark::State& state, const Robot* r) {
  const auto m = loadRobot(*r);
  const duet::DlsIkSolver solver(m);
  const auto qs = configs(*m, 1024, 0.1);
  std::vector<Eigen::Isometry3d> targets;
  std::vector<duet::VectorX> seeds;
  for (const auto& q : qs) {
    targets.push_back(m->forwardKinematics(q));
    duet::VectorX s = q;
    for (int i = 0; i < s.size(); ++i) s[i] += (i % 2 ? 0.01 : -0.01);
    seeds.push_back(s);
  }
  duet::IkWorkspace ws(1);
  duet::VectorX sol;
  std::size_t k = 0;
  long ok = 0;
  long iters = 0;
  long n = 0;
  for (auto _ : state) {
    const duet::IkStatus st = solver.solve(targets[k], seeds[k], ws, sol);
    benchmark::DoNotOptimize(sol.data());
    ok += st == duet::IkStatus::kSolved;
    iters += ws.iterations;
    ++n;
    k = (k + 1) % targets.size();
  }
  state.counters["success_rate"] = n ? double(ok) / double(n) : 0.0;
  state.counters["mean_iterations"] = n ? double(iters) / double(n) : 0.0;
}

void bmDlsCold(benchmark::State& state, const Robot* r) {
  const auto m = loadRobot(*r);
  const duet::DlsIkSolver solver(m);
  const auto qs = configs(*m, 1024, 0.0);
  std::vector<Eigen::Isometry3d> targets;
  for (const auto& q : qs) targets.push_back(m->forwardKinematics(q));
  duet::IkWorkspace ws(2);
  duet::VectorX sol;
  std::size_t k = 0;
  long ok = 0;
  long iters = 0;
  long restarts = 0;
  long n = 0;
  for (auto _ : state) {
    const duet::IkStatus st = solver.solveCold(targets[k], ws, sol);
    benchmark::DoNotOptimize(sol.data());
    ok += st == duet::IkStatus::kSolved;
    iters += ws.iterations;
    restarts += ws.restarts;
    ++n;
    k = (k + 1) % targets.size();
  }
  state.counters["success_rate"] = n ? double(ok) / double(n) : 0.0;
  state.counters["mean_iterations"] = n ? double(iters) / double(n) : 0.0;
  state.counters["mean_restarts"] = n ? double(restarts) / double(n) : 0.0;
}

struct Ur5Fixture {
  std::shared_ptr<const duet::RobotModel> model = loadRobot(kRobots[0]);
  duet::Ur5IkSolver solver{model};
  std::vector<Eigen::Isometry3d> targets;
  std::vector<duet::VectorX> seeds;
  Ur5Fixture() {
    for (const auto& q : configs(*model, 1024, 0.1)) {
      targets.push_back(model->forwardKinematics(q));
      duet::VectorX s = q;
      for (int i = 0; i < s.size(); ++i) s[i] += (i % 2 ? 0.01 : -0.01);
      seeds.push_back(s);
    }
  }
};

void bmAnalyticUr5(benchmark::State& state) {
  const Ur5Fixture f;
  duet::IkSolutions sols;
  std::size_t k = 0;
  long n_solutions = 0;
  long n = 0;
  for (auto _ : state) {
    (void)f.solver.solveAll(f.targets[k], sols);
    benchmark::DoNotOptimize(sols.q[0].data());
    n_solutions += sols.size;
    ++n;
    k = (k + 1) % f.targets.size();
  }
  state.counters["mean_solutions"] = n ? double(n_solutions) / double(n) : 0.0;
}

void bmAnalyticRawUr5(benchmark::State& state) {
  const Ur5Fixture f;
  duet::VectorX q;
  std::size_t k = 0;
  for (auto _ : state) {
    (void)f.solver.solveBranch(f.targets[k], 0, 0.0, q);
    benchmark::DoNotOptimize(q.data());
    k = (k + 1) % f.targets.size();
  }
}

void bmAnalyticNearestUr5(benchmark::State& state) {
  const Ur5Fixture f;
  duet::IkWorkspace ws(1);
  duet::VectorX q;
  std::size_t k = 0;
  for (auto _ : state) {
    (void)f.solver.solve(f.targets[k], f.seeds[k], ws, q);
    benchmark::DoNotOptimize(q.data());
    k = (k + 1) % f.targets.size();
  }
}

void bmAnalyticIiwa(benchmark::State& state, bool nearest) {
  const auto model = loadRobot(kRobots[1]);
  const duet::IiwaIkSolver solver(model);
  std::vector<Eigen::Isometry3d> targets;
  std::vector<duet::VectorX> seeds;
  std::vector<double> psis;
  for (const auto& q : configs(*model, 1024, 0.1)) {
    targets.push_back(model->forwardKinematics(q));
    duet::VectorX s = q;
    for (int i = 0; i < s.size(); ++i) s[i] += (i % 2 ? 0.01 : -0.01);
    seeds.push_back(s);
    psis.push_back(solver.psiAndBranchOf(q).psi);
  }
  duet::IkSolutions sols;
  duet::IkWorkspace ws(1);
  duet::VectorX q;
  std::size_t k = 0;
  long n_solutions = 0;
  long n = 0;
  for (auto _ : state) {
    if (nearest) {
      n_solutions += solver.solve(targets[k], seeds[k], ws, q) == duet::IkStatus::kSolved;
      benchmark::DoNotOptimize(q.data());
    } else {
      (void)solver.solveAllBranches(targets[k], psis[k], sols);
      benchmark::DoNotOptimize(sols.q[0].data());
      n_solutions += sols.size;
    }
    ++n;
    k = (k + 1) % targets.size();
  }
  state.counters[nearest ? "success_rate" : "mean_solutions"] = n ? double(n_solutions) / double(n) : 0.0;
}

// One evaluation of the engine's chart (BimanualSystem::lift, the follower's warm DLS corrector): the follower
// for leader q_L seeded with the follower state of the previous leader configuration on a 0.01 rad step.
// Counters: success_rate, mean_jump and max_jump (inf-norm follower change, rad).
void bmChart(benchmark::State& state, const char* setup_file, const char* scene_file) {
  duet::ProblemSpec spec;
  spec.setup_file = std::string(DUET_ROBOTS_DIR) + "/setups/" + setup_file;
  spec.scene_file = std::string(DUET_ROBOTS_DIR) + "/scenes/" + scene_file;
  auto loaded = duet::loadProblem(spec);
  if (!loaded.ok()) throw std::runtime_error(loaded.error().describe());
  const duet::Problem problem = std::move(loaded).value();
  const duet::BimanualSystem& sys = *problem.system;
  duet::SystemWorkspace ws(sys.world());
  std::mt19937_64 rng(21);
  std::vector<duet::VectorX> leaders;
  std::vector<duet::VectorX> seeds;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  duet::VectorX q(sys.dof());
  while (leaders.size() < 256 && sys.randomValidState(rng, ws, q)) {
    duet::VectorX dir(nL);
    for (int j = 0; j < nL; ++j) dir[j] = std::uniform_real_distribution<double>(-0.01, 0.01)(rng);
    leaders.push_back(q.head(nL) + dir);
    seeds.push_back(q.tail(nF));
  }
  if (leaders.empty()) throw std::runtime_error("no chart states");
  duet::VectorX qF;
  std::size_t k = 0;
  long ok = 0;
  long n = 0;
  double jump_sum = 0.0;
  double jump_max = 0.0;
  for (auto _ : state) {
    const duet::IkStatus st = sys.lift(leaders[k], seeds[k], ws, qF);
    benchmark::DoNotOptimize(qF.data());
    if (st == duet::IkStatus::kSolved) {
      ++ok;
      const double jump = (qF - seeds[k]).cwiseAbs().maxCoeff();
      jump_sum += jump;
      jump_max = std::max(jump_max, jump);
    }
    ++n;
    k = (k + 1) % leaders.size();
  }
  state.counters["success_rate"] = n ? double(ok) / double(n) : 0.0;
  state.counters["mean_jump"] = ok ? jump_sum / double(ok) : 0.0;
  state.counters["max_jump"] = jump_max;
}

}  // namespace

BENCHMARK_CAPTURE(bmAnalyticIiwa, all, false)->Name("BM_IkAnalytic/iiwa14");
BENCHMARK_CAPTURE(bmAnalyticIiwa, nearest, true)->Name("BM_IkAnalyticNearest/iiwa14");
BENCHMARK_CAPTURE(bmChart, ur5, "dual_ur5.json", "ur5_none.json")->Name("BM_ChartFollower/dual_ur5/dls_warm");
BENCHMARK_CAPTURE(bmChart, iiwa, "dual_iiwa14_shelves.json", "iiwa_shelves.json")->Name("BM_ChartFollower/dual_iiwa14/dls_warm");
BENCHMARK_CAPTURE(bmChart, gen3, "dual_gen3.json", "gen3_none.json")->Name("BM_ChartFollower/dual_gen3/dls_warm");
BENCHMARK(bmAnalyticUr5)->Name("BM_IkAnalytic/ur5");
BENCHMARK(bmAnalyticRawUr5)->Name("BM_IkAnalyticRaw/ur5");
BENCHMARK(bmAnalyticNearestUr5)->Name("BM_IkAnalyticNearest/ur5");
BENCHMARK_CAPTURE(bmDlsWarm, ur5, &kRobots[0])->Name("BM_IkDlsWarm/ur5");
BENCHMARK_CAPTURE(bmDlsWarm, iiwa14, &kRobots[1])->Name("BM_IkDlsWarm/iiwa14");
BENCHMARK_CAPTURE(bmDlsWarm, gen3, &kRobots[2])->Name("BM_IkDlsWarm/gen3");
BENCHMARK_CAPTURE(bmDlsCold, ur5, &kRobots[0])->Name("BM_IkDlsCold/ur5");
BENCHMARK_CAPTURE(bmDlsCold, iiwa14, &kRobots[1])->Name("BM_IkDlsCold/iiwa14");
BENCHMARK_CAPTURE(bmDlsCold, gen3, &kRobots[2])->Name("BM_IkDlsCold/gen3");
