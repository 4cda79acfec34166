// The statistics of `breakup report` computed in-process on a synthetic campaign.h5 with known answers
// (tests/statistics/synthetic_campaign.hpp): bands against a slow sorted-array oracle and the analytic
// quantiles of y = a + b t/100 (reference/campaign.md §c T8), exact live/ended/histogram counts, a numpy
// cross-check (tests/statistics/check_stats.py), and measured-data coverage on a hand-made case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "io/hdf5.hpp"
#include "statistics/measured.hpp"
#include "statistics/report.hpp"
#include "statistics/statistics.hpp"
#include "tests/statistics/synthetic_campaign.hpp"
#include "tests/statistics/type7_oracle.hpp"
#include "tests/support/support.hpp"

namespace breakup::statistics {
namespace {

namespace fs = std::filesystem;
using namespace test::synthetic;

using test::type7_oracle;

class SyntheticReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    directory_ = new fs::path(test::fresh_temp_dir("report_synthetic"));
    write_synthetic_campaign(*directory_, kRuns);
    ReportOptions options;
    options.directory = *directory_;
    options.memory_budget_bytes = 64 * 1024;  // forces several grid blocks
    summary_ = compute_statistics(options);
  }
  static void TearDownTestSuite() { delete directory_; }
  static constexpr std::size_t kRuns = 240;
  static fs::path* directory_;
  static ReportSummary summary_;
};
fs::path* SyntheticReport::directory_ = nullptr;
ReportSummary SyntheticReport::summary_;

TEST_F(SyntheticReport, TimeBandsMatchOracleAndAnalyticQuantiles) {
  EXPECT_EQ(summary_.runs, 240);
  EXPECT_EQ(summary_.completed, 240 - 6);
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group stats = file.root().open_group("stats");
  const auto grid = stats.open_dataset("time_grid_s").read_doubles();
  ASSERT_EQ(grid.size(), 161u);
  const io::H5Group band =
      stats.open_group("bands").open_group("capsule").open_group("time").open_group("omega_x_deg_s");
  const auto live = band.open_dataset("live").read_int64();
  const auto percentiles = band.open_dataset("percentiles").read_doubles();
  const auto mean = band.open_dataset("mean").read_doubles();
  const auto support = band.open_dataset("support").read_int32();
  for (const std::size_t g : {0u, 30u, 75u, 100u, 125u, 150u, 160u}) {
    std::vector<double> oracle;
    for (std::size_t k = 0; k < kRuns; ++k) {
      const SyntheticRun run = synthetic_run(k, 1.0);
      if (!run.failed && grid[g] <= run.duration_s) oracle.push_back(y_of(run, grid[g]));
    }
    ASSERT_EQ(live[g], static_cast<std::int64_t>(oracle.size())) << grid[g];
    EXPECT_EQ(support[g], supported_sigma_level(live[g]));
    if (oracle.empty()) continue;
    for (std::size_t p = 0; p < 7; ++p) {
      EXPECT_NEAR(percentiles[g * 7 + p], type7_oracle(oracle, kBandProbabilities[p]), 1e-12) << grid[g];
    }
    if (g <= 100) {  // all runs live: the analytic N(0, 1 + (t/100)^2) quantiles within 4 quantile SE (§c T8)
      const double scale = std::sqrt(1.0 + grid[g] * grid[g] / 1e4);
      for (const std::size_t p : {2u, 3u, 4u}) {
        const double z = samplers::inverse_normal_cdf(kBandProbabilities[p]);
        const double pr = kBandProbabilities[p];
        const double se = std::sqrt(pr * (1 - pr) / static_cast<double>(live[g])) /
                          (std::exp(-0.5 * z * z) / std::sqrt(2 * kPi));
        EXPECT_NEAR(percentiles[g * 7 + p], z * scale, 4 * se * scale) << grid[g];
      }
      EXPECT_NEAR(mean[g], 0.0, 4 * scale / std::sqrt(static_cast<double>(live[g])));
    }
  }
  // roll is 0.5 a rad at every sample, pitch and yaw 0 (the attitude is built as R_FN Rx(roll))
  const io::H5Group roll =
      stats.open_group("bands").open_group("capsule").open_group("time").open_group("roll_deg");
  const auto roll_p = roll.open_dataset("percentiles").read_doubles();
  std::vector<double> rolls;
  for (std::size_t k = 0; k < kRuns; ++k) {
    const SyntheticRun run = synthetic_run(k, 1.0);
    if (!run.failed) rolls.push_back(roll_of(run) / kRadPerDeg);
  }
  EXPECT_NEAR(roll_p[10 * 7 + 3], type7_oracle(rolls, 0.5), 1e-9);
  const auto pitch_max = stats.open_group("bands")
                             .open_group("capsule")
                             .open_group("time")
                             .open_group("pitch_deg")
                             .open_dataset("max")
                             .read_doubles();
  EXPECT_NEAR(pitch_max[10], 0.0, 1e-9);
}

TEST_F(SyntheticReport, AltitudeBandsAndPairs) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group stats = file.root().open_group("stats");
  const auto grid = stats.open_dataset("altitude_grid_m").read_doubles();
  const io::H5Group band =
      stats.open_group("bands").open_group("capsule").open_group("altitude").open_group("omega_x_deg_s");
  const auto live = band.open_dataset("live").read_int64();
  const auto p50 = band.open_dataset("percentiles").read_doubles();
  EXPECT_EQ(live[0], 0);  // 101 km: above every start (100 km)
  for (const std::size_t g : {1u, 20u, 40u, 46u}) {
    const double t = (100000.0 - grid[g]) / 250.0;  // the crossing time of altitude_of
    std::vector<double> oracle;
    for (std::size_t k = 0; k < kRuns; ++k) {
      const SyntheticRun run = synthetic_run(k, 1.0);
      if (!run.failed && t <= run.duration_s) oracle.push_back(y_of(run, t));
    }
    ASSERT_EQ(live[g], static_cast<std::int64_t>(oracle.size())) << grid[g];
    if (!oracle.empty()) {
      EXPECT_NEAR(p50[g * 7 + 3], type7_oracle(oracle, 0.5), 1e-9) << grid[g];
    }
  }
  // relative speed capsule - bay is the closing speed c_k while both live (bay ends 20 s earlier)
  const io::H5Group pair = stats.open_group("pairs").open_group("capsule__bay").open_group("time");
  const auto speed_p = pair.open_group("relative_speed_m_s").open_dataset("percentiles").read_doubles();
  const auto speed_live = pair.open_group("relative_speed_m_s").open_dataset("live").read_int64();
  const auto distance_mean = pair.open_group("distance_m").open_dataset("mean").read_doubles();
  for (const std::size_t g : {0u, 50u, 85u, 95u}) {
    std::vector<double> speeds, distances;
    for (std::size_t k = 0; k < kRuns; ++k) {
      const SyntheticRun run = synthetic_run(k, 1.0);
      if (run.failed || static_cast<double>(g) > run.duration_s - 20.0) continue;
      speeds.push_back(run.closing_m_s);
      distances.push_back(10.0 + run.closing_m_s * static_cast<double>(g));
    }
    ASSERT_EQ(speed_live[g], static_cast<std::int64_t>(speeds.size()));
    EXPECT_NEAR(speed_p[g * 7 + 5], type7_oracle(speeds, kBandProbabilities[5]), 1e-6);
    double sum = 0;
    for (const double d : distances) sum += d;
    EXPECT_NEAR(distance_mean[g], sum / static_cast<double>(distances.size()), 1e-6);
  }
  // against altitude: both bodies at the capsule's crossing time t(h) = (100 km - h) / 250 m/s, so the same
  // closing speed c_k and distance 10 m + c_k t(h), live while the bay (20 s shorter) still flies at t(h)
  const io::H5Group by_altitude = stats.open_group("pairs").open_group("capsule__bay").open_group("altitude");
  const io::H5Group h_speed = by_altitude.open_group("relative_speed_m_s");
  const auto h_speed_live = h_speed.open_dataset("live").read_int64();
  const auto h_speed_p = h_speed.open_dataset("percentiles").read_doubles();
  const auto h_distance_max = by_altitude.open_group("distance_m").open_dataset("max").read_doubles();
  EXPECT_EQ(h_speed_live[0], 0);  // 101 km: above every start
  for (const std::size_t g : {1u, 10u, 20u, 30u}) {
    const double t = (100000.0 - grid[g]) / 250.0;
    std::vector<double> speeds;
    double farthest = -1.0;
    for (std::size_t k = 0; k < kRuns; ++k) {
      const SyntheticRun run = synthetic_run(k, 1.0);
      if (run.failed || t > run.duration_s - 20.0) continue;
      speeds.push_back(run.closing_m_s);
      farthest = std::max(farthest, 10.0 + run.closing_m_s * t);
    }
    ASSERT_EQ(h_speed_live[g], static_cast<std::int64_t>(speeds.size())) << grid[g];
    ASSERT_FALSE(speeds.empty()) << grid[g];
    for (const std::size_t p : {0u, 3u, 6u})
      EXPECT_NEAR(h_speed_p[g * 7 + p], type7_oracle(speeds, kBandProbabilities[p]), 1e-6) << grid[g];
    EXPECT_NEAR(h_distance_max[g], farthest, 1e-6) << grid[g];
  }
}

TEST_F(SyntheticReport, TimeBinnedMarginalCountsAreExact) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group h =
      file.root().open_group("stats").open_group("hist").open_group("capsule").open_group("omega_x_deg_s");
  const auto counts = h.open_dataset("counts").read_int64();
  const auto underflow = h.open_dataset("underflow").read_int64();
  const auto overflow = h.open_dataset("overflow").read_int64();
  const auto live_samples = h.open_dataset("live_samples").read_int64();
  const auto live_runs = h.open_dataset("live_runs").read_int64();
  const auto ended = h.open_dataset("ended_before").read_int64();
  const auto edges = h.open_dataset("edges").read_doubles();
  const std::vector<double> bins{0.0, 40.0, 80.0, 120.0, 160.0};
  const std::size_t value_bins = edges.size() - 1;
  for (std::size_t b = 0; b < 4; ++b) {
    // oracle: every live (run, grid time) pair in the bin, binned by a linear scan of the edges
    std::vector<std::int64_t> expected(value_bins, 0);
    std::int64_t samples = 0, runs_live = 0, runs_ended = 0, expected_under = 0, expected_over = 0;
    for (std::size_t k = 0; k < kRuns; ++k) {
      const SyntheticRun run = synthetic_run(k, 1.0);
      if (run.failed) continue;
      runs_ended += run.duration_s < bins[b] ? 1 : 0;
      bool any = false;
      for (int t = static_cast<int>(bins[b]); t < bins[b + 1] || (b == 3 && t == 160); ++t) {
        if (t > run.duration_s) continue;
        any = true;
        ++samples;
        const double v = y_of(run, t);
        if (v < edges.front()) {
          ++expected_under;
        } else if (v > edges.back()) {
          ++expected_over;
        } else {
          std::size_t bin = value_bins - 1;
          for (std::size_t e = 0; e < value_bins; ++e) {
            if (v >= edges[e] && v < edges[e + 1]) bin = e;
          }
          ++expected[bin];
        }
      }
      runs_live += any ? 1 : 0;
    }
    for (std::size_t v = 0; v < value_bins; ++v)
      EXPECT_EQ(counts[b * value_bins + v], expected[v]) << b << " " << v;
    EXPECT_EQ(underflow[b], expected_under);
    EXPECT_EQ(overflow[b], expected_over);
    EXPECT_EQ(live_samples[b], samples);
    EXPECT_EQ(live_runs[b], runs_live);
    EXPECT_EQ(ended[b], runs_ended);
  }
  EXPECT_EQ(ended[2], 0);  // every run lasts >= 100 s, past the third bin's start
  EXPECT_GT(ended[3], 0);  // runs of 100 and 110 s end before 120 s
}

TEST_F(SyntheticReport, ScalarsFailuresAndSensitivity) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group stats = file.root().open_group("stats");
  const io::H5Group failures = stats.open_group("failures");
  EXPECT_EQ(failures.read_attribute<std::int64_t>("runs_failed"), 6);
  const Interval ci = clopper_pearson(6, 240);
  EXPECT_EQ(failures.read_attribute<double>("fraction_low"), ci.low);
  EXPECT_EQ(failures.read_attribute<double>("fraction_high"), ci.high);
  const io::H5Group scalars = stats.open_group("scalars");
  const auto names = scalars.open_dataset("names").read_strings();
  const std::size_t peak =
      static_cast<std::size_t>(std::find(names.begin(), names.end(), "peak_a") - names.begin());
  ASSERT_LT(peak, names.size());
  std::vector<double> a;
  for (std::size_t k = 0; k < kRuns; ++k) {
    const SyntheticRun run = synthetic_run(k, 1.0);
    if (!run.failed) a.push_back(run.a);
  }
  const MomentSummary expected = summarize_moments(a);
  EXPECT_EQ(scalars.open_dataset("count").read_int64()[peak], 234);
  EXPECT_NEAR(scalars.open_dataset("mean").read_doubles()[peak], expected.mean, 1e-12);
  EXPECT_NEAR(scalars.open_dataset("std_high").read_doubles()[peak], expected.std_interval.high, 1e-12);
  EXPECT_NEAR(scalars.open_dataset("percentiles").read_doubles()[peak * 7 + 3], type7_oracle(a, 0.5), 1e-12);
  const auto low = scalars.open_dataset("percentiles_low").read_doubles();
  const auto high = scalars.open_dataset("percentiles_high").read_doubles();
  EXPECT_LT(low[peak * 7 + 3], type7_oracle(a, 0.5));
  EXPECT_GT(high[peak * 7 + 3], type7_oracle(a, 0.5));

  const io::H5Group sensitivity = stats.open_group("sensitivity");
  const auto columns = sensitivity.open_dataset("input_columns").read_strings();
  ASSERT_EQ(columns, (std::vector<std::string>{"a", "attitude[0]", "attitude[1]", "attitude[2]"}));
  const auto snames = sensitivity.open_dataset("scalars").read_strings();
  const std::size_t row =
      static_cast<std::size_t>(std::find(snames.begin(), snames.end(), "peak_a") - snames.begin());
  const auto spearman = sensitivity.open_dataset("spearman").read_doubles();
  EXPECT_NEAR(spearman[row * 4 + 0], 1.0, 1e-12);  // peak_a is the input a itself
  EXPECT_GT(sensitivity.open_dataset("sobol_rank").read_doubles()[row * 4 + 0], 0.95);
  EXPECT_LT(std::abs(sensitivity.open_dataset("sobol_group").read_doubles()[row * 2 + 1]),
            0.2);  // attitude: none
}

TEST_F(SyntheticReport, NumpyCrossCheckOfBands) {
  expect_numpy_agrees(*directory_);  // in-process statistics, several grid blocks (64 KiB budget)
}

TEST(MeasuredData, HandMadeCoverage) {
  // every point at t = 10 s where y ~ N(0, 1.01): sd = sqrt(1.01) deg/s of omega_x (sampled: within ~5 %)
  const fs::path directory = test::fresh_temp_dir("report_measured");
  write_synthetic_campaign(directory, 400);
  const double sd = std::sqrt(1.01);
  const fs::path csv = test::write_file(directory / "measured.csv",
                                        "time_s,capsule.omega_x_deg_s\n10," + std::to_string(0.0) + "\n10," +
                                            std::to_string(1.5 * sd) + "\n10," + std::to_string(2.5 * sd) +
                                            "\n10," + std::to_string(10 * sd) + "\n");
  const auto series = read_measured_csv(csv);
  ASSERT_EQ(series.size(), 1u);
  const auto free = evaluate_measurements(directory / "campaign.h5", series, std::nullopt);
  EXPECT_EQ(free[0].points_compared, 4);
  EXPECT_EQ(free[0].inside_sigma, (std::array<double, 3>{0.25, 0.5, 0.75}));
  EXPECT_EQ(free[0].inside_percentile, (std::array<double, 3>{0.25, 0.5, 0.75}));
  EXPECT_NEAR(free[0].points[3].z, 10.0, 1.0);
  EXPECT_EQ(free[0].points[3].percentile_rank, 1.0);
  // streamed one run at a time (a 64 KiB budget: 8 KiB read batches) the same values, bit for bit
  const auto streamed = evaluate_measurements(directory / "campaign.h5", series, std::nullopt, 64 * 1024);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(streamed[0].points[i].band.percentiles, free[0].points[i].band.percentiles);
    EXPECT_EQ(streamed[0].points[i].log_score, free[0].points[i].log_score);
  }
  // a saturation limit of 1.5 sd: the last three points are lower bounds, consistent with the 2- and 3-sigma
  // bands
  const auto censored = evaluate_measurements(directory / "campaign.h5", series, 1.5 * sd);
  EXPECT_EQ(censored[0].inside_sigma, (std::array<double, 3>{0.25, 1.0, 1.0}));
  EXPECT_EQ(censored[0].inside_percentile, (std::array<double, 3>{0.25, 1.0, 1.0}));
  EXPECT_GT(censored[0].log_likelihood,
            free[0].log_likelihood);  // the 10 sd outlier no longer counts as exact
}

}  // namespace
}  // namespace breakup::statistics
