#include "duet/engine/export.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace duet {

namespace {

nlohmann::json finiteOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// Rounds to ~7 significant digits (keeps the viewer file small).
double round7(double v) {
  if (!std::isfinite(v) || v == 0.0) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return std::strtod(buf, nullptr);
}

nlohmann::json poseJson(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond qt(X.linear());
  const Eigen::Vector3d p = X.translation();
  return nlohmann::json::array({round7(p.x()), round7(p.y()), round7(p.z()), round7(qt.w()), round7(qt.x()),
                                round7(qt.y()), round7(qt.z())});
}

nlohmann::json matrixRows(const Eigen::MatrixXd& M, const std::vector<int>& order, int stride, bool round) {
  nlohmann::json rows = nlohmann::json::array();
  const int n = static_cast<int>(M.cols());
  for (int k = 0; k < n; k += stride) {
    nlohmann::json row = nlohmann::json::array();
    for (int i : order) row.push_back(round ? round7(M(i, k)) : M(i, k));
    rows.push_back(std::move(row));
    if (k + stride >= n && k != n - 1) k = n - 1 - stride;  // always include the last sample
  }
  return rows;
}

std::vector<int> strideIndices(int n, int stride) {
  std::vector<int> idx;
  for (int k = 0; k < n; k += stride) {
    idx.push_back(k);
    if (k + stride >= n && k != n - 1) k = n - 1 - stride;
  }
  return idx;
}

nlohmann::json statsJson(const PlannerStats& s) {
  return {{"iterations", s.iterations},
          {"samples", s.samples},
          {"sample_failures", s.sample_failures},
          {"box_rejections", s.box_rejections},
          {"start_tree", s.start_tree},
          {"goal_tree", s.goal_tree},
          {"start_roots", s.start_roots},
          {"goal_roots", s.goal_roots},
          {"nn_queries", s.nn_queries},
          {"interpolation_steps", s.interpolation.steps},
          {"ik_calls", s.interpolation.ik_calls},
          {"ik_evaluations", s.interpolation.ik_evaluations},
          {"collision_checks", s.interpolation.collision_checks},
          {"time_total_s", s.time_total},
          {"time_sampling_s", s.time_sampling},
          {"time_nn_s", s.time_nn},
          {"time_extend_s", s.time_extend},
          {"time_connect_s", s.time_connect},
          {"time_endpoints_s", s.time_endpoints}};
}

nlohmann::json timesJson(const PipelineTimes& t) {
  return {{"plan", t.plan},     {"route", t.route},       {"simplify", t.simplify}, {"correct", t.correct}, {"refine", t.refine}, {"retime", t.retime},
          {"sample", t.sample}, {"verify", t.verify},     {"total", t.total}};
}

}  // namespace

std::vector<int> leftRightOrder(const BimanualSystem& sys) {
  std::vector<int> order;
  const int nl = sys.leaderDof(), nf = sys.followerDof();
  if (sys.leader() == Arm::kLeft) {
    for (int i = 0; i < nl + nf; ++i) order.push_back(i);
  } else {
    for (int i = 0; i < nf; ++i) order.push_back(nl + i);
    for (int i = 0; i < nl; ++i) order.push_back(i);
  }
  return order;
}

std::vector<std::string> leftRightJointNames(const BimanualSystem& sys) {
  std::vector<std::string> names;
  for (int i : leftRightOrder(sys)) names.push_back(sys.jointName(i));
  return names;
}

std::string trajectoryCsv(const BimanualSystem& sys, const SampledTrajectory& traj) {
  const std::vector<int> order = leftRightOrder(sys);
  std::string out = "time";
  for (const std::string& n : leftRightJointNames(sys)) out += "," + n;
  out += "\n";
  char buf[40];
  for (int k = 0; k < traj.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.17g", traj.time[static_cast<std::size_t>(k)]);
    out += buf;
    for (int i : order) {
      std::snprintf(buf, sizeof buf, ",%.17g", traj.q(i, k));
      out += buf;
    }
    out += "\n";
  }
  return out;
}

nlohmann::json trajectoryJson(const Problem& problem, const PipelineResult& r, const ExportInfo& info) {
  const BimanualSystem& sys = *problem.system;
  const std::vector<int> order = leftRightOrder(sys);
  nlohmann::json j;
  j["format"] = "duet-trajectory-1";
  j["setup"] = info.setup;
  j["scene"] = info.scene;
  j["constraint"] = info.constraint;
  j["query"] = info.query;
  j["seed"] = info.seed;
  j["leader"] = to_string(sys.leader());
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["plan_status"] = to_string(r.plan.status);
  j["duration_s"] = r.duration;
  j["raw_path_length"] = r.raw_length;
  j["path_length"] = r.length;
  j["max_residual_position_m"] = r.max_residual_position;
  j["max_residual_rotation_rad"] = r.max_residual_rotation;
  j["max_velocity_ratio"] = r.max_velocity_ratio;
  j["max_acceleration_ratio"] = r.max_acceleration_ratio;
  j["discontinuities_found"] = r.discontinuities_found;
  j["discontinuities_fixed"] = r.discontinuities_fixed;
  j["shortcuts"] = r.shortcuts;
  j["route_search"] = {{"status", to_string(r.route.status)},
                       {"cost", to_string(r.route.cost)},
                       {"padded", r.route_padded},
                       {"initial_cost", r.route.initial_cost},
                       {"cost_found", r.route.cost_found},
                       {"samples", r.route.samples},
                       {"edge_checks", r.route.edge_checks},
                       {"deformations", r.route.deform_moves},
                       {"rounds", r.route.rounds}};
  j["replans"] = r.replans;
  j["failed_attempts"] = r.failed_attempts;
  j["densify_retries"] = r.densify_retries;
  j["blocked_steps"] = r.blocked_steps;
  j["repairs"] = r.repairs;
  j["repairs_padded"] = r.repairs_padded;
  j["planner_stats"] = statsJson(r.plan.stats);
  j["times_s"] = timesJson(r.times);
  j["joint_names"] = leftRightJointNames(sys);
  j["time"] = r.trajectory.time;
  j["positions"] = matrixRows(r.trajectory.q, order, 1, false);
  j["velocities"] = matrixRows(r.trajectory.qd, order, 1, false);
  j["accelerations"] = matrixRows(r.trajectory.qdd, order, 1, false);
  return j;
}

nlohmann::json viewerData(const Problem& problem, const PipelineResult& r, const ExportInfo& info, double frame_rate,
                          int plot_stride) {
  const BimanualSystem& sys = *problem.system;
  const CollisionWorld& world = *problem.world;
  const BimanualSetup& setup = *problem.setup;
  const SampledTrajectory& tr = r.trajectory;
  const std::vector<int> order = leftRightOrder(sys);
  const int leader = index(sys.leader());
  nlohmann::json d;
  d["summary"] = {{"setup", info.setup},
                  {"scene", info.scene},
                  {"constraint", info.constraint},
                  {"status", to_string(r.status)},
                  {"leader", to_string(sys.leader())},
                  {"seed", info.seed},
                  {"planning_time_s", r.times.plan},
                  {"pipeline_time_s", r.times.total},
                  {"duration_s", r.duration},
                  {"max_residual_position_m", r.max_residual_position},
                  {"max_residual_rotation_rad", r.max_residual_rotation},
                  {"path_length", r.length}};

  // Frame sample indices (~frame_rate Hz, always the last sample).
  std::vector<int> frames;
  if (tr.size() > 0) {
    const double t0 = tr.time.front(), t1 = tr.time.back();
    int k = 0;
    for (int f = 0;; ++f) {
      const double t = t0 + f / frame_rate;
      if (t >= t1) break;
      while (k + 1 < tr.size() && tr.time[static_cast<std::size_t>(k + 1)] <= t) ++k;
      if (frames.empty() || frames.back() != k) frames.push_back(k);
    }
    if (frames.empty() || frames.back() != tr.size() - 1) frames.push_back(tr.size() - 1);
  }

  CollisionContext ctx(world);
  VectorX ql, qr;
  auto setState = [&](int k) {
    sys.toLeftRight(tr.q.col(k), ql, qr);
    world.updatePoses(ql, qr, ctx);
  };
  const int nb = static_cast<int>(world.bodies().size());
  std::vector<std::vector<int>> body_shapes(static_cast<std::size_t>(nb));
  for (int i = 0; i < static_cast<int>(world.shapes().size()); ++i)
    body_shapes[static_cast<std::size_t>(world.shapes()[static_cast<std::size_t>(i)].body)].push_back(i);

  if (tr.size() > 0) setState(0);
  nlohmann::json bodies = nlohmann::json::array();
  std::vector<int> moving;  // body indices that move (first shape is the body frame)
  for (int b = 0; b < nb; ++b) {
    const CollisionBody& body = world.bodies()[static_cast<std::size_t>(b)];
    const auto& sh = body_shapes[static_cast<std::size_t>(b)];
    if (sh.empty()) continue;
    nlohmann::json jb;
    jb["name"] = body.name;
    const bool is_static = body.kind == BodyKind::kObstacle;
    const bool is_leader = body.arm == leader;
    switch (body.kind) {
      case BodyKind::kLink: jb["group"] = is_leader ? "leader" : "follower"; break;
      case BodyKind::kGripper: jb["group"] = is_leader ? "gripper_leader" : "gripper_follower"; break;
      case BodyKind::kObject: jb["group"] = "object"; break;
      case BodyKind::kObstacle: jb["group"] = "scene"; break;
    }
    const Eigen::Isometry3d X_WB =
        is_static || tr.size() == 0 ? Eigen::Isometry3d::Identity() : world.shapePose(ctx, sh.front());
    const Eigen::Isometry3d X_BW = X_WB.inverse();
    nlohmann::json shapes = nlohmann::json::array();
    for (int i : sh) {
      const CollisionShape& s = world.shapes()[static_cast<std::size_t>(i)];
      const Eigen::Isometry3d X_WS = is_static ? s.X_PS : world.shapePose(ctx, i);
      nlohmann::json js;
      switch (s.kind) {
        case CollisionShape::Kind::kSphere: js = {{"type", "sphere"}, {"radius", s.radius}}; break;
        case CollisionShape::Kind::kBox:
          js = {{"type", "box"}, {"size", {2 * s.half_extents.x(), 2 * s.half_extents.y(), 2 * s.half_extents.z()}}};
          break;
        case CollisionShape::Kind::kCylinder:
          js = {{"type", "cylinder"}, {"radius", s.radius}, {"length", 2 * s.half_length}};
          break;
        case CollisionShape::Kind::kHull: {
          nlohmann::json v = nlohmann::json::array(), f = nlohmann::json::array();
          for (int k = 0; k < s.hull_count; ++k) {
            const Eigen::Vector3d& p = world.hullVertices()[static_cast<std::size_t>(s.hull_begin + k)];
            v.push_back(round7(p.x()));
            v.push_back(round7(p.y()));
            v.push_back(round7(p.z()));
          }
          for (int k = 0; k < s.tri_count; ++k) {
            const auto& t = world.hullTriangles()[static_cast<std::size_t>(s.tri_begin + k)];
            f.push_back(t[0]);
            f.push_back(t[1]);
            f.push_back(t[2]);
          }
          js = {{"type", "mesh"}, {"vertices", std::move(v)}, {"faces", std::move(f)}};
          break;
        }
      }
      js["pose"] = poseJson(X_BW * X_WS);
      shapes.push_back(std::move(js));
    }
    jb["shapes"] = std::move(shapes);
    if (is_static) jb["static_pose"] = poseJson(Eigen::Isometry3d::Identity());
    else moving.push_back(b);
    bodies.push_back(std::move(jb));
  }
  d["bodies"] = std::move(bodies);

  // Index of each emitted body (bodies without shapes are skipped).
  std::vector<int> slot(static_cast<std::size_t>(nb), -1);
  int emitted = 0;
  for (int b = 0; b < nb; ++b)
    if (!body_shapes[static_cast<std::size_t>(b)].empty()) slot[static_cast<std::size_t>(b)] = emitted++;

  nlohmann::json ftime = nlohmann::json::array(), fposes = nlohmann::json::array();
  nlohmann::json ee_left = nlohmann::json::array(), ee_right = nlohmann::json::array();
  for (int k : frames) {
    setState(k);
    ftime.push_back(tr.time[static_cast<std::size_t>(k)]);
    nlohmann::json row = nlohmann::json::array();
    for (int e = 0; e < emitted; ++e) row.push_back(nullptr);
    for (int b : moving)
      row[static_cast<std::size_t>(slot[static_cast<std::size_t>(b)])] =
          poseJson(world.shapePose(ctx, body_shapes[static_cast<std::size_t>(b)].front()));
    fposes.push_back(std::move(row));
    const Eigen::Vector3d pl = setup.arm(Arm::kLeft).toolPose(ql).translation();
    const Eigen::Vector3d pr = setup.arm(Arm::kRight).toolPose(qr).translation();
    ee_left.push_back({round7(pl.x()), round7(pl.y()), round7(pl.z())});
    ee_right.push_back({round7(pr.x()), round7(pr.y()), round7(pr.z())});
  }
  d["frames"] = {{"time", std::move(ftime)}, {"poses", std::move(fposes)}};
  d["ee_paths"] = {{"left", std::move(ee_left)}, {"right", std::move(ee_right)}};

  const std::vector<int> idx = strideIndices(tr.size(), std::max(1, plot_stride));
  nlohmann::json ptime = nlohmann::json::array(), rp = nlohmann::json::array(), rr = nlohmann::json::array();
  for (int k : idx) {
    ptime.push_back(tr.time[static_cast<std::size_t>(k)]);
    const ConstraintResidual res = sys.residual(tr.q.col(k));
    rp.push_back(std::max(0.0, res.position_error));
    rr.push_back(std::max(0.0, res.rotation_error));
  }
  nlohmann::json lo = nlohmann::json::array(), hi = nlohmann::json::array(), vel = nlohmann::json::array(),
                 acc = nlohmann::json::array();
  for (int i : order) {
    lo.push_back(finiteOrNull(sys.lower()[i]));
    hi.push_back(finiteOrNull(sys.upper()[i]));
    vel.push_back(finiteOrNull(sys.velocityLimits()[i]));
    acc.push_back(finiteOrNull(sys.accelerationLimits()[i]));
  }
  d["plots"] = {{"time", std::move(ptime)},
                {"joint_names", leftRightJointNames(sys)},
                {"positions", matrixRows(tr.q, order, std::max(1, plot_stride), true)},
                {"velocities", matrixRows(tr.qd, order, std::max(1, plot_stride), true)},
                {"accelerations", matrixRows(tr.qdd, order, std::max(1, plot_stride), true)},
                {"limits", {{"position_lower", lo}, {"position_upper", hi}, {"velocity", vel}, {"acceleration", acc}}},
                {"residual_position", std::move(rp)},
                {"residual_rotation", std::move(rr)}};
  return d;
}

std::string fillViewerTemplate(const std::string& template_text, const nlohmann::json& data) {
  static const std::string kPlaceholder = "/*DUET_VIEWER_DATA*/null";
  const std::size_t at = template_text.find(kPlaceholder);
  if (at == std::string::npos) return {};
  const std::string text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(text.size() + 64);
  for (char c : text) {
    if (c == '<') escaped += "\\u003c";
    else escaped += c;
  }
  std::string out = template_text.substr(0, at);
  out += escaped;
  out += template_text.substr(at + kPlaceholder.size());
  return out;
}

bool writeTextFile(const std::string& path, const std::string& text, std::string& error) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  std::ofstream out(path, std::ios::binary);
  if (!out) {
    error = "cannot write '" + path + "'";
    return false;
  }
  out << text;
  if (!out) {
    error = "write failed for '" + path + "'";
    return false;
  }
  return true;
}

}  // namespace duet
