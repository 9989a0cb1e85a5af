#include "duet/engine/planner.hpp"
#include "duet/engine/components.hpp"
#include "duet/engine/route_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/sampling.hpp"

namespace duet {

const char* to_string(SamplerMode m) { return m == SamplerMode::kJoint ? "joint" : "cartesian"; }

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kTimeout: return "timeout";
    case PlanStatus::kCancelled: return "cancelled";
    case PlanStatus::kIterationLimit: return "iteration limit";
    case PlanStatus::kNodeLimit: return "node limit";
    case PlanStatus::kInvalidStart: return "invalid start";
    case PlanStatus::kInvalidGoal: return "invalid goal";
    case PlanStatus::kNoStartPreimage: return "no valid start preimage";
    case PlanStatus::kNoGoalPreimage: return "no valid goal preimage";
    case PlanStatus::kInvalidInput: return "invalid input";
    case PlanStatus::kDisconnected: return "start and goal disconnected";
  }
  return "?";
}

double OrientationConstraint::violation(const Eigen::Matrix3d& R) const {
  if (!enabled) return 0.0;
  if (!free_yaw) return so3Log(R_WT.transpose() * R).norm();
  // Free yaw: the constrained direction is R_WT^T z_W in the tool frame; compare it with R^T z_W, and the
  // remaining rotation must be about world z.
  const Eigen::Vector3d a = R_WT.transpose().col(2);
  const Eigen::Vector3d b = R.transpose().col(2);
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

namespace {
using Clock = std::chrono::steady_clock;
// Longer limits are cut to this (s) so the deadline cannot overflow the clock's integer ticks.
constexpr double kMaxTimeLimit = 1e9;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }


bool distinctFromAll(const BimanualSystem& sys, const std::vector<VectorX>& set, const VectorX& q, double tol) {
  for (const auto& s : set)
    if (detail::wrappedMaxAbs(sys, s, q) < tol) return false;
  return true;
}

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// Why a given start/goal configuration is not valid, naming the entry ("left[2] (left/elbow_joint)") and its
// value; "" when it is valid. Not a hot path.
std::string configurationProblem(const BimanualSystem& sys, const Endpoint& e, StateStatus st, const VectorX& q,
                                 SystemWorkspace& ws) {
  const auto entry = [&](Arm a, int i) {
    return std::string(to_string(a)) + "[" + std::to_string(i) + "] (" + to_string(a) + "/" +
           sys.setup().arm(a).model->joints()[static_cast<std::size_t>(i)].name + ")";
  };
  for (Arm a : {Arm::kLeft, Arm::kRight}) {
    const VectorX& qa = a == Arm::kLeft ? e.q_left : e.q_right;
    const RobotModel& m = *sys.setup().arm(a).model;
    for (int i = 0; i < qa.size(); ++i) {
      if (!std::isfinite(qa[i])) return entry(a, i) + " = " + num(qa[i]) + " is not a finite number";
      if (st == StateStatus::kJointLimits && (qa[i] < m.lowerLimits()[i] || qa[i] > m.upperLimits()[i]))
        return entry(a, i) + " = " + num(qa[i]) + " is outside its limits [" + num(m.lowerLimits()[i]) + ", " +
               num(m.upperLimits()[i]) + "]";
    }
  }
  if (st == StateStatus::kConstraint) {
    const ConstraintResidual r = sys.residual(q);
    return "configuration violates the relative-pose constraint (residual " + num(r.position_error) + " m, " +
           num(r.rotation_error) + " rad)";
  }
  if (st == StateStatus::kSingular)
    return "configuration is within the follower's singularity margin (smallest singular value " +
           num(sys.followerSigmaMin(q.tail(sys.followerDof()), ws)) + " < " + num(sys.settings().singularity_margin) + ")";
  if (st == StateStatus::kCollision) {
    CollisionReport report;
    sys.toLeftRight(q, ws.q_left, ws.q_right);
    sys.world().check(ws.q_left, ws.q_right, ws.collision, report);
    std::string m = "configuration is in collision";
    if (!report.pairs.empty()) m += ": " + report.pairs.front().first + " vs " + report.pairs.front().second;
    return m;
  }
  return std::string("configuration is ") + to_string(st);
}

// Why settings cannot be planned with ("" when they can): every number finite and in range.
std::string settingsProblem(const PlannerSettings& s) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  const auto nonNegative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  const InterpolationSettings& i = s.interpolation;
  if (!positive(s.time_limit)) return "time_limit = " + num(s.time_limit) + " s must be finite and > 0";
  if (!positive(s.range)) return "range = " + num(s.range) + " must be finite and > 0";
  if (!positive(s.cartesian_range)) return "cartesian_range = " + num(s.cartesian_range) + " must be finite and > 0";
  if (!(s.goal_bias >= 0.0 && s.goal_bias <= 1.0)) return "goal_bias = " + num(s.goal_bias) + " must be in [0, 1]";
  if (s.max_preimages < 1) return "max_preimages = " + std::to_string(s.max_preimages) + " must be >= 1";
  if (!nonNegative(s.preimage_distinct)) return "preimage_distinct = " + num(s.preimage_distinct) + " must be finite and >= 0";
  if (!positive(i.joint_step) || !positive(i.cartesian_step) || !positive(i.cartesian_rotation_step))
    return "interpolation steps (" + num(i.joint_step) + ", " + num(i.cartesian_step) + ", " +
           num(i.cartesian_rotation_step) + ") must be finite and > 0";
  if (!nonNegative(i.jump_ratio) || !nonNegative(i.jump_floor) || !nonNegative(i.reach_tolerance))
    return "interpolation jump_ratio, jump_floor and reach_tolerance must be finite and >= 0";
  if (s.orientation.enabled) {
    if (s.sampler != SamplerMode::kCartesian) return "an absolute orientation constraint needs the cartesian sampler";
    const Eigen::Matrix3d& R = s.orientation.R_WT;
    if (!R.allFinite() || !(R.transpose() * R).isIdentity(1e-9) || !(R.determinant() > 0.0))
      return "orientation.R_WT is not a finite rotation matrix";
    if (!nonNegative(s.orientation.tolerance)) return "orientation.tolerance = " + num(s.orientation.tolerance) + " must be finite and >= 0";
  }
  return "";
}
}  // namespace

std::vector<int> representativeJoints(const BimanualSystem& sys) {
  std::vector<int> out;
  const RobotModel* arms[2] = {&sys.leaderModel(), &sys.followerModel()};
  int offset = 0;
  for (const RobotModel* m : arms) {
    const auto& joints = m->joints();
    for (int i = m->dof() - 1; i >= 0; --i) {
      const JointInfo& j = joints[static_cast<std::size_t>(i)];
      if (j.type == JointType::kRevolute && j.upper - j.lower > 2.0 * M_PI + 1e-9) {
        out.push_back(offset + i);
        break;
      }
    }
    offset += m->dof();
  }
  return out;
}

void addJointRepresentatives(const BimanualSystem& sys, const std::vector<int>& joints, std::vector<VectorX>& states) {
  if (joints.empty() || joints.size() > 8) return;
  const std::size_t n = states.size();
  const unsigned subsets = 1U << joints.size();
  for (std::size_t k = 0; k < n; ++k) {
    for (unsigned mask = 1; mask < subsets; ++mask) {
      VectorX q = states[k];
      bool inside = true;
      for (std::size_t b = 0; b < joints.size() && inside; ++b) {
        if ((mask & (1U << b)) == 0) continue;
        const int i = joints[b];
        q[i] += q[i] > 0.0 ? -2.0 * M_PI : 2.0 * M_PI;
        inside = q[i] >= sys.lower()[i] && q[i] <= sys.upper()[i];
      }
      if (inside) states.push_back(q);
    }
  }
}

void alignJointRepresentatives(const BimanualSystem& sys, const VectorX& reference, std::vector<VectorX>& states) {
  std::vector<VectorX> aligned;
  for (const VectorX& x : states) {
    VectorX q = x;
    for (int i = 0; i < sys.dof(); ++i) {
      const double lo = sys.lower()[i], hi = sys.upper()[i];
      if (sys.wraps(i) || !(hi - lo > 2.0 * M_PI + 1e-9) || !std::isfinite(hi - lo)) continue;
      // The representatives within the limits: x + 2 pi k for k from the lowest to the highest that fit.
      const double k_lo = std::ceil((lo - q[i]) / (2.0 * M_PI)), k_hi = std::floor((hi - q[i]) / (2.0 * M_PI));
      const double k = std::clamp(std::round((reference[i] - q[i]) / (2.0 * M_PI)), k_lo, k_hi);
      q[i] += 2.0 * M_PI * k;
    }
    if (q != x && std::find(aligned.begin(), aligned.end(), q) == aligned.end() &&
        std::find(states.begin(), states.end(), q) == states.end())
      aligned.push_back(q);
  }
  states.insert(states.begin(), aligned.begin(), aligned.end());
}

EndpointSet makeEndpointSet(const BimanualSystem& sys, const Endpoint& e, const PlannerSettings& s, SystemWorkspace& ws) {
  EndpointSet out;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  if (e.kind == Endpoint::Kind::kConfiguration) {
    const int n_left = sys.setup().arm(Arm::kLeft).model->dof();
    const int n_right = sys.setup().arm(Arm::kRight).model->dof();
    if (e.q_left.size() != n_left || e.q_right.size() != n_right) {
      out.failure = StateStatus::kInvalidInput;
      out.malformed = true;
      out.message = "configuration sizes " + std::to_string(e.q_left.size()) + "/" + std::to_string(e.q_right.size()) +
                    ", expected " + std::to_string(n_left) + "/" + std::to_string(n_right);
      return out;
    }
    const VectorX q = sys.fromLeftRight(e.q_left, e.q_right);
    out.failure = sys.checkExternal(q, ws);
    if (out.failure != StateStatus::kValid) {
      out.message = configurationProblem(sys, e, out.failure, q, ws);
      return out;
    }
    if (s.sampler == SamplerMode::kCartesian && s.orientation.enabled) {
      const double v = s.orientation.violation(sys.leaderToolPose(q.head(nL)).linear());
      if (v > s.orientation.tolerance) {
        out.failure = StateStatus::kInvalidInput;
        out.malformed = true;
        out.message = "configuration violates the absolute orientation constraint by " + std::to_string(v) + " rad";
        return out;
      }
    }
    out.states.push_back(q);
    return out;
  }
  // A pose: leader preimages x follower branches.
  if (!e.X_WT.matrix().allFinite() || !isValidTarget(e.X_WT)) {
    out.failure = StateStatus::kInvalidInput;
    out.malformed = true;
    out.message = "pose is not a finite rigid transform";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        if (!std::isfinite(e.X_WT.matrix()(r, c))) {
          out.message += " (entry (" + std::to_string(r) + ", " + std::to_string(c) + ") = " + num(e.X_WT.matrix()(r, c)) + ")";
          return out;
        }
    return out;
  }
  if (s.sampler == SamplerMode::kCartesian && s.orientation.enabled) {
    const double v = s.orientation.violation(e.X_WT.linear());
    if (v > s.orientation.tolerance) {
      out.failure = StateStatus::kInvalidInput;
      out.malformed = true;
      out.message = "pose violates the absolute orientation constraint by " + std::to_string(v) + " rad";
      return out;
    }
  }
  IkSolutions leader_solutions, follower_solutions;
  if (sys.leaderIk().solveAll(sys.leaderTipTarget(e.X_WT), ws.ik, leader_solutions) != IkStatus::kSolved) {
    out.failure = StateStatus::kIkFailed;
    const Eigen::Vector3d p = e.X_WT.translation();
    out.message = std::string("the leader (") + to_string(sys.leader()) + " arm) cannot reach the pose at xyz (" +
                  num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + ")";
    return out;
  }
  VectorX q(nL + nF);
  int counts[9] = {};
  for (int i = 0; i < leader_solutions.size && static_cast<int>(out.states.size()) < s.max_preimages; ++i) {
    const VectorX& qL = leader_solutions.q[static_cast<std::size_t>(i)];
    if (sys.followerIk().solveAll(sys.followerTipTarget(qL), ws.ik, follower_solutions) != IkStatus::kSolved) {
      ++counts[static_cast<int>(StateStatus::kIkFailed)];
      continue;
    }
    for (int j = 0; j < follower_solutions.size && static_cast<int>(out.states.size()) < s.max_preimages; ++j) {
      q << qL, follower_solutions.q[static_cast<std::size_t>(j)];
      const StateStatus st = sys.check(q, ws);
      if (st != StateStatus::kValid) {
        ++counts[static_cast<int>(st)];
        continue;
      }
      if (distinctFromAll(sys, out.states, q, s.preimage_distinct)) out.states.push_back(q);
    }
  }
  if (s.joint_representatives) addJointRepresentatives(sys, representativeJoints(sys), out.states);
  if (out.states.empty()) {
    out.failure = StateStatus::kIkFailed;
    out.message = std::to_string(leader_solutions.size) + " leader preimages, none valid (follower IK failed " +
                  std::to_string(counts[static_cast<int>(StateStatus::kIkFailed)]) + ", limits " +
                  std::to_string(counts[static_cast<int>(StateStatus::kJointLimits)]) + ", singular " +
                  std::to_string(counts[static_cast<int>(StateStatus::kSingular)]) + ", collision " +
                  std::to_string(counts[static_cast<int>(StateStatus::kCollision)]) + ")";
  }
  return out;
}

std::int32_t RrtConnectPlanner::Tree::add(const VectorX& q, std::int32_t par) {
  states.push_back(q);
  parent.push_back(par);
  root.push_back(par < 0 ? static_cast<std::int32_t>(states.size() - 1) : root[static_cast<std::size_t>(par)]);
  kd.insert(q);
  return static_cast<std::int32_t>(states.size() - 1);
}

RrtConnectPlanner::RrtConnectPlanner(std::shared_ptr<const BimanualSystem> system, PlannerSettings settings)
    : sys_(std::move(system)),
      swapped_(makeRoleSwapped(*sys_)),
      settings_(settings),
      rng_(settings.seed),
      ws_(sys_->world(), settings.seed),
      trees_{Tree(sys_->metric()), Tree(sys_->metric())} {}

PlanResult RrtConnectPlanner::plan(const Endpoint& start, const Endpoint& goal) {
  PlanResult r;
  const auto t0 = Clock::now();
  if (const std::string bad = settingsProblem(settings_); !bad.empty()) {
    r.status = PlanStatus::kInvalidInput;
    r.message = "settings: " + bad;
    return r;
  }
  ws_.ik = IkWorkspace(settings_.seed);
  const EndpointSet s = makeEndpointSet(*sys_, start, settings_, ws_);
  const EndpointSet g = makeEndpointSet(*sys_, goal, settings_, ws_);
  r.stats.time_endpoints = seconds(t0, Clock::now());
  const auto failed = [&](const EndpointSet& set, const Endpoint& e, bool is_start) {
    r.status = set.malformed                          ? PlanStatus::kInvalidInput
               : e.kind == Endpoint::Kind::kPose      ? (is_start ? PlanStatus::kNoStartPreimage : PlanStatus::kNoGoalPreimage)
                                                      : (is_start ? PlanStatus::kInvalidStart : PlanStatus::kInvalidGoal);
    r.message = std::string(is_start ? "start: " : "goal: ") + set.message;
    r.stats.time_total = r.stats.time_endpoints;
    return r;
  };
  if (s.states.empty()) return failed(s, start, true);
  if (g.states.empty()) return failed(g, goal, false);
  std::vector<VectorX> starts = s.states, goals = g.states;
  const bool start_pose = start.kind == Endpoint::Kind::kPose, goal_pose = goal.kind == Endpoint::Kind::kPose;
  if (settings_.joint_representatives && !start_pose && goal_pose) alignJointRepresentatives(*sys_, starts.front(), goals);
  if (settings_.joint_representatives && start_pose && !goal_pose) alignJointRepresentatives(*sys_, goals.front(), starts);
  std::size_t dropped_starts = 0, dropped_goals = 0;
  if (settings_.component_check) {
    const LiftClass lift(*sys_);
    if (lift.defined()) {
      // Classes relative to the first start state: +1 or -1 each.
      std::vector<int> cs, cg;
      for (const VectorX& q : starts) cs.push_back(lift.compare(starts.front(), q));
      for (const VectorX& q : goals) cg.push_back(lift.compare(starts.front(), q));
      const auto has = [](const std::vector<int>& v, int c) { return std::find(v.begin(), v.end(), c) != v.end(); };
      const auto keep = [&](std::vector<VectorX>& set, const std::vector<int>& cls, const std::vector<int>& other) {
        std::vector<VectorX> kept;
        for (std::size_t k = 0; k < set.size(); ++k)
          if (has(other, cls[k])) kept.push_back(std::move(set[k]));
        const std::size_t dropped = set.size() - kept.size();
        set = std::move(kept);
        return dropped;
      };
      const std::vector<VectorX> goals_before = goals;
      dropped_starts = keep(starts, cs, cg);
      dropped_goals = keep(goals, cg, cs);
      if (starts.empty()) {
        r.status = PlanStatus::kDisconnected;
        if (!start_pose && !goal_pose)
          r.message = "the goal configuration is not in the start configuration's connected component: " +
                      lift.explain(goals_before.front());
        else
          r.message = std::string("no ") + (start_pose ? "start preimage" : "start") + " and " +
                      (goal_pose ? "goal preimage (of " + std::to_string(goals_before.size()) + ")" : "goal") +
                      " lie in one connected component: " + LiftClass::kReason;
        r.stats.start_roots_dropped = s.states.size();
        r.stats.goal_roots_dropped = goals_before.size();
        r.stats.time_endpoints = seconds(t0, Clock::now());
        r.stats.time_total = r.stats.time_endpoints;
        return r;
      }
    }
  }
  const double t_endpoints = seconds(t0, Clock::now());
  PlanResult p = plan(starts, goals);
  p.stats.start_roots_dropped = dropped_starts;
  p.stats.goal_roots_dropped = dropped_goals;
  p.stats.time_endpoints = t_endpoints;
  p.stats.time_total += t_endpoints;
  return p;
}

bool RrtConnectPlanner::sample(VectorX& q, PlanResult& r) {
  const BimanualSystem& sys = *sys_;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  const RobotModel& L = sys.leaderModel();
  ++r.stats.samples;
  VectorX qL(nL), qF(nF);
  if (settings_.sampler == SamplerMode::kJoint) {
    qL = randomConfiguration(L, rng_);
    if (!sys.inReachabilityBox(qL)) {
      ++r.stats.box_rejections;
      ++r.stats.sample_failures;
      return false;
    }
  } else {
    const Eigen::AlignedBox3d& box = settings_.cartesian_box.isEmpty() ? sys.reachabilityBox() : settings_.cartesian_box;
    if (box.isEmpty()) {
      ++r.stats.sample_failures;
      return false;
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 3; ++k) X.translation()[k] = std::uniform_real_distribution<double>(box.min()[k], box.max()[k])(rng_);
    if (settings_.orientation.enabled) {
      X.linear() = settings_.orientation.R_WT;
      if (settings_.orientation.free_yaw) {
        const double yaw = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng_);
        X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * X.linear();
      }
    } else {
      Eigen::Quaterniond quat(std::normal_distribution<double>()(rng_), std::normal_distribution<double>()(rng_),
                              std::normal_distribution<double>()(rng_), std::normal_distribution<double>()(rng_));
      X.linear() = quat.normalized().toRotationMatrix();
    }
    const VectorX seedL = randomConfiguration(L, rng_);
    ++r.stats.interpolation.ik_calls;
    if (sys.leaderCorrector().solve(sys.leaderTipTarget(X), seedL, ws_.ik, qL) != IkStatus::kSolved) {
      ++r.stats.interpolation.ik_failures;
      ++r.stats.sample_failures;
      return false;
    }
  }
  ++r.stats.interpolation.ik_calls;
  if (sys.liftRandom(qL, rng_, ws_, qF) != IkStatus::kSolved) {
    ++r.stats.interpolation.ik_failures;
    ++r.stats.sample_failures;
    if (!settings_.unlifted_samples) return false;
    // Keep the sample as a direction: a uniform follower part. The extension toward it stays on the
    // manifold (every step is corrected by IK) and stops where the constraint becomes infeasible.
    qF = randomConfiguration(sys.followerModel(), rng_);
  }
  q.resize(nL + nF);
  q << qL, qF;
  return true;
}

RrtConnectPlanner::Grow RrtConnectPlanner::grow(Tree& t, const VectorX& target, bool connect, PlanResult& r,
                                                std::int32_t& last) {
  const BimanualSystem& sys = *sys_;
  const auto tn = Clock::now();
  const Neighbor nb = t.kd.nearest(target);
  ++r.stats.nn_queries;
  const auto te = Clock::now();
  r.stats.time_nn += seconds(tn, te);
  std::int32_t parent = static_cast<std::int32_t>(nb.index);
  const VectorX from = t.states[static_cast<std::size_t>(parent)];
  double fraction = 1.0;
  const int nL = sys.leaderDof();
  if (!connect) {
    if (settings_.sampler == SamplerMode::kJoint) {
      VectorX d;
      detail::leaderDelta(sys, from.head(nL), target.head(nL), d);
      const double dist = d.norm();
      if (dist > settings_.range) fraction = settings_.range / dist;
    } else {
      const double dist = (sys.leaderToolPose(from.head(nL)).translation() - sys.leaderToolPose(target.head(nL)).translation()).norm();
      if (dist > settings_.cartesian_range) fraction = settings_.cartesian_range / dist;
    }
  }
  InterpolationSettings is = settings_.interpolation;
  is.mode = settings_.sampler == SamplerMode::kJoint ? PredictorMode::kJoint : PredictorMode::kCartesian;
  last = -1;
  const EdgeOutcome e = interpolateDual(sys, settings_.dual_chart ? swapped_.get() : nullptr, from, target, fraction, is,
                                        ws_, r.stats.interpolation, [&](const VectorX& q) {
                                          parent = t.add(q, parent);
                                          last = parent;
                                        });
  const double dt = seconds(te, Clock::now());
  (connect ? r.stats.time_connect : r.stats.time_extend) += dt;
  if (e.steps_valid == 0) return Grow::kTrapped;
  return e.reached ? Grow::kReached : Grow::kAdvanced;
}

void RrtConnectPlanner::extractPath(const Tree& a, std::int32_t ia, const Tree& b, std::int32_t ib, bool a_is_start,
                                    PlanResult& r) const {
  std::vector<VectorX> pa, pb;
  for (std::int32_t i = ia; i >= 0; i = a.parent[static_cast<std::size_t>(i)]) pa.push_back(a.states[static_cast<std::size_t>(i)]);
  for (std::int32_t i = ib; i >= 0; i = b.parent[static_cast<std::size_t>(i)]) pb.push_back(b.states[static_cast<std::size_t>(i)]);
  std::reverse(pa.begin(), pa.end());  // root_a ... ia
  // pb: ib ... root_b; ib equals ia's state within the reach tolerance: drop it
  r.path = pa;
  r.path.insert(r.path.end(), pb.begin() + 1, pb.end());
  if (!a_is_start) std::reverse(r.path.begin(), r.path.end());
  unwrapPath(*sys_, r.path);
}

void unwrapPath(const BimanualSystem& sys, std::vector<VectorX>& path) {
  for (std::size_t k = 1; k < path.size(); ++k)
    for (int i = 0; i < sys.dof(); ++i)
      if (sys.wraps(i)) path[k][i] = path[k - 1][i] + wrapAngle(path[k][i] - path[k - 1][i]);
}

PlanResult RrtConnectPlanner::plan(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals) {
  PlanResult r;
  const auto t0 = Clock::now();
  rng_.seed(settings_.seed);
  ws_.ik = IkWorkspace(settings_.seed);
  const BimanualSystem& sys = *sys_;
  auto finish = [&](PlanStatus st) -> PlanResult {
    r.status = st;
    r.stats.start_tree = trees_[0].states.size();
    r.stats.goal_tree = trees_[1].states.size();
    r.stats.time_total = seconds(t0, Clock::now());
    return std::move(r);
  };
  if (starts.empty() || goals.empty()) {
    r.message = "empty start or goal set";
    return finish(PlanStatus::kInvalidInput);
  }
  if (const std::string bad = settingsProblem(settings_); !bad.empty()) {
    r.message = "settings: " + bad;
    return finish(PlanStatus::kInvalidInput);
  }
  for (auto& t : trees_) {
    t.clear();
    t.states.reserve(settings_.reserve_nodes);
    t.parent.reserve(settings_.reserve_nodes);
    t.root.reserve(settings_.reserve_nodes);
    t.kd.reserve(settings_.reserve_nodes);
  }
  for (const auto& q : starts) trees_[0].add(q, -1);
  for (const auto& q : goals) trees_[1].add(q, -1);
  r.stats.start_roots = starts.size();
  r.stats.goal_roots = goals.size();
  // A start that is a goal: the trivial path.
  for (std::size_t i = 0; i < starts.size(); ++i)
    for (std::size_t j = 0; j < goals.size(); ++j)
      if (detail::wrappedMaxAbs(sys, starts[i], goals[j]) <= settings_.interpolation.reach_tolerance) {
        r.path = {starts[i]};
        return finish(PlanStatus::kSolved);
      }
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(std::min(settings_.time_limit, kMaxTimeLimit)));
  Tree* A = &trees_[0];
  Tree* B = &trees_[1];
  bool a_is_start = true;
  VectorX q_rand;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  while (true) {
    if (settings_.cancel && settings_.cancel->load(std::memory_order_relaxed)) return finish(PlanStatus::kCancelled);
    if (Clock::now() >= deadline) return finish(PlanStatus::kTimeout);
    if (r.stats.iterations >= settings_.max_iterations) return finish(PlanStatus::kIterationLimit);
    if (A->states.size() + B->states.size() >= settings_.max_nodes) return finish(PlanStatus::kNodeLimit);
    ++r.stats.iterations;
    if (settings_.balance_trees && A->states.size() > B->states.size()) {
      std::swap(A, B);
      a_is_start = !a_is_start;
    }
    const auto ts = Clock::now();
    bool have_sample;
    if (unit(rng_) < settings_.goal_bias) {
      // a root of the other tree
      const std::size_t roots = a_is_start ? goals.size() : starts.size();
      q_rand = B->states[static_cast<std::size_t>(rng_() % roots)];
      have_sample = true;
    } else {
      have_sample = sample(q_rand, r);
    }
    r.stats.time_sampling += seconds(ts, Clock::now());
    if (have_sample) {
      std::int32_t a_last = -1;
      const Grow ga = grow(*A, q_rand, false, r, a_last);
      if (ga != Grow::kTrapped) {
        const VectorX target = A->states[static_cast<std::size_t>(a_last)];
        std::int32_t b_last = -1;
        const Grow gb = grow(*B, target, true, r, b_last);
        if (gb == Grow::kReached) {
          extractPath(*A, a_last, *B, b_last, a_is_start, r);
          return finish(PlanStatus::kSolved);
        }
      }
    }
    std::swap(A, B);
    a_is_start = !a_is_start;
  }
}

double stateDistance(const BimanualSystem& sys, const VectorX& a, const VectorX& b) {
  double s = 0.0;
  for (int i = 0; i < a.size(); ++i) {
    const double x = b[i] - a[i];
    const double d = sys.wraps(i) ? wrapAngle(x) : x;
    s += d * d;
  }
  return std::sqrt(s);
}

double pathLength(const BimanualSystem& sys, const std::vector<VectorX>& path, std::size_t first, std::size_t last) {
  double len = 0.0;
  for (std::size_t k = first + 1; k <= last && k < path.size(); ++k) len += stateDistance(sys, path[k - 1], path[k]);
  return len;
}

double armAngleSpaceLength(const BimanualSystem& sys, const std::vector<VectorX>& path) {
  const CostMeter meter(sys, PathCost::kArmAngle);
  return meter.cost() == PathCost::kArmAngle ? meter.length(path) : -1.0;
}

double pathLength(const BimanualSystem& sys, const std::vector<VectorX>& path) {
  return path.empty() ? 0.0 : pathLength(sys, path, 0, path.size() - 1);
}

}  // namespace duet
