// Summaries and the markdown report of `duet bench platforms` results, computed from the runs of the JSON.
#include "platforms_report.hpp"

#include <algorithm>
#include <map>

namespace duet::cli {

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string fmtJson(const nlohmann::json& v, int digits) {
  return v.is_number() ? fmt(v.get<double>(), digits) : std::string("–");
}

const nlohmann::json* platformRow(const nlohmann::json& cell, const std::string& row) {
  if (row == "duet") return &cell;
  if (!cell.contains("planners") || !cell.at("planners").contains(row)) return nullptr;
  return &cell.at("planners").at(row);
}

nlohmann::json* platformRow(nlohmann::json& cell, const std::string& row) {
  return const_cast<nlohmann::json*>(platformRow(static_cast<const nlohmann::json&>(cell), row));
}

std::string cellName(const nlohmann::json& cell) {
  return cell.at("platform").get<std::string>() + "/" + cell.at("scene").get<std::string>() + "/" +
         cell.at("constraint").get<std::string>();
}

namespace {

bool verified(const nlohmann::json& run) { return run.at("outcome") == "verified"; }

double value(const nlohmann::json& run, const char* key) {
  const nlohmann::json& v = run.at(key);
  return v.is_number() ? v.get<double>() : std::nan("");
}

const char* rowTitle(const std::string& row) {
  if (row == "duet") return "**duet**";
  if (row == "duet_no_simplify") return "duet, no simplification";
  return "naive baseline";
}

}  // namespace

void summarizePlatforms(nlohmann::json& result) {
  std::vector<std::pair<double, double>> pipe, length;  // (simplified, not simplified) per paired query
  for (nlohmann::json& cell : result.at("cells")) {
    // The queries duet proved infeasible (no start and goal state in one component): the same queries in every
    // row, left out of every row's success rate.
    std::vector<int> infeasible;
    for (const nlohmann::json& run : cell.at("runs"))
      if (run.at("outcome") == "infeasible") infeasible.push_back(run.at("query").get<int>());
    for (const char* row : kPlatformRows) {
      nlohmann::json* r = platformRow(cell, row);
      if (!r) continue;
      const nlohmann::json& runs = r->at("runs");
      int n = 0, ok = 0, proven = 0;
      std::vector<double> t_plan, len, t_pipe;
      std::map<std::string, int> failures;
      for (const nlohmann::json& run : runs) {
        ++n;
        if (std::find(infeasible.begin(), infeasible.end(), run.at("query").get<int>()) != infeasible.end()) {
          ++proven;
          continue;
        }
        if (run.contains("failure")) ++failures[run.at("failure").get<std::string>()];
        if (!verified(run)) continue;
        ++ok;
        t_plan.push_back(value(run, "t_plan_s"));
        len.push_back(value(run, "length"));
        t_pipe.push_back(value(run, "t_pipe_s"));
      }
      (*r)["n"] = n;
      (*r)["infeasible"] = proven;
      (*r)["verified"] = ok;
      (*r)["psr"] = num(n > proven ? 100.0 * ok / (n - proven) : std::nan(""));
      (*r)["t_plan_mean_s"] = num(mean(t_plan));
      (*r)["t_plan_median_s"] = num(median(t_plan));
      (*r)["length_mean"] = num(mean(len));
      (*r)["t_pipe_mean_s"] = num(mean(t_pipe));
      (*r)["t_pipe_median_s"] = num(median(t_pipe));
      (*r)["t_pipe_p95_s"] = num(percentile(t_pipe, 0.95));
      if (std::string(row) == "naive_baseline") {
        nlohmann::json f = nlohmann::json::object();
        for (const char* c : kBaselineFailures) f[c] = failures.count(c) ? failures.at(c) : 0;
        (*r)["failures"] = f;
      }
    }
    // The ablation pairs a query's duet run with its run without simplification, both verified.
    if (const nlohmann::json* off = platformRow(cell, "duet_no_simplify")) {
      std::map<int, const nlohmann::json*> on;
      for (const nlohmann::json& run : cell.at("runs")) on[run.at("query").get<int>()] = &run;
      for (const nlohmann::json& run : off->at("runs")) {
        const auto it = on.find(run.at("query").get<int>());
        if (it == on.end() || !verified(*it->second) || !verified(run)) continue;
        pipe.emplace_back(value(*it->second, "t_pipe_s"), value(run, "t_pipe_s"));
        length.emplace_back(value(*it->second, "length"), value(run, "length"));
      }
    }
  }
  result.erase("ablation");
  if (!pipe.empty()) {
    double on_p = 0, off_p = 0, on_l = 0, off_l = 0;
    for (const auto& [a, b] : pipe) on_p += a, off_p += b;
    for (const auto& [a, b] : length) on_l += a, off_l += b;
    result["ablation"] = {{"paired_queries", pipe.size()},
                          {"t_pipe_change_percent", num(100.0 * (off_p / on_p - 1.0))},
                          {"length_change_percent", num(100.0 * (off_l / on_l - 1.0))}};
  }
}

void printPlatformsReport(const nlohmann::json& result, const Expected<nlohmann::json>& paper,
                          const std::string& header, std::ostream& out) {
  const bool simplify = result.value("simplify", true);
  out << "## platforms (Table II layout)" << (result.value("quick", false) ? " --quick (3 queries per cell)" : "")
      << ", time limit " << result.at("time_limit_s").get<double>() << " s, "
      << "ends: " << result.value("ends", result.value("from_poses", true) ? "poses" : "configurations") << header
      << (simplify ? "" : ", simplification off") << (result.value("route_search", false) ? ", route search on (duet rows)" : "")
      << "\n\nmachine: " << result.value("machine", std::string("unknown machine")) << "\n\n";
  out << "| platform | T | scene | planner | n | proven infeasible | PSR % | t_plan mean [s] | t_plan median | length mean | "
         "t_pipe mean | t_pipe median | t_pipe p95 | paper PSR | paper t_plan | paper length | paper t_pipe |\n";
  out << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int total_ok = 0, total = 0;
  bool baseline = false;
  for (const nlohmann::json& cell : result.at("cells")) {
    const std::string platform = cell.at("platform"), scene = cell.at("scene"), constraint = cell.at("constraint");
    for (const char* row : kPlatformRows) {
      const nlohmann::json* r = platformRow(cell, row);
      if (!r) continue;
      const std::string name = row;
      baseline = baseline || name == "naive_baseline";
      std::string paper_cols = "– | – | – | –";
      const char* paper_key = name == "duet" ? (simplify ? "ours" : nullptr) : name == "naive_baseline" ? "baseline" : nullptr;
      if (paper.ok() && paper_key) {
        const auto& pj = paper.value();
        if (pj.contains("kinova_ur5") && pj["kinova_ur5"].contains(platform) && pj["kinova_ur5"][platform].contains(constraint) &&
            pj["kinova_ur5"][platform][constraint].contains(paper_key)) {
          const auto& v = pj["kinova_ur5"][platform][constraint][paper_key][scene];
          paper_cols = fmtJson(v[0], 1) + " | " + fmtJson(v[1]) + " | " + fmtJson(v[2], 1) + " | " + fmtJson(v[3]);
        }
      }
      out << "| " << platform << " | " << constraint << " | " << scene << " | " << rowTitle(name) << " | "
          << r->at("n").get<int>() << " | " << r->value("infeasible", 0) << " | " << fmtJson(r->at("psr"), 1) << " | " << fmtJson(r->at("t_plan_mean_s"), 3)
          << " | " << fmtJson(r->at("t_plan_median_s"), 3) << " | " << fmtJson(r->at("length_mean"), 1) << " | "
          << fmtJson(r->at("t_pipe_mean_s"), 3) << " | " << fmtJson(r->at("t_pipe_median_s"), 3) << " | "
          << fmtJson(r->at("t_pipe_p95_s"), 3) << " | " << paper_cols << " |\n";
      if (name == "duet") {
        total += r->at("n").get<int>() - r->value("infeasible", 0);
        total_ok += r->at("verified").get<int>();
      }
    }
  }
  out << "\npaper columns: the reference paper's Table II (100/30 queries per cell, 120 s limit, i7-11800H); "
         "t_plan and t_pipe there are means.\n";
  if (baseline) {
    out << "\nnaive baseline failures (leader planned alone, follower by IK along the path):\n\n"
           "| platform | T | scene | n | verified | jump | unreachable | collision | timeout | branch | endpoint | "
           "pipeline |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const nlohmann::json& cell : result.at("cells")) {
      const nlohmann::json* r = platformRow(cell, "naive_baseline");
      if (!r) continue;
      out << "| " << cell.at("platform").get<std::string>() << " | " << cell.at("constraint").get<std::string>() << " | "
          << cell.at("scene").get<std::string>() << " | " << r->at("n").get<int>() << " | " << r->at("verified").get<int>();
      for (const char* c : kBaselineFailures) out << " | " << r->at("failures").value(c, 0);
      out << " |\n";
    }
  }
  if (result.contains("ablation")) {
    const nlohmann::json& a = result.at("ablation");
    const double dp = a.at("t_pipe_change_percent").is_number() ? a.at("t_pipe_change_percent").get<double>() : std::nan("");
    const double dl = a.at("length_change_percent").is_number() ? a.at("length_change_percent").get<double>() : std::nan("");
    out << "\nablation, simplification off vs on over the " << a.at("paired_queries").get<std::size_t>()
        << " queries verified by both: mean t_pipe " << (dp >= 0 ? "+" : "") << fmt(dp, 1) << " %, mean length "
        << (dl >= 0 ? "+" : "") << fmt(dl, 1) << " % (paper: -20 % t_pipe, +32 % length)\n";
  }
  out << "\noverall duet verified " << total_ok << "/" << total << " (queries proven infeasible left out)\n";
}

}  // namespace duet::cli
