#pragma once
/// Export of a pipeline result: trajectory CSV and JSON (format "duet-trajectory-1") and the data and page of
/// the HTML trajectory viewer (docs/viewer.md). Not a hot path; every function allocates. Thread-safe: pure
/// functions of their const inputs.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"

namespace duet {

/// Descriptive fields of a run written next to the numbers (names as the user gave them).
struct ExportInfo {
  std::string setup;       ///< setup name or file
  std::string scene;       ///< scene name or file ("" = none)
  std::string constraint;  ///< transform name, or "explicit"
  std::uint64_t seed = 0;
  std::string query;       ///< query file ("" = none)
};

/// Column order of the exports: index into the full state [leader; follower] of each left-then-right joint.
std::vector<int> leftRightOrder(const BimanualSystem& sys);

/// Joint names in left/right order ("left/<urdf joint>", ..., "right/<urdf joint>", ...).
std::vector<std::string> leftRightJointNames(const BimanualSystem& sys);

/// The controller's joint names in left/right order (each arm's ArmSetup::controller_joint_names, without an
/// arm prefix: they are the names a controller of that arm knows).
std::vector<std::string> leftRightControllerNames(const BimanualSystem& sys);

/// A controller joint name both arms have (a CSV header of controller names would be ambiguous), or "".
std::string sharedControllerName(const BimanualSystem& sys);

/// Which joint names a CSV header carries.
enum class CsvNames {
  kUrdf,        ///< "left/<urdf joint>": the independent checker's format (the default)
  kController,  ///< the controller names of the setup (leftRightControllerNames); needs sharedControllerName() == ""
};

/// CSV text: header "time,<left joints>,<right joints>", one row of positions (rad or m) per sample, %.17g.
std::string trajectoryCsv(const BimanualSystem& sys, const SampledTrajectory& traj, CsvNames names = CsvNames::kUrdf);

/// The points of a ROS 2 export and what holds between them. Plain aggregate.
struct WaypointSelection {
  double rate = 0.0;          ///< Hz asked for; 0 = every control sample (dense)
  std::vector<int> samples;   ///< indices into the sampled trajectory, increasing, first and last included
  /// Between two consecutive points, the quintic through their positions, velocities and accelerations (what
  /// ROS 2's joint_trajectory_controller interpolates when a point has all three), evaluated at every dense
  /// sample in between and compared with it: the largest joint difference (rad or m), its joint (left/right
  /// index, -1 if none) and time, and the largest constraint residual of the interpolated states (m, rad).
  /// All 0 for dense selections (nothing lies between the points).
  double max_deviation = 0.0;
  int max_deviation_joint = -1;
  double max_deviation_time = 0.0;
  double max_residual_position = 0.0, max_residual_rotation = 0.0;
};

/// The samples nearest to t0 + i / rate (i = 0, 1, ...) and the last one, with what holds between them
/// (WaypointSelection). `rate` <= 0 or above the control rate: every sample. Allocates.
WaypointSelection selectWaypoints(const BimanualSystem& sys, const SampledTrajectory& traj, double rate);

/// Time as ROS 2's builtin_interfaces/Duration: whole seconds and nanoseconds in [0, 1e9), rounded to the
/// nearest nanosecond. `t` >= 0.
struct RosDuration {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};
RosDuration rosDuration(double t);

/// One arm's part of a result as a trajectory_msgs/msg/JointTrajectory (format "duet-ros2-joint-trajectory-1",
/// docs/cli.md): a comment header (what the file is, which points it holds and what holds between them), then
/// the message as a YAML flow mapping that is JSON as well: `header`, `joint_names` (the arm's controller
/// names), `points[]` with `positions`, `velocities`, `accelerations` (URDF chain order) and `time_from_start`
/// {sec, nanosec}. Every float is written with a decimal point (YAML 1.1 readers, as ros2 topic pub uses,
/// read 1e-05 as a string).
std::string ros2JointTrajectory(const Problem& problem, const PipelineResult& result, const ExportInfo& info, Arm arm,
                                const WaypointSelection& points);

/// The "duet-trajectory-1" JSON of a result (positions/velocities/accelerations in left/right order, summary,
/// statistics and phase times).
nlohmann::json trajectoryJson(const Problem& problem, const PipelineResult& result, const ExportInfo& info);

/// Viewer data (docs/viewer.md) of a result: bodies from the collision world, frames at `frame_rate` Hz,
/// end-effector paths, plots (every `plot_stride`-th sample) with limits and residuals.
nlohmann::json viewerData(const Problem& problem, const PipelineResult& result, const ExportInfo& info,
                          double frame_rate = 30.0, int plot_stride = 10);

/// Fills the viewer template: JSON-dumps `data`, escapes every '<' as \u003c and replaces the placeholder
/// "/*DUET_VIEWER_DATA*/null". Returns "" when the template has no placeholder.
std::string fillViewerTemplate(const std::string& template_text, const nlohmann::json& data);

/// Writes `text` to `path` (creating parent directories); false with `error` set on failure.
bool writeTextFile(const std::string& path, const std::string& text, std::string& error);

}  // namespace duet
