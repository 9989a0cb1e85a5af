// Benchmarks of the duet program (`duet bench iiwa-shelves`, `duet bench platforms`) and the query generator.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "duet/engine/naive_baseline.hpp"
#include "duet/kinematics/lie.hpp"
#include "platforms_report.hpp"
#include "query.hpp"

namespace duet::cli {

namespace {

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
  Problem p = problem.value();
  PipelineSettings proto;
  proto.route_search = opt.route_search;
  p.route_system = withExtraPadding(p, proto.route_clearance);  // once, shared by every run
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
    std::vector<double> length, length_qt, t_plan, t_route, t_pipe, duration, residual;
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
      PipelineSettings settings = makeSettings(q);
      settings.route_search = opt.route_search;
      settings.cost = opt.cost;
      if (opt.clearance >= 0.0) settings.acceptance.clearance = opt.clearance;
      Pipeline pipe(p, settings);
      const PipelineResult r = pipe.run(makeEndpoint(q.start), makeEndpoint(q.goal));
      const bool ok = r.status == PipelineStatus::kVerified;
      if (ok && !opt.trajectories_dir.empty()) {
        std::string error;
        const std::string file = (std::filesystem::path(opt.trajectories_dir) /
                                  ("iiwa_shelves__" + std::string(from) + "_" + to + "_seed" + std::to_string(s) + ".csv"))
                                     .string();
        if (!writeTextFile(file, trajectoryCsv(*p.system, r.trajectory), error)) {
          std::cerr << "duet: " << error << "\n";
          return kExitBadInput;
        }
      }
      const double length_qt = armAngleSpaceLength(*p.system, r.path);
      ++row.runs;
      std::cerr << row.name << " seed " << s << ": " << to_string(r.status) << " plan " << fmt(r.times.plan * 1e3, 1)
                << " ms, route " << fmt(r.times.route * 1e3, 1) << " ms (" << to_string(r.route.status) << "), pipeline "
                << fmt(r.times.total * 1e3, 1) << " ms, length " << fmt(r.length) << ", duration "
                << fmt(r.duration) << " s" << (r.replans > 0 ? ", replans " + std::to_string(r.replans) : std::string()) << "\n";
      runs.push_back({{"query", row.name}, {"seed", s}, {"status", to_string(r.status)}, {"message", r.message},
                      {"t_plan_s", r.times.plan}, {"t_route_s", r.times.route}, {"route_status", to_string(r.route.status)},
                      {"t_pipe_s", r.times.total}, {"length", r.length},
                      {"length_arm_angle_space", length_qt}, {"replans", r.replans}, {"failed_attempts", r.failed_attempts},
                      {"planner_time_s", r.plan.stats.time_total}, {"planner_iterations", r.plan.stats.iterations},
                      {"raw_length", r.raw_length}, {"duration_s", r.duration},
                      {"max_residual_position_m", r.max_residual_position},
                      {"max_residual_rotation_rad", r.max_residual_rotation}});
      if (!ok) continue;
      ++row.success;
      row.length.push_back(r.length);
      row.length_qt.push_back(length_qt);
      row.t_plan.push_back(r.times.plan);
      row.t_route.push_back(r.times.route);
      row.t_pipe.push_back(r.times.total);
      row.duration.push_back(r.duration);
      row.residual.push_back(std::max(r.max_residual_position, r.max_residual_rotation));
    }
    rows.push_back(std::move(row));
  }

  const std::string machine = machineName();
  std::cout << "## iiwa shelves (Table I layout): " << opt.seeds << " seeds per query, time limit " << opt.time_limit
            << " s, route search " << (opt.route_search ? std::string("on (cost ") + to_string(opt.cost) + ")" : "off")
            << "\n\nmachine: " << machine << "\n\n";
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
  std::cout << " |\n";
  // IK-GCS and IK-PRM measure length in Cohn et al.'s 8-D space (leader joints + follower arm angle psi).
  std::cout << "| **duet (this machine)** median, 8-D length (leader + psi)";
  for (const Row& r : rows) std::cout << " | " << fmt(median(r.length_qt)) << " | " << fmt(median(r.t_plan), 3);
  std::cout << " |\n\n";
  std::cout << "| query | success | median length (C-space) | median length (leader + psi) | median t_plan [s] | "
               "median t_route [s] | median t_pipe [s] | median duration [s] | Cohn et al. 2026 duration [s] | max residual |\n"
               "|---|---|---|---|---|---|---|---|---|---|\n";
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
              << fmt(median(r.length_qt)) << " | " << fmt(median(r.t_plan), 3) << " | " << fmt(median(r.t_route), 3) << " | "
              << fmt(median(r.t_pipe), 3) << " | " << fmt(median(r.duration)) << " | "
              << cohn << " | " << res << " |\n";
  }
  const double rate = total_runs ? static_cast<double>(total_success) / total_runs : 0.0;
  std::cout << "\noverall success " << total_success << "/" << total_runs << "\n";
  if (!opt.json_file.empty()) {
    nlohmann::json j = {{"benchmark", "iiwa-shelves"}, {"machine", machine}, {"seeds", opt.seeds},
                        {"time_limit_s", opt.time_limit}, {"route_search", opt.route_search},
                        {"cost", to_string(opt.cost)}, {"runs", runs}, {"success_rate", rate}};
    for (const Row& r : rows)
      j["queries"].push_back({{"query", r.name}, {"success", r.success}, {"runs", r.runs},
                              {"median_length", num(median(r.length))},
                              {"median_length_arm_angle_space", num(median(r.length_qt))}, {"median_t_plan_s", num(median(r.t_plan))},
                              {"median_t_route_s", num(median(r.t_route))},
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

// Each revolute joint at its representative in [-pi, pi] where that lies within its limits (continuous joints
// always): the same physical state, read as a controller reads its encoders.
void readAsController(const BimanualSystem& sys, VectorX& q) {
  const int nL = sys.leaderDof();
  for (int i = 0; i < q.size(); ++i) {
    const JointInfo& j = i < nL ? sys.leaderModel().joints()[static_cast<std::size_t>(i)]
                                : sys.followerModel().joints()[static_cast<std::size_t>(i - nL)];
    if (j.type == JointType::kPrismatic) continue;
    const double r = std::remainder(q[i], 2.0 * M_PI);
    if (r >= sys.lower()[i] && r <= sys.upper()[i]) q[i] = r;
  }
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
          if (!opt.full_range) {
            readAsController(sys, a);
            readAsController(sys, b);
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
                      {"readings", opt.full_range ? "full range: every joint as drawn, uniformly within its limits"
                                                  : "as a controller reads them: revolute joints in [-pi, pi] where "
                                                    "that is within their limits"},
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

namespace {

/// The rows of a cell: duet (simplification as configured), duet without simplification (--ablation), and the
/// paper's naive baseline (--baseline).
enum class Method { kDuet, kDuetNoSimplify, kBaseline };

const char* methodName(Method m) {
  switch (m) {
    case Method::kDuet: return "duet";
    case Method::kDuetNoSimplify: return "duet, no simplification";
    case Method::kBaseline: return "naive baseline";
  }
  return "?";
}

/// Key in the JSON and planner name in the OMPL log.
const char* methodKey(Method m) {
  switch (m) {
    case Method::kDuet: return "duet";
    case Method::kDuetNoSimplify: return "duet_no_simplify";
    case Method::kBaseline: return "naive_baseline";
  }
  return "?";
}

/// Outcomes of one run, the enum of the OMPL log ("duet_outcome"); index 0 = verified.
constexpr const char* kOutcomes[] = {"verified",         "timeout",          "endpoint",           "planning failed",
                                     "discontinuity",    "retiming failed",  "residual violated",  "limit violated",
                                     "collision",        "follower jump",    "follower unreachable", "follower collision",
                                     "goal branch mismatch", "infeasible"};

int outcomeIndex(const std::string& name) {
  for (std::size_t i = 0; i < std::size(kOutcomes); ++i)
    if (name == kOutcomes[i]) return static_cast<int>(i);
  return 3;  // planning failed
}

struct RunRecord {
  bool solved = false;    ///< the planner (baseline: leader planning and follower pass) returned a path
  bool verified = false;  ///< the pipeline verified the trajectory
  std::string status;     ///< pipeline status, or the baseline's status
  std::string outcome = "planning failed";  ///< one of kOutcomes
  std::string failure;    ///< baseline failure class ("" when verified or not a baseline run)
  std::string message;
  double t_plan = std::nan(""), t_pipe = std::nan(""), t_simplify = std::nan("");
  double length = std::nan(""), raw_length = std::nan(""), duration = std::nan("");
  std::uint64_t hash = 0;  ///< FNV-1a of the verified trajectory's positions (0 = none)
  std::uint64_t iterations = 0;
  std::size_t nodes = 0;
  int failure_index = -1;
  std::string csv;  ///< the verified trajectory's CSV (only with --trajectories)
};

/// 64-bit FNV-1a over raw bytes.
std::uint64_t fnv1a(const void* data, std::size_t bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string hex64(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string pipelineOutcome(const PipelineResult& r) {
  switch (r.status) {
    case PipelineStatus::kVerified: return "verified";
    case PipelineStatus::kPlanningFailed:
      switch (r.plan.status) {
        case PlanStatus::kTimeout:
        case PlanStatus::kCancelled:
        case PlanStatus::kIterationLimit:
        case PlanStatus::kNodeLimit: return "timeout";
        case PlanStatus::kInvalidStart:
        case PlanStatus::kInvalidGoal:
        case PlanStatus::kNoStartPreimage:
        case PlanStatus::kNoGoalPreimage:
        case PlanStatus::kInvalidInput: return "endpoint";
        case PlanStatus::kDisconnected: return "infeasible";  // proven before the search
        case PlanStatus::kSolved: return "planning failed";
      }
      return "planning failed";
    case PipelineStatus::kDiscontinuity: return "discontinuity";
    case PipelineStatus::kRetimingFailed: return "retiming failed";
    case PipelineStatus::kResidualViolated: return "residual violated";
    case PipelineStatus::kLimitViolated: return "limit violated";
    case PipelineStatus::kCollision: return "collision";
  }
  return "planning failed";
}

// Fills the pipeline part of a record (times are set by the caller where the planning was done elsewhere).
void recordPipeline(const PipelineResult& r, RunRecord& rec) {
  rec.verified = r.status == PipelineStatus::kVerified;
  rec.status = to_string(r.status);
  rec.outcome = pipelineOutcome(r);
  rec.message = r.message;
  // Values a run does not have stay NaN (null in the JSON, an empty field in the OMPL log), not the result's
  // zero-initialised members: no processed path (planning failed) has no length and no simplification time,
  // no retimed trajectory has no duration.
  const bool processed = !r.path.empty();
  rec.length = processed ? r.length : std::nan("");
  rec.raw_length = processed ? r.raw_length : std::nan("");
  rec.t_simplify = processed ? r.times.simplify : std::nan("");
  rec.duration = r.trajectory.size() > 0 || r.duration > 0.0 ? r.duration : std::nan("");
  if (rec.verified) {
    const Eigen::MatrixXd& q = r.trajectory.q;
    rec.hash = fnv1a(q.data(), sizeof(double) * static_cast<std::size_t>(q.size()));
  }
}

RunRecord runDuet(const Problem& problem, const PipelineSettings& settings, const Query& q, bool keep_csv) {
  Pipeline pipe(problem, settings);
  const PipelineResult r = pipe.run(makeEndpoint(q.start), makeEndpoint(q.goal));
  RunRecord rec;
  if (keep_csv && r.status == PipelineStatus::kVerified) rec.csv = trajectoryCsv(*problem.system, r.trajectory);
  rec.solved = r.plan.status == PlanStatus::kSolved;
  recordPipeline(r, rec);
  rec.t_plan = r.times.plan;
  rec.t_pipe = r.times.total;
  rec.iterations = r.plan.stats.iterations;
  rec.nodes = r.plan.stats.start_tree + r.plan.stats.goal_tree;
  return rec;
}

RunRecord runBaseline(const Problem& problem, const PipelineSettings& settings, const Query& q) {
  NaiveBaselinePlanner baseline(problem.system, settings.planner);
  const BaselineResult b = baseline.plan(makeEndpoint(q.start), makeEndpoint(q.goal));
  RunRecord rec;
  rec.t_plan = b.stats.time_total;
  rec.t_pipe = b.stats.time_total;
  rec.iterations = b.stats.iterations;
  rec.nodes = b.stats.start_tree + b.stats.goal_tree;
  rec.failure_index = b.failure_index;
  if (b.status != BaselineStatus::kSolved) {
    rec.status = to_string(b.status);
    rec.failure = failureClass(b.status);
    rec.outcome = rec.failure == "timeout" ? "timeout" : rec.failure == "endpoint" ? "endpoint" : to_string(b.status);
    rec.message = b.message;
    return rec;
  }
  rec.solved = true;
  Pipeline pipe(problem, settings);
  const PipelineResult r = pipe.process(b.path);
  recordPipeline(r, rec);
  rec.raw_length = pathLength(*problem.system, b.path);
  rec.t_pipe = b.stats.time_total + r.times.total;
  if (!rec.verified) {
    rec.failure = "pipeline";
    rec.status = "pipeline: " + rec.status;
  }
  return rec;
}

nlohmann::json runJson(const RunRecord& r, int query) {
  nlohmann::json j = {{"query", query},         {"status", r.status},          {"outcome", r.outcome},
                      {"t_plan_s", num(r.t_plan)}, {"t_pipe_s", num(r.t_pipe)}, {"length", num(r.length)},
                      {"raw_length", num(r.raw_length)}, {"duration_s", num(r.duration)},
                      {"hash", r.hash ? nlohmann::json("fnv1a64:" + hex64(r.hash)) : nlohmann::json(nullptr)}};
  if (!r.failure.empty()) j["failure"] = r.failure;
  if (r.failure_index >= 0) j["failure_index"] = r.failure_index;
  if (!r.verified && !r.message.empty()) j["message"] = r.message;
  return j;
}

std::string hostName() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "unknown-host";
  std::string h(buf);
  std::replace(h.begin(), h.end(), ' ', '_');
  return h;
}

std::string logValue(double v) { return std::isfinite(v) ? fmt(v, 6) : std::string(); }

}  // namespace

const char* to_string(PlatformBenchOptions::Ends e) {
  switch (e) {
    case PlatformBenchOptions::Ends::kPoses: return "poses";
    case PlatformBenchOptions::Ends::kConfigurations: return "configurations";
    case PlatformBenchOptions::Ends::kConfigurationToPose: return "configuration-to-pose";
  }
  return "?";
}

int benchPlatforms(const PlatformBenchOptions& opt, const std::string& robots_dir) {
  const auto t_start = std::chrono::steady_clock::now();
  const std::time_t date = std::time(nullptr);
  const std::filesystem::path robots(robots_dir);
  const std::string file = opt.queries_file.empty() ? (robots / "queries" / "platforms.json").string() : opt.queries_file;
  auto qs = JsonReader::parseFile(file);
  if (!qs.ok()) {
    std::cerr << "duet: " << qs.error().describe() << " (run `duet gen-queries`)\n";
    return kExitBadInput;
  }
  auto paper = paperResults(robots_dir);
  JsonReader rd(file);
  std::vector<Method> methods = {Method::kDuet};
  if (opt.ablation && !opt.no_simplify) methods.push_back(Method::kDuetNoSimplify);
  if (opt.baseline) methods.push_back(Method::kBaseline);
  struct Cell {
    std::string platform, scene_kind, constraint;
    Problem problem;
    std::vector<std::pair<Query, int>> queries;  // query, index in the set
    std::vector<std::vector<RunRecord>> results;  // [method][query]
    double collect_s = 0.0;  // wall time of this cell's runs, summed over the runs (any thread)
  };
  std::vector<Cell> cells;
  try {
    const nlohmann::json& jc = rd.require(qs.value(), "cells", "");
    if (!jc.is_array()) rd.fail("cells", jc.dump().substr(0, 40), "expected an array of cells");
    // --only: a comma-separated list of substrings; a cell runs when any of them occurs in its tag. Every item
    // must match some cell (a typo would otherwise silently drop its cells), checked before any problem loads.
    std::vector<std::string> only, tags, kinds[3], words;
    if (!opt.only.empty()) {
      std::stringstream list(opt.only);
      for (std::string item; std::getline(list, item, ',');)
        if (!item.empty()) only.push_back(item);
      if (only.empty()) {
        std::cerr << "duet: --only: no cell filter in '" << opt.only << "' (expected FILTER[,FILTER...])\n";
        return kExitBadInput;
      }
    }
    for (std::size_t c = 0; c < jc.size(); ++c) {
      const std::string path = "cells[" + std::to_string(c) + "]";
      tags.push_back(rd.string(jc[c], "platform", path) + "/" + rd.string(jc[c], "scene_kind", path) + "/" +
                     rd.string(jc[c], "constraint", path));
      const char* keys[] = {"platform", "scene_kind", "constraint"};
      for (int k = 0; k < 3; ++k) {
        const std::string w = jc[c].at(keys[k]).get<std::string>();
        if (std::find(kinds[k].begin(), kinds[k].end(), w) != kinds[k].end()) continue;
        kinds[k].push_back(w);
        // Suggestions also from the parts of a name ("gen4" -> "gen3" of kinova_gen3).
        words.push_back(w);
        std::stringstream parts(w);
        for (std::string part; std::getline(parts, part, '_');)
          if (part != w) words.push_back(part);
      }
    }
    for (const std::string& item : only) {
      if (std::any_of(tags.begin(), tags.end(), [&](const std::string& t) { return t.find(item) != std::string::npos; }))
        continue;
      std::cerr << "duet: --only: '" << item << "' matches no cell of " << file
                << " (cells are named platform/scene/constraint: platforms " << joinNames(kinds[0], " and ") << ", scenes "
                << joinNames(kinds[1], " and ") << ", constraints " << joinNames(kinds[2], " and ") << ")"
                << didYouMean(item, words) << "\n";
      return kExitBadInput;
    }
    for (std::size_t c = 0; c < jc.size(); ++c) {
      const std::string path = "cells[" + std::to_string(c) + "]";
      const nlohmann::json& cj = jc[c];
      Cell cell;
      cell.platform = rd.string(cj, "platform", path);
      cell.scene_kind = rd.string(cj, "scene_kind", path);
      cell.constraint = rd.string(cj, "constraint", path);
      const std::string& tag = tags[c];
      if (!only.empty() &&
          std::none_of(only.begin(), only.end(), [&](const std::string& item) { return tag.find(item) != std::string::npos; }))
        continue;
      Query base;
      base.setup_file = resolveQueryPath(rd, rd.string(cj, "setup", path), robots_dir);
      base.scene_file = resolveQueryPath(rd, rd.string(cj, "scene", path), robots_dir);
      base.constraint = cell.constraint;
      base.time_limit = opt.time_limit;
      base.preimages = opt.preimages;
      base.simplify = !opt.no_simplify;
      base.route_search = opt.route_search;  // Table II: the paper's pipeline unless asked
      base.route_search_everywhere = opt.route_search;
      auto p = makeProblem(base);
      if (!p.ok()) {
        std::cerr << "duet: " << p.error().describe() << "\n";
        return kExitBadInput;
      }
      cell.problem = std::move(p).value();
      // The padded world of post-processing, once per cell, shared by its runs.
      cell.problem.route_system = withExtraPadding(cell.problem, PipelineSettings{}.route_clearance);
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
          const bool pose = opt.ends == PlatformBenchOptions::Ends::kPoses ||
                            (opt.ends == PlatformBenchOptions::Ends::kConfigurationToPose && e == &q.goal);
          if (pose) {
            e->is_pose = true;
            e->X_WT = rd.pose(ej, "leader_tool", qp + "." + key);
          } else {
            e->left = rd.vector(ej, "left", qp + "." + key, -1);
            e->right = rd.vector(ej, "right", qp + "." + key, -1);
          }
        }
        cell.queries.emplace_back(std::move(q), k);
      }
      cell.results.assign(methods.size(), std::vector<RunRecord>(cell.queries.size()));
      cells.push_back(std::move(cell));
    }
  } catch (const JsonFieldError& e) {
    std::cerr << "duet: " << e.error.describe() << "\n";
    return kExitBadInput;
  }

  // Work list over all cells and rows; threads take the next job.
  struct Job {
    std::size_t cell, query, method;
  };
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (std::size_t k = 0; k < cells[c].queries.size(); ++k)
      for (std::size_t m = 0; m < methods.size(); ++m) jobs.push_back({c, k, m});
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::size_t done = 0;
  auto worker = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      const Job job = jobs[j];
      Cell& cell = cells[job.cell];
      const Query& q = cell.queries[job.query].first;
      const Method method = methods[job.method];
      PipelineSettings settings = makeSettings(q);
      if (method == Method::kDuetNoSimplify) settings.simplify = false;
      if (method == Method::kBaseline) settings.route_search = false;  // the paper's method, as published
      // Results independent of machine load: shortcutting bounded by its attempt count only.
      if (opt.deterministic) {  // no wall-clock cap at all (slow builds, sanitizers): only work budgets bind
        settings.shortcut_time_limit = std::numeric_limits<double>::infinity();
        settings.repair_time_limit = 1e6;
        settings.route.time_limit = 1e6;
      }
      if (opt.clearance >= 0.0) settings.acceptance.clearance = opt.clearance;
      if (opt.no_component_check) settings.planner.component_check = false;
      const bool keep_csv = !opt.trajectories_dir.empty() && method == Method::kDuet;
      const auto t_job = std::chrono::steady_clock::now();
      RunRecord rec = method == Method::kBaseline ? runBaseline(cell.problem, settings, q)
                                                  : runDuet(cell.problem, settings, q, keep_csv);
      const double job_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_job).count();
      if (!rec.csv.empty()) {
        // Named <setup>_<scene kind>_<constraint>__q<index>.csv, after the checker's spec of the cell.
        const std::string csv_file =
            (std::filesystem::path(opt.trajectories_dir) /
             (std::filesystem::path(q.setup_file).stem().string() + "_" + cell.scene_kind + "_" + cell.constraint +
              "__q" + std::to_string(cell.queries[job.query].second) + ".csv"))
                .string();
        std::string error;
        if (!writeTextFile(csv_file, rec.csv, error)) {
          std::lock_guard<std::mutex> lock(print);
          std::cerr << "duet: " << error << "\n";
        }
        rec.csv.clear();
      }
      {
        std::lock_guard<std::mutex> lock(print);
        cell.collect_s += job_s;
        ++done;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        const double eta = elapsed / static_cast<double>(done) * static_cast<double>(jobs.size() - done);
        std::cerr << "[" << done << "/" << jobs.size() << " " << fmt(100.0 * static_cast<double>(done) / static_cast<double>(jobs.size()), 0)
                  << "%, ETA " << fmt(eta, 0) << " s] " << cell.platform << "/" << cell.scene_kind << "/"
                  << cell.constraint << " #" << cell.queries[job.query].second << " " << methodName(method) << ": "
                  << (rec.outcome == "infeasible" ? "proven infeasible" : rec.status) << " plan " << fmt(rec.t_plan, 3) << " s, pipeline " << fmt(rec.t_pipe, 3) << " s\n";
      }
      cell.results[job.method][job.query] = std::move(rec);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, opt.threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();

  // The results as JSON (runs only), then every summary from the runs: `bench merge` summarizes merged shards
  // through the same function.
  const std::string machine = machineName();
  nlohmann::json out_cells = nlohmann::json::array();
  for (const Cell& cell : cells) {
    nlohmann::json cj = {{"platform", cell.platform}, {"scene", cell.scene_kind}, {"constraint", cell.constraint},
                         {"collect_time_s", cell.collect_s}};
    for (std::size_t m = 0; m < methods.size(); ++m) {
      nlohmann::json runs = nlohmann::json::array();
      for (std::size_t k = 0; k < cell.results[m].size(); ++k)
        runs.push_back(runJson(cell.results[m][k], cell.queries[k].second));
      // The duet row stays at the cell level (the layout before the other rows existed).
      if (methods[m] == Method::kDuet) cj["runs"] = std::move(runs);
      else cj["planners"][methodKey(methods[m])]["runs"] = std::move(runs);
    }
    out_cells.push_back(std::move(cj));
  }
  nlohmann::json result = {{"benchmark", "platforms"}, {"machine", machine}, {"quick", opt.quick},
                           {"time_limit_s", opt.time_limit}, {"from_poses", opt.ends == PlatformBenchOptions::Ends::kPoses}, {"ends", to_string(opt.ends)},
                           {"simplify", !opt.no_simplify}, {"route_search", opt.route_search},
                           {"deterministic", opt.deterministic}, {"preimages", opt.preimages},
                           {"component_check", !opt.no_component_check},
                           {"clearance_m", opt.clearance >= 0.0 ? nlohmann::json(opt.clearance) : nlohmann::json(nullptr)},
                           {"shard", std::to_string(opt.shard_index) + "/" + std::to_string(opt.shard_count)},
                           {"cells", std::move(out_cells)}};
  summarizePlatforms(result);
  printPlatformsReport(result, paper, ", threads " + std::to_string(opt.threads), std::cout);
  std::vector<std::string> below_floor;
  int total_ok = 0, total = 0;
  for (const nlohmann::json& cj : result.at("cells")) {
    // Queries proven infeasible count apart: a success rate is over the queries that have a solution.
    const int n = cj.at("n").get<int>() - cj.value("infeasible", 0), ok = cj.at("verified").get<int>();
    total += n;
    total_ok += ok;
    if (opt.min_cell_success > 0.0 && n > 0 && static_cast<double>(ok) / n + 1e-12 < opt.min_cell_success)
      below_floor.push_back(cellName(cj) + " (PSR " + fmtJson(cj.at("psr"), 1) + " %)");
  }
  const double rate = total ? static_cast<double>(total_ok) / total : 0.0;
  if (!opt.json_file.empty() && !writeJson(opt.json_file, result)) return kExitBadInput;
  if (!opt.ompl_log_dir.empty()) {
    // One experiment per cell and file: the OMPL statistics script reads one experiment per log file.
    std::error_code ec;
    std::filesystem::create_directories(opt.ompl_log_dir, ec);
    char when[64];
    std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%S", std::localtime(&date));
    const std::string host = hostName();
    for (const Cell& cell : cells) {
      const std::string name = cell.platform + "_" + cell.scene_kind + "_" + cell.constraint;
      std::ostringstream os;
      os << "duet version 0.1.0\n"
         << "Experiment " << name << "\n"
         << "Running on " << host << "\n"
         << "Starting at " << when << "\n"
         << "<<<|\nduet bench platforms: " << cell.platform << " / scene " << cell.scene_kind << " / constraint "
         << cell.constraint << "; queries " << file << "; " << "ends: " << to_string(opt.ends)
         << ", " << opt.preimages << " preimages, simplification " << (opt.no_simplify ? "off" : "on")
         << (opt.clearance >= 0.0 ? ", clearance " + std::to_string(opt.clearance) + " m" : std::string()) << "; shard "
         << opt.shard_index << "/" << opt.shard_count << "\n|>>>\n"
         << "<<<|\n" << machine << "\n|>>>\n"
         << "1 is the random seed\n"
         << opt.time_limit << " seconds per run\n"
         << "0 MB per run\n"
         << cell.queries.size() << " runs per planner\n"
         << cell.collect_s << " seconds spent to collect the data\n"
         << "1 enum types\nduet_outcome";
      for (const char* o : kOutcomes) os << "|" << o;
      os << "\n" << methods.size() << " planners\n";
      for (std::size_t m = 0; m < methods.size(); ++m) {
        os << methodKey(methods[m]) << "\n0 common properties\n";
        const char* props[] = {"time REAL",          "solved BOOLEAN",        "verified BOOLEAN",
                               "duet_outcome ENUM",  "pipeline time REAL",    "simplification time REAL",
                               "solution length REAL", "simplified solution length REAL", "trajectory duration REAL",
                               "graph states INTEGER", "iterations INTEGER",  "query INTEGER",
                               "seed INTEGER"};
        os << std::size(props) << " properties for each run\n";
        for (const char* p : props) os << p << "\n";
        os << cell.results[m].size() << " runs\n";
        for (std::size_t k = 0; k < cell.results[m].size(); ++k) {
          const RunRecord& r = cell.results[m][k];
          os << logValue(r.t_plan) << "; " << (r.solved ? 1 : 0) << "; " << (r.verified ? 1 : 0) << "; "
             << outcomeIndex(r.outcome) << "; " << logValue(r.t_pipe) << "; " << logValue(r.t_simplify) << "; "
             << logValue(r.raw_length) << "; " << logValue(r.length) << "; " << logValue(r.duration) << "; "
             << r.nodes << "; " << r.iterations << "; " << cell.queries[k].second << "; "
             << cell.queries[k].first.seed << "; \n";
        }
        os << ".\n";
      }
      std::string error;
      const std::string out = (std::filesystem::path(opt.ompl_log_dir) / (name + ".log")).string();
      if (!writeTextFile(out, os.str(), error)) {
        std::cerr << "duet: " << error << "\n";
        return kExitBadInput;
      }
    }
    std::cerr << "wrote " << cells.size() << " OMPL benchmark logs to " << opt.ompl_log_dir << "\n";
  }
  for (const std::string& c : below_floor)
    std::cerr << "duet: cell " << c << " is below the per-cell floor " << fmt(100.0 * opt.min_cell_success, 1) << " %\n";
  if (!below_floor.empty()) return kExitFailure;
  return rate + 1e-12 < opt.min_success ? kExitFailure : kExitOk;
}

}  // namespace duet::cli
