#pragma once
/// The results of `duet bench platforms` as JSON (the `--json` layout of docs/cli.md): summaries computed from
/// the runs alone, and the markdown report printed from them. `bench platforms` and `bench merge` both go
/// through these, so a merged result is summarized exactly like an unsharded one. Not thread-safe to print
/// concurrently; the rest is reentrant.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "duet/kinematics/error.hpp"

namespace duet::cli {

double median(std::vector<double> v);
double mean(const std::vector<double>& v);
double percentile(std::vector<double> v, double p);
/// `v` with `digits` decimals, "–" when not finite.
std::string fmt(double v, int digits = 2);
/// A JSON number formatted by fmt, "–" for anything else.
std::string fmtJson(const nlohmann::json& v, int digits = 2);
/// A JSON number, null when not finite.
inline nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// The planner rows of a cell, in report order: "duet" (its summary and runs at the cell level),
/// "duet_no_simplify" and "naive_baseline" (under "planners").
inline constexpr const char* kPlatformRows[] = {"duet", "duet_no_simplify", "naive_baseline"};

/// Baseline failure classes counted per cell (the engine's failureClass(), plus "pipeline": a baseline path that
/// the retiming/verification pipeline rejected).
inline constexpr const char* kBaselineFailures[] = {"jump", "unreachable", "collision", "timeout", "branch", "endpoint",
                                                    "pipeline"};

/// The row object of `row` in a cell (the cell itself for "duet"), or nullptr when the cell lacks that row.
const nlohmann::json* platformRow(const nlohmann::json& cell, const std::string& row);
nlohmann::json* platformRow(nlohmann::json& cell, const std::string& row);

/// "<platform>/<scene>/<constraint>" of a cell.
std::string cellName(const nlohmann::json& cell);

/// Recomputes every summary of a platforms result from its runs: per cell and row n, verified, psr, the
/// t_plan/length/t_pipe statistics over the verified runs, the baseline's failure counts; and the top-level
/// "ablation" (duet vs duet_no_simplify over the queries both verified). A run is verified when its
/// "outcome" is "verified".
void summarizePlatforms(nlohmann::json& result);

/// Prints the markdown tables of a summarized result (`header` follows the title), with the paper's Table II
/// columns from `paper` (robots/queries/paper_results.json) when it has them.
void printPlatformsReport(const nlohmann::json& result, const Expected<nlohmann::json>& paper,
                          const std::string& header, std::ostream& out);

}  // namespace duet::cli
