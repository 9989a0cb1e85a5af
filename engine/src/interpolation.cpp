#include "duet/engine/interpolation.hpp"

#include <algorithm>
#include <cmath>

namespace duet {

const char* to_string(PredictorMode m) { return m == PredictorMode::kJoint ? "joint" : "cartesian"; }

int jointSteps(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& a_L, const Eigen::Ref<const VectorX>& b_L,
               const InterpolationSettings& s) {
  VectorX d;
  detail::leaderDelta(sys, a_L, b_L, d);
  return std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / s.joint_step - 1e-9)));
}

bool continuousOnEitherChart(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& prev,
                             const Eigen::Ref<const VectorX>& next, const InterpolationSettings& s) {
  const int nL = sys.leaderDof(), n = sys.dof();
  double dL = 0.0, dF = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = next[i] - prev[i];
    const double d = std::abs(sys.wraps(i) ? wrapAngle(x) : x);
    (i < nL ? dL : dF) = std::max(i < nL ? dL : dF, d);
  }
  // The driving arm's step: joint_step in joint mode, up to 4 joint_step + jump_floor in Cartesian mode
  // (interpolationStep's leader bound); slack for rounding and for the reach tolerance where two trees met.
  const double drive =
      (s.mode == PredictorMode::kJoint ? s.joint_step : 4.0 * s.joint_step + s.jump_floor) * (1.0 + 1e-9) + s.reach_tolerance;
  return (dL <= drive && dF <= s.jump_ratio * dL + s.jump_floor) || (dF <= drive && dL <= s.jump_ratio * dF + s.jump_floor);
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
  const IkStatus ik = sys.liftStep(q_L, seed_F, ws, q_F);
  counters.ik_evaluations += static_cast<std::uint64_t>(ws.ik.iterations);
  if (ik != IkStatus::kSolved) {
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
