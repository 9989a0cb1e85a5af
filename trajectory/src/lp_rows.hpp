#pragma once
// Internal to the trajectory module: one home for how a two-sided LP row lo <= p u + q x <= hi is tested and
// clipped against a line, shared by solveLp2 (seidel_lp.cpp) and TOPP-RA's own stage solves (toppra.cpp).
#include <cmath>
#include <utility>

#include "duet/trajectory/tolerances.hpp"

namespace duet::lp_rows {

// The feasibility tolerance of a row value p u + q x against a bound: relative to the bound and to the terms'
// magnitude mag = |p u| + |q x| (the rounding of the value), with no absolute floor, so that the LP is invariant
// under a scaling of a row or of (u, x) (an absolute floor made rows in units of x tolerate violations far
// larger than themselves under tiny limits). Infinite for an infinite bound: fine.
inline double tolerance(double bound, double mag) { return trajectory_tol::kLpFeasibility * (std::abs(bound) + mag); }

// Intersects [t_lo, t_hi] with {t : lo <= a t + b <= hi}, where a t + b is a row's value on the line (u, x) =
// (u0, x0) + t (du, dx), (du, dx) a unit vector, a_mag = |p| + |q| the row's size and b_mag = |p u0| + |q x0| its
// terms' at t = 0; false if the row alone is infeasible (parallel to the line relative to its size, and its
// value outside [lo, hi]). Updates which row bounds each side.
inline bool clipLine(double a, double b, double a_mag, double b_mag, double lo, double hi, int row, double& t_lo,
                     double& t_hi, int& lo_row, int& hi_row) {
  if (std::abs(a) <= 1e-13 * a_mag) return b >= lo - tolerance(lo, b_mag) && b <= hi + tolerance(hi, b_mag);
  const double ia = 1.0 / a;
  double t1 = (lo - b) * ia;  // may be -inf/+inf when lo is infinite
  double t2 = (hi - b) * ia;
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

// clipLine for the row lo <= p u + q x <= hi.
inline bool clipRow(double p, double q, double lo, double hi, int row, double u0, double x0, double du, double dx,
                    double& t_lo, double& t_hi, int& lo_row, int& hi_row) {
  const double pu = p * u0;
  const double qx = q * x0;
  return clipLine(p * du + q * dx, pu + qx, std::abs(p) + std::abs(q), std::abs(pu) + std::abs(qx), lo, hi, row,
                  t_lo, t_hi, lo_row, hi_row);
}

}  // namespace duet::lp_rows
