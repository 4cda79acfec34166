#pragma once
// Measured series against a campaign's runs (docs/statistics.md): reading the measured CSV, the coverage of
// each point by the bands and its censored kernel-density score, and the comparison of two campaigns
// (`breakup report --measured`, `breakup compare`).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "statistics/statistics.hpp"

namespace breakup::statistics {

/// A measured series: one column `<body>.<quantity>` of a CSV against `time_s` or `altitude_km`.
struct MeasuredSeries {
  std::string column;                     ///< e.g. "rebr.omega_norm_deg_s"
  std::string body;                       ///< e.g. "rebr"
  BodyQuantity quantity{};                ///< the band quantity it is compared with
  bool against_altitude = false;          ///< abscissa altitude (true) or time (false)
  std::vector<double> abscissa;           ///< [s] or [m] (converted from km)
  std::vector<double> abscissa_end;       ///< [s] or [m]: end of a span row; = abscissa for a point
  std::vector<double> values;             ///< in the quantity's unit
  std::vector<std::uint8_t> lower_bound;  ///< 1: the truth is >= the value (over a span: its maximum is)
  std::vector<int> lines;                 ///< CSV line of each point
  bool is_span(std::size_t row) const { return abscissa_end[row] != abscissa[row]; }
};

/// Reads a measured-data CSV through io::read_csv (docs/statistics.md "The measured-data CSV"): first column
/// `time_s` or `altitude_km`; optionally `time_end_s` or `altitude_end_km` (a row whose end differs from its
/// start is a span: time ascending, altitude descending); then one or more `<body>.<quantity>` columns
/// (quantity = a BodyQuantity name), each optionally with a `<body>.<quantity>.lower_bound` column of 0 or 1.
/// A span row must be a lower bound in every series (it bounds the maximum over the span). Throws
/// io::InputError naming the file, line and column.
std::vector<MeasuredSeries> read_measured_csv(const std::filesystem::path& path);

/// The largest value of `quantity` over a span of one track: against time, over [from, to] (s, from < to)
/// intersected with the track's samples, live when the track is live at `from`; against altitude (m, from >
/// to), from the first descending crossing of `from` to the first descending crossing of `to` (or the
/// track's last sample when it never descends to `to`), live when it crosses `from`. The span's ends are
/// interpolated like the grids, the samples between them taken as recorded. NaN when not live.
double span_maximum(const TrackView& track, BodyQuantity quantity, bool against_altitude, double from,
                    double to);

/// The comparison of one measured point with the campaign's runs at that abscissa.
struct MeasuredPoint {
  double abscissa = kNaN;      ///< [s] or [m]
  double value = kNaN;         ///< measured value
  double abscissa_end = kNaN;  ///< end of a span row (= abscissa for a point)
  bool saturated = false;  ///< a lower bound on the truth: stated in the CSV, or value >= saturation limit
  double bound = kNaN;     ///< the lower bound of a saturated point (its value, or the saturation limit)
  BandPoint band;          ///< statistics of the live runs at this abscissa
  double z = kNaN;         ///< (value - mean) / std
  double percentile_rank =
      kNaN;                 ///< mid-rank fraction of live runs below the value (a lower bound if saturated)
  double log_score = kNaN;  ///< ln KDE density at the value, or ln P(Y >= limit) when saturated
};

/// One measured series compared with one campaign.
struct MeasuredEvaluation {
  MeasuredSeries series;
  std::vector<MeasuredPoint> points;
  std::int64_t points_compared = 0;      ///< points with at least 2 live runs
  std::array<double, 3> inside_sigma{};  ///< fraction of compared points inside mean +-k std, k = 1, 2, 3
  std::array<double, 3> inside_percentile{};  ///< fraction inside [P(Phi(-k)), P(Phi(k))]
  double log_likelihood = 0.0;                ///< sum of log_score over compared points
};

/// Evaluates measured series against DIR/campaign.h5 (`saturation_limit` applies to every series), streaming
/// the runs in batches of an eighth of `memory_budget_bytes`.
std::vector<MeasuredEvaluation> evaluate_measurements(const std::filesystem::path& campaign_file,
                                                      const std::vector<MeasuredSeries>& series,
                                                      std::optional<double> saturation_limit,
                                                      std::size_t memory_budget_bytes = std::size_t{256}
                                                                                        << 20);

/// [1] below this |ln L_A - ln L_B| (nats) neither campaign explains the data better: a likelihood ratio
/// under e, 2 ln B < 2 on the scale of Kass & Raftery (1995), "not worth more than a bare mention".
inline constexpr double kIndistinguishableNats = 1.0;

/// One series scored on the points both campaigns cover with at least 2 live runs.
struct SeriesComparison {
  std::int64_t common = 0;  ///< points scored by both
  double score_a = 0.0;     ///< sum of A's log_score over those points
  double score_b = 0.0;
};

enum class Verdict {
  no_verdict,         ///< no point is scored by both campaigns
  indistinguishable,  ///< |ln L_A - ln L_B| < kIndistinguishableNats
  a_better,
  b_better,
};

/// Which of two campaigns (two hypotheses) explains the measured series better.
struct Comparison {
  std::vector<SeriesComparison> series;  ///< per measured series, in order
  double total_a = 0.0;                  ///< ln L_A over the common points of every series
  double total_b = 0.0;
  std::int64_t common = 0;  ///< common points over every series
  double difference = 0.0;  ///< total_a - total_b
  Verdict verdict = Verdict::no_verdict;
};

/// Compares the evaluations of the same series against campaigns A and B (same order, same points).
Comparison compare_evaluations(const std::vector<MeasuredEvaluation>& a,
                               const std::vector<MeasuredEvaluation>& b);

// ---------------------------------------------------------------------------------------------------------------
// Two hypotheses of one campaign (docs/statistics.md): the record compared with two tracks' runs
// ---------------------------------------------------------------------------------------------------------------

/// One record row as the two-hypothesis comparison scores it.
struct RecordRow {
  double value = kNaN;       ///< the measured value, or the bound of a lower-bound row
  bool lower_bound = false;  ///< the truth is >= value
};

/// One hypothesis (one track's runs) against the record, on the rows it is scored on.
struct HypothesisScore {
  std::int64_t rows_compared = 0;   ///< rows scored (>= 2 live runs under both hypotheses)
  std::array<double, 3> inside{};   ///< fraction of scored rows inside percentile band k = 1, 2, 3
  double log_likelihood = 0.0;      ///< sum over scored rows of the row's ln likelihood
  std::vector<std::int64_t> live;   ///< per row: live runs
  std::vector<std::int64_t> reach;  ///< per row: live runs >= the value (the lower-bound rows' count)
};

/// The record against hypotheses A and B of one campaign, with percentile-bootstrap intervals over the runs
/// (each resample draws the runs once, for both hypotheses: they are tracks of the same runs).
struct TwoHypotheses {
  std::size_t runs = 0;
  std::int64_t rows_compared = 0;
  std::array<HypothesisScore, 2> score;  ///< A, B on all runs
  std::array<std::array<Interval, 3>, 2> inside_interval;
  std::array<Interval, 2> log_likelihood_interval;
  double log_ratio = kNaN;  ///< ln L_A - ln L_B (+-inf when a lower bound no run of one hypothesis reaches)
  Interval log_ratio_interval;
  /// ln L_A - ln L_B with every lower-bound row's fraction k/n replaced by the end of its Clopper-Pearson
  /// interval (at `confidence`) least favourable to the hypothesis log_ratio favours: finite when k = 0.
  double log_ratio_conservative = kNaN;
  int resamples = 0;
  double confidence = 0.95;
  /// A's and B's per-run values of the record's rows ([row][run], NaN where a run is not live): what each
  /// run contributes, for the report's result per sampled input (filled by two_hypotheses_of_campaign).
  std::array<std::vector<double>, 2> run_values;
};

/// Scores `rows` against the per-run values `values_a`, `values_b` ([row][run], NaN where a run is not live
/// at the row). A row is scored when both hypotheses have >= 2 live runs there. Per hypothesis and row, with
/// the live values and type-7 percentiles P(q) at q = Phi(-k), Phi(k):
///   inside band k: a value row when P(Phi(-k)) <= value <= P(Phi(k)); a lower-bound row when
///   P(Phi(k)) >= value (the band reaches the bound);
///   ln likelihood: a value row, ln of the Gaussian KDE density (Silverman bandwidth) at the value; a
///   lower-bound row, ln(k / n) with k the live runs >= the bound (-inf when k = 0).
/// Intervals: percentile bootstrap over the runs (settings.resamples, seeded stream settings.seed/slot),
/// type-7 quantiles of the replicates, with +-inf replicates kept (an interval end may be infinite).
TwoHypotheses compare_two_hypotheses(std::span<const RecordRow> rows, std::span<const double> values_a,
                                     std::span<const double> values_b, std::size_t runs,
                                     const BootstrapSettings& settings);

/// The per-run values of a measured series under one track ([row][run]; a span row: the run's span_maximum),
/// with the campaign's run count and seed.
struct RecordValues {
  std::size_t runs = 0;
  std::uint64_t seed = 0;
  std::vector<double> values;
};
RecordValues record_values(const std::filesystem::path& campaign_file, const MeasuredSeries& series,
                           const std::string& track,
                           std::size_t memory_budget_bytes = std::size_t{256} << 20);

/// compare_two_hypotheses of `series` under tracks A and B of one campaign (DIR/campaign.h5), bootstrap
/// seeded by the campaign seed, slot bootstrap_slot("hypotheses:" + column).
TwoHypotheses two_hypotheses_of_campaign(const std::filesystem::path& campaign_file,
                                         const MeasuredSeries& series, const std::string& track_a,
                                         const std::string& track_b, std::optional<double> saturation_limit,
                                         int resamples,
                                         std::size_t memory_budget_bytes = std::size_t{256} << 20);

/// The rows of a series as the two-hypothesis comparison reads them (`saturation_limit` as for
/// evaluate_measurements: a value >= it is a lower bound at the limit).
std::vector<RecordRow> record_rows(const MeasuredSeries& series, std::optional<double> saturation_limit);

}  // namespace breakup::statistics
