#include "duet/kinematics/robot_model.hpp"

#include "duet/kinematics/sincos.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace duet {

const char* to_string(JointType t) {
  switch (t) {
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "?";
}

int RobotModel::linkIndex(std::string_view name) const {
  for (int i = 0; i < numLinks(); ++i)
    if (links_[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

void RobotModel::finalize() {
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  velocity_.resize(n);
  acceleration_.resize(n);
  sampling_lower_.resize(n);
  sampling_upper_.resize(n);
  continuous_.resize(n);
  steps_.clear();
  link_steps_.clear();
  for (int i = 0; i < n; ++i) {
    const JointInfo& j = joints_[static_cast<std::size_t>(i)];
    lower_[i] = j.lower;
    upper_[i] = j.upper;
    velocity_[i] = j.velocity;
    acceleration_[i] = j.acceleration;
    continuous_[i] = j.type == JointType::kContinuous;
    sampling_lower_[i] = continuous_[i] ? -M_PI : j.lower;
    sampling_upper_[i] = continuous_[i] ? M_PI : j.upper;
    steps_.push_back(makeStep(j.X_PJ, &j.axis, j.type == JointType::kPrismatic));
  }
  for (const LinkInfo& L : links_) link_steps_.push_back(makeStep(L.X_JL, nullptr, false));
}

bool RobotModel::withinLimits(const Eigen::Ref<const VectorX>& q, double tol) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(q[i])) return false;
    if (continuous_[i]) continue;
    if (q[i] < lower_[i] - tol || q[i] > upper_[i] + tol) return false;
  }
  return true;
}

void RobotModel::setAccelerationLimits(const Eigen::Ref<const VectorX>& a) {
  if (a.size() != dof())
    throw std::invalid_argument("RobotModel '" + name_ + "': " + std::to_string(a.size()) +
                                " acceleration limits for " + std::to_string(dof()) + " joints");
  for (int i = 0; i < dof(); ++i) {
    if (!std::isfinite(a[i]) || a[i] <= 0.0)
      throw std::invalid_argument("RobotModel '" + name_ + "': acceleration limit of joint '" +
                                  joints_[static_cast<std::size_t>(i)].name + "' must be finite and > 0, got " +
                                  std::to_string(a[i]));
    joints_[static_cast<std::size_t>(i)].acceleration = a[i];
    acceleration_[i] = a[i];
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The chain. The running frame (R, p) lives in registers (Frame below; stored column-major, R[3 * col + row], only
// at the ends); each moving joint is one step p += R t; R = R F R_axis(q) whose arithmetic keeps only the
// structurally non-zero terms of F and t (docs/robots.md, "Forward kinematics and Jacobian", counts them). For
// the same R the kept terms add in the same order as a dense product would, so dropping exact zeros changes no
// bit; only the entries of F within kSnap of 0 or +-1 (the rounding residue of rpy angles such as pi/2) are moved
// onto those values. The sines and cosines of all joints come first, two at a time (sinCosAll).

namespace {

constexpr double kSnap = 1e-15;

double snapEntry(double x) {
  if (std::abs(x) <= kSnap) return 0.0;
  if (std::abs(x - 1.0) <= kSnap) return 1.0;
  if (std::abs(x + 1.0) <= kSnap) return -1.0;
  return x;
}

// The running frame as named scalars (no arrays), so that the compiler keeps it in registers through the
// chain: columns c0..c2 of R and the origin p; x and y share one SSE2 register (detail::V2).
using detail::V2;
struct V3 {
  V2 xy;
  double z;
  [[nodiscard]] double x() const { return xy[0]; }
  [[nodiscard]] double y() const { return xy[1]; }
};
[[gnu::always_inline]] inline V3 operator*(double a, const V3& v) { return {a * v.xy, a * v.z}; }
[[gnu::always_inline]] inline V3 operator+(const V3& a, const V3& b) { return {a.xy + b.xy, a.z + b.z}; }
[[gnu::always_inline]] inline V3 operator-(const V3& a, const V3& b) { return {a.xy - b.xy, a.z - b.z}; }

struct Frame {
  V3 c0, c1, c2, p;
};
template <int K>
[[gnu::always_inline]] inline V3& col(Frame& f) {
  if constexpr (K == 0) return f.c0;
  else if constexpr (K == 1) return f.c1;
  else return f.c2;
}

// p += R t, for the components of t in Mask (in index order, as the dense product adds them).
template <int Mask>
[[gnu::always_inline]] inline void translate(Frame& f, const double* t) {
  if constexpr ((Mask & 1) != 0) {
    V3 v = t[0] * f.c0;
    if constexpr ((Mask & 2) != 0) v = v + t[1] * f.c1;
    if constexpr ((Mask & 4) != 0) v = v + t[2] * f.c2;
    f.p = f.p + v;
  } else if constexpr ((Mask & 2) != 0) {
    V3 v = t[1] * f.c1;
    if constexpr ((Mask & 4) != 0) v = v + t[2] * f.c2;
    f.p = f.p + v;
  } else if constexpr ((Mask & 4) != 0) {
    f.p = f.p + t[2] * f.c2;
  }
}

[[gnu::always_inline]] inline void translateAny(int mask, Frame& f, const double* t) {
  switch (mask) {
    case 1: translate<1>(f, t); break;
    case 2: translate<2>(f, t); break;
    case 3: translate<3>(f, t); break;
    case 4: translate<4>(f, t); break;
    case 5: translate<5>(f, t); break;
    case 6: translate<6>(f, t); break;
    case 7: translate<7>(f, t); break;
    default: break;
  }
}

// R = R Rz(q): columns 0 and 1 turn, column 2 (the axis) stays.
[[gnu::always_inline]] inline void rotateZ(Frame& f, double c, double s) {
  const V3 x = f.c0;
  const V3 y = f.c1;
  f.c0 = c * x + s * y;
  f.c1 = c * y - s * x;
}

// R = R F Rz(q) with F.col(k) = g[k] e_Pk: the permutation moves no number and its signs go into the
// coefficients (c g0, s g1, ...), which gives the same bits as multiplying the permuted columns.
template <int P0, int P1, int P2>
[[gnu::always_inline]] inline void permZ(Frame& f, const double* g, double c, double s) {
  const double c0 = c * g[0], s0 = s * g[0], c1 = c * g[1], s1 = s * g[1], g2 = g[2];
  const V3 a = col<P0>(f);
  const V3 b = col<P1>(f);
  const V3 z = col<P2>(f);
  f.c0 = c0 * a + s1 * b;
  f.c1 = c1 * b - s0 * a;
  f.c2 = g2 * z;
}

[[gnu::always_inline]] inline void permZAny(const std::uint8_t* P, Frame& f, const double* g, double c, double s) {
  switch (P[0] * 3 + P[1]) {
    case 1: permZ<0, 1, 2>(f, g, c, s); break;
    case 2: permZ<0, 2, 1>(f, g, c, s); break;
    case 3: permZ<1, 0, 2>(f, g, c, s); break;
    case 5: permZ<1, 2, 0>(f, g, c, s); break;
    case 6: permZ<2, 0, 1>(f, g, c, s); break;
    default: permZ<2, 1, 0>(f, g, c, s); break;
  }
}

// R = R F with F.col(K0) = F(J0, K0) e_J0 (a unit column), the other two columns in the plane of the other
// two axes: 12 multiplications instead of 27.
template <int J0, int K0>
[[gnu::always_inline]] inline void plane(Frame& f, const double* F) {
  constexpr int J1 = J0 == 0 ? 1 : 0, J2 = J0 == 2 ? 1 : 2;
  constexpr int K1 = K0 == 0 ? 1 : 0, K2 = K0 == 2 ? 1 : 2;
  const double g = F[3 * K0 + J0];
  const double a1 = F[3 * K1 + J1], b1 = F[3 * K1 + J2], a2 = F[3 * K2 + J1], b2 = F[3 * K2 + J2];
  const V3 x = col<J1>(f);
  const V3 y = col<J2>(f);
  const V3 z = col<J0>(f);
  col<K1>(f) = a1 * x + b1 * y;
  col<K2>(f) = a2 * x + b2 * y;
  col<K0>(f) = g * z;
}

[[gnu::always_inline]] inline void planeAny(int j0, int k0, Frame& f, const double* F) {
  switch (j0 * 3 + k0) {
    case 0: plane<0, 0>(f, F); break;
    case 1: plane<0, 1>(f, F); break;
    case 2: plane<0, 2>(f, F); break;
    case 3: plane<1, 0>(f, F); break;
    case 4: plane<1, 1>(f, F); break;
    case 5: plane<1, 2>(f, F); break;
    case 6: plane<2, 0>(f, F); break;
    case 7: plane<2, 1>(f, F); break;
    default: plane<2, 2>(f, F); break;
  }
}

// R = R F, dense.
[[gnu::always_inline]] inline void dense(Frame& f, const double* F) {
  const V3 x = f.c0, y = f.c1, z = f.c2;
  f.c0 = F[0] * x + F[1] * y + F[2] * z;
  f.c1 = F[3] * x + F[4] * y + F[5] * z;
  f.c2 = F[6] * x + F[7] * y + F[8] * z;
}

// R.col(k) = g[k] R.col(P[k]) (run-time indices: links only, once per call).
inline void perm(Frame& f, const std::uint8_t* P, const double* g) {
  const V3 in[3] = {f.c0, f.c1, f.c2};
  f.c0 = g[0] * in[P[0]];
  f.c1 = g[1] * in[P[1]];
  f.c2 = g[2] * in[P[2]];
}

inline Frame load(const double* R, const double* p) {
  return {{V2{R[0], R[1]}, R[2]}, {V2{R[3], R[4]}, R[5]}, {V2{R[6], R[7]}, R[8]}, {V2{p[0], p[1]}, p[2]}};
}
inline void store(const Frame& f, double* R, double* p) {
  const V3* c[3] = {&f.c0, &f.c1, &f.c2};
  for (int k = 0; k < 3; ++k) {
    R[3 * k] = c[k]->x();
    R[3 * k + 1] = c[k]->y();
    R[3 * k + 2] = c[k]->z;
  }
  p[0] = f.p.x();
  p[1] = f.p.y();
  p[2] = f.p.z;
}

// The motion of a joint about (or along) any axis: R = R Rot(axis, q), or p += R axis q (prismatic). No shipped
// robot takes this path; it keeps Eigen's products of the previous routine.
[[gnu::noinline]] Frame generalMotion(const Frame f, const Eigen::Vector3d& axis, bool prismatic, double q) {
  double Ra[9], pa[3];
  store(f, Ra, pa);
  Eigen::Map<Eigen::Matrix3d> Rm(Ra);
  if (prismatic) {
    const Eigen::Vector3d d = Rm * (axis * q);
    for (int k = 0; k < 3; ++k) pa[k] += d[k];
  } else {
    const Eigen::Matrix3d Rq = Rm * Eigen::AngleAxisd(q, axis).toRotationMatrix();
    Rm = Rq;
  }
  return load(Ra, pa);
}

}  // namespace

RobotModel::ChainStep RobotModel::makeStep(const Eigen::Isometry3d& X, const Eigen::Vector3d* axis, bool prismatic) {
  ChainStep st;
  for (int k = 0; k < 3; ++k) {
    st.t[k] = X.translation()[k];
    if (st.t[k] != 0.0) st.t_mask = static_cast<std::uint8_t>(st.t_mask | (1u << k));
    for (int r = 0; r < 3; ++r) st.F[3 * k + r] = snapEntry(X.linear()(r, k));
  }
  if (axis != nullptr) st.axis = *axis;
  st.prismatic = prismatic;
  const auto at = [&](int r, int k) { return st.F[3 * k + r]; };
  // Rows of the non-zero entries per column.
  int nnz[3] = {0, 0, 0}, row[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r)
      if (at(r, k) != 0.0) {
        ++nnz[k];
        row[k] = r;
      }
  const auto unit = [&](int k) { return nnz[k] == 1 && std::abs(at(row[k], k)) == 1.0; };
  const bool is_perm = unit(0) && unit(1) && unit(2) && row[0] != row[1] && row[1] != row[2] && row[0] != row[2];
  int plane_col = -1;
  for (int k = 0; k < 3 && plane_col < 0 && !is_perm; ++k) {
    if (!unit(k)) continue;
    bool ok = true;
    for (int other = 0; other < 3; ++other)
      if (other != k && at(row[k], other) != 0.0) ok = false;
    if (ok) plane_col = k;
  }
  const bool z_joint = axis != nullptr && !prismatic && *axis == Eigen::Vector3d::UnitZ();
  if (is_perm) {
    for (int k = 0; k < 3; ++k) {
      st.perm[k] = static_cast<std::uint8_t>(row[k]);
      st.sign[k] = at(row[k], k);
    }
    const bool identity = row[0] == 0 && row[1] == 1 && row[2] == 2 && st.sign[0] == 1.0 && st.sign[1] == 1.0 &&
                          st.sign[2] == 1.0;
    st.kind = z_joint ? RotKind::kPermZ : (identity && axis == nullptr ? RotKind::kIdentity : RotKind::kPerm);
  } else if (plane_col >= 0) {
    st.kind = RotKind::kPlane;
    st.j0 = static_cast<std::uint8_t>(row[plane_col]);
    st.k0 = static_cast<std::uint8_t>(plane_col);
  } else {
    st.kind = RotKind::kDense;
  }
  if (axis != nullptr && !z_joint) st.kind = RotKind::kGeneral;
  return st;
}

// Runs joints 0..last; after joint i, visit(i, R, p) with its output frame (the joint's axis is R * axis and
// passes through p).
template <class Visit>
void RobotModel::chain(const double* q, int last, double* R, double* p, Visit&& visit) const {
  double c[kMaxDof];
  double s[kMaxDof];
  sinCosAll(q, last + 1, s, c);
  // Joint 0 from the identity: R t = t and R F = F exactly, so its step is only the joint motion.
  const ChainStep& st0 = steps_.front();
  Frame fr = load(st0.F, st0.t);
  if (st0.kind == RotKind::kGeneral) fr = generalMotion(fr, st0.axis, st0.prismatic, q[0]);
  else rotateZ(fr, c[0], s[0]);
  visit(0, static_cast<const Frame&>(fr));
  for (int i = 1; i <= last; ++i) {
    const ChainStep& st = steps_[static_cast<std::size_t>(i)];
    translateAny(st.t_mask, fr, st.t);
    switch (st.kind) {
      case RotKind::kPermZ:
        permZAny(st.perm, fr, st.sign, c[i], s[i]);
        break;
      case RotKind::kPlane:
        planeAny(st.j0, st.k0, fr, st.F);
        rotateZ(fr, c[i], s[i]);
        break;
      case RotKind::kDense:
        dense(fr, st.F);
        rotateZ(fr, c[i], s[i]);
        break;
      default:  // kGeneral
        dense(fr, st.F);
        fr = generalMotion(fr, st.axis, st.prismatic, q[i]);
        break;
    }
    visit(i, static_cast<const Frame&>(fr));
  }
  store(fr, R, p);
}

void RobotModel::linkPose(int link, const double* R, const double* p, Eigen::Isometry3d& X) const {
  const ChainStep& st = link_steps_[static_cast<std::size_t>(link)];
  Frame fr = load(R, p);
  translateAny(st.t_mask, fr, st.t);
  switch (st.kind) {
    case RotKind::kIdentity: break;
    case RotKind::kPerm: perm(fr, st.perm, st.sign); break;
    case RotKind::kPlane: planeAny(st.j0, st.k0, fr, st.F); break;
    default: dense(fr, st.F); break;
  }
  double Rl[9], pl[3];
  store(fr, Rl, pl);
  Eigen::Matrix4d& M = X.matrix();
  for (int k = 0; k < 3; ++k) {
    for (int r = 0; r < 3; ++r) M(r, k) = Rl[3 * k + r];
    M(3, k) = 0.0;
    M(k, 3) = pl[k];
  }
  M(3, 3) = 1.0;
}

namespace {
struct NoVisit {
  void operator()(int, const Frame&) const {}
};
}  // namespace

Eigen::Isometry3d RobotModel::forwardKinematics(const Eigen::Ref<const VectorX>& q) const {
  return forwardKinematics(q, tip_link_);
}

Eigen::Isometry3d RobotModel::forwardKinematics(const Eigen::Ref<const VectorX>& q, int link) const {
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  if (L.joint < 0) return L.X_JL;
  double R[9];
  double p[3];
  chain(q.data(), L.joint, R, p, NoVisit{});
  Eigen::Isometry3d X;
  linkPose(link, R, p, X);
  return X;
}

void RobotModel::forwardKinematicsAll(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d* X_BL) const {
  double Rs[kMaxDof][9];
  double ps[kMaxDof][3];
  double R[9];
  double p[3];
  if (dof() > 0)
    chain(q.data(), dof() - 1, R, p, [&](int i, const Frame& fr) { store(fr, Rs[i], ps[i]); });
  for (int l = 0; l < numLinks(); ++l) {
    const LinkInfo& L = links_[static_cast<std::size_t>(l)];
    if (L.joint < 0) X_BL[l] = L.X_JL;
    else linkPose(l, Rs[L.joint], ps[L.joint], X_BL[l]);
  }
}

void RobotModel::jacobianImpl(const Eigen::Ref<const VectorX>& q, int link, Eigen::Isometry3d& X_BL, Matrix6X& J,
                              JacobianFrame frame) const {
  const int n = dof();
  J.resize(6, n);
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  const int last = L.joint;
  double* Jd = J.data();
  for (int e = 6 * (last + 1); e < 6 * n; ++e) Jd[e] = 0.0;
  if (last < 0) {
    X_BL = L.X_JL;
    return;
  }
  // Column i from the frame of joint i: the axis w (the frame's z column for z joints) through its origin o.
  const auto axisOf = [&](int i, const Frame& fr) -> V3 {
    const ChainStep& st = steps_[static_cast<std::size_t>(i)];
    if (st.kind != RotKind::kGeneral) return fr.c2;
    const Eigen::Vector3d& a = st.axis;  // R * axis, in the order of Eigen's product
    return a[0] * fr.c0 + a[1] * fr.c1 + a[2] * fr.c2;
  };
  double R[9];
  double p[3];
  if (frame == JacobianFrame::kSpatial) {
    // The twist at the base origin: [o x w; w], straight from the pass.
    chain(q.data(), last, R, p, [&](int i, const Frame& fr) {
      double* Jc = Jd + 6 * i;
      const V3 w = axisOf(i, fr);
      const V3& o = fr.p;
      if (steps_[static_cast<std::size_t>(i)].prismatic) {
        Jc[0] = w.x();
        Jc[1] = w.y();
        Jc[2] = w.z;
        Jc[3] = Jc[4] = Jc[5] = 0.0;
      } else {
        Jc[0] = o.y() * w.z - o.z * w.y();
        Jc[1] = o.z * w.x() - o.x() * w.z;
        Jc[2] = o.x() * w.y() - o.y() * w.x();
        Jc[3] = w.x();
        Jc[4] = w.y();
        Jc[5] = w.z;
      }
    });
    linkPose(link, R, p, X_BL);
    return;
  }
  // Body / world-aligned: the velocity of the link origin, w x (p_L - o), so the pass keeps w and o.
  double ws[kMaxDof][3];
  double os[kMaxDof][3];
  chain(q.data(), last, R, p, [&](int i, const Frame& fr) {
    const V3 w = axisOf(i, fr);
    ws[i][0] = w.x();
    ws[i][1] = w.y();
    ws[i][2] = w.z;
    os[i][0] = fr.p.x();
    os[i][1] = fr.p.y();
    os[i][2] = fr.p.z;
  });
  linkPose(link, R, p, X_BL);
  const Eigen::Vector3d p_L = X_BL.translation();
  const Eigen::Matrix3d R_LB = X_BL.linear().transpose();
  for (int i = 0; i <= last; ++i) {
    const Eigen::Vector3d a(ws[i][0], ws[i][1], ws[i][2]);
    Eigen::Vector3d v;
    Eigen::Vector3d w;
    if (steps_[static_cast<std::size_t>(i)].prismatic) {
      v = a;
      w.setZero();
    } else {
      w = a;
      v = a.cross(p_L - Eigen::Vector3d(os[i][0], os[i][1], os[i][2]));
    }
    if (frame == JacobianFrame::kBody) {
      J.block<3, 1>(0, i) = R_LB * v;
      J.block<3, 1>(3, i) = R_LB * w;
    } else {
      J.block<3, 1>(0, i) = v;
      J.block<3, 1>(3, i) = w;
    }
  }
}

void RobotModel::jacobian(const Eigen::Ref<const VectorX>& q, Matrix6X& J, JacobianFrame frame, int link) const {
  Eigen::Isometry3d X;
  jacobianImpl(q, link < 0 ? tip_link_ : link, X, J, frame);
}

void RobotModel::forwardKinematicsAndJacobian(const Eigen::Ref<const VectorX>& q, Eigen::Isometry3d& X_BT, Matrix6X& J,
                                              JacobianFrame frame) const {
  jacobianImpl(q, tip_link_, X_BT, J, frame);
}

Eigen::Quaterniond RobotModel::rotationLift(const Eigen::Ref<const VectorX>& q, int link) const {
  // The fixed rotations' quaternions are any one of their two lifts (the same one on every call); the joint
  // rotations take the half angle of q itself, never reduced modulo 2 pi.
  Eigen::Quaterniond Q = Eigen::Quaterniond::Identity();
  const LinkInfo& L = links_[static_cast<std::size_t>(link)];
  for (int i = 0; i <= L.joint; ++i) {
    const JointInfo& j = joints_[static_cast<std::size_t>(i)];
    Q = Q * Eigen::Quaterniond(j.X_PJ.linear());
    if (j.type == JointType::kPrismatic) continue;
    const double h = 0.5 * q[i];
    const Eigen::Vector3d v = std::sin(h) * j.axis;
    Q = Q * Eigen::Quaterniond(std::cos(h), v.x(), v.y(), v.z());
  }
  return Q * Eigen::Quaterniond(L.X_JL.linear());
}

}  // namespace duet
