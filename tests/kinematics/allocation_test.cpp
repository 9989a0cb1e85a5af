// Allocation guard of the SE(3)/SO(3) maps (DESIGN: log/exp never allocate). FK, Jacobians and the IK solvers
// have their guards beside their correctness tests (fk_jacobian_test, ik_*_test).
#include <catch2/catch.hpp>
#include <random>

#include "alloc_counter.hpp"
#include "duet/kinematics/lie.hpp"

using namespace duet;

TEST_CASE("so3 and se3 log and exp round trips allocate nothing", "[kinematics][alloc]") {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Vector6> xis(200);
  for (auto& xi : xis)
    for (int i = 0; i < 6; ++i) xi[i] = n(rng);
  double worst = 0.0;
  test::AllocationScope scope;
  for (const Vector6& xi : xis) {
    const Eigen::Isometry3d X = se3Exp(xi);
    const Vector6 back = se3Log(X);
    const Eigen::Matrix3d R = so3Exp(xi.tail<3>());
    const Eigen::Vector3d w = so3Log(R);
    worst = std::max(worst, (se3Exp(back).matrix() - X.matrix()).norm() + (so3Exp(w) - R).norm());
    (void)adjoint(X);
  }
  const std::size_t allocations = scope.allocations();
  CHECK(allocations == 0);
  CHECK(worst <= 1e-9);
}
