#pragma once
// Helpers shared by the benchmark files (not a hot path).
#include <stdexcept>
#include <string>

#include "duet/engine/problem.hpp"

namespace duet::bench {

/// A problem from the shipped robots/ data: setups/<setup>.json, scenes/<scene>.json, a named transform.
/// Throws std::runtime_error with the loader's message on failure.
inline Problem loadRobotsProblem(const std::string& setup, const std::string& scene, const std::string& transform) {
  const std::string robots = DUET_ROBOTS_DIR;
  ProblemSpec spec;
  spec.setup_file = robots + "/setups/" + setup + ".json";
  spec.scene_file = robots + "/scenes/" + scene + ".json";
  spec.transform = transform;
  auto p = loadProblem(spec);
  if (!p.ok()) throw std::runtime_error(p.error().describe());
  return std::move(p).value();
}

}  // namespace duet::bench
