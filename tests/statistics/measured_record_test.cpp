// The measured-data CSV with lower bounds and spans (docs/statistics.md "The measured-data CSV"), the shipped
// REBR-4 record (configs/atv3/rebr4_record.csv), the maximum of a track over a span, and the two-hypothesis
// comparison of one campaign (docs/statistics.md "Two hypotheses of one campaign") on a hand-computed case.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "io/errors.hpp"
#include "statistics/measured.hpp"
#include "tests/support/support.hpp"

namespace breakup::statistics {
namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(MeasuredRecord, ShippedRebr4RecordIsOneLowerBoundOverTheStudysSpan) {
  // configs/atv3/rebr4_record.csv: the study's "exceeded its gyro rate limits of 300 deg/s", over 72 km
  // ("remains attached at altitudes below 72 km is unlikely") down to 63 km (its runs end "down to
  // approximately 63km"); reference/000, quoted in the file's header
  const auto series = read_measured_csv(test::source_dir() / "configs" / "atv3" / "rebr4_record.csv");
  ASSERT_EQ(series.size(), 1u);
  const MeasuredSeries& s = series[0];
  EXPECT_EQ(s.column, "rebr.omega_norm_deg_s");
  EXPECT_EQ(s.body, "rebr");
  EXPECT_EQ(s.quantity, BodyQuantity::omega_norm_deg_s);
  EXPECT_TRUE(s.against_altitude);
  ASSERT_EQ(s.values.size(), 1u);
  EXPECT_EQ(s.abscissa[0], 72000.0);
  EXPECT_EQ(s.abscissa_end[0], 63000.0);
  EXPECT_TRUE(s.is_span(0));
  EXPECT_EQ(s.values[0], 300.0);
  EXPECT_EQ(s.lower_bound[0], 1);
  // a lower bound at its stated value, with or without a saturation limit
  for (const std::optional<double> limit : {std::optional<double>{}, std::optional<double>{300.0}}) {
    const auto rows = record_rows(s, limit);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_TRUE(rows[0].lower_bound);
    EXPECT_EQ(rows[0].value, 300.0);
  }
}

TEST(MeasuredRecord, PointsSpansAndFlagsParse) {
  const fs::path directory = test::fresh_temp_dir("measured_record_parse");
  const auto series = read_measured_csv(test::write_file(directory / "ok.csv",
                                                         "# a comment\n"
                                                         "time_s,time_end_s,rebr.omega_x_deg_s,"
                                                         "rebr.omega_x_deg_s.lower_bound,rebr.mass_kg,"
                                                         "rebr.mass_kg.lower_bound\n"
                                                         "10,10,5.0,0,4.0,0\n"
                                                         "20,30,300,1,3.5,1\n"));
  ASSERT_EQ(series.size(), 2u);  // the flag column is not a series
  EXPECT_FALSE(series[0].against_altitude);
  EXPECT_EQ(series[0].lower_bound, (std::vector<std::uint8_t>{0, 1}));
  EXPECT_FALSE(series[0].is_span(0));
  EXPECT_TRUE(series[0].is_span(1));
  EXPECT_EQ(series[0].abscissa_end[1], 30.0);
  EXPECT_EQ(series[1].column, "rebr.mass_kg");
  EXPECT_EQ(series[1].lower_bound, (std::vector<std::uint8_t>{0, 1}));
  // a series without a flag column: no lower bounds; a saturation limit makes a value >= it one, at the limit
  const auto plain = read_measured_csv(
      test::write_file(directory / "plain.csv", "altitude_km,rebr.omega_norm_deg_s\n70,120\n69,450\n"));
  EXPECT_EQ(plain[0].lower_bound, (std::vector<std::uint8_t>{0, 0}));
  EXPECT_EQ(plain[0].abscissa_end, (std::vector<double>{70000.0, 69000.0}));
  const auto rows = record_rows(plain[0], 300.0);
  EXPECT_FALSE(rows[0].lower_bound);
  EXPECT_EQ(rows[0].value, 120.0);
  EXPECT_TRUE(rows[1].lower_bound);
  EXPECT_EQ(rows[1].value, 300.0);
}

TEST(MeasuredRecord, MalformedRowsAreRefusedWithTheirLine) {
  const fs::path directory = test::fresh_temp_dir("measured_record_bad");
  const auto refused = [&](const std::string& name, const std::string& text, const std::string& expected) {
    try {
      read_measured_csv(test::write_file(directory / name, text));
      ADD_FAILURE() << name << " was accepted";
    } catch (const io::InputError& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  };
  // a span of a value (not a bound): the value of what, where? Every series of a span row must be a bound
  refused(
      "span_mixed.csv",
      "time_s,time_end_s,rebr.omega_x_deg_s,rebr.omega_x_deg_s.lower_bound,rebr.mass_kg\n20,30,300,1,3.5\n",
      "rebr.mass_kg: a span row bounds the maximum");
  refused("span_value.csv", "altitude_km,altitude_end_km,rebr.omega_norm_deg_s\n72,63,300\n",
          "must be a lower bound");
  // an altitude span must descend, a time span ascend
  refused(
      "climb.csv",
      "altitude_km,altitude_end_km,rebr.omega_norm_deg_s,rebr.omega_norm_deg_s.lower_bound\n63,72,300,1\n",
      "altitude_end_km must be below");
  refused("back.csv",
          "time_s,time_end_s,rebr.omega_norm_deg_s,rebr.omega_norm_deg_s.lower_bound\n30,20,300,1\n",
          "time_end_s must be after");
  refused("flag.csv", "time_s,rebr.omega_norm_deg_s,rebr.omega_norm_deg_s.lower_bound\n30,300,2\n",
          "must be 0 or 1");
  refused("orphan.csv", "time_s,rebr.omega_norm_deg_s,bay.omega_norm_deg_s.lower_bound\n30,300,1\n",
          "names no series column");
}

TEST(MeasuredRecord, SpanMaximumTakesTheSamplesBetweenTheCrossings) {
  // altitude 100, 90, 80, 70, 60 km; |omega| = omega_x = 1, 5, 2, 8, 3 deg/s (values by hand)
  const double rad = std::acos(-1.0) / 180.0;
  const std::vector<double> t{0, 1, 2, 3, 4}, h{100e3, 90e3, 80e3, 70e3, 60e3};
  std::vector<double> omega;
  for (const double w : {1.0, 5.0, 2.0, 8.0, 3.0}) omega.insert(omega.end(), {w * rad, 0.0, 0.0});
  TrackView track;
  track.samples = 5;
  track.t_s = t.data();
  track.altitude_m = h.data();
  track.omega_B_rad_s = omega.data();
  const auto q = BodyQuantity::omega_norm_deg_s;
  // 95 -> 75 km: 3 at 95 km (half-way 1 -> 5), the samples at 90 and 80 km (5, 2), 5 at 75 km: max 5, not 8
  EXPECT_NEAR(span_maximum(track, q, true, 95e3, 75e3), 5.0, 1e-12);
  // 95 -> 50 km: never reaches 50 km, so up to the last sample: 8
  EXPECT_NEAR(span_maximum(track, q, true, 95e3, 50e3), 8.0, 1e-12);
  // starting above the track's first sample: not live
  EXPECT_TRUE(std::isnan(span_maximum(track, q, true, 110e3, 75e3)));
  // time 2.5 -> 3.5 s: 5 at 2.5 s, 8 at 3 s, 5.5 at 3.5 s
  EXPECT_NEAR(span_maximum(track, q, false, 2.5, 3.5), 8.0, 1e-12);
  EXPECT_NEAR(span_maximum(track, q, false, 0.25, 0.75), 4.0, 1e-12);
}

// Hand-computed case: hypothesis A's runs give 1, 2, 3, 4, 5, B's 0.5, 1, 1.5, 2, 2.5 at the one row. Type-7
// percentiles (h = 4 p): A's P(Phi(-1)), P(Phi(1)) = 1.6346, 4.3654, P(Phi(-2)), P(Phi(2)) = 1.0910, 4.9090,
// P(Phi(3)) = 4.9946; B's P(Phi(1)), P(Phi(2)), P(Phi(3)) = 2.1827, 2.4545, 2.4973. Clopper-Pearson 95 %
// ends by bisection of the binomial tail sums: 4 of 5 low 0.283582, 3 of 5 low 0.146633 and high 0.947255,
// 0 of 5 high 1 - 0.025^(1/5) = 0.521824.
const std::vector<double> kA{1, 2, 3, 4, 5}, kB{0.5, 1, 1.5, 2, 2.5};

TEST(TwoHypotheses, LowerBoundCountsAsInsideWhenTheBandReachesIt) {
  BootstrapSettings settings;
  settings.resamples = 200;
  settings.seed = 7;
  // 1.5 as a value: outside A's 1-sigma band [1.6346, 4.3654], inside 2 and 3; as a lower bound: A's upper
  // edges 4.37 .. 4.99 and B's 2.18 .. 2.50 all reach 1.5
  const std::vector<RecordRow> value{{1.5, false}}, bound{{1.5, true}};
  const TwoHypotheses as_value = compare_two_hypotheses(value, kA, kB, 5, settings);
  EXPECT_EQ(as_value.score[0].inside, (std::array<double, 3>{0.0, 1.0, 1.0}));
  const TwoHypotheses r = compare_two_hypotheses(bound, kA, kB, 5, settings);
  EXPECT_EQ(r.rows_compared, 1);
  EXPECT_EQ(r.score[0].inside, (std::array<double, 3>{1.0, 1.0, 1.0}));
  EXPECT_EQ(r.score[1].inside, (std::array<double, 3>{1.0, 1.0, 1.0}));
  // likelihood of a lower bound: the fraction of runs reaching it, 4/5 (A) and 3/5 (B)
  EXPECT_EQ(r.score[0].reach[0], 4);
  EXPECT_EQ(r.score[1].reach[0], 3);
  EXPECT_NEAR(r.score[0].log_likelihood, std::log(0.8), 1e-12);
  EXPECT_NEAR(r.score[1].log_likelihood, std::log(0.6), 1e-12);
  EXPECT_NEAR(r.log_ratio, std::log(0.8 / 0.6), 1e-12);  // 0.287682
  // conservative: A's 4/5 at its lower end, B's 3/5 at its upper end: ln(0.283582 / 0.947255) = -1.206067
  EXPECT_NEAR(r.log_ratio_conservative, -1.206067, 1e-5);
  // the bootstrap interval holds the estimate, and is the same on a second call (seeded)
  EXPECT_LE(r.log_likelihood_interval[0].low, r.score[0].log_likelihood);
  EXPECT_GE(r.log_likelihood_interval[0].high, r.score[0].log_likelihood);
  EXPECT_LT(r.log_ratio_interval.low, r.log_ratio_interval.high);
  const TwoHypotheses again = compare_two_hypotheses(bound, kA, kB, 5, settings);
  EXPECT_EQ(again.log_ratio_interval.low, r.log_ratio_interval.low);
  EXPECT_EQ(again.log_ratio_interval.high, r.log_ratio_interval.high);
  settings.seed = 8;  // another stream, other resamples
  const TwoHypotheses other = compare_two_hypotheses(bound, kA, kB, 5, settings);
  EXPECT_TRUE(other.log_ratio_interval.low != r.log_ratio_interval.low ||
              other.log_ratio_interval.high != r.log_ratio_interval.high);
}

TEST(TwoHypotheses, ABoundNoRunReachesGivesAnInfiniteRatioAndAFiniteConservativeOne) {
  // the record's situation: a bound of 3 that 3 of A's 5 runs reach and none of B's
  BootstrapSettings settings;
  settings.resamples = 200;
  settings.seed = 7;
  const std::vector<RecordRow> rows{{3.0, true}};
  const TwoHypotheses r = compare_two_hypotheses(rows, kA, kB, 5, settings);
  EXPECT_EQ(r.score[0].inside, (std::array<double, 3>{1.0, 1.0, 1.0}));  // 4.37, 4.91, 4.99 >= 3
  EXPECT_EQ(r.score[1].inside, (std::array<double, 3>{0.0, 0.0, 0.0}));  // 2.18, 2.45, 2.50 < 3
  EXPECT_NEAR(r.score[0].log_likelihood, std::log(0.6), 1e-12);
  EXPECT_EQ(r.score[1].log_likelihood, -kInf);
  EXPECT_EQ(r.log_ratio, kInf);
  // ln(0.146633 / 0.521824) = -1.269398: 5 runs cannot tell the hypotheses apart at 95 %
  EXPECT_NEAR(r.log_ratio_conservative, -1.269398, 1e-5);
  // every resample: no B run reaches 3
  EXPECT_EQ(r.log_ratio_interval.low, kInf);
  EXPECT_EQ(r.log_ratio_interval.high, kInf);
  EXPECT_EQ(r.inside_interval[1][0].low, 0.0);
  EXPECT_EQ(r.inside_interval[1][0].high, 0.0);
}

TEST(TwoHypotheses, RowsNeedTwoLiveRunsUnderBoth) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<RecordRow> rows{{3.0, true}, {2.0, false}};
  // row 1: B has one live run only, so it is scored under neither
  const std::vector<double> a{1, 2, 3, 4, 5, 1, 2, 3, 4, 5}, b{0.5, 1, 1.5, 2, 2.5, 2, nan, nan, nan, nan};
  BootstrapSettings settings;
  settings.resamples = 0;
  const TwoHypotheses r = compare_two_hypotheses(rows, a, b, 5, settings);
  EXPECT_EQ(r.rows_compared, 1);
  EXPECT_EQ(r.score[0].rows_compared, 1);
  EXPECT_EQ(r.score[1].live[1], 1);
  EXPECT_NEAR(r.score[0].log_likelihood, std::log(0.6), 1e-12);
}

}  // namespace
}  // namespace breakup::statistics
