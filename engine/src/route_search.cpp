#include "duet/engine/route_search.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "duet/engine/kd_tree.hpp"
#include "duet/engine/planner.hpp"
#include "duet/kinematics/ik_iiwa.hpp"

namespace duet {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

const IiwaIkSolver* armAngleSolver(const BimanualSystem& sys) {
  return dynamic_cast<const IiwaIkSolver*>(&sys.followerIk());
}

// Coordinates in which the cost is a plain (wrapped) Euclidean distance: the full state for kCSpace; the leader
// joints and the follower's arm angle for kArmAngle.
void costCoordinates(const BimanualSystem& sys, const IiwaIkSolver* iiwa, const VectorX& q, Eigen::VectorXd& out) {
  const int nL = sys.leaderDof();
  if (iiwa == nullptr) {
    out = q;
    return;
  }
  out.resize(nL + 1);
  out.head(nL) = q.head(nL);
  out[nL] = iiwa->psiAndBranchOf(q.tail(sys.followerDof())).psi;
}

WeightedWrappedMetric costMetric(const BimanualSystem& sys, const IiwaIkSolver* iiwa) {
  const int nL = sys.leaderDof();
  const int m = iiwa == nullptr ? sys.dof() : nL + 1;
  std::uint32_t mask = 0;
  for (int i = 0; i < (iiwa == nullptr ? sys.dof() : nL); ++i)
    if (sys.wraps(i)) mask |= std::uint32_t{1} << i;
  if (iiwa != nullptr) mask |= std::uint32_t{1} << nL;  // psi is an angle
  return WeightedWrappedMetric(Eigen::VectorXd::Ones(m), mask);
}

// An edge straight in the arm-angle chart: leader joints and the follower's arm angle linear, the follower
// solved in closed form at that arm angle on the branch of `from`. Every state is checked (sys.check) and must
// be continuous with its predecessor (continuousOnEitherChart, the pipeline's own test). Emits each state and
// returns true when the last one is `to` within the reach tolerance. Both ends must be on one branch.
template <class Emit>
bool walkArmAngle(const BimanualSystem& sys, const IiwaIkSolver& iiwa, const VectorX& from, const VectorX& to,
                  const InterpolationSettings& is, SystemWorkspace& ws, InterpolationCounters& counters, Emit&& emit) {
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  const PsiBranch a = iiwa.psiAndBranchOf(from.tail(nF)), b = iiwa.psiAndBranchOf(to.tail(nF));
  if (a.branch != b.branch) return false;
  const double dpsi = wrapAngle(b.psi - a.psi);
  const int steps = std::max(jointSteps(sys, from.head(nL), to.head(nL), is),
                             static_cast<int>(std::ceil(std::abs(dpsi) / is.joint_step - 1e-9)));
  VectorX q_L(nL), q_F(nF), q(sys.dof()), prev = from;
  for (int k = 1; k <= steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    for (int i = 0; i < nL; ++i) {
      const double d = to[i] - from[i];
      q_L[i] = from[i] + t * (sys.wraps(i) ? wrapAngle(d) : d);
    }
    ++counters.steps;
    ++counters.ik_calls;
    if (iiwa.solve(sys.followerTipTarget(q_L), wrapAngle(a.psi + t * dpsi), a.branch, q_F) != IkStatus::kSolved) {
      ++counters.ik_failures;
      return false;
    }
    q.head(nL) = q_L;
    q.tail(nF) = q_F;
    // Closed-form joints come in (-pi, pi]: keep the follower's continuous joints in the predecessor's turn.
    for (int i = nL; i < sys.dof(); ++i)
      if (sys.wraps(i)) q[i] = prev[i] + wrapAngle(q[i] - prev[i]);
    if (!continuousOnEitherChart(sys, prev, q, is)) {
      ++counters.jumps;
      return false;
    }
    ++counters.collision_checks;
    const StateStatus st = sys.check(q, ws);
    if (st != StateStatus::kValid) {
      if (st == StateStatus::kCollision) ++counters.collisions;
      if (st == StateStatus::kJointLimits) ++counters.limit_failures;
      if (st == StateStatus::kSingular) ++counters.singular_failures;
      return false;
    }
    emit(q);
    prev = q;
  }
  return detail::wrappedMaxAbs(sys, prev, to) <= is.reach_tolerance;
}

// A route as corners joined by edges: edges[k] holds the states after corners[k] up to corners[k + 1] (its
// last state); cost[k] is its cost.
struct Chain {
  std::vector<VectorX> corners;
  std::vector<std::vector<VectorX>> edges;
  std::vector<double> cost;
};

double edgeCost(const CostMeter& meter, const VectorX& from, const std::vector<VectorX>& states) {
  return states.empty() ? 0.0 : meter.distance(from, states.front()) + meter.length(states);
}

// Shortens a chain within its way around the obstacles, in the cost's coordinates. Band: greedy corner-to-corner
// shortcuts, then an elastic band (each corner moved toward the nearest point of the chord of its neighbours,
// with step halving; kept when both new edges hold and the cost drops), with every edge split at its middle
// state when the band has settled. Deformation: runs of corners shifted together (see deform).
template <class BudgetLeft, class Walk, class Lift, class Coords>
class ChainRelaxer {
 public:
  ChainRelaxer(const CostMeter& meter, const WeightedWrappedMetric& metric, const RouteSearchSettings& s,
               BudgetLeft& budget_left, Walk& walk, Lift& lift, Coords& coords, RouteSearchStats& stats)
      : meter_(meter), metric_(metric), s_(s), budget_left_(budget_left), walk_(walk), lift_(lift), coords_(coords),
        stats_(stats) {
    while ((std::size_t{2} << max_log_width_) <= static_cast<std::size_t>(s.deform_max_half_width)) ++max_log_width_;
  }

  /// Shortcuts and the band, max_subdivisions times subdivided.
  void band(Chain& c) {
    shortcut(c, budget_left_);
    for (int sub = 0;; ++sub) {
      for (bool moved_any = true; moved_any && budget_left_();) {
        moved_any = false;
        for (std::size_t k = 1; k + 1 < c.corners.size() && budget_left_(); ++k)
          moved_any = relax(c, k, budget_left_) || moved_any;
      }
      shortcut(c, budget_left_);
      if (sub >= s_.max_subdivisions || !budget_left_()) break;
      subdivide(c);
    }
  }

  /// Runs of corners (half-width h a power of two up to deform_max_half_width: 2h - 1 corners) shifted together
  /// by a random vector tapered linearly to 0 at the run's ends (a band corner only moves toward its chord and
  /// cannot slide along an obstacle), kept when every edge of the run holds and the cost drops, then the band at
  /// the run's corners. The shift (deform_scale times half the run's cost) halves whenever fewer than 1 in 10 of
  /// the last deform_patience tries were kept, down to deform_min_scale; at most deform_checks edge checks.
  void deform(Chain& c, std::mt19937_64& rng) {
    const int checks_end = stats_.edge_checks + s_.deform_checks;
    auto left = [&] { return stats_.edge_checks < checks_end && budget_left_(); };
    double scale = s_.deform_scale;
    int since = 0, kept_since = 0;
    while (left() && c.corners.size() >= 3 && scale >= s_.deform_min_scale) {
      if (since >= s_.deform_patience) {
        if (kept_since * 10 < since) scale *= 0.5;
        since = kept_since = 0;
      }
      ++since;
      const std::size_t nc = c.corners.size();
      std::size_t half = 1;  // a power of two up to deform_max_half_width, uniformly
      for (std::size_t r = pick_(rng, Pick::param_type(0, max_log_width_)); r > 0; --r) half *= 2;
      const std::size_t centre = pick_(rng, Pick::param_type(1, nc - 2));
      const std::size_t lo = centre > half ? centre - half + 1 : 1, hi = std::min(nc - 2, centre + half - 1);
      double old = 0.0;
      for (std::size_t k = lo - 1; k <= hi; ++k) old += c.cost[k];
      coords_(c.corners[centre], cx_);
      shift_.resize(cx_.size());
      for (Eigen::Index i = 0; i < shift_.size(); ++i) shift_[i] = normal_(rng);
      shift_ *= scale * old / (2.0 * shift_.norm());
      ++stats_.deform_tried;
      moved_corners_.clear();
      bool ok = true;
      for (std::size_t k = lo; k <= hi && ok; ++k) {
        const double dk = static_cast<double>(k > centre ? k - centre : centre - k);
        coords_(c.corners[k], ca_);
        moved_ = ca_ + (1.0 - dk / static_cast<double>(half)) * shift_;
        ok = lift_(moved_, c.corners[k], q_);
        if (ok) moved_corners_.push_back(q_);
      }
      if (!ok) continue;
      auto corner = [&](std::size_t k) -> const VectorX& {
        return k < lo || k > hi ? c.corners[k] : moved_corners_[k - lo];
      };
      double estimate = 0.0;
      for (std::size_t k = lo - 1; k <= hi; ++k) estimate += meter_.distance(corner(k), corner(k + 1));
      if (estimate >= old - s_.min_gain) continue;
      moved_edges_.resize(hi - lo + 2);
      moved_cost_.resize(hi - lo + 2);
      double total = 0.0;
      std::size_t walked = 0;
      for (std::size_t k = lo - 1; k <= hi && ok && left(); ++k, ++walked) {
        std::vector<VectorX>& e = moved_edges_[k - lo + 1];
        e.clear();
        ok = walk_(corner(k), corner(k + 1), e);
        if (!ok) break;
        e.back() = corner(k + 1);
        moved_cost_[k - lo + 1] = edgeCost(meter_, corner(k), e);
        total += moved_cost_[k - lo + 1];
        ok = k < hi || total < old - s_.min_gain;
      }
      if (!ok || walked != hi - lo + 2) continue;
      for (std::size_t k = lo; k <= hi; ++k) c.corners[k] = moved_corners_[k - lo];
      for (std::size_t k = lo - 1; k <= hi; ++k) {
        std::swap(c.edges[k], moved_edges_[k - lo + 1]);
        c.cost[k] = moved_cost_[k - lo + 1];
      }
      ++kept_since;
      ++stats_.deform_moves;
      for (std::size_t k = std::max<std::size_t>(lo - 1, 1); k <= std::min(hi + 1, nc - 2) && left(); ++k)
        relax(c, k, left);
    }
    shortcut(c, left);
  }

 private:
  using Pick = std::uniform_int_distribution<std::size_t>;

  template <class Left>
  void shortcut(Chain& c, Left&& left) {
    for (std::size_t i = 0; i + 2 < c.corners.size() && left(); ++i) {
      for (std::size_t j = c.corners.size() - 1; j >= i + 2 && left(); --j) {
        double old = 0.0;
        for (std::size_t k = i; k < j; ++k) old += c.cost[k];
        if (meter_.distance(c.corners[i], c.corners[j]) >= old - s_.min_gain) continue;
        e1_.clear();
        if (!walk_(c.corners[i], c.corners[j], e1_)) continue;
        e1_.back() = c.corners[j];
        const double w = edgeCost(meter_, c.corners[i], e1_);
        if (w >= old - s_.min_gain) continue;
        c.corners.erase(c.corners.begin() + static_cast<long>(i) + 1, c.corners.begin() + static_cast<long>(j));
        c.edges.erase(c.edges.begin() + static_cast<long>(i) + 1, c.edges.begin() + static_cast<long>(j));
        c.cost.erase(c.cost.begin() + static_cast<long>(i) + 1, c.cost.begin() + static_cast<long>(j));
        c.edges[i] = e1_;
        c.cost[i] = w;
        ++stats_.relax_shortcuts;
        break;
      }
    }
  }

  template <class Left>
  bool relax(Chain& c, std::size_t k, Left&& left) {
    coords_(c.corners[k - 1], ca_);
    coords_(c.corners[k + 1], cb_);
    coords_(c.corners[k], cx_);
    dab_.resize(ca_.size());
    dax_.resize(ca_.size());
    metric_.difference(ca_, cb_, dab_);
    metric_.difference(ca_, cx_, dax_);
    const double ll = dab_.squaredNorm();
    const double t = ll > 0.0 ? std::clamp(dax_.dot(dab_) / ll, 0.0, 1.0) : 0.0;
    const double old = c.cost[k - 1] + c.cost[k];
    for (double alpha = 1.0; alpha >= s_.min_relax_step && left(); alpha *= 0.5) {
      moved_ = ca_ + dax_ + alpha * (t * dab_ - dax_);
      if (!lift_(moved_, c.corners[k], q_)) continue;
      if (meter_.distance(c.corners[k - 1], q_) + meter_.distance(q_, c.corners[k + 1]) >= old - s_.min_gain) continue;
      e1_.clear();
      e2_.clear();
      if (!walk_(c.corners[k - 1], q_, e1_)) continue;
      e1_.back() = q_;
      if (!left() || !walk_(q_, c.corners[k + 1], e2_)) continue;
      e2_.back() = c.corners[k + 1];
      const double w1 = edgeCost(meter_, c.corners[k - 1], e1_), w2 = edgeCost(meter_, q_, e2_);
      if (w1 + w2 >= old - s_.min_gain) continue;
      c.corners[k] = q_;
      c.edges[k - 1] = e1_;
      c.edges[k] = e2_;
      c.cost[k - 1] = w1;
      c.cost[k] = w2;
      ++stats_.relax_moves;
      return true;
    }
    return false;
  }

  // Splits every edge of 2 or more states at its middle state (free: its states are stored).
  void subdivide(Chain& c) {
    Chain d;
    d.corners.push_back(c.corners.front());
    for (std::size_t k = 0; k < c.edges.size(); ++k) {
      const std::vector<VectorX>& e = c.edges[k];
      if (e.size() >= 2) {
        const std::size_t m = e.size() / 2 - 1;  // e[m] becomes a corner
        d.edges.emplace_back(e.begin(), e.begin() + static_cast<long>(m) + 1);
        d.cost.push_back(edgeCost(meter_, d.corners.back(), d.edges.back()));
        d.corners.push_back(e[m]);
        d.edges.emplace_back(e.begin() + static_cast<long>(m) + 1, e.end());
        d.cost.push_back(edgeCost(meter_, d.corners.back(), d.edges.back()));
      } else {
        d.edges.push_back(e);
        d.cost.push_back(c.cost[k]);
      }
      d.corners.push_back(c.corners[k + 1]);
    }
    c = std::move(d);
    ++stats_.subdivisions;
  }

  const CostMeter& meter_;
  const WeightedWrappedMetric& metric_;
  const RouteSearchSettings& s_;
  BudgetLeft& budget_left_;
  Walk& walk_;
  Lift& lift_;
  Coords& coords_;
  RouteSearchStats& stats_;
  std::vector<VectorX> e1_, e2_, moved_corners_;
  std::vector<std::vector<VectorX>> moved_edges_;
  std::vector<double> moved_cost_;
  Eigen::VectorXd ca_, cb_, cx_, dab_, dax_, moved_, shift_;
  VectorX q_;
  std::normal_distribution<double> normal_;
  Pick pick_;
  std::size_t max_log_width_ = 0;
};

struct Edge {
  int to = 0;
  double cost = 0.0;
  int record = -1;  // index of its check (searchRoute's `checked`), -1 while unchecked
};

}  // namespace

bool routeSearchPays(const BimanualSystem& sys) { return armAngleSolver(sys) != nullptr; }

const char* to_string(PathCost c) {
  switch (c) {
    case PathCost::kCSpace: return "c_space";
    case PathCost::kArmAngle: return "arm_angle";
  }
  return "?";
}

const char* to_string(RouteSearchStatus s) {
  switch (s) {
    case RouteSearchStatus::kImproved: return "improved";
    case RouteSearchStatus::kNotShorter: return "not_shorter";
    case RouteSearchStatus::kNoRoute: return "no_route";
    case RouteSearchStatus::kTimeLimit: return "time_limit";
    case RouteSearchStatus::kEdgeLimit: return "edge_limit";
    case RouteSearchStatus::kNoBudget: return "no_budget";
    case RouteSearchStatus::kTooShort: return "too_short";
    case RouteSearchStatus::kInvalidInput: return "invalid_input";
  }
  return "?";
}

CostMeter::CostMeter(const BimanualSystem& sys, PathCost cost)
    : sys_(&sys), iiwa_(cost == PathCost::kArmAngle ? armAngleSolver(sys) : nullptr) {}

PathCost CostMeter::cost() const { return iiwa_ != nullptr ? PathCost::kArmAngle : PathCost::kCSpace; }

double CostMeter::distance(const VectorX& a, const VectorX& b) const {
  if (iiwa_ == nullptr) return stateDistance(*sys_, a, b);
  const int nL = sys_->leaderDof(), nF = sys_->followerDof();
  double s = 0.0;
  for (int i = 0; i < nL; ++i) {
    const double x = b[i] - a[i];
    const double d = sys_->wraps(i) ? wrapAngle(x) : x;
    s += d * d;
  }
  const double dpsi = wrapAngle(iiwa_->psiAndBranchOf(b.tail(nF)).psi - iiwa_->psiAndBranchOf(a.tail(nF)).psi);
  return std::sqrt(s + dpsi * dpsi);
}

double CostMeter::length(const std::vector<VectorX>& path, std::size_t first, std::size_t last) const {
  double len = 0.0;
  for (std::size_t k = first + 1; k <= last && k < path.size(); ++k) len += distance(path[k - 1], path[k]);
  return len;
}

double CostMeter::length(const std::vector<VectorX>& path) const {
  return path.empty() ? 0.0 : length(path, 0, path.size() - 1);
}

double pathCost(const BimanualSystem& sys, const std::vector<VectorX>& path, PathCost cost) {
  return CostMeter(sys, cost).length(path);
}

RouteSearchStats searchRoute(const BimanualSystem& sys, const BimanualSystem* swapped, std::vector<VectorX>& path,
                             const RouteSearchSettings& s, SystemWorkspace& ws, std::mt19937_64& rng) {
  const auto t0 = Clock::now();
  RouteSearchStats stats;
  const IiwaIkSolver* iiwa = s.cost == PathCost::kArmAngle ? armAngleSolver(sys) : nullptr;
  stats.cost = iiwa != nullptr ? PathCost::kArmAngle : PathCost::kCSpace;
  auto fail = [&](RouteSearchStatus st) {
    stats.status = st;
    return stats;
  };
  const int n = sys.dof(), nL = sys.leaderDof(), nF = sys.followerDof();
  for (const VectorX& q : path)
    if (q.size() != n || !q.allFinite()) return fail(RouteSearchStatus::kInvalidInput);
  if (swapped && (swapped->dof() != n || swapped->leader() != sys.follower()))
    return fail(RouteSearchStatus::kInvalidInput);
  if (!(s.samples >= 0) || !(s.attempts_per_sample >= 1) || !(s.neighbors >= 1) || !(s.informed_factor > 1.0) ||
      !(s.max_edge_checks >= 1) || !(s.alternatives >= 1) || !(s.alternative_penalty >= 1.0) || std::isnan(s.time_limit) ||
      !(s.deform_checks >= 0) || !(s.deform_scale > 0.0) || !(s.deform_min_scale > 0.0) ||
      !(s.deform_max_half_width >= 1) || !(s.deform_patience >= 1))
    return fail(RouteSearchStatus::kInvalidInput);
  if (path.size() < 2) return fail(RouteSearchStatus::kTooShort);
  stats.initial_cost = pathCost(sys, path, stats.cost);
  if (!(s.time_limit > 0.0)) return fail(RouteSearchStatus::kNoBudget);

  const VectorX start = path.front(), goal = path.back();
  const WeightedWrappedMetric metric = costMetric(sys, iiwa);
  const int m = metric.dimension();
  // Roadmap vertices: 0 = start, 1 = goal, then valid samples; C holds their cost coordinates.
  std::vector<VectorX> V{start, goal};
  std::vector<Eigen::VectorXd> C(2);
  costCoordinates(sys, iiwa, start, C[0]);
  costCoordinates(sys, iiwa, goal, C[1]);
  // The informed set: a prolate hyperspheroid in the cost's coordinates with foci start and goal.
  Eigen::VectorXd diff(m);
  metric.difference(C[0], C[1], diff);
  const double dist = diff.norm();
  if (!(dist > 1e-9)) return fail(RouteSearchStatus::kTooShort);
  const double c_max = stats.initial_cost;
  if (!(c_max > dist * (1.0 + 1e-9))) return fail(RouteSearchStatus::kNotShorter);  // already the straight edge
  const Eigen::VectorXd axis = diff / dist;
  const Eigen::VectorXd centre = C[0] + 0.5 * diff;
  // Arm-angle samples are lifted on the branches of the ends.
  int branches[2] = {0, 0};
  int num_branches = 0;
  if (iiwa != nullptr) {
    branches[num_branches++] = iiwa->psiAndBranchOf(start.tail(nF)).branch;
    const int b_goal = iiwa->psiAndBranchOf(goal.tail(nF)).branch;
    if (b_goal != branches[0]) branches[num_branches++] = b_goal;
  }
  auto out_of_time = [&] { return seconds(t0, Clock::now()) > s.time_limit; };

  // Checked edges, kept across rounds (vertex ids are stable: rounds only append).
  struct Checked {
    int state_begin = 0, state_end = 0;
    bool reached = false;
    double cost = 0.0;  // of the stored states, when reached
  };
  std::vector<Checked> checked;
  std::vector<std::pair<int, int>> checked_pairs;  // (from, to) of each check
  std::vector<VectorX> pool;  // emitted states of the edges that reach
  const CostMeter meter(sys, stats.cost);
  // The input path joins the roadmap: a state every `path_spacing` of cost, joined to the previous one by the
  // stored stretch of the path between them. A route then always exists, and the search may mix the two.
  bool path_added = false;
  auto add_path = [&] {
    path_added = true;
    int from = 0;
    double acc = 0.0;
    int run_begin = 0;
    for (std::size_t k = 1; k < path.size(); ++k) {
      acc += meter.distance(path[k - 1], path[k]);
      pool.push_back(path[k]);
      const bool last = k + 1 == path.size();
      if (!last && acc < s.path_spacing) continue;
      int to = 1;
      if (!last) {
        to = static_cast<int>(V.size());
        V.push_back(path[k]);
        C.emplace_back();
        costCoordinates(sys, iiwa, path[k], C.back());
      }
      Checked rec;
      rec.state_begin = run_begin;
      rec.state_end = static_cast<int>(pool.size());
      rec.reached = true;
      rec.cost = acc;
      checked.push_back(rec);
      checked_pairs.push_back({from, to});
      from = to;
      acc = 0.0;
      run_begin = static_cast<int>(pool.size());
    }
    stats.path_vertices = static_cast<int>(V.size()) - 2 - stats.samples;
  };
  std::vector<std::vector<Edge>> adj;
  std::vector<Neighbor> near;
  std::vector<double> g, h;
  std::vector<int> parent, parent_edge, route;
  std::vector<char> avoid;  // vertices of routes already relaxed (alternatives)
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  Eigen::VectorXd u(m), x(m);
  VectorX q_L(nL), seed_F(nF), q_F(nF), q(n);
  // One edge: straight in the arm-angle chart first (its cost is then the graph's), else the planner's
  // interpolation on either chart. Appends the emitted states to `out` (nothing when refused).
  auto walk = [&](const VectorX& from, const VectorX& to, std::vector<VectorX>& out) {
    ++stats.edge_checks;
    const std::size_t size0 = out.size();
    auto keep = [&](const VectorX& st) { out.push_back(st); };
    if (iiwa != nullptr) {
      if (walkArmAngle(sys, *iiwa, from, to, s.interpolation, ws, stats.interpolation, keep)) return true;
      out.resize(size0);
    }
    if (interpolateDual(sys, swapped, from, to, 1.0, s.interpolation, ws, stats.interpolation, keep).reached)
      return true;
    out.resize(size0);
    return false;
  };
  // One round of samples: valid states drawn uniformly from the informed set of diameter factor * dist.
  auto draw = [&](double factor, int count) {
    const double c = factor * dist, a = 0.5 * c, b = 0.5 * std::sqrt(std::max(0.0, c * c - dist * dist));
    const std::size_t wanted = V.size() + static_cast<std::size_t>(count);
    const long max_attempts = stats.attempts + static_cast<long>(count) * s.attempts_per_sample;
    while (V.size() < wanted && stats.attempts < max_attempts) {
      if ((stats.attempts & 63) == 0 && out_of_time()) break;
      ++stats.attempts;
      for (int i = 0; i < m; ++i) u[i] = normal(rng);
      u *= std::pow(uniform(rng), 1.0 / m) / u.norm();  // uniform in the unit ball
      x = centre + b * u + (a - b) * u.dot(axis) * axis;
      bool inside = true;
      for (int i = 0; i < nL && inside; ++i) inside = x[i] >= sys.lower()[i] && x[i] <= sys.upper()[i];
      if (!inside) {
        ++stats.outside_limits;
        continue;
      }
      q_L = x.head(nL);
      const Eigen::Isometry3d target = sys.followerTipTarget(q_L);
      bool lifted = false;
      if (!sys.followerIk().outsideWorkspace(target)) {
        if (iiwa != nullptr) {  // the follower at the sampled arm angle, on a branch of the ends
          for (int k = 0; k < num_branches && !lifted; ++k)
            lifted = iiwa->solve(target, wrapAngle(x[nL]), branches[k], q_F) == IkStatus::kSolved;
        } else {  // the corrector from the sample's follower part
          seed_F = x.tail(nF);
          lifted = sys.followerCorrector().solve(target, seed_F, ws.ik, q_F) == IkStatus::kSolved;
        }
      }
      if (!lifted) {
        ++stats.lift_failures;
        continue;
      }
      q.head(nL) = q_L;
      q.tail(nF) = q_F;
      if (sys.check(q, ws) != StateStatus::kValid) {
        ++stats.invalid;
        continue;
      }
      V.push_back(q);
      C.emplace_back();
      costCoordinates(sys, iiwa, q, C.back());
    }
    stats.samples = static_cast<int>(V.size()) - 2 - stats.path_vertices;
  };
  // Lazy A* over the roadmap (g, h, parent, parent_edge sized to it): the cheapest route over edges not refused
  // (edges at vertices marked in `avoid` cost alternative_penalty times more); its unchecked edges are checked
  // from the start, and the search repeats until a route holds (kImproved, in `route`), none is left (kNoRoute)
  // or a budget runs out.
  auto lazy_search = [&]() -> RouteSearchStatus {
    for (;;) {
      ++stats.searches;
      std::fill(g.begin(), g.end(), std::numeric_limits<double>::infinity());
      std::fill(parent.begin(), parent.end(), -1);
      open = decltype(open)();
      g[0] = 0.0;
      open.push({h[0], 0});
      while (!open.empty()) {
        const auto [f, v] = open.top();
        open.pop();
        if (f > g[static_cast<std::size_t>(v)] + h[static_cast<std::size_t>(v)]) continue;  // stale entry
        if (v == 1) break;
        const auto& edges = adj[static_cast<std::size_t>(v)];
        for (int k = 0; k < static_cast<int>(edges.size()); ++k) {
          const Edge& e = edges[static_cast<std::size_t>(k)];
          if (e.record >= 0 && !checked[static_cast<std::size_t>(e.record)].reached) continue;
          const auto w = static_cast<std::size_t>(e.to);
          const bool penalised = avoid[static_cast<std::size_t>(v)] != 0 || avoid[w] != 0;
          const double cand = g[static_cast<std::size_t>(v)] + (penalised ? s.alternative_penalty : 1.0) * e.cost;
          if (cand < g[w]) {
            g[w] = cand;
            parent[w] = v;
            parent_edge[w] = k;
            open.push({cand + h[w], e.to});
          }
        }
      }
      if (parent[1] < 0) return RouteSearchStatus::kNoRoute;
      route.clear();
      for (int v = 1; v != 0; v = parent[static_cast<std::size_t>(v)]) route.push_back(v);
      route.push_back(0);
      std::reverse(route.begin(), route.end());
      bool holds = true;
      for (std::size_t k = 0; k + 1 < route.size() && holds; ++k) {
        Edge& e = adj[static_cast<std::size_t>(route[k])][static_cast<std::size_t>(parent_edge[static_cast<std::size_t>(route[k + 1])])];
        if (e.record >= 0) continue;  // checked and reaching
        if (stats.edge_checks >= s.max_edge_checks) return RouteSearchStatus::kEdgeLimit;
        if (out_of_time()) return RouteSearchStatus::kTimeLimit;
        Checked rec;
        rec.state_begin = static_cast<int>(pool.size());
        rec.reached = walk(V[static_cast<std::size_t>(route[k])], V[static_cast<std::size_t>(route[k + 1])], pool);
        if (!rec.reached) {
          ++stats.edges_refused;
          pool.resize(static_cast<std::size_t>(rec.state_begin));
          holds = false;
        }
        rec.state_end = static_cast<int>(pool.size());
        if (rec.reached) {
          pool.back() = V[static_cast<std::size_t>(route[k + 1])];  // the target exactly (within the reach tolerance)
          rec.cost = meter.distance(V[static_cast<std::size_t>(route[k])], pool[static_cast<std::size_t>(rec.state_begin)]) +
                     meter.length(pool, static_cast<std::size_t>(rec.state_begin), pool.size() - 1);
          e.cost = rec.cost;
        }
        e.record = static_cast<int>(checked.size());
        checked.push_back(rec);
        checked_pairs.push_back({route[k], route[k + 1]});
      }
      if (holds) return RouteSearchStatus::kImproved;
    }
  };
  // The roadmap over V: k-nearest under the cost (symmetric: an edge of either end's neighbourhood), with the
  // checks made so far; sizes the search arrays.
  auto build_graph = [&] {
  // k-nearest graph under the cost (symmetric: an edge of either end's neighbourhood).
  const int M = static_cast<int>(V.size());
  KdTree tree(metric);
  tree.reserve(static_cast<std::size_t>(M));
  for (int i = 0; i < M; ++i) tree.insert(C[static_cast<std::size_t>(i)]);
  adj.assign(static_cast<std::size_t>(M), {});
  stats.edges = 0;
  auto add = [&](int i, int j, double w) {
    for (const Edge& e : adj[static_cast<std::size_t>(i)])
      if (e.to == j) return;
    Edge e;
    e.to = j;
    e.cost = w;
    adj[static_cast<std::size_t>(i)].push_back(e);
    ++stats.edges;
  };
  for (int i = 0; i < M; ++i) {
    tree.kNearest(C[static_cast<std::size_t>(i)], s.neighbors + 1, near);
    for (const Neighbor& nb : near) {
      const int j = static_cast<int>(nb.index);
      if (j == i) continue;
      add(i, j, nb.distance);
      add(j, i, nb.distance);
    }
  }
  // Edge checks of earlier rounds (the lists are small: a linear lookup per vertex pair).
  // The checks made so far (stored path stretches included) give those edges their true cost.
  for (std::size_t k = 0; k < checked_pairs.size(); ++k) {
    const auto [i, j] = checked_pairs[k];
    add(i, j, 0.0);  // present already unless a path stretch between states that are not neighbours
    for (Edge& e : adj[static_cast<std::size_t>(i)]) {
      if (e.to != j) continue;
      e.record = static_cast<int>(k);
      if (checked[k].reached) e.cost = checked[k].cost;
    }
  }
  g.assign(static_cast<std::size_t>(M), 0.0);
  h.resize(static_cast<std::size_t>(M));
  parent.assign(static_cast<std::size_t>(M), -1);
  parent_edge.assign(static_cast<std::size_t>(M), -1);
  avoid.resize(static_cast<std::size_t>(M), 0);
  for (int i = 0; i < M; ++i) h[static_cast<std::size_t>(i)] = metric.distance(C[static_cast<std::size_t>(i)], C[1]);
  };
  RouteSearchStatus result = RouteSearchStatus::kNoRoute;
  double factor = std::min(s.informed_factor, c_max / dist);
  // Rounds of samples in growing informed sets; when none holds a route, a last search with the input path
  // in the roadmap (it always holds one).
  bool grown_out = false;
  for (int round = 0;; ++round) {
    const bool fallback = round >= s.rounds || grown_out;
    if (fallback && (path_added || !(s.path_spacing > 0.0))) break;
    const auto t_round = Clock::now();
    if (fallback) {
      add_path();
    } else {
      ++stats.rounds;
      stats.factor = factor;
      draw(factor, s.samples);
    }
    const auto t_sampled = Clock::now();
    stats.time_sampling += seconds(t_round, t_sampled);

    build_graph();
    const auto t_graph = Clock::now();
    stats.time_graph += seconds(t_sampled, t_graph);
    result = lazy_search();
    stats.time_search += seconds(t_graph, Clock::now());
    if (result != RouteSearchStatus::kNoRoute || fallback || out_of_time()) break;
    grown_out = factor >= c_max / dist;
    factor = std::min(factor * s.growth, c_max / dist);
  }
  if (result == RouteSearchStatus::kNoRoute && out_of_time()) result = RouteSearchStatus::kTimeLimit;
  if (result != RouteSearchStatus::kImproved) return fail(result);

  // The route as a chain of corners joined by its checked edges, relaxed.
  auto budget_left = [&] { return !out_of_time() && stats.edge_checks < s.max_edge_checks; };
  auto lift_coords = [&](const Eigen::VectorXd& cx, const VectorX& like, VectorX& q_out) {
    for (int i = 0; i < nL; ++i)
      if (!(cx[i] >= sys.lower()[i] && cx[i] <= sys.upper()[i])) return false;
    q_out.resize(n);
    q_out.head(nL) = cx.head(nL);
    const Eigen::Isometry3d target = sys.followerTipTarget(q_out.head(nL));
    if (sys.followerIk().outsideWorkspace(target)) return false;
    if (iiwa != nullptr) {
      if (iiwa->solve(target, wrapAngle(cx[nL]), iiwa->psiAndBranchOf(like.tail(nF)).branch, q_F) != IkStatus::kSolved)
        return false;
      for (int i = 0; i < nF; ++i)  // continuous follower joints in the turn of `like`
        q_F[i] = sys.wraps(nL + i) ? like[nL + i] + wrapAngle(q_F[i] - like[nL + i]) : q_F[i];
    } else {
      seed_F = cx.tail(nF);
      if (sys.followerCorrector().solve(target, seed_F, ws.ik, q_F) != IkStatus::kSolved) return false;
    }
    q_out.tail(nF) = q_F;
    return sys.check(q_out, ws) == StateStatus::kValid;
  };
  auto coords = [&](const VectorX& st, Eigen::VectorXd& out) { costCoordinates(sys, iiwa, st, out); };
  ChainRelaxer relaxer(meter, metric, s, budget_left, walk, lift_coords, coords, stats);
  auto relaxed_route = [&] {
    Chain chain;
    for (std::size_t k = 0; k < route.size(); ++k) {
      chain.corners.push_back(V[static_cast<std::size_t>(route[k])]);
      if (k == 0) continue;
      const Edge& e = adj[static_cast<std::size_t>(route[k - 1])][static_cast<std::size_t>(parent_edge[static_cast<std::size_t>(route[k])])];
      const Checked& rec = checked[static_cast<std::size_t>(e.record)];
      chain.edges.emplace_back(pool.begin() + rec.state_begin, pool.begin() + rec.state_end);
      chain.cost.push_back(rec.cost);
    }
    const auto t_relax = Clock::now();
    if (s.relax) relaxer.band(chain);
    stats.time_relax += seconds(t_relax, Clock::now());
    return chain;
  };
  auto chain_cost = [](const Chain& c) { return std::accumulate(c.cost.begin(), c.cost.end(), 0.0); };
  stats.route_edges = static_cast<int>(route.size()) - 1;
  for (std::size_t k = 1; k < route.size(); ++k)
    stats.cost_graph += checked[static_cast<std::size_t>(
                                    adj[static_cast<std::size_t>(route[k - 1])][static_cast<std::size_t>(parent_edge[static_cast<std::size_t>(route[k])])].record)]
                            .cost;
  std::vector<Chain> candidates;
  candidates.push_back(relaxed_route());
  // Alternatives: routes that avoid the vertices of those found so far, each relaxed.
  for (int alt = 1; alt < s.alternatives && budget_left(); ++alt) {
    for (std::size_t k = 1; k + 1 < route.size(); ++k) avoid[static_cast<std::size_t>(route[k])] = 1;
    if (s.alternative_samples > 0) {  // fresh samples: another roadmap, not only other vertices of this one
      const auto t_draw = Clock::now();
      draw(stats.factor, s.alternative_samples);
      const auto t_drawn = Clock::now();
      stats.time_sampling += seconds(t_draw, t_drawn);
      build_graph();
      stats.time_graph += seconds(t_drawn, Clock::now());
    }
    const auto t_alt = Clock::now();
    const RouteSearchStatus st = lazy_search();
    stats.time_search += seconds(t_alt, Clock::now());
    if (st != RouteSearchStatus::kImproved) break;
    ++stats.alternatives;
    candidates.push_back(relaxed_route());
  }
  // The cheapest candidate wins, then is deformed.
  std::size_t best = 0;
  for (std::size_t k = 1; k < candidates.size(); ++k)
    if (chain_cost(candidates[k]) < chain_cost(candidates[best])) best = k;
  stats.alternatives_kept = static_cast<int>(best > 0);
  Chain chain = std::move(candidates[best]);
  if (s.relax && s.deform_checks > 0) {
    const auto t_deform = Clock::now();
    relaxer.deform(chain, rng);
    stats.time_relax += seconds(t_deform, Clock::now());
  }
  std::vector<VectorX> found{start};
  for (const auto& e : chain.edges) found.insert(found.end(), e.begin(), e.end());
  unwrapPath(sys, found);
  // The last emitted state is the goal within the reach tolerance: end on the input's goal exactly (continuous
  // joints in the turn the route arrives in).
  VectorX last = goal;
  const VectorX& prev = found.size() >= 2 ? found[found.size() - 2] : start;
  for (int i = 0; i < n; ++i)
    if (sys.wraps(i)) last[i] = prev[i] + wrapAngle(goal[i] - prev[i]);
  found.back() = last;
  stats.cost_found = pathCost(sys, found, stats.cost);
  if (!(stats.cost_found < stats.initial_cost)) return fail(RouteSearchStatus::kNotShorter);
  path = std::move(found);
  stats.status = RouteSearchStatus::kImproved;
  return stats;
}

}  // namespace duet
