#pragma once
// A frozen, test-only copy of the retimer as it was before the hot-path rewrite (row arrays rebuilt per stage,
// the general Seidel LP at every stage, scalar passes), on a given grid; since then the guard's velocity takes its
// exact maximum inside an interval (at the roots of the acceleration quadratic) instead of three samples. The laws
// in test_toppra_reference.cpp hold the library to it: same controllable sets, velocity profile and duration within
// 1e-9 relative.
// `hull` adds the acceleration hull rows (ToppraSettings::bound_acceleration_between_gridpoints) as plain LP rows.
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "duet/trajectory/path_spline.hpp"
#include "duet/trajectory/seidel_lp.hpp"
#include "duet/trajectory/tolerances.hpp"
#include "duet/trajectory/toppra.hpp"

namespace duet::test {

struct ReferenceRetiming {
  bool ok = false;
  std::vector<double> hi, x, sdot, time;
  double duration = 0.0;
  double time_scale = 1.0;
};

// The hull row of joint j on an interval of length ds, from the acceleration at s_i + tau, linear in (u, x):
// (alpha + 3 beta tau + 5/2 gamma tau^2) u + (beta + gamma tau) x, gamma = (beta' - beta) / ds. The middle Bernstein
// coefficient of that quadratic on [0, ds] is f(0) + f'(0) ds / 2.
inline std::pair<double, double> hullRow(double alpha, double beta, double beta1, double ds) {
  const double gamma = (beta1 - beta) / ds;
  const double slope_p = 3.0 * beta;  // d/dtau of the u coefficient at 0
  const double slope_q = gamma;
  return {alpha + 0.5 * ds * slope_p, beta + 0.5 * ds * slope_q};
}

// Retimes `path` on the gridpoints `grid` (strictly increasing, first 0, last the length) with the settings'
// grid mode (peaks and midpoint row with kKnots), discretization, scales and guard.
inline ReferenceRetiming referenceRetime(const PathSpline& path, const RetimingLimits& limits,
                                         const ToppraSettings& settings, std::span<const double> grid, bool hull) {
  ReferenceRetiming out;
  const int n = path.dof();
  const std::size_t N = grid.size();
  const std::vector<double> s(grid.begin(), grid.end());
  const double x_cap = trajectory_tol::kMaxSquaredPathSpeed;
  double min_ds = path.length();
  for (std::size_t i = 0; i + 1 < N; ++i) min_ds = std::min(min_ds, s[i + 1] - s[i]);
  if (settings.grid == GridMode::kUniform) min_ds = path.length() / static_cast<double>(N - 1);
  const double u_cap = 2.0 * x_cap / min_ds;
  const bool interp = settings.discretization == Discretization::kInterpolation;
  hull = hull && interp;
  const double vs = settings.velocity_scale;
  const double as = settings.acceleration_scale;
  std::vector<double> inv_a(n), v2(n);
  for (int j = 0; j < n; ++j) {
    inv_a[j] = 1.0 / (as * limits.acceleration[j]);
    const double v = vs * limits.velocity[j];
    v2[j] = v * v;
  }
  std::vector<double> alpha(N * n), beta(N * n), xv(N), xm(N), hi(N), x(N), sdot(N), t(N);
  {
    std::vector<double> dq(n), ddq(n);
    int seg = 0;
    for (std::size_t i = 0; i < N; ++i) {
      seg = path.findSegment(s[i], seg);
      path.evaluateInSegment(seg, s[i], nullptr, dq.data(), ddq.data());
      for (int j = 0; j < n; ++j) {
        alpha[i * n + j] = dq[j] * inv_a[j];
        beta[i * n + j] = ddq[j] * inv_a[j];
      }
    }
  }
  {
    const bool peaks = settings.grid == GridMode::kKnots;
    std::vector<double> va2(n);
    for (int j = 0; j < n; ++j) va2[j] = v2[j] * inv_a[j] * inv_a[j];
    double prev = x_cap;
    for (std::size_t i = 0; i < N; ++i) {
      const double* al = alpha.data() + i * n;
      double b = x_cap;
      for (int j = 0; j < n; ++j) {
        const double d2 = al[j] * al[j];
        if (d2 * b > va2[j]) b = va2[j] / d2;
      }
      double w = x_cap;
      xm[i] = x_cap;
      if (peaks && i + 1 < N) {
        const double ds = s[i + 1] - s[i];
        const double* be = beta.data() + i * n;
        const double* al1 = al + n;
        const double* be1 = be + n;
        for (int j = 0; j < n; ++j) {
          const double gds = be1[j] - be[j];
          const double dm = al[j] + 0.5 * ds * (be[j] + 0.25 * gds);
          if (dm * dm * xm[i] > va2[j]) xm[i] = va2[j] / (dm * dm);
          if (!(be[j] * gds < 0.0 && std::abs(be[j]) < std::abs(gds))) continue;
          const double tau = -be[j] * ds / gds;
          const double m = std::abs(al[j] + 0.5 * be[j] * tau);
          if (m <= std::max(std::abs(al[j]), std::abs(al1[j]))) continue;
          if (m * m * w > va2[j]) w = va2[j] / (m * m);
        }
      }
      xv[i] = std::min({b, prev, w});
      prev = w;
    }
  }
  // Backward: one LP per stage over the rows in canonical order, the previous stage's active rows first.
  const bool mid = settings.grid == GridMode::kKnots;
  const int rows = 1 + n + (interp ? n : 0) + (hull ? n : 0) + (mid ? 1 : 0);
  std::vector<double> rp(rows), rq(rows), rlo(rows), rhi(rows);
  std::vector<int> rid(rows);
  hi[N - 1] = 0.0;
  int warm0 = 0, warm1 = -1;
  for (std::size_t i = N - 1; i-- > 0;) {
    const double two_delta = 2.0 * (s[i + 1] - s[i]);
    const double* al = alpha.data() + i * n;
    const double* be = beta.data() + i * n;
    const double reach_lo = i + 2 < N ? 0.05 * hi[i + 1] : 0.0;
    int r = 0;
    auto add = [&](double p, double q, double lo, double h) {
      rp[r] = p;
      rq[r] = q;
      rlo[r] = lo;
      rhi[r] = h;
      ++r;
    };
    add(two_delta, 1.0, reach_lo, hi[i + 1]);
    for (int j = 0; j < n; ++j) add(al[j], be[j], -1.0, 1.0);
    if (interp)
      for (int j = 0; j < n; ++j) add(al[n + j] + two_delta * be[n + j], be[n + j], -1.0, 1.0);
    if (hull)
      for (int j = 0; j < n; ++j) {
        const auto [p, q] = hullRow(al[j], be[j], be[n + j], 0.5 * two_delta);
        add(p, q, -1.0, 1.0);
      }
    if (mid) add(0.5 * two_delta, 1.0, -std::numeric_limits<double>::infinity(), xm[i]);
    for (int k = 0; k < rows; ++k) rid[k] = k;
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
    lp.c_x = 1.0;
    lp.u_lo = -u_cap;
    lp.u_hi = u_cap;
    lp.x_hi = xv[i];
    lp.p = rp.data();
    lp.q = rq.data();
    lp.lo = rlo.data();
    lp.hi = rhi.data();
    lp.count = rows;
    Lp2Result sol = solveLp2(lp);
    if (sol.status != Lp2Status::kOptimal && reach_lo > 0.0) {
      for (int k = 0; k < rows; ++k)
        if (rid[k] == 0) rlo[k] = 0.0;
      sol = solveLp2(lp);
    }
    if (sol.status != Lp2Status::kOptimal) return out;
    hi[i] = std::clamp(sol.x, 0.0, xv[i]);
    warm0 = sol.active[0] >= 0 ? rid[sol.active[0]] : 0;
    warm1 = sol.active[1] >= 0 ? rid[sol.active[1]] : -1;
  }
  // Forward: the largest u in every stage row at x_i, sequentially lowered at violated rows.
  x[0] = 0.0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const double xi = x[i];
    const double two_delta = 2.0 * (s[i + 1] - s[i]);
    const double* al = alpha.data() + i * n;
    const double* be = beta.data() + i * n;
    double u = std::min((hi[i + 1] - xi) / two_delta, u_cap);
    if (mid) u = std::min(u, (xm[i] - xi) / (0.5 * two_delta));
    std::vector<std::pair<double, double>> pq;
    for (int j = 0; j < n; ++j) pq.emplace_back(al[j], be[j]);
    if (interp)
      for (int j = 0; j < n; ++j) pq.emplace_back(al[n + j] + two_delta * be[n + j], be[n + j]);
    if (hull)
      for (int j = 0; j < n; ++j) pq.push_back(hullRow(al[j], be[j], be[n + j], 0.5 * two_delta));
    for (const auto& [p, q] : pq) {
      const double qx = q * xi;
      const double v = p * u + qx;
      if (p > 0.0 && v > 1.0) {
        u = (1.0 - qx) / p;
      } else if (p < 0.0 && v < -1.0) {
        u = (-1.0 - qx) / p;
      }
    }
    double excess = std::max(0.0, -xi / two_delta - u) * two_delta;
    for (const auto& [p, q] : pq) excess = std::max(excess, std::abs(p * u + q * xi) - 1.0);
    if (excess > trajectory_tol::kForwardSlack) return out;
    x[i + 1] = std::clamp(xi + two_delta * u, 0.0, hi[i + 1]);
  }
  x[N - 1] = 0.0;
  // Guard: worst ratio inside every interval, then the uniform slow-down.
  double worst_acc = 1.0, worst_vel2 = 1.0;
  if (settings.guard_between_gridpoints) {
    for (std::size_t i = 0; i + 1 < N; ++i) {
      const double ds = s[i + 1] - s[i];
      const double u = (x[i + 1] - x[i]) / (2.0 * ds);
      const double* al = alpha.data() + i * n;
      const double* be = beta.data() + i * n;
      for (int j = 0; j < n; ++j) {
        const double gamma = (be[n + j] - be[j]) / ds;
        const double c0 = al[j] * u + be[j] * x[i];
        const double c1 = 3.0 * be[j] * u + gamma * x[i];
        const double c2 = 2.5 * gamma * u;
        if (!interp) worst_acc = std::max(worst_acc, std::abs(c0 + ds * (c1 + ds * c2)));
        if (c2 != 0.0) {
          const double tau = -c1 / (2.0 * c2);
          if (tau > 0.0 && tau < ds) worst_acc = std::max(worst_acc, std::abs(c0 + tau * (c1 + tau * c2)));
        }
        // Velocity^2 peaks inside only where the acceleration c0 + c1 tau + c2 tau^2 vanishes.
        std::vector<double> roots;
        if (c2 != 0.0) {
          const double disc = c1 * c1 - 4.0 * c2 * c0;
          if (disc >= 0.0) {
            roots.push_back((-c1 + std::sqrt(disc)) / (2.0 * c2));
            roots.push_back((-c1 - std::sqrt(disc)) / (2.0 * c2));
          }
        } else if (c1 != 0.0) {
          roots.push_back(-c0 / c1);
        }
        for (const double tau : roots) {
          if (!(tau > 0.0 && tau < ds)) continue;
          const double dq = al[j] + tau * (be[j] + 0.5 * gamma * tau);
          worst_vel2 = std::max(worst_vel2, dq * dq / (inv_a[j] * inv_a[j] * v2[j]) * (x[i] + 2.0 * u * tau));
        }
      }
    }
  }
  out.time_scale = std::max(std::sqrt(worst_vel2), std::sqrt(worst_acc));
  if (out.time_scale > 1.0)
    for (double& xi : x) xi /= out.time_scale * out.time_scale;
  for (std::size_t i = 0; i < N; ++i) sdot[i] = std::sqrt(std::max(0.0, x[i]));
  t[0] = 0.0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const double v = sdot[i] + sdot[i + 1];
    if (!(v > 0.0)) return out;
    t[i + 1] = t[i] + 2.0 * (s[i + 1] - s[i]) / v;
  }
  out.ok = true;
  out.duration = t[N - 1];
  out.hi = std::move(hi);
  out.x = std::move(x);
  out.sdot = std::move(sdot);
  out.time = std::move(t);
  return out;
}

}  // namespace duet::test
