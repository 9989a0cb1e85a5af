#include "duet/engine/naive_baseline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "duet/kinematics/sampling.hpp"

namespace duet {

const char* to_string(BaselineStatus s) {
  switch (s) {
    case BaselineStatus::kSolved: return "solved";
    case BaselineStatus::kTimeout: return "timeout";
    case BaselineStatus::kCancelled: return "cancelled";
    case BaselineStatus::kIterationLimit: return "iteration limit";
    case BaselineStatus::kNodeLimit: return "node limit";
    case BaselineStatus::kInvalidStart: return "invalid start";
    case BaselineStatus::kInvalidGoal: return "invalid goal";
    case BaselineStatus::kNoStartPreimage: return "no valid start preimage";
    case BaselineStatus::kNoGoalPreimage: return "no valid goal preimage";
    case BaselineStatus::kInvalidInput: return "invalid input";
    case BaselineStatus::kFollowerJump: return "follower jump";
    case BaselineStatus::kFollowerUnreachable: return "follower unreachable";
    case BaselineStatus::kFollowerCollision: return "follower collision";
    case BaselineStatus::kGoalMismatch: return "goal branch mismatch";
  }
  return "?";
}

const char* failureClass(BaselineStatus s) {
  switch (s) {
    case BaselineStatus::kSolved: return "";
    case BaselineStatus::kTimeout:
    case BaselineStatus::kCancelled:
    case BaselineStatus::kIterationLimit:
    case BaselineStatus::kNodeLimit: return "timeout";
    case BaselineStatus::kFollowerJump: return "jump";
    case BaselineStatus::kFollowerUnreachable: return "unreachable";
    case BaselineStatus::kFollowerCollision: return "collision";
    case BaselineStatus::kGoalMismatch: return "branch";
    case BaselineStatus::kInvalidStart:
    case BaselineStatus::kInvalidGoal:
    case BaselineStatus::kNoStartPreimage:
    case BaselineStatus::kNoGoalPreimage:
    case BaselineStatus::kInvalidInput: return "endpoint";
  }
  return "?";
}

namespace {
using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

const BimanualSystem& checked(const std::shared_ptr<const BimanualSystem>& s) {
  if (!s) throw std::invalid_argument("NaiveBaselinePlanner: the system is required");
  return *s;
}

// The leader part of the planner metric: unit weights, the leader's continuous joints wrapped.
WeightedWrappedMetric leaderMetric(const BimanualSystem& sys) {
  const int n = sys.leaderDof();
  const std::uint32_t mask = n >= 32 ? sys.metric().wrapMask()
                                     : (sys.metric().wrapMask() & ((std::uint32_t{1} << static_cast<unsigned>(n)) - 1U));
  return WeightedWrappedMetric(Eigen::VectorXd::Ones(n), mask);
}

// Wrapped leader delta b - a (continuous joints to (-pi, pi]).
void leaderDelta(const BimanualSystem& sys, const VectorX& a, const VectorX& b, VectorX& d) {
  d.resize(a.size());
  for (int i = 0; i < a.size(); ++i) {
    const double x = b[i] - a[i];
    d[i] = sys.wraps(i) ? wrapAngle(x) : x;
  }
}

int stepsFor(const VectorX& d, double joint_step) {
  if (d.size() == 0) return 1;
  return std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / joint_step - 1e-9)));
}

bool sameLeader(const VectorX& a, const VectorX& b, int nL) { return (a.head(nL) - b.head(nL)).cwiseAbs().maxCoeff() == 0.0; }

BaselineStatus endpointFailure(const EndpointSet& set, const Endpoint& e, bool is_start) {
  if (set.malformed) return BaselineStatus::kInvalidInput;
  if (e.kind == Endpoint::Kind::kPose) return is_start ? BaselineStatus::kNoStartPreimage : BaselineStatus::kNoGoalPreimage;
  return is_start ? BaselineStatus::kInvalidStart : BaselineStatus::kInvalidGoal;
}
}  // namespace

std::int32_t NaiveBaselinePlanner::Tree::add(const VectorX& q, std::int32_t par) {
  states.push_back(q);
  parent.push_back(par);
  kd.insert(q);
  return static_cast<std::int32_t>(states.size() - 1);
}

void NaiveBaselinePlanner::Tree::clear() {
  states.clear();
  parent.clear();
  kd.clear();
}

NaiveBaselinePlanner::NaiveBaselinePlanner(std::shared_ptr<const BimanualSystem> system, PlannerSettings settings)
    : sys_(std::move(system)),
      settings_(settings),
      leader_metric_(leaderMetric(checked(sys_))),
      rng_(settings.seed),
      ws_(sys_->world(), settings.seed),
      trees_{Tree(leader_metric_), Tree(leader_metric_)} {
  const CollisionWorld& world = sys_->world();
  const int leader = index(sys_->leader());
  const auto& bodies = world.bodies();
  const auto& pairs = world.candidateBodyPairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const CandidateBodyPair& p = pairs[k];
    const bool a_leader = bodies[p.a].arm == leader;
    const bool keep = (p.cls == PairClass::kScene && a_leader && p.b_static) ||
                      (p.cls == PairClass::kSelf && a_leader && bodies[p.b].arm == leader);
    if (keep) leader_pairs_.push_back(static_cast<std::uint32_t>(k));
  }
  const RobotModel& F = sys_->followerModel();
  follower_fill_ = VectorX::Zero(F.dof());
  for (int i = 0; i < F.dof(); ++i)
    follower_fill_[i] = std::clamp(0.0, F.samplingLower()[i], F.samplingUpper()[i]);
}

bool NaiveBaselinePlanner::leaderValid(const Eigen::Ref<const VectorX>& q_L) {
  if (!sys_->leaderModel().withinLimits(q_L)) return false;
  const CollisionWorld& world = sys_->world();
  if (sys_->leader() == Arm::kLeft) world.updatePoses(q_L, follower_fill_, ws_.collision);
  else world.updatePoses(follower_fill_, q_L, ws_.collision);
  const auto& pairs = world.candidateBodyPairs();
  for (const std::uint32_t k : leader_pairs_)
    if (world.bodyPairCollides(pairs[k], ws_.collision)) return false;
  return true;
}

bool NaiveBaselinePlanner::motionValid(const VectorX& a, const VectorX& b, BaselineResult& r) {
  VectorX d;
  leaderDelta(*sys_, a, b, d);
  const int K = stepsFor(d, settings_.interpolation.joint_step);
  VectorX q(a.size());
  for (int k = 1; k <= K; ++k) {
    q = k == K ? b : VectorX(a + (static_cast<double>(k) / K) * d);
    ++r.stats.leader_checks;
    if (!leaderValid(q)) {
      ++r.stats.leader_collisions;
      return false;
    }
  }
  return true;
}

NaiveBaselinePlanner::Grow NaiveBaselinePlanner::grow(Tree& t, const VectorX& target, bool connect, BaselineResult& r,
                                                      std::int32_t& last) {
  last = -1;
  const Neighbor nb = t.kd.nearest(target);
  ++r.stats.nn_queries;
  std::int32_t node = static_cast<std::int32_t>(nb.index);
  Grow result = Grow::kTrapped;
  VectorX d, next;
  for (;;) {
    const VectorX& from = t.states[static_cast<std::size_t>(node)];
    leaderDelta(*sys_, from, target, d);
    const double dist = d.norm();
    const bool reaches = dist <= settings_.range;
    next = reaches ? VectorX(from + d) : VectorX(from + (settings_.range / dist) * d);
    if (!motionValid(from, next, r)) return result;
    node = t.add(next, node);
    last = node;
    if (reaches) return Grow::kReached;
    result = Grow::kAdvanced;
    if (!connect) return result;
  }
}

BaselineResult NaiveBaselinePlanner::plan(const Endpoint& start, const Endpoint& goal) {
  BaselineResult r;
  const auto t0 = Clock::now();
  if (!(settings_.time_limit > 0.0)) {
    r.message = "time_limit must be > 0";
    return r;
  }
  ws_.ik = IkWorkspace(settings_.seed);
  // The paper's naive method: the IK's principal preimages only (no 2 pi joint representatives).
  PlannerSettings endpoint_settings = settings_;
  endpoint_settings.joint_representatives = false;
  const EndpointSet s = makeEndpointSet(*sys_, start, endpoint_settings, ws_);
  const EndpointSet g = makeEndpointSet(*sys_, goal, endpoint_settings, ws_);
  r.stats.time_endpoints = seconds(t0, Clock::now());
  const auto failed = [&](const EndpointSet& set, const Endpoint& e, bool is_start) {
    r.status = endpointFailure(set, e, is_start);
    r.message = std::string(is_start ? "start: " : "goal: ") + set.message;
    r.stats.time_total = r.stats.time_endpoints;
    return r;
  };
  if (s.states.empty()) return failed(s, start, true);
  if (g.states.empty()) return failed(g, goal, false);
  const double limit = settings_.time_limit;
  if (r.stats.time_endpoints >= limit) {
    r.status = BaselineStatus::kTimeout;
    r.message = "the endpoint sets took the whole time limit";
    r.stats.time_total = r.stats.time_endpoints;
    return r;
  }
  settings_.time_limit = limit - r.stats.time_endpoints;  // the endpoints count against the limit
  BaselineResult p = plan(s.states, g.states, goal.kind == Endpoint::Kind::kPose);
  settings_.time_limit = limit;
  p.stats.time_endpoints = r.stats.time_endpoints;
  p.stats.time_total += r.stats.time_endpoints;
  return p;
}

BaselineResult NaiveBaselinePlanner::plan(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals,
                                          bool any_goal_follower) {
  BaselineResult r;
  const auto t0 = Clock::now();
  rng_.seed(settings_.seed);
  ws_.ik = IkWorkspace(settings_.seed);
  const BimanualSystem& sys = *sys_;
  const int nL = sys.leaderDof();
  auto finish = [&](BaselineStatus st) -> BaselineResult {
    r.status = st;
    r.stats.start_tree = trees_[0].states.size();
    r.stats.goal_tree = trees_[1].states.size();
    r.stats.time_total = seconds(t0, Clock::now());
    return std::move(r);
  };
  if (starts.empty() || goals.empty()) {
    r.message = "empty start or goal set";
    return finish(BaselineStatus::kInvalidInput);
  }
  for (const auto* set : {&starts, &goals})
    for (const VectorX& q : *set)
      if (q.size() != sys.dof() || !q.allFinite()) {
        r.message = "a start or goal state has the wrong size or non-finite entries";
        return finish(BaselineStatus::kInvalidInput);
      }
  if (!(settings_.time_limit > 0.0) || !(settings_.range > 0.0) || !(settings_.interpolation.joint_step > 0.0)) {
    r.message = "time_limit, range and joint_step must be > 0";
    return finish(BaselineStatus::kInvalidInput);
  }
  deadline_ = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(settings_.time_limit));
  for (auto& t : trees_) {
    t.clear();
    t.states.reserve(settings_.reserve_nodes);
    t.parent.reserve(settings_.reserve_nodes);
    t.kd.reserve(settings_.reserve_nodes);
  }
  // Roots: the distinct leader parts of the start and goal states.
  for (int side = 0; side < 2; ++side) {
    const std::vector<VectorX>& set = side == 0 ? starts : goals;
    for (const VectorX& q : set) {
      const VectorX qL = q.head(nL);
      bool seen = false;
      for (const VectorX& root : trees_[side].states) seen = seen || sameLeader(root, qL, nL);
      if (!seen) trees_[side].add(qL, -1);
    }
  }
  r.stats.start_roots = trees_[0].states.size();
  r.stats.goal_roots = trees_[1].states.size();

  // Leader RRT-Connect.
  const auto tl = Clock::now();
  Tree* A = &trees_[0];
  Tree* B = &trees_[1];
  bool a_is_start = true;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::int32_t meet_a = -1, meet_b = -1;
  // A start leader that is a goal leader: a one-state leader path.
  for (std::size_t i = 0; i < r.stats.start_roots && meet_a < 0; ++i)
    for (std::size_t j = 0; j < r.stats.goal_roots && meet_a < 0; ++j)
      if (sameLeader(trees_[0].states[i], trees_[1].states[j], nL)) {
        meet_a = static_cast<std::int32_t>(i);
        meet_b = static_cast<std::int32_t>(j);
      }
  VectorX q_rand;
  while (meet_a < 0) {
    if (settings_.cancel && settings_.cancel->load(std::memory_order_relaxed)) return finish(BaselineStatus::kCancelled);
    if (Clock::now() >= deadline_) return finish(BaselineStatus::kTimeout);
    if (r.stats.iterations >= settings_.max_iterations) return finish(BaselineStatus::kIterationLimit);
    if (A->states.size() + B->states.size() >= settings_.max_nodes) return finish(BaselineStatus::kNodeLimit);
    ++r.stats.iterations;
    if (unit(rng_) < settings_.goal_bias) {
      const std::size_t roots = a_is_start ? r.stats.goal_roots : r.stats.start_roots;
      q_rand = B->states[static_cast<std::size_t>(rng_() % roots)];
    } else {
      q_rand = randomConfiguration(sys.leaderModel(), rng_);
      ++r.stats.samples;
    }
    std::int32_t a_last = -1;
    if (grow(*A, q_rand, false, r, a_last) != Grow::kTrapped) {
      const VectorX target = A->states[static_cast<std::size_t>(a_last)];
      std::int32_t b_last = -1;
      if (grow(*B, target, true, r, b_last) == Grow::kReached) {
        meet_a = a_is_start ? a_last : b_last;
        meet_b = a_is_start ? b_last : a_last;
        break;
      }
    }
    std::swap(A, B);
    a_is_start = !a_is_start;
  }
  // Leader path: start root ... meeting node (start tree), then the goal tree's branch back to its root.
  std::vector<VectorX>& lp = r.leader_path;
  for (std::int32_t i = meet_a; i >= 0; i = trees_[0].parent[static_cast<std::size_t>(i)])
    lp.push_back(trees_[0].states[static_cast<std::size_t>(i)]);
  std::reverse(lp.begin(), lp.end());
  const std::int32_t after = trees_[1].parent[static_cast<std::size_t>(meet_b)];  // meet_b duplicates meet_a
  for (std::int32_t i = after; i >= 0; i = trees_[1].parent[static_cast<std::size_t>(i)])
    lp.push_back(trees_[1].states[static_cast<std::size_t>(i)]);
  for (std::size_t k = 1; k < lp.size(); ++k)
    for (int i = 0; i < nL; ++i)
      if (sys.wraps(i)) lp[k][i] = lp[k - 1][i] + wrapAngle(lp[k][i] - lp[k - 1][i]);
  r.stats.leader_path_states = lp.size();
  r.stats.time_leader = seconds(tl, Clock::now());

  r.stats.start_tree = trees_[0].states.size();
  r.stats.goal_tree = trees_[1].states.size();
  followLeaderPath(starts, goals, any_goal_follower, r);
  r.stats.time_total = seconds(t0, Clock::now());
  return r;
}

BaselineResult NaiveBaselinePlanner::followLeaderPath(const std::vector<VectorX>& leader_path,
                                                      const std::vector<VectorX>& starts,
                                                      const std::vector<VectorX>& goals, bool any_goal_follower) {
  BaselineResult r;
  const auto t0 = Clock::now();
  ws_.ik = IkWorkspace(settings_.seed);
  deadline_ = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(settings_.time_limit));
  r.leader_path = leader_path;
  r.stats.leader_path_states = leader_path.size();
  const int nL = sys_->leaderDof();
  bool ok = !leader_path.empty() && !starts.empty() && !goals.empty();
  for (const VectorX& q : leader_path) ok = ok && q.size() == nL && q.allFinite();
  for (const auto* set : {&starts, &goals})
    for (const VectorX& q : *set) ok = ok && q.size() == sys_->dof() && q.allFinite();
  if (!ok) {
    r.status = BaselineStatus::kInvalidInput;
    r.message = "empty or malformed leader path, start or goal set";
  } else {
    followLeaderPath(starts, goals, any_goal_follower, r);
  }
  r.stats.time_total = seconds(t0, Clock::now());
  return r;
}

void NaiveBaselinePlanner::followLeaderPath(const std::vector<VectorX>& starts, const std::vector<VectorX>& goals,
                                            bool any_goal_follower, BaselineResult& r) {
  const BimanualSystem& sys = *sys_;
  const int nL = sys.leaderDof();
  const std::vector<VectorX>& lp = r.leader_path;
  // Dense leader path at the interpolation joint step.
  const auto tf = Clock::now();
  std::vector<VectorX> dense;
  dense.push_back(lp.front());
  VectorX d;
  for (std::size_t k = 1; k < lp.size(); ++k) {
    d = lp[k] - lp[k - 1];  // unwrapped already
    const int K = stepsFor(d, settings_.interpolation.joint_step);
    for (int j = 1; j < K; ++j) dense.push_back(lp[k - 1] + (static_cast<double>(j) / K) * d);
    dense.push_back(lp[k]);
  }
  r.stats.dense_states = dense.size();

  // Follower pass from every start state on the path's start leader; the first success wins, else the
  // attempt that got furthest is reported.
  BaselineStatus best = BaselineStatus::kFollowerUnreachable;
  int best_index = -1;
  StateStatus best_cause = StateStatus::kValid;
  std::vector<VectorX> path;
  for (const VectorX& s : starts) {
    if (!sameLeader(s, lp.front(), nL)) continue;
    ++r.stats.follower_attempts;
    int idx = -1;
    StateStatus cause = StateStatus::kValid;
    const BaselineStatus st = followerPass(dense, s, goals, any_goal_follower, r, path, idx, cause);
    if (st == BaselineStatus::kSolved) {
      r.path = std::move(path);
      r.stats.time_follower = seconds(tf, Clock::now());
      r.status = BaselineStatus::kSolved;
      return;
    }
    if (st == BaselineStatus::kTimeout || st == BaselineStatus::kCancelled) {
      r.stats.time_follower = seconds(tf, Clock::now());
      r.message = "during the follower pass";
      r.status = st;
      return;
    }
    if (idx > best_index) {
      best = st;
      best_index = idx;
      best_cause = cause;
    }
  }
  r.stats.time_follower = seconds(tf, Clock::now());
  if (r.stats.follower_attempts == 0) {
    r.status = BaselineStatus::kInvalidInput;
    r.message = "no start state on the leader path's first configuration";
    return;
  }
  r.failure_index = best_index;
  r.failure_cause = best_cause;
  r.message = std::string(to_string(best)) + " at dense path state " + std::to_string(best_index) + " of " +
              std::to_string(dense.size()) + " (" + to_string(best_cause) + ")";
  r.status = best;
}

BaselineStatus NaiveBaselinePlanner::followerPass(const std::vector<VectorX>& dense, const VectorX& start,
                                                  const std::vector<VectorX>& goals, bool any_goal_follower,
                                                  BaselineResult& r, std::vector<VectorX>& path, int& fail_index,
                                                  StateStatus& fail_cause) {
  const BimanualSystem& sys = *sys_;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  const InterpolationSettings& is = settings_.interpolation;
  path.clear();
  path.reserve(dense.size());
  path.push_back(start);
  VectorX q(sys.dof()), q_F(nF);
  auto fail = [&](int k, StateStatus cause, BaselineStatus st) {
    fail_index = k;
    fail_cause = cause;
    return st;
  };
  for (std::size_t k = 1; k < dense.size(); ++k) {
    if ((k & 63U) == 0) {
      if (settings_.cancel && settings_.cancel->load(std::memory_order_relaxed)) return BaselineStatus::kCancelled;
      if (Clock::now() >= deadline_) return BaselineStatus::kTimeout;
    }
    const int ki = static_cast<int>(k);
    const VectorX& prev = path.back();
    ++r.stats.follower_ik_calls;
    if (sys.lift(dense[k], prev.tail(nF), ws_, q_F) != IkStatus::kSolved)
      return fail(ki, StateStatus::kIkFailed, BaselineStatus::kFollowerUnreachable);
    q << dense[k], q_F;
    if (!detail::continuous(sys, prev, q, is, 1e300)) return fail(ki, StateStatus::kJump, BaselineStatus::kFollowerJump);
    const StateStatus st = sys.check(q, ws_);
    if (st == StateStatus::kCollision) return fail(ki, st, BaselineStatus::kFollowerCollision);
    if (st != StateStatus::kValid) return fail(ki, st, BaselineStatus::kFollowerUnreachable);
    path.push_back(q);
  }
  // The end: the leader is at a goal leader configuration (up to a 2 pi wrap of continuous joints).
  const VectorX& last = path.back();
  for (const VectorX& g : goals) {
    if (detail::wrappedMaxAbs(sys, last.head(nL), g.head(nL)) > is.reach_tolerance) continue;
    if (any_goal_follower) return BaselineStatus::kSolved;
    if (detail::wrappedMaxAbs(sys, last, g) <= is.reach_tolerance) {
      // Land exactly on the goal state (keeping the walk's unwrapped continuous joints).
      for (int i = 0; i < sys.dof(); ++i)
        path.back()[i] = last[i] + (sys.wraps(i) ? wrapAngle(g[i] - last[i]) : g[i] - last[i]);
      return BaselineStatus::kSolved;
    }
  }
  return fail(static_cast<int>(dense.size()) - 1, StateStatus::kValid, BaselineStatus::kGoalMismatch);
}

}  // namespace duet
