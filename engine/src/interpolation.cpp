#include "duet/engine/interpolation.hpp"

namespace duet {

const char* to_string(PredictorMode m) { return m == PredictorMode::kJoint ? "joint" : "cartesian"; }

int jointSteps(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& a_L, const Eigen::Ref<const VectorX>& b_L,
               const InterpolationSettings& s) {
  VectorX d;
  detail::leaderDelta(sys, a_L, b_L, d);
  return std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / s.joint_step - 1e-9)));
}

StateStatus interpolationStep(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& prev,
                              const Eigen::Ref<const VectorX>& q_L, const Eigen::Ref<const VectorX>& seed_F,
                              const InterpolationSettings& s, SystemWorkspace& ws, InterpolationCounters& counters,
                              VectorX& out) {
  const int nL = sys.leaderDof();
  const int nF = sys.followerDof();
  ++counters.steps;
  out.resize(nL + nF);
  out.head(nL) = q_L;
  VectorX q_F(nF);
  ++counters.ik_calls;
  if (sys.lift(q_L, seed_F, ws, q_F) != IkStatus::kSolved) {
    ++counters.ik_failures;
    return StateStatus::kIkFailed;
  }
  out.tail(nF) = q_F;
  // In Cartesian mode the leader step is bounded by joint_step * 4 (a leader jump is refused too).
  const double leader_bound = s.mode == PredictorMode::kJoint ? 1e300 : 4.0 * s.joint_step + s.jump_floor;
  if (!detail::continuous(sys, prev, out, s, leader_bound)) {
    ++counters.jumps;
    return StateStatus::kJump;
  }
  const StateStatus st = sys.check(out, ws);
  switch (st) {
    case StateStatus::kJointLimits: ++counters.limit_failures; break;
    case StateStatus::kSingular: ++counters.singular_failures; break;
    case StateStatus::kCollision:
      ++counters.collision_checks;
      ++counters.collisions;
      break;
    case StateStatus::kValid: ++counters.collision_checks; break;
    default: break;
  }
  return st;
}

}  // namespace duet
