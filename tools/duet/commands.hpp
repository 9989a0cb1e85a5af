#pragma once
/// Subcommands of the duet program other than `plan` (which lives in query.hpp): benchmarks and the query
/// generator. Each returns the program's exit code. Not thread-safe to call concurrently (prints to stdout).
#include <cstdint>
#include <string>
#include <vector>

#include "duet/engine/route_search.hpp"

namespace duet::cli {

/// Options of `duet bench iiwa-shelves`.
struct IiwaBenchOptions {
  int seeds = 10;
  double time_limit = 30.0;  ///< s per planning attempt
  bool quick = false;        ///< 3 seeds
  std::string json_file;     ///< "" = no JSON
  double min_success = 0.0;  ///< exit 1 below this success rate (0..1)
  bool route_search = true;  ///< route search in the pipeline (the lengths compared with IK-GCS)
  PathCost cost = PathCost::kArmAngle;  ///< what route search and shortcutting minimise (IK-GCS: the 8-D measure)
  double clearance = -1.0;   ///< m kept along every motion; < 0 = the library's default
  std::string trajectories_dir;  ///< "" or a directory for the CSV of every verified run
};
int benchIiwaShelves(const IiwaBenchOptions& opt, const std::string& robots_dir);

/// Options of `duet bench platforms`.
struct PlatformBenchOptions {
  bool quick = false;      ///< 3 queries per cell
  int threads = 1;
  int shard_index = 0, shard_count = 1;
  double time_limit = 120.0;
  /// Which recorded ends a query plans between: both leader tool poses (the paper's Table II, N preimages each),
  /// both configurations, or the start configuration to the goal pose (a controller's case: it starts from the
  /// arms' readings).
  enum class Ends { kPoses, kConfigurations, kConfigurationToPose };
  Ends ends = Ends::kPoses;
  int preimages = 64;
  std::string json_file;
  std::string queries_file;  ///< "" = robots/queries/platforms.json
  std::string only;          ///< "" or a filter on "<platform>/<scene>/<constraint>" (substring)
  double min_success = 0.0;       ///< exit 1 below this overall duet PSR (0..1)
  double min_cell_success = 0.0;  ///< exit 1 (naming the cells) if a cell's duet PSR is below this (0..1)
  bool baseline = false;          ///< also run the naive baseline (paper IV-B) on every query
  bool ablation = false;          ///< also run duet with simplification off on every query
  bool no_simplify = false;       ///< duet (and the baseline's pipeline) with simplification off
  bool deterministic = false;     ///< shortcutting bounded by its attempt count only (no wall-clock budget)
  bool route_search = false;      ///< route search in duet's pipeline (not the baseline's); C-space cost
  /// The planner's component check (PlannerSettings::component_check) off: every query searches until its time
  /// limit, to test the queries the check proves infeasible against a search.
  bool no_component_check = false;
  std::string ompl_log_dir;       ///< "" or a directory for OMPL benchmark logs (one file per cell)
  double clearance = -1.0;        ///< m kept along every motion; < 0 = the library's default
  std::string trajectories_dir;   ///< "" or a directory for the CSV of every verified duet run
};
int benchPlatforms(const PlatformBenchOptions& opt, const std::string& robots_dir);
/// "poses", "configurations", "configuration-to-pose".
const char* to_string(PlatformBenchOptions::Ends e);

/// Options of `duet bench merge`: the outputs of the shards of one `bench platforms` run (`--shard i/n`, every
/// i of one n) merged into the outputs of one unsharded run.
struct MergeOptions {
  /// Shard outputs: `--json` files, `--ompl-log` directories (every *.log in them) or single .log files.
  std::vector<std::string> inputs;
  std::string json_file;     ///< "" or where to write the merged JSON (needs JSON inputs)
  std::string ompl_log_dir;  ///< "" or where to write the merged OMPL logs (needs log inputs)
};
int benchMerge(const MergeOptions& opt, const std::string& robots_dir);

/// Options of `duet gen-queries`.
struct GenQueriesOptions {
  std::uint64_t seed = 20240917;
  int none_count = 100, obstacle_count = 30;
  double min_joint_distance = 1.0;  ///< rad, 2-norm of the leader's wrapped difference
  double min_tool_distance = 0.2;   ///< m
  std::string out_file;             ///< "" = robots/queries/platforms.json
  /// Record the configurations as drawn, uniformly over the joints' full ranges (the UR5's +-2 pi: a stress
  /// draw). By default each revolute joint is recorded as a controller reads it, at its representative in
  /// [-pi, pi] where that is within its limits (the same physical state, so the same poses and validity).
  bool full_range = false;
};
int genQueries(const GenQueriesOptions& opt, const std::string& robots_dir);

/// "model name (N cores)" from /proc/cpuinfo, or "unknown machine".
std::string machineName();

}  // namespace duet::cli
