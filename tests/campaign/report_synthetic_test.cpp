// `breakup report` and `breakup compare` on a synthetic campaign.h5 with known answers
// (tests/statistics/synthetic_campaign.hpp): the numpy cross-check of the command's /stats
// (tests/statistics/check_stats.py), the compare verdicts, refused bodies, and the figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "io/run_file.hpp"
#include "tests/statistics/synthetic_campaign.hpp"
#include "tests/support/support.hpp"

namespace breakup::campaign {
namespace {

namespace fs = std::filesystem;
using namespace test::synthetic;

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
std::string read_all(const fs::path& path);

TEST(CommandLine, CompareTwoTracksOfOneCampaignSideBySide) {
  // the record: |omega| of the capsule >= 1 deg/s somewhere in 10..30 s, against the capsule (hypothesis A)
  // and the bay (B) of one campaign. Oracle from the synthetic formulas: the capsule's |omega| is sqrt(6) |a
  // + b t/100| (omega = y (1, 2, -1) deg/s), linear in t, so its maximum over the span is at an end (10 or 30
  // s, both sample times); the bay's is sqrt(6) 0.1 = 0.245 deg/s, which never reaches 1.
  const fs::path directory = test::fresh_temp_dir("compare_tracks") / "c";
  constexpr std::size_t kRuns = 120;
  write_synthetic_campaign(directory, kRuns);
  std::int64_t live = 0, reach = 0;
  for (std::size_t k = 0; k < kRuns; ++k) {
    const SyntheticRun run = synthetic_run(k, 1.0);
    if (run.failed) continue;
    ++live;
    const double top = std::sqrt(6.0) * std::max(std::abs(y_of(run, 10.0)), std::abs(y_of(run, 30.0)));
    reach += top >= 1.0 ? 1 : 0;
  }
  ASSERT_EQ(live, 117);  // every 40th run failed
  ASSERT_GT(reach, 10);
  ASSERT_LT(reach, live);
  const fs::path csv = test::write_file(
      directory.parent_path() / "record.csv",
      "time_s,time_end_s,capsule.omega_norm_deg_s,capsule.omega_norm_deg_s.lower_bound\n10,30,1.0,1\n");
  std::string output;
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " compare " + directory.string() +
                                  " --measured " + csv.string() + " --bodies capsule,bay --bootstrap 200",
                              output),
            0)
      << output;
  EXPECT_NE(output.find("A = capsule"), std::string::npos) << output;
  EXPECT_NE(output.find("B = bay"), std::string::npos) << output;
  EXPECT_NE(output.find(std::to_string(reach) + " of 117 live runs"), std::string::npos) << output;
  EXPECT_NE(output.find("0 of 117 live runs"), std::string::npos) << output;
  char ln_l[64];
  std::snprintf(ln_l, sizeof ln_l, "%.4g", std::log(static_cast<double>(reach) / 117.0));
  EXPECT_NE(output.find(std::string("ln L                       ") + ln_l), std::string::npos) << output;
  // no bay run reaches the bound, in the full sample or any resample: an infinite ratio, and a finite
  // conservative one
  EXPECT_NE(output.find("ln L_A - ln L_B = +inf [+inf, +inf]"), std::string::npos) << output;
  EXPECT_NE(output.find("conservative ln L_A - ln L_B = "), std::string::npos) << output;
  EXPECT_EQ(output.find("conservative ln L_A - ln L_B = +inf"), std::string::npos) << output;
  // the same through `breakup report --hypotheses`: /stats/hypotheses and its CSV copy
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " report " + directory.string() +
                                  " --no-figures --bootstrap 200 --measured " + csv.string() +
                                  " --hypotheses capsule,bay",
                              output),
            0)
      << output;
  const std::string table = read_all(directory / "report/csv/hypotheses.csv");
  char ln_exact[64];
  std::snprintf(ln_exact, sizeof ln_exact, "%.17g", std::log(static_cast<double>(reach) / 117.0));
  EXPECT_NE(table.find("capsule.omega_norm_deg_s,capsule,1,120,200,"), std::string::npos) << table;
  EXPECT_NE(table.find(std::string(",") + ln_exact + ","), std::string::npos) << table;
  EXPECT_NE(table.find("capsule.omega_norm_deg_s,bay,1,120,200,0,0,0,0,0,0,0,0,0,-inf,"), std::string::npos)
      << table;
  // each run's value of the row (its maximum over the span), NaN for a run not live: the formula's top
  std::vector<double> top(kRuns, std::nan(""));
  for (std::size_t k = 0; k < kRuns; ++k) {
    const SyntheticRun run = synthetic_run(k, 1.0);
    if (!run.failed) top[k] = std::sqrt(6.0) * std::max(std::abs(y_of(run, 10.0)), std::abs(y_of(run, 30.0)));
  }
  {
    const std::vector<double> stored = io::H5File::open_read(directory / "campaign.h5")
                                           .root()
                                           .open_group("stats")
                                           .open_group("hypotheses")
                                           .open_group("capsule.omega_norm_deg_s")
                                           .open_group("capsule")
                                           .open_dataset("run_values")
                                           .read_doubles();
    ASSERT_EQ(stored.size(), kRuns);
    for (std::size_t k = 0; k < kRuns; ++k) {
      if (std::isnan(top[k])) {
        EXPECT_TRUE(std::isnan(stored[k])) << k;
      } else {
        EXPECT_NEAR(stored[k], top[k], 1e-12 * top[k]) << k;
      }
    }
  }
  // the report's result per sampled input: the runs in three equal-count bins of the input `a` (edges: type-7
  // quantiles of its 120 draws), the capsule's live runs there and those reaching 1 deg/s
  ASSERT_EQ(test::run_command(test::breakup_binary().string() + " report " + directory.string() +
                                  " --bootstrap 200 --measured " + csv.string() + " --hypotheses capsule,bay",
                              output),
            0)
      << output;
  std::vector<double> a(kRuns);
  for (std::size_t k = 0; k < kRuns; ++k) a[k] = synthetic_run(k, 1.0).a;
  std::vector<double> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  const auto quantile = [&](double p) {
    const double h = (static_cast<double>(kRuns) - 1.0) * p;
    const auto low = static_cast<std::size_t>(std::floor(h));
    return sorted[low] +
           (h - static_cast<double>(low)) * (sorted[std::min(low + 1, kRuns - 1)] - sorted[low]);
  };
  const double q1 = quantile(1.0 / 3.0), q2 = quantile(2.0 / 3.0);
  std::array<int, 3> live_in{}, reach_in{};
  for (std::size_t k = 0; k < kRuns; ++k) {
    if (std::isnan(top[k])) continue;
    const int bin = (a[k] > q1 ? 1 : 0) + (a[k] > q2 ? 1 : 0);
    ++live_in[static_cast<std::size_t>(bin)];
    reach_in[static_cast<std::size_t>(bin)] += top[k] >= 1.0 ? 1 : 0;
  }
  const std::string by_input = read_all(directory / "report/csv/hypotheses_by_input.csv");
  for (std::size_t bin = 0; bin < 3; ++bin) {
    const std::string prefix = "capsule.omega_norm_deg_s,0,a," + std::to_string(bin + 1) + ",";
    const std::size_t row = by_input.find(prefix);
    ASSERT_NE(row, std::string::npos) << by_input;
    const std::size_t line_end = by_input.find('\n', row);
    const std::string line = by_input.substr(row, line_end - row);
    EXPECT_NE(line.find(",capsule," + std::to_string(live_in[bin]) + "," + std::to_string(reach_in[bin])),
              std::string::npos)
        << line << " expected live " << live_in[bin] << ", reaching " << reach_in[bin];
  }
  EXPECT_GT(reach_in[0] + reach_in[2], 0);
  EXPECT_NE(read_all(directory / "report/index.html").find("The result per sampled input"),
            std::string::npos);
  // one directory and --bodies, or two directories: not both, and --bodies names two tracks
  EXPECT_EQ(
      test::run_command(test::breakup_binary().string() + " compare " + directory.string() + " " +
                            directory.string() + " --measured " + csv.string() + " --bodies capsule,bay",
                        output),
      2)
      << output;
  EXPECT_EQ(test::run_command(test::breakup_binary().string() + " compare " + directory.string() +
                                  " --measured " + csv.string() + " --bodies capsule",
                              output),
            2)
      << output;
}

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
      {"budget_capsule.png", {1000, 1200}},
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
  // 59 completed runs (run 39 failed): fewer than the 131 of a 2-sigma band and the 64 below which the page
  // shows no first-order Sobol index (scripts/report.py MIN_RUNS_FOR_S1, docs/statistics.md)
  EXPECT_NE(page.find("Small sample: 59 completed runs"), std::string::npos);
  EXPECT_NE(page.find("No first-order Sobol index"), std::string::npos);
  EXPECT_EQ(page.find("S1 binned"), std::string::npos);
  // captions say what a figure shows, and that a non-negative quantity has no mean +- k std
  EXPECT_NE(page.find("capsule: |omega| against altitude"), std::string::npos);
  EXPECT_NE(page.find("No mean +- k std curves"), std::string::npos);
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
