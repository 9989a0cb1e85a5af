#include "duet/engine/executed_path.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace duet {

bool projectOnManifold(const BimanualSystem& sys, const BimanualSystem* swapped, Eigen::Ref<Eigen::VectorXd> q,
                       SystemWorkspace& ws, double max_shift) {
  const int nL = sys.leaderDof(), nF = sys.followerDof();
  const VectorX q_L = q.head(nL);
  const VectorX seed_F = q.tail(nF);
  VectorX out_F(nF);
  double move_F = std::numeric_limits<double>::infinity();
  if (sys.lift(q_L, seed_F, ws, out_F) == IkStatus::kSolved) move_F = (out_F - seed_F).cwiseAbs().maxCoeff();
  if (move_F <= kNegligibleCorrection || swapped == nullptr) {
    if (!(move_F <= max_shift)) return false;
    q.tail(nF) = out_F;
    return true;
  }
  VectorX out_L(nL);
  double move_L = std::numeric_limits<double>::infinity();
  if (swapped->lift(seed_F, q_L, ws, out_L) == IkStatus::kSolved) move_L = (out_L - q_L).cwiseAbs().maxCoeff();
  const bool use_F = move_F <= max_shift && !(move_L < 0.5 * move_F);
  if (use_F) {
    q.tail(nF) = out_F;
    return true;
  }
  if (!(move_L <= max_shift)) return false;
  q.head(nL) = out_L;
  return true;
}

ExecutedPathReport buildExecutedPath(const BimanualSystem& sys, const BimanualSystem* swapped,
                                     const Eigen::Ref<const Eigen::MatrixXd>& waypoints, double step,
                                     SystemWorkspace& ws, PathSpline& out, double max_shift) {
  ExecutedPathReport rep;
  PathSpline planned;
  const PathStatus ps = planned.build(waypoints);
  if (ps != PathStatus::kOk) {
    rep.message = std::string("path spline: ") + to_string(ps);
    if (ps == PathStatus::kZeroLength) {
      rep.ok = out.build(waypoints) == PathStatus::kZeroLength;
      rep.samples = 1;
    }
    return rep;
  }
  if (!(step > 0.0) || !std::isfinite(step)) {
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
  for (int i = 0; i <= last; ++i) {
    const double s = params[static_cast<std::size_t>(i)];
    if (at_knot[static_cast<std::size_t>(i)]) {
      // The planner's states are on the manifold already: keep them bit for bit.
      planned.position(s, q);
      while (column + 1 < waypoints.cols() && (waypoints.col(column) - q).cwiseAbs().maxCoeff() > 1e-9) ++column;
      if ((waypoints.col(column) - q).cwiseAbs().maxCoeff() <= 1e-9) q = waypoints.col(column);
      points.col(i) = q;
      prev_move.setZero();
      ++rep.samples;
      continue;
    }
    planned.position(s, q);
    const Eigen::VectorXd before = q;
    if (!projectOnManifold(sys, swapped, q, ws, max_shift)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the executed path cannot be put on the constraint at s = %.6g of %.6g rad", s,
                    planned.length());
      rep.message = buf;
      return rep;
    }
    const Eigen::VectorXd move = q - before;
    rep.max_correction = std::max(rep.max_correction, move.cwiseAbs().maxCoeff());
    if ((move - prev_move).cwiseAbs().maxCoeff() > max_shift) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the executed path changes branch at s = %.6g of %.6g rad", s, planned.length());
      rep.message = buf;
      return rep;
    }
    prev_move = move;
    if ((q.tail(sys.followerDof()) - before.tail(sys.followerDof())).cwiseAbs().maxCoeff() == 0.0) ++rep.leader_resolved;
    points.col(i) = q;
    ++rep.samples;
  }
  const PathStatus st = out.build(points);
  if (st != PathStatus::kOk) {
    rep.message = std::string("executed path spline: ") + to_string(st);
    return rep;
  }
  rep.ok = true;
  return rep;
}

}  // namespace duet
