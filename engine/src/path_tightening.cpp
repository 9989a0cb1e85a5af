#include "duet/engine/path_tightening.hpp"

#include <algorithm>
#include <cmath>

#include "duet/engine/planner.hpp"
#include "duet/kinematics/lie.hpp"

namespace duet {

const char* to_string(TighteningStatus s) {
  switch (s) {
    case TighteningStatus::kConverged: return "converged";
    case TighteningStatus::kTimeLimit: return "time limit";
    case TighteningStatus::kStepLimit: return "step limit";
    case TighteningStatus::kNoBudget: return "no budget";
    case TighteningStatus::kTooShort: return "too short";
    case TighteningStatus::kInvalidInput: return "invalid input";
  }
  return "?";
}

namespace {
using Clock = std::chrono::steady_clock;

// The path as a chain of corners joined by stored edges: seg[k] holds the states after corner[k] up to and
// including corner[k + 1] (its last state is that corner, bitwise), len[k] the edge's length from corner[k].
struct Chain {
  std::vector<VectorX> corner;
  std::vector<std::vector<VectorX>> seg;
  std::vector<double> len;
  [[nodiscard]] std::size_t edges() const { return seg.size(); }
};

class Tightener {
 public:
  Tightener(const BimanualSystem& sys, const BimanualSystem* swapped, const TighteningSettings& s, SystemWorkspace& ws,
            std::mt19937_64& rng, TighteningStats& stats)
      : sys_(sys), swapped_(swapped), s_(s), ws_(ws), rng_(rng), stats_(stats), t0_(Clock::now()) {
    const double budget = std::min(s.time_limit, 1e9);  // seconds; inf would overflow the duration cast
    end_ = t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(budget));
    if (s.deadline < end_) end_ = s.deadline;
  }

  [[nodiscard]] bool out() const { return out_; }

  // Random shortcuts between states of the dense path P (in place).
  void denseShortcuts(std::vector<VectorX>& P, int attempts);
  void greedy(const std::vector<VectorX>& P, Chain& c);
  void relax(Chain& c);
  void randomShortcuts(Chain& c, int attempts);

 private:
  // True (and the status set) once a budget has run out; checked before every edge.
  bool spent() {
    if (out_) return true;
    if (stats_.steps >= s_.max_steps) {
      stats_.status = TighteningStatus::kStepLimit;
      out_ = true;
    } else if (Clock::now() >= end_) {
      stats_.status = TighteningStatus::kTimeLimit;
      out_ = true;
    }
    return out_;
  }
  // One edge a -> b: true when it reaches b on b's representative of the continuous joints; then seg ends in
  // b exactly and len is its length from a.
  bool edge(const VectorX& a, const VectorX& b, std::vector<VectorX>& seg, double& len);
  // The valid state nearest `target` on the manifold: the follower re-solved from the leader part (warm IK
  // seeded with the target's follower part), or on the other chart the leader from the follower part.
  bool project(const VectorX& target, VectorX& out);
  bool validOnEitherChart(const VectorX& q);
  // Moves corner k toward the chord of its neighbours by the fraction alpha; true when kept.
  bool relaxCorner(Chain& c, std::size_t k, double alpha);
  // Joins corners i and j (i + 2 <= j) by one edge when that is shorter; true when kept.
  bool join(Chain& c, std::size_t i, std::size_t j);
  void wrappedDelta(const VectorX& a, const VectorX& b, VectorX& d) const {
    d.resize(a.size());
    for (int i = 0; i < a.size(); ++i) {
      const double x = b[i] - a[i];
      d[i] = sys_.wraps(i) ? wrapAngle(x) : x;
    }
  }

  const BimanualSystem& sys_;
  const BimanualSystem* swapped_;
  const TighteningSettings& s_;
  SystemWorkspace& ws_;
  std::mt19937_64& rng_;
  TighteningStats& stats_;
  Clock::time_point t0_, end_;
  bool out_ = false;
  InterpolationCounters counters_;
  std::vector<VectorX> seg_a_, seg_b_;
  VectorX d_, e_, target_, cand_, part_, sw_;
};

bool Tightener::edge(const VectorX& a, const VectorX& b, std::vector<VectorX>& seg, double& len) {
  if (spent()) return false;
  ++stats_.edges;
  seg.clear();
  const std::uint64_t before = counters_.steps;
  const EdgeOutcome e = interpolateDual(sys_, swapped_, a, b, 1.0, s_.interpolation, ws_, counters_,
                                        [&](const VectorX& q) { seg.push_back(q); }, s_.max_switches);
  stats_.steps += counters_.steps - before;
  if (!e.reached || seg.empty()) return false;
  // A continuous joint that went the short way round lands 2 pi from b's representative: refused, so that
  // the chain stays unwrapped and ends exactly in the input's last state.
  if ((seg.back() - b).cwiseAbs().maxCoeff() > 2.0 * s_.interpolation.reach_tolerance) return false;
  seg.back() = b;
  len = stateDistance(sys_, a, seg.front());
  for (std::size_t k = 1; k < seg.size(); ++k) len += stateDistance(sys_, seg[k - 1], seg[k]);
  return true;
}

bool Tightener::validOnEitherChart(const VectorX& q) {
  const ConstraintResidual r = sys_.residual(q);
  const double tol = sys_.settings().residual_tolerance;
  if (!(r.position_error <= tol && r.rotation_error <= tol)) return false;
  if (sys_.check(q, ws_) == StateStatus::kValid) return true;
  if (!swapped_) return false;
  swapRoles(sys_, q, sw_);
  return swapped_->check(sw_, ws_) == StateStatus::kValid;
}

bool Tightener::project(const VectorX& target, VectorX& out) {
  const int nL = sys_.leaderDof(), nF = sys_.followerDof();
  out = target;
  part_.resize(nF);
  if (sys_.lift(target.head(nL), target.tail(nF), ws_, part_) == IkStatus::kSolved) {
    out.tail(nF) = part_;
    if (validOnEitherChart(out)) return true;
  }
  if (!swapped_) return false;
  out = target;
  part_.resize(nL);
  if (swapped_->lift(target.tail(nF), target.head(nL), ws_, part_) != IkStatus::kSolved) return false;
  out.head(nL) = part_;
  return validOnEitherChart(out);
}

void Tightener::denseShortcuts(std::vector<VectorX>& P, int attempts) {
  std::vector<VectorX> seg;
  // this stage gets a share of the budget only: the later stages shorten more per step once the big
  // detours are gone
  const auto stage_end = t0_ + std::chrono::duration_cast<Clock::duration>((end_ - t0_) * s_.dense_share);
  const double step_cap = s_.dense_share * static_cast<double>(s_.max_steps);
  for (int a = 0; a < attempts && !out(); ++a) {
    if (P.size() < 3 || Clock::now() >= stage_end || static_cast<double>(stats_.steps) >= step_cap) return;
    const std::size_t n = P.size();
    std::size_t i = static_cast<std::size_t>(rng_() % n), j = static_cast<std::size_t>(rng_() % n);
    if (i > j) std::swap(i, j);
    if (j < i + 2) continue;
    const double old = pathLength(sys_, P, i, j);
    if (stateDistance(sys_, P[i], P[j]) >= old - s_.min_gain) continue;
    double len = 0.0;
    if (!edge(P[i], P[j], seg, len) || len >= old - s_.min_gain) continue;
    P.erase(P.begin() + static_cast<std::ptrdiff_t>(i + 1), P.begin() + static_cast<std::ptrdiff_t>(j + 1));
    P.insert(P.begin() + static_cast<std::ptrdiff_t>(i + 1), seg.begin(), seg.end());
    ++stats_.shortcuts;
  }
}

void Tightener::greedy(const std::vector<VectorX>& P, Chain& c) {
  const std::size_t N = P.size();
  std::vector<double> L(N, 0.0);  // cumulative length along P
  for (std::size_t k = 1; k < N; ++k) L[k] = L[k - 1] + stateDistance(sys_, P[k - 1], P[k]);
  c.corner.assign(1, P.front());
  c.seg.clear();
  c.len.clear();
  std::vector<VectorX> best, trial;
  std::size_t i = 0;
  while (i + 1 < N) {
    std::size_t lo = i + 1;  // farthest state known to be joined by a shorter edge
    bool shortcut = false;
    double best_len = 0.0, len = 0.0;
    // The search asks for reach without loss, not gain: a straight stretch of the input is reached at no gain.
    auto joins = [&](std::size_t j) { return edge(P[i], P[j], trial, len) && len <= L[j] - L[i] + 1e-12; };
    std::size_t hi = N;  // nearest state known not to be joined (N: none)
    for (std::size_t step = 2; !out();) {
      const std::size_t j = std::min(i + step, N - 1);
      if (j <= lo) break;
      if (joins(j)) {
        lo = j;
        best.swap(trial);
        best_len = len;
        shortcut = true;
        if (j == N - 1) break;
        step *= 2;
      } else {
        hi = j;
        break;
      }
    }
    // binary search down to a quarter of the reach found (the band relaxes the corner afterwards)
    const auto resolution = std::max<std::size_t>(1, static_cast<std::size_t>(s_.greedy_resolution * static_cast<double>(lo - i)));
    while (hi < N && hi - lo > resolution && !out()) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (joins(mid)) {
        lo = mid;
        best.swap(trial);
        best_len = len;
        shortcut = true;
      } else {
        hi = mid;
      }
    }
    if (out()) {
      // keep the rest of the input as it is: one edge of its own states
      if (shortcut) {
        c.corner.push_back(P[lo]);
        c.seg.push_back(best);
        c.len.push_back(best_len);
        ++stats_.shortcuts;
        i = lo;
      }
      if (i + 1 < N) {
        c.corner.push_back(P.back());
        c.seg.emplace_back(P.begin() + static_cast<std::ptrdiff_t>(i + 1), P.end());
        c.len.push_back(L[N - 1] - L[i]);
      }
      return;
    }
    c.corner.push_back(P[lo]);
    if (shortcut) {
      c.seg.push_back(best);
      c.len.push_back(best_len);
      ++stats_.shortcuts;
    } else {
      c.seg.emplace_back(1, P[lo]);
      c.len.push_back(L[lo] - L[i]);
    }
    i = lo;
  }
}

bool Tightener::relaxCorner(Chain& c, std::size_t k, double alpha) {
  const VectorX& a = c.corner[k - 1];
  const VectorX& x = c.corner[k];
  const VectorX& b = c.corner[k + 1];
  const double old = c.len[k - 1] + c.len[k];
  // Toward the nearest point of the chord a-b (unweighted, wrapped): the move that shortens most for its
  // size. (Toward the neighbours' midpoint, or toward the start-goal line, converged to the same or longer
  // paths on the iiwa shelves.)
  wrappedDelta(a, b, d_);
  wrappedDelta(a, x, e_);
  const double dd = d_.squaredNorm();
  const double t = dd > 0.0 ? std::clamp(e_.dot(d_) / dd, 0.0, 1.0) : 0.0;
  target_ = a + t * d_;  // in a's representative
  wrappedDelta(x, target_, e_);
  target_ = x + alpha * e_;  // in x's representative
  if (!project(target_, cand_)) return false;
  // the edges are at least as long as their chords
  if (stateDistance(sys_, a, cand_) + stateDistance(sys_, cand_, b) >= old - s_.min_gain) return false;
  double la = 0.0, lb = 0.0;
  if (!edge(a, cand_, seg_a_, la)) return false;
  if (la + stateDistance(sys_, cand_, b) >= old - s_.min_gain) return false;
  if (!edge(cand_, b, seg_b_, lb)) return false;
  if (la + lb >= old - s_.min_gain) return false;
  c.corner[k] = cand_;
  c.seg[k - 1].swap(seg_a_);
  c.seg[k].swap(seg_b_);
  c.len[k - 1] = la;
  c.len[k] = lb;
  ++stats_.relaxations;
  return true;
}

bool Tightener::join(Chain& c, std::size_t i, std::size_t j) {
  double old = 0.0;
  for (std::size_t k = i; k < j; ++k) old += c.len[k];
  if (stateDistance(sys_, c.corner[i], c.corner[j]) >= old - s_.min_gain) return false;
  double len = 0.0;
  if (!edge(c.corner[i], c.corner[j], seg_a_, len) || len >= old - s_.min_gain) return false;
  c.seg[i].swap(seg_a_);
  c.len[i] = len;
  const auto first = static_cast<std::ptrdiff_t>(i + 1), last = static_cast<std::ptrdiff_t>(j);
  c.seg.erase(c.seg.begin() + first, c.seg.begin() + last);
  c.len.erase(c.len.begin() + first, c.len.begin() + last);
  c.corner.erase(c.corner.begin() + first, c.corner.begin() + last);
  return true;
}

void Tightener::relax(Chain& c) {
  std::vector<double> alpha;
  for (int round = 0;; ++round) {
    alpha.assign(c.corner.size(), s_.relax_step);
    // sweeps until every interior corner has settled (its step below min_relax_step)
    for (bool moving = true; moving && !out();) {
      moving = false;
      for (std::size_t k = 1; k + 1 < c.corner.size() && !out(); ++k) {
        if (alpha[k] < s_.min_relax_step) continue;
        moving = true;
        // a corner the band has nearly straightened is first tried away
        const double excess = c.len[k - 1] + c.len[k] - stateDistance(sys_, c.corner[k - 1], c.corner[k + 1]);
        if (excess < 0.02 * (c.len[k - 1] + c.len[k]) && join(c, k - 1, k + 1)) {
          ++stats_.removals;
          alpha.erase(alpha.begin() + static_cast<std::ptrdiff_t>(k));
          alpha[k - 1] = std::max(alpha[k - 1], s_.relax_step);
          if (k < alpha.size() - 1) alpha[k] = std::max(alpha[k], s_.relax_step);
          --k;
          continue;
        }
        if (relaxCorner(c, k, alpha[k])) {
          // the neighbours' chords changed
          alpha[k - 1] = std::max(alpha[k - 1], s_.relax_step);
          alpha[k + 1] = std::max(alpha[k + 1], s_.relax_step);
        } else {
          alpha[k] *= 0.5;
        }
      }
      ++stats_.sweeps;
    }
    if (out()) return;
    randomShortcuts(c, s_.random_shortcuts);
    if (out() || round >= s_.max_subdivisions) return;
    // split every edge at its middle state (its states are stored: no new interpolation)
    Chain next;
    next.corner.push_back(c.corner.front());
    bool split = false;
    for (std::size_t k = 0; k < c.edges(); ++k) {
      const std::vector<VectorX>& seg = c.seg[k];
      const VectorX& from = c.corner[k];
      std::size_t m = 0;
      double acc = 0.0, before = 0.0;
      if (seg.size() >= 3) {
        for (std::size_t j = 0; j + 1 < seg.size(); ++j) {
          acc += stateDistance(sys_, j == 0 ? from : seg[j - 1], seg[j]);
          if (acc >= 0.5 * c.len[k]) {
            m = j;
            before = acc;
            break;
          }
        }
      }
      if (m == 0) {
        next.corner.push_back(c.corner[k + 1]);
        next.seg.push_back(seg);
        next.len.push_back(c.len[k]);
        continue;
      }
      split = true;
      next.corner.push_back(seg[m]);
      next.seg.emplace_back(seg.begin(), seg.begin() + static_cast<std::ptrdiff_t>(m + 1));
      next.len.push_back(before);
      next.corner.push_back(c.corner[k + 1]);
      next.seg.emplace_back(seg.begin() + static_cast<std::ptrdiff_t>(m + 1), seg.end());
      next.len.push_back(c.len[k] - before);
    }
    if (!split) return;
    c = std::move(next);
    ++stats_.subdivisions;
  }
}

void Tightener::randomShortcuts(Chain& c, int attempts) {
  for (int a = 0; a < attempts && !out(); ++a) {
    if (c.corner.size() < 3) return;
    const std::size_t n = c.corner.size();
    std::size_t i = static_cast<std::size_t>(rng_() % n), j = static_cast<std::size_t>(rng_() % n);
    if (i > j) std::swap(i, j);
    if (j < i + 2) continue;
    if (join(c, i, j)) ++stats_.shortcuts;
  }
}

}  // namespace

TighteningStats tightenPath(const BimanualSystem& sys, const BimanualSystem* swapped, std::vector<VectorX>& path,
                            const TighteningSettings& s, SystemWorkspace& ws, std::mt19937_64& rng) {
  const auto t0 = Clock::now();
  TighteningStats stats;
  stats.corners = static_cast<int>(path.size());
  for (const VectorX& q : path) {
    if (q.size() != sys.dof()) {  // before any length: pathLength would index past a short state
      stats.status = TighteningStatus::kInvalidInput;
      return stats;
    }
  }
  stats.initial_length = stats.length = pathLength(sys, path);
  if (swapped && (swapped->dof() != sys.dof() || swapped->leader() != sys.follower())) {
    stats.status = TighteningStatus::kInvalidInput;
    return stats;
  }
  if (path.size() < 3) {
    stats.status = TighteningStatus::kTooShort;
    return stats;
  }
  if (!(s.time_limit > 0.0) || s.deadline <= t0 || s.max_steps == 0) {
    stats.status = TighteningStatus::kNoBudget;
    return stats;
  }
  Tightener t(sys, swapped, s, ws, rng, stats);
  Chain c;
  std::vector<VectorX> work;
  if (s.dense_shortcuts > 0) {
    work = path;
    t.denseShortcuts(work, s.dense_shortcuts);
  }
  const std::vector<VectorX>& input = s.dense_shortcuts > 0 ? work : path;
  if (s.greedy && !t.out()) {
    t.greedy(input, c);
  } else {
    c.corner = {input.front(), input.back()};
    c.seg.emplace_back(input.begin() + 1, input.end());
    c.len.push_back(pathLength(sys, input));
  }
  if (!t.out()) {
    if (s.relax && s.interpolation.mode == PredictorMode::kJoint) {
      t.relax(c);
    } else {
      t.randomShortcuts(c, s.random_shortcuts);
    }
  }
  std::vector<VectorX> out;
  std::size_t total = 1;
  for (const auto& seg : c.seg) total += seg.size();
  out.reserve(total);
  out.push_back(c.corner.front());
  for (const auto& seg : c.seg) out.insert(out.end(), seg.begin(), seg.end());
  const double len = pathLength(sys, out);
  if (len < stats.initial_length) {
    path = std::move(out);
    stats.length = len;
  }
  stats.corners = static_cast<int>(c.corner.size());
  stats.time = std::chrono::duration<double>(Clock::now() - t0).count();
  return stats;
}

}  // namespace duet
