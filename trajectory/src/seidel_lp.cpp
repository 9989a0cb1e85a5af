#include "duet/trajectory/seidel_lp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "duet/trajectory/tolerances.hpp"

namespace duet {

const char* to_string(Lp2Status s) {
  switch (s) {
    case Lp2Status::kOptimal: return "optimal";
    case Lp2Status::kInfeasible: return "infeasible";
  }
  return "unknown";
}

namespace {

// Tolerance of a row value p u + q x against a bound: relative to the bound and to the terms' magnitude
// mag = |p u| + |q x| (the rounding of the value), no absolute floor, so that the LP is invariant under a scaling
// of a row or of (u, x) (infinite for an infinite bound: fine).
inline double tolFor(double bound, double mag) {
  return trajectory_tol::kLpFeasibility * (std::abs(bound) + mag);
}

/// Intersects [t_lo, t_hi] with {t : lo <= a t + b <= hi}, where a t + b is a row's value on the line (u, x) =
/// (u0, x0) + t (du, dx), (du, dx) a unit vector, a_mag = |p| + |q| the row's size and b_mag = |p u0| + |q x0| its
/// terms' at t = 0 (solveLp2's rule); false if the row alone is infeasible (parallel to the line relative to its
/// size, and its value outside [lo, hi]). Updates which row bounds each side.
inline bool clipLine(double a, double b, double a_mag, double b_mag, double lo, double hi, int row, double& t_lo,
                     double& t_hi, int& lo_row, int& hi_row) {
  if (std::abs(a) <= 1e-13 * a_mag) return b >= lo - tolFor(lo, b_mag) && b <= hi + tolFor(hi, b_mag);
  double t1 = (lo - b) / a;  // may be -inf/+inf when lo is infinite
  double t2 = (hi - b) / a;
  if (a < 0.0) std::swap(t1, t2);
  if (t1 > t_lo) {
    t_lo = t1;
    lo_row = row;
  }
  if (t2 < t_hi) {
    t_hi = t2;
    hi_row = row;
  }
  return true;
}
/// clipLine for the row lo <= p u + q x <= hi.
inline bool clipRow(double p, double q, double lo, double hi, int row, double u0, double x0, double du, double dx,
                    double& t_lo, double& t_hi, int& lo_row, int& hi_row) {
  const double pu = p * u0;
  const double qx = q * x0;
  return clipLine(p * du + q * dx, pu + qx, std::abs(p) + std::abs(q), std::abs(pu) + std::abs(qx), lo, hi, row,
                  t_lo, t_hi, lo_row, hi_row);
}

}  // namespace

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
    if (val > lp.hi[k] + tolFor(lp.hi[k], mag)) {
      target = lp.hi[k];
    } else if (val < lp.lo[k] - tolFor(lp.lo[k], mag)) {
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
