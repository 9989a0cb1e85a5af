#pragma once
// Narrow phase of the collision module (internal): closed forms for sphere pairs and a GJK on convex cores.
//
// GJK: E. G. Gilbert, D. W. Johnson, S. S. Keerthi, "A fast procedure for computing the distance between
// complex objects in three-dimensional space", IEEE J. Robotics and Automation 4(2), 1988; the sub-simplex
// closest-point step follows the Voronoi-region case analysis of C. Ericson, "Real-Time Collision Detection"
// (2005), ch. 5.1. Spheres are handled as a point core plus a margin, so the GJK only sees polytopes and
// cylinders, on which it terminates exactly (polytopes) or to a relative tolerance (cylinders).
#include <algorithm>
#include <cmath>
#include <limits>

#include "duet/collision/collision_world.hpp"

namespace duet::narrow {

/// Tolerances of the narrow phase (one place).
inline constexpr int kGjkMaxIterations = 64;
inline constexpr double kGjkRelativeTolerance = 1e-12;  // on |v|^2 - v.w relative to |v|^2
inline constexpr double kGjkAbsoluteTolerance2 = 1e-24; // |v|^2 below this: touching / intersecting
inline constexpr double kFlatTetrahedron = 1e-9;        // 6 x volume / edge^3 below this: degenerate simplex

/// Kernels of a candidate pair, chosen at build time.
enum Kernel : std::uint8_t { kSphereSphere, kSphereBox, kSphereCylinder, kGjk };

/// A convex core with its margin, seen in a frame F by (R_FS, p_FS).
struct Core {
  CollisionShape::Kind kind;
  Eigen::Vector3d half;       // box half extents
  double radius;              // cylinder radius
  double half_length;         // cylinder half length
  const Eigen::Vector3d* v;   // hull vertices
  int n;
};

inline Core makeCore(const CollisionShape& s, const std::vector<Eigen::Vector3d>& hull) {
  return Core{s.kind, s.half_extents, s.radius, s.half_length,
              s.kind == CollisionShape::Kind::kHull ? hull.data() + s.hull_begin : nullptr, s.hull_count};
}

inline double coreMargin(const CollisionShape& s) { return s.kind == CollisionShape::Kind::kSphere ? s.radius : 0.0; }

/// Support point of the core in its own frame in direction d.
inline Eigen::Vector3d support(const Core& c, const Eigen::Vector3d& d) {
  switch (c.kind) {
    case CollisionShape::Kind::kSphere:
      return Eigen::Vector3d::Zero();
    case CollisionShape::Kind::kBox:
      return Eigen::Vector3d(d.x() >= 0.0 ? c.half.x() : -c.half.x(), d.y() >= 0.0 ? c.half.y() : -c.half.y(),
                             d.z() >= 0.0 ? c.half.z() : -c.half.z());
    case CollisionShape::Kind::kCylinder: {
      const double r2 = d.x() * d.x() + d.y() * d.y();
      Eigen::Vector3d p(0.0, 0.0, d.z() >= 0.0 ? c.half_length : -c.half_length);
      if (r2 > 0.0) {
        const double s = c.radius / std::sqrt(r2);
        p.x() = d.x() * s;
        p.y() = d.y() * s;
      }
      return p;
    }
    case CollisionShape::Kind::kHull: {
      int best = 0;
      double best_dot = c.v[0].dot(d);
      for (int i = 1; i < c.n; ++i) {
        const double dd = c.v[i].dot(d);
        if (dd > best_dot) {
          best_dot = dd;
          best = i;
        }
      }
      return c.v[best];
    }
  }
  return Eigen::Vector3d::Zero();
}

/// Squared distance from point p (box frame) to an axis-aligned box of half extents h centred at the origin.
inline double pointBoxDistance2(const Eigen::Vector3d& p, const Eigen::Vector3d& h) {
  const Eigen::Vector3d e = (p.cwiseAbs() - h).cwiseMax(0.0);
  return e.squaredNorm();
}

/// Signed-ish distance from point p (cylinder frame, axis z) to a solid cylinder: > 0 outside, <= 0 inside
/// (inside values are a lower bound magnitude only; callers use the sign).
inline double pointCylinderDistance(const Eigen::Vector3d& p, double radius, double half_length) {
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  const double dr = rho - radius;
  const double dz = std::abs(p.z()) - half_length;
  if (dr <= 0.0 && dz <= 0.0) return std::max(dr, dz);
  const double er = std::max(dr, 0.0);
  const double ez = std::max(dz, 0.0);
  return std::sqrt(er * er + ez * ez);
}

/// Separating-axis test of two oriented boxes (centre c, axes the columns of R, half extents h, all in one
/// frame): true only when some axis of the 15 proves them farther apart than `gap` (>= 0). A filter in
/// front of the GJK, which must then give "not within gap" too: |R_ij| is widened by kObbEpsilon, which
/// makes every projected radius larger (the cross-product axes of nearly parallel edges, whose rounding
/// would otherwise decide the test, never separate), and `gap` is taken wide by the caller's slack.
inline constexpr double kObbEpsilon = 1e-6;
inline bool obbSeparated(const Eigen::Vector3d& ca, const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ha,
                         const Eigen::Vector3d& cb, const Eigen::Matrix3d& Rb, const Eigen::Vector3d& hb, double gap) {
  const Eigen::Matrix3d R = Ra.transpose() * Rb;  // b's axes in a's frame
  const Eigen::Vector3d t = Ra.transpose() * (cb - ca);
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = std::abs(R(i, j)) + kObbEpsilon;
  // a's face axes (unit): |t_i| > ha_i + sum_j hb_j |R_ij| + gap.
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > ha[i] + hb[0] * A(i, 0) + hb[1] * A(i, 1) + hb[2] * A(i, 2) + gap) return true;
  // b's face axes.
  for (int j = 0; j < 3; ++j)
    if (std::abs(t[0] * R(0, j) + t[1] * R(1, j) + t[2] * R(2, j)) >
        ha[0] * A(0, j) + ha[1] * A(1, j) + ha[2] * A(2, j) + hb[j] + gap)
      return true;
  // Cross axes a_i x b_j (length <= 1, so a gap of `gap` along the unit axis is at least gap * |L| <= gap).
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double dist = std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j));
      const double ra = ha[i1] * A(i2, j) + ha[i2] * A(i1, j);
      const double rb = hb[j1] * A(i, j2) + hb[j2] * A(i, j1);
      const double len = std::sqrt(std::max(0.0, 1.0 - R(i, j) * R(i, j)));
      if (dist > ra + rb + gap * len) return true;
    }
  }
  return false;
}

/// The GJK simplex: up to 4 points of the Minkowski difference A - B.
struct Simplex {
  Eigen::Vector3d p[4];
  int n = 0;
};

// Closest point to the origin on segment (a, b); reduces the simplex to the supporting sub-simplex.
inline Eigen::Vector3d closestSegment(Simplex& s) {
  const Eigen::Vector3d a = s.p[0];
  const Eigen::Vector3d b = s.p[1];
  const Eigen::Vector3d ab = b - a;
  const double denom = ab.squaredNorm();
  const double t = denom > 0.0 ? -a.dot(ab) / denom : 0.0;
  if (t <= 0.0) {
    s.n = 1;
    return a;
  }
  if (t >= 1.0) {
    s.p[0] = b;
    s.n = 1;
    return b;
  }
  return a + t * ab;
}

// Closest point to the origin on triangle (a, b, c) (Ericson 5.1.5 with p = 0); reduces the simplex.
inline Eigen::Vector3d closestTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                       Simplex& out) {
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const Eigen::Vector3d ap = -a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    out.p[0] = a;
    out.n = 1;
    return a;
  }
  const Eigen::Vector3d bp = -b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    out.p[0] = b;
    out.n = 1;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    out.p[0] = a;
    out.p[1] = b;
    out.n = 2;
    return a + v * ab;
  }
  const Eigen::Vector3d cp = -c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    out.p[0] = c;
    out.n = 1;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    out.p[0] = a;
    out.p[1] = c;
    out.n = 2;
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    out.p[0] = b;
    out.p[1] = c;
    out.n = 2;
    return b + w * (c - b);
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {  // degenerate (collinear) triangle: fall back to its edges
    Simplex e1{{a, b}, 2};
    Simplex e2{{a, c}, 2};
    Simplex e3{{b, c}, 2};
    const Eigen::Vector3d q1 = closestSegment(e1);
    const Eigen::Vector3d q2 = closestSegment(e2);
    const Eigen::Vector3d q3 = closestSegment(e3);
    const double n1 = q1.squaredNorm(), n2 = q2.squaredNorm(), n3 = q3.squaredNorm();
    if (n1 <= n2 && n1 <= n3) {
      out = e1;
      return q1;
    }
    if (n2 <= n3) {
      out = e2;
      return q2;
    }
    out = e3;
    return q3;
  }
  const double denom = 1.0 / sum;
  out.p[0] = a;
  out.p[1] = b;
  out.p[2] = c;
  out.n = 3;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Closest point to the origin on tetrahedron s.p[0..3]; returns false (and leaves s) when the origin is inside.
inline bool closestTetrahedron(Simplex& s, Eigen::Vector3d& v) {
  const Eigen::Vector3d& a = s.p[0];
  const Eigen::Vector3d& b = s.p[1];
  const Eigen::Vector3d& c = s.p[2];
  const Eigen::Vector3d& d = s.p[3];
  // Faces and their opposite vertex.
  const Eigen::Vector3d* face[4][4] = {{&a, &b, &c, &d}, {&a, &c, &d, &b}, {&a, &d, &b, &c}, {&b, &d, &c, &a}};
  double best = std::numeric_limits<double>::infinity();
  Simplex best_s;
  bool any_outside = false;
  // A (nearly) flat tetrahedron cannot enclose the origin reliably: rounding decides the side tests. Treat
  // every face as a candidate then (the closest face point is the answer).
  const double edge2 = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (d - a).squaredNorm()});
  const double volume6 = std::abs((b - a).dot((c - a).cross(d - a)));
  const bool flat = volume6 <= kFlatTetrahedron * edge2 * std::sqrt(edge2);
  for (auto& f : face) {
    const Eigen::Vector3d n = (*f[1] - *f[0]).cross(*f[2] - *f[0]);
    const double side_origin = -f[0]->dot(n);
    const double side_opposite = (*f[3] - *f[0]).dot(n);
    // The origin is beyond this face when it lies on the other side from the opposite vertex.
    if (flat || side_origin * side_opposite < 0.0) {
      any_outside = true;
      Simplex t;
      const Eigen::Vector3d q = closestTriangle(*f[0], *f[1], *f[2], t);
      const double q2 = q.squaredNorm();
      if (q2 < best) {
        best = q2;
        best_s = t;
        v = q;
      }
    }
  }
  if (!any_outside) return false;
  s = best_s;
  return true;
}

/// Result of a GJK run on cores A and B (B given in A's frame by R, t).
struct GjkResult {
  bool intersect = false;  // cores within `margin` (boolean mode) or overlapping (distance mode)
  double distance = 0.0;   // distance between the cores (distance mode; 0 when overlapping)
};

/// GJK on the Minkowski difference A - B in A's frame. Boolean mode (`boolean` true): stops as soon as the
/// cores are proven closer than `margin` or farther. Distance mode: runs to convergence.
inline GjkResult gjk(const Core& A, const Core& B, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                     const Eigen::Vector3d& guess, double margin, bool boolean) {
  const double margin2 = margin * margin;
  auto supportAB = [&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
    const Eigen::Vector3d sa = support(A, d);
    const Eigen::Vector3d sb = support(B, -(R.transpose() * d));
    return sa - (R * sb + t);
  };
  Simplex s;
  Eigen::Vector3d v = guess.squaredNorm() > 0.0 ? guess : Eigen::Vector3d::UnitX();
  s.p[0] = supportAB(-v);
  s.n = 1;
  v = s.p[0];
  GjkResult r;
  for (int iter = 0; iter < kGjkMaxIterations; ++iter) {
    const double v2 = v.squaredNorm();
    if (v2 <= kGjkAbsoluteTolerance2) {
      r.intersect = true;
      r.distance = 0.0;
      return r;
    }
    if (boolean && v2 <= margin2) {
      r.intersect = true;
      r.distance = std::sqrt(v2);
      return r;
    }
    const Eigen::Vector3d w = supportAB(-v);
    const double vw = v.dot(w);
    // v.w / |v| is a lower bound of the core distance.
    if (boolean && vw > 0.0 && vw * vw > margin2 * v2) return r;
    if (v2 - vw <= kGjkRelativeTolerance * v2) break;  // converged: |v| is the distance
    bool duplicate = false;
    for (int i = 0; i < s.n; ++i) duplicate = duplicate || (s.p[i] - w).squaredNorm() <= 1e-28;
    if (duplicate) break;
    s.p[s.n++] = w;
    Eigen::Vector3d nv;
    switch (s.n) {
      case 2:
        nv = closestSegment(s);
        break;
      case 3: {
        const Eigen::Vector3d a = s.p[0], b = s.p[1], c = s.p[2];
        nv = closestTriangle(a, b, c, s);
        break;
      }
      default:
        if (!closestTetrahedron(s, nv)) {
          r.intersect = true;
          r.distance = 0.0;
          return r;
        }
        break;
    }
    // GJK decreases |v| strictly; no progress means rounding has taken over: stop with the current v.
    if (nv.squaredNorm() >= v2) break;
    v = nv;
  }
  const double d = std::sqrt(v.squaredNorm());
  r.distance = d;
  r.intersect = d <= margin;
  return r;
}

}  // namespace duet::narrow
