#include "duet/trajectory/path_spline.hpp"

#include <algorithm>
#include <cmath>

#include "duet/trajectory/tolerances.hpp"

namespace duet {

const char* to_string(PathStatus s) {
  switch (s) {
    case PathStatus::kOk: return "ok";
    case PathStatus::kZeroLength: return "zero-length path";
    case PathStatus::kTooFewWaypoints: return "too few waypoints (need at least 2)";
    case PathStatus::kBadDimension: return "bad dimension (need 1..16 joints)";
    case PathStatus::kNonFiniteWaypoint: return "non-finite waypoint coordinate";
  }
  return "unknown";
}

PathStatus PathSpline::build(const Eigen::Ref<const Eigen::MatrixXd>& waypoints) {
  dof_ = 0;
  dropped_ = 0;
  knots_.clear();
  coeffs_.clear();
  const int n = static_cast<int>(waypoints.rows());
  const int count = static_cast<int>(waypoints.cols());
  if (n < 1 || n > kMaxDof) return PathStatus::kBadDimension;
  if (count < 2) return PathStatus::kTooFewWaypoints;
  if (!waypoints.allFinite()) return PathStatus::kNonFiniteWaypoint;

  // Keep waypoints that differ from the last kept one; s = cumulative chord length.
  std::vector<int> kept;
  kept.reserve(static_cast<std::size_t>(count));
  kept.push_back(0);
  knots_.push_back(0.0);
  for (int k = 1; k < count; ++k) {
    const double d = (waypoints.col(k) - waypoints.col(kept.back())).norm();
    if (d <= trajectory_tol::kDuplicateWaypoint) {
      ++dropped_;
      continue;
    }
    kept.push_back(k);
    knots_.push_back(knots_.back() + d);
  }
  dof_ = n;
  const int num_knots = static_cast<int>(knots_.size());
  if (num_knots < 2 || knots_.back() <= trajectory_tol::kZeroLength) {
    // Constant path: one degenerate segment [0, 0] with q = first waypoint.
    knots_.assign({0.0, 0.0});
    coeffs_.assign(static_cast<std::size_t>(4 * n), 0.0);
    for (int j = 0; j < n; ++j) coeffs_[static_cast<std::size_t>(j)] = waypoints(j, 0);
    return PathStatus::kZeroLength;
  }

  // Natural cubic spline: second derivatives M_k solve the tridiagonal system
  //   h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1} = 6 (slope_k - slope_{k-1}),  M_0 = M_{K-1} = 0,
  // shared by every joint (Thomas algorithm with n right-hand sides).
  const int segs = num_knots - 1;
  std::vector<double> h(static_cast<std::size_t>(segs));
  for (int k = 0; k < segs; ++k) h[k] = knots_[k + 1] - knots_[k];
  Eigen::MatrixXd slope(n, segs);
  for (int k = 0; k < segs; ++k) slope.col(k) = (waypoints.col(kept[k + 1]) - waypoints.col(kept[k])) / h[k];
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, num_knots);
  const int inner = num_knots - 2;
  if (inner > 0) {
    std::vector<double> cprime(static_cast<std::size_t>(inner));
    Eigen::MatrixXd rhs(n, inner);
    for (int r = 0; r < inner; ++r) rhs.col(r) = 6.0 * (slope.col(r + 1) - slope.col(r));
    // Forward elimination; row r couples M_{r+1} with neighbours (sub = h_r, diag = 2(h_r+h_{r+1}), sup = h_{r+1}).
    double denom = 2.0 * (h[0] + h[1]);
    cprime[0] = h[1] / denom;
    rhs.col(0) /= denom;
    for (int r = 1; r < inner; ++r) {
      const double sub = h[r];
      denom = 2.0 * (h[r] + h[r + 1]) - sub * cprime[r - 1];
      cprime[r] = h[r + 1] / denom;
      rhs.col(r) = (rhs.col(r) - sub * rhs.col(r - 1)) / denom;
    }
    for (int r = inner - 2; r >= 0; --r) rhs.col(r) -= cprime[r] * rhs.col(r + 1);
    m.middleCols(1, inner) = rhs;
  }
  coeffs_.assign(static_cast<std::size_t>(4 * n * segs), 0.0);
  for (int k = 0; k < segs; ++k) {
    double* c = coeffs_.data() + static_cast<std::ptrdiff_t>(4 * n * k);
    for (int j = 0; j < n; ++j) {
      const double m0 = m(j, k);
      const double m1 = m(j, k + 1);
      c[j] = waypoints(j, kept[k]);
      c[n + j] = slope(j, k) - h[k] * (2.0 * m0 + m1) / 6.0;
      c[2 * n + j] = 0.5 * m0;
      c[3 * n + j] = (m1 - m0) / (6.0 * h[k]);
    }
  }
  return PathStatus::kOk;
}

int PathSpline::findSegment(double s) const {
  const int segs = static_cast<int>(knots_.size()) - 1;
  // First knot strictly greater than s, among knots 1..K-2; the segment is the one before it.
  const auto first = knots_.begin() + 1;
  const auto last = knots_.end() - 1;
  const auto it = std::upper_bound(first, last, s);
  const int k = static_cast<int>(it - knots_.begin()) - 1;
  return std::clamp(k, 0, segs - 1);
}

int PathSpline::findSegment(double s, int hint) const {
  const int segs = static_cast<int>(knots_.size()) - 1;
  int k = std::clamp(hint, 0, segs - 1);
  while (k + 1 < segs && s >= knots_[k + 1]) ++k;
  while (k > 0 && s < knots_[k]) --k;
  return k;
}

void PathSpline::evaluateInSegment(int segment, double s, double* q, double* dq, double* ddq) const {
  const int n = dof_;
  const double t = std::clamp(s, knots_[segment], knots_[segment + 1]) - knots_[segment];
  const double* c = coeffs_.data() + static_cast<std::ptrdiff_t>(4 * n * segment);
  const double* a = c;
  const double* b = c + n;
  const double* cc = c + 2 * n;
  const double* d = c + 3 * n;
  if (q != nullptr) {
    for (int j = 0; j < n; ++j) q[j] = a[j] + t * (b[j] + t * (cc[j] + t * d[j]));
  }
  if (dq != nullptr) {
    for (int j = 0; j < n; ++j) dq[j] = b[j] + t * (2.0 * cc[j] + 3.0 * t * d[j]);
  }
  if (ddq != nullptr) {
    for (int j = 0; j < n; ++j) ddq[j] = 2.0 * cc[j] + 6.0 * t * d[j];
  }
}

void PathSpline::evaluate(double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                          Eigen::Ref<Eigen::VectorXd> ddq) const {
  evaluateInSegment(findSegment(s), s, q.data(), dq.data(), ddq.data());
}

void PathSpline::position(double s, Eigen::Ref<Eigen::VectorXd> q) const {
  evaluateInSegment(findSegment(s), s, q.data(), nullptr, nullptr);
}

}  // namespace duet
