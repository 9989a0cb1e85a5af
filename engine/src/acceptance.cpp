#include "duet/engine/acceptance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace duet {

const char* to_string(AcceptanceCheck c) {
  switch (c) {
    case AcceptanceCheck::kPassed: return "passed";
    case AcceptanceCheck::kInvalidInput: return "invalid samples";
    case AcceptanceCheck::kResidual: return "residual";
    case AcceptanceCheck::kPositionLimit: return "position limit";
    case AcceptanceCheck::kVelocity: return "velocity";
    case AcceptanceCheck::kAcceleration: return "acceleration";
    case AcceptanceCheck::kStep: return "step";
    case AcceptanceCheck::kVelocityConsistency: return "velocity consistency";
    case AcceptanceCheck::kAccelerationConsistency: return "acceleration consistency";
    case AcceptanceCheck::kCollision: return "collision";
    case AcceptanceCheck::kClearance: return "clearance";
    case AcceptanceCheck::kBetweenSamples: return "clearance between samples";
  }
  return "?";
}

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Records a failure: the report keeps the first failed check in enum order and, within it, the worst value.
void fail(AcceptanceReport& r, AcceptanceCheck c, int sample, int joint, double time, double value, double limit) {
  if (r.failed != AcceptanceCheck::kPassed && (r.failed < c || (r.failed == c && value <= r.value))) return;
  r.failed = c;
  r.sample = sample;
  r.joint = joint;
  r.time = time;
  r.value = value;
  r.limit = limit;
}

bool validTolerance(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

TrajectoryVerifier::TrajectoryVerifier(const BimanualSystem& sys, const AcceptanceSettings& settings)
    : sys_(sys),
      settings_(settings),
      ctx_{CollisionContext(sys.world()), CollisionContext(sys.world()), CollisionContext(sys.world())} {
  for (double v : {settings.residual_tolerance, settings.position_tolerance, settings.limit_tolerance, settings.clearance,
                   settings.velocity_consistency, settings.acceleration_consistency})
    if (!validTolerance(v))
      throw std::invalid_argument("AcceptanceSettings: every tolerance and the clearance must be finite and >= 0, got " +
                                  num(v));
  const CollisionWorld& world = sys.world();
  const auto& shapes = world.shapes();
  double shape_reach[2] = {0.0, 0.0};
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const CollisionShape& s = shapes[i];
    if (s.arm < 0) continue;
    moving_.push_back(static_cast<int>(i));
    const RobotModel& m = *sys.setup().arms[s.arm].model;
    const LinkInfo& link = m.links()[static_cast<std::size_t>(s.link)];
    const double r = link.X_JL.translation().norm() + (s.X_PS * s.bound_center).norm() + s.bound_radius;
    shape_reach[s.arm] = std::max(shape_reach[s.arm], r);
  }
  for (const CandidatePair& p : world.candidatePairs())
    if (p.cls == PairClass::kSelf) self_pairs_.push_back(p);
  self_motion_.assign(self_pairs_.size(), 0.0);
  for (int a = 0; a < 2; ++a) {
    const RobotModel& m = *sys.setup().arms[a].model;
    double chain = 0.0, slack = 0.0;
    for (const JointInfo& j : m.joints()) {
      chain += j.X_PJ.translation().norm();
      slack += j.acceleration / 8.0;
    }
    reach_[a] = chain + shape_reach[a];
    spline_slack_[a] = slack;
  }
}

AcceptanceReport TrajectoryVerifier::verify(const SampleView& s, SystemWorkspace& ws) {
  AcceptanceReport r;
  const int n = sys_.dof();
  const int N = static_cast<int>(s.time.size());
  const bool sizes = N >= 1 && s.q.rows() == n && s.qd.rows() == n && s.qdd.rows() == n && s.q.cols() == N &&
                     s.qd.cols() == N && s.qdd.cols() == N;
  bool finite = sizes && s.q.allFinite() && s.qd.allFinite() && s.qdd.allFinite();
  for (int k = 0; finite && k < N; ++k)
    finite = std::isfinite(s.time[static_cast<std::size_t>(k)]) && (k == 0 || s.time[static_cast<std::size_t>(k)] >
                                                                                  s.time[static_cast<std::size_t>(k - 1)]);
  if (!finite) {
    r.failed = AcceptanceCheck::kInvalidInput;
    r.message = sizes ? "the samples have a non-finite value or times that do not increase"
                      : "the sample arrays disagree in size with each other or with the system";
    return r;
  }
  checkJoints(s, r);
  if (r.passed()) checkCollisions(s, r, ws);
  if (r.failed == AcceptanceCheck::kPassed) return r;
  const std::string where = " at sample " + std::to_string(r.sample) + " (t = " + num(r.time) + " s)";
  const std::string joint = r.joint >= 0 ? " of " + sys_.jointName(r.joint) : "";
  switch (r.failed) {
    case AcceptanceCheck::kResidual:
      r.message = "residual " + num(r.value) + " above " + num(r.limit) + where;
      break;
    case AcceptanceCheck::kPositionLimit:
      r.message = "position" + joint + " beyond its limit by " + num(r.value) + " rad" + where;
      break;
    case AcceptanceCheck::kVelocity:
    case AcceptanceCheck::kAcceleration:
    case AcceptanceCheck::kStep:
      r.message = std::string(to_string(r.failed)) + joint + " at " + num(r.value) + "x its limit" + where +
                  " (finite differences of the exported positions)";
      break;
    case AcceptanceCheck::kVelocityConsistency:
    case AcceptanceCheck::kAccelerationConsistency:
      r.message = std::string("exported ") +
                  (r.failed == AcceptanceCheck::kVelocityConsistency ? "velocity" : "acceleration") + joint +
                  " differs from the positions' differences by " + num(r.value) + "x its limit (tolerance " +
                  num(r.limit) + ")" + where;
      break;
    case AcceptanceCheck::kCollision:
      r.message = "collision" + where + (r.pair.empty() ? "" : ": " + r.pair);
      break;
    case AcceptanceCheck::kClearance:
      r.message = "clearance " + num(r.value * 1e3) + " mm below " + num(r.limit * 1e3) + " mm" + where +
                  (r.pair.empty() ? "" : ": " + r.pair);
      break;
    case AcceptanceCheck::kBetweenSamples:
      r.message = "clearance " + num(r.value * 1e3) + " mm" + where + " (" + r.pair + ") does not cover the required " +
                  num(settings_.clearance * 1e3) + " mm plus the motion to the neighbouring samples (a body point may move " +
                  num(r.limit * 1e3) + " mm; half of it counts against an obstacle)";
      break;
    default:
      r.message = std::string(to_string(r.failed)) + where;
  }
  return r;
}

void TrajectoryVerifier::checkJoints(const SampleView& s, AcceptanceReport& r) const {
  const int n = sys_.dof();
  const int N = static_cast<int>(s.time.size());
  const VectorX& vmax = sys_.velocityLimits();
  const VectorX& amax = sys_.accelerationLimits();
  const VectorX& lo = sys_.lower();
  const VectorX& hi = sys_.upper();
  const double lim = 1.0 + settings_.limit_tolerance;
  auto t = [&](int k) { return s.time[static_cast<std::size_t>(k)]; };
  for (int k = 0; k < N; ++k) {
    const ConstraintResidual res = sys_.residual(s.q.col(k));
    r.max_residual_position = std::max(r.max_residual_position, res.position_error);
    r.max_residual_rotation = std::max(r.max_residual_rotation, res.rotation_error);
    const double worst = std::max(res.position_error, res.rotation_error);
    if (worst > settings_.residual_tolerance) fail(r, AcceptanceCheck::kResidual, k, -1, t(k), worst, settings_.residual_tolerance);
    for (int j = 0; j < n; ++j) {
      const double q = s.q(j, k);
      const double excess = std::max(lo[j] - q, q - hi[j]);
      if (excess > settings_.position_tolerance) fail(r, AcceptanceCheck::kPositionLimit, k, j, t(k), excess, settings_.position_tolerance);
    }
  }
  if (N < 2) return;
  // The independent checker's differences: one-sided at the ends, second-order central inside (non-uniform grid).
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < N; ++k) {
      double v = 0.0, a = 0.0;
      bool interior = false;
      if (k == 0) {
        v = (s.q(j, 1) - s.q(j, 0)) / (t(1) - t(0));
      } else if (k == N - 1) {
        v = (s.q(j, N - 1) - s.q(j, N - 2)) / (t(N - 1) - t(N - 2));
      } else {
        const double h0 = t(k) - t(k - 1), h1 = t(k + 1) - t(k);
        const double s0 = (s.q(j, k) - s.q(j, k - 1)) / h0, s1 = (s.q(j, k + 1) - s.q(j, k)) / h1;
        v = (s1 * h0 + s0 * h1) / (h0 + h1);
        a = 2.0 * (s1 - s0) / (h0 + h1);
        interior = true;
      }
      const double rv = std::abs(v) / vmax[j];
      r.max_velocity_ratio = std::max(r.max_velocity_ratio, rv);
      if (rv > lim) fail(r, AcceptanceCheck::kVelocity, k, j, t(k), rv, lim);
      const double mv = std::abs(s.qd(j, k) - v) / vmax[j];
      if (interior) {
        r.max_velocity_mismatch = std::max(r.max_velocity_mismatch, mv);
        if (mv > settings_.velocity_consistency)
          fail(r, AcceptanceCheck::kVelocityConsistency, k, j, t(k), mv, settings_.velocity_consistency);
        const double ra = std::abs(a) / amax[j];
        r.max_acceleration_ratio = std::max(r.max_acceleration_ratio, ra);
        if (ra > lim) fail(r, AcceptanceCheck::kAcceleration, k, j, t(k), ra, lim);
        const double lo_a = std::min({s.qdd(j, k - 1), s.qdd(j, k), s.qdd(j, k + 1)});
        const double hi_a = std::max({s.qdd(j, k - 1), s.qdd(j, k), s.qdd(j, k + 1)});
        const double ma = std::max({0.0, lo_a - a, a - hi_a}) / amax[j];
        r.max_acceleration_mismatch = std::max(r.max_acceleration_mismatch, ma);
        if (ma > settings_.acceleration_consistency)
          fail(r, AcceptanceCheck::kAccelerationConsistency, k, j, t(k), ma, settings_.acceleration_consistency);
      }
      if (k + 1 < N) {
        const double rs = std::abs(s.q(j, k + 1) - s.q(j, k)) / (vmax[j] * (t(k + 1) - t(k)));
        r.max_step_ratio = std::max(r.max_step_ratio, rs);
        if (rs > lim) fail(r, AcceptanceCheck::kStep, k, j, t(k), rs, lim);
      }
    }
  }
}

double TrajectoryVerifier::armDeviation(int arm, const Eigen::Ref<const Eigen::VectorXd>& qa,
                                        const Eigen::Ref<const Eigen::VectorXd>& qb, double dt) const {
  const int nL = sys_.leaderDof(), nF = sys_.followerDof();
  const bool leader = arm == index(sys_.leader());
  const double dq = leader ? (qb.head(nL) - qa.head(nL)).cwiseAbs().sum() : (qb.tail(nF) - qa.tail(nF)).cwiseAbs().sum();
  return reach_[arm] * (0.25 * dq * dq + spline_slack_[arm] * dt * dt);
}

double TrajectoryVerifier::relativeStepMotion(int a, int b, const CollisionContext& ca, const CollisionContext& cb,
                                              const Eigen::Ref<const Eigen::VectorXd>& qa,
                                              const Eigen::Ref<const Eigen::VectorXd>& qb, double dt) const {
  const CollisionWorld& world = sys_.world();
  const CollisionShape& sb = world.shapes()[static_cast<std::size_t>(b)];
  const Eigen::Isometry3d Ya = world.shapePose(ca, a).inverse() * world.shapePose(ca, b);
  const Eigen::Isometry3d Yb = world.shapePose(cb, a).inverse() * world.shapePose(cb, b);
  const double dc = (Yb * sb.bound_center - Ya * sb.bound_center).norm();
  const double rot = (Yb.linear() - Ya.linear()).norm() / std::sqrt(2.0);
  return dc + sb.bound_radius * rot + armDeviation(sb.arm, qa, qb, dt);
}

bool TrajectoryVerifier::clearByPairClass(const SampleView& s, int k, const CollisionContext* prev,
                                          const CollisionContext& cur, const CollisionContext* next, double m,
                                          SystemWorkspace& ws) {
  const CollisionWorld& world = sys_.world();
  const double c = settings_.clearance;
  sys_.toLeftRight(s.q.col(k), ws.q_left, ws.q_right);
  if (world.minimumDistance(ws.q_left, ws.q_right, ws.collision, mask(PairClass::kScene)).distance < c + 0.5 * m)
    return false;
  const PairClassMask others = mask(PairClass::kArmArm) | mask(PairClass::kObject);
  if (world.minimumDistance(ws.q_left, ws.q_right, ws.collision, others).distance < c + m) return false;
  if (self_pairs_.empty()) return true;
  std::fill(self_motion_.begin(), self_motion_.end(), 0.0);
  for (int side : {-1, 1}) {
    const CollisionContext* cj = side < 0 ? prev : next;
    if (cj == nullptr) continue;
    const int j = k + side;
    const double dt = std::abs(s.time[static_cast<std::size_t>(j)] - s.time[static_cast<std::size_t>(k)]);
    for (std::size_t p = 0; p < self_pairs_.size(); ++p)
      self_motion_[p] = std::max(self_motion_[p], relativeStepMotion(self_pairs_[p].a, self_pairs_[p].b, cur, *cj,
                                                                     s.q.col(k), s.q.col(j), dt));
  }
  for (std::size_t p = 0; p < self_pairs_.size(); ++p)
    if (world.pairDistanceAt(self_pairs_[p], cur) < c + 0.5 * self_motion_[p]) return false;
  return true;
}

double TrajectoryVerifier::stepMotion(const CollisionContext& a, const CollisionContext& b,
                                      const Eigen::Ref<const Eigen::VectorXd>& qa,
                                      const Eigen::Ref<const Eigen::VectorXd>& qb, double dt) const {
  const CollisionWorld& world = sys_.world();
  const auto& shapes = world.shapes();
  double chord = 0.0;
  for (const int i : moving_) {
    const CollisionShape& s = shapes[static_cast<std::size_t>(i)];
    const Eigen::Isometry3d Xa = world.shapePose(a, i), Xb = world.shapePose(b, i);
    const double dc = (Xb * s.bound_center - Xa * s.bound_center).norm();
    const double rot = (Xb.linear() - Xa.linear()).norm() / std::sqrt(2.0);
    chord = std::max(chord, dc + s.bound_radius * rot);
  }
  // Deviation of any body point from its chord along the step: |p''| <= 2 R (sum |dq|)^2 on the joint-space
  // line, at most a quarter of that from the chord; plus a spline's distance from that line.
  const double deviation = std::max(armDeviation(0, qa, qb, dt), armDeviation(1, qa, qb, dt));
  return chord + deviation;
}

void TrajectoryVerifier::checkCollisions(const SampleView& s, AcceptanceReport& r, SystemWorkspace& ws) {
  const CollisionWorld& world = sys_.world();
  const int N = static_cast<int>(s.time.size());
  auto ctx = [&](int k) -> CollisionContext& { return ctx_[k % 3]; };
  auto poses = [&](int k) {
    sys_.toLeftRight(s.q.col(k), ws.q_left, ws.q_right);
    world.updatePoses(ws.q_left, ws.q_right, ctx(k));
  };
  auto motion = [&](int k) {  // from sample k to k + 1, both posed
    const double dt = s.time[static_cast<std::size_t>(k + 1)] - s.time[static_cast<std::size_t>(k)];
    const double m = stepMotion(ctx(k), ctx(k + 1), s.q.col(k), s.q.col(k + 1), dt);
    r.max_sample_motion = std::max(r.max_sample_motion, m);
    return m;
  };
  const double c = settings_.clearance;
  poses(0);
  double before = 0.0, after = 0.0;
  if (N > 1) {
    poses(1);
    after = motion(0);
  }
  for (int k = 0; k < N; ++k) {
    const double m = std::max(before, after);
    ++r.collision_checks;
    // Two moving bodies may approach by 2 m over a step, a body and an obstacle by m.
    if (!world.isClearAt(ctx(k), c + m, c + 0.5 * m) &&
        !clearByPairClass(s, k, k > 0 ? &ctx(k - 1) : nullptr, ctx(k), k + 1 < N ? &ctx(k + 1) : nullptr, m, ws)) {
      // Name what is wrong: contact, too little clearance, or too little to cover the motion.
      sys_.toLeftRight(s.q.col(k), ws.q_left, ws.q_right);
      const DistanceReport d = world.minimumDistance(ws.q_left, ws.q_right, ws.collision);
      const double tk = s.time[static_cast<std::size_t>(k)];
      if (d.distance <= 0.0) fail(r, AcceptanceCheck::kCollision, k, -1, tk, 0.0, 0.0);
      else if (d.distance <= c) fail(r, AcceptanceCheck::kClearance, k, -1, tk, d.distance, c);
      else fail(r, AcceptanceCheck::kBetweenSamples, k, -1, tk, d.distance, m);
      r.pair = d.valid ? d.pair.first + " vs " + d.pair.second : "";
      return;
    }
    before = after;
    after = 0.0;
    if (k + 2 < N) {
      poses(k + 2);
      after = motion(k + 1);
    }
  }
}

}  // namespace duet
