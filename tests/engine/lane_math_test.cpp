// The panel kernel's exp and erfc (engine/lane_math.hpp) against 40-digit values and the C library.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "engine/lane_math.hpp"

// Lanes (32-byte vectors) pass by value to the always-inlined lane functions only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace breakup::engine {
namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();  // 2.2e-16

// (a, erfc(-a)) and (x, e^x), computed with mpmath at 40 digits and rounded to 17.
constexpr std::array<std::pair<double, double>, 13> erfc_negated_values{{
    {-20.0, 5.3958656116079009e-176},
    {-6.0, 2.1519736712498913e-17},
    {-3.0, 2.2090496998585441e-5},
    {-1.5, 3.3894853524689273e-2},
    {-0.5, 4.7950012218695346e-1},
    {-0.01, 9.8871658444415038e-1},
    {0.0, 1.0},
    {0.01, 1.0112834155558496},
    {0.5, 1.5204998778130465},
    {1.5, 1.9661051464753107},
    {3.0, 1.9999779095030014},
    {6.0, 2.0},
    {20.0, 2.0},
}};
constexpr std::array<std::pair<double, double>, 8> exp_values{{
    {-700.0, 9.8596765437597709e-305},
    {-300.0, 5.1482002224120138e-131},
    {-50.0, 1.9287498479639178e-22},
    {-10.0, 4.5399929762484852e-5},
    {-1.0, 0.36787944117144232},
    {-0.34657, 0.70710931990241989},
    {-1e-10, 0.9999999999},
    {0.0, 1.0},
}};

// The bounds of engine/lane_math.hpp: exp within 2 ulp; erfc(-a) within 1e-15 (1 + a^2) relative, the
// a^2 term being e's inheritance of the rounding of a^2 (the relative error of exp(-fl(a^2)) is a^2 eps / 2).
double erfc_bound(double a) {
  return 1e-15 * (1.0 + a * a);
}

TEST(LaneMath, ExpMatchesFortyDigitValues) {
  for (const auto& [x, expected] : exp_values)
    EXPECT_LE(std::abs(exp_nonpositive(x) - expected), 2.0 * eps * expected) << x;
  EXPECT_EQ(exp_nonpositive(-708.5), 0.0);  // below the documented range
  EXPECT_EQ(exp_nonpositive(-1e4), 0.0);
}

TEST(LaneMath, ErfcMatchesFortyDigitValues) {
  for (const auto& [a, expected] : erfc_negated_values) {
    const double e = exp_nonpositive(-a * a);
    EXPECT_LE(std::abs(erfc_negated(a, e) - expected), erfc_bound(a) * expected) << a;
  }
}

TEST(LaneMath, DenseGridAgainstTheCLibrary) {
  // glibc's exp is within 1 ulp and its erfc within a few (its manual's error table), so the tolerance
  // is this file's bound plus 3 ulp.
  double worst_exp = 0.0;
  double worst_erfc = 0.0;
  constexpr int points = 400000;
  for (int i = 0; i <= points; ++i) {
    const double a = -27.0 + 54.0 * i / points;
    const double x = -a * a;
    const double e = exp_nonpositive(x);
    if (x >= -708.0) worst_exp = std::max(worst_exp, std::abs(e - std::exp(x)) / std::exp(x));
    const double reference = std::erfc(-a);
    if (reference > 1e-300) {
      const double relative = std::abs(erfc_negated(a, e) - reference) / reference;
      worst_erfc = std::max(worst_erfc, relative / (erfc_bound(a) + 3.0 * eps));
    }
  }
  EXPECT_LE(worst_exp, 3.0 * eps);
  EXPECT_LE(worst_erfc, 1.0);
}

TEST(LaneMath, LanesAreIndependent) {
  // Each lane's value is that of the same argument alone (no lane reads another).
  const Lanes a = {-2.5, 0.0, 0.7, 9.0};
  const Lanes e = exp_nonpositive(-a * a);
  const Lanes f = erfc_negated(a, e);
  for (std::size_t j = 0; j < lane_count; ++j) {
    EXPECT_EQ(e[j], exp_nonpositive(-a[j] * a[j])) << j;
    EXPECT_EQ(f[j], erfc_negated(a[j], e[j])) << j;
  }
  EXPECT_EQ(lane_sum(Lanes{1.0, 1e-16, -1.0, 1e-16}), (1.0 + 1e-16) + (-1.0 + 1e-16));
}

}  // namespace
}  // namespace breakup::engine
