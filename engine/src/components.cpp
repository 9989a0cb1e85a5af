#include "duet/engine/components.hpp"

#include <cmath>
#include <cstdio>

namespace duet {

namespace {
std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", x);
  return buf;
}
}  // namespace

LiftClass::LiftClass(const BimanualSystem& sys) : sys_(sys) {
  defined_ = true;
  for (Arm a : {Arm::kLeft, Arm::kRight})
    for (const JointInfo& j : sys.setup().arm(a).model->joints())
      if (j.type == JointType::kContinuous) defined_ = false;
}

Eigen::Quaterniond LiftClass::relativeLift(const VectorX& q) const {
  VectorX ql, qr;
  sys_.toLeftRight(q, ql, qr);
  const ArmSetup& L = sys_.setup().arm(Arm::kLeft);
  const ArmSetup& R = sys_.setup().arm(Arm::kRight);
  // The tool frames' fixed offsets (X_EeT) multiply on the right: they rotate every lift alike and cannot
  // change a sign, so the lifts of the ee links in the world are enough.
  const Eigen::Quaterniond QL = Eigen::Quaterniond(L.X_WB.linear()) * L.model->rotationLift(ql, L.ee_link);
  const Eigen::Quaterniond QR = Eigen::Quaterniond(R.X_WB.linear()) * R.model->rotationLift(qr, R.ee_link);
  return QL.conjugate() * QR;
}

int LiftClass::compare(const VectorX& a, const VectorX& b) const {
  if (!defined_) return 0;
  return relativeLift(a).coeffs().dot(relativeLift(b).coeffs()) >= 0.0 ? 1 : -1;
}

const char* const LiftClass::kReason =
    "no continuous motion joins them: the unit-quaternion lift of the tools' relative rotation (continuous in the "
    "joint readings) has opposite signs at the two ends, and every motion that keeps the relative pose keeps its "
    "sign (the relative rotation is fixed, so its lift is one of two opposite quaternions and cannot jump)";

std::string LiftClass::explain(const VectorX& b) const {
  std::string m = kReason;
  std::string shifts;
  for (int i = 0; i < sys_.dof(); ++i) {
    const double lo = sys_.lower()[i], hi = sys_.upper()[i];
    for (double s : {-2.0 * M_PI, 2.0 * M_PI}) {
      const double x = b[i] + s;
      if (x < lo || x > hi) continue;
      if (!shifts.empty()) shifts += ", ";
      shifts += sys_.jointName(i) + " read " + num(x) + " instead of " + num(b[i]);
    }
  }
  if (shifts.empty()) return m + " (no joint of the goal can be read 2 pi away within its limits)";
  return m + "; the same physical goal with one joint read 2 pi away is in the start's class: " + shifts;
}

}  // namespace duet
