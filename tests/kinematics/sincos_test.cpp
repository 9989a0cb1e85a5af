// The chain's sines and cosines (duet/kinematics/sincos.hpp) against the C library's, over seeded random arguments
// at every scale the joints see (and beyond, where the C library takes over).
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "duet/kinematics/sincos.hpp"

namespace {

// Distance from a to the reference b in units of the last place of b (b == 0 requires a == 0).
double ulps(double a, double b) {
  if (a == b) return 0.0;
  const double ab = std::abs(b);
  if (ab == 0.0) return std::numeric_limits<double>::infinity();
  return std::abs(a - b) / (std::nextafter(ab, std::numeric_limits<double>::infinity()) - ab);
}

}  // namespace

TEST_CASE("sinCosAll is within 2 ulp of std::sin and std::cos on 10^6 random arguments", "[sincos]") {
  std::mt19937_64 rng(20261226);
  double s[16], c[16], q[16];
  for (int n = 0; n < 1000000 / 7; ++n) {
    const int kind = n % 5;
    for (int i = 0; i < 7; ++i) {
      if (kind == 0) q[i] = std::uniform_real_distribution<double>(-7.0, 7.0)(rng);
      else if (kind == 1) q[i] = std::uniform_real_distribution<double>(-1e5, 1e5)(rng);
      else if (kind == 2) q[i] = std::uniform_real_distribution<double>(-50.0, 50.0)(rng);
      // near the quadrant boundaries k pi/2, where the reduced argument is smallest
      else if (kind == 3) q[i] = std::round(std::uniform_real_distribution<double>(-2e4, 2e4)(rng)) * (M_PI / 2) +
                                 std::uniform_real_distribution<double>(-1e-6, 1e-6)(rng);
      // tiny arguments, down to 1e-300
      else q[i] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng) *
                  std::pow(10.0, std::uniform_real_distribution<double>(-300.0, 0.0)(rng));
    }
    duet::sinCosAll(q, 7, s, c);
    for (int i = 0; i < 7; ++i) {
      INFO("x = " << q[i]);
      const double es = ulps(s[i], std::sin(q[i]));
      const double ec = ulps(c[i], std::cos(q[i]));
      REQUIRE(es <= 2.0);
      REQUIRE(ec <= 2.0);
    }
  }
}

TEST_CASE("sinCosAll hands arguments beyond 1e5 rad and non-finite ones to the C library, bit for bit", "[sincos]") {
  std::mt19937_64 rng(20261227);
  double s[16], c[16], q[16];
  for (int n = 0; n < 10000; ++n) {
    const int count = 1 + n % 16;
    for (int i = 0; i < count; ++i) {
      const double mag = std::pow(10.0, std::uniform_real_distribution<double>(0.0, 300.0)(rng));
      q[i] = (i + n) % 3 == 0 ? std::uniform_real_distribution<double>(-3.0, 3.0)(rng)
                              : (rng() % 2 == 0 ? mag : -mag) + 1e5;
    }
    if (n % 100 == 0) q[0] = std::numeric_limits<double>::quiet_NaN();
    if (n % 100 == 1) q[count - 1] = -std::numeric_limits<double>::infinity();
    duet::sinCosAll(q, count, s, c);
    for (int i = 0; i < count; ++i) {
      INFO("x = " << q[i]);
      if (std::abs(q[i]) <= 1e5) {
        REQUIRE(ulps(s[i], std::sin(q[i])) <= 2.0);
        REQUIRE(ulps(c[i], std::cos(q[i])) <= 2.0);
      } else if (std::isnan(std::sin(q[i]))) {
        REQUIRE(std::isnan(s[i]));
        REQUIRE(std::isnan(c[i]));
      } else {
        REQUIRE(s[i] == std::sin(q[i]));
        REQUIRE(c[i] == std::cos(q[i]));
      }
    }
  }
}
