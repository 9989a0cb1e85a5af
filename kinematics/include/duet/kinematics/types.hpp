#pragma once
/// Vocabulary types shared by every duet module. SI units, radians, seconds.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace duet {

/// Largest number of joints of one bimanual state (both arms together). Per-arm vectors use the same type.
inline constexpr int kMaxDof = 16;

/// A joint-space vector with run-time size and inline storage: copies never touch the heap.
using VectorX = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxDof, 1>;
/// A 6 x n Jacobian with inline storage. Rows 0-2 are linear, rows 3-5 angular (twist order [v; w]).
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof>;
/// An n x n matrix with inline storage (n <= kMaxDof).
using MatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxDof, kMaxDof>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

/// Which arm of a bimanual setup. Exported files name joints by arm, never by role (roles can swap).
enum class Arm : int { kLeft = 0, kRight = 1 };
inline constexpr Arm other(Arm a) { return a == Arm::kLeft ? Arm::kRight : Arm::kLeft; }
inline constexpr int index(Arm a) { return static_cast<int>(a); }
inline constexpr const char* to_string(Arm a) { return a == Arm::kLeft ? "left" : "right"; }

}  // namespace duet
