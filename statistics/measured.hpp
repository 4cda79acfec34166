#pragma once
// Measured series against a campaign's runs (docs/statistics.md): reading the measured CSV, the coverage of
// each point by the bands and its censored kernel-density score, and the comparison of two campaigns
// (`breakup report --measured`, `breakup compare`).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "statistics/statistics.hpp"

namespace breakup::statistics {

/// A measured series: one column `<body>.<quantity>` of a CSV against `time_s` or `altitude_km`.
struct MeasuredSeries {
  std::string column;             ///< e.g. "rebr.omega_norm_deg_s"
  std::string body;               ///< e.g. "rebr"
  BodyQuantity quantity{};        ///< the band quantity it is compared with
  bool against_altitude = false;  ///< abscissa altitude (true) or time (false)
  std::vector<double> abscissa;   ///< [s] or [m] (converted from km)
  std::vector<double> values;     ///< in the quantity's unit
  std::vector<int> lines;         ///< CSV line of each point
};

/// Reads a measured-data CSV through io::read_csv: first column `time_s` or `altitude_km`, then one or more
/// `<body>.<quantity>` columns (quantity = a BodyQuantity name). Throws io::InputError.
std::vector<MeasuredSeries> read_measured_csv(const std::filesystem::path& path);

/// The comparison of one measured point with the campaign's runs at that abscissa.
struct MeasuredPoint {
  double abscissa = kNaN;  ///< [s] or [m]
  double value = kNaN;     ///< measured value
  bool saturated = false;  ///< value >= saturation limit: a lower bound on the truth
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

}  // namespace breakup::statistics
