#pragma once
// A synthetic campaign.h5 with known answers, built through io/hdf5.hpp per the agreed campaign.h5 schema
// (docs/campaign.md), and the numpy cross-check of its /stats (tests/statistics/check_stats.py): shared by
// the in-process statistics tests (tests/statistics/report_data_test.cpp) and the `breakup report` / `breakup
// compare` command-line tests (tests/campaign/report_synthetic_test.cpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "samplers/samplers.hpp"
#include "tests/support/support.hpp"

namespace breakup::test::synthetic {

namespace fs = std::filesystem;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadPerDeg = kPi / 180.0;

/// Run k of the synthetic campaign: y(t) = a + b t / 100 with a, b ~ N(0, 1) from the run's stream.
struct SyntheticRun {
  double a = 0, b = 0;
  double duration_s = 0;   ///< capsule samples 0 .. duration in 0.5 s steps
  double closing_m_s = 0;  ///< bay speed relative to the capsule
  bool failed = false;
  std::array<double, 3> u{};  ///< standard-space attitude draws
};

inline constexpr std::uint64_t kSeed = 77;

inline SyntheticRun synthetic_run(std::size_t k, double spread) {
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

inline double y_of(const SyntheticRun& run, double t) {
  return run.a + run.b * t / 100.0;
}
inline double roll_of(const SyntheticRun& run) {
  return 0.5 * run.a;
}  // [rad], constant over the run
inline double altitude_of(double t) {
  return 100000.0 - 250.0 * t;
}

inline constexpr const char* kCampaignText = R"(case = "synthetic.toml"
runs = 240

[statistics]
time_grid_s = { start = 0.0, stop = 160.0, step = 1.0 }
altitude_grid_km = { start = 101.0, stop = 55.0, step = -1.0 }
time_bins_s = [0.0, 40.0, 80.0, 120.0, 160.0]
pairs = [["capsule", "bay"]]
)";

/// Writes DIR/campaign.h5 of `runs` synthetic runs (the campaign.h5 schema, /stats left to the report).
inline void write_synthetic_campaign(const fs::path& directory, std::size_t runs, double spread = 1.0) {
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

/// The numpy cross-check of /stats (tests/statistics/check_stats.py) on DIR; skipped only when
/// /usr/bin/python3 has no h5py (CI installs python3-h5py, so there it runs).
inline void expect_numpy_agrees(const fs::path& directory) {
  std::string output;
  if (test::run_command("/usr/bin/python3 -c 'import h5py, numpy'", output) != 0)
    GTEST_SKIP() << "/usr/bin/python3 cannot import h5py and numpy: " << output;
  const std::string command = "/usr/bin/python3 " +
                              (test::source_dir() / "tests/statistics/check_stats.py").string() + " " +
                              directory.string();
  EXPECT_EQ(test::run_command(command, output), 0) << output;
  EXPECT_NE(output.find("agree with numpy"), std::string::npos) << output;
}

}  // namespace breakup::test::synthetic
