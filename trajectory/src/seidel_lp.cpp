#include "duet/trajectory/seidel_lp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "duet/trajectory/tolerances.hpp"
#include "lp_rows.hpp"

namespace duet {

const char* to_string(Lp2Status s) {
  switch (s) {
    case Lp2Status::kOptimal: return "optimal";
    case Lp2Status::kInfeasible: return "infeasible";
  }
  return "unknown";
}

using lp_rows::clipLine;
using lp_rows::clipRow;

Lp2Result solveLp2(const Lp2Problem& lp) {
  Lp2Result res;
  // Optimum of the box alone (any optimal point is fine for Seidel's argument: if the current optimum violates
  // a new row, some optimum of the enlarged problem lies on that row's boundary line).
  double u = lp.c_u > 0.0 ? lp.u_hi : (lp.c_u < 0.0 ? lp.u_lo : std::clamp(0.0, lp.u_lo, lp.u_hi));
  double x = lp.c_x > 0.0 ? lp.x_hi : (lp.c_x < 0.0 ? lp.x_lo : std::clamp(0.0, lp.x_lo, lp.x_hi));
  int act0 = -1;
  int act1 = -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < lp.count; ++k) {
    const double pk = lp.p[k];
    const double qk = lp.q[k];
    const double pu = pk * u;
    const double qx = qk * x;
    const double val = pu + qx;
    const double mag = std::abs(pu) + std::abs(qx);
    double target;
    if (val > lp.hi[k] + lp_rows::tolerance(lp.hi[k], mag)) {
      target = lp.hi[k];
    } else if (val < lp.lo[k] - lp_rows::tolerance(lp.lo[k], mag)) {
      target = lp.lo[k];
    } else {
      continue;
    }
    const double nn = pk * pk + qk * qk;
    if (nn <= trajectory_tol::kLpTinyNormal || !std::isfinite(target)) {
      res.failed_row = k;
      return res;
    }
    // Line p u + q x = target: point y0 closest to the origin, unit direction d.
    const double inv_norm = 1.0 / std::sqrt(nn);
    const double u0 = pk * target / nn;
    const double x0 = qk * target / nn;
    const double du = -qk * inv_norm;
    const double dx = pk * inv_norm;
    double t_lo = -kInf;
    double t_hi = kInf;
    int lo_row = -1;
    int hi_row = -1;
    bool ok = clipLine(du, u0, 1.0, std::abs(u0), lp.u_lo, lp.u_hi, -1, t_lo, t_hi, lo_row, hi_row) &&
              clipLine(dx, x0, 1.0, std::abs(x0), lp.x_lo, lp.x_hi, -1, t_lo, t_hi, lo_row, hi_row);
    for (int j = 0; ok && j < k; ++j) {
      ok = clipRow(lp.p[j], lp.q[j], lp.lo[j], lp.hi[j], j, u0, x0, du, dx, t_lo, t_hi, lo_row, hi_row);
    }
    // Relative to the line's distance from the origin and the ends, in the units of (u, x).
    const double slack =
        trajectory_tol::kLpFeasibility * (std::abs(u0) + std::abs(x0) + std::abs(t_lo) + std::abs(t_hi));
    if (!ok || !(t_lo <= t_hi + slack)) {
      res.failed_row = k;
      return res;
    }
    const double cd = lp.c_u * du + lp.c_x * dx;
    double t;
    int other;
    if (t_lo > t_hi) {  // within slack: a single (numerically fuzzy) point
      t = 0.5 * (t_lo + t_hi);
      other = hi_row;
    } else if (cd > 0.0) {
      t = t_hi;
      other = hi_row;
    } else if (cd < 0.0) {
      t = t_lo;
      other = lo_row;
    } else {
      t = std::isfinite(t_lo) && std::isfinite(t_hi) ? 0.5 * (t_lo + t_hi) : std::clamp(0.0, t_lo, t_hi);
      other = -1;
    }
    u = u0 + t * du;
    x = x0 + t * dx;
    act0 = k;
    act1 = other;
  }
  res.status = Lp2Status::kOptimal;
  res.u = u;
  res.x = x;
  res.active[0] = act0;
  res.active[1] = act1;
  return res;
}

}  // namespace duet
