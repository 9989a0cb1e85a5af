#pragma once
/// Sines and cosines of a joint vector for the forward kinematics hot path (RobotModel's chain): two arguments
/// at a time in SSE2 registers, no library call, deterministic. Within 2 ulp of the C library's sin and cos;
/// arguments beyond 1e5 rad (and non-finite ones) are handed to the C library. Header-only so the chain inlines
/// it; tests/kinematics/sincos_test.cpp holds it to the C library.
#include <bit>
#include <cmath>
#include <cstdint>

namespace duet {

namespace detail {
// GCC / Clang vector extension: two doubles in one SSE2 register, element-wise IEEE arithmetic (the same bits
// as scalar code).
typedef double V2 __attribute__((vector_size(16)));
typedef std::uint64_t U2 __attribute__((vector_size(16)));

// sin and cos of two arguments at once, for |x| <= kSinCosMax. Reduction x = k pi/2 + r with pi/2 in three parts
// (hi and mid carry 33 significant bits, so k hi and k mid are exact for |k| < 2^20 and x - k hi is exact), then
// the Taylor series of sin to r^17 and of cos to r^16 on |r| <= pi/4 (the first omitted terms are below
// 3e-18 of the result). k comes from the low bits of x 2/pi + 1.5 2^52 (round to nearest); its last two bits
// pick the quadrant by swapping the two series and flipping sign bits. Within 2 ulp of the C library's sin and
// cos (2e-16 absolute); deterministic (no library call, no FMA contraction in ISO C++ mode).
constexpr double kSinCosMax = 1e5;
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
constexpr double kPio2Hi = 0x1.921fb544p+0;
constexpr double kPio2Mid = 0x1.0b4611a6p-34;
constexpr double kPio2Lo = 0x1.3198a2e037073p-69;
constexpr double kRound = 0x1.8p52;
constexpr double kS3 = -1.0 / 6.0, kS5 = 1.0 / 120.0, kS7 = -1.0 / 5040.0, kS9 = 1.0 / 362880.0,
                 kS11 = -1.0 / 39916800.0, kS13 = 1.0 / 6227020800.0, kS15 = -1.0 / 1307674368000.0,
                 kS17 = 1.0 / 355687428096000.0;
constexpr double kC2 = -1.0 / 2.0, kC4 = 1.0 / 24.0, kC6 = -1.0 / 720.0, kC8 = 1.0 / 40320.0,
                 kC10 = -1.0 / 3628800.0, kC12 = 1.0 / 479001600.0, kC14 = -1.0 / 87178291200.0,
                 kC16 = 1.0 / 20922789888000.0;

[[gnu::always_inline]] inline void sinCos2(V2 x, V2& s, V2& c) {
  const V2 y = x * kTwoOverPi + kRound;
  const V2 k = y - kRound;
  const U2 kbits = std::bit_cast<U2>(y);
  const V2 r = ((x - k * kPio2Hi) - k * kPio2Mid) - k * kPio2Lo;
  const V2 r2 = r * r;
  const V2 ps =
      r + r * r2 * (kS3 + r2 * (kS5 + r2 * (kS7 + r2 * (kS9 + r2 * (kS11 + r2 * (kS13 + r2 * (kS15 + r2 * kS17)))))));
  const V2 pc =
      1.0 + r2 * (kC2 + r2 * (kC4 + r2 * (kC6 + r2 * (kC8 + r2 * (kC10 + r2 * (kC12 + r2 * (kC14 + r2 * kC16)))))));
  const U2 swap = -(kbits & 1u);  // odd quadrant: sin x = +-cos r, cos x = -+sin r
  const U2 psu = std::bit_cast<U2>(ps);
  const U2 pcu = std::bit_cast<U2>(pc);
  const U2 su = ((pcu & swap) | (psu & ~swap)) ^ ((kbits & 2u) << 62);
  const U2 cu = ((psu & swap) | (pcu & ~swap)) ^ (((kbits + 1u) & 2u) << 62);
  s = std::bit_cast<V2>(su);
  c = std::bit_cast<V2>(cu);
}

}  // namespace detail

/// s[i], c[i] = sin q[i], cos q[i] for i < n; s and c must hold n rounded up to even. Arguments beyond
/// detail::kSinCosMax (and non-finite ones) go to the C library.
[[gnu::always_inline]] inline void sinCosAll(const double* q, int n, double* s, double* c) {
  bool wide = false;
  for (int i = 0; i < n; i += 2) {
    const double a = q[i];
    const double b = i + 1 < n ? q[i + 1] : 0.0;
    const bool wa = !(std::abs(a) <= detail::kSinCosMax);
    const bool wb = !(std::abs(b) <= detail::kSinCosMax);
    wide = wide || wa || wb;
    detail::V2 sv, cv;
    detail::sinCos2(detail::V2{wa ? 0.0 : a, wb ? 0.0 : b}, sv, cv);
    s[i] = sv[0];
    c[i] = cv[0];
    s[i + 1] = sv[1];
    c[i + 1] = cv[1];
  }
  if (wide)
    for (int i = 0; i < n; ++i)
      if (!(std::abs(q[i]) <= detail::kSinCosMax)) {
        s[i] = std::sin(q[i]);
        c[i] = std::cos(q[i]);
      }
}

}  // namespace duet
