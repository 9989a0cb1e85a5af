#include "duet/trajectory/toppra.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "duet/trajectory/seidel_lp.hpp"
#include "duet/trajectory/tolerances.hpp"

namespace duet {

const char* to_string(Discretization d) {
  switch (d) {
    case Discretization::kCollocation: return "collocation";
    case Discretization::kInterpolation: return "interpolation";
  }
  return "unknown";
}

const char* to_string(GridMode g) {
  switch (g) {
    case GridMode::kKnots: return "knots";
    case GridMode::kUniform: return "uniform";
  }
  return "unknown";
}

const char* to_string(ToppraStatus s) {
  switch (s) {
    case ToppraStatus::kOk: return "ok";
    case ToppraStatus::kZeroLengthPath: return "zero-length path";
    case ToppraStatus::kInvalidInput: return "invalid input";
    case ToppraStatus::kInfeasibleAtStage: return "infeasible at stage";
    case ToppraStatus::kStalledAtStage: return "stalled at stage";
  }
  return "unknown";
}

const char* to_string(InvalidInputReason r) {
  switch (r) {
    case InvalidInputReason::kNone: return "none";
    case InvalidInputReason::kPathNotBuilt: return "path not built";
    case InvalidInputReason::kDimensionMismatch: return "limit size differs from path dof";
    case InvalidInputReason::kNonFiniteLimit: return "non-finite limit";
    case InvalidInputReason::kNonPositiveLimit: return "non-positive limit";
    case InvalidInputReason::kTooFewGridpoints: return "too few gridpoints (need >= 3)";
    case InvalidInputReason::kBadSafetyFactor: return "safety factor not in (0, 1]";
  }
  return "unknown";
}

void ToppraWorkspace::reserve(int max_gridpoints) {
  if (max_gridpoints <= capacity_) return;
  const auto n = static_cast<std::size_t>(max_gridpoints);
  for (auto* v : {&alpha_, &beta_}) v->reserve(n * kMaxDof);
  for (auto* v : {&s_, &xv_, &xm_, &hi_, &x_, &u_, &sdot_, &t_}) v->reserve(n);
  const auto rows = static_cast<std::size_t>(2 * kMaxDof + 2);
  for (auto* v : {&rp_, &rq_, &rlo_, &rhi_}) v->reserve(rows);
  rid_.reserve(rows);
  capacity_ = max_gridpoints;
}

void ToppraWorkspace::resize(int gridpoints, int dof) {
  reserve(gridpoints);
  const auto n = static_cast<std::size_t>(gridpoints);
  alpha_.resize(n * static_cast<std::size_t>(dof));
  beta_.resize(n * static_cast<std::size_t>(dof));
  for (auto* v : {&s_, &xv_, &xm_, &hi_, &x_, &u_, &sdot_, &t_}) v->resize(n);
  const auto rows = static_cast<std::size_t>(2 * dof + 2);
  for (auto* v : {&rp_, &rq_, &rlo_, &rhi_}) v->resize(rows);
  rid_.resize(rows);
}

int Toppra::resolution(const PathSpline& path) const {
  if (settings_.num_gridpoints != 0) return settings_.num_gridpoints;
  const int segs = std::max(1, static_cast<int>(path.knots().size()) - 1);
  return std::clamp(ToppraSettings::kAutoPerSegment * segs + 1, ToppraSettings::kAutoMinGridpoints,
                    ToppraSettings::kAutoMaxGridpoints);
}

double Toppra::fillDensity(const PathSpline& path) const {
  const auto knots = static_cast<long long>(path.knots().size());
  long long intervals = resolution(path) - 1;  // D: the uniform grid's interval count, spacing L / D
  if (settings_.num_gridpoints == 0) {
    // Automatic: sum_k ceil(h_k D / L) < D + knots - 1, so D <= cap - knots keeps the count <= cap.
    intervals = std::min(intervals, ToppraSettings::kAutoMaxGridpoints - knots);
    if (intervals < 1) return 0.0;  // more knots than the cap: the knots only
  }
  return static_cast<double>(intervals) / path.length();
}

namespace {

// Intervals of the knot grid in a segment of length h at density intervals per unit of s: ceil(h * density), at
// least 1. The 1e-9 keeps an exact multiple of the spacing from getting an extra interval by rounding.
long long segmentIntervals(double h, double density) {
  const double m = std::ceil(h * density - 1e-9);
  if (!(m >= 1.0)) return 1;
  return m > 1e9 ? 1000000000LL : static_cast<long long>(m);
}

}  // namespace

int Toppra::gridpointCount(const PathSpline& path) const {
  if (path.length() <= trajectory_tol::kZeroLength) return 1;
  const int b = resolution(path);
  if (settings_.grid == GridMode::kUniform || b < 3) return b;
  const double density = fillDensity(path);
  const auto knots = path.knots();
  long long count = 1;
  for (std::size_t k = 0; k + 1 < knots.size(); ++k) count += segmentIntervals(knots[k + 1] - knots[k], density);
  return static_cast<int>(std::min<long long>(count, std::numeric_limits<int>::max()));
}

namespace {

ToppraResult invalid(InvalidInputReason r, int joint = -1) {
  ToppraResult res;
  res.status = ToppraStatus::kInvalidInput;
  res.reason = r;
  res.joint = joint;
  return res;
}

}  // namespace

ToppraResult Toppra::retime(const PathSpline& path, ToppraWorkspace& ws) const {
  // ---- validation (statuses, never throws) ----
  if (!path.valid()) return invalid(InvalidInputReason::kPathNotBuilt);
  const int n = path.dof();
  if (limits_.velocity.size() != n || limits_.acceleration.size() != n) {
    return invalid(InvalidInputReason::kDimensionMismatch);
  }
  for (int j = 0; j < n; ++j) {
    const double v = limits_.velocity[j];
    const double a = limits_.acceleration[j];
    if (!std::isfinite(v) || !std::isfinite(a)) return invalid(InvalidInputReason::kNonFiniteLimit, j);
    if (v <= 0.0 || a <= 0.0) return invalid(InvalidInputReason::kNonPositiveLimit, j);
  }
  const double vs = settings_.velocity_scale;
  const double as = settings_.acceleration_scale;
  if (!(vs > 0.0 && vs <= 1.0) || !(as > 0.0 && as <= 1.0)) return invalid(InvalidInputReason::kBadSafetyFactor);
  if (resolution(path) < 3) return invalid(InvalidInputReason::kTooFewGridpoints);

  ToppraResult res;
  const double length = path.length();
  if (length <= trajectory_tol::kZeroLength) {
    ws.resize(1, n);
    ws.s_[0] = ws.sdot_[0] = ws.u_[0] = ws.t_[0] = ws.hi_[0] = ws.x_[0] = 0.0;
    res.status = ToppraStatus::kZeroLengthPath;
    res.num_gridpoints = 1;
    res.s = {ws.s_.data(), 1};
    res.sdot = {ws.sdot_.data(), 1};
    res.sddot = {ws.u_.data(), 1};
    res.time = {ws.t_.data(), 1};
    res.controllable_hi = {ws.hi_.data(), 1};
    return res;
  }

  const int num = gridpointCount(path);
  ws.resize(num, n);
  const auto N = static_cast<std::size_t>(num);
  res.num_gridpoints = num;
  // Views are set up front so that a failed retiming still shows how far each pass got.
  res.s = {ws.s_.data(), N};
  res.sdot = {ws.sdot_.data(), N};
  res.sddot = {ws.u_.data(), N};
  res.time = {ws.t_.data(), N};
  res.controllable_hi = {ws.hi_.data(), N};
  const double x_cap = trajectory_tol::kMaxSquaredPathSpeed;
  double min_ds = length;  // shortest interval (for the LP's box on u)
  const auto knots = path.knots();
  if (settings_.grid == GridMode::kKnots) {
    // Every knot is a gridpoint, so the path is one cubic on each interval (q''' is constant inside it and the
    // guard's quadratic is exact); segment k gets ceil(h_k / Delta) equal intervals.
    const double density = fillDensity(path);
    std::size_t g = 0;
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      const double h = knots[k + 1] - knots[k];
      const long long m = segmentIntervals(h, density);
      const double step = h / static_cast<double>(m);
      min_ds = std::min(min_ds, step);
      ws.s_[g++] = knots[k];
      for (long long j = 1; j < m; ++j) ws.s_[g++] = knots[k] + step * static_cast<double>(j);
    }
    ws.s_[g] = length;  // == knots.back(); g == N - 1
  } else {
    // Uniform, then the gridpoint nearest to each interior waypoint knot is moved onto it (endpoints stay), so
    // that almost no interval contains a knot. Spacing stays within [delta / 2, 3 delta / 2]; the count stays num.
    const double delta = length / static_cast<double>(num - 1);
    min_ds = delta;  // (as before the knot grid existed)
    for (std::size_t i = 0; i < N; ++i) ws.s_[i] = i + 1 == N ? length : delta * static_cast<double>(i);
    for (std::size_t k = 1; k + 1 < knots.size(); ++k) {
      const auto g = static_cast<std::size_t>(std::llround(knots[k] / delta));
      if (g == 0 || g + 1 >= N) continue;
      // Only if the point has not already been moved by an earlier knot (two knots in one cell).
      if (ws.s_[g] == delta * static_cast<double>(g)) ws.s_[g] = knots[k];
    }
  }
  const double u_cap = 2.0 * x_cap / min_ds;  // |u| beyond this would leave [0, x_cap] within one interval
  const bool interp = settings_.discretization == Discretization::kInterpolation;

  double inv_a[kMaxDof];
  double v2[kMaxDof];
  for (int j = 0; j < n; ++j) {
    inv_a[j] = 1.0 / (as * limits_.acceleration[j]);
    const double v = vs * limits_.velocity[j];
    v2[j] = v * v;
  }

  // ---- pass 1: path derivatives at the gridpoints, normalized by the acceleration limits ----
  {
    double dq[kMaxDof];
    double ddq[kMaxDof];
    int seg = 0;
    for (std::size_t i = 0; i < N; ++i) {
      const double s = ws.s_[i];
      seg = path.findSegment(s, seg);
      path.evaluateInSegment(seg, s, nullptr, dq, ddq);
      double* al = ws.alpha_.data() + i * static_cast<std::size_t>(n);
      double* be = ws.beta_.data() + i * static_cast<std::size_t>(n);
      for (int j = 0; j < n; ++j) {
        al[j] = dq[j] * inv_a[j];
        be[j] = ddq[j] * inv_a[j];
      }
    }
  }
  // Velocity bound at each gridpoint: x_i <= min_j v_j^2 / q'_j(s_i)^2. With GridMode::kKnots also, for each
  // adjacent interval where |q'_j| peaks strictly inside (q'/a = alpha + beta tau + gamma tau^2 / 2 inside one
  // cubic, gamma = (beta_{i+1} - beta_i) / ds, vertex at tau = -beta / gamma), the bound from that peak, on both
  // ends of the interval: x(s) is linear in s, so the peak is then covered. Elsewhere |q'_j| is monotone on the
  // interval and the end bounds leave only the curvature of v^2 / q'^2 (O(ds^2), measured in docs/trajectory.md).
  {
    const bool peaks = settings_.grid == GridMode::kKnots;
    double va2[kMaxDof];  // v_j^2 / a_j^2: converts (q'/a)^2 into a bound on x
    for (int j = 0; j < n; ++j) va2[j] = v2[j] * inv_a[j] * inv_a[j];
    double prev = x_cap;  // peak bound of interval i - 1
    for (std::size_t i = 0; i < N; ++i) {
      const double* al = ws.alpha_.data() + i * static_cast<std::size_t>(n);
      double xv = x_cap;
      for (int j = 0; j < n; ++j) {
        const double d2 = al[j] * al[j];
        if (d2 * xv > va2[j]) xv = va2[j] / d2;
      }
      double w = x_cap;  // peak bound of interval i
      ws.xm_[i] = x_cap;
      if (peaks && i + 1 < N) {
        const double ds = ws.s_[i + 1] - ws.s_[i];
        const double* be = ws.beta_.data() + i * static_cast<std::size_t>(n);
        const double* al1 = al + n;
        const double* be1 = be + n;
        const double h = 0.5 * ds;
        for (int j = 0; j < n; ++j) {
          // gamma * ds = be1 - be: no division on the common path (divisions dominate this loop otherwise).
          const double gds = be1[j] - be[j];
          const double dm = al[j] + h * (be[j] + 0.25 * gds);  // q'/a at the midpoint
          const double dm2 = dm * dm;
          if (dm2 * ws.xm_[i] > va2[j]) ws.xm_[i] = va2[j] / dm2;
          // Vertex tau = -be ds / gds strictly inside (0, ds): be, gds of opposite signs and |be| < |gds|.
          if (!(be[j] * gds < 0.0 && std::abs(be[j]) < std::abs(gds))) continue;
          const double tau = -be[j] * ds / gds;
          const double m = std::abs(al[j] + 0.5 * be[j] * tau);  // |alpha - beta^2 / (2 gamma)|
          if (m <= std::max(std::abs(al[j]), std::abs(al1[j]))) continue;
          const double m2 = m * m;
          if (m2 * w > va2[j]) w = va2[j] / m2;
        }
      }
      ws.xv_[i] = std::min({xv, prev, w});
      prev = w;
    }
  }

  // ---- pass 2 (backward): controllable sets K_i = [0, hi_i]. ----
  constexpr double kInteriorReach = 0.05;
  // The origin (x = 0, u = 0) satisfies every stage row (no constant terms), so 0 is in every K_i and only the
  // upper end needs an LP: hi_i = max x over the stage rows with x + 2 Delta u in K_{i+1}.
  ws.hi_[N - 1] = 0.0;  // end at rest
  // With GridMode::kKnots one more row: the velocity at the interval's midpoint, x_i + ds u <= xm_i (x(s) is the
  // chord of the bound v^2 / q'^2 between the ends, which can exceed it where that bound is convex).
  const bool mid = settings_.grid == GridMode::kKnots;
  const int rows = (interp ? 2 * n + 1 : n + 1) + (mid ? 1 : 0);
  double* rp = ws.rp_.data();
  double* rq = ws.rq_.data();
  double* rlo = ws.rlo_.data();
  double* rhi = ws.rhi_.data();
  int* rid = ws.rid_.data();
  int warm0 = 0;  // canonical ids of the rows active at the previous stage (warm start)
  int warm1 = -1;
  for (std::size_t i = N - 1; i-- > 0;) {
    const double two_delta = 2.0 * (ws.s_[i + 1] - ws.s_[i]);
    const double* al = ws.alpha_.data() + i * static_cast<std::size_t>(n);
    const double* be = ws.beta_.data() + i * static_cast<std::size_t>(n);
    // canonical order: 0 = K_{i+1} row, 1..n = acceleration at s_i, n+1..2n = acceleration at s_{i+1}, last =
    // midpoint velocity (kKnots)
    rp[0] = two_delta;
    rq[0] = 1.0;
    // hi_i is the largest x_i from which K_{i+1} is reachable; from it only K_{i+1}'s lower end may be. With
    // that end at 0 the greedy forward pass could arrive at rest at an interior gridpoint, and an interval with
    // x = 0 at both ends has no finite time (2 ds / (sdot_i + sdot_i+1)). So hi_i asks for at least
    // kInteriorReach * hi_{i+1} at an interior gridpoint (relaxed to 0 where even x_i = 0 cannot reach it).
    const double reach_lo = i + 2 < N ? kInteriorReach * ws.hi_[i + 1] : 0.0;
    rlo[0] = reach_lo;
    rhi[0] = ws.hi_[i + 1];
    for (int j = 0; j < n; ++j) {
      rp[1 + j] = al[j];
      rq[1 + j] = be[j];
      rlo[1 + j] = -1.0;
      rhi[1 + j] = 1.0;
    }
    if (interp) {
      const double* al1 = al + n;
      const double* be1 = be + n;
      for (int j = 0; j < n; ++j) {
        rp[1 + n + j] = al1[j] + two_delta * be1[j];
        rq[1 + n + j] = be1[j];
        rlo[1 + n + j] = -1.0;
        rhi[1 + n + j] = 1.0;
      }
    }
    if (mid) {
      rp[rows - 1] = 0.5 * two_delta;
      rq[rows - 1] = 1.0;
      rlo[rows - 1] = -std::numeric_limits<double>::infinity();
      rhi[rows - 1] = ws.xm_[i];
    }
    for (int r = 0; r < rows; ++r) rid[r] = r;
    // Move the previously active rows to the front (positions 0 and 1).
    auto swapRows = [&](int a, int b) {
      std::swap(rp[a], rp[b]);
      std::swap(rq[a], rq[b]);
      std::swap(rlo[a], rlo[b]);
      std::swap(rhi[a], rhi[b]);
      std::swap(rid[a], rid[b]);
    };
    if (warm0 > 0 && warm0 < rows) swapRows(0, warm0);
    if (warm1 >= 0 && warm1 < rows && warm1 != warm0) {
      const int pos = warm1 == 0 ? warm0 : warm1;
      if (pos != 1 && pos > 0) swapRows(1, pos);
    }

    Lp2Problem lp;
    lp.c_u = 0.0;
    lp.c_x = 1.0;
    lp.u_lo = -u_cap;
    lp.u_hi = u_cap;
    lp.x_lo = 0.0;
    lp.x_hi = ws.xv_[i];
    lp.p = rp;
    lp.q = rq;
    lp.lo = rlo;
    lp.hi = rhi;
    lp.count = rows;
    Lp2Result sol = solveLp2(lp);
    if (sol.status != Lp2Status::kOptimal && reach_lo > 0.0) {
      for (int r = 0; r < rows; ++r)
        if (rid[r] == 0) rlo[r] = 0.0;
      sol = solveLp2(lp);
    }
    if (sol.status != Lp2Status::kOptimal) {
      res.status = ToppraStatus::kInfeasibleAtStage;
      res.stage = static_cast<int>(i);
      return res;
    }
    ws.hi_[i] = std::clamp(sol.x, 0.0, ws.xv_[i]);
    warm0 = sol.active[0] >= 0 ? rid[sol.active[0]] : 0;
    warm1 = sol.active[1] >= 0 ? rid[sol.active[1]] : -1;
  }

  // ---- pass 3 (forward, greedy): largest u_i keeping x_{i+1} in K_{i+1} and the stage rows satisfied ----
  ws.x_[0] = 0.0;  // start at rest; 0 is in K_0
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const double x = ws.x_[i];
    const double two_delta = 2.0 * (ws.s_[i + 1] - ws.s_[i]);
    const double* al = ws.alpha_.data() + i * static_cast<std::size_t>(n);
    const double* be = ws.beta_.data() + i * static_cast<std::size_t>(n);
    // 1-D Seidel step: start from the K_{i+1} bound and lower u only at violated rows (one division each),
    // then verify the lower sides; a division per row is the cost this avoids.
    const double k_lo = -x / two_delta;
    const double k_hi = (ws.hi_[i + 1] - x) / two_delta;
    double u = std::min(k_hi, u_cap);
    if (mid) u = std::min(u, (ws.xm_[i] - x) / (0.5 * two_delta));  // midpoint velocity row
    const int stage_rows = interp ? 2 * n : n;
    auto rowP = [&](int r) { return r < n ? al[r] : al[r] + two_delta * be[r]; };  // al[r] = al1[r - n]
    auto rowQ = [&](int r) { return be[r]; };
    for (int r = 0; r < stage_rows; ++r) {
      const double p = rowP(r);
      const double qx = rowQ(r) * x;
      const double v = p * u + qx;
      // u above this row's upper end in u: lower it onto that end. (u below the row's lower end cannot be
      // repaired by lowering; the check below catches it.)
      if (p > 0.0 && v > 1.0) {
        u = (1.0 - qx) / p;
      } else if (p < 0.0 && v < -1.0) {
        u = (-1.0 - qx) / p;
      }
    }
    // Lower sides: every row must admit u (up to rounding), and u >= k_lo keeps x_{i+1} >= 0.
    double excess = std::max(0.0, k_lo - u) * two_delta;  // in x units
    for (int r = 0; r < stage_rows; ++r) {
      const double v = std::abs(rowP(r) * u + rowQ(r) * x);
      excess = std::max(excess, v - 1.0);
    }
    if (excess > trajectory_tol::kForwardSlack) {
      // Empty only by rounding in exact arithmetic (x_i is in K_i); beyond a small slack report the stage.
      res.status = ToppraStatus::kInfeasibleAtStage;
      res.stage = static_cast<int>(i);
      return res;
    }
    ws.x_[i + 1] = std::clamp(x + two_delta * u, 0.0, ws.hi_[i + 1]);
  }
  ws.x_[N - 1] = 0.0;  // end at rest

  // ---- guard between gridpoints ----
  // With GridMode::kKnots interval i lies in one cubic (with kUniform almost always), so with tau = s - s_i,
  // x(tau) = x_i + 2 u tau and gamma = (q''_{i+1} - q''_i) / ds, the normalized acceleration q'(s) u + q''(s) x(s)
  // is the quadratic
  //   c0 + c1 tau + c2 tau^2,  c0 = alpha u + beta x_i,  c1 = 3 beta u + gamma x_i,  c2 = 5/2 gamma u,
  // whose maximum is at an end (within limits by construction) or at its vertex. Velocity^2 = q'(s)^2 x(s) is
  // checked at tau = ds/4, ds/2, 3ds/4. A uniform time scaling by k (sdot / k, u / k^2) then brings the worst
  // ratio back to 1: velocities scale by 1/k, accelerations by 1/k^2.
  double worst_acc = 1.0;
  double worst_vel2 = 1.0;
  if (settings_.guard_between_gridpoints) {
    double a2v[kMaxDof];  // (a_j / v_j)^2: converts (q'/a)^2 into (q'/v)^2
    for (int j = 0; j < n; ++j) a2v[j] = 1.0 / (inv_a[j] * inv_a[j] * v2[j]);
    for (std::size_t i = 0; i + 1 < N; ++i) {
      const double ds = ws.s_[i + 1] - ws.s_[i];
      const double x = ws.x_[i];
      const double u = (ws.x_[i + 1] - x) / (2.0 * ds);
      const double* al = ws.alpha_.data() + i * static_cast<std::size_t>(n);
      const double* be = ws.beta_.data() + i * static_cast<std::size_t>(n);
      const double* be1 = be + n;
      for (int j = 0; j < n; ++j) {
        const double gamma = (be1[j] - be[j]) / ds;
        const double c1 = 3.0 * be[j] * u + gamma * x;
        const double c2 = 2.5 * gamma * u;
        const double c0 = al[j] * u + be[j] * x;
        if (!interp) worst_acc = std::max(worst_acc, std::abs(c0 + ds * (c1 + ds * c2)));  // right end unchecked
        if (c2 != 0.0) {
          const double tau = -c1 / (2.0 * c2);
          if (tau > 0.0 && tau < ds) worst_acc = std::max(worst_acc, std::abs(c0 + tau * (c1 + tau * c2)));
        }
        for (const double f : {0.25, 0.5, 0.75}) {
          const double tau = f * ds;
          const double dq = al[j] + tau * (be[j] + 0.5 * gamma * tau);  // q'/a at s_i + tau
          worst_vel2 = std::max(worst_vel2, dq * dq * a2v[j] * (x + 2.0 * u * tau));
        }
      }
    }
  }
  const double scale = std::max(std::sqrt(worst_vel2), std::sqrt(worst_acc));
  res.time_scale = scale;
  res.guard_velocity_ratio = std::sqrt(worst_vel2);
  res.guard_acceleration_ratio = worst_acc;
  if (scale > 1.0) {
    const double inv2 = 1.0 / (scale * scale);
    for (std::size_t i = 0; i < N; ++i) ws.x_[i] *= inv2;
  }

  // ---- time parameterization: constant u on each interval ----
  for (std::size_t i = 0; i < N; ++i) ws.sdot_[i] = std::sqrt(std::max(0.0, ws.x_[i]));
  ws.t_[0] = 0.0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const double ds = ws.s_[i + 1] - ws.s_[i];
    const double v = ws.sdot_[i] + ws.sdot_[i + 1];
    if (!(v > 0.0)) {
      res.status = ToppraStatus::kStalledAtStage;
      res.stage = static_cast<int>(i);
      return res;
    }
    ws.t_[i + 1] = ws.t_[i] + 2.0 * ds / v;
    ws.u_[i] = (ws.x_[i + 1] - ws.x_[i]) / (2.0 * ds);
  }
  ws.u_[N - 1] = 0.0;

  res.status = ToppraStatus::kOk;
  res.duration = ws.t_[N - 1];
  return res;
}

}  // namespace duet
