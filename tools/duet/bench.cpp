// Benchmarks of the duet program (`duet bench iiwa-shelves`, `duet bench platforms`) and the query generator.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <random>
#include <thread>

#include "commands.hpp"
#include "duet/kinematics/lie.hpp"
#include "query.hpp"

namespace duet::cli {

namespace {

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

std::string fmt(double v, int digits = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string fmtJson(const nlohmann::json& v, int digits = 2) {
  return v.is_number() ? fmt(v.get<double>(), digits) : std::string("–");
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

Expected<nlohmann::json> paperResults(const std::string& robots_dir) {
  return JsonReader::parseFile((std::filesystem::path(robots_dir) / "queries" / "paper_results.json").string());
}

bool writeJson(const std::string& file, const nlohmann::json& j) {
  std::string error;
  if (!writeTextFile(file, j.dump(1) + "\n", error)) {
    std::cerr << "duet: " << error << "\n";
    return false;
  }
  return true;
}

nlohmann::json poseRecord(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d p = X.translation(), rpy = rotationToRpy(X.linear());
  return {{"xyz", {p.x(), p.y(), p.z()}}, {"rpy", {rpy.x(), rpy.y(), rpy.z()}}};
}

}  // namespace

std::string machineName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model;
  int cores = 0;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      ++cores;
      if (model.empty()) {
        const auto c = line.find(':');
        if (c != std::string::npos) model = line.substr(c + 2);
      }
    }
  }
  if (model.empty()) return "unknown machine";
  return model + " (" + std::to_string(cores) + " logical cores visible)";
}

// ---------------------------------------------------------------------------------------------------------------
// iiwa shelves (Table I)

int benchIiwaShelves(const IiwaBenchOptions& opt, const std::string& robots_dir) {
  const std::filesystem::path robots(robots_dir);
  Query base;
  base.setup_file = (robots / "setups" / "dual_iiwa14_shelves.json").string();
  base.scene_file = (robots / "scenes" / "iiwa_shelves.json").string();
  base.time_limit = opt.time_limit;
  auto problem = makeProblem(base);
  if (!problem.ok()) {
    std::cerr << "duet: " << problem.error().describe() << "\n";
    return kExitBadInput;
  }
  auto setup_json = JsonReader::parseFile(base.setup_file);
  if (!setup_json.ok()) {
    std::cerr << "duet: " << setup_json.error().describe() << "\n";
    return kExitBadInput;
  }
  const Problem& p = problem.value();
  auto key = [&](const std::string& name, EndpointSpec& e) {
    const auto& q = setup_json.value().at("key_configurations").at(name);
    e.left.resize(7);
    e.right.resize(7);
    for (int i = 0; i < 7; ++i) {
      e.left[i] = q.at(static_cast<std::size_t>(i)).get<double>();
      e.right[i] = q.at(static_cast<std::size_t>(7 + i)).get<double>();
    }
  };
  const std::pair<const char*, const char*> queries[] = {{"top", "middle"}, {"middle", "bottom"}, {"bottom", "top"}};
  struct Row {
    std::string name;
    std::vector<double> length, t_plan, t_pipe, duration, residual;
    int success = 0, runs = 0;
  };
  std::vector<Row> rows;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& [from, to] : queries) {
    Row row;
    row.name = std::string(from) + "→" + to;
    Query q = base;
    key(from, q.start);
    key(to, q.goal);
    for (int s = 1; s <= opt.seeds; ++s) {
      q.seed = static_cast<std::uint64_t>(s);
      Pipeline pipe(p, makeSettings(q));
      const PipelineResult r = pipe.run(makeEndpoint(q.start), makeEndpoint(q.goal));
      const bool ok = r.status == PipelineStatus::kVerified;
      ++row.runs;
      std::cerr << row.name << " seed " << s << ": " << to_string(r.status) << " plan " << fmt(r.times.plan * 1e3, 1)
                << " ms, pipeline " << fmt(r.times.total * 1e3, 1) << " ms, length " << fmt(r.length) << ", duration "
                << fmt(r.duration) << " s\n";
      runs.push_back({{"query", row.name}, {"seed", s}, {"status", to_string(r.status)}, {"message", r.message},
                      {"t_plan_s", r.times.plan}, {"t_pipe_s", r.times.total}, {"length", r.length},
                      {"raw_length", r.raw_length}, {"duration_s", r.duration},
                      {"max_residual_position_m", r.max_residual_position},
                      {"max_residual_rotation_rad", r.max_residual_rotation}});
      if (!ok) continue;
      ++row.success;
      row.length.push_back(r.length);
      row.t_plan.push_back(r.times.plan);
      row.t_pipe.push_back(r.times.total);
      row.duration.push_back(r.duration);
      row.residual.push_back(std::max(r.max_residual_position, r.max_residual_rotation));
    }
    rows.push_back(std::move(row));
  }

  const std::string machine = machineName();
  std::cout << "## iiwa shelves (Table I layout): " << opt.seeds << " seeds per query, time limit " << opt.time_limit
            << " s\n\nmachine: " << machine << "\n\n";
  std::cout << "| method | top→middle length | time [s] | middle→bottom length | time [s] | bottom→top length | time [s] |\n";
  std::cout << "|---|---|---|---|---|---|---|\n";
  auto paper = paperResults(robots_dir);
  if (paper.ok() && paper.value().contains("iiwa_shelves")) {
    for (const auto& [name, m] : paper.value().at("iiwa_shelves").at("methods").items()) {
      std::cout << "| " << name;
      for (int k = 0; k < 3; ++k) {
        const auto idx = static_cast<std::size_t>(k);
        std::cout << " | " << (m.contains("length") ? fmtJson(m.at("length").at(idx)) : "–") << " | "
                  << (m.contains("time_s") ? fmtJson(m.at("time_s").at(idx), 3) : "–");
      }
      std::cout << " |\n";
    }
  } else {
    std::cerr << "duet: robots/queries/paper_results.json not readable: no paper rows\n";
  }
  std::cout << "| **duet (this machine)** median";
  for (const Row& r : rows) std::cout << " | " << fmt(median(r.length)) << " | " << fmt(median(r.t_plan), 3);
  std::cout << " |\n\n";
  std::cout << "| query | success | median length (C-space) | median t_plan [s] | median t_pipe [s] | median duration [s] | "
               "Cohn et al. 2026 duration [s] | max residual |\n|---|---|---|---|---|---|---|---|\n";
  int total_success = 0, total_runs = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    total_success += r.success;
    total_runs += r.runs;
    std::string cohn = "–";
    if (paper.ok()) {
      for (const auto& [name, m] : paper.value().at("iiwa_shelves").at("methods").items())
        if (m.contains("retimed_duration_s")) cohn = fmtJson(m.at("retimed_duration_s").at(k));
    }
    double max_res = 0;
    for (double x : r.residual) max_res = std::max(max_res, x);
    char res[32];
    std::snprintf(res, sizeof res, "%.1e", max_res);
    std::cout << "| " << r.name << " | " << r.success << "/" << r.runs << " | " << fmt(median(r.length)) << " | "
              << fmt(median(r.t_plan), 3) << " | " << fmt(median(r.t_pipe), 3) << " | " << fmt(median(r.duration)) << " | "
              << cohn << " | " << res << " |\n";
  }
  const double rate = total_runs ? static_cast<double>(total_success) / total_runs : 0.0;
  std::cout << "\noverall success " << total_success << "/" << total_runs << "\n";
  if (!opt.json_file.empty()) {
    nlohmann::json j = {{"benchmark", "iiwa-shelves"}, {"machine", machine}, {"seeds", opt.seeds},
                        {"time_limit_s", opt.time_limit}, {"runs", runs}, {"success_rate", rate}};
    for (const Row& r : rows)
      j["queries"].push_back({{"query", r.name}, {"success", r.success}, {"runs", r.runs},
                              {"median_length", num(median(r.length))}, {"median_t_plan_s", num(median(r.t_plan))},
                              {"median_t_pipe_s", num(median(r.t_pipe))}, {"median_duration_s", num(median(r.duration))}});
    if (!writeJson(opt.json_file, j)) return kExitBadInput;
  }
  return rate + 1e-12 < opt.min_success ? kExitFailure : kExitOk;
}

// ---------------------------------------------------------------------------------------------------------------
// Query generation

namespace {

struct Platform {
  const char* name;     // key in paper_results.json
  const char* setup;    // file stem
  const char* scene_prefix;
};
constexpr Platform kPlatforms[] = {{"kinova_gen3", "dual_gen3", "gen3"}, {"ur5", "dual_ur5", "ur5"}};
constexpr const char* kScenes[] = {"none", "sparse", "dense"};
constexpr const char* kConstraints[] = {"T1", "T2", "T3"};

double wrappedLeaderDistance(const BimanualSystem& sys, const VectorX& a, const VectorX& b) {
  double s = 0;
  for (int i = 0; i < sys.leaderDof(); ++i) {
    double d = a[i] - b[i];
    if (sys.wraps(i)) d = std::remainder(d, 2 * M_PI);
    s += d * d;
  }
  return std::sqrt(s);
}

}  // namespace

int genQueries(const GenQueriesOptions& opt, const std::string& robots_dir) {
  const std::filesystem::path robots(robots_dir);
  const std::string out_file = opt.out_file.empty() ? (robots / "queries" / "platforms.json").string() : opt.out_file;
  nlohmann::json cells = nlohmann::json::array();
  std::mt19937_64 rng(opt.seed);
  for (const Platform& pf : kPlatforms) {
    for (const char* scene : kScenes) {
      for (const char* constraint : kConstraints) {
        ProblemSpec spec;
        spec.setup_file = (robots / "setups" / (std::string(pf.setup) + ".json")).string();
        spec.scene_file = (robots / "scenes" / (std::string(pf.scene_prefix) + "_" + scene + ".json")).string();
        spec.transform = constraint;
        auto p = loadProblem(spec);
        if (!p.ok()) {
          std::cerr << "duet: " << p.error().describe() << "\n";
          return kExitBadInput;
        }
        const BimanualSystem& sys = *p.value().system;
        SystemWorkspace ws(sys.world(), rng());
        const int count = std::string(scene) == "none" ? opt.none_count : opt.obstacle_count;
        auto sampleValid = [&](VectorX& q) { return sys.randomValidState(rng, ws, q, 2000000); };
        nlohmann::json qs = nlohmann::json::array();
        long rejected = 0;
        while (static_cast<int>(qs.size()) < count) {
          VectorX a, b;
          if (!sampleValid(a) || !sampleValid(b)) {
            std::cerr << "duet: no valid states found for " << pf.setup << "/" << scene << "/" << constraint << "\n";
            return kExitFailure;
          }
          const Eigen::Isometry3d Xa = sys.leaderToolPose(a.head(sys.leaderDof()));
          const Eigen::Isometry3d Xb = sys.leaderToolPose(b.head(sys.leaderDof()));
          if (wrappedLeaderDistance(sys, a, b) < opt.min_joint_distance ||
              (Xa.translation() - Xb.translation()).norm() < opt.min_tool_distance) {
            ++rejected;
            continue;
          }
          VectorX al, ar, bl, br;
          sys.toLeftRight(a, al, ar);
          sys.toLeftRight(b, bl, br);
          auto vec = [](const VectorX& v) {
            std::vector<double> out(static_cast<std::size_t>(v.size()));
            for (int i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = v[i];
            return out;
          };
          qs.push_back({{"start", {{"left", vec(al)}, {"right", vec(ar)}, {"leader_tool", poseRecord(Xa)}}},
                        {"goal", {{"left", vec(bl)}, {"right", vec(br)}, {"leader_tool", poseRecord(Xb)}}}});
        }
        std::cerr << pf.setup << "/" << scene << "/" << constraint << ": " << qs.size() << " queries (" << rejected
                  << " pairs too close)\n";
        cells.push_back({{"platform", pf.name}, {"setup", std::string("robots/setups/") + pf.setup + ".json"},
                         {"scene", std::string("robots/scenes/") + pf.scene_prefix + "_" + scene + ".json"},
                         {"scene_kind", scene}, {"constraint", constraint}, {"leader", to_string(sys.leader())},
                         {"queries", std::move(qs)}});
      }
    }
  }
  nlohmann::json j = {{"format", "duet-queries-1"},
                      {"description",
                       "Start-goal pairs of valid bimanual states (leader sampled uniformly, follower by a random "
                       "lift of the chart, check == valid), leader joints >= min_joint_distance rad apart (2-norm, "
                       "wrapped) and leader tools >= min_tool_distance m apart. Generated by `duet gen-queries`."},
                      {"seed", opt.seed},
                      {"min_joint_distance", opt.min_joint_distance},
                      {"min_tool_distance", opt.min_tool_distance},
                      {"cells", std::move(cells)}};
  std::string error;
  if (!writeTextFile(out_file, j.dump(1) + "\n", error)) {
    std::cerr << "duet: " << error << "\n";
    return kExitBadInput;
  }
  std::cerr << "wrote " << out_file << "\n";
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------------------------
// Platforms (Table II)

int benchPlatforms(const PlatformBenchOptions& opt, const std::string& robots_dir) {
  const std::filesystem::path robots(robots_dir);
  const std::string file = opt.queries_file.empty() ? (robots / "queries" / "platforms.json").string() : opt.queries_file;
  auto qs = JsonReader::parseFile(file);
  if (!qs.ok()) {
    std::cerr << "duet: " << qs.error().describe() << " (run `duet gen-queries`)\n";
    return kExitBadInput;
  }
  auto paper = paperResults(robots_dir);
  JsonReader rd(file);
  struct Cell {
    std::string platform, scene_kind, constraint;
    Problem problem;
    std::vector<std::pair<Query, int>> queries;  // query, index in the set
    std::vector<PipelineResult> results;
  };
  std::vector<Cell> cells;
  try {
    const nlohmann::json& jc = rd.require(qs.value(), "cells", "");
    for (std::size_t c = 0; c < jc.size(); ++c) {
      const std::string path = "cells[" + std::to_string(c) + "]";
      const nlohmann::json& cj = jc[c];
      Cell cell;
      cell.platform = rd.string(cj, "platform", path);
      cell.scene_kind = rd.string(cj, "scene_kind", path);
      cell.constraint = rd.string(cj, "constraint", path);
      const std::string tag = cell.platform + "/" + cell.scene_kind + "/" + cell.constraint;
      if (!opt.only.empty() && tag.find(opt.only) == std::string::npos) continue;
      Query base;
      base.setup_file = resolveQueryPath(rd, rd.string(cj, "setup", path), robots_dir);
      base.scene_file = resolveQueryPath(rd, rd.string(cj, "scene", path), robots_dir);
      base.constraint = cell.constraint;
      base.time_limit = opt.time_limit;
      base.preimages = opt.preimages;
      auto p = makeProblem(base);
      if (!p.ok()) {
        std::cerr << "duet: " << p.error().describe() << "\n";
        return kExitBadInput;
      }
      cell.problem = std::move(p).value();
      const nlohmann::json& list = rd.require(cj, "queries", path);
      const int n = opt.quick ? std::min<int>(3, static_cast<int>(list.size())) : static_cast<int>(list.size());
      for (int k = 0; k < n; ++k) {
        if (k % opt.shard_count != opt.shard_index) continue;
        const std::string qp = path + ".queries[" + std::to_string(k) + "]";
        const nlohmann::json& qj = list[static_cast<std::size_t>(k)];
        Query q = base;
        q.file = file;
        q.seed = static_cast<std::uint64_t>(k + 1);
        for (auto [key, e] : {std::pair<const char*, EndpointSpec*>{"start", &q.start}, {"goal", &q.goal}}) {
          const nlohmann::json& ej = rd.require(qj, key, qp);
          e->field = key;
          if (opt.from_poses) {
            e->is_pose = true;
            e->X_WT = rd.pose(ej, "leader_tool", qp + "." + key);
          } else {
            e->left = rd.vector(ej, "left", qp + "." + key, -1);
            e->right = rd.vector(ej, "right", qp + "." + key, -1);
          }
        }
        cell.queries.emplace_back(std::move(q), k);
      }
      cell.results.resize(cell.queries.size());
      cells.push_back(std::move(cell));
    }
  } catch (const JsonFieldError& e) {
    std::cerr << "duet: " << e.error.describe() << "\n";
    return kExitBadInput;
  }

  // Work list over all cells; threads take the next job.
  std::vector<std::pair<std::size_t, std::size_t>> jobs;
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (std::size_t k = 0; k < cells[c].queries.size(); ++k) jobs.emplace_back(c, k);
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::size_t done = 0;
  auto worker = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      Cell& cell = cells[jobs[j].first];
      const Query& q = cell.queries[jobs[j].second].first;
      Pipeline pipe(cell.problem, makeSettings(q));
      PipelineResult r = pipe.run(makeEndpoint(q.start), makeEndpoint(q.goal));
      r.trajectory = {};  // keep memory small
      {
        std::lock_guard<std::mutex> lock(print);
        ++done;
        std::cerr << "[" << done << "/" << jobs.size() << "] " << cell.platform << "/" << cell.scene_kind << "/"
                  << cell.constraint << " #" << cell.queries[jobs[j].second].second << ": " << to_string(r.status)
                  << " plan " << fmt(r.times.plan, 3) << " s, pipeline " << fmt(r.times.total, 3) << " s\n";
      }
      cell.results[jobs[j].second] = std::move(r);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, opt.threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  const std::string machine = machineName();
  std::cout << "## platforms (Table II layout)" << (opt.quick ? " --quick (3 queries per cell)" : "") << ", time limit "
            << opt.time_limit << " s, " << (opt.from_poses ? "from poses" : "from configurations") << ", threads "
            << opt.threads << "\n\nmachine: " << machine << "\n\n";
  std::cout << "| platform | T | scene | n | PSR % | t_plan mean [s] | t_plan median | length mean | t_pipe mean | "
               "t_pipe median | t_pipe p95 | paper PSR | paper t_plan | paper length | paper t_pipe |\n";
  std::cout << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json out_cells = nlohmann::json::array();
  int total_ok = 0, total = 0;
  for (const Cell& cell : cells) {
    std::vector<double> tp, len, tpipe;
    nlohmann::json runs = nlohmann::json::array();
    for (std::size_t k = 0; k < cell.results.size(); ++k) {
      const PipelineResult& r = cell.results[k];
      runs.push_back({{"query", cell.queries[k].second}, {"status", to_string(r.status)}, {"t_plan_s", r.times.plan},
                      {"t_pipe_s", r.times.total}, {"length", r.length}, {"duration_s", r.duration}});
      if (r.status != PipelineStatus::kVerified) continue;
      tp.push_back(r.times.plan);
      len.push_back(r.length);
      tpipe.push_back(r.times.total);
    }
    const int n = static_cast<int>(cell.results.size());
    total += n;
    total_ok += static_cast<int>(tp.size());
    const double psr = n ? 100.0 * static_cast<double>(tp.size()) / n : std::nan("");
    std::string paper_cols = "– | – | – | –";
    if (paper.ok()) {
      const auto& pj = paper.value();
      if (pj.contains("kinova_ur5") && pj["kinova_ur5"].contains(cell.platform) &&
          pj["kinova_ur5"][cell.platform].contains(cell.constraint)) {
        const auto& v = pj["kinova_ur5"][cell.platform][cell.constraint]["ours"][cell.scene_kind];
        paper_cols = fmtJson(v[0], 1) + " | " + fmtJson(v[1]) + " | " + fmtJson(v[2], 1) + " | " + fmtJson(v[3]);
      }
    }
    std::cout << "| " << cell.platform << " | " << cell.constraint << " | " << cell.scene_kind << " | " << n << " | "
              << fmt(psr, 1) << " | " << fmt(mean(tp), 3) << " | " << fmt(median(tp), 3) << " | " << fmt(mean(len), 1)
              << " | " << fmt(mean(tpipe), 3) << " | " << fmt(median(tpipe), 3) << " | " << fmt(percentile(tpipe, 0.95), 3)
              << " | " << paper_cols << " |\n";
    out_cells.push_back({{"platform", cell.platform}, {"scene", cell.scene_kind}, {"constraint", cell.constraint},
                         {"n", n}, {"psr", num(psr)}, {"t_plan_mean_s", num(mean(tp))},
                         {"t_plan_median_s", num(median(tp))}, {"length_mean", num(mean(len))},
                         {"t_pipe_mean_s", num(mean(tpipe))}, {"t_pipe_median_s", num(median(tpipe))},
                         {"t_pipe_p95_s", num(percentile(tpipe, 0.95))}, {"runs", std::move(runs)}});
  }
  std::cout << "\npaper columns: the reference paper's Table II (100/30 queries per cell, 120 s limit, i7-11800H); "
               "t_plan and t_pipe there are means.\n";
  const double rate = total ? static_cast<double>(total_ok) / total : 0.0;
  std::cout << "overall verified " << total_ok << "/" << total << "\n";
  if (!opt.json_file.empty()) {
    const nlohmann::json j = {{"benchmark", "platforms"}, {"machine", machine}, {"quick", opt.quick},
                              {"time_limit_s", opt.time_limit}, {"from_poses", opt.from_poses},
                              {"shard", std::to_string(opt.shard_index) + "/" + std::to_string(opt.shard_count)},
                              {"cells", std::move(out_cells)}};
    if (!writeJson(opt.json_file, j)) return kExitBadInput;
  }
  return rate + 1e-12 < opt.min_success ? kExitFailure : kExitOk;
}

}  // namespace duet::cli
