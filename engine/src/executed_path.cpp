#include "duet/engine/executed_path.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace duet {

namespace {
// Re-solves the arm of `chart` in q (into `out`); the correction (rad, inf norm), or infinity on failure.
double resolve(const BimanualSystem& sys, const BimanualSystem* swapped, const Eigen::Ref<const Eigen::VectorXd>& q,
               ProjectionChart chart, SystemWorkspace& ws, VectorX& out) {
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  if (chart == ProjectionChart::kFollower) {
    out.resize(nF);
    if (sys.lift(q.head(nL), q.tail(nF), ws, out) != IkStatus::kSolved) return std::numeric_limits<double>::infinity();
    return (out - q.tail(nF)).cwiseAbs().maxCoeff();
  }
  if (swapped == nullptr) return std::numeric_limits<double>::infinity();
  out.resize(nL);
  if (swapped->lift(q.tail(nF), q.head(nL), ws, out) != IkStatus::kSolved) return std::numeric_limits<double>::infinity();
  return (out - q.head(nL)).cwiseAbs().maxCoeff();
}

void apply(const BimanualSystem& sys, ProjectionChart chart, const VectorX& part, Eigen::Ref<Eigen::VectorXd> q) {
  if (chart == ProjectionChart::kFollower) q.tail(sys.followerDof()) = part;
  else q.head(sys.leaderDof()) = part;
}

ProjectionChart otherChart(ProjectionChart c) {
  return c == ProjectionChart::kFollower ? ProjectionChart::kLeader : ProjectionChart::kFollower;
}
}  // namespace

bool projectOnManifold(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                       SystemWorkspace& ws, ProjectionChart& chart, double max_shift, double singular_margin) {
  if (singular_margin > 0.0 && swapped != nullptr) {
    // The re-solved arm near its singular set, the other regular: drive the singular arm instead.
    const int nL = sys.leaderDof(), nF = sys.followerDof();
    const bool follower_singular = sys.followerWithinSingularMargin(q.tail(nF), singular_margin, ws);
    const bool leader_singular = swapped->followerWithinSingularMargin(q.head(nL), singular_margin, ws);
    if (chart == ProjectionChart::kFollower && follower_singular && !leader_singular) chart = ProjectionChart::kLeader;
    else if (chart == ProjectionChart::kLeader && leader_singular && !follower_singular) chart = ProjectionChart::kFollower;
  }
  VectorX cur, alt;
  const double move = resolve(sys, swapped, q, chart, ws, cur);
  // Up to kChartSwitchCorrection the current chart stays whatever the other one would do: no second solve.
  if (move <= kChartSwitchCorrection || (swapped == nullptr && move <= max_shift)) {
    apply(sys, chart, cur, q);
    return true;
  }
  const ProjectionChart other = otherChart(chart);
  const double move_other = swapped == nullptr ? std::numeric_limits<double>::infinity()
                                               : resolve(sys, swapped, q, other, ws, alt);
  const bool stay = move <= max_shift && !(move > kChartSwitchCorrection && move_other <= 0.1 * move);
  if (stay) {
    apply(sys, chart, cur, q);
    return true;
  }
  if (!(move_other <= max_shift)) return false;
  chart = other;
  apply(sys, chart, alt, q);
  return true;
}

bool projectOnChart(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                    SystemWorkspace& ws, ProjectionChart& chart, double max_shift) {
  VectorX part;
  if (resolve(sys, swapped, q, chart, ws, part) <= max_shift) {
    apply(sys, chart, part, q);
    return true;
  }
  const ProjectionChart other = otherChart(chart);
  if (!(resolve(sys, swapped, q, other, ws, part) <= max_shift)) return false;
  chart = other;
  apply(sys, chart, part, q);
  return true;
}

void refineProjection(const BimanualSystem& sys, const BimanualSystem* swapped, ProjectionChart chart,
                      Eigen::Ref<Eigen::VectorXd> q, SystemWorkspace& ws) {
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  if (chart == ProjectionChart::kFollower) {
    VectorX part = q.tail(nF);
    sys.refineLift(q.head(nL), part, ws);
    q.tail(nF) = part;
  } else if (swapped != nullptr) {
    VectorX part = q.head(nL);
    swapped->refineLift(q.tail(nF), part, ws);
    q.head(nL) = part;
  }
}

bool projectMotion(const BimanualSystem& sys, const BimanualSystem* swapped, ProjectionChart chart,
                   const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& xd,
                   const Eigen::Ref<const Eigen::VectorXd>& xdd, const Eigen::Ref<const Eigen::VectorXd>& q,
                   Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd) {
  const bool follower = chart == ProjectionChart::kFollower;
  if (!follower && swapped == nullptr) return false;
  qd = xd;
  qdd = xdd;
  if (xd.cwiseAbs().maxCoeff() == 0.0 && xdd.cwiseAbs().maxCoeff() == 0.0) return true;  // at rest
  // In the chart's own system the kept arm leads and the re-solved arm follows.
  const BimanualSystem& chart_sys = follower ? sys : *swapped;
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  const int offset = follower ? nL : 0;  // the re-solved arm's block in q
  const int m = follower ? nF : nL;
  const int kept = follower ? 0 : nL;    // the kept arm's block
  const int nk = follower ? nL : nF;
  VectorX v(m), a(m);
  if (!chart_sys.liftMotion(q.segment(kept, nk), xd.segment(kept, nk), xdd.segment(kept, nk), q.segment(offset, m),
                            x.segment(offset, m), xd.segment(offset, m), xdd.segment(offset, m), v, a))
    return false;
  qd.segment(offset, m) = v;
  qdd.segment(offset, m) = a;
  return true;
}

ExecutedPathReport buildExecutedPath(const BimanualSystem& sys, const BimanualSystem* swapped,
                                     const Eigen::Ref<const Eigen::MatrixXd>& waypoints, double step,
                                     SystemWorkspace& ws, PathSpline& out, double max_shift) {
  ExecutedPathReport rep;
  PathSpline planned;
  const PathStatus ps = planned.build(waypoints);
  if (ps == PathStatus::kZeroLength && out.build(waypoints) == PathStatus::kZeroLength) {
    rep.samples = 1;  // a path that stays in place: the spline is its single state
    return rep;
  }
  if (ps != PathStatus::kOk) {
    rep.failure = ExecutedPathFailure::kSpline;
    rep.message = std::string("path spline: ") + to_string(ps);
    return rep;
  }
  if (!(step > 0.0) || !std::isfinite(step)) {
    rep.failure = ExecutedPathFailure::kSpline;
    rep.message = "resampling step " + std::to_string(step) + " is not a finite value > 0";
    return rep;
  }
  const int n = sys.dof();
  const auto knots = planned.knots();
  std::vector<double> params;
  std::vector<char> at_knot;
  for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
    const int m = std::max(1, static_cast<int>(std::ceil((knots[k + 1] - knots[k]) / step)));
    for (int i = 0; i < m; ++i) {
      params.push_back(knots[k] + (knots[k + 1] - knots[k]) * i / m);
      at_knot.push_back(i == 0);
    }
  }
  params.push_back(knots.back());
  at_knot.push_back(1);
  Eigen::MatrixXd points(n, static_cast<Eigen::Index>(params.size()));
  Eigen::VectorXd q(n), prev_move = Eigen::VectorXd::Zero(n);
  const int last = static_cast<int>(params.size()) - 1;
  Eigen::Index column = 0;  // the waypoint of the current knot (duplicates were dropped by the spline)
  ProjectionChart chart = ProjectionChart::kFollower;
  for (int i = 0; i <= last; ++i) {
    const double s = params[static_cast<std::size_t>(i)];
    if (at_knot[static_cast<std::size_t>(i)]) {
      // The planner's states are on the manifold already: keep them bit for bit.
      planned.position(s, q);
      while (column + 1 < waypoints.cols() && (waypoints.col(column) - q).cwiseAbs().maxCoeff() > 1e-9) ++column;
      if ((waypoints.col(column) - q).cwiseAbs().maxCoeff() <= 1e-9) q = waypoints.col(column);
      points.col(i) = q;
      prev_move.setZero();
      rep.charts.push_back(chart);
      ++rep.samples;
      continue;
    }
    planned.position(s, q);
    const Eigen::VectorXd before = q;
    if (!projectOnManifold(sys, swapped, q, ws, chart, max_shift, kExecutedSingularMargin)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the executed path cannot be put on the constraint at s = %.6g of %.6g rad", s,
                    planned.length());
      rep.failure = ExecutedPathFailure::kProjection;
      rep.message = buf;
      return rep;
    }
    const Eigen::VectorXd move = q - before;
    rep.max_correction = std::max(rep.max_correction, move.cwiseAbs().maxCoeff());
    if ((move - prev_move).cwiseAbs().maxCoeff() > max_shift) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the executed path changes branch at s = %.6g of %.6g rad", s, planned.length());
      rep.failure = ExecutedPathFailure::kBranchChange;
      rep.message = buf;
      return rep;
    }
    prev_move = move;
    if (chart == ProjectionChart::kLeader) ++rep.leader_resolved;
    rep.charts.push_back(chart);
    points.col(i) = q;
    ++rep.samples;
  }
  PathStatus st = out.build(points);
  // The motion executed between two knots is the projection of the spline there, on the knot's chart. Near the
  // singular set of the arm it re-solves, the spline's tiny deviation from the constraint comes back amplified,
  // so the projected motion is no longer the spline the retimer bounds. Where the midpoint's correction is above
  // kExecutedMidpointCorrection the projected midpoint becomes a knot, until none is (each halving cuts the
  // cubic's deviation by about 16).
  for (int round = 0; st == PathStatus::kOk && round < kExecutedRefinementRounds; ++round) {
    const auto ks = out.knots();
    if (ks.size() != static_cast<std::size_t>(points.cols()) || rep.charts.size() != ks.size()) break;
    Eigen::VectorXd x(n);
    std::vector<std::pair<Eigen::Index, ProjectionChart>> split;
    std::vector<Eigen::VectorXd> mids;
    for (std::size_t k = 0; k + 1 < ks.size(); ++k) {
      if (ks[k + 1] - ks[k] < 2.0 * kExecutedMinKnotSpacing) continue;
      out.position(0.5 * (ks[k] + ks[k + 1]), x);
      Eigen::VectorXd qm = x;
      ProjectionChart c = rep.charts[k];
      if (projectOnChart(sys, swapped, qm, ws, c, max_shift) &&
          (qm - x).cwiseAbs().maxCoeff() <= kExecutedMidpointCorrection)
        continue;
      // The new knot is projected as the resampled points were (its chart may leave a singular arm).
      qm = x;
      c = rep.charts[k];
      if (!projectOnManifold(sys, swapped, qm, ws, c, max_shift, kExecutedSingularMargin))
        continue;  // nothing better to insert; the acceptance judges the samples there
      split.emplace_back(static_cast<Eigen::Index>(k), c);
      mids.push_back(qm);
    }
    if (split.empty()) break;
    Eigen::MatrixXd refined(n, points.cols() + static_cast<Eigen::Index>(split.size()));
    std::vector<ProjectionChart> charts;
    charts.reserve(static_cast<std::size_t>(refined.cols()));
    Eigen::Index col = 0;
    std::size_t next = 0;
    for (Eigen::Index k = 0; k < points.cols(); ++k) {
      refined.col(col++) = points.col(k);
      charts.push_back(rep.charts[static_cast<std::size_t>(k)]);
      if (next < split.size() && split[next].first == k) {
        refined.col(col++) = mids[next];
        charts.push_back(split[next].second);
        ++next;
      }
    }
    points = std::move(refined);
    rep.charts = std::move(charts);
    rep.samples = static_cast<int>(points.cols());
    rep.refined_knots += static_cast<int>(split.size());
    st = out.build(points);
  }
  if (st != PathStatus::kOk) {
    rep.failure = ExecutedPathFailure::kSpline;
    rep.message = std::string("executed path spline: ") + to_string(st);
  }
  return rep;
}

}  // namespace duet
