// Statistics kernels against exact values (reference/campaign.md §c T8, §B7), closed forms and slow oracles.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "samplers/samplers.hpp"
#include "statistics/statistics.hpp"
#include "tests/statistics/type7_oracle.hpp"

namespace breakup::statistics {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<double> one_to_ten() {
  return {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
}

std::vector<double> normal_sample(std::uint64_t seed, std::uint64_t run, std::size_t n) {
  const samplers::Stream stream(seed, run, 7);
  std::vector<double> values(n);
  for (std::size_t i = 0; i < n; ++i) values[i] = samplers::inverse_normal_cdf(stream.uniform01(i));
  return values;
}

using test::type7_oracle;

TEST(Percentiles, Type7OfOneToTen) {
  // campaign.md §c T8: P25 = 3.25, P50 = 5.5, P90 = 9.1
  const auto x = one_to_ten();
  EXPECT_NEAR(percentile_type7(x, 0.25), 3.25, 1e-15);
  EXPECT_NEAR(percentile_type7(x, 0.50), 5.5, 1e-15);
  EXPECT_NEAR(percentile_type7(x, 0.90), 9.1, 1e-14);
  EXPECT_EQ(percentile_type7(x, 0.0), 1.0);
  EXPECT_EQ(percentile_type7(x, 1.0), 10.0);
}

TEST(Percentiles, BandSummaryMatchesSortedOracleAndNormalQuantiles) {
  const auto values = normal_sample(11, 0, 10000);
  std::vector<double> work = values;
  work.push_back(kNaN);  // NaN never enters the summary (campaign.md §c T8)
  const BandPoint point = summarize_values(work);
  EXPECT_EQ(point.live, 10000);
  for (std::size_t k = 0; k < kBandProbabilities.size(); ++k) {
    const double p = kBandProbabilities[k];
    EXPECT_NEAR(point.percentiles[k], type7_oracle(values, p), 1e-12) << p;
    // quantile SE = sqrt(p (1 - p) / N) / phi(z_p) (campaign.md §c T8); 4 SE
    const double z = samplers::inverse_normal_cdf(p);
    const double se = std::sqrt(p * (1 - p) / 10000.0) / (std::exp(-0.5 * z * z) / std::sqrt(2 * kPi));
    EXPECT_NEAR(point.percentiles[k], z, 4 * se) << p;
  }
  EXPECT_NEAR(point.mean, 0.0, 4 * 0.01);
  EXPECT_NEAR(point.std, 1.0, 4 * 0.00707);  // SE of s ~ 1 / sqrt(2 N)
  EXPECT_EQ(point.min, *std::min_element(values.begin(), values.end()));
  EXPECT_EQ(point.max, *std::max_element(values.begin(), values.end()));
}

TEST(Percentiles, BandSummaryEqualsFullSortOnTiesOutliersAndInfinities) {
  // The bucketed selection must give exactly the order statistics of a full sort (the oracle: std::sort, then
  // type 7 on the sorted array) whatever the spread: heavy ties, one far outlier that squeezes every other
  // value into one bucket, +-inf, all equal, small n.
  std::vector<std::vector<double>> cases;
  std::vector<double> ties;
  for (int i = 0; i < 1000; ++i) ties.push_back(static_cast<double>(i % 7));
  cases.push_back(ties);
  std::vector<double> outlier = normal_sample(3, 0, 999);
  outlier.push_back(1e300);
  cases.push_back(outlier);
  std::vector<double> infinite = normal_sample(3, 1, 500);
  infinite.push_back(std::numeric_limits<double>::infinity());
  infinite.push_back(-std::numeric_limits<double>::infinity());
  cases.push_back(infinite);
  cases.push_back(std::vector<double>(300, 2.5));
  for (const std::size_t n : {1u, 2u, 3u, 7u, 8u, 131u}) cases.push_back(normal_sample(4, n, n));
  for (const auto& values : cases) {
    std::vector<double> work = values;
    const BandPoint point = summarize_values(work);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k = 0; k < kBandProbabilities.size(); ++k) {
      const double expected = percentile_type7(sorted, kBandProbabilities[k]);  // NaN where -inf meets inf
      EXPECT_TRUE(point.percentiles[k] == expected ||
                  (std::isnan(expected) && std::isnan(point.percentiles[k])))
          << values.size() << " values, p = " << kBandProbabilities[k] << ": " << point.percentiles[k]
          << " != " << expected;
    }
    std::sort(work.begin(), work.end());
    EXPECT_EQ(work, sorted);  // only reordered
  }
}

TEST(Moments, OneToTenWithIntervals) {
  // campaign.md §c T8 (t_0.975,9 = 2.2621572; chi2_9: 2.7003895 / 19.0227677)
  const auto x = one_to_ten();
  const MomentSummary m = summarize_moments(x);
  EXPECT_EQ(m.count, 10);
  EXPECT_NEAR(m.mean, 5.5, 1e-14);
  EXPECT_NEAR(m.std, 3.0276504, 1e-7);
  EXPECT_NEAR(m.mean_interval.low, 3.3341494, 1e-7);
  EXPECT_NEAR(m.mean_interval.high, 7.6658506, 1e-7);
  EXPECT_NEAR(m.std_interval.low, 2.0825245, 1e-7);
  EXPECT_NEAR(m.std_interval.high, 5.5273093, 1e-7);
}

TEST(Moments, NonFiniteExcludedAndCounted) {
  std::vector<double> x = one_to_ten();
  x.push_back(kNaN);
  x.push_back(std::numeric_limits<double>::infinity());
  const MomentSummary m = summarize_moments(x);
  EXPECT_EQ(m.count, 10);
  EXPECT_NEAR(m.mean, 5.5, 1e-14);
}

TEST(Moments, IntervalCoverageOverSeeds) {
  // 2000 replicated samples of n = 20 from N(3, 1): coverage 0.95 +- 4 sqrt(0.95 0.05 / 2000) = +-0.0195
  int mean_covered = 0, std_covered = 0;
  constexpr int kReplicates = 2000;
  for (int r = 0; r < kReplicates; ++r) {
    auto values = normal_sample(2024, static_cast<std::uint64_t>(r), 20);
    for (double& v : values) v += 3.0;
    const MomentSummary m = summarize_moments(values);
    mean_covered += (m.mean_interval.low <= 3.0 && 3.0 <= m.mean_interval.high) ? 1 : 0;
    std_covered += (m.std_interval.low <= 1.0 && 1.0 <= m.std_interval.high) ? 1 : 0;
  }
  EXPECT_NEAR(mean_covered / double(kReplicates), 0.95, 0.0195);
  EXPECT_NEAR(std_covered / double(kReplicates), 0.95, 0.0195);
}

TEST(OrderStatistics, MinimumRunsMatchCampaignTable) {
  // campaign.md §B7: p = 0.95 -> 59, 0.99 -> 299, 0.99865 (3 sigma) -> 2218, 0.999 -> 2995
  EXPECT_EQ(order_statistic_minimum_runs(0.95), 59);
  EXPECT_EQ(order_statistic_minimum_runs(0.99), 299);
  EXPECT_EQ(order_statistic_minimum_runs(0.99865), 2218);
  EXPECT_EQ(order_statistic_minimum_runs(0.999), 2995);
  // ceil(ln 0.05 / ln Phi(k)) for k = 1, 2, 3: 18, 131, 2218
  EXPECT_EQ(supported_sigma_level(17), 0);
  EXPECT_EQ(supported_sigma_level(18), 1);
  EXPECT_EQ(supported_sigma_level(130), 1);
  EXPECT_EQ(supported_sigma_level(131), 2);
  EXPECT_EQ(supported_sigma_level(2217), 2);
  EXPECT_EQ(supported_sigma_level(2218), 3);
}

TEST(OrderStatistics, MaximumOfFiftyNineExceedsP95WithExactProbability) {
  // campaign.md §c T8: N = 59 iid U(0,1), P(max >= 0.95) = 1 - 0.95^59 = 0.9515; 10^4 replicas, +-0.0086
  int hits = 0;
  for (std::uint64_t r = 0; r < 10000; ++r) {
    const samplers::Stream stream(99, r, 3);
    double largest = 0.0;
    for (std::uint64_t j = 0; j < 59; ++j) largest = std::max(largest, stream.uniform01(j));
    hits += largest >= 0.95 ? 1 : 0;
  }
  EXPECT_NEAR(hits / 10000.0, 1.0 - std::pow(0.95, 59), 0.0086);
}

// Binomial tail P(X >= k) and P(X <= k) for X ~ B(n, p), summed term by term (slow oracle).
double binomial_upper_tail(int k, int n, double p) {
  double sum = 0.0;
  for (int i = k; i <= n; ++i) {
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) + i * std::log(p) +
                    (n - i) * std::log1p(-p));
  }
  return sum;
}

TEST(ClopperPearson, ClosedFormsAndTailOracle) {
  // k = 0: upper = 1 - (alpha/2)^(1/n); k = n: lower = (alpha/2)^(1/n)
  const Interval none = clopper_pearson(0, 100);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 1.0 - std::pow(0.025, 0.01), 1e-12);
  const Interval all = clopper_pearson(100, 100);
  EXPECT_NEAR(all.low, std::pow(0.025, 0.01), 1e-12);
  EXPECT_EQ(all.high, 1.0);
  // campaign.md §B7: one-sided 95 % (a 90 % two-sided interval's upper end) with 0 of 100: 1 - 0.05^(1/100)
  EXPECT_NEAR(clopper_pearson(0, 100, 0.90).high, 0.0295, 5e-5);
  // Interior: the bounds solve P(X >= k | low) = alpha/2 and P(X <= k | high) = alpha/2.
  for (const auto& [k, n] : std::vector<std::pair<int, int>>{{5, 20}, {1, 823}, {40, 100}}) {
    const Interval ci = clopper_pearson(k, n);
    EXPECT_NEAR(binomial_upper_tail(k, n, ci.low), 0.025, 1e-9) << k << "/" << n;
    EXPECT_NEAR(1.0 - binomial_upper_tail(k + 1, n, ci.high), 0.025, 1e-9) << k << "/" << n;
  }
  // a published value: 5 of 20 -> [0.0866, 0.4910]
  EXPECT_NEAR(clopper_pearson(5, 20).low, 0.0866, 5e-5);
  EXPECT_NEAR(clopper_pearson(5, 20).high, 0.4910, 5e-5);
}

TEST(Bootstrap, ReproducibleAndCoversMean) {
  // campaign.md §c T8: B = 1000 percentile CI of the mean of N(0,1), N = 10^4, within [-0.03, 0.03],
  // width about 2 1.96 0.01 (allowing 10 %: the width of B = 1000 percentile bounds scatters by a few %).
  const auto values = normal_sample(5, 1, 10000);
  const SampleStatistics mean = [](std::span<double> sample, std::span<double> out) {
    double sum = 0.0;
    for (const double v : sample) sum += v;
    out[0] = sum / static_cast<double>(sample.size());
  };
  const BootstrapSettings settings{1000, 0.95, 123, samplers::kFirstPostProcessingSlot};
  const auto first = bootstrap_intervals(values, mean, 1, settings);
  const auto again = bootstrap_intervals(values, mean, 1, settings);
  EXPECT_EQ(first[0].low, again[0].low);
  EXPECT_EQ(first[0].high, again[0].high);
  EXPECT_GE(first[0].low, -0.03);
  EXPECT_LE(first[0].high, 0.03);
  EXPECT_NEAR(first[0].high - first[0].low, 2 * 1.96 * 0.01, 0.1 * 2 * 1.96 * 0.01);
}

TEST(Bootstrap, PercentileIntervalsEqualSortingEachResample) {
  // bootstrap_percentile_intervals counts how often each order statistic is drawn instead of sorting the
  // resample: the same resamples must give bit-identical intervals to the generic form with a sort (oracle).
  auto values = normal_sample(6, 2, 1001);
  for (std::size_t i = 0; i < 50; ++i) values[i] = values[i + 50];  // ties
  const SampleStatistics sorted_percentiles = [](std::span<double> sample, std::span<double> out) {
    std::sort(sample.begin(), sample.end());
    for (std::size_t k = 0; k < kBandProbabilities.size(); ++k)
      out[k] = percentile_type7(sample, kBandProbabilities[k]);
  };
  const BootstrapSettings settings{200, 0.95, 99, samplers::kFirstPostProcessingSlot + 5};
  const auto oracle = bootstrap_intervals(values, sorted_percentiles, kBandProbabilities.size(), settings);
  const auto counted = bootstrap_percentile_intervals(values, kBandProbabilities, settings);
  ASSERT_EQ(counted.size(), oracle.size());
  for (std::size_t k = 0; k < oracle.size(); ++k) {
    EXPECT_EQ(counted[k].low, oracle[k].low) << k;
    EXPECT_EQ(counted[k].high, oracle[k].high) << k;
  }
}

TEST(Convergence, RowsAtPowersOfTwoAndTheEnd) {
  std::vector<double> values(100);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<double>(i + 1);
  values[3] = kNaN;  // skipped: the rows count finite values
  const auto rows = convergence_table(values);
  ASSERT_EQ(rows.size(), 4u);  // 16, 32, 64, 99
  EXPECT_EQ(rows[0].count, 16);
  EXPECT_EQ(rows[3].count, 99);
  // first 16 finite values: 1, 2, 3, 5, ..., 17 -> mean (153 - 4) / 16
  EXPECT_NEAR(rows[0].mean, (153.0 - 4.0) / 16.0, 1e-12);
}

// Slow Spearman oracle: ranks by counting, Pearson of the ranks by the textbook formula.
double spearman_oracle(const std::vector<double>& x, const std::vector<double>& y) {
  auto rank = [](const std::vector<double>& v) {
    std::vector<double> r(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      double less = 0, equal = 0;
      for (const double w : v) {
        less += w < v[i] ? 1 : 0;
        equal += w == v[i] ? 1 : 0;
      }
      r[i] = less + (equal + 1) / 2;
    }
    return r;
  };
  const auto rx = rank(x), ry = rank(y);
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += rx[i];
    sy += ry[i];
    sxy += rx[i] * ry[i];
    sxx += rx[i] * rx[i];
    syy += ry[i] * ry[i];
  }
  return (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
}

TEST(Sensitivity, SpearmanMatchesSlowOracleWithTies) {
  const samplers::Stream stream(8, 0, 1);
  std::vector<double> x(500), y(500);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = std::floor(10 * stream.uniform01(2 * i));  // many ties
    y[i] = x[i] * x[i] + 20 * stream.uniform01(2 * i + 1);
  }
  EXPECT_NEAR(spearman_correlation(x, y), spearman_oracle(x, y), 1e-12);
  EXPECT_NEAR(spearman_correlation(x, x), 1.0, 1e-15);
}

struct IshigamiSample {
  std::vector<double> x1, x2, x3, y;
};

IshigamiSample ishigami(std::size_t n) {
  // campaign.md §c: f = sin x1 + a sin^2 x2 + b x3^4 sin x1, a = 7, b = 0.1, X ~ U(-pi, pi)^3
  IshigamiSample s;
  const samplers::Stream stream(20121003, 0, 42);
  for (std::size_t i = 0; i < n; ++i) {
    const double x1 = -kPi + 2 * kPi * stream.uniform01(3 * i);
    const double x2 = -kPi + 2 * kPi * stream.uniform01(3 * i + 1);
    const double x3 = -kPi + 2 * kPi * stream.uniform01(3 * i + 2);
    s.x1.push_back(x1);
    s.x2.push_back(x2);
    s.x3.push_back(x3);
    s.y.push_back(std::sin(x1) + 7 * std::sin(x2) * std::sin(x2) + 0.1 * std::pow(x3, 4) * std::sin(x1));
  }
  return s;
}

// Analytic Ishigami variances (Ishigami & Homma 1990): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2,
// V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8, V3 = 0 -> S = (0.3139, 0.4424, 0).
struct IshigamiIndices {
  double s1, s2, s3;
};
IshigamiIndices ishigami_analytic() {
  const double a = 7, b = 0.1, pi4 = std::pow(kPi, 4);
  const double v = a * a / 8 + b * pi4 / 5 + b * b * pi4 * pi4 / 18 + 0.5;
  return {0.5 * (1 + b * pi4 / 5) * (1 + b * pi4 / 5) / v, a * a / 8 / v, 0.0};
}

TEST(Sensitivity, IshigamiFirstOrderBinnedAndRank) {
  const IshigamiIndices exact = ishigami_analytic();
  EXPECT_NEAR(exact.s1, 0.3139, 1e-4);
  EXPECT_NEAR(exact.s2, 0.4424, 1e-4);
  const IshigamiSample s = ishigami(10000);
  // campaign.md §c T8: within +-0.03 at N = 10^4, binned and rank estimators
  EXPECT_NEAR(sobol_first_order_binned(s.x1, s.y), exact.s1, 0.03);
  EXPECT_NEAR(sobol_first_order_binned(s.x2, s.y), exact.s2, 0.03);
  EXPECT_NEAR(sobol_first_order_binned(s.x3, s.y), exact.s3, 0.03);
  EXPECT_NEAR(sobol_first_order_rank(s.x1, s.y), exact.s1, 0.03);
  EXPECT_NEAR(sobol_first_order_rank(s.x2, s.y), exact.s2, 0.03);
  EXPECT_NEAR(sobol_first_order_rank(s.x3, s.y), exact.s3, 0.03);
}

TEST(Sensitivity, IshigamiNeighbourEstimatorForSinglesAndAGroup) {
  const IshigamiIndices exact = ishigami_analytic();
  const IshigamiSample s = ishigami(10000);
  const std::size_t n = s.y.size();
  auto index_on = [&](std::vector<const std::vector<double>*> columns) {
    std::vector<double> points;
    for (std::size_t i = 0; i < n; ++i) {
      for (const auto* column : columns) points.push_back((*column)[i]);
    }
    return sobol_first_order_neighbours(s.y, nearest_neighbours(points, columns.size()));
  };
  EXPECT_NEAR(index_on({&s.x1}), exact.s1, 0.03);
  EXPECT_NEAR(index_on({&s.x2}), exact.s2, 0.03);
  EXPECT_NEAR(index_on({&s.x3}), exact.s3, 0.03);
  // closed index of {x1, x3} = S1 + S3 + S13 = 1 - S2 (x2 enters additively, without interactions)
  EXPECT_NEAR(index_on({&s.x1, &s.x3}), 1.0 - exact.s2, 0.03);
}

TEST(Histograms, ExactCounts) {
  Histogram h(even_edges(0.0, 10.0, 5));  // [0,2) [2,4) [4,6) [6,8) [8,10]
  for (const double v : {-1.0, 0.0, 1.999, 2.0, 5.0, 7.5, 8.0, 10.0, 10.5, kNaN}) h.add(v);
  EXPECT_EQ(h.counts, (std::vector<std::int64_t>{2, 1, 1, 1, 2}));
  EXPECT_EQ(h.underflow, 1);
  EXPECT_EQ(h.overflow, 1);
  EXPECT_EQ(h.total(), 9);  // the NaN is not counted
}

TEST(Grids, LocateInTime) {
  const std::vector<double> t{0.0, 1.0, 2.0, 3.0};
  const std::vector<double> grid{-1.0, 0.0, 0.5, 3.0, 3.5};
  std::vector<GridLocation> at(grid.size());
  locate_in_time(t, grid, at);
  EXPECT_FALSE(at[0].live());
  EXPECT_EQ(at[1].index, 0);
  EXPECT_EQ(at[1].weight, 0.0);
  EXPECT_EQ(at[2].index, 0);
  EXPECT_EQ(at[2].weight, 0.5);
  EXPECT_EQ(at[3].index, 3);
  EXPECT_FALSE(at[4].live());
}

TEST(Grids, LocateInAltitudeAtFirstDescendingCrossing) {
  // a track that climbs back (90 -> 95) and a grid from above its start to below its end
  const std::vector<double> h{100, 90, 95, 80, 85, 70};
  const std::vector<double> grid{105, 100, 97, 92, 90, 88, 75, 70, 65};
  std::vector<GridLocation> at(grid.size());
  locate_in_altitude(h, grid, at);
  EXPECT_FALSE(at[0].live());  // above the start
  EXPECT_EQ(at[1].index, 0);
  EXPECT_EQ(at[1].weight, 0.0);
  EXPECT_EQ(at[2].index, 0);
  EXPECT_NEAR(at[2].weight, 0.3, 1e-15);
  EXPECT_EQ(at[3].index, 0);
  EXPECT_NEAR(at[3].weight, 0.8, 1e-15);
  EXPECT_EQ(at[4].index, 0);
  EXPECT_EQ(at[4].weight, 1.0);
  EXPECT_EQ(at[5].index, 2);  // 88 is first reached on 95 -> 80, not on the climb
  EXPECT_NEAR(at[5].weight, 7.0 / 15.0, 1e-15);
  EXPECT_EQ(at[6].index, 4);
  EXPECT_NEAR(at[6].weight, 10.0 / 15.0, 1e-15);
  EXPECT_EQ(at[7].index, 4);
  EXPECT_EQ(at[7].weight, 1.0);
  EXPECT_FALSE(at[8].live());  // never reached
}

TEST(Attitude, RollPitchYawInvertsTheNedComposition) {
  // oracle: R_FB = R_FN(lat, lon) Rz(yaw) Ry(pitch) Rx(roll), R_FN's columns the north, east, down unit
  // vectors
  const double lat = 0.7, lon = -2.5, roll = 0.3, pitch = -0.4, yaw = 2.0;
  Eigen::Matrix3d r_fn;
  r_fn.col(0) << -std::sin(lat) * std::cos(lon), -std::sin(lat) * std::sin(lon), std::cos(lat);
  r_fn.col(1) << -std::sin(lon), std::cos(lon), 0.0;
  r_fn.col(2) << -std::cos(lat) * std::cos(lon), -std::cos(lat) * std::sin(lon), -std::sin(lat);
  const Eigen::Matrix3d r_nb =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Quaterniond q(r_fn * r_nb);
  const auto angles = roll_pitch_yaw_rad({q.w(), q.x(), q.y(), q.z()}, lat, lon);
  EXPECT_NEAR(angles[0], roll, 1e-12);
  EXPECT_NEAR(angles[1], pitch, 1e-12);
  EXPECT_NEAR(angles[2], yaw, 1e-12);
  // the sign of the quaternion does not matter
  const auto flipped = roll_pitch_yaw_rad({-q.w(), -q.x(), -q.y(), -q.z()}, lat, lon);
  EXPECT_NEAR(flipped[2], yaw, 1e-12);
}

TEST(Kde, DensityAndSurvivalOfOneKernel) {
  // one kernel at 0 with bandwidth 2: N(0, 4) density and tail
  const std::vector<double> one{0.0};
  EXPECT_NEAR(kde_log_density(one, 1.0, 2.0), -0.125 - std::log(2.0 * std::sqrt(2 * kPi)), 1e-14);
  EXPECT_NEAR(kde_log_survival(one, 2.0, 2.0), std::log(0.5 * std::erfc(1.0 / std::sqrt(2.0))), 1e-14);
  EXPECT_TRUE(std::isfinite(kde_log_density(one, 1e3, 1.0)));
  EXPECT_TRUE(std::isfinite(kde_log_survival(one, 1e3, 1.0)));
  const std::vector<double> sorted{1, 2, 3, 4};
  EXPECT_EQ(percentile_rank(sorted, 2.0), 0.375);  // 1 below, 1 equal: (1 + 0.5) / 4
}

}  // namespace
}  // namespace breakup::statistics
