#pragma once
/// Subcommands of the duet program other than `plan` (which lives in query.hpp): benchmarks and the query
/// generator. Each returns the program's exit code. Not thread-safe to call concurrently (prints to stdout).
#include <cstdint>
#include <string>

namespace duet::cli {

/// Options of `duet bench iiwa-shelves`.
struct IiwaBenchOptions {
  int seeds = 10;
  double time_limit = 30.0;  ///< s per planning attempt
  bool quick = false;        ///< 3 seeds
  std::string json_file;     ///< "" = no JSON
  double min_success = 0.0;  ///< exit 1 below this success rate (0..1)
};
int benchIiwaShelves(const IiwaBenchOptions& opt, const std::string& robots_dir);

/// Options of `duet bench platforms`.
struct PlatformBenchOptions {
  bool quick = false;      ///< 3 queries per cell
  int threads = 1;
  int shard_index = 0, shard_count = 1;
  double time_limit = 120.0;
  bool from_poses = true;  // the paper plans from poses (N preimages): configurations may sit on unjoinable branches
  int preimages = 8;
  std::string json_file;
  std::string queries_file;  ///< "" = robots/queries/platforms.json
  std::string only;          ///< "" or a filter on "<platform>/<scene>/<constraint>" (substring)
  double min_success = 0.0;
};
int benchPlatforms(const PlatformBenchOptions& opt, const std::string& robots_dir);

/// Options of `duet gen-queries`.
struct GenQueriesOptions {
  std::uint64_t seed = 20240917;
  int none_count = 100, obstacle_count = 30;
  double min_joint_distance = 1.0;  ///< rad, 2-norm of the leader's wrapped difference
  double min_tool_distance = 0.2;   ///< m
  std::string out_file;             ///< "" = robots/queries/platforms.json
};
int genQueries(const GenQueriesOptions& opt, const std::string& robots_dir);

/// "model name (N cores)" from /proc/cpuinfo, or "unknown machine".
std::string machineName();

}  // namespace duet::cli
