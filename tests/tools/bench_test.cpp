// `duet bench platforms` end to end: runs the built program (bin/duet) on two quick cells.
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"

namespace {

std::string tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("duet_bench_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// Runs `duet bench platforms <args>` with stdout/stderr into dir; returns the exit code.
int runBench(const std::string& args, const std::string& dir) {
  const std::string program = duet::test::binaryPath("bin/duet");
  REQUIRE(std::filesystem::exists(program));  // built with the tests (target duet_cli)
  const std::string cmd = "\"" + program + "\" bench platforms " + args + " > \"" + dir + "/out.txt\" 2> \"" + dir +
                          "/err.txt\"";
  const int rc = std::system(cmd.c_str());
  REQUIRE(rc != -1);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// "<cell>#<query>" -> hash of the duet row.
std::map<std::string, std::string> duetHashes(const nlohmann::json& j) {
  std::map<std::string, std::string> out;
  for (const auto& c : j.at("cells")) {
    const std::string cell = c.at("platform").get<std::string>() + "/" + c.at("scene").get<std::string>() + "/" +
                             c.at("constraint").get<std::string>();
    for (const auto& r : c.at("runs"))
      out[cell + "#" + std::to_string(r.at("query").get<int>())] = r.at("hash").is_null() ? "none" : r.at("hash").get<std::string>();
  }
  return out;
}

// Checks one OMPL benchmark log against the grammar of the log format that the OMPL statistics script reads:
// the preamble lines in order, then per planner its property list and one '; '-terminated value per property.
void requireOmplLog(const std::string& path, std::size_t planners, std::size_t runs) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line;
  auto next = [&] {
    REQUIRE(std::getline(in, line));
    return line;
  };
  auto endsWith = [](const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  REQUIRE(next().find(" version ") != std::string::npos);
  REQUIRE(next().rfind("Experiment ", 0) == 0);
  REQUIRE(next().rfind("Running on ", 0) == 0);
  REQUIRE(next().rfind("Starting at ", 0) == 0);
  for (int block = 0; block < 2; ++block) {  // setup, cpu info
    REQUIRE(next() == "<<<|");
    while (next() != "|>>>") {
    }
  }
  REQUIRE(endsWith(next(), " is the random seed"));
  REQUIRE(endsWith(next(), " seconds per run"));
  REQUIRE(endsWith(next(), " MB per run"));
  REQUIRE(next() == std::to_string(runs) + " runs per planner");
  REQUIRE(endsWith(next(), " seconds spent to collect the data"));
  REQUIRE(next() == "1 enum types");
  const std::string enum_line = next();
  REQUIRE(enum_line.rfind("duet_outcome|verified|", 0) == 0);
  const auto enum_values = static_cast<int>(std::count(enum_line.begin(), enum_line.end(), '|'));
  REQUIRE(next() == std::to_string(planners) + " planners");
  for (std::size_t p = 0; p < planners; ++p) {
    REQUIRE(!next().empty());  // planner name
    REQUIRE(next() == "0 common properties");
    std::istringstream count(next());
    std::size_t properties = 0;
    std::string rest;
    count >> properties;
    std::getline(count, rest);
    REQUIRE(rest == " properties for each run");
    int enum_column = -1;
    for (std::size_t k = 0; k < properties; ++k) {
      const std::string prop = next();
      const std::string type = prop.substr(prop.rfind(' ') + 1);
      REQUIRE((type == "REAL" || type == "INTEGER" || type == "BOOLEAN" || type == "ENUM"));
      if (type == "ENUM") enum_column = static_cast<int>(k);
    }
    REQUIRE(next() == std::to_string(runs) + " runs");
    for (std::size_t r = 0; r < runs; ++r) {
      const std::string values = next();
      REQUIRE(endsWith(values, "; "));
      std::vector<std::string> fields;
      std::size_t start = 0;
      for (std::size_t at; (at = values.find("; ", start)) != std::string::npos; start = at + 2)
        fields.push_back(values.substr(start, at - start));
      REQUIRE(fields.size() == properties);
      if (enum_column >= 0) {
        const int v = std::stoi(fields[static_cast<std::size_t>(enum_column)]);
        REQUIRE(v >= 0);
        REQUIRE(v < enum_values);
      }
    }
    REQUIRE(next() == ".");
  }
  REQUIRE_FALSE(std::getline(in, line));
}

// An OMPL benchmark log split into its preamble lines and, per planner, its properties and run fields.
struct OmplLog {
  std::map<std::string, std::string> preamble;  // "experiment", "host", "seed", "runs", "collect", ...
  std::vector<std::string> setup;
  std::vector<std::string> planners;
  std::map<std::string, std::vector<std::string>> properties;
  std::map<std::string, std::vector<std::vector<std::string>>> runs;
};

OmplLog readOmplLog(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  OmplLog log;
  std::string line;
  auto next = [&] {
    REQUIRE(std::getline(in, line));
    return line;
  };
  log.preamble["version"] = next();
  log.preamble["experiment"] = next();
  log.preamble["host"] = next();
  log.preamble["date"] = next();
  REQUIRE(next() == "<<<|");
  while (next() != "|>>>") log.setup.push_back(line);
  REQUIRE(next() == "<<<|");
  while (next() != "|>>>") {
  }
  for (const char* key : {"seed", "time limit", "memory", "runs", "collect"}) log.preamble[key] = next();
  const int enums = std::stoi(next());
  for (int e = 0; e < enums; ++e) log.preamble["enum " + std::to_string(e)] = next();
  const int planners = std::stoi(next());
  for (int p = 0; p < planners; ++p) {
    const std::string name = next();
    log.planners.push_back(name);
    const int common = std::stoi(next());
    for (int k = 0; k < common; ++k) next();
    const int props = std::stoi(next());
    for (int k = 0; k < props; ++k) log.properties[name].push_back(next());
    const int runs = std::stoi(next());
    for (int k = 0; k < runs; ++k) {
      const std::string values = next();
      std::vector<std::string> fields;
      std::size_t start = 0;
      for (std::size_t at; (at = values.find("; ", start)) != std::string::npos; start = at + 2)
        fields.push_back(values.substr(start, at - start));
      log.runs[name].push_back(fields);
    }
    REQUIRE(next() == ".");
  }
  return log;
}

double leadingNumber(const std::string& line) { return std::stod(line.substr(0, line.find(' '))); }

}  // namespace

TEST_CASE("bench platforms gives the same per-query trajectory hashes with one and with two threads") {
  const std::string common = "--quick --only kinova_gen3/none/T1,kinova_gen3/none/T3 --deterministic --time-limit 10 --baseline";
  const std::string d1 = tempDir("threads1"), d2 = tempDir("threads2");
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(runBench(common + " --threads 1 --json " + d1 + "/r.json --ompl-log " + d1 + "/ompl", d1) == 0);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(runBench(common + " --threads 2 --json " + d2 + "/r.json", d2) == 0);
  const nlohmann::json a = readJson(d1 + "/r.json"), b = readJson(d2 + "/r.json");
  REQUIRE(a.at("cells").size() == 2);
  const auto ha = duetHashes(a), hb = duetHashes(b);
  REQUIRE(ha.size() == 6);
  REQUIRE(ha == hb);
  int verified = 0;
  for (const auto& [key, hash] : ha) verified += hash != "none";
  REQUIRE(verified >= 4);  // (the planner verifies 6 of 6 here on this machine)  // the hashes compare real trajectories
  // The baseline rows: same outcome per query in both runs, failures counted by class.
  for (std::size_t c = 0; c < 2; ++c) {
    const auto& ra = a["cells"][c]["planners"]["naive_baseline"];
    const auto& rb = b["cells"][c]["planners"]["naive_baseline"];
    REQUIRE(ra.at("runs").size() == 3);
    int failures = 0;
    for (const auto& [cls, count] : ra.at("failures").items()) failures += count.get<int>();
    REQUIRE(failures + ra.at("verified").get<int>() == 3);
    for (std::size_t k = 0; k < 3; ++k) {
      REQUIRE(ra["runs"][k]["status"] == rb["runs"][k]["status"]);
      REQUIRE(ra["runs"][k]["hash"] == rb["runs"][k]["hash"]);
    }
  }
  // Markdown rows for both planners, and one OMPL log per cell that follows the log grammar.
  const std::string md = readFile(d1 + "/out.txt");
  REQUIRE(md.find("| naive baseline |") != std::string::npos);
  REQUIRE(md.find("| **duet** |") != std::string::npos);
  double cells_collect = 0;
  for (const char* cell : {"kinova_gen3_none_T1", "kinova_gen3_none_T3"}) {
    INFO(cell);
    requireOmplLog(d1 + "/ompl/" + cell + ".log", 2, 3);
    const double collect = leadingNumber(readOmplLog(d1 + "/ompl/" + cell + ".log").preamble.at("collect"));
    CHECK(collect > 0.0);
    cells_collect += collect;
  }
  // Each cell's collection time is its own (its runs' wall times): together they fit in the whole run's wall
  // time (one thread), which each cell's log used to state.
  CHECK(cells_collect <= wall);
}

TEST_CASE("a per-cell success floor fails the run and names every cell below it") {
  const std::string d = tempDir("floor");
  // A limit far too short for any plan: every cell's PSR is 0.
  REQUIRE(runBench("--quick --only gen3/none/T1,gen3/none/T2 --time-limit 0.000001 --min-cell-success 0.5", d) == 1);
  const std::string err = readFile(d + "/err.txt");
  for (const char* cell : {"kinova_gen3/none/T1", "kinova_gen3/none/T2"}) {
    INFO(err);
    REQUIRE(err.find(std::string("cell ") + cell) != std::string::npos);
  }
  // Without the floor the same run succeeds (no overall floor either).
  REQUIRE(runBench("--quick --only gen3/none/T1 --time-limit 0.000001", d) == 0);
}

TEST_CASE("failed runs leave the values they do not have empty in the OMPL log and null in the JSON") {
  const std::string d = tempDir("failed_fields");
  // A limit far too short for any plan: every duet run times out before it has a path.
  REQUIRE(runBench("--quick --only gen3/none/T1 --time-limit 0.000001 --json " + d + "/r.json --ompl-log " + d + "/ompl", d) == 0);
  const OmplLog log = readOmplLog(d + "/ompl/kinova_gen3_none_T1.log");
  const auto& props = log.properties.at("duet");
  auto column = [&](const std::string& p) {
    const auto it = std::find(props.begin(), props.end(), p);
    REQUIRE(it != props.end());
    return static_cast<std::size_t>(it - props.begin());
  };
  const auto& runs = log.runs.at("duet");
  REQUIRE(runs.size() == 3);
  for (const auto& run : runs) {
    REQUIRE(run.size() == props.size());
    CHECK(run[column("solved BOOLEAN")] == "0");
    CHECK(run[column("verified BOOLEAN")] == "0");
    for (const char* p : {"solution length REAL", "simplified solution length REAL", "trajectory duration REAL",
                          "simplification time REAL"}) {
      INFO(p);
      CHECK(run[column(p)].empty());
    }
    CHECK_FALSE(run[column("time REAL")].empty());  // the time spent is a value the run has
    CHECK_FALSE(run[column("pipeline time REAL")].empty());
  }
  const nlohmann::json results = readJson(d + "/r.json");  // kept alive: the loop runs over a part of it
  for (const auto& run : results.at("cells").at(0).at("runs")) {
    CHECK(run.at("length").is_null());
    CHECK(run.at("raw_length").is_null());
    CHECK(run.at("duration_s").is_null());
    CHECK(run.at("t_plan_s").is_number());
  }
}

TEST_CASE("bench merge of the shards gives the unsharded run's JSON results and OMPL logs, run by run") {
  // Deterministic shortcutting: the trajectories (and hashes) do not depend on the shard or the load.
  const std::string common =
      "--quick --only kinova_gen3/none/T1,ur5/sparse/T2 --deterministic --time-limit 120 --baseline --ablation --threads 1";
  const std::string full = tempDir("merge_full"), s0 = tempDir("merge_s0"), s1 = tempDir("merge_s1"), m = tempDir("merge_out");
  REQUIRE(runBench(common + " --json " + full + "/r.json --ompl-log " + full + "/ompl", full) == 0);
  REQUIRE(runBench(common + " --shard 0/2 --json " + s0 + "/r.json --ompl-log " + s0 + "/ompl", s0) == 0);
  REQUIRE(runBench(common + " --shard 1/2 --json " + s1 + "/r.json --ompl-log " + s1 + "/ompl", s1) == 0);
  // Shard 1 first: the merge orders by shard and query, not by argument order.
  const std::string program = duet::test::binaryPath("bin/duet");
  const std::string cmd = "\"" + program + "\" bench merge " + s1 + "/r.json " + s0 + "/r.json " + s1 + "/ompl " + s0 +
                          "/ompl --json " + m + "/r.json --ompl-log " + m + "/ompl > " + m + "/out.txt 2> " + m + "/err.txt";
  const int rc = std::system(cmd.c_str());
  INFO(readFile(m + "/err.txt"));
  REQUIRE(WIFEXITED(rc));
  REQUIRE(WEXITSTATUS(rc) == 0);
  CHECK(readFile(m + "/out.txt").find("| **duet** |") != std::string::npos);

  // JSON: the same settings and cells; every run equal in every field that does not measure time.
  const nlohmann::json a = readJson(full + "/r.json"), b = readJson(m + "/r.json");
  const nlohmann::json shard0 = readJson(s0 + "/r.json"), shard1 = readJson(s1 + "/r.json");
  CHECK(b.at("shard") == "0/1");
  CHECK(b.at("merged_from") == nlohmann::json::array({"0/2", "1/2"}));
  for (const char* key : {"benchmark", "quick", "time_limit_s", "from_poses", "ends", "simplify", "route_search",
                          "deterministic", "preimages", "clearance_m", "component_check", "shard"})
    CHECK(a.at(key) == b.at(key));
  REQUIRE(a.at("cells").size() == 2);
  REQUIRE(b.at("cells").size() == 2);
  const char* timing[] = {"t_plan_s", "t_pipe_s"};
  int verified = 0;
  for (std::size_t c = 0; c < 2; ++c) {
    const auto& ca = a["cells"][c];
    const auto& cb = b["cells"][c];
    for (const char* key : {"platform", "scene", "constraint"}) CHECK(ca.at(key) == cb.at(key));
    CHECK(cb.at("collect_time_s").get<double>() ==
          Approx(shard0["cells"][c].at("collect_time_s").get<double>() + shard1["cells"][c].at("collect_time_s").get<double>()));
    for (const std::string row : {"duet", "duet_no_simplify", "naive_baseline"}) {
      const auto& ra = row == "duet" ? ca : ca.at("planners").at(row);
      const auto& rb = row == "duet" ? cb : cb.at("planners").at(row);
      INFO(ca.at("platform") << "/" << ca.at("scene") << "/" << ca.at("constraint") << " " << row);
      REQUIRE(ra.at("runs").size() == 3);
      REQUIRE(rb.at("runs").size() == 3);
      for (std::size_t k = 0; k < 3; ++k) {
        nlohmann::json x = ra["runs"][k], y = rb["runs"][k];
        CHECK(y.at("query") == k);
        for (const char* t : timing) {
          CHECK(y.at(t).is_number());
          x.erase(t);
          y.erase(t);
        }
        CHECK(x == y);
        verified += x.at("outcome") == "verified";
      }
      for (const char* key : {"n", "verified", "psr", "length_mean"}) CHECK(ra.at(key) == rb.at(key));
      if (row == "naive_baseline") CHECK(ra.at("failures") == rb.at("failures"));
      // The merged summary is computed from the merged runs (not copied from a shard).
      std::vector<double> t_plan;
      for (const auto& run : rb.at("runs"))
        if (run.at("outcome") == "verified") t_plan.push_back(run.at("t_plan_s").get<double>());
      std::sort(t_plan.begin(), t_plan.end());
      if (t_plan.size() == 3) CHECK(rb.at("t_plan_median_s").get<double>() == t_plan[1]);
    }
  }
  CHECK(verified >= 8);  // (12 of the 18 runs are duet rows; they verify here) the comparison covers real trajectories
  CHECK(a.at("ablation").at("paired_queries") == b.at("ablation").at("paired_queries"));
  CHECK(a.at("ablation").at("length_change_percent") == b.at("ablation").at("length_change_percent"));

  // OMPL logs: the unsharded run's preamble and runs, up to host, date, timings and the shard note.
  for (const char* cell : {"kinova_gen3_none_T1", "ur5_sparse_T2"}) {
    INFO(cell);
    requireOmplLog(m + "/ompl/" + cell + ".log", 3, 3);
    const OmplLog x = readOmplLog(full + "/ompl/" + cell + ".log"), y = readOmplLog(m + "/ompl/" + cell + ".log");
    const OmplLog y0 = readOmplLog(s0 + "/ompl/" + cell + ".log"), y1 = readOmplLog(s1 + "/ompl/" + cell + ".log");
    for (const auto& [key, line] : x.preamble) {
      if (key == "host" || key == "date" || key == "collect") continue;
      CHECK(line == y.preamble.at(key));
    }
    CHECK(leadingNumber(y.preamble.at("collect")) ==
          Approx(leadingNumber(y0.preamble.at("collect")) + leadingNumber(y1.preamble.at("collect"))).epsilon(1e-4));
    CHECK(x.setup == std::vector<std::string>(y.setup.begin(), y.setup.end() - 1));
    CHECK(y.setup.back() == "merged from shards 0/2 and 1/2");
    CHECK(x.planners == y.planners);
    for (const std::string& p : x.planners) {
      CHECK(x.properties.at(p) == y.properties.at(p));
      const auto& runs_x = x.runs.at(p);
      const auto& runs_y = y.runs.at(p);
      REQUIRE(runs_x.size() == runs_y.size());
      for (std::size_t k = 0; k < runs_x.size(); ++k) {
        for (std::size_t f = 0; f < x.properties.at(p).size(); ++f) {
          const std::string& prop = x.properties.at(p)[f];
          if (prop == "time REAL" || prop == "pipeline time REAL" || prop == "simplification time REAL") continue;
          INFO(p << " run " << k << " " << prop);
          CHECK(runs_x[k][f] == runs_y[k][f]);
        }
      }
    }
  }
}

TEST_CASE("queries proven infeasible are counted apart and left out of the success rates and the floors") {
  const std::string d = tempDir("infeasible");
  // ur5/none/T2's first three recorded configuration pairs all lie in opposite lift classes (components.hpp):
  // answered before any search, so a 60 s limit costs nothing; with the floor at 100 % the run still passes.
  REQUIRE(runBench("--quick --from-configurations --only ur5/none/T2 --time-limit 60 --min-cell-success 1 --json " + d +
                       "/r.json",
                   d) == 0);
  const nlohmann::json r = readJson(d + "/r.json");
  CHECK(r.at("ends") == "configurations");
  const auto& cell = r.at("cells").at(0);
  CHECK(cell.at("n") == 3);
  CHECK(cell.at("infeasible") == 3);
  CHECK(cell.at("psr").is_null());
  for (const auto& run : cell.at("runs")) {
    CHECK(run.at("outcome") == "infeasible");
    CHECK(run.at("t_plan_s").get<double>() < 30.0);  // not a timeout (generous: sanitizer builds)
  }
  CHECK(readFile(d + "/out.txt").find("| ur5 | T2 | none | **duet** | 3 | 3 |") != std::string::npos);
  // The same starts to the goal poses: the preimages of the start's class are reachable, nothing is infeasible.
  REQUIRE(runBench("--quick --configuration-to-pose --only ur5/none/T2 --time-limit 60 --json " + d + "/c2p.json", d) == 0);
  const nlohmann::json c2p = readJson(d + "/c2p.json");
  CHECK(c2p.at("ends") == "configuration-to-pose");
  CHECK(c2p.at("cells").at(0).at("infeasible") == 0);
  CHECK(c2p.at("cells").at(0).at("verified") == 3);
}
