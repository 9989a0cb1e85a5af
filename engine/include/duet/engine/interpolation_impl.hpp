#pragma once
// Template implementation of interpolate(); included by interpolation.hpp only.
#include <cmath>

#include "duet/kinematics/lie.hpp"

namespace duet {

namespace detail {
/// Leader joint delta with continuous joints wrapped.
inline void leaderDelta(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& a, const Eigen::Ref<const VectorX>& b,
                        VectorX& d) {
  const int n = sys.leaderDof();
  d.resize(n);
  for (int i = 0; i < n; ++i) {
    const double x = b[i] - a[i];
    d[i] = sys.wraps(i) ? wrapAngle(x) : x;
  }
}
/// Largest wrapped absolute difference of two full states (rad, infinity norm; continuous joints wrapped).
inline double wrappedMaxAbs(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& a, const Eigen::Ref<const VectorX>& b) {
  double m = 0.0;
  for (int i = 0; i < a.size(); ++i) {
    const double x = b[i] - a[i];
    m = std::max(m, std::abs(sys.wraps(i) ? wrapAngle(x) : x));
  }
  return m;
}
/// Continuity of one step (both parts) under the bound of the settings.
inline bool continuous(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& prev, const Eigen::Ref<const VectorX>& next,
                       const InterpolationSettings& s, double leader_bound) {
  const int nL = sys.leaderDof();
  double dL = 0.0;
  for (int i = 0; i < nL; ++i) {
    const double x = next[i] - prev[i];
    dL = std::max(dL, std::abs(sys.wraps(i) ? wrapAngle(x) : x));
  }
  if (dL > leader_bound) return false;
  double dF = 0.0;
  for (int i = nL; i < sys.dof(); ++i) dF = std::max(dF, std::abs(next[i] - prev[i]));  // follower: unwrapped
  return dF <= s.jump_ratio * dL + s.jump_floor;
}
}  // namespace detail

template <class Emit>
EdgeOutcome interpolate(const BimanualSystem& sys, const Eigen::Ref<const VectorX>& from, const Eigen::Ref<const VectorX>& to,
                        double fraction, const InterpolationSettings& s, SystemWorkspace& ws,
                        InterpolationCounters& counters, Emit&& emit) {
  EdgeOutcome out;
  const int nL = sys.leaderDof();
  const int n = sys.dof();
  const int nF = sys.followerDof();
  VectorX d;
  detail::leaderDelta(sys, from.head(nL), to.head(nL), d);
  d *= fraction;
  // The follower is predicted too, linearly toward its value in the target (at `fraction` of the way): the
  // corrector then projects the prediction onto the manifold. For a redundant follower this walks its
  // self-motion toward the target's, so an edge can land exactly on the target state.
  VectorX end_F(nF);
  for (int i = 0; i < nF; ++i) {
    const double x = to[nL + i] - from[nL + i];
    end_F[i] = from[nL + i] + fraction * (sys.wraps(nL + i) ? wrapAngle(x) : x);
  }
  VectorX prev = from;
  VectorX q(n);
  VectorX q_L(nL);
  VectorX seed_F(nF);
  // Corrector of step k of K for the leader configuration in q_L: follower predicted toward end_F, solved,
  // checked; emits the state and advances `prev`. False when the step is refused (out.stop says why).
  auto correct = [&](int k, int K) {
    seed_F = prev.tail(nF) + (end_F - prev.tail(nF)) / static_cast<double>(K - k + 1);
    const StateStatus st = interpolationStep(sys, prev, q_L, seed_F, s, ws, counters, q);
    if (st != StateStatus::kValid) {
      out.stop = st;
      return false;
    }
    emit(static_cast<const VectorX&>(q));
    ++out.steps_valid;
    prev = q;
    return true;
  };
  if (s.mode == PredictorMode::kJoint) {
    const int K = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / s.joint_step - 1e-9)));
    for (int k = 1; k <= K; ++k) {
      q_L = from.head(nL) + (static_cast<double>(k) / K) * d;
      if (k == K && fraction >= 1.0) {
        // land exactly on the target's leader coordinates (continuous joints keep the unwrapped walk)
        for (int i = 0; i < nL; ++i) q_L[i] = from[i] + d[i];
      }
      if (!correct(k, K)) return out;
    }
  } else {
    // Cartesian predictor: interpolate the leader tool pose; the leader follows by warm IK.
    const Eigen::Isometry3d X_a = sys.leaderToolPose(from.head(nL));
    const Eigen::Isometry3d X_b = sys.leaderToolPose(to.head(nL));
    const Eigen::Vector3d dp = fraction * (X_b.translation() - X_a.translation());
    const Eigen::Vector3d dw = fraction * so3Log(X_a.linear().transpose() * X_b.linear());
    const int K = std::max(1, static_cast<int>(std::ceil(std::max(dp.norm() / s.cartesian_step,
                                                                   dw.norm() / s.cartesian_rotation_step) - 1e-9)));
    for (int k = 1; k <= K; ++k) {
      const double a = static_cast<double>(k) / K;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = X_a.translation() + a * dp;
      X.linear() = X_a.linear() * so3Exp(a * dw);
      // The leader's seed is predicted toward its target configuration as the follower's is: a redundant
      // leader then lands on the target state (not just its pose) and the edge can connect.
      VectorX seed_L = prev.head(nL);
      for (int i = 0; i < nL; ++i) {
        const double x = to[i] - prev[i];
        seed_L[i] += fraction >= 1.0 ? (sys.wraps(i) ? wrapAngle(x) : x) / static_cast<double>(K - k + 1) : 0.0;
      }
      ++counters.ik_calls;
      if (sys.leaderCorrector().solve(sys.leaderTipTarget(X), seed_L, ws.ik, q_L) != IkStatus::kSolved) {
        ++counters.ik_failures;
        ++counters.steps;
        out.stop = StateStatus::kIkFailed;
        return out;
      }
      if (!correct(k, K)) return out;
    }
  }
  if (fraction >= 1.0) out.reached = detail::wrappedMaxAbs(sys, prev, to) <= s.reach_tolerance;
  return out;
}

template <class Emit>
EdgeOutcome interpolateDual(const BimanualSystem& sys, const BimanualSystem* swapped, const Eigen::Ref<const VectorX>& from,
                            const Eigen::Ref<const VectorX>& to, double fraction, const InterpolationSettings& s,
                            SystemWorkspace& ws, InterpolationCounters& counters, Emit&& emit, int max_switches) {
  if (!swapped || s.mode != PredictorMode::kJoint) return interpolate(sys, from, to, fraction, s, ws, counters, emit);
  const int n = sys.dof();
  // The target: `to`, or the point at `fraction` of the joint-space way (both arms) when the edge is cut.
  VectorX target(n);
  if (fraction >= 1.0) {
    target = to;
  } else {
    for (int i = 0; i < n; ++i) {
      const double x = to[i] - from[i];
      target[i] = from[i] + fraction * (sys.wraps(i) ? wrapAngle(x) : x);
    }
  }
  EdgeOutcome total;
  VectorX cur = from;
  VectorX a(n), b(n), back(n);
  bool primary = true;
  for (int switches = 0;; ++switches) {
    EdgeOutcome e;
    if (primary) {
      a = cur;  // interpolate reads its start throughout the walk: not `cur`, which the walk advances
      e = interpolate(sys, a, target, 1.0, s, ws, counters, [&](const VectorX& q) {
        emit(q);
        cur = q;
      });
    } else {
      swapRoles(sys, cur, a);
      swapRoles(sys, target, b);
      e = interpolate(*swapped, a, b, 1.0, s, ws, counters, [&](const VectorX& q) {
        swapRoles(*swapped, q, back);
        emit(static_cast<const VectorX&>(back));
        cur = back;
      });
    }
    total.steps_valid += e.steps_valid;
    total.stop = e.stop;
    if (e.reached) {
      total.reached = fraction >= 1.0;
      total.stop = StateStatus::kValid;
      return total;
    }
    const bool chart_breakdown =
        e.stop == StateStatus::kJump || e.stop == StateStatus::kSingular || e.stop == StateStatus::kIkFailed;
    if (!chart_breakdown || switches >= max_switches || (switches > 0 && e.steps_valid == 0)) return total;
    primary = !primary;
  }
}

}  // namespace duet
