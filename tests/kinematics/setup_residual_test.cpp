#include <catch2/catch.hpp>
#include <random>

#include "duet/kinematics/constraint.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {
const char* kSetups[] = {"setups/dual_iiwa14_shelves.json", "setups/dual_gen3.json", "setups/dual_ur5.json"};

BimanualSetup load(const std::string& rel) {
  auto s = loadBimanualSetup(test::robotsPath(rel));
  if (!s.ok()) FAIL(s.error().describe());
  return std::move(s).value();
}

}  // namespace

TEST_CASE("every shipped setup loads with the paper's three named transforms") {
  for (const char* rel : kSetups) {
    const BimanualSetup s = load(rel);
    INFO(rel);
    CHECK(s.transform("T1") != nullptr);
    if (std::string(rel) != "setups/dual_iiwa14_shelves.json") {
      CHECK(s.transform("T2") != nullptr);
      CHECK(s.transform("T3") != nullptr);
    }
    for (const auto& t : s.transforms) {
      CHECK((t.X_LR.linear().transpose() * t.X_LR.linear() - Eigen::Matrix3d::Identity()).norm() <= 1e-12);
      CHECK(t.X_LR.translation().norm() > 0.05);
    }
    for (Arm a : {Arm::kLeft, Arm::kRight}) {
      const auto& arm = s.arm(a);
      REQUIRE(arm.model);
      CHECK(arm.model->accelerationLimits().allFinite());
      CHECK(arm.ee_link >= 0);
    }
  }
}

TEST_CASE("the residual is zero on states built by construction and equals a known offset on perturbed ones") {
  std::mt19937_64 rng(51);
  for (const char* rel : kSetups) {
    const BimanualSetup s = load(rel);
    const RobotModel& L = *s.arm(Arm::kLeft).model;
    const RobotModel& R = *s.arm(Arm::kRight).model;
    for (const auto& t : s.transforms) {
      for (int n = 0; n < 500; ++n) {
        const VectorX qL = randomConfiguration(L, rng);
        const VectorX qR = randomConfiguration(R, rng);
        // Build T from the two poses: by construction the residual vanishes.
        const Eigen::Isometry3d X_WL = s.arm(Arm::kLeft).toolPose(qL);
        const Eigen::Isometry3d X_WR = s.arm(Arm::kRight).toolPose(qR);
        const Eigen::Isometry3d T = X_WL.inverse() * X_WR;
        const ConstraintResidual r0 = constraintResidual(s, qL, qR, T);
        REQUIRE(r0.position_error <= 1e-12);
        REQUIRE(r0.rotation_error <= 1e-12);
        // Perturb the target by a known twist: the residual is minus that twist.
        Vector6 xi;
        for (int k = 0; k < 6; ++k) xi[k] = std::uniform_real_distribution<double>(-0.1, 0.1)(rng);
        const Eigen::Isometry3d T_perturbed = T * se3Exp(xi);
        const ConstraintResidual r = constraintResidual(s, qL, qR, T_perturbed);
        REQUIRE((r.twist + xi).norm() <= 1e-10);
        REQUIRE(r.rotation_error == Approx(xi.tail<3>().norm()).margin(1e-12));
        REQUIRE(r.position_error == Approx(se3Exp(xi).translation().norm()).margin(1e-12));
        // Leader choice does not change the residual magnitude.
        const ConstraintResidual rr = constraintResidual(X_WR, X_WL, leaderToFollower(T_perturbed, Arm::kRight));
        REQUIRE(rr.rotation_error == Approx(r.rotation_error).margin(1e-12));
      }
      (void)t;
    }
  }
}

TEST_CASE("the iiwa shelves key configurations satisfy the benchmark's transform T1") {
  const BimanualSetup s = load("setups/dual_iiwa14_shelves.json");
  const double q14[3][14] = {
      {-0.643091010291, 1.915612102459, -1.796825466782, 1.294544714119, -0.023834531306, -0.876966810663,
       -1.704164316083, 0.713705790608, 1.967510464569, 1.72862128962, 1.297295659493, 0.163509044166,
       -0.933993999347, -0.755538871172},
      {-0.599731252057, 1.489780849655, -1.473967982736, 1.290536608179, -0.044210619068, -0.879371257272,
       -1.160346171551, 0.647808550705, 1.542018295367, 1.401203361543, 1.293142865141, 0.146914169008,
       -0.934872770232, -1.276886907387},
      {-0.199499421608, 0.914073995119, -2.236618320862, 0.52388791959, 0.799844191361, -1.357539800694,
       -1.015309281631, 0.241607502144, 0.902266536215, 2.289741350744, 0.528685425418, -0.86368159691,
       -1.41231344961, -1.345402700609}};
  const NamedTransform* t = s.transform("T1");
  REQUIRE(t);
  for (const auto& q : q14) {
    VectorX qL(7), qR(7);
    for (int i = 0; i < 7; ++i) {
      qL[i] = q[i];
      qR[i] = q[7 + i];
    }
    const ConstraintResidual r = constraintResidual(s, qL, qR, t->X_LR);
    // The reference configurations are printed to 12 digits.
    CHECK(r.position_error <= 1e-9);
    CHECK(r.rotation_error <= 1e-9);
  }
}
