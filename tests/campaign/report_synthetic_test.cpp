// `breakup report` on a synthetic campaign.h5 with known answers, built here through io/hdf5.hpp per the
// agreed campaign.h5 schema: bands against a slow sorted-array oracle and the analytic quantiles of y = a + b
// t/100 (reference/campaign.md §c T8), exact live/ended/histogram counts, a numpy cross-check
// (tests/campaign/check_stats.py), measured-data coverage on a hand-made case, compare, and the figures.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "campaign/report.hpp"
#include "campaign/statistics.hpp"
#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "io/run_file.hpp"
#include "samplers/samplers.hpp"
#include "tests/support/support.hpp"

namespace breakup::campaign {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;
constexpr double kRadPerDeg = kPi / 180.0;

/// Run k of the synthetic campaign: y(t) = a + b t / 100 with a, b ~ N(0, 1) from the run's stream.
struct SyntheticRun {
  double a = 0, b = 0;
  double duration_s = 0;   ///< capsule samples 0 .. duration in 0.5 s steps
  double closing_m_s = 0;  ///< bay speed relative to the capsule
  bool failed = false;
  std::array<double, 3> u{};  ///< standard-space attitude draws
};

constexpr std::uint64_t kSeed = 77;

SyntheticRun synthetic_run(std::size_t k, double spread) {
  const samplers::Stream stream(kSeed, k, 1);
  SyntheticRun run;
  run.a = spread * samplers::inverse_normal_cdf(stream.uniform01(0));
  run.b = spread * samplers::inverse_normal_cdf(stream.uniform01(1));
  run.u = {stream.uniform01(2), stream.uniform01(3), stream.uniform01(4)};
  run.duration_s = 100.0 + 10.0 * static_cast<double>(k % 6);
  run.closing_m_s = 1.0 + static_cast<double>(k % 5);
  run.failed = k % 40 == 39;
  return run;
}

double y_of(const SyntheticRun& run, double t) {
  return run.a + run.b * t / 100.0;
}
double roll_of(const SyntheticRun& run) {
  return 0.5 * run.a;
}  // [rad], constant over the run
double altitude_of(double t) {
  return 100000.0 - 250.0 * t;
}

const char* kCampaignText = R"(case = "synthetic.toml"
runs = 240

[statistics]
time_grid_s = { start = 0.0, stop = 160.0, step = 1.0 }
altitude_grid_km = { start = 101.0, stop = 55.0, step = -1.0 }
time_bins_s = [0.0, 40.0, 80.0, 120.0, 160.0]
pairs = [["capsule", "bay"]]
)";

/// Writes DIR/campaign.h5 of `runs` synthetic runs (the campaign.h5 schema, /stats left to the report).
void write_synthetic_campaign(const fs::path& directory, std::size_t runs, double spread = 1.0) {
  fs::create_directories(directory);
  io::H5File file = io::H5File::create(directory / "campaign.h5");
  {
    const io::H5Group root = file.root();
    root.write_attribute("schema_version", std::int32_t{1});
    root.write_attribute("seed", kSeed);
    root.write_attribute("rng", "philox4x32-10");
    root.write_attribute("design", "monte_carlo");
    root.write_attribute("run_count", static_cast<std::int64_t>(runs));
    root.write_attribute("campaign_text", kCampaignText);
    root.write_attribute("campaign_sha256", "synthetic");
    root.write_attribute("case_text", "");
    root.write_attribute("case_sha256", "synthetic");
    root.write_attribute("code_version", "test");
    root.write_attribute("campaign_name", "synthetic");

    std::vector<SyntheticRun> all;
    for (std::size_t k = 0; k < runs; ++k) all.push_back(synthetic_run(k, spread));
    std::vector<std::int64_t> ids(runs);
    std::vector<std::int32_t> status(runs), attempts(runs, 1);
    std::vector<double> wall(runs, 0.25);
    std::vector<std::string> messages(runs);
    for (std::size_t k = 0; k < runs; ++k) {
      ids[k] = static_cast<std::int64_t>(k);
      status[k] = all[k].failed ? 1 : 0;
      messages[k] = all[k].failed ? "non-finite state" : "";
    }
    const io::H5Group runs_group = root.create_group("runs");
    runs_group.write_dataset("run_id", ids, {runs, 0});
    runs_group.write_dataset("status", status, {runs, 0});
    runs_group.write_dataset("attempts", attempts, {runs, 0});
    runs_group.write_dataset("wall_s", wall, {runs, 0});
    runs_group.write_strings("message", messages);

    std::vector<double> input_a(runs), input_q(4 * runs), standard_u(3 * runs), peak(runs), duration(runs);
    for (std::size_t k = 0; k < runs; ++k) {
      input_a[k] = all[k].a;
      const auto q = samplers::haar_quaternion_wxyz(all[k].u[0], all[k].u[1], all[k].u[2]);
      std::copy(q.begin(), q.end(), input_q.begin() + static_cast<std::ptrdiff_t>(4 * k));
      std::copy(all[k].u.begin(), all[k].u.end(), standard_u.begin() + static_cast<std::ptrdiff_t>(3 * k));
      peak[k] = all[k].failed ? kNaN : all[k].a;
      duration[k] = all[k].failed ? kNaN : all[k].duration_s;
    }
    const io::H5Group inputs = root.create_group("inputs");
    inputs.write_dataset("a", input_a, {runs, 0}).write_attribute("unit", "1");
    inputs.write_dataset("attitude", input_q, {runs, 4}).write_attribute("unit", "1");
    const io::H5Group standard = root.create_group("inputs_standard");
    standard.write_dataset("a", input_a, {runs, 0});
    standard.write_dataset("attitude", standard_u, {runs, 3});
    const io::H5Group scalars = root.create_group("scalars");
    scalars.write_dataset("peak_a", peak, {runs, 0});
    scalars.write_dataset("duration_s", duration, {runs, 0});

    const io::H5Group bodies = root.create_group("bodies");
    for (const bool bay : {false, true}) {
      std::vector<std::int64_t> offsets{0};
      std::vector<std::vector<double>> columns(engine::kBodySampleFields.size());
      for (std::size_t k = 0; k < runs; ++k) {
        const SyntheticRun& run = all[k];
        const double end = bay ? run.duration_s - 20.0 : run.duration_s;
        const Eigen::Quaterniond q(Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(roll_of(run), Eigen::Vector3d::UnitX()));
        std::int64_t samples = 0;
        for (double t = 0.0; !run.failed && t <= end; t += 0.5, ++samples) {
          const double h = altitude_of(t);
          const double y = bay ? 0.1 : y_of(run, t);
          const double dy = bay ? 10.0 + run.closing_m_s * t : 0.0;
          const double dv = bay ? run.closing_m_s : 0.0;
          const std::vector<std::vector<double>> row{{t},
                                                     {h},
                                                     {0.0},
                                                     {0.0},
                                                     {7000.0},
                                                     {6.4e6 + h, dy, 0.0},
                                                     {-250.0, 7000.0 + dv, 0.0},
                                                     {q.w(), q.x(), q.y(), q.z()},
                                                     {y * kRadPerDeg, 2 * y * kRadPerDeg, -y * kRadPerDeg},
                                                     {20.0},
                                                     {0.01},
                                                     {1000.0},
                                                     {100.0 + t},
                                                     {1000.0 * (1.0 + run.a * run.a)},
                                                     {2000.0},
                                                     {300.0 + t},
                                                     {4.0},
                                                     {0.0}};
          for (std::size_t f = 0; f < row.size(); ++f)
            columns[f].insert(columns[f].end(), row[f].begin(), row[f].end());
          // The energy budget's columns, which these statistics do not read: zero.
          for (std::size_t f = row.size(); f < engine::kBodySampleFields.size(); ++f)
            columns[f].insert(columns[f].end(), static_cast<std::size_t>(engine::kBodySampleFields[f].width),
                              0.0);
        }
        offsets.push_back(offsets.back() + samples);
      }
      const io::H5Group body = bodies.create_group(bay ? "bay" : "capsule");
      const auto rows = static_cast<std::size_t>(offsets.back());
      for (std::size_t f = 0; f < engine::kBodySampleFields.size(); ++f) {
        const auto width = static_cast<std::size_t>(engine::kBodySampleFields[f].width);
        body.write_dataset(engine::kBodySampleFields[f].name, columns[f], {rows, width == 1 ? 0 : width});
      }
      body.write_dataset("run_offset", offsets, {offsets.size(), 0});
    }
  }
  file.close();
}

double type7_oracle(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const double position = 1.0 + static_cast<double>(values.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(position));
  const auto hi = static_cast<std::size_t>(std::ceil(position));
  return values[lo - 1] + (position - static_cast<double>(lo)) * (values[hi - 1] - values[lo - 1]);
}

class SyntheticReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    directory_ = new fs::path(test::fresh_temp_dir("report_synthetic"));
    write_synthetic_campaign(*directory_, kRuns);
    ReportOptions options;
    options.directory = *directory_;
    options.draw_figures = false;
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

/// The numpy cross-check of /stats (tests/campaign/check_stats.py) on DIR; skipped only when /usr/bin/python3
/// has no h5py (CI installs python3-h5py, so there it runs).
void expect_numpy_agrees(const fs::path& directory) {
  std::string output;
  if (test::run_command("/usr/bin/python3 -c 'import h5py, numpy'", output) != 0)
    GTEST_SKIP() << "/usr/bin/python3 cannot import h5py and numpy: " << output;
  const std::string command = "/usr/bin/python3 " +
                              (test::source_dir() / "tests/campaign/check_stats.py").string() + " " +
                              directory.string();
  EXPECT_EQ(test::run_command(command, output), 0) << output;
  EXPECT_NE(output.find("agree with numpy"), std::string::npos) << output;
}

TEST_F(SyntheticReport, NumpyCrossCheckOfBands) {
  expect_numpy_agrees(*directory_);  // in-process statistics, several grid blocks (64 KiB budget)
}

TEST(CommandLine, ReportStatsAgreeWithNumpy) {
  // `breakup report` itself (both worker threads, a 1 MiB budget: many grid blocks), then numpy recomputes
  // the bands of every quantity on both axes, the pair bands against time and altitude, the histograms and
  // the scalars' moments, 95 % mean intervals and percentiles from the runs in campaign.h5.
  const fs::path directory = test::fresh_temp_dir("report_numpy") / "campaign";
  write_synthetic_campaign(directory, 300);
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " report " + directory.string() +
                                  " --no-figures --memory-mb 1",
                              output),
            0)
      << output;
  expect_numpy_agrees(directory);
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

TEST(CommandLine, ReportAndCompareVerdict) {
  // hypothesis A: y spread 1, B: spread 10; data drawn near A's bands -> A explains them better
  const fs::path a = test::fresh_temp_dir("report_compare_a") / "a";
  const fs::path b = test::fresh_temp_dir("report_compare_b") / "b";
  write_synthetic_campaign(a, 120, 1.0);
  write_synthetic_campaign(b, 120, 10.0);
  const fs::path csv = test::write_file(a.parent_path() / "measured.csv",
                                        "time_s,capsule.omega_x_deg_s\n5,0.3\n20,-0.8\n40,1.1\n60,0.2\n");
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " report " + a.string() +
                                  " --no-figures --measured " + csv.string(),
                              output),
            0)
      << output;
  EXPECT_NE(output.find("statistics  120 runs (117 completed), 2 bodies, 2 scalars"), std::string::npos)
      << output;
  EXPECT_TRUE(fs::exists(a / "report/csv/measured_capsule.omega_x_deg_s.csv"));
  EXPECT_TRUE(fs::exists(a / "report/csv/bands_time_capsule.csv"));
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " compare " + a.string() + " " + b.string() +
                                  " --measured " + csv.string(),
                              output),
            0)
      << output;
  EXPECT_NE(output.find("verdict: A explains the measurements better"), std::string::npos) << output;
}

// Issue 23: `compare A A` said "A explains the measurements better ... = 0"; within 1 nat (a likelihood ratio
// below e, Kass & Raftery 1995) the verdict is "indistinguishable".
TEST(CommandLine, CompareOfACampaignWithItselfIsIndistinguishable) {
  const fs::path a = test::fresh_temp_dir("report_compare_self") / "a";
  write_synthetic_campaign(a, 120, 1.0);
  const fs::path csv = test::write_file(a.parent_path() / "measured.csv",
                                        "time_s,capsule.omega_x_deg_s\n5,0.3\n20,-0.8\n40,1.1\n60,0.2\n");
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " compare " + a.string() + " " + a.string() +
                                  " --measured " + csv.string(),
                              output),
            0)
      << output;
  EXPECT_NE(output.find("verdict: indistinguishable: |ln L_A - ln L_B| = 0 < 1 over 4 points"),
            std::string::npos)
      << output;
  EXPECT_EQ(output.find("explains the measurements better"), std::string::npos) << output;
}

// Issue 23: `report --bodies nosuch` gave rc 0 and no body figures, and an older report's files stayed.
TEST(CommandLine, ReportRefusesUnknownBodiesAndHoldsOnlyItsOwnFiles) {
  const fs::path a = test::fresh_temp_dir("report_bodies") / "a";
  write_synthetic_campaign(a, 40, 1.0);
  const fs::path stale = test::write_file(a / "report" / "omega_altitude_old_body.png", "stale");
  const fs::path stale_csv = test::write_file(a / "report" / "csv" / "measured_old.csv", "stale");
  const fs::path kept = test::write_file(a / "report" / "notes.txt", "the user's own file");
  std::string output;
  EXPECT_EQ(test::run_command(test::breakup_binary().string() + " report " + a.string() +
                                  " --no-figures --bodies capsule,nosuch",
                              output),
            2)
      << output;
  EXPECT_NE(output.find("error: --bodies nosuch: no body of that name in " + (a / "campaign.h5").string() +
                        "; its bodies are: capsule, bay"),
            std::string::npos)
      << output;
  EXPECT_TRUE(fs::exists(stale)) << "a refused report changes nothing";
  ASSERT_EQ(
      test::run_command(test::breakup_binary().string() + " report " + a.string() + " --no-figures", output),
      0)
      << output;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(stale_csv));
  EXPECT_TRUE(fs::exists(kept));
  EXPECT_TRUE(fs::exists(a / "report/csv/bands_time_capsule.csv"));
}

/// Width and height from a PNG's IHDR chunk (bytes 16..23, big-endian).
std::pair<int, int> png_size(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char header[24] = {};
  in.read(reinterpret_cast<char*>(header), sizeof header);
  auto word = [&](int at) {
    return (header[at] << 24) | (header[at + 1] << 16) | (header[at + 2] << 8) | header[at + 3];
  };
  return {word(16), word(20)};
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Figures, CampaignReportHeadlessAndReproducible) {
  const fs::path directory = test::fresh_temp_dir("report_figures") / "campaign";
  write_synthetic_campaign(directory, 60);
  const fs::path csv = test::write_file(directory.parent_path() / "measured.csv",
                                        "altitude_km,capsule.omega_norm_deg_s\n95,1\n90,2\n85,3\n");
  std::string output;
  const std::string command = test::breakup_binary().string() + " report " + directory.string() +
                              " --bodies capsule,bay --bootstrap 50 --measured " + csv.string() +
                              " --saturation-limit 2.5";
  ASSERT_EQ(test::run_command(command, output), 0) << output;
  // script sizes: FIGURE_SIZE_IN 10 x 6 in and TALL 10 x 12 in at 100 dpi (scripts/report.py)
  const std::vector<std::pair<std::string, std::pair<int, int>>> expected{
      {"omega_altitude_capsule.png", {1000, 600}},
      {"omega_altitude_bay.png", {1000, 600}},
      {"attitude_time_capsule.png", {1000, 1200}},
      {"rates_time_capsule.png", {1000, 1200}},
      {"thermal_altitude_capsule.png", {1000, 1200}},
      {"attitude_time_bay.png", {1000, 1200}},
      {"marginals_attitude.png", {1000, 1200}},
      {"marginals_rates.png", {1000, 1200}},
      {"relative_speed_capsule__bay.png", {1000, 600}},
      {"inputs.png", {1000, 1200}},
      {"quaternion_attitude.png", {1000, 600}},
      {"measured_capsule.omega_norm_deg_s.png", {1000, 600}}};
  std::vector<std::string> first_bytes;
  for (const auto& [name, size] : expected) {
    const fs::path png = directory / "report" / name;
    ASSERT_TRUE(fs::exists(png)) << name;
    EXPECT_GT(fs::file_size(png), 1000u) << name;
    EXPECT_EQ(png_size(png), size) << name;
    first_bytes.push_back(read_all(png));
  }
  const std::string page = read_all(directory / "report/index.html");
  EXPECT_NE(page.find("under-supported"), std::string::npos);  // 60 runs cannot support a 3-sigma band
  EXPECT_NE(page.find("Clopper-Pearson"), std::string::npos);
  ASSERT_EQ(test::run_command(command, output), 0) << output;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(read_all(directory / "report" / expected[i].first), first_bytes[i]) << expected[i].first;
  }
  EXPECT_EQ(read_all(directory / "report/index.html"), page);
}

TEST(Figures, SingleRunReport) {
  const fs::path directory = test::fresh_temp_dir("report_single_run");
  engine::RunRecord record;
  for (const char* name : {"bay", "rebr"}) {
    engine::BodyTrack track;
    track.name = name;
    for (int i = 0; i <= 40; ++i) {
      const double t = 0.5 * i;
      std::vector<double> row(engine::body_sample_width(), 0.0);
      row[engine::body_sample_offset("t_s")] = t;
      row[engine::body_sample_offset("altitude_m")] = 80000.0 - 100.0 * t;
      row[engine::body_sample_offset("r_BF_F_m")] = 6.4e6 + 80000.0 - 100.0 * t;
      row[engine::body_sample_offset("r_BF_F_m") + 1] = std::string(name) == "rebr" ? std::sin(t) : 0.0;
      row[engine::body_sample_offset("q_FB_wxyz")] = 1.0;
      row[engine::body_sample_offset("omega_B_rad_s")] = 0.1 * t;
      row[engine::body_sample_offset("drag_N")] = 10 * t;
      row[engine::body_sample_offset("heat_flux_max_W_m2")] = 1e4 * t;
      row[engine::body_sample_offset("temperature_K")] = 300 + t;
      row[engine::body_sample_offset("mass_kg")] = 4.0;
      track.rows.insert(track.rows.end(), row.begin(), row.end());
    }
    record.bodies.push_back(track);
  }
  record.events.push_back({10.0, 79000.0, "fragmentation", "rebr", "released"});
  io::write_run_file(directory / "run.h5", record, {});
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " report " + directory.string(), output), 0)
      << output;
  for (const char* name :
       {"altitude_time.png", "omega_altitude.png", "relative_path.png", "thermal_altitude.png"}) {
    const fs::path png = directory / "report" / name;
    ASSERT_TRUE(fs::exists(png)) << name;
    EXPECT_EQ(png_size(png), (std::pair<int, int>{1000, 600})) << name;
  }
  EXPECT_NE(read_all(directory / "report/index.html").find("fragmentation"), std::string::npos);
}

}  // namespace
}  // namespace breakup::campaign
