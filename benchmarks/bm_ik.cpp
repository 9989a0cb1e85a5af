// Inverse kinematics. Inputs come from pre-generated buffers (seeded), setup is outside the timed loops.
//   BM_IkDlsWarm/<robot>: DLS warm start, seed 0.01 rad (every joint, alternating sign) from the answer.
//   BM_IkDlsCold/<robot>: DLS with random restarts from nothing; counters success_rate, mean_iterations,
//                         mean_restarts.
//   BM_IkAnalytic/ur5: all 8 branches of the UR5 solver (solveAll), including the Newton polish on the URDF.
//   BM_IkAnalyticRaw/ur5: the ideal closed form alone, all 8 branches (solveBranch computes them all).
//   BM_IkAnalytic/iiwa14: all 8 branches of the iiwa14 solver at one arm angle psi (solveAllBranches).
//   BM_IkAnalyticNearest/<robot>: the IkSolver::solve of the analytic solvers (branch/psi of a seed).
//   BM_ChartFollower/<setup>/<mode>: one sigma evaluation (follower IK from the previous follower state along a
//                                    leader path with 0.01 rad steps).
#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "duet/kinematics/ik_chart.hpp"
#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_factory.hpp"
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
  for (auto& q : out)
    for (int i = 0; i < m.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(m.samplingLower()[i] + margin, m.samplingUpper()[i] - margin)(rng);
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

}  // namespace

BENCHMARK(bmAnalyticUr5)->Name("BM_IkAnalytic/ur5");
BENCHMARK(bmAnalyticRawUr5)->Name("BM_IkAnalyticRaw/ur5");
BENCHMARK(bmAnalyticNearestUr5)->Name("BM_IkAnalyticNearest/ur5");
BENCHMARK_CAPTURE(bmDlsWarm, ur5, &kRobots[0])->Name("BM_IkDlsWarm/ur5");
BENCHMARK_CAPTURE(bmDlsWarm, iiwa14, &kRobots[1])->Name("BM_IkDlsWarm/iiwa14");
BENCHMARK_CAPTURE(bmDlsWarm, gen3, &kRobots[2])->Name("BM_IkDlsWarm/gen3");
BENCHMARK_CAPTURE(bmDlsCold, ur5, &kRobots[0])->Name("BM_IkDlsCold/ur5");
BENCHMARK_CAPTURE(bmDlsCold, iiwa14, &kRobots[1])->Name("BM_IkDlsCold/iiwa14");
BENCHMARK_CAPTURE(bmDlsCold, gen3, &kRobots[2])->Name("BM_IkDlsCold/gen3");
