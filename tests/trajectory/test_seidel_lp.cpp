#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <limits>
#include <random>
#include <vector>

#include "duet/trajectory/seidel_lp.hpp"

using duet::Lp2Problem;
using duet::Lp2Status;

namespace {

struct RandomLp {
  std::vector<double> p, q, lo, hi;
  Lp2Problem lp;
};

bool feasible(const RandomLp& r, double u, double x, double tol) {
  const Lp2Problem& lp = r.lp;
  if (u < lp.u_lo - tol || u > lp.u_hi + tol || x < lp.x_lo - tol || x > lp.x_hi + tol) return false;
  for (int k = 0; k < lp.count; ++k) {
    const double v = r.p[k] * u + r.q[k] * x;
    if (v < r.lo[k] - tol * (1 + std::abs(r.lo[k])) || v > r.hi[k] + tol * (1 + std::abs(r.hi[k]))) return false;
  }
  return true;
}

// Brute force: the optimum of a bounded 2-D LP is at a vertex, the intersection of two boundary lines.
bool bruteForce(const RandomLp& r, double& best) {
  struct Line {
    double a, b, c;
  };
  std::vector<Line> lines = {{1, 0, r.lp.u_lo}, {1, 0, r.lp.u_hi}, {0, 1, r.lp.x_lo}, {0, 1, r.lp.x_hi}};
  for (int k = 0; k < r.lp.count; ++k) {
    if (std::isfinite(r.lo[k])) lines.push_back({r.p[k], r.q[k], r.lo[k]});
    if (std::isfinite(r.hi[k])) lines.push_back({r.p[k], r.q[k], r.hi[k]});
  }
  bool found = false;
  best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    for (std::size_t j = i + 1; j < lines.size(); ++j) {
      const double det = lines[i].a * lines[j].b - lines[i].b * lines[j].a;
      if (std::abs(det) < 1e-12) continue;
      const double u = (lines[i].c * lines[j].b - lines[i].b * lines[j].c) / det;
      const double x = (lines[i].a * lines[j].c - lines[i].c * lines[j].a) / det;
      if (!feasible(r, u, x, 1e-9)) continue;
      found = true;
      best = std::max(best, r.lp.c_u * u + r.lp.c_x * x);
    }
  }
  return found;
}

RandomLp makeLp(std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  RandomLp r;
  for (int k = 0; k < count; ++k) {
    r.p.push_back(unit(rng));
    r.q.push_back(unit(rng));
    // Around a random centre so that both feasible and infeasible problems occur.
    const double mid = 0.6 * unit(rng);
    const double half = 0.05 + std::abs(unit(rng));
    r.lo.push_back(rng() % 5 == 0 ? -std::numeric_limits<double>::infinity() : mid - half);
    r.hi.push_back(rng() % 5 == 0 ? std::numeric_limits<double>::infinity() : mid + half);
  }
  r.lp.c_u = unit(rng);
  r.lp.c_x = unit(rng);
  if (rng() % 4 == 0) r.lp.c_u = 0.0;
  r.lp.u_lo = -3.0;
  r.lp.u_hi = 3.0;
  r.lp.x_lo = rng() % 2 == 0 ? 0.0 : -2.0;
  r.lp.x_hi = 4.0;
  r.lp.p = r.p.data();
  r.lp.q = r.q.data();
  r.lp.lo = r.lo.data();
  r.lp.hi = r.hi.data();
  r.lp.count = count;
  return r;
}

}  // namespace

TEST_CASE("the Seidel LP matches brute-force vertex enumeration on random problems", "[seidel_lp]") {
  int feasible_count = 0;
  int infeasible_count = 0;
  for (std::uint64_t seed = 1; seed <= 3000; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    const RandomLp r = makeLp(rng, 1 + static_cast<int>(seed % 12));
    double best = 0.0;
    const bool exists = bruteForce(r, best);
    const duet::Lp2Result res = duet::solveLp2(r.lp);
    if (exists) {
      ++feasible_count;
      REQUIRE(res.status == Lp2Status::kOptimal);
      CHECK(feasible(r, res.u, res.x, 1e-8));
      CHECK(r.lp.c_u * res.u + r.lp.c_x * res.x == Approx(best).margin(1e-8));
    } else {
      ++infeasible_count;
      CHECK(res.status == Lp2Status::kInfeasible);
      CHECK(res.failed_row >= 0);
    }
  }
  // The generator must exercise both outcomes.
  CHECK(feasible_count > 300);
  CHECK(infeasible_count > 300);
}

TEST_CASE("the LP result does not depend on which feasible rows come first", "[seidel_lp]") {
  for (std::uint64_t seed = 1; seed <= 500; ++seed) {
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    RandomLp r = makeLp(rng, 10);
    const duet::Lp2Result a = duet::solveLp2(r.lp);
    // Rotate the rows.
    std::rotate(r.p.begin(), r.p.begin() + 3, r.p.end());
    std::rotate(r.q.begin(), r.q.begin() + 3, r.q.end());
    std::rotate(r.lo.begin(), r.lo.begin() + 3, r.lo.end());
    std::rotate(r.hi.begin(), r.hi.begin() + 3, r.hi.end());
    const duet::Lp2Result b = duet::solveLp2(r.lp);
    REQUIRE(a.status == b.status);
    if (a.status == Lp2Status::kOptimal) {
      CHECK(r.lp.c_u * a.u + r.lp.c_x * a.x == Approx(r.lp.c_u * b.u + r.lp.c_x * b.x).margin(1e-9));
    }
  }
}

TEST_CASE("an LP with contradictory parallel rows reports the row that emptied it", "[seidel_lp]") {
  const double p[] = {1.0, 0.0, 1.0};
  const double q[] = {1.0, 1.0, 1.0};
  const double lo[] = {0.0, -1.0, 2.0};
  const double hi[] = {1.0, 1.0, 3.0};
  Lp2Problem lp;
  lp.c_x = 1.0;
  lp.u_lo = -5;
  lp.u_hi = 5;
  lp.x_lo = -5;
  lp.x_hi = 5;
  lp.p = p;
  lp.q = q;
  lp.lo = lo;
  lp.hi = hi;
  lp.count = 3;
  const duet::Lp2Result res = duet::solveLp2(lp);
  CHECK(res.status == Lp2Status::kInfeasible);
  CHECK(res.failed_row == 2);
  CHECK(std::string(duet::to_string(res.status)) == "infeasible");
}
