#pragma once
/// Convenience loading of a complete planning problem: setup file + scene file + named transform -> a shared
/// BimanualSystem with its collision world. Not a hot path.
#include <memory>
#include <optional>
#include <string>

#include "duet/engine/bimanual_system.hpp"
#include "duet/kinematics/error.hpp"

namespace duet {

struct ProblemSpec {
  std::string setup_file;
  std::string scene_file;         ///< empty: no obstacles
  std::string transform = "T1";   ///< a named transform of the setup
  std::optional<Eigen::Isometry3d> explicit_X_LR;  ///< overrides `transform` (no held object then)
  std::optional<Arm> leader;      ///< default: the setup's default leader
  SystemSettings system;
};

struct Problem {
  std::shared_ptr<const BimanualSetup> setup;
  std::shared_ptr<const Scene> scene;
  std::shared_ptr<const CollisionWorld> world;
  std::shared_ptr<const BimanualSystem> system;
  std::string transform;
  /// Optional: the system on a collision world with extra padding that route search validates against
  /// (withExtraPadding). Pipelines build their own when it is null or padded differently; a caller running
  /// many queries on one problem sets it once.
  std::shared_ptr<const BimanualSystem> route_system;
};

/// Loads and builds everything; errors name the file, field and value.
Expected<Problem> loadProblem(const ProblemSpec& spec);

/// The same problem with the other arm leading (shares setup, scene and collision world).
std::shared_ptr<const BimanualSystem> withLeader(const Problem& p, Arm leader);

/// The problem's system on a new collision world whose padding is the problem's plus `extra` (m): its valid
/// states keep that clearance to every obstacle and between bodies. No reachability box (its states are
/// checked like the problem's otherwise). Throws std::invalid_argument on a negative or non-finite `extra`.
std::shared_ptr<const BimanualSystem> withExtraPadding(const Problem& p, double extra);

}  // namespace duet
