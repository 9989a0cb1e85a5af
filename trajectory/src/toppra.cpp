#include "duet/trajectory/toppra.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "duet/trajectory/seidel_lp.hpp"
#include "duet/trajectory/tolerances.hpp"
#include "lp_rows.hpp"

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
  const auto rows = static_cast<std::size_t>(3 * kMaxDof + 2);
  for (auto* v : {&rp_, &rq_, &rlo_, &rhi_}) v->reserve(rows);
  rid_.reserve(rows);
  capacity_ = max_gridpoints;
}

void ToppraWorkspace::resize(int gridpoints, int dof) {
  reserve(gridpoints);
  const auto n = static_cast<std::size_t>(gridpoints);
  alpha_.resize(n * static_cast<std::size_t>(kMaxDof));  // kMaxDof lanes per gridpoint, 0 past dof
  beta_.resize(n * static_cast<std::size_t>(kMaxDof));
  for (auto* v : {&s_, &xv_, &xm_, &hi_, &x_, &u_, &sdot_, &t_}) v->resize(n);
  const auto rows = static_cast<std::size_t>(3 * dof + 2);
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

// Two doubles in one SSE2 register (GCC/Clang vector extension): the passes below work on rows of kLanes
// (= kMaxDof) doubles, joints past the path's dof set to 0, two lanes per operation.
using V2 = double __attribute__((vector_size(16)));
using M2 = std::int64_t __attribute__((vector_size(16)));  // lane masks (comparisons give -1 or 0)
constexpr int kLanes = kMaxDof;

inline V2 load2(const double* p) {
  V2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline V2 splat(double a) { return V2{a, a}; }
inline V2 vabs(V2 a) {
  constexpr std::int64_t kMask = 0x7fffffffffffffff;
  return reinterpret_cast<V2>(reinterpret_cast<M2>(a) & M2{kMask, kMask});
}
inline V2 vmax(V2 a, V2 b) { return a > b ? a : b; }
inline double hmax(V2 a) { return std::max(a[0], a[1]); }
inline bool anyLane(M2 m) { return (m[0] | m[1]) != 0; }

// Lanes 2k, 2k + 1 of one set of acceleration rows |p u + q x| <= 1 of the stage on [s_i, s_i + ds] (al, be: the
// normalized q', q'' at s_i; the next gridpoint's row follows at + kLanes): set 0 at s_i (p = alpha, q = beta),
// set 1 at s_{i+1} (p = alpha' + 2 ds beta', q = beta'), set 2 the hull row (the quadratic's middle Bernstein
// coefficient: p = alpha + 3/2 ds beta, q = (beta + beta') / 2).
inline void rowLanes(const double* al, const double* be, double two_delta, int set, int k, V2& p, V2& q) {
  const double* a = al + 2 * k;
  const double* b = be + 2 * k;
  if (set == 0) {
    p = load2(a);
    q = load2(b);
  } else if (set == 1) {
    q = load2(b + kLanes);
    p = load2(a + kLanes) + splat(two_delta) * q;
  } else {
    const V2 b0 = load2(b);
    p = load2(a) + splat(0.75 * two_delta) * b0;
    q = 0.5 * (b0 + load2(b + kLanes));
  }
}

// One two-sided LP row lo <= p u + q x <= hi.
struct LpRow {
  double p, q, lo, hi;
};
using lp_rows::clipLine;
using lp_rows::clipRow;
using lp_rows::tolerance;
// The acceleration rows' tolerance at |p u + q x| near their bound 1.
constexpr double kAccelTol = 2.0 * trajectory_tol::kLpFeasibility;
// Rows a backward stage may insert before it hands over to solveLp2 (at most 2 kMaxDof + 2 rows exist).
constexpr int kMaxInsertions = 3 * kMaxDof + 2;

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
  // The acceleration's hull rows inside every interval (ToppraSettings::bound_acceleration_between_gridpoints).
  const bool hull = interp && settings_.bound_acceleration_between_gridpoints;
  const int row_sets = 1 + (interp ? 1 : 0) + (hull ? 1 : 0);  // acceleration rows: at s_i, at s_{i+1}, hull
  // With GridMode::kKnots: the velocity peaks inside intervals and the midpoint velocity row (below).
  const bool mid = settings_.grid == GridMode::kKnots;
  const int pairs = (n + 1) / 2;  // lane pairs holding the joints (the rest of a row's kMaxDof lanes are 0)

  // Per-joint constants, 0 in the lanes past n so that those lanes add nothing to any row or bound.
  alignas(16) double inv_a[kMaxDof] = {};
  alignas(16) double v2[kMaxDof] = {};
  alignas(16) double inv_va2[kMaxDof] = {};  // a_j^2 / v_j^2: (q'/a)^2 times this is (q'/v)^2
  for (int j = 0; j < n; ++j) {
    inv_a[j] = 1.0 / (as * limits_.acceleration[j]);
    const double v = vs * limits_.velocity[j];
    v2[j] = v * v;
    inv_va2[j] = 1.0 / (inv_a[j] * inv_a[j] * v2[j]);
  }

  // ---- pass 1: path derivatives at the gridpoints, normalized by the acceleration limits ----
  // One row of kMaxDof lanes per gridpoint (joints past n are 0), computed once and read by every later pass.
  {
    double dq[kMaxDof];
    double ddq[kMaxDof];
    int seg = 0;
    for (std::size_t i = 0; i < N; ++i) {
      const double s = ws.s_[i];
      seg = path.findSegment(s, seg);
      path.evaluateInSegment(seg, s, nullptr, dq, ddq);
      double* al = ws.alpha_.data() + i * kLanes;
      double* be = ws.beta_.data() + i * kLanes;
      for (int j = 0; j < n; ++j) {
        al[j] = dq[j] * inv_a[j];
        be[j] = ddq[j] * inv_a[j];
      }
      for (int j = n; j < kLanes; ++j) al[j] = be[j] = 0.0;
    }
  }
  // Velocity bound at each gridpoint: x_i <= min_j v_j^2 / q'_j(s_i)^2 = 1 / max_j (q'_j / v_j)^2. With
  // GridMode::kKnots also, for each adjacent interval where |q'_j| peaks strictly inside (q'/a = alpha + beta tau +
  // gamma tau^2 / 2 inside one cubic, gamma = (beta_{i+1} - beta_i) / ds, vertex at tau = -beta / gamma), the bound
  // from that peak, on both ends of the interval: x(s) is linear in s, so the peak is then covered. Elsewhere |q'_j|
  // is monotone on the interval and the end bounds leave only the curvature of v^2 / q'^2 (O(ds^2), measured in
  // docs/trajectory.md).
  {
    auto bound = [x_cap](double worst) { return worst * x_cap > 1.0 ? 1.0 / worst : x_cap; };
    double prev = x_cap;  // peak bound of interval i - 1
    for (std::size_t i = 0; i < N; ++i) {
      const double* al = ws.alpha_.data() + i * kLanes;
      V2 worst = splat(0.0);
      for (int k = 0; k < pairs; ++k) {
        const V2 a = load2(al + 2 * k);
        worst = vmax(worst, a * a * load2(inv_va2 + 2 * k));
      }
      const double xv = bound(hmax(worst));
      double w = x_cap;  // peak bound of interval i
      ws.xm_[i] = x_cap;
      if (mid && i + 1 < N) {
        const double ds = ws.s_[i + 1] - ws.s_[i];
        const double* be = ws.beta_.data() + i * kLanes;
        const double* al1 = al + kLanes;
        const double* be1 = be + kLanes;
        const V2 h = splat(0.5 * ds);
        V2 worst_mid = splat(0.0);
        V2 worst_peak = splat(0.0);
        for (int k = 0; k < pairs; ++k) {
          const V2 a = load2(al + 2 * k);
          const V2 b = load2(be + 2 * k);
          const V2 gds = load2(be1 + 2 * k) - b;  // gamma * ds
          const V2 dm = a + h * (b + 0.25 * gds);  // q'/a at the midpoint
          const V2 iv = load2(inv_va2 + 2 * k);
          worst_mid = vmax(worst_mid, dm * dm * iv);
          // Vertex tau = -b ds / gds strictly inside (0, ds): b, gds of opposite signs and |b| < |gds|.
          const M2 inside = (b * gds < 0.0) & (vabs(b) < vabs(gds));
          if (!anyLane(inside)) continue;
          const V2 tau = -b * splat(ds) / (inside ? gds : splat(1.0));
          const V2 m = vabs(a + 0.5 * b * tau);  // |alpha - beta^2 / (2 gamma)|
          const M2 peak = inside & (m > vmax(vabs(a), vabs(load2(al1 + 2 * k))));
          worst_peak = vmax(worst_peak, peak ? m * m * iv : splat(0.0));
        }
        ws.xm_[i] = bound(hmax(worst_mid));
        w = bound(hmax(worst_peak));
      }
      ws.xv_[i] = std::min({xv, prev, w});
      prev = w;
    }
  }

  // ---- pass 2 (backward): controllable sets K_i = [0, hi_i]. ----
  // The origin (x = 0, u = 0) satisfies every stage row (no constant terms), so 0 is in every K_i and only the
  // upper end needs an LP: hi_i = max x over the stage rows with x + 2 Delta u in K_{i+1}. Rows in canonical order:
  // 0 = K_{i+1} row, then the acceleration at s_i (n rows), at s_{i+1} (n rows, kInterpolation), last the midpoint
  // velocity (kKnots): x_i + ds u <= xm_i (x(s) is the chord of the bound v^2 / q'^2 between the ends, which can
  // exceed it where that bound is convex).
  //
  // Each stage solves its LP by Seidel's incremental argument with the rows taken in the order they are found
  // violated (instead of one fixed order): (u, x) is always the optimum of the box and the rows inserted so far;
  // a row violated there moves the optimum onto its line (a 1-D LP over the inserted rows and the box, a handful),
  // and when no row is violated (one vectorized pass over all of them) it is the optimum of the whole stage. The
  // rows active at the previous stage go in first (warm start); a stage then takes one to three passes. The same
  // tolerances as solveLp2; if the insertions ever exceed the row count, the stage falls back to solveLp2.
  constexpr double kInteriorReach = 0.05;
  ws.hi_[N - 1] = 0.0;  // end at rest
  const int accel0 = 1;      // first acceleration row at s_i
  const int accel1 = 1 + n;  // first acceleration row at s_{i+1} (kInterpolation)
  const int hull0 = 1 + (interp ? 2 * n : n);  // first hull row (middle Bernstein coefficient), if hull
  const int mid_row = 1 + row_sets * n;
  const int rows = mid_row + (mid ? 1 : 0);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int warm0 = 0;  // canonical ids of the rows active at the previous stage (warm start)
  int warm1 = -1;
  int side0 = 0;  // the side each of them was at (+1 upper, -1 lower, 0 unknown)
  int side1 = 0;
  for (std::size_t i = N - 1; i-- > 0;) {
    const double two_delta = 2.0 * (ws.s_[i + 1] - ws.s_[i]);
    const double* al = ws.alpha_.data() + i * kLanes;
    const double* be = ws.beta_.data() + i * kLanes;
    const double* al1 = al + kLanes;
    const double* be1 = be + kLanes;
    // hi_i is the largest x_i from which K_{i+1} is reachable; from it only K_{i+1}'s lower end may be. With
    // that end at 0 the greedy forward pass could arrive at rest at an interior gridpoint, and an interval with
    // x = 0 at both ends has no finite time (2 ds / (sdot_i + sdot_i+1)). So hi_i asks for at least
    // kInteriorReach * hi_{i+1} at an interior gridpoint (relaxed to 0 where even x_i = 0 cannot reach it).
    const double reach_full = i + 2 < N ? kInteriorReach * ws.hi_[i + 1] : 0.0;
    double reach_lo = reach_full;
    const double hi1 = ws.hi_[i + 1];
    const double x_hi = ws.xv_[i];
    const double xm = ws.xm_[i];
    auto row = [&](int id) -> LpRow {
      if (id == 0) return {two_delta, 1.0, reach_lo, hi1};
      if (id < accel1) return {al[id - accel0], be[id - accel0], -1.0, 1.0};
      if (id < hull0) {
        const int j = id - accel1;
        return {al1[j] + two_delta * be1[j], be1[j], -1.0, 1.0};
      }
      if (id < mid_row) {
        const int j = id - hull0;
        return {al[j] + 0.75 * two_delta * be[j], 0.5 * (be[j] + be1[j]), -1.0, 1.0};
      }
      return {0.5 * two_delta, 1.0, -kInf, xm};
    };

    double u = 0.0;  // the box optimum (c_u = 0: u = 0, inside the box)
    double x = x_hi;
    int inserted[kMaxInsertions];
    // row(inserted[k]) for k >= warm_count, kept so that the 1-D LPs do not rebuild them (the warm vertex's two
    // rows are rebuilt only if a later row is inserted, which at fine grids is the rarer case).
    LpRow inserted_row[kMaxInsertions];
    int warm_count = 0;
    int count = 0;
    int act0 = -1;
    int act1 = -1;
    // Moves (u, x) onto row h's line p u + q x = target: the optimum of the inserted rows, h and the box (the
    // 1-D LP of solveLp2 over them). False if that is empty (then so is the stage).
    auto insert = [&](int h, double target) {
      const LpRow r = row(h);
      const double nn = r.p * r.p + r.q * r.q;
      if (nn <= trajectory_tol::kLpTinyNormal || !std::isfinite(target)) return false;
      const double inv_norm = 1.0 / std::sqrt(nn);
      const double u0 = r.p * target / nn;
      const double x0 = r.q * target / nn;
      const double du = -r.q * inv_norm;
      const double dx = r.p * inv_norm;
      double t_lo = -kInf;
      double t_hi = kInf;
      int lo_row = -1;
      int hi_row = -1;
      bool ok = clipLine(du, u0, 1.0, std::abs(u0), -u_cap, u_cap, -1, t_lo, t_hi, lo_row, hi_row) &&
                clipLine(dx, x0, 1.0, std::abs(x0), 0.0, x_hi, -1, t_lo, t_hi, lo_row, hi_row);
      for (int k = 0; ok && k < count; ++k) {
        const LpRow o = k < warm_count ? row(inserted[k]) : inserted_row[k];
        ok = clipRow(o.p, o.q, o.lo, o.hi, inserted[k], u0, x0, du, dx, t_lo, t_hi, lo_row, hi_row);
      }
      // Relative to the line's distance from the origin and the ends (solveLp2's rule), in the units of (u, x).
      const double slack =
          trajectory_tol::kLpFeasibility * (std::abs(u0) + std::abs(x0) + std::abs(t_lo) + std::abs(t_hi));
      if (!ok || !(t_lo <= t_hi + slack)) return false;
      double t;
      if (t_lo > t_hi) {  // within slack: a single (numerically fuzzy) point
        t = 0.5 * (t_lo + t_hi);
        act1 = hi_row;
      } else if (dx > 0.0) {
        t = t_hi;
        act1 = hi_row;
      } else if (dx < 0.0) {
        t = t_lo;
        act1 = lo_row;
      } else {
        t = std::isfinite(t_lo) && std::isfinite(t_hi) ? 0.5 * (t_lo + t_hi) : std::clamp(0.0, t_lo, t_hi);
        act1 = -1;
      }
      u = u0 + t * du;
      x = x0 + t * dx;
      act0 = h;
      inserted_row[count] = r;
      inserted[count++] = h;
      return true;
    };
    // The bound row h violates at (u, x), or NaN if none (the LP's tolerance).
    auto violatedBound = [&](int h) {
      const LpRow r = row(h);
      const double pu = r.p * u;
      const double qx = r.q * x;
      const double v = pu + qx;
      const double mag = std::abs(pu) + std::abs(qx);
      if (v > r.hi + tolerance(r.hi, mag)) return r.hi;
      if (v < r.lo - tolerance(r.lo, mag)) return r.lo;
      return std::numeric_limits<double>::quiet_NaN();
    };
    // One pass over every row at (u, x): the most violated acceleration row, else the K_{i+1} or midpoint row;
    // false if none is violated.
    alignas(16) double mag[3 * kLanes];
    auto findViolated = [&](int& h, double& target) {
      const V2 uu = splat(u);
      const V2 xx = splat(x);
      V2 worst = splat(0.0);
      for (int set = 0; set < row_sets; ++set) {
        for (int k = 0; k < pairs; ++k) {
          V2 lp;
          V2 lq;
          rowLanes(al, be, two_delta, set, k, lp, lq);
          const V2 m0 = vabs(lp * uu + lq * xx);
          std::memcpy(mag + set * kLanes + 2 * k, &m0, sizeof m0);
          worst = vmax(worst, m0);
        }
      }
      const double m = hmax(worst);
      if (m > 1.0 + kAccelTol) {
        h = -1;
        for (int set = 0; set < row_sets && h < 0; ++set) {
          for (int j = 0; j < n; ++j) {
            if (mag[set * kLanes + j] == m) {
              h = accel0 + set * n + j;
              break;
            }
          }
        }
        if (h < 0) return true;  // (cannot happen: m is one of the lanes) the general solver decides
        const LpRow r = row(h);
        target = r.p * u + r.q * x > 0.0 ? 1.0 : -1.0;
        return true;
      }
      for (const int id : {0, mid_row}) {
        if (id == mid_row && !mid) continue;
        target = violatedBound(id);
        if (!std::isnan(target)) {
          h = id;
          return true;
        }
      }
      return false;
    };
    auto solveStage = [&]() {
      u = 0.0;
      x = x_hi;
      count = 0;
      warm_count = 0;
      act0 = act1 = -1;
      // The previous stage's vertex: if this stage's two rows meet inside the box with the objective's gradient
      // in the cone of their outward normals (KKT, sign tests only), the vertex is the optimum of those two rows
      // and the box, which is all the incremental argument needs to start from.
      if (warm0 >= 0 && warm1 >= 0 && warm1 != warm0 && warm1 < rows && warm0 < rows && side0 != 0 && side1 != 0) {
        const LpRow a = row(warm0);
        const LpRow b = row(warm1);
        const double ta = side0 > 0 ? a.hi : a.lo;
        const double tb = side1 > 0 ? b.hi : b.lo;
        const double det = a.p * b.q - b.p * a.q;
        // (0, 1) = la sa (pa, qa) + lb sb (pb, qb): la = -sb pb / d, lb = sa pa / d, d = sa sb det.
        const double d = side0 == side1 ? det : -det;
        const double la = -(side1 > 0 ? b.p : -b.p) * d;  // same sign as the multiplier
        const double lb = (side0 > 0 ? a.p : -a.p) * d;
        if (std::isfinite(ta) && std::isfinite(tb) && la >= 0.0 && lb >= 0.0 &&
            std::abs(det) > 1e-12 * (std::abs(a.p * b.q) + std::abs(b.p * a.q))) {
          const double vu = (ta * b.q - tb * a.q) / det;
          const double vx = (a.p * tb - b.p * ta) / det;
          if (vx >= 0.0 && vx <= x_hi && std::abs(vu) <= u_cap) {
            u = vu;
            x = vx;
            inserted[0] = warm0;
            inserted[1] = warm1;
            warm_count = 2;
            count = 2;
            act0 = warm0;
            act1 = warm1;
          }
        }
      }
      for (const int w : {warm0, warm1}) {
        if (count > 0 || w < 0 || w >= rows) continue;
        const double target = violatedBound(w);
        if (!std::isnan(target) && !insert(w, target)) return 0;
      }
      int h = -1;
      double target = 0.0;
      while (findViolated(h, target)) {
        if (h < 0 || count == kMaxInsertions) return -1;
        if (!insert(h, target)) return 0;
      }
      return 1;
    };
    // 1: optimal, 0: infeasible, -1: too many insertions (numerical trouble; the general solver decides).
    int outcome = solveStage();
    if (outcome == 0 && reach_lo > 0.0) {
      reach_lo = 0.0;
      outcome = solveStage();
    }
    if (outcome < 0) {
      // The general solver on all rows in canonical order, the previously active rows moved to the front.
      double* rp = ws.rp_.data();
      double* rq = ws.rq_.data();
      double* rlo = ws.rlo_.data();
      double* rhi = ws.rhi_.data();
      int* rid = ws.rid_.data();
      for (int r = 0; r < rows; ++r) {
        const LpRow lr = row(r);
        rp[r] = lr.p;
        rq[r] = lr.q;
        rlo[r] = lr.lo;
        rhi[r] = lr.hi;
        rid[r] = r;
      }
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
      lp.x_hi = x_hi;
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
      x = sol.x;
      act0 = sol.active[0] >= 0 ? rid[sol.active[0]] : -1;
      act1 = sol.active[1] >= 0 ? rid[sol.active[1]] : -1;
    } else if (outcome == 0) {
      res.status = ToppraStatus::kInfeasibleAtStage;
      res.stage = static_cast<int>(i);
      return res;
    }
    ws.hi_[i] = std::clamp(x, 0.0, x_hi);
    warm0 = act0 >= 0 ? act0 : 0;
    warm1 = act1;
    // The side each active row is at (+1 upper, -1 lower), for the next stage's vertex; 0 if unknown.
    auto sideOf = [&](int id) {
      if (id < 0 || id >= rows) return 0;
      const LpRow r = row(id);
      const double v = r.p * u + r.q * x;
      return std::abs(v - r.hi) <= std::abs(v - r.lo) ? 1 : -1;
    };
    side0 = outcome < 0 || reach_lo != reach_full ? 0 : sideOf(act0);
    side1 = outcome < 0 || reach_lo != reach_full ? 0 : sideOf(act1);
  }

  // ---- pass 3 (forward, greedy): largest u_i keeping x_{i+1} in K_{i+1} and the stage rows satisfied ----
  alignas(16) double fp[3 * kLanes];  // the stage's rows (p, q), lane by lane, for the few that lower u
  alignas(16) double fq[3 * kLanes];
  ws.x_[0] = 0.0;  // start at rest; 0 is in K_0
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const double x = ws.x_[i];
    const double two_delta = 2.0 * (ws.s_[i + 1] - ws.s_[i]);
    const double* al = ws.alpha_.data() + i * kLanes;
    const double* be = ws.beta_.data() + i * kLanes;
    const double k_lo = -x / two_delta;
    const double k_hi = (ws.hi_[i + 1] - x) / two_delta;
    double u = std::min(k_hi, u_cap);
    if (mid) u = std::min(u, (ws.xm_[i] - x) / (0.5 * two_delta));  // midpoint velocity row
    // Each row's upper end in u is (sign(p) - q x) / p. A row whose value v at u is beyond that end (p > 0 and
    // v > 1, or p < 0 and v < -1: p v > |p|) lowers u onto it; the result is the smallest such end (or u). Rows at
    // s_{i+1}: p = alpha' + 2 Delta beta', q = beta'. (u below a row's lower end cannot be repaired by lowering;
    // the check below catches it.)
    const V2 xx = splat(x);
    V2 uu = splat(u);
    std::uint64_t over = 0;  // bit 16 set + lane: that row's upper end is below u
    V2 worst = splat(0.0);  // max |v| over the rows at u
    for (int set = 0; set < row_sets; ++set) {
      for (int k = 0; k < pairs; ++k) {
        V2 lp;
        V2 lq;
        rowLanes(al, be, two_delta, set, k, lp, lq);
        const V2 v = lp * uu + lq * xx;
        const M2 o = lp * v > vabs(lp);
        over |= static_cast<std::uint64_t>((o[0] & 1) | (o[1] & 2)) << (kLanes * set + 2 * k);
        worst = vmax(worst, vabs(v));
        std::memcpy(fp + set * kLanes + 2 * k, &lp, sizeof lp);
        std::memcpy(fq + set * kLanes + 2 * k, &lq, sizeof lq);
      }
    }
    if (over != 0) {
      double lowest = u;
      for (; over != 0; over &= over - 1) {
        const int r = __builtin_ctzll(over);
        const double qx = fq[r] * x;
        lowest = std::min(lowest, ((fp[r] > 0.0 ? 1.0 : -1.0) - qx) / fp[r]);
      }
      u = lowest;
      uu = splat(u);
      worst = splat(0.0);
      for (int set = 0; set < row_sets; ++set) {
        for (int k = 0; k < pairs; ++k) {
          V2 lp;
          V2 lq;
          rowLanes(al, be, two_delta, set, k, lp, lq);
          worst = vmax(worst, vabs(lp * uu + lq * xx));
        }
      }
    }
    // Lower sides: every row must admit u (up to rounding), and u >= k_lo keeps x_{i+1} >= 0. Both relative: the
    // rows are normalized, the step below 0 is measured against x_i + hi_{i+1} (x units scale with the limits).
    const double below = std::max(0.0, k_lo - u) * two_delta;
    if (hmax(worst) - 1.0 > trajectory_tol::kForwardSlack ||
        below > trajectory_tol::kForwardSlack * (x + ws.hi_[i + 1])) {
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
  // whose maximum is at an end (within limits by construction) or at its vertex tau = -c1 / (2 c2). Velocity^2 =
  // q'(s)^2 x(s) peaks inside only at that quadratic's roots. Both are exact for an interval inside one cubic. A
  // uniform time scaling by k (sdot / k, u / k^2) then brings the worst ratio back to 1: velocities scale by 1/k,
  // accelerations by 1/k^2.
  double worst_acc = 1.0;
  double worst_vel2 = 1.0;
  if (settings_.guard_between_gridpoints) {
    V2 wa = splat(1.0);
    V2 wv = splat(1.0);
    for (std::size_t i = 0; i + 1 < N; ++i) {
      const double ds = ws.s_[i + 1] - ws.s_[i];
      const double x = ws.x_[i];
      const double u = (ws.x_[i + 1] - x) / (2.0 * ds);
      const double* al = ws.alpha_.data() + i * kLanes;
      const double* be = ws.beta_.data() + i * kLanes;
      const double* be1 = be + kLanes;
      const V2 xx = splat(x);
      const V2 uu = splat(u);
      const V2 dd = splat(ds);
      const V2 inv_ds = splat(1.0 / ds);
      const V2 xmax = splat(std::max(x, ws.x_[i + 1]));
      for (int k = 0; k < pairs; ++k) {
        const V2 a = load2(al + 2 * k);
        const V2 b = load2(be + 2 * k);
        const V2 gamma = (load2(be1 + 2 * k) - b) * inv_ds;
        const V2 c0 = a * uu + b * xx;
        const V2 c1 = 3.0 * b * uu + gamma * xx;
        const V2 c2 = 2.5 * gamma * uu;
        if (!interp) wa = vmax(wa, vabs(c0 + dd * (c1 + dd * c2)));  // right end unchecked
        // Vertex strictly inside (0, ds): c1, c2 of opposite signs and |c1| < 2 |c2| ds; its value c0 - c1^2 /
        // (4 c2) can only raise the worst ratio if |4 c2 c0 - c1^2| > worst |4 c2| (tested without dividing).
        const V2 c2x4 = 4.0 * c2;
        const M2 inside = (c1 * c2 < 0.0) & (vabs(c1) < 2.0 * vabs(c2) * dd) &
                          (vabs(c2x4 * c0 - c1 * c1) > wa * vabs(c2x4));
        if (anyLane(inside)) {
          const V2 tau = -c1 / (inside ? 2.0 * c2 : splat(1.0));
          wa = vmax(wa, inside ? vabs(c0 + tau * (c1 + tau * c2)) : splat(0.0));
        }
        // Velocity^2 q'(tau)^2 x(tau) has derivative 2 q' (q' u + q'' x(tau)): inside the interval it peaks only
        // where the joint's acceleration quadratic c0 + c1 tau + c2 tau^2 is 0 (the ends are within the bound
        // x_i <= xv_i by construction). Those roots are evaluated where the bound |q'| <= |alpha| + ds |beta| +
        // ds^2 |gamma| / 2 over the interval, times max(x_i, x_{i+1}), could raise the worst ratio.
        const V2 iv = load2(inv_va2 + 2 * k);
        const V2 qmax = vabs(a) + dd * (vabs(b) + 0.5 * dd * vabs(gamma));
        const M2 may = qmax * qmax * iv * xmax > wv;
        if (!anyLane(may)) continue;
        for (int l = 0; l < 2; ++l) {
          if (may[l] == 0) continue;
          const double disc = c1[l] * c1[l] - 4.0 * c2[l] * c0[l];
          if (!(disc >= 0.0)) continue;
          const double h = -0.5 * (c1[l] + std::copysign(std::sqrt(disc), c1[l]));
          if (h == 0.0) continue;
          for (const double tau : {h / c2[l], c0[l] / h}) {  // the two roots (h / c2 infinite if c2 = 0)
            if (!(tau > 0.0 && tau < ds)) continue;
            const double dq = a[l] + tau * (b[l] + 0.5 * gamma[l] * tau);  // q'/a at s_i + tau
            wv[l] = std::max(wv[l], dq * dq * iv[l] * (x + 2.0 * u * tau));
          }
        }
      }
    }
    worst_acc = hmax(wa);
    worst_vel2 = hmax(wv);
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
