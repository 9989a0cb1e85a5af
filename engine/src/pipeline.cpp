#include "duet/engine/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "duet/engine/path_tightening.hpp"

namespace duet {

const char* to_string(PipelineStatus s) {
  switch (s) {
    case PipelineStatus::kVerified: return "verified";
    case PipelineStatus::kPlanningFailed: return "planning failed";
    case PipelineStatus::kDiscontinuity: return "uncorrectable discontinuity";
    case PipelineStatus::kRetimingFailed: return "retiming failed";
    case PipelineStatus::kResidualViolated: return "residual violated";
    case PipelineStatus::kLimitViolated: return "limit violated";
    case PipelineStatus::kCollision: return "collision";
  }
  return "?";
}

namespace {
using Clock = std::chrono::steady_clock;
// Distance (m) beyond the acceptance's clearance that the fine states of a kept step must keep, against the
// half of a body point's motion per 1 kHz sample that the acceptance adds near obstacles (docs/engine.md,
// "The padded world", has how the value was chosen).
constexpr double kRefineMotionAllowance = 0.0003;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }


// Replaces path[a+1 .. b] by `states` (whose last state is the new path[b]); returns the index of that state.
std::size_t splice(std::vector<VectorX>& path, std::size_t a, std::size_t b, const std::vector<VectorX>& states) {
  path.erase(path.begin() + static_cast<std::ptrdiff_t>(a + 1), path.begin() + static_cast<std::ptrdiff_t>(b + 1));
  path.insert(path.begin() + static_cast<std::ptrdiff_t>(a + 1), states.begin(), states.end());
  return a + states.size();
}

// A state of `from` (leader-first) expressed for its role-swapped system.
VectorX swapped(const BimanualSystem& from, const VectorX& q) {
  VectorX out;
  swapRoles(from, q, out);
  return out;
}
}  // namespace

std::vector<int> findDiscontinuities(const BimanualSystem& sys, const std::vector<VectorX>& path,
                                     const InterpolationSettings& s) {
  std::vector<int> out;
  for (std::size_t k = 1; k < path.size(); ++k)
    if (!continuousOnEitherChart(sys, path[k - 1], path[k], s)) out.push_back(static_cast<int>(k));
  return out;
}


Pipeline::Pipeline(const Problem& problem, PipelineSettings settings)
    : problem_(problem),
      swapped_(makeRoleSwapped(*problem.system)),
      settings_(settings),
      ws_(problem.system->world(), settings.planner.seed),
      rng_(settings.planner.seed),
      verifier_(*problem.system, settings.acceptance) {
  if (settings_.route_clearance > 0.0) {
    const double padding = problem.world->padding() + settings_.route_clearance;
    route_sys_ = problem.route_system && problem.route_system->world().padding() == padding
                     ? problem.route_system
                     : withExtraPadding(problem, settings_.route_clearance);
    route_swapped_ = makeRoleSwapped(*route_sys_);
    route_ws_ = std::make_unique<SystemWorkspace>(route_sys_->world(), settings.planner.seed);
  }
}

PipelineResult Pipeline::run(const Endpoint& start, const Endpoint& goal) {
  // A trajectory that fails the final check (a collision between the planner's check resolution and the
  // 1 kHz samples, or an uncorrectable jump) is replanned with a derived seed, within the time limit.
  const auto t0 = Clock::now();
  PipelineResult r = runOnce(start, goal, settings_.planner.seed, settings_.planner.time_limit);
  for (int k = 1; k <= settings_.replans; ++k) {
    if (r.status != PipelineStatus::kCollision && r.status != PipelineStatus::kDiscontinuity &&
        r.status != PipelineStatus::kLimitViolated &&
        r.status != PipelineStatus::kResidualViolated)
      break;
    const double left = settings_.planner.time_limit - since(t0);
    if (left <= 0.0) break;
    const PipelineTimes before = r.times;
    std::vector<std::string> failed = std::move(r.failed_attempts);
    failed.push_back(std::string(to_string(r.status)) + (r.message.empty() ? "" : ": " + r.message));
    r = runOnce(start, goal, settings_.planner.seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(k), left);
    r.replans = k;
    r.failed_attempts = std::move(failed);
    r.times.plan += before.total;  // the failed attempts count as planning time
  }
  r.times.total = since(t0);
  return r;
}

PipelineResult Pipeline::runOnce(const Endpoint& start, const Endpoint& goal, std::uint64_t seed, double time_limit) {
  const auto t0 = Clock::now();
  PlannerSettings ps = settings_.planner;
  ps.seed = seed;
  ps.time_limit = time_limit;
  RrtConnectPlanner planner(problem_.system, ps);
  PlanResult plan = planner.plan(start, goal);
  const double t_plan = since(t0);
  if (plan.status != PlanStatus::kSolved) {
    PipelineResult r;
    r.status = PipelineStatus::kPlanningFailed;
    r.message = std::string(to_string(plan.status)) + (plan.message.empty() ? "" : ": " + plan.message);
    r.plan = std::move(plan);
    r.times.plan = t_plan;
    r.times.total = since(t0);
    return r;
  }
  std::vector<VectorX> path = plan.path;
  PipelineResult r = process(std::move(path), seed);
  r.plan = std::move(plan);
  r.raw_length = pathLength(*problem_.system, r.plan.path);
  r.times.plan = t_plan;
  r.times.total = since(t0);
  return r;
}

PipelineResult Pipeline::process(std::vector<VectorX> path) { return process(std::move(path), settings_.planner.seed); }

PipelineResult Pipeline::process(std::vector<VectorX> path, std::uint64_t seed) {
  PipelineResult r;
  const auto t0 = Clock::now();
  capped_.clear();
  rng_.seed(seed);  // a replanned attempt's own: its route search and shortcuts differ too
  const BimanualSystem& sys = *problem_.system;
  unwrapPath(sys, path);
  r.raw_length = pathLength(sys, path);
  auto t = Clock::now();
  r.route.status = RouteSearchStatus::kNoBudget;
  // Post-processing keeps route_clearance where the ends allow it: its taut paths then leave the acceptance room
  // for the motion between samples.
  r.route_padded = paddedEnds(path);
  if (settings_.route_search && settings_.planner.sampler == SamplerMode::kJoint &&
      (settings_.route_search_everywhere || routeSearchPays(sys))) {
    RouteSearchSettings rs = settings_.route;
    rs.interpolation = settings_.planner.interpolation;
    rs.interpolation.mode = PredictorMode::kJoint;
    rs.cost = settings_.cost;
    const CheckWorld w = checkWorld(r.route_padded);
    r.route = searchRoute(*w.sys, w.swapped, path, rs, w.ws, rng_);
    if (r.route.status == RouteSearchStatus::kTimeLimit) noteCap("route search");
  }
  r.times.route = since(t);
  t = Clock::now();
  if (settings_.simplify) r.shortcuts = simplify(path);
  r.times.simplify = since(t);
  t = Clock::now();
  const bool ok = correct(path, r);
  r.times.correct = since(t);
  if (!ok) {
    r.length = pathLength(sys, path);
    r.path = path;
    r.status = PipelineStatus::kDiscontinuity;
    r.capped = capped_;
    r.times.total = since(t0);
    return r;
  }
  t = Clock::now();
  const bool free = refine(path, r);
  r.times.refine = since(t);
  r.length = pathLength(sys, path);
  r.path = path;
  if (!free) {
    r.status = PipelineStatus::kCollision;
    r.capped = capped_;
    r.times.total = since(t0);
    return r;
  }
  retimeAndVerify(path, r);
  // The spline rounds the corners of the path and can pass closer to obstacles than the states it
  // interpolates. When the sampled trajectory collides, halve the spacing of the states (constraint-aware
  // re-interpolation of every pair) and retime again: the spline's deviation shrinks with the spacing.
  InterpolationSettings is = settings_.planner.interpolation;
  is.mode = PredictorMode::kJoint;
  for (int retry = 0; retry < settings_.densify_retries && r.spline_deviation; ++retry) {
    is.joint_step *= 0.5;
    InterpolationCounters counters;
    std::vector<VectorX> dense{path.front()};
    for (std::size_t k = 1; k < path.size(); ++k) {
      std::vector<VectorX> seg;
      const EdgeOutcome e = interpolateDual(sys, dual(), path[k - 1], path[k], 1.0, is, ws_, counters,
                                            [&](const VectorX& q) { seg.push_back(q); });
      if (e.reached) {
        seg.back() = path[k];
        dense.insert(dense.end(), seg.begin(), seg.end());
      } else {
        dense.push_back(path[k]);
      }
    }
    path = std::move(dense);
    r.trajectory = SampledTrajectory{};
    r.max_residual_position = r.max_residual_rotation = 0.0;
    retimeAndVerify(path, r);
    ++r.densify_retries;
    r.path = path;
  }
  r.capped = capped_;
  r.times.total = since(t0);
  return r;
}

bool Pipeline::refine(std::vector<VectorX>& path, PipelineResult& r) {
  const int subdivisions = settings_.segment_check_subdivisions;
  if (subdivisions <= 1 || path.size() < 2) return true;
  const BimanualSystem& sys = *problem_.system;
  const InterpolationSettings fine = fineSettings();
  // On the padded world when the ends allow it: a step between two states that keep the clearance can still
  // pass closer to an obstacle's edge between them, and the acceptance needs that clearance along the motion.
  const bool padded = r.route_padded;
  InterpolationCounters counters;
  bool replanned = false;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const CheckWorld check = checkWorld(padded);
    const EdgeOutcome e = interpolateDual(*check.sys, check.swapped, path[k - 1], path[k], 1.0, fine, check.ws,
                                          counters, [](const VectorX&) {});
    if (e.reached) continue;
    // A step that only the padding blocks: kept when its fine states on the problem's own world keep the
    // acceptance's clearance plus the allowance for the motion between samples (a repair would cost length).
    if (padded && fineWalk(path[k - 1], path[k], false, settings_.acceptance.clearance + kRefineMotionAllowance, nullptr))
      continue;
    ++r.blocked_steps;
    // Every replacement below is made at the fine step, so its own steps need no further check: the walk
    // continues after it.
    // First bridge the step: a fine walk from a state before it to a state after it (nearest pairs first);
    // else plan locally between states on either side of it, widening the window when that fails. On the padded
    // world first: a repair on the problem's own world is taut against the obstacle that blocked the step. A
    // bridge on the problem's own world that keeps the acceptance's clearance plus the motion allowance comes
    // before a local plan, whose detours cost length.
    std::string last_failure;
    const double allowance = settings_.acceptance.clearance + kRefineMotionAllowance;
    bool repaired = false, planned = false, on_padded = false;
    if (padded && bridgeStep(path, k, true, 0.0)) repaired = on_padded = true;
    if (!repaired && bridgeStep(path, k, false, padded ? allowance : 0.0)) repaired = true;
    if (!repaired && padded && planAroundStep(path, k, true, last_failure)) repaired = planned = on_padded = true;
    if (!repaired && planAroundStep(path, k, false, last_failure)) repaired = planned = true;
    if (on_padded) ++r.repairs_padded;
    if (!repaired) {
      r.message = "path step " + std::to_string(k - 1) + " -> " + std::to_string(k) +
                  " is blocked between its states (" + to_string(e.stop) + " at the fine segment check) and local " +
                  "replanning did not find a way around (last attempt: " + last_failure + ")";
      return false;
    }
    ++r.repairs;
    replanned = replanned || planned;
  }
  // A local plan wanders even after its own shortcuts: shorten the whole path again around it (fine-checked).
  if (replanned) r.shortcuts += shortcut(path, fine, true, settings_.shortcut_attempts,
                                         settings_.shortcut_time_limit, padded);
  unwrapPath(sys, path);
  return true;
}

bool Pipeline::fineWalk(const VectorX& a, const VectorX& b, bool padded, double min_distance,
                        std::vector<VectorX>* states) {
  const CheckWorld cw = checkWorld(padded);
  InterpolationCounters counters;
  double closest = std::numeric_limits<double>::infinity();
  const bool reached = interpolateDual(*cw.sys, cw.swapped, a, b, 1.0, fineSettings(), cw.ws, counters, [&](const VectorX& q) {
                         if (states != nullptr) states->push_back(q);
                         if (min_distance <= 0.0 || closest < min_distance) return;
                         cw.sys->toLeftRight(q, cw.ws.q_left, cw.ws.q_right);
                         closest = std::min(closest, cw.sys->world().minimumDistance(cw.ws.q_left, cw.ws.q_right,
                                                                                     cw.ws.collision).distance);
                       }).reached;
  return reached && !(min_distance > 0.0 && closest < min_distance);
}

bool Pipeline::bridgeStep(std::vector<VectorX>& path, std::size_t& k, bool padded, double min_distance) {
  std::vector<VectorX> bridge;
  for (std::size_t span = 1; span <= 6; ++span) {
    for (std::size_t back = 0; back <= span; ++back) {
      const std::size_t ahead = span - back;
      if (k - 1 < back || k + ahead >= path.size()) continue;
      const std::size_t a = k - 1 - back, b = k + ahead;
      bridge.clear();
      if (!fineWalk(path[a], path[b], padded, min_distance, &bridge)) continue;
      bridge.back() = path[b];
      k = splice(path, a, b, bridge);
      return true;
    }
  }
  return false;
}

bool Pipeline::planAroundStep(std::vector<VectorX>& path, std::size_t& k, bool padded, std::string& last_failure) {
  const CheckWorld cw = checkWorld(padded);
  const InterpolationSettings fine = fineSettings();
  for (const std::size_t w : {std::size_t{4}, std::size_t{16}, std::size_t{64}}) {
    const std::size_t a = k - 1 >= w ? k - 1 - w : 0;
    const std::size_t b = std::min(path.size() - 1, k + w);
    if (padded && !(cw.sys->check(path[a], cw.ws) == StateStatus::kValid &&
                    cw.sys->check(path[b], cw.ws) == StateStatus::kValid))
      continue;
    PlannerSettings ps = settings_.planner;
    ps.interpolation = fine;
    ps.seed = settings_.planner.seed ^ (0xa24baed4963ee407ULL * (k + 1)) ^ w;
    ps.time_limit = settings_.repair_time_limit;
    ps.max_iterations = static_cast<std::uint64_t>(std::max(1, settings_.repair_iterations));
    ps.reserve_nodes = 2000;
    ps.range = std::min(ps.range, 0.3);  // stay near the blocked step
    RrtConnectPlanner local_planner(cw.sys, ps);
    PlanResult lp = local_planner.plan(std::vector<VectorX>{path[a]}, std::vector<VectorX>{path[b]});
    if (lp.status == PlanStatus::kTimeout) noteCap("repair planning");
    if (lp.status != PlanStatus::kSolved || lp.path.size() < 2) {
      last_failure = std::string(to_string(lp.status)) + (lp.message.empty() ? "" : " (" + lp.message + ")");
      continue;
    }
    lp.path.front() = path[a];
    lp.path.back() = path[b];
    // A raw RRT path wanders: shorten the replacement (its shortcuts are made at the fine step already).
    (void)shortcut(lp.path, fine, false, settings_.shortcut_attempts, settings_.repair_time_limit, padded);
    lp.path.erase(lp.path.begin());  // path[a] itself stays
    k = splice(path, a, b, lp.path);
    return true;
  }
  return false;
}

void Pipeline::retimeSlowerIfOverLimits(const PathSpline& executed, PipelineResult& r) {
  // TOPP-RA meets the limits at its gridpoints and its guard bounds the excess between them; what remains (the
  // resampling error of the executed path, an interval across a knot) shows in the finite differences of the
  // exported positions. Retime with the limits scaled by the measured excess (then twice more, tighter).
  const ToppraSettings original = settings_.toppra;
  // A ratio far above 1 is a jump in the samples, not a timing excess: slowing down would not cure it.
  constexpr double kLargestTimingExcess = 1.5;
  for (int attempt = 0; attempt < 3 && r.status == PipelineStatus::kLimitViolated &&
                        (r.max_velocity_ratio > 1.0 || r.max_acceleration_ratio > 1.0) &&
                        r.max_velocity_ratio < kLargestTimingExcess && r.max_acceleration_ratio < kLargestTimingExcess;
       ++attempt) {
    const double margin = attempt == 0 ? 0.999 : attempt == 1 ? 0.99 : 0.95;
    // An acceleration excess can come from the path's curvature at full speed (q'' sdot^2), which only a lower
    // speed reduces: the velocity limits are scaled by the square root of the acceleration factor too.
    double velocity = 1.0;
    if (r.max_velocity_ratio > 1.0) velocity = margin / r.max_velocity_ratio;
    if (r.max_acceleration_ratio > 1.0) {
      const double acceleration = margin / r.max_acceleration_ratio;
      settings_.toppra.acceleration_scale *= acceleration;
      velocity = std::min(velocity, std::sqrt(acceleration));
    }
    settings_.toppra.velocity_scale *= velocity;
    r.max_residual_position = r.max_residual_rotation = 0.0;
    r.max_velocity_ratio = r.max_acceleration_ratio = 0.0;
    retimeSpline(executed, r);
    ++r.slowdowns;
  }
  settings_.toppra = original;
}

bool Pipeline::paddedEnds(const std::vector<VectorX>& path) {
  return route_sys_ && !path.empty() && route_sys_->check(path.front(), *route_ws_) == StateStatus::kValid &&
         route_sys_->check(path.back(), *route_ws_) == StateStatus::kValid;
}

void Pipeline::noteCap(const char* stage) {
  if (capped_.find(stage) != std::string::npos) return;
  capped_ += (capped_.empty() ? "" : ", ") + std::string(stage);
}

const BimanualSystem* Pipeline::dual() const { return settings_.planner.dual_chart ? swapped_.get() : nullptr; }

Pipeline::CheckWorld Pipeline::checkWorld(bool padded) {
  if (!padded) return {problem_.system, dual(), ws_};
  return {route_sys_, dual() == nullptr ? nullptr : route_swapped_.get(), *route_ws_};
}

int Pipeline::simplify(std::vector<VectorX>& path) {
  InterpolationSettings is = settings_.planner.interpolation;
  is.mode = settings_.planner.sampler == SamplerMode::kJoint ? PredictorMode::kJoint : PredictorMode::kCartesian;
  if (settings_.tighten) {
    TighteningSettings ts;
    ts.interpolation = is;
    ts.time_limit = settings_.shortcut_time_limit;
    ts.dense_shortcuts = settings_.shortcut_attempts;
    // Taut like route search's routes: on the padded world too when its ends allow.
    const CheckWorld w = checkWorld(paddedEnds(path));
    const TighteningStats st = tightenPath(*w.sys, w.swapped, path, ts, w.ws, rng_);
    if (st.status == TighteningStatus::kTimeLimit) noteCap("tightening");
    return st.shortcuts + st.relaxations + st.removals;
  }
  // After route search, keep its clearance too: its taut routes rest on the padded world, and a shortcut made
  // on the problem's own world grazed a shelf there (a collision at a 1 kHz sample that replanning repeated).
  return shortcut(path, is, settings_.segment_check_subdivisions > 1, settings_.shortcut_attempts,
                  settings_.shortcut_time_limit, paddedEnds(path));
}

InterpolationSettings Pipeline::fineSettings() const {
  InterpolationSettings fine = settings_.planner.interpolation;
  fine.mode = PredictorMode::kJoint;
  fine.joint_step /= static_cast<double>(std::max(1, settings_.segment_check_subdivisions));
  return fine;
}

bool Pipeline::stepsFree(const VectorX& first, const std::vector<VectorX>& states, bool padded) {
  const VectorX* prev = &first;
  for (const VectorX& q : states) {
    if (!fineWalk(*prev, q, padded, 0.0, nullptr)) return false;
    prev = &q;
  }
  return true;
}

int Pipeline::shortcut(std::vector<VectorX>& path, const InterpolationSettings& is, bool fine_check,
                       int attempts, double time_limit, bool padded) {
  const BimanualSystem& sys = *problem_.system;
  const CheckWorld w = checkWorld(padded);
  const CostMeter meter(sys, settings_.cost);
  InterpolationCounters counters;
  const auto t0 = Clock::now();
  int accepted = 0;
  std::vector<VectorX> segment;
  int idle = 0;  // attempts since the last accepted shortcut
  for (int attempt = 0; attempt < attempts && idle < settings_.shortcut_patience; ++attempt, ++idle) {
    if (path.size() < 3) break;
    if (since(t0) >= time_limit) {
      noteCap("shortcuts");
      break;
    }
    const std::size_t n = path.size();
    std::size_t i = static_cast<std::size_t>(rng_() % n);
    std::size_t j = static_cast<std::size_t>(rng_() % n);
    if (i > j) std::swap(i, j);
    if (j - i < 2) continue;
    segment.clear();
    const EdgeOutcome e = interpolateDual(*w.sys, w.swapped, path[i], path[j], 1.0, is, w.ws, counters,
                                          [&](const VectorX& q) { segment.push_back(q); });
    if (!e.reached) continue;
    const double new_len = meter.distance(path[i], segment.front()) + meter.length(segment);
    if (new_len >= meter.length(path, i, j) - 1e-9) continue;
    segment.back() = path[j];  // keep the waypoint exactly (equal within the reach tolerance)
    // A shortcut pulls the path taut against the obstacles, where the motion between two valid states can
    // graze one: its steps must also pass the fine segment check.
    if (fine_check && !stepsFree(path[i], segment, padded)) continue;
    (void)splice(path, i, j, segment);
    ++accepted;
    idle = -1;
  }
  unwrapPath(sys, path);
  return accepted;
}

bool Pipeline::correct(std::vector<VectorX>& path, PipelineResult& r) {
  const BimanualSystem& sys = *problem_.system;
  // The path's steps were made in the planner's mode (its driving bound); corrections are made in joint mode.
  InterpolationSettings detect = settings_.planner.interpolation;
  detect.mode = settings_.planner.sampler == SamplerMode::kJoint ? PredictorMode::kJoint : PredictorMode::kCartesian;
  InterpolationSettings is = settings_.planner.interpolation;
  is.mode = PredictorMode::kJoint;
  InterpolationCounters counters;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  for (std::size_t k = 1; k < path.size(); ++k) {
    if (continuousOnEitherChart(sys, path[k - 1], path[k], detect)) continue;
    ++r.discontinuities_found;
    const VectorX& prev = path[k - 1];
    // 1) Re-solve the state: either arm fixed, the other by IK from the previous state; keep the candidate
    //    nearest the previous state that is valid and continuous.
    bool fixed = false;
    double best = 1e300;
    VectorX best_q;
    VectorX cand(sys.dof()), q_part;
    // (a) the original leader fixed, follower from the previous follower
    q_part.resize(nF);
    if (sys.lift(path[k].head(nL), prev.tail(nF), ws_, q_part) == IkStatus::kSolved) {
      cand << path[k].head(nL), q_part;
      if (continuousOnEitherChart(sys, prev, cand, detect) && sys.check(cand, ws_) == StateStatus::kValid) {
        best = (cand - prev).cwiseAbs().maxCoeff();
        best_q = cand;
      }
    }
    // (b) roles swapped: the follower arm fixed, the leader arm re-solved from the previous leader
    const VectorX sw = swapped(sys, path[k]);
    const VectorX sw_prev = swapped(sys, prev);
    q_part.resize(nL);
    if (swapped_->lift(sw.head(nF), sw_prev.tail(nL), ws_, q_part) == IkStatus::kSolved) {
      cand << q_part, path[k].tail(nF);
      if (continuousOnEitherChart(sys, prev, cand, detect) && swapped_->check(swapped(sys, cand), ws_) == StateStatus::kValid) {
        const double d = (cand - prev).cwiseAbs().maxCoeff();
        if (d < best) {
          best = d;
          best_q = cand;
        }
      }
    }
    if (best < 1e300) {
      path[k] = best_q;
      fixed = true;
    }
    // 2) Continuation states between the pair (original roles, then swapped).
    if (!fixed) {
      std::vector<VectorX> seg;
      EdgeOutcome e = interpolate(sys, prev, path[k], 1.0, is, ws_, counters, [&](const VectorX& q) { seg.push_back(q); });
      if (!e.reached) {
        seg.clear();
        e = interpolate(*swapped_, sw_prev, sw, 1.0, is, ws_, counters,
                        [&](const VectorX& q) { seg.push_back(swapped(*swapped_, q)); });
      }
      if (e.reached && !seg.empty()) {
        seg.pop_back();  // equals path[k]
        path.insert(path.begin() + static_cast<std::ptrdiff_t>(k), seg.begin(), seg.end());
        k += seg.size();
        fixed = true;
      }
    }
    if (!fixed) {
      r.message = "discontinuity between path states " + std::to_string(k - 1) + " and " + std::to_string(k) +
                  " (leader step " + std::to_string((path[k].head(nL) - prev.head(nL)).cwiseAbs().maxCoeff()) +
                  " rad, follower step " + std::to_string((path[k].tail(nF) - prev.tail(nF)).cwiseAbs().maxCoeff()) +
                  " rad) could not be corrected";
      return false;
    }
    ++r.discontinuities_fixed;
  }
  return true;
}

void Pipeline::retimeAndVerify(const std::vector<VectorX>& path, PipelineResult& r) {
  r.message.clear();
  r.spline_deviation = false;
  const BimanualSystem& sys = *problem_.system;
  const auto t = Clock::now();
  Eigen::MatrixXd W(sys.dof(), static_cast<Eigen::Index>(path.size()));
  for (std::size_t k = 0; k < path.size(); ++k) W.col(static_cast<Eigen::Index>(k)) = path[k];
  PathSpline executed;
  if (path.size() >= 2) {
    r.executed = buildExecutedPath(sys, swapped_.get(), W, settings_.resample_step, ws_, executed);
    if (!r.executed.ok()) {
      r.status = r.executed.failure == ExecutedPathFailure::kSpline ? PipelineStatus::kRetimingFailed
                                                                    : PipelineStatus::kDiscontinuity;
      r.message = r.executed.message;
      r.times.retime += since(t);
      return;
    }
  } else {
    (void)executed.build(W.replicate(1, 2));  // a single state: a zero-length path
  }
  r.times.retime += since(t);
  retimeSpline(executed, r);
  retimeSlowerIfOverLimits(executed, r);
}

void Pipeline::retimeSpline(const PathSpline& spline, PipelineResult& r) {
  r.message.clear();
  r.spline_deviation = false;
  r.trajectory = SampledTrajectory{};
  r.executable = ExecutableTrajectory{};
  const BimanualSystem& sys = *problem_.system;
  const int n = sys.dof();
  auto t = Clock::now();
  Trajectory traj;
  const bool moving = spline.valid() && spline.length() > 0.0;
  if (moving) {
    ToppraSettings grid = settings_.toppra;
    if (grid.num_gridpoints == 0)
      grid.num_gridpoints = std::max(ToppraSettings::kAutoMinGridpoints,
                                     settings_.gridpoints_per_knot * static_cast<int>(spline.knots().size() - 1) + 1);
    const Toppra toppra(RetimingLimits{sys.velocityLimits(), sys.accelerationLimits()}, grid);
    toppra_ws_.reserve(toppra.gridpointCount(spline));
    const ToppraResult res = toppra.retime(spline, toppra_ws_);
    if (res.status != ToppraStatus::kOk) {
      r.status = PipelineStatus::kRetimingFailed;
      const bool staged = res.status == ToppraStatus::kInfeasibleAtStage || res.status == ToppraStatus::kStalledAtStage;
      r.message = std::string("TOPP-RA: ") + to_string(res.status) + (staged ? " " + std::to_string(res.stage) : "") +
                  (res.status == ToppraStatus::kInvalidInput ? std::string(" (") + to_string(res.reason) + ")" : "") +
                  " (check the velocity and acceleration limits)";
      return;
    }
    const TrajectoryStatus ts = traj.assign(spline, res);
    if (ts != TrajectoryStatus::kOk) {
      r.status = PipelineStatus::kRetimingFailed;
      r.message = std::string("trajectory: ") + to_string(ts);
      return;
    }
  }
  r.times.retime += since(t);
  t = Clock::now();
  SampledTrajectory& out = r.trajectory;
  ExecutableTrajectory& exec = r.executable;
  const double rate = settings_.control_rate;
  int count = 1;
  if (!moving) {
    Eigen::VectorXd rest = Eigen::VectorXd::Zero(n);
    if (spline.valid()) spline.position(0.0, rest);
    exec = ExecutableTrajectory(problem_.system, rest);
  } else {
    if (!(std::isfinite(rate) && rate > 0.0)) {
      r.status = PipelineStatus::kRetimingFailed;
      r.message = std::string("sampling: ") + to_string(TrajectoryStatus::kBadRate);
      return;
    }
    count = traj.sampleCount(rate);
    if (count > settings_.max_samples) {
      r.status = PipelineStatus::kRetimingFailed;
      r.duration = traj.duration();
      r.message = "the retimed trajectory lasts " + std::to_string(traj.duration()) + " s: " +
                  (count == std::numeric_limits<int>::max() ? std::string("too many") : std::to_string(count)) +
                  " samples at " + std::to_string(rate) + " Hz exceed max_samples = " +
                  std::to_string(settings_.max_samples) + " (check the velocity and acceleration limits)";
      return;
    }
    exec = ExecutableTrajectory(problem_.system, swapped_, std::move(traj), r.executed.charts, rate);
  }
  r.time_scale = exec.timeScale();
  // The acceptance runs on the executable trajectory at verify_rate or faster: at the smallest integer multiple
  // m of the control rate that reaches it, so that every exported sample is one of the verified ones (bit for
  // bit: the exported times are k / rate, the others j / (m rate)). The exported samples' finite differences
  // are then averages of verified ones, within the same limits.
  if (!(std::isfinite(settings_.verify_rate) && settings_.verify_rate > 0.0)) {
    r.status = PipelineStatus::kRetimingFailed;
    r.message = "verify_rate must be a finite number of Hz > 0 (value " + std::to_string(settings_.verify_rate) + ")";
    return;
  }
  const int m = (!moving || rate >= settings_.verify_rate)
                    ? 1
                    : static_cast<int>(std::min(std::ceil(settings_.verify_rate / rate - 1e-9),
                                                static_cast<double>(settings_.max_samples)));
  const double fine_rate = rate * m;
  const long fine_count = static_cast<long>(count - 1) * m + 1;
  if (fine_count > settings_.max_samples) {
    r.status = PipelineStatus::kRetimingFailed;
    r.duration = exec.duration();
    r.message = "the retimed trajectory lasts " + std::to_string(exec.duration()) + " s: " +
                std::to_string(fine_count) + " samples at the verification rate " + std::to_string(fine_rate) +
                " Hz exceed max_samples = " + std::to_string(settings_.max_samples) +
                " (check the velocity and acceleration limits)";
    return;
  }
  r.verify_rate = moving ? fine_rate : 0.0;
  SampledTrajectory& fine = m == 1 ? out : verified_;
  const int nf = static_cast<int>(fine_count);
  fine.time.assign(static_cast<std::size_t>(nf), 0.0);
  fine.q.resize(n, nf);
  fine.qd.resize(n, nf);
  fine.qdd.resize(n, nf);
  for (int j = 0; j < nf; ++j) {
    const double tj = !moving ? 0.0 : (j % m == 0 ? static_cast<double>(j / m) / rate : static_cast<double>(j) / fine_rate);
    fine.time[static_cast<std::size_t>(j)] = tj;
    if (!exec.sample(tj, fine.q.col(j), fine.qd.col(j), fine.qdd.col(j))) {
      r.status = PipelineStatus::kResidualViolated;
      r.message = "re-solve on the constraint failed at t = " + std::to_string(tj) + " s";
      r.times.sample += since(t);
      return;
    }
  }
  if (m > 1) {
    out.time.assign(static_cast<std::size_t>(count), 0.0);
    out.q.resize(n, count);
    out.qd.resize(n, count);
    out.qdd.resize(n, count);
    for (int k = 0; k < count; ++k) {
      out.time[static_cast<std::size_t>(k)] = fine.time[static_cast<std::size_t>(k) * static_cast<std::size_t>(m)];
      out.q.col(k) = fine.q.col(k * m);
      out.qd.col(k) = fine.qd.col(k * m);
      out.qdd.col(k) = fine.qdd.col(k * m);
    }
  }
  r.duration = out.time.back();
  r.times.sample += since(t);
  t = Clock::now();
  r.acceptance = verifier_.verify(SampleView{fine.time, fine.q, fine.qd, fine.qdd}, ws_);
  const AcceptanceReport& a = r.acceptance;
  r.max_residual_position = a.max_residual_position;
  r.max_residual_rotation = a.max_residual_rotation;
  r.max_velocity_ratio = a.max_velocity_ratio;
  r.max_acceleration_ratio = a.max_acceleration_ratio;
  r.times.verify += since(t);
  r.message = a.message;
  switch (a.failed) {
    case AcceptanceCheck::kPassed: r.status = PipelineStatus::kVerified; break;
    case AcceptanceCheck::kInvalidInput:
    case AcceptanceCheck::kResidual: r.status = PipelineStatus::kResidualViolated; break;
    case AcceptanceCheck::kPositionLimit:
      r.status = PipelineStatus::kLimitViolated;
      r.spline_deviation = true;
      break;
    case AcceptanceCheck::kVelocity:
    case AcceptanceCheck::kAcceleration:
    case AcceptanceCheck::kStep:
    case AcceptanceCheck::kVelocityConsistency:
    case AcceptanceCheck::kAccelerationConsistency: r.status = PipelineStatus::kLimitViolated; break;
    case AcceptanceCheck::kCollision:
    case AcceptanceCheck::kClearance:
    case AcceptanceCheck::kBetweenSamples:
      r.status = PipelineStatus::kCollision;
      r.spline_deviation = true;
      break;
  }
}

}  // namespace duet
