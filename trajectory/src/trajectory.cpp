#include "duet/trajectory/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace duet {

const char* to_string(TrajectoryStatus s) {
  switch (s) {
    case TrajectoryStatus::kOk: return "ok";
    case TrajectoryStatus::kNotRetimed: return "result is not a successful retiming";
    case TrajectoryStatus::kPathMismatch: return "path does not match the retiming result";
    case TrajectoryStatus::kStorageTooSmall: return "sample storage too small";
    case TrajectoryStatus::kBadRate: return "rate must be finite and positive";
  }
  return "unknown";
}

const char* to_string(LimitCheckStatus s) {
  switch (s) {
    case LimitCheckStatus::kOk: return "ok";
    case LimitCheckStatus::kVelocityExceeded: return "velocity limit exceeded";
    case LimitCheckStatus::kAccelerationExceeded: return "acceleration limit exceeded";
    case LimitCheckStatus::kNonFinite: return "non-finite sample";
    case LimitCheckStatus::kBadInput: return "mismatched sizes or bad limits";
  }
  return "unknown";
}

TrajectoryStatus Trajectory::assign(const PathSpline& path, const ToppraResult& result) {
  s_.clear();
  sd_.clear();
  u_.clear();
  t_.clear();
  if (result.status != ToppraStatus::kOk && result.status != ToppraStatus::kZeroLengthPath) {
    return TrajectoryStatus::kNotRetimed;
  }
  const auto n = static_cast<std::size_t>(result.num_gridpoints);
  if (!path.valid() || n == 0 || result.s.size() != n || result.sdot.size() != n || result.time.size() != n ||
      result.sddot.size() != n || std::abs(result.s.back() - path.length()) > 1e-9 * (1.0 + path.length())) {
    return TrajectoryStatus::kPathMismatch;
  }
  path_ = path;
  s_.assign(result.s.begin(), result.s.end());
  sd_.assign(result.sdot.begin(), result.sdot.end());
  u_.assign(result.sddot.begin(), result.sddot.end());
  t_.assign(result.time.begin(), result.time.end());
  return TrajectoryStatus::kOk;
}

int Trajectory::interval(double t) const {
  const int last = static_cast<int>(t_.size()) - 2;  // intervals 0..N-2
  if (last < 0) return 0;
  // First gridpoint time strictly greater than t, among 1..N-2.
  const auto it = std::upper_bound(t_.begin() + 1, t_.end() - 1, t);
  return std::clamp(static_cast<int>(it - t_.begin()) - 1, 0, last);
}

void Trajectory::pathState(double t, double& s, double& sdot, double& sddot) const {
  if (t_.size() < 2) {
    s = s_.empty() ? 0.0 : s_[0];
    sdot = 0.0;
    sddot = 0.0;
    return;
  }
  const double tc = std::clamp(t, 0.0, t_.back());
  const auto i = static_cast<std::size_t>(interval(tc));
  const double tau = tc - t_[i];
  const double u = u_[i];
  s = std::clamp(s_[i] + sd_[i] * tau + 0.5 * u * tau * tau, s_[i], s_[i + 1]);
  sdot = std::max(0.0, sd_[i] + u * tau);
  sddot = u;
}

double Trajectory::s(double t) const {
  double s = 0.0, sd = 0.0, sdd = 0.0;
  pathState(t, s, sd, sdd);
  return s;
}

double Trajectory::sdot(double t) const {
  double s = 0.0, sd = 0.0, sdd = 0.0;
  pathState(t, s, sd, sdd);
  return sd;
}

void Trajectory::sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd,
                        Eigen::Ref<Eigen::VectorXd> qdd) const {
  double s = 0.0, sd = 0.0, sdd = 0.0;
  pathState(t, s, sd, sdd);
  const int n = path_.dof();
  double dq[kMaxDof];
  double ddq[kMaxDof];
  path_.evaluateInSegment(path_.findSegment(s), s, q.data(), dq, ddq);
  const double sd2 = sd * sd;
  for (int j = 0; j < n; ++j) {
    qd[j] = dq[j] * sd;
    qdd[j] = dq[j] * sdd + ddq[j] * sd2;
  }
}

int Trajectory::sampleCount(double rate_hz) const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) return 0;
  // Samples at k / rate for k < ceil(T rate), then T itself.
  // Saturates at INT_MAX for trajectories too long to sample (callers cap the count before allocating).
  const double periods = std::ceil(duration() * rate_hz - 1e-9);
  if (!(periods < static_cast<double>(std::numeric_limits<int>::max() - 1))) return std::numeric_limits<int>::max();
  return static_cast<int>(periods) + 1;
}

TrajectoryStatus Trajectory::checkSampling(std::span<double> times, const Eigen::Ref<Eigen::MatrixXd>& q,
                                           const Eigen::Ref<Eigen::MatrixXd>& qd,
                                           const Eigen::Ref<Eigen::MatrixXd>& qdd, double rate_hz) const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) return TrajectoryStatus::kBadRate;
  if (!valid()) return TrajectoryStatus::kNotRetimed;
  const int count = sampleCount(rate_hz);
  const int n = dof();
  if (static_cast<int>(times.size()) < count || q.cols() < count || qd.cols() < count || qdd.cols() < count ||
      q.rows() != n || qd.rows() != n || qdd.rows() != n) {
    return TrajectoryStatus::kStorageTooSmall;
  }
  return TrajectoryStatus::kOk;
}

TrajectoryStatus Trajectory::sampleAtRate(std::span<double> times, Eigen::Ref<Eigen::MatrixXd> q,
                                          Eigen::Ref<Eigen::MatrixXd> qd, Eigen::Ref<Eigen::MatrixXd> qdd,
                                          double rate_hz) const {
  const TrajectoryStatus st = checkSampling(times, q, qd, qdd, rate_hz);
  if (st != TrajectoryStatus::kOk) return st;
  const int count = sampleCount(rate_hz);
  for (int k = 0; k < count; ++k) {
    const double t = k + 1 == count ? duration() : static_cast<double>(k) / rate_hz;
    times[static_cast<std::size_t>(k)] = t;
    sample(t, q.col(k), qd.col(k), qdd.col(k));
  }
  return TrajectoryStatus::kOk;
}

double Trajectory::gridTimeScale(double rate_hz) const {
  const int count = sampleCount(rate_hz);
  if (count < 2 || !(duration() > 0.0)) return 1.0;
  return std::min(1.0, duration() * rate_hz / static_cast<double>(count - 1));
}

TrajectoryStatus Trajectory::sampleOnGrid(std::span<double> times, Eigen::Ref<Eigen::MatrixXd> q,
                                          Eigen::Ref<Eigen::MatrixXd> qd, Eigen::Ref<Eigen::MatrixXd> qdd,
                                          double rate_hz) const {
  const TrajectoryStatus st = checkSampling(times, q, qd, qdd, rate_hz);
  if (st != TrajectoryStatus::kOk) return st;
  const int count = sampleCount(rate_hz);
  const double lambda = gridTimeScale(rate_hz);
  for (int k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    times[static_cast<std::size_t>(k)] = t;
    sample(k + 1 == count ? duration() : lambda * t, q.col(k), qd.col(k), qdd.col(k));
    qd.col(k) *= lambda;
    qdd.col(k) *= lambda * lambda;
  }
  return TrajectoryStatus::kOk;
}

LimitCheckReport checkSampledLimits(std::span<const double> times, const Eigen::Ref<const Eigen::MatrixXd>& qd,
                                    const Eigen::Ref<const Eigen::MatrixXd>& qdd, const RetimingLimits& limits,
                                    double tol) {
  LimitCheckReport rep;
  const auto n = qd.rows();
  const auto count = static_cast<Eigen::Index>(times.size());
  if (qdd.rows() != n || limits.velocity.size() != n || limits.acceleration.size() != n || qd.cols() < count ||
      qdd.cols() < count || !(tol >= 0.0) || !(limits.velocity.array() > 0.0).all() ||
      !(limits.acceleration.array() > 0.0).all() || !limits.velocity.allFinite() ||
      !limits.acceleration.allFinite()) {
    rep.status = LimitCheckStatus::kBadInput;
    return rep;
  }
  auto record = [&](LimitCheckStatus st, Eigen::Index k, Eigen::Index j, double value, double limit) {
    if (rep.status != LimitCheckStatus::kOk) return;
    rep.status = st;
    rep.sample = static_cast<int>(k);
    rep.joint = static_cast<int>(j);
    rep.time = times[static_cast<std::size_t>(k)];
    rep.value = value;
    rep.limit = limit;
  };
  for (Eigen::Index k = 0; k < count; ++k) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = qd(j, k);
      const double a = qdd(j, k);
      if (!std::isfinite(v) || !std::isfinite(a)) {
        record(LimitCheckStatus::kNonFinite, k, j, std::isfinite(v) ? a : v, 0.0);
        continue;
      }
      const double rv = std::abs(v) / limits.velocity[j];
      const double ra = std::abs(a) / limits.acceleration[j];
      rep.max_velocity_ratio = std::max(rep.max_velocity_ratio, rv);
      rep.max_acceleration_ratio = std::max(rep.max_acceleration_ratio, ra);
      if (rv > 1.0 + tol) record(LimitCheckStatus::kVelocityExceeded, k, j, v, limits.velocity[j]);
      if (ra > 1.0 + tol) record(LimitCheckStatus::kAccelerationExceeded, k, j, a, limits.acceleration[j]);
    }
  }
  return rep;
}

}  // namespace duet
