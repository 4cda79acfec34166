// Bands by component (docs/statistics.md "Tracks by component"): on a synthetic campaign.h5 whose body
// holding the component `bay` is `bay+cap` until a split at t_k and `bay` after it (and `cap` holds the other
// component), the band of `component:bay` is live from entry to the end, its percentiles are those of the
// hand-stitched tracks (the child's sample kept at the split instant), the time-binned counts count every
// (run, grid point) once, and the pair and the numpy cross-check (tests/statistics/check_stats.py) agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "statistics/campaign_data.hpp"
#include "statistics/report.hpp"
#include "statistics/statistics.hpp"
#include "tests/statistics/synthetic_campaign.hpp"
#include "tests/statistics/type7_oracle.hpp"
#include "tests/support/support.hpp"

namespace breakup::statistics {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kRuns = 30;
constexpr double kEnd = 60.0;  // [s] every track ends here
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

double split_of(std::size_t k) {  // [s] the split instant of run k (a sample time)
  return 20.0 + static_cast<double>(k % 7) + 0.5 * static_cast<double>(k % 2);
}
// omega_x [deg/s] of each body: distinct per body and run, so a wrong stitch shows.
double omega_x_parent(std::size_t k, double t) {
  return 5.0 + static_cast<double>(k) + 0.1 * t;
}
double omega_x_bay(std::size_t k, double t) {
  return 100.0 + 3.0 * static_cast<double>(k) - 0.2 * t;
}
double omega_x_cap(std::size_t k, double) {
  return -50.0 - static_cast<double>(k);
}

/// The value of the hand-stitched bay track of run k at t (a sample time): the parent before the split, the
/// child from the split instant on.
double stitched_bay(std::size_t k, double t) {
  return t < split_of(k) ? omega_x_parent(k, t) : omega_x_bay(k, t);
}

constexpr const char* kCampaignText = R"(case = "synthetic.toml"
runs = 30

[statistics]
time_grid_s = { start = 0.0, stop = 60.0, step = 1.0 }
altitude_grid_km = { start = 100.0, stop = 85.0, step = -1.0 }
time_bins_s = [0.0, 30.0, 60.0]
pairs = [["component:cap", "component:bay"]]
)";

void write_split_groups(const io::H5Group& root);

void write_split_campaign(const fs::path& directory) {
  fs::create_directories(directory);
  io::H5File file = io::H5File::create(directory / "campaign.h5");
  write_split_groups(file.root());
  file.close();
}

void write_split_groups(const io::H5Group& root) {
  root.write_attribute("schema_version", std::int32_t{1});
  root.write_attribute("seed", std::uint64_t{5});
  root.write_attribute("rng", "philox4x32-10");
  root.write_attribute("design", "monte_carlo");
  root.write_attribute("run_count", static_cast<std::int64_t>(kRuns));
  root.write_attribute("campaign_text", kCampaignText);
  root.write_attribute("campaign_sha256", "synthetic");
  root.write_attribute("case_text", "");
  root.write_attribute("case_sha256", "synthetic");
  root.write_attribute("code_version", "test");
  root.write_attribute("campaign_name", "split");
  std::vector<std::int64_t> ids(kRuns);
  for (std::size_t k = 0; k < kRuns; ++k) ids[k] = static_cast<std::int64_t>(k);
  const io::H5Group runs = root.create_group("runs");
  runs.write_dataset("run_id", ids, {kRuns, 0});
  runs.write_dataset("status", std::vector<std::int32_t>(kRuns, 0), {kRuns, 0});
  runs.write_dataset("attempts", std::vector<std::int32_t>(kRuns, 1), {kRuns, 0});
  runs.write_dataset("wall_s", std::vector<double>(kRuns, 0.1), {kRuns, 0});
  runs.write_strings("message", std::vector<std::string>(kRuns));

  // Each body: its samples' span per run and omega_x; the children start at the split instant, where the
  // parent's last sample is (as the engine records a split).
  struct Body {
    std::string name;
    std::function<bool(std::size_t, double)> holds;  // run k has a sample at t
    std::function<double(std::size_t, double)> omega_x;
    double y_offset_m;
  };
  const std::vector<Body> bodies{
      {"bay+cap", [](std::size_t k, double t) { return t <= split_of(k); }, omega_x_parent, 0.0},
      {"bay", [](std::size_t k, double t) { return t >= split_of(k); }, omega_x_bay, 0.0},
      {"cap", [](std::size_t k, double t) { return t >= split_of(k); }, omega_x_cap, 1.0}};
  const io::H5Group group = root.create_group("bodies");
  for (const Body& body : bodies) {
    std::vector<std::int64_t> offsets{0};
    std::vector<std::vector<double>> columns(engine::kBodySampleFields.size());
    for (std::size_t k = 0; k < kRuns; ++k) {
      std::int64_t samples = 0;
      for (double t = 0.0; t <= kEnd; t += 0.5) {
        if (!body.holds(k, t)) continue;
        ++samples;
        const double h = 100000.0 - 250.0 * t;
        // the cap drifts away from the bay at 2 m/s after the split
        const double y = body.y_offset_m * 2.0 * (t - split_of(k));
        std::map<std::string_view, std::vector<double>> row{
            {"t_s", {t}},
            {"altitude_m", {h}},
            {"speed_m_s", {7000.0}},
            {"r_BF_F_m", {6.4e6 + h, y, 0.0}},
            {"v_BF_F_m_s", {-250.0, 7000.0 + 2.0 * body.y_offset_m, 0.0}},
            {"q_FB_wxyz", {std::sqrt(0.5), 0.0, -std::sqrt(0.5), 0.0}},  // body x down: roll 0
            {"omega_B_rad_s", {body.omega_x(k, t) * kRadPerDeg, 0.0, 0.0}},
            {"mass_kg", {body.name == "bay+cap" ? 300.0 : 100.0}},
            {"temperature_K", {300.0 + t}}};
        for (std::size_t f = 0; f < engine::kBodySampleFields.size(); ++f) {
          const auto width = static_cast<std::size_t>(engine::kBodySampleFields[f].width);
          const auto found = row.find(engine::kBodySampleFields[f].name);
          if (found != row.end()) {
            columns[f].insert(columns[f].end(), found->second.begin(), found->second.end());
          } else {
            columns[f].insert(columns[f].end(), width, 0.0);
          }
        }
      }
      offsets.push_back(offsets.back() + samples);
    }
    const io::H5Group g = group.create_group(body.name);
    const auto rows = static_cast<std::size_t>(offsets.back());
    for (std::size_t f = 0; f < engine::kBodySampleFields.size(); ++f) {
      const auto width = static_cast<std::size_t>(engine::kBodySampleFields[f].width);
      g.write_dataset(engine::kBodySampleFields[f].name, columns[f], {rows, width == 1 ? 0 : width});
    }
    g.write_dataset("run_offset", offsets, {offsets.size(), 0});
  }
}

class ComponentTrack : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    directory_ = new fs::path(test::fresh_temp_dir("component_track"));
    write_split_campaign(*directory_);
    ReportOptions options;
    options.directory = *directory_;
    options.figure_bodies = {"component:bay"};
    options.memory_budget_bytes = 16 * 1024;  // several batches and grid blocks
    compute_statistics(options);
  }
  static void TearDownTestSuite() { delete directory_; }
  static fs::path* directory_;
};
fs::path* ComponentTrack::directory_ = nullptr;

TEST(ComponentSelector, BodiesHoldingAComponent) {
  const std::vector<std::string> bodies{"bay", "bay+cap", "cap", "baybay", "x+bay+y"};
  EXPECT_EQ(track_bodies(bodies, "component:bay"), (std::vector<std::string>{"bay", "bay+cap", "x+bay+y"}));
  EXPECT_EQ(track_bodies(bodies, "component:cap"), (std::vector<std::string>{"bay+cap", "cap"}));
  EXPECT_EQ(track_bodies(bodies, "cap"), (std::vector<std::string>{"cap"}));
  EXPECT_TRUE(track_bodies(bodies, "component:ba").empty());
  EXPECT_TRUE(track_bodies(bodies, "bay+").empty());
  EXPECT_FALSE(is_component_selector("component:"));
}

TEST_F(ComponentTrack, BandRunsThroughTheSplitWithTheStitchedTracksPercentiles) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group bands = file.root().open_group("stats").open_group("bands");
  const io::H5Group component = bands.open_group("component:bay");
  const std::string stitched = component.read_attribute<std::string>("bodies");
  EXPECT_TRUE(stitched == "bay, bay+cap" || stitched == "bay+cap, bay") << stitched;
  const io::H5Group band = component.open_group("time").open_group("omega_x_deg_s");
  const auto live = band.open_dataset("live").read_int64();
  const auto percentiles = band.open_dataset("percentiles").read_doubles();
  const auto maximum = band.open_dataset("max").read_doubles();
  const auto plain_live = bands.open_group("bay")
                              .open_group("time")
                              .open_group("omega_x_deg_s")
                              .open_dataset("live")
                              .read_int64();
  ASSERT_EQ(live.size(), 61u);
  for (std::size_t g = 0; g < live.size(); ++g) {
    const double t = static_cast<double>(g);
    EXPECT_EQ(live[g], static_cast<std::int64_t>(kRuns)) << t;  // entry to end, every run once
    std::vector<double> expected;
    for (std::size_t k = 0; k < kRuns; ++k) expected.push_back(stitched_bay(k, t));
    for (std::size_t p = 0; p < 7; ++p)
      EXPECT_NEAR(percentiles[g * 7 + p], test::type7_oracle(expected, kBandProbabilities[p]), 1e-9)
          << t << " p" << p;
    EXPECT_NEAR(maximum[g], *std::max_element(expected.begin(), expected.end()), 1e-9) << t;
  }
  EXPECT_EQ(plain_live[0], 0);  // the body named `bay` alone has the hole before its split
  EXPECT_EQ(plain_live[60], static_cast<std::int64_t>(kRuns));

  // Against altitude (h = 100 km - 250 m/s t): the grid 100 .. 85 km is t = 0, 4, ..., 60 s.
  const io::H5Group altitude = component.open_group("altitude").open_group("omega_x_deg_s");
  const auto a_live = altitude.open_dataset("live").read_int64();
  const auto a_percentiles = altitude.open_dataset("percentiles").read_doubles();
  for (std::size_t g = 0; g < a_live.size(); ++g) {
    const double t = 4.0 * static_cast<double>(g);
    EXPECT_EQ(a_live[g], static_cast<std::int64_t>(kRuns)) << t;
    std::vector<double> expected;
    for (std::size_t k = 0; k < kRuns; ++k) expected.push_back(stitched_bay(k, t));
    EXPECT_NEAR(a_percentiles[g * 7 + 3], test::type7_oracle(expected, 0.5), 1e-9) << t;
  }
}

TEST_F(ComponentTrack, TimeBinnedCountsCountTheSplitInstantOnce) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group hist = file.root()
                               .open_group("stats")
                               .open_group("hist")
                               .open_group("component:bay")
                               .open_group("omega_x_deg_s");
  const auto samples = hist.open_dataset("live_samples").read_int64();
  const auto live_runs = hist.open_dataset("live_runs").read_int64();
  ASSERT_EQ(samples.size(), 2u);
  // bins [0, 30) and [30, 60]: 30 and 31 grid points, each live in every run once
  EXPECT_EQ(samples[0], static_cast<std::int64_t>(30 * kRuns));
  EXPECT_EQ(samples[1], static_cast<std::int64_t>(31 * kRuns));
  EXPECT_EQ(live_runs[0], static_cast<std::int64_t>(kRuns));
}

TEST_F(ComponentTrack, PairOfComponentsAndCsv) {
  io::H5File file = io::H5File::open_read(*directory_ / "campaign.h5");
  const io::H5Group pair =
      file.root().open_group("stats").open_group("pairs").open_group("component:cap__component:bay");
  const auto distance =
      pair.open_group("time").open_group("distance_m").open_dataset("percentiles").read_doubles();
  ASSERT_EQ(distance.size(), 61u * 7);
  for (const std::size_t g : {0u, 10u, 40u, 60u}) {
    const double t = static_cast<double>(g);
    std::vector<double> expected;  // one body until the split, then the cap drifts off at 2 m/s
    for (std::size_t k = 0; k < kRuns; ++k) expected.push_back(std::max(0.0, 2.0 * (t - split_of(k))));
    EXPECT_NEAR(distance[g * 7 + 3], test::type7_oracle(expected, 0.5), 1e-6) << t;
  }
  EXPECT_TRUE(fs::exists(*directory_ / "report" / "csv" / "bands_time_component-bay.csv"));
  EXPECT_TRUE(fs::exists(*directory_ / "report" / "csv" / "pairs_time_component-cap__component-bay.csv"));
}

TEST_F(ComponentTrack, NumpyAgrees) {
  test::synthetic::expect_numpy_agrees(*directory_);
}

TEST(ComponentTrackRequest, UnknownComponentIsRefused) {
  const fs::path directory = test::fresh_temp_dir("component_track_refused");
  write_split_campaign(directory);
  ReportOptions options;
  options.directory = directory;
  options.figure_bodies = {"component:rebr"};
  EXPECT_THROW(compute_statistics(options), RequestError);
}

}  // namespace
}  // namespace breakup::statistics
