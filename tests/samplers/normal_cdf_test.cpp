// Inverse normal CDF (Wichura AS241) and truncation by inverse CDF (reference/campaign.md §B2).
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

// Quantiles computed with mpmath at 40 digits (sqrt(2) erfinv(2p - 1), or a root of ncdf(x) = p in the
// tails).
TEST(InverseNormalCdf, KnownQuantiles) {
  struct Quantile {
    double p;
    double z;
  };
  const Quantile quantiles[] = {
      {0.975, 1.9599639845400542355},  {0.025, -1.9599639845400542355},  {0.999, 3.0902323061678135415},
      {0.9, 1.281551565544600467},     {0.3, -0.52440051270804078404},   {1e-10, -6.3613409024040562047},
      {1e-20, -9.2623400897984075737}, {1e-300, -37.047096299361199237},
  };
  for (const Quantile& q : quantiles) {
    EXPECT_NEAR(inverse_normal_cdf(q.p), q.z, 2e-15 * std::fabs(q.z)) << "p = " << q.p;
  }
  EXPECT_EQ(inverse_normal_cdf(0.5), 0.0);
  EXPECT_EQ(inverse_normal_cdf(0.0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(inverse_normal_cdf(1.0), std::numeric_limits<double>::infinity());
}

// Phi(Phi^-1(p)) = p with Phi = 0.5 erfc(-x / sqrt 2), to 1e-14 relative where the round trip is well
// conditioned. In the tail d ln Phi / d ln |x| ~ x^2, so ulp-level relative errors in x (AS241, measured
// <= 5.7e-16 against mpmath) and in erfc's argument x / sqrt 2 are amplified x^2 times: the bound there is
// 2e-15 x^2 (e.g. 2.7e-12 at p = 1e-300, x = -37.05; the erfc-based Phi alone is off by 1.9e-13 there,
// measured with mpmath).
TEST(InverseNormalCdf, RoundTripsThroughTheErfcCdf) {
  for (double log10_p = -300.0; log10_p < -0.302; log10_p += 0.05) {
    for (const double p : {std::pow(10.0, log10_p), 1.0 - std::pow(10.0, log10_p)}) {
      if (p >= 1.0) continue;
      const double x = inverse_normal_cdf(p);
      const double tail_p = std::min(p, 1.0 - p);
      const double tail_round_trip = p < 0.5 ? normal_cdf(x) : normal_cdf(-x);
      EXPECT_NEAR(tail_round_trip, tail_p, std::max(1e-14, 2e-15 * x * x) * tail_p) << "p = " << p;
    }
  }
  for (double p = 0.001; p < 1.0; p += 0.001) EXPECT_NEAR(normal_cdf(inverse_normal_cdf(p)), p, 1e-14 * p);
}

// Inverse-CDF truncation maps u to the quantile of the truncated law: Phi(z) = Phi(a) + u (Phi(b) - Phi(a)).
// Oracle: that identity evaluated with Phi from erfc, checked on both sides of 0 and in the far upper tail
// (where direct evaluation would cancel: the implementation reflects to the lower side).
TEST(TruncatedStandardNormal, SatisfiesTheInverseCdfIdentity) {
  struct Interval {
    double low;
    double high;
  };
  for (const Interval interval : {Interval{-1.0, 2.0}, Interval{-4.0, -3.0}, Interval{1.5, 3.0}}) {
    const double p_low = normal_cdf(interval.low);
    const double mass = normal_cdf(interval.high) - p_low;
    for (double u = 0.01; u < 1.0; u += 0.01) {
      const double z = truncated_standard_normal(u, interval.low, interval.high);
      EXPECT_GE(z, interval.low);
      EXPECT_LE(z, interval.high);
      EXPECT_NEAR((normal_cdf(z) - p_low) / mass, u, 1e-12) << interval.low << " " << interval.high;
    }
  }
  // Far upper tail [8, 9]: the same identity with the upper-tail function Phi(-z), free of cancellation.
  const double upper_mass = normal_cdf(-8.0) - normal_cdf(-9.0);
  for (double u = 0.01; u < 1.0; u += 0.01) {
    const double z = truncated_standard_normal(u, 8.0, 9.0);
    EXPECT_NEAR((normal_cdf(-8.0) - normal_cdf(-z)) / upper_mass, u, 1e-12);
  }
}

TEST(TruncatedStandardNormal, InfiniteBoundsAreTheUntruncatedLaw) {
  const double infinity = std::numeric_limits<double>::infinity();
  for (double u = 0.05; u < 1.0; u += 0.05) {
    EXPECT_NEAR(truncated_standard_normal(u, -infinity, infinity), inverse_normal_cdf(u), 1e-15);
  }
  // One-sided: [0, inf) is the half normal, quantile Phi^-1((1 + u) / 2).
  for (double u = 0.05; u < 1.0; u += 0.05) {
    EXPECT_NEAR(truncated_standard_normal(u, 0.0, infinity), inverse_normal_cdf(0.5 + 0.5 * u), 1e-14);
  }
}

TEST(TruncatedStandardNormal, StaysInsideBoundsAtTheExtremeUniforms) {
  for (const double u : {0x1p-53, 1.0 - 0x1p-53}) {
    for (const auto& [low, high] : {std::pair{-1.0, 2.0}, std::pair{3.0, 3.5}, std::pair{-40.0, -38.0}}) {
      const double z = truncated_standard_normal(u, low, high);
      EXPECT_GE(z, low);
      EXPECT_LE(z, high);
      EXPECT_TRUE(std::isfinite(z));
    }
  }
}

}  // namespace
}  // namespace breakup::samplers
