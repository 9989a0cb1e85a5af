#pragma once
// Shared generators of the trajectory tests (seeded, printable).
#include <random>

#include <Eigen/Core>

#include "duet/trajectory/toppra.hpp"

namespace duet::test {

/// A random smooth-ish joint path: a random walk with steps of at most max_step rad per joint.
inline Eigen::MatrixXd randomWalkWaypoints(std::mt19937_64& rng, int dof, int count, double max_step = 0.4) {
  std::uniform_real_distribution<double> start(-2.0, 2.0);
  std::uniform_real_distribution<double> step(-max_step, max_step);
  Eigen::MatrixXd w(dof, count);
  for (int j = 0; j < dof; ++j) w(j, 0) = start(rng);
  for (int k = 1; k < count; ++k) {
    for (int j = 0; j < dof; ++j) w(j, k) = w(j, k - 1) + step(rng);
  }
  return w;
}

/// Random per-joint limits: velocity in [0.5, 3] rad/s, acceleration in [1, 10] rad/s^2.
inline RetimingLimits randomLimits(std::mt19937_64& rng, int dof) {
  std::uniform_real_distribution<double> v(0.5, 3.0);
  std::uniform_real_distribution<double> a(1.0, 10.0);
  RetimingLimits lim;
  lim.velocity.resize(dof);
  lim.acceleration.resize(dof);
  for (int j = 0; j < dof; ++j) {
    lim.velocity[j] = v(rng);
    lim.acceleration[j] = a(rng);
  }
  return lim;
}

}  // namespace duet::test
