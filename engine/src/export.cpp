#include "duet/engine/export.hpp"

#include <algorithm>
#include <charconv>
#include <cstdarg>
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

std::vector<std::string> leftRightControllerNames(const BimanualSystem& sys) {
  std::vector<std::string> names;
  for (Arm a : {Arm::kLeft, Arm::kRight})
    for (const std::string& n : sys.setup().arm(a).controller_joint_names) names.push_back(n);
  return names;
}

std::string sharedControllerName(const BimanualSystem& sys) {
  for (const std::string& l : sys.setup().arm(Arm::kLeft).controller_joint_names)
    for (const std::string& r : sys.setup().arm(Arm::kRight).controller_joint_names)
      if (l == r) return l;
  return "";
}

std::string trajectoryCsv(const BimanualSystem& sys, const SampledTrajectory& traj, CsvNames names) {
  const std::vector<int> order = leftRightOrder(sys);
  std::string out = "time";
  for (const std::string& n : names == CsvNames::kUrdf ? leftRightJointNames(sys) : leftRightControllerNames(sys))
    out += "," + n;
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
  j["verify_rate_hz"] = r.verify_rate;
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
  j["controller_joint_names"] = leftRightControllerNames(sys);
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
                {"controller_joint_names", leftRightControllerNames(sys)},
                {"positions", matrixRows(tr.q, order, std::max(1, plot_stride), true)},
                {"velocities", matrixRows(tr.qd, order, std::max(1, plot_stride), true)},
                {"accelerations", matrixRows(tr.qdd, order, std::max(1, plot_stride), true)},
                {"limits", {{"position_lower", lo}, {"position_upper", hi}, {"velocity", vel}, {"acceleration", acc}}},
                {"residual_position", std::move(rp)},
                {"residual_rotation", std::move(rr)}};
  return d;
}

namespace {

/// The quintic on [0, T] with value, slope and curvature p0, v0, a0 at 0 and p1, v1, a1 at T, at s.
double quintic(double p0, double v0, double a0, double p1, double v1, double a1, double T, double s) {
  const double h = p1 - p0, T2 = T * T;
  const double c3 = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T2 * T);
  const double c4 = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T2 * T2);
  const double c5 = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T2 * T2 * T);
  return p0 + s * (v0 + s * (a0 / 2 + s * (c3 + s * (c4 + s * c5))));
}

/// A float as YAML 1.1 and 1.2 readers both take it: the shortest round-trip digits, always with a '.'.
std::string yamlFloat(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string t(buf, res.ptr);
  const std::size_t e = t.find_first_of("eE");
  if (t.find('.') == std::string::npos) t.insert(e == std::string::npos ? t.size() : e, ".0");
  return t;
}

std::string yamlFloats(const Eigen::MatrixXd& M, int row_begin, int rows, int col) {
  std::string out = "[";
  for (int i = 0; i < rows; ++i) {
    if (i > 0) out += ", ";
    out += yamlFloat(M(row_begin + i, col));
  }
  return out + "]";
}

std::string quoted(const std::string& s) { return nlohmann::json(s).dump(); }

/// printf into a std::string of the size the text needs.
[[gnu::format(printf, 1, 2)]] std::string strprintf(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, args);
  va_end(args);
  std::string out(static_cast<std::size_t>(std::max(n, 0)) + 1, '\0');
  std::vsnprintf(out.data(), out.size(), fmt, again);
  va_end(again);
  out.resize(static_cast<std::size_t>(std::max(n, 0)));
  return out;
}

}  // namespace

WaypointSelection selectWaypoints(const BimanualSystem& sys, const SampledTrajectory& traj, double rate) {
  WaypointSelection w;
  w.rate = rate;
  const int n = traj.size();
  if (n == 0) return w;
  const double t0 = traj.time.front(), t1 = traj.time.back();
  if (rate <= 0.0 || n < 3 || rate * (t1 - t0) >= n - 1) {
    for (int k = 0; k < n; ++k) w.samples.push_back(k);
    return w;
  }
  for (long i = 0;; ++i) {
    const double t = t0 + static_cast<double>(i) / rate;
    if (t >= t1) break;
    const auto it = std::lower_bound(traj.time.begin(), traj.time.end(), t);
    int k = static_cast<int>(it - traj.time.begin());
    if (k > 0 && (k == n || t - traj.time[static_cast<std::size_t>(k - 1)] <= traj.time[static_cast<std::size_t>(k)] - t)) --k;
    if (w.samples.empty() || w.samples.back() < k) w.samples.push_back(k);
  }
  if (w.samples.back() != n - 1) w.samples.push_back(n - 1);

  const std::vector<int> order = leftRightOrder(sys);
  std::vector<int> column_of(order.size());  // left/right index of each state row
  for (std::size_t c = 0; c < order.size(); ++c) column_of[static_cast<std::size_t>(order[c])] = static_cast<int>(c);
  VectorX q(sys.dof());
  for (std::size_t p = 0; p + 1 < w.samples.size(); ++p) {
    const int a = w.samples[p], b = w.samples[p + 1];
    const double ta = traj.time[static_cast<std::size_t>(a)], T = traj.time[static_cast<std::size_t>(b)] - ta;
    for (int k = a + 1; k < b; ++k) {
      const double s = traj.time[static_cast<std::size_t>(k)] - ta;
      for (int i = 0; i < sys.dof(); ++i) {
        q[i] = quintic(traj.q(i, a), traj.qd(i, a), traj.qdd(i, a), traj.q(i, b), traj.qd(i, b), traj.qdd(i, b), T, s);
        const double d = std::abs(q[i] - traj.q(i, k));
        if (d > w.max_deviation) {
          w.max_deviation = d;
          w.max_deviation_joint = column_of[static_cast<std::size_t>(i)];
          w.max_deviation_time = traj.time[static_cast<std::size_t>(k)];
        }
      }
      const ConstraintResidual res = sys.residual(q);
      w.max_residual_position = std::max(w.max_residual_position, res.position_error);
      w.max_residual_rotation = std::max(w.max_residual_rotation, res.rotation_error);
    }
  }
  return w;
}

RosDuration rosDuration(double t) {
  double whole = std::floor(t);
  double ns = std::round((t - whole) * 1e9);
  if (ns >= 1e9) {
    whole += 1.0;
    ns -= 1e9;
  }
  return {static_cast<std::int32_t>(whole), static_cast<std::uint32_t>(ns)};
}

std::string ros2JointTrajectory(const Problem& problem, const PipelineResult& r, const ExportInfo& info, Arm arm,
                                const WaypointSelection& points) {
  const BimanualSystem& sys = *problem.system;
  const SampledTrajectory& tr = r.trajectory;
  const ArmSetup& setup_arm = sys.setup().arm(arm);
  const bool leads = sys.leader() == arm;
  const int row_begin = leads ? 0 : sys.leaderDof();
  const int rows = leads ? sys.leaderDof() : sys.followerDof();
  const std::vector<std::string> lr_names = leftRightJointNames(sys);
  std::string out;
  out += "# trajectory_msgs/msg/JointTrajectory written by duet (format duet-ros2-joint-trajectory-1, docs/cli.md)\n";
  out += strprintf("# arm: %s (%s); setup %s, scene %s, constraint %s, seed %llu; status %s\n", to_string(arm),
                leads ? "leader" : "follower", info.setup.c_str(), info.scene.empty() ? "none" : info.scene.c_str(),
                info.constraint.c_str(), static_cast<unsigned long long>(info.seed), to_string(r.status));
  out += "# joint_names: the setup's arms." + std::string(to_string(arm)) +
         ".controller_joint_names (URDF names where it has none), in URDF chain order\n";
  const double rate = tr.size() > 1 ? (tr.size() - 1) / (tr.time.back() - tr.time.front()) : 0.0;
  const double verify_rate = r.verify_rate > 0.0 ? r.verify_rate : rate;  // 0 for a trajectory at rest
  if (points.samples.size() == static_cast<std::size_t>(tr.size())) {
    out += strprintf(
                  "# points: dense, every control sample (%d at %.6g Hz), each one a sample the acceptance verified at %.6g Hz\n"
                  "#   (residual, position limits, finite-difference velocity/acceleration, collision with its between-sample\n"
                  "#   guarantee at that rate); the points' own differences are averages of verified ones, within the limits\n",
                  tr.size(), rate, verify_rate);
  } else {
    const std::string worst =
        points.max_deviation_joint >= 0 ? lr_names[static_cast<std::size_t>(points.max_deviation_joint)] : "none";
    out += strprintf(
                  "# points: sparse, %zu of the %d control samples (%.6g Hz; verified at %.6g Hz), the nearest to every 1/%.6g s\n"
                  "#   and the last; each point is a verified sample, bit for bit. Between points only the verified samples hold.\n"
                  "#   The quintic through the points' positions, velocities and accelerations (what joint_trajectory_controller\n"
                  "#   interpolates) differs from the verified samples by up to %.3g (rad or m; %s at t = %.6g s), with a\n"
                  "#   constraint residual up to %.3g m, %.3g rad; its limits and collisions are not checked.\n",
                  points.samples.size(), tr.size(), rate, verify_rate, points.rate, points.max_deviation, worst.c_str(),
                  points.max_deviation_time, points.max_residual_position, points.max_residual_rotation);
  }
  out += "{\"header\": {\"stamp\": {\"sec\": 0, \"nanosec\": 0}, \"frame_id\": \"\"},\n \"joint_names\": [";
  for (std::size_t i = 0; i < setup_arm.controller_joint_names.size(); ++i)
    out += (i > 0 ? ", " : "") + quoted(setup_arm.controller_joint_names[i]);
  out += "],\n \"points\": [";
  for (std::size_t p = 0; p < points.samples.size(); ++p) {
    const int k = points.samples[p];
    const RosDuration d = rosDuration(tr.time[static_cast<std::size_t>(k)] - tr.time.front());
    out += p > 0 ? ",\n  " : "\n  ";
    out += "{\"positions\": " + yamlFloats(tr.q, row_begin, rows, k) + ", \"velocities\": " + yamlFloats(tr.qd, row_begin, rows, k) +
           ", \"accelerations\": " + yamlFloats(tr.qdd, row_begin, rows, k) + ", \"effort\": [], \"time_from_start\": {\"sec\": " +
           std::to_string(d.sec) + ", \"nanosec\": " + std::to_string(d.nanosec) + "}}";
  }
  out += "\n ]}\n";
  return out;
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
