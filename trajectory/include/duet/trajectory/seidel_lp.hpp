#pragma once
/// A deterministic Seidel-style incremental solver for 2-variable linear programs with two-sided rows
///   maximize  c_u u + c_x x   subject to  lo_k <= p_k u + q_k x <= hi_k  (k < count),
///             u_lo <= u <= u_hi,  x_lo <= x <= x_hi  (a bounding box, so the optimum is finite).
/// Seidel, "Small-dimensional linear programming and convex hulls made easy", DCG 1991; no randomization: rows
/// are taken in the caller's order, so putting the rows that were active at the previous TOPP-RA stage first
/// (warm start) makes almost every later row a two-multiply check. Allocation-free.
/// Thread-safety: pure function.

namespace duet {

/// Outcome of solveLp2.
enum class Lp2Status { kOptimal, kInfeasible };
/// Short name of an Lp2Status.
const char* to_string(Lp2Status s);

/// A 2-variable LP. Row arrays are caller-owned, each of length count; lo may be -inf, hi may be +inf.
struct Lp2Problem {
  double c_u = 0.0;  ///< objective coefficient of u
  double c_x = 0.0;  ///< objective coefficient of x
  double u_lo = 0.0, u_hi = 0.0, x_lo = 0.0, x_hi = 0.0;  ///< bounding box (finite, lo <= hi)
  const double* p = nullptr;   ///< u coefficients
  const double* q = nullptr;   ///< x coefficients
  const double* lo = nullptr;  ///< lower bounds
  const double* hi = nullptr;  ///< upper bounds
  int count = 0;               ///< number of rows
};

/// Optimum of a 2-variable LP. active[] are row indices that fix the optimum (-1: a box side or none).
struct Lp2Result {
  Lp2Status status = Lp2Status::kInfeasible;
  double u = 0.0;
  double x = 0.0;
  int active[2] = {-1, -1};
  int failed_row = -1;  ///< on kInfeasible: the row whose addition emptied the feasible set
};

/// Solves the LP; rows are added in index order. Feasibility tolerance: trajectory_tol::kLpFeasibility relative
/// to |bound| + |p u| + |q x| of each row, with no absolute floor, so that scaling a row, or u and x together,
/// scales the tolerance with it (the retimer's x = sdot^2 scales with the limits squared). Allocation-free.
[[nodiscard]] Lp2Result solveLp2(const Lp2Problem& lp);

}  // namespace duet
