#pragma once
/// The query files of the duet program (format in docs/cli.md) and the `duet plan` logic, header-only so that
/// tests/tools can include it. Not a hot path. Thread-safety: parseQuery/makeProblem are reentrant; a loaded
/// Problem is shared as const, one Pipeline per thread.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "duet/engine/export.hpp"
#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "duet/kinematics/json_reader.hpp"
#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/names.hpp"

namespace duet::cli {

/// Exit codes of the program.
inline constexpr int kExitOk = 0;          ///< a verified trajectory
inline constexpr int kExitFailure = 1;     ///< planning or verification failed
inline constexpr int kExitBadInput = 2;    ///< bad command line or input file

/// Accepted control rates (Hz): above the maximum the sample arrays of a long trajectory would not fit in
/// memory; below the minimum the per-sample verification would leave long stretches unchecked.
inline constexpr double kMinControlRate = 1.0;
inline constexpr double kMaxControlRate = 100000.0;
/// Largest clearance a query may ask for (m): more than any gap between a held object and the arms.
inline constexpr double kMaxClearance = 0.05;

/// A start or goal as written in a query: a configuration (left/right) or a leader tool pose in world.
struct EndpointSpec {
  bool is_pose = false;
  VectorX left, right;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  std::string field;  ///< "start" or "goal" (for error messages)
};

/// A parsed query file.
struct Query {
  std::string file;        ///< the query file ("" for queries built in code)
  std::string setup_file;  ///< resolved absolute/relative path
  std::string scene_file;  ///< "" = no obstacles
  std::string constraint = "T1";                   ///< transform name ("explicit" with explicit_X_LR)
  std::optional<Eigen::Isometry3d> explicit_X_LR;  ///< {"xyz","rpy"} constraint
  EndpointSpec start, goal;
  OrientationConstraint orientation;  ///< enabled => Cartesian sampler
  std::uint64_t seed = 1;
  double time_limit = 10.0;  ///< s
  SamplerMode sampler = SamplerMode::kJoint;
  int preimages = 64;
  std::optional<Arm> leader;
  bool simplify = true;
  bool tighten = false;  ///< simplification by path tightening instead of random shortcuts
  bool route_search = true;  ///< route search before simplification (joint sampler only; the library's default)
  bool route_search_everywhere = false;  ///< also where it is not measured to pay (options.route_search: true)
  PathCost cost = PathCost::kCSpace;  ///< the length route search and shortcutting minimise
  double control_rate = kDefaultControlRate;  ///< Hz
  std::optional<double> clearance;  ///< m kept by every configuration of the motion (default: the library's)
};

/// Resolves a file name of a query: "robots/<rest>" against `robots_dir`, other relative names against the
/// query file's directory (`reader`), absolute names as they are.
inline std::string resolveQueryPath(const JsonReader& reader, const std::string& name, const std::string& robots_dir) {
  if (name.rfind("robots/", 0) == 0 && !robots_dir.empty()) return (std::filesystem::path(robots_dir) / name.substr(7)).string();
  return reader.resolve(name);
}

namespace detail {

/// Fails naming `field` (the unknown `key`) with the known names and the nearest of them ("did you mean").
[[noreturn]] inline void failUnknown(const JsonReader& rd, const std::string& field, const std::string& key,
                                     const std::vector<std::string>& known, const std::string& what) {
  rd.fail(field, "", "unknown " + what + " (expected " + joinNames(known) + ")" + didYouMean(key, known));
}

/// Fails naming `path.key` when `obj` has a member whose key is not in `known`.
inline void rejectUnknown(const JsonReader& rd, const nlohmann::json& obj, const std::vector<std::string>& known,
                          const std::string& path, const std::string& what) {
  for (const auto& [k, v] : obj.items())
    if (std::find(known.begin(), known.end(), k) == known.end()) failUnknown(rd, path.empty() ? k : path + "." + k, k, known, what);
}

inline EndpointSpec parseEndpoint(const JsonReader& rd, const nlohmann::json& q, const std::string& key) {
  EndpointSpec e;
  e.field = key;
  const nlohmann::json& j = rd.require(q, key, "");
  if (!j.is_object()) rd.fail(key, j.dump(), "must be an object {\"left\": [..], \"right\": [..]} or {\"pose\": {..}}");
  rejectUnknown(rd, j, {"left", "right", "pose"}, key, "endpoint field");
  if (j.contains("pose")) {
    e.is_pose = true;
    e.X_WT = rd.pose(j, "pose", key);
  } else if (j.contains("left") || j.contains("right")) {
    e.left = rd.vector(j, "left", key, -1);
    e.right = rd.vector(j, "right", key, -1);
  } else {
    rd.fail(key, j.dump(), "needs \"left\" and \"right\" (a configuration) or \"pose\"");
  }
  return e;
}

inline bool boolean(const JsonReader& rd, const nlohmann::json& obj, const std::string& key, const std::string& path) {
  const nlohmann::json& v = rd.require(obj, key, path);
  if (!v.is_boolean()) rd.fail(path.empty() ? key : path + "." + key, v.dump(), "must be true or false");
  return v.get<bool>();
}

/// "goal.pose: no valid goal preimage: <why> (value '{"xyz": [..], "rpy": [..]}')" for a pose endpoint whose
/// preimages all failed; `why` is the planner's message (its "goal: " prefix dropped: the field says it).
inline std::string unreachableMessage(const EndpointSpec& e, std::string why) {
  if (why.rfind(e.field + ": ", 0) == 0) why = why.substr(e.field.size() + 2);
  const Eigen::Vector3d p = e.X_WT.translation(), rpy = rotationToRpy(e.X_WT.linear());
  char value[160];
  std::snprintf(value, sizeof value, "{\"xyz\": [%.6g, %.6g, %.6g], \"rpy\": [%.6g, %.6g, %.6g]}", p.x() + 0.0, p.y() + 0.0, p.z() + 0.0, rpy.x() + 0.0,
                rpy.y() + 0.0, rpy.z() + 0.0);  // + 0.0: no "-0"
  return e.field + ".pose: no valid " + e.field + " preimage: " + why + " (value '" + value + "')";
}

/// The pipeline refuses a trajectory with more samples than PipelineSettings::max_samples and blames the
/// velocity and acceleration limits (a trajectory of hours). When the same trajectory would fit at the default
/// rate, the query's control rate is what cannot be met: returns the message that says so, else "".
inline std::string rateMessage(const PipelineSettings& s, const PipelineResult& r) {
  if (r.status != PipelineStatus::kRetimingFailed || r.trajectory.size() > 0 || !(r.duration > 0.0)) return "";
  auto samples = [&](double rate) { return std::ceil(r.duration * rate - 1e-9) + 1.0; };
  const double cap = s.max_samples;
  if (!(samples(s.control_rate) > cap) || samples(kDefaultControlRate) > cap || s.control_rate <= kDefaultControlRate) return "";
  std::ostringstream os;
  os << "the retimed trajectory lasts " << r.duration << " s: " << static_cast<long long>(samples(s.control_rate))
     << " samples at " << s.control_rate << " Hz exceed max_samples = " << s.max_samples
     << "; the control rate is too high for a trajectory this long: at most "
     << static_cast<long long>((cap - 1.0) / r.duration) << " Hz fits (at " << kDefaultControlRate << " Hz it has "
     << static_cast<long long>(samples(kDefaultControlRate)) << " samples)";
  return os.str();
}

}  // namespace detail

/// Parses a query file. Errors (LoadError) name the file, the field and the value.
inline Expected<Query> parseQuery(const std::string& path, const std::string& robots_dir) {
  auto parsed = JsonReader::parseFile(path);
  if (!parsed.ok()) return parsed.error();
  const nlohmann::json& q = parsed.value();
  JsonReader rd(path);
  Query out;
  bool route_search_given = false;  // options.route_search: true written in the file
  out.file = path;
  try {
    if (!q.is_object()) rd.fail("", q.dump().substr(0, 40), "a query must be a JSON object");
    detail::rejectUnknown(rd, q, {"setup", "scene", "constraint", "start", "goal", "orientation", "options", "description"},
                          "", "field");
    out.setup_file = resolveQueryPath(rd, rd.string(q, "setup", ""), robots_dir);
    if (q.contains("scene") && !q.at("scene").is_null()) {
      const std::string s = rd.string(q, "scene", "");
      if (!s.empty()) out.scene_file = resolveQueryPath(rd, s, robots_dir);
    }
    if (q.contains("constraint")) {
      const nlohmann::json& c = q.at("constraint");
      if (c.is_string()) {
        out.constraint = c.get<std::string>();
      } else if (c.is_object()) {
        detail::rejectUnknown(rd, c, {"xyz", "rpy"}, "constraint", "constraint field");
        out.explicit_X_LR = rd.inlinePose(c, "constraint");
        out.constraint = "explicit";
      } else {
        rd.fail("constraint", c.dump(), "must be a transform name or {\"xyz\": [..], \"rpy\": [..]}");
      }
    }
    out.start = detail::parseEndpoint(rd, q, "start");
    out.goal = detail::parseEndpoint(rd, q, "goal");
    if (q.contains("orientation")) {
      const nlohmann::json& o = q.at("orientation");
      if (!o.is_object()) rd.fail("orientation", o.dump(), "must be {\"rpy\": [..], \"free_yaw\": bool}");
      detail::rejectUnknown(rd, o, {"rpy", "free_yaw"}, "orientation", "orientation field");
      out.orientation.enabled = true;
      out.orientation.R_WT = rd.inlinePose(o, "orientation").linear();
      if (o.contains("free_yaw")) out.orientation.free_yaw = detail::boolean(rd, o, "free_yaw", "orientation");
      out.sampler = SamplerMode::kCartesian;
    }
    if (q.contains("options")) {
      const nlohmann::json& o = q.at("options");
      if (!o.is_object()) rd.fail("options", o.dump(), "must be an object");
      for (const auto& [k, v] : o.items()) {
        const std::string f = "options." + k;
        if (k == "seed") {
          if (!v.is_number_integer() || v.get<long long>() < 0) rd.fail(f, v.dump(), "must be an integer >= 0");
          out.seed = v.get<std::uint64_t>();
        } else if (k == "time_limit") {
          out.time_limit = rd.positive(o, k, "options");
        } else if (k == "sampler") {
          const std::string s = rd.string(o, k, "options");
          if (s == "joint") out.sampler = SamplerMode::kJoint;
          else if (s == "cartesian") out.sampler = SamplerMode::kCartesian;
          else rd.fail(f, s, "must be \"joint\" or \"cartesian\"");
        } else if (k == "preimages") {
          if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1000)
            rd.fail(f, v.dump(), "must be an integer in [1, 1000]");
          out.preimages = v.get<int>();
        } else if (k == "leader") {
          const std::string s = rd.string(o, k, "options");
          if (s == "left") out.leader = Arm::kLeft;
          else if (s == "right") out.leader = Arm::kRight;
          else rd.fail(f, s, "must be \"left\" or \"right\"");
        } else if (k == "simplify") {
          out.simplify = detail::boolean(rd, o, k, "options");
        } else if (k == "tighten") {
          out.tighten = detail::boolean(rd, o, k, "options");
        } else if (k == "route_search") {
          out.route_search = detail::boolean(rd, o, k, "options");
          route_search_given = out.route_search;
          out.route_search_everywhere = out.route_search;  // asked for: on whatever the robots
        } else if (k == "cost") {
          const std::string c = rd.string(o, k, "options");
          if (c == "c_space") out.cost = PathCost::kCSpace;
          else if (c == "arm_angle") out.cost = PathCost::kArmAngle;
          else rd.fail(f, c, "must be \"c_space\" or \"arm_angle\"");
        } else if (k == "clearance") {
          const double c = rd.number(o, k, "options");
          if (!(c >= 0.0 && c <= kMaxClearance))
            rd.fail(f, v.dump(), "must be a distance in m in [0, " + std::to_string(kMaxClearance) + "]");
          out.clearance = c;
        } else if (k == "control_rate") {
          out.control_rate = rd.positive(o, k, "options");
          if (out.control_rate < kMinControlRate || out.control_rate > kMaxControlRate)
            rd.fail(f, v.dump(), "must be in [" + std::to_string(static_cast<int>(kMinControlRate)) + ", " +
                                     std::to_string(static_cast<int>(kMaxControlRate)) + "] Hz");
        } else {
          // Every option is a branch above; this list only names them in the message.
          detail::failUnknown(rd, f, k,
                              {"seed", "time_limit", "sampler", "preimages", "leader", "simplify", "tighten", "route_search",
                               "cost", "clearance", "control_rate"},
                              "option");
        }
      }
    }
    if (out.orientation.enabled && out.sampler != SamplerMode::kCartesian)
      rd.fail("options.sampler", "joint", "an orientation constraint needs the cartesian sampler");
    // On by default where it applies; asked for explicitly with the Cartesian sampler, it is a contradiction.
    if (route_search_given && out.sampler != SamplerMode::kJoint)
      rd.fail("options.route_search", "true", "route search needs the joint sampler (its edges do not hold an orientation)");
    if (out.sampler != SamplerMode::kJoint) out.route_search = false;
  } catch (const JsonFieldError& e) {
    return e.error;
  } catch (const nlohmann::json::exception& e) {
    return LoadError{path, "", "", std::string("malformed query: ") + e.what()};
  }
  return out;
}

/// Loads the setup, scene and constraint of a query and checks the endpoint sizes against the setup.
inline Expected<Problem> makeProblem(const Query& q) {
  ProblemSpec spec;
  spec.setup_file = q.setup_file;
  spec.scene_file = q.scene_file;
  spec.transform = q.constraint;
  spec.explicit_X_LR = q.explicit_X_LR;
  spec.leader = q.leader;
  // A setup or scene file that is not there is the query's error: name the query field and the path.
  if (!q.file.empty()) {
    if (!std::filesystem::is_regular_file(q.setup_file))
      return LoadError{q.file, "setup", q.setup_file, "no such file"};
    if (!q.scene_file.empty() && !std::filesystem::is_regular_file(q.scene_file))
      return LoadError{q.file, "scene", q.scene_file, "no such file"};
  }
  auto p = loadProblem(spec);
  if (!p.ok()) {
    const LoadError& e = p.error();
    // An unknown transform name is the query's "constraint" field.
    if (!q.file.empty() && e.file == q.setup_file && e.field == "transforms" && e.value == q.constraint)
      return LoadError{q.file, "constraint", q.constraint, e.message + "; setup " + q.setup_file};
    return e;
  }
  const Problem& pr = p.value();
  for (const EndpointSpec* e : {&q.start, &q.goal}) {
    if (e->is_pose || e->field.empty()) continue;  // pose, or not set (queries built in code)
    const int nl = pr.setup->arm(Arm::kLeft).model->dof(), nr = pr.setup->arm(Arm::kRight).model->dof();
    if (e->left.size() != nl)
      return LoadError{q.file, e->field + ".left", std::to_string(e->left.size()) + " values",
                       "needs " + std::to_string(nl) + " joint values (the left arm's dof)"};
    if (e->right.size() != nr)
      return LoadError{q.file, e->field + ".right", std::to_string(e->right.size()) + " values",
                       "needs " + std::to_string(nr) + " joint values (the right arm's dof)"};
  }
  return p;
}

/// The endpoint of the planner for a query endpoint.
inline Endpoint makeEndpoint(const EndpointSpec& e) {
  return e.is_pose ? Endpoint::pose(e.X_WT) : Endpoint::configuration(e.left, e.right);
}

/// Pipeline settings of a query.
inline PipelineSettings makeSettings(const Query& q) {
  PipelineSettings s;
  s.planner.seed = q.seed;
  s.planner.time_limit = q.time_limit;
  s.planner.sampler = q.sampler;
  s.planner.orientation = q.orientation;
  s.planner.max_preimages = q.preimages;
  s.simplify = q.simplify;
  s.tighten = q.tighten;
  s.route_search = q.route_search;
  s.route_search_everywhere = q.route_search_everywhere;
  s.cost = q.cost;
  s.control_rate = q.control_rate;
  if (q.clearance) s.acceptance.clearance = *q.clearance;
  return s;
}

/// The descriptive export fields of a query on its problem.
inline ExportInfo makeInfo(const Query& q, const Problem& p) {
  ExportInfo info;
  info.setup = p.setup->name;
  info.scene = q.scene_file.empty() ? "" : std::filesystem::path(q.scene_file).stem().string();
  info.constraint = q.constraint;
  info.seed = q.seed;
  info.query = q.file;
  return info;
}

/// A short human-readable summary of a result.
inline std::string summarize(const PipelineResult& r) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  const PipelineTimes& t = r.times;
  os << "status:        " << to_string(r.status);
  if (!r.message.empty()) os << " (" << r.message << ")";
  os << "\nplanner:       " << to_string(r.plan.status) << ", " << r.plan.stats.iterations << " iterations, "
     << r.plan.stats.start_tree + r.plan.stats.goal_tree << " nodes\n";
  os << "times [ms]:    plan " << t.plan * 1e3 << ", simplify " << t.simplify * 1e3 << ", correct " << t.correct * 1e3
     << ", refine " << t.refine * 1e3 << ", retime " << t.retime * 1e3 << ", sample " << t.sample * 1e3 << ", verify " << t.verify * 1e3 << ", total "
     << t.total * 1e3 << "\n";
  os.precision(3);
  os << "path length:   " << r.raw_length << " rad raw -> " << r.length << " rad processed (" << r.shortcuts
     << " shortcuts)\n";
  if (r.replans > 0 || r.blocked_steps > 0)
    os << "repairs:       " << r.blocked_steps << " blocked steps, " << r.repairs << " repaired locally, " << r.replans
       << " replans\n";
  for (std::size_t k = 0; k < r.failed_attempts.size(); ++k)
    os << "attempt " << k + 1 << ":     " << r.failed_attempts[k] << "\n";
  os << "duration:      " << r.duration << " s (" << r.trajectory.size() << " samples";
  if (r.verify_rate > 0.0 && r.trajectory.size() > 1) {
    const double rate = (r.trajectory.size() - 1) / r.duration;
    if (r.verify_rate > rate * (1.0 + 1e-9)) {
      char buf[48];
      std::snprintf(buf, sizeof buf, "; verified at %.6g Hz", r.verify_rate);
      os << buf;
    }
  }
  os << ")\n";
  os.unsetf(std::ios::fixed);
  os.precision(3);
  os << "max residual:  " << r.max_residual_position << " m, " << r.max_residual_rotation << " rad\n";
  return os.str();
}

/// Options of `duet plan`.
struct PlanOptions {
  std::string out_dir = "out";
  bool view = false;
  std::string viewer_template;  ///< path of the viewer template ("" = not available)
  bool quiet = false;
  bool ros2 = false;            ///< also write trajectory_<arm>.ros2.yaml (a verified trajectory only)
  double waypoint_rate = 0.0;   ///< Hz of the ROS 2 files' points; 0 = every control sample
  CsvNames csv_names = CsvNames::kUrdf;  ///< the CSV header's joint names
};

/// `duet plan`: parses, plans, writes trajectory.csv/json (and .html with view) and prints a summary to `out`
/// (errors to `err`). Returns the exit code.
inline int runPlan(const std::string& query_file, const PlanOptions& opt, const std::string& robots_dir,
                   std::ostream& out, std::ostream& err) {
  auto q = parseQuery(query_file, robots_dir);
  if (!q.ok()) {
    err << "duet: bad query: " << q.error().describe() << "\n";
    return kExitBadInput;
  }
  auto p = makeProblem(q.value());
  if (!p.ok()) {
    err << "duet: bad query: " << p.error().describe() << "\n";
    return kExitBadInput;
  }
  const Query& query = q.value();
  const Problem& problem = p.value();
  if (opt.csv_names == CsvNames::kController) {
    // Both arms' columns in one header: a name both arms' controllers use would make it ambiguous.
    if (const std::string shared = sharedControllerName(*problem.system); !shared.empty()) {
      err << "duet: bad query: " << problem.setup->file << ": arms.right.controller_joint_names: a name the left arm's "
          << "controller has too; --csv-names controller needs names distinct across the arms (value '" << shared << "')\n";
      return kExitBadInput;
    }
  }
  const PipelineSettings settings = makeSettings(query);
  Pipeline pipe(problem, settings);
  PipelineResult r = pipe.run(makeEndpoint(query.start), makeEndpoint(query.goal));
  // A start or goal that is not a valid state, or settings and endpoints that contradict each other, are bad
  // input: checked before any search, so retrying cannot help (docs/errors.md).
  const PlanStatus ps = r.plan.status;
  if (r.status == PipelineStatus::kPlanningFailed &&
      (ps == PlanStatus::kInvalidInput || ps == PlanStatus::kInvalidStart || ps == PlanStatus::kInvalidGoal)) {
    err << "duet: bad query: " << query_file << ": " << r.plan.message << " (" << to_string(ps) << ")\n";
    return kExitBadInput;
  }
  // A pose without a valid preimage (out of reach, or every preimage invalid): the query field that holds it.
  if (r.status == PipelineStatus::kPlanningFailed && (ps == PlanStatus::kNoStartPreimage || ps == PlanStatus::kNoGoalPreimage)) {
    const EndpointSpec& e = ps == PlanStatus::kNoStartPreimage ? query.start : query.goal;
    if (e.is_pose) err << "duet: " << query_file << ": " << detail::unreachableMessage(e, r.plan.message) << "\n";
  }
  // Proven infeasible before the search: no motion exists, whatever the time limit (docs/engine.md, "Components").
  if (r.status == PipelineStatus::kPlanningFailed && ps == PlanStatus::kDisconnected)
    err << "duet: " << query_file << ": start -> goal: no motion exists: " << r.plan.message << "\n";
  if (const std::string m = detail::rateMessage(settings, r); !m.empty()) {
    r.message = m;
    err << "duet: " << query_file << ": options.control_rate: " << m << " (value '" << query.control_rate << "')\n";
  }
  const ExportInfo info = makeInfo(query, problem);
  out << "query:         " << query_file << " (" << info.setup << ", " << (info.scene.empty() ? "no scene" : info.scene)
      << ", " << info.constraint << ", leader " << to_string(problem.system->leader()) << ", seed " << query.seed
      << ")\n";
  out << summarize(r);
  std::string error;
  const std::filesystem::path dir(opt.out_dir);
  if (r.trajectory.size() > 0) {
    if (!writeTextFile((dir / "trajectory.csv").string(), trajectoryCsv(*problem.system, r.trajectory, opt.csv_names), error) ||
        !writeTextFile((dir / "trajectory.json").string(), trajectoryJson(problem, r, info).dump(1), error)) {
      err << "duet: " << error << "\n";
      return kExitBadInput;
    }
    out << "wrote:         " << (dir / "trajectory.csv").string() << ", " << (dir / "trajectory.json").string() << "\n";
    if (opt.ros2 && r.status != PipelineStatus::kVerified) {
      err << "duet: --format ros2: no ROS 2 files for a trajectory that is not verified\n";
    } else if (opt.ros2) {
      const WaypointSelection points = selectWaypoints(*problem.system, r.trajectory, opt.waypoint_rate);
      for (Arm a : {Arm::kLeft, Arm::kRight}) {
        const std::string file = (dir / ("trajectory_" + std::string(to_string(a)) + ".ros2.yaml")).string();
        if (!writeTextFile(file, ros2JointTrajectory(problem, r, info, a, points), error)) {
          err << "duet: " << error << "\n";
          return kExitBadInput;
        }
        out << "ros2:          " << file << "\n";
      }
      if (points.samples.size() < static_cast<std::size_t>(r.trajectory.size())) {
        std::ostringstream os;
        os.precision(3);
        os << "waypoints:     " << points.samples.size() << " of " << r.trajectory.size()
           << " samples; their quintic leaves the verified samples by up to " << points.max_deviation
           << " rad, residual up to " << points.max_residual_position << " m (not verified between them)\n";
        out << os.str();
      }
    }
    if (opt.view) {
      std::ifstream in(opt.viewer_template, std::ios::binary);
      if (opt.viewer_template.empty() || !in) {
        err << "duet: --view: the viewer template is not available ('" << opt.viewer_template
            << "'; build the duet_viewer target)\n";
      } else {
        std::stringstream ss;
        ss << in.rdbuf();
        const std::string page = fillViewerTemplate(ss.str(), viewerData(problem, r, info));
        if (page.empty()) {
          err << "duet: the viewer template has no data placeholder\n";
        } else if (!writeTextFile((dir / "trajectory.html").string(), page, error)) {
          err << "duet: " << error << "\n";
        } else {
          out << "viewer:        " << (dir / "trajectory.html").string() << "\n";
        }
      }
    }
  }
  return r.status == PipelineStatus::kVerified ? kExitOk : kExitFailure;
}

}  // namespace duet::cli
