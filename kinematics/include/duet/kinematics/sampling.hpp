#pragma once
/// Uniform random configurations of one arm. Header-only, allocation-free (VectorX has inline storage);
/// the caller owns the random engine.
#include <random>

#include "duet/kinematics/robot_model.hpp"

namespace duet {

/// A configuration drawn uniformly within the model's sampling bounds (position limits; [-pi, pi] for
/// continuous joints) shrunk by `margin` (rad or m) on each side. One draw per joint, in chain order.
inline VectorX randomConfiguration(const RobotModel& m, std::mt19937_64& rng, double margin = 0.0) {
  VectorX q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.samplingLower()[i] + margin, m.samplingUpper()[i] - margin)(rng);
  return q;
}

}  // namespace duet
