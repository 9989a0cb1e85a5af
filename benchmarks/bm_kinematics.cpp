// BM_Fk/<robot>, BM_Jacobian/<robot>: tip-link forward kinematics and the spatial Jacobian, over a
// pre-generated buffer of random configurations within limits. BM_FkLegacy/<robot>, BM_JacobianLegacy/<robot>:
// the same on the routine the model used before its chain was specialised (tests/support/fk_reference.hpp),
// for a ratio measured in one run. BM_SinCos/<robot>: the sine and cosine of every joint alone by std::sin and
// std::cos (what the previous routine paid); BM_SinCosAll/<robot>: the same by the chain's own sinCosAll.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "duet/kinematics/robot_model.hpp"
#include "duet/kinematics/sampling.hpp"
#include "duet/kinematics/sincos.hpp"
#include "fk_reference.hpp"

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

duet::RobotModel loadRobot(const Robot& r) {
  auto m = duet::RobotModel::fromUrdfFile(std::string(DUET_ROBOTS_DIR) + r.urdf, r.base, r.tip);
  if (!m.ok()) throw std::runtime_error(m.error().describe());
  return std::move(m).value();
}

std::vector<duet::VectorX> configs(const duet::RobotModel& m, std::size_t n) {
  std::mt19937_64 rng(7);
  std::vector<duet::VectorX> out(n, duet::VectorX(m.dof()));
  for (auto& q : out) q = duet::randomConfiguration(m, rng);
  return out;
}

void bmFk(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const auto qs = configs(m, 1024);
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X = m.forwardKinematics(qs[i++ & 1023]);
    benchmark::DoNotOptimize(X);
  }
}

void bmJacobian(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const auto qs = configs(m, 1024);
  duet::Matrix6X J;
  std::size_t i = 0;
  for (auto _ : state) {
    m.jacobian(qs[i++ & 1023], J, duet::JacobianFrame::kSpatial);
    benchmark::DoNotOptimize(J);
  }
}

void bmFkLegacy(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const duet::test::LegacyKinematics legacy(m);
  const auto qs = configs(m, 1024);
  std::size_t i = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X = legacy.forwardKinematics(qs[i++ & 1023]);
    benchmark::DoNotOptimize(X);
  }
}

void bmJacobianLegacy(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const duet::test::LegacyKinematics legacy(m);
  const auto qs = configs(m, 1024);
  duet::Matrix6X J;
  std::size_t i = 0;
  for (auto _ : state) {
    legacy.jacobian(qs[i++ & 1023], J, duet::JacobianFrame::kSpatial);
    benchmark::DoNotOptimize(J);
  }
}

void bmSinCos(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const auto qs = configs(m, 1024);
  const int n = m.dof();
  double s[duet::kMaxDof];
  double c[duet::kMaxDof];
  std::size_t i = 0;
  for (auto _ : state) {
    const duet::VectorX& q = qs[i++ & 1023];
    for (int k = 0; k < n; ++k) {
      s[k] = std::sin(q[k]);
      c[k] = std::cos(q[k]);
    }
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(c);
  }
}

void bmSinCosAll(benchmark::State& state, const Robot* r) {
  const duet::RobotModel m = loadRobot(*r);
  const auto qs = configs(m, 1024);
  const int n = m.dof();
  double s[duet::kMaxDof];
  double c[duet::kMaxDof];
  std::size_t i = 0;
  for (auto _ : state) {
    duet::sinCosAll(qs[i++ & 1023].data(), n, s, c);
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(c);
  }
}

int registerAll() {
  for (const Robot& r : kRobots) {
    benchmark::RegisterBenchmark((std::string("BM_Fk/") + r.name).c_str(), bmFk, &r);
    benchmark::RegisterBenchmark((std::string("BM_Jacobian/") + r.name).c_str(), bmJacobian, &r);
    benchmark::RegisterBenchmark((std::string("BM_FkLegacy/") + r.name).c_str(), bmFkLegacy, &r);
    benchmark::RegisterBenchmark((std::string("BM_JacobianLegacy/") + r.name).c_str(), bmJacobianLegacy, &r);
    benchmark::RegisterBenchmark((std::string("BM_SinCos/") + r.name).c_str(), bmSinCos, &r);
    benchmark::RegisterBenchmark((std::string("BM_SinCosAll/") + r.name).c_str(), bmSinCosAll, &r);
  }
  return 0;
}
const int kRegistered = registerAll();

}  // namespace
