#pragma once
/// The planner's configuration-space metric (paper eq. 8): d(q, q') = || w ⊙ (q' ⊖ q) ||_2, where the wrapped
/// difference ⊖ maps the difference of a continuous joint to (-π, π] and is the plain difference elsewhere.
#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <numbers>
#include <stdexcept>
#include <string>

#include "duet/kinematics/types.hpp"

namespace duet {

/// 2π, the period of a wrapped (continuous) joint, rad.
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Maps an angle to (-π, π], rad. Exact (returns x unchanged) when x already lies in (-π, π].
inline double wrapAngle(double x) {
  if (x > std::numbers::pi || x <= -std::numbers::pi) {
    x = std::remainder(x, kTwoPi);  // in [-π, π]
    if (x <= -std::numbers::pi) x += kTwoPi;
  }
  return x;
}

/// Bit mask with bit i set for every dimension i in `dims` (the wrap mask of WeightedWrappedMetric).
/// Precondition: 0 <= i < kMaxDof.
inline constexpr std::uint32_t wrapMaskOf(std::initializer_list<int> dims) {
  std::uint32_t mask = 0;
  for (int i : dims) mask |= (std::uint32_t{1} << static_cast<unsigned>(i));
  return mask;
}

/// The weighted, wrapped joint-space metric of paper eq. 8, as a small value type (no virtuals, no heap).
/// Distances are in weighted radians (weights are dimensionless scale factors).
/// Thread-safety: immutable after construction; share freely between threads.
class WeightedWrappedMetric {
 public:
  /// Unweighted (all w_i = 1), nothing wrapped. Throws std::invalid_argument unless 1 <= dimension <= kMaxDof.
  explicit WeightedWrappedMetric(int dimension) : dimension_(dimension) {
    if (dimension < 1 || dimension > kMaxDof) {
      throw std::invalid_argument("WeightedWrappedMetric: dimension " + std::to_string(dimension) +
                                  " outside [1, " + std::to_string(kMaxDof) + "]");
    }
    weights_.fill(1.0);
    squared_weights_.fill(1.0);
  }

  /// Per-dimension weights w (size = dimension, each finite and > 0) and a wrap mask: bit i set means dimension i
  /// is a continuous joint whose difference is wrapped to (-π, π]. Throws std::invalid_argument on a bad size,
  /// a non-positive or non-finite weight, or mask bits at or beyond the dimension.
  WeightedWrappedMetric(const Eigen::Ref<const Eigen::VectorXd>& weights, std::uint32_t wrap_mask)
      : WeightedWrappedMetric(static_cast<int>(weights.size())) {
    for (int i = 0; i < dimension_; ++i) {
      const double w = weights[i];
      if (!(w > 0.0) || !std::isfinite(w)) {
        throw std::invalid_argument("WeightedWrappedMetric: weight " + std::to_string(i) + " = " +
                                    std::to_string(w) + " is not finite and positive");
      }
      weights_[static_cast<std::size_t>(i)] = w;
      squared_weights_[static_cast<std::size_t>(i)] = w * w;
    }
    const std::uint32_t valid = dimension_ >= 32 ? ~std::uint32_t{0}
                                                 : ((std::uint32_t{1} << static_cast<unsigned>(dimension_)) - 1U);
    if ((wrap_mask & ~valid) != 0U) {
      throw std::invalid_argument("WeightedWrappedMetric: wrap mask " + std::to_string(wrap_mask) +
                                  " names dimensions >= " + std::to_string(dimension_));
    }
    wrap_mask_ = wrap_mask;
  }

  /// Number of coordinates of a configuration.
  [[nodiscard]] int dimension() const { return dimension_; }
  /// Weight w_i of dimension i (0 <= i < dimension()).
  [[nodiscard]] double weight(int i) const { return weights_[static_cast<std::size_t>(i)]; }
  /// w_i², the factor of dimension i in the squared distance.
  [[nodiscard]] double squaredWeight(int i) const { return squared_weights_[static_cast<std::size_t>(i)]; }
  /// True if dimension i is wrapped (a continuous joint).
  [[nodiscard]] bool wraps(int i) const { return ((wrap_mask_ >> static_cast<unsigned>(i)) & 1U) != 0U; }
  /// The wrap mask (bit i set = dimension i wraps).
  [[nodiscard]] std::uint32_t wrapMask() const { return wrap_mask_; }

  /// (to ⊖ from)_i: wrapAngle(to_i - from_i) on wrapped dimensions, to_i - from_i elsewhere. Unweighted.
  /// Pointers address dimension() doubles; `out` may alias neither input.
  void difference(const double* from, const double* to, double* out) const {
    for (int i = 0; i < dimension_; ++i) {
      const double d = to[i] - from[i];
      out[i] = wraps(i) ? wrapAngle(d) : d;
    }
  }
  /// Eigen form of difference(); all three have size dimension() (unchecked in release builds).
  void difference(const Eigen::Ref<const Eigen::VectorXd>& from, const Eigen::Ref<const Eigen::VectorXd>& to,
                  Eigen::Ref<Eigen::VectorXd> out) const {
    difference(from.data(), to.data(), out.data());
  }

  /// d(a, b)², weighted rad². Pointers address dimension() doubles.
  [[nodiscard]] double squaredDistance(const double* a, const double* b) const {
    double sum = 0.0;
    for (int i = 0; i < dimension_; ++i) {
      const double d = component(a, b, i);
      sum += squared_weights_[static_cast<std::size_t>(i)] * d * d;
    }
    return sum;
  }

  /// d(a, b)² if it is < bound; otherwise some value >= bound (the sum is abandoned early). For scans.
  [[nodiscard]] double squaredDistanceBelow(const double* a, const double* b, double bound) const {
    double sum = 0.0;
    int i = 0;
    // Check the bound every 4 dimensions: often enough to skip most of a far point, rarely enough to stay cheap.
    for (; i + 4 <= dimension_; i += 4) {
      for (int k = i; k < i + 4; ++k) {
        const double d = component(a, b, k);
        sum += squared_weights_[static_cast<std::size_t>(k)] * d * d;
      }
      if (sum >= bound) return sum;
    }
    for (; i < dimension_; ++i) {
      const double d = component(a, b, i);
      sum += squared_weights_[static_cast<std::size_t>(i)] * d * d;
    }
    return sum;
  }

  /// d(a, b), weighted rad. Pointers address dimension() doubles.
  [[nodiscard]] double distance(const double* a, const double* b) const { return std::sqrt(squaredDistance(a, b)); }

  /// Eigen form of squaredDistance(); sizes must equal dimension() (unchecked in release builds).
  [[nodiscard]] double squaredDistance(const Eigen::Ref<const Eigen::VectorXd>& a,
                                       const Eigen::Ref<const Eigen::VectorXd>& b) const {
    return squaredDistance(a.data(), b.data());
  }
  /// Eigen form of distance(); sizes must equal dimension() (unchecked in release builds).
  [[nodiscard]] double distance(const Eigen::Ref<const Eigen::VectorXd>& a,
                                const Eigen::Ref<const Eigen::VectorXd>& b) const {
    return distance(a.data(), b.data());
  }

 private:
  // |b_i ⊖ a_i| (sign is irrelevant for the distance).
  [[nodiscard]] double component(const double* a, const double* b, int i) const {
    double d = std::abs(b[i] - a[i]);
    if (wraps(i) && d > std::numbers::pi) {
      d = std::abs(std::remainder(d, kTwoPi));
    }
    return d;
  }

  int dimension_;
  std::uint32_t wrap_mask_ = 0;
  std::array<double, kMaxDof> weights_{};
  std::array<double, kMaxDof> squared_weights_{};
};

}  // namespace duet
