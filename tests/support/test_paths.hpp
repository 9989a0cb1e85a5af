#pragma once
#include <string>

namespace duet::test {
/// Absolute path of a file under the project's robots/ directory (e.g. "setups/dual_ur5.json").
std::string robotsPath(const std::string& relative);
/// Absolute path under the source tree / the build tree.
std::string sourcePath(const std::string& relative);
std::string binaryPath(const std::string& relative);

/// A shipped arm as the kinematics tests load it: robots/<urdf> from its base link to its tip link.
struct RobotCase {
  const char* name;
  const char* urdf;  ///< under robots/
  const char* base;
  const char* tip;
};
inline constexpr RobotCase kShippedArms[] = {
    {"ur5", "urdf/ur5.urdf", "base_link", "tool0"},
    {"iiwa14", "urdf/iiwa14_convex.urdf", "base", "iiwa_link_7"},
    {"gen3", "urdf/kinova_gen3.urdf", "base_link", "end_effector_link"},
};

/// Factor for wall-clock planning limits in tests: 1 in optimized builds, 20 under AddressSanitizer or
/// ThreadSanitizer or without optimization, where planning runs 5-20x slower (and CI runs two tests at
/// once). Limits only: what a test asserts does not change with it.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(__OPTIMIZE__)
inline constexpr double kTimeScale = 20.0;
#else
inline constexpr double kTimeScale = 1.0;
#endif
}  // namespace duet::test
