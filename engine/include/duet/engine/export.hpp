#pragma once
/// Export of a pipeline result: trajectory CSV and JSON (format "duet-trajectory-1") and the data and page of
/// the HTML trajectory viewer (docs/viewer.md). Not a hot path; every function allocates. Thread-safe: pure
/// functions of their const inputs.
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

/// CSV text: header "time,<left joints>,<right joints>", one row of positions (rad or m) per sample, %.17g.
std::string trajectoryCsv(const BimanualSystem& sys, const SampledTrajectory& traj);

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
