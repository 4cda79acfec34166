// `breakup compare DIR_A DIR_B --measured FILE.csv`: which of two campaigns (two hypotheses) explains
// measured series better, by band coverage and by a censored kernel-density log-likelihood; `breakup compare
// DIR --measured FILE.csv --bodies A,B`: two tracks of one campaign as the two hypotheses, side by side, with
// bootstrap intervals over the runs (docs/statistics.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/cli_common.hpp"
#include "io/campaign_layout.hpp"
#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "statistics/measured.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

std::string number_text(double value, int digits = 4) {
  if (std::isnan(value)) return "-";
  if (std::isinf(value)) return value > 0 ? "+inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

std::string interval_text(double value, const statistics::Interval& interval, int digits = 4) {
  return number_text(value, digits) + " [" + number_text(interval.low, digits) + ", " +
         number_text(interval.high, digits) + "]";
}

/// The two-hypothesis table of one campaign: one column per track.
int compare_tracks(const std::string& directory, const std::vector<statistics::MeasuredSeries>& series,
                   const std::string& track_a, const std::string& track_b, std::optional<double> limit,
                   int resamples) {
  const fs::path file = fs::path(directory) / io::campaign_layout::kFileName;
  std::printf(
      "two hypotheses of one campaign (%s): the record is the motion of A = %s, or of B = %s\n"
      "  inside Pk: fraction of record rows inside the percentile band k (P(Phi(-k))..P(Phi(k))); a lower "
      "bound\n"
      "             is inside when the band's upper edge P(Phi(k)) reaches it\n"
      "  ln L: a lower-bound row contributes ln(runs reaching the bound / live runs), a value row ln of the\n"
      "        Gaussian KDE density at the value; [..]: %.0f %% percentile bootstrap over the runs\n",
      directory.c_str(), track_a.c_str(), track_b.c_str(), 95.0);
  for (const statistics::MeasuredSeries& s : series) {
    const statistics::TwoHypotheses r =
        statistics::two_hypotheses_of_campaign(file, s, track_a, track_b, limit, resamples);
    std::printf("\n%s: %zu rows, %lld scored under both, %zu runs, %d bootstrap resamples\n",
                s.column.c_str(), s.values.size(), static_cast<long long>(r.rows_compared), r.runs,
                r.resamples);
    std::printf("  %-26s %-34s %-34s\n", "", ("A = " + track_a).c_str(), ("B = " + track_b).c_str());
    for (std::size_t k = 0; k < 3; ++k) {
      std::printf("  %-26s %-34s %-34s\n", ("inside P" + std::to_string(k + 1)).c_str(),
                  interval_text(r.score[0].inside[k], r.inside_interval[0][k], 3).c_str(),
                  interval_text(r.score[1].inside[k], r.inside_interval[1][k], 3).c_str());
    }
    std::printf("  %-26s %-34s %-34s\n", "ln L",
                interval_text(r.score[0].log_likelihood, r.log_likelihood_interval[0]).c_str(),
                interval_text(r.score[1].log_likelihood, r.log_likelihood_interval[1]).c_str());
    const std::vector<statistics::RecordRow> rows = statistics::record_rows(s, limit);
    for (std::size_t row = 0; row < s.values.size(); ++row) {
      if (!rows[row].lower_bound) continue;
      const auto reach = [&](std::size_t h) {
        return std::to_string(r.score[h].reach[row]) + " of " + std::to_string(r.score[h].live[row]) +
               " live runs";
      };
      std::ostringstream label;
      label << "reach >= " << rows[row].value << " (line " << s.lines[row] << ")";
      std::printf("  %-26s %-34s %-34s\n", label.str().c_str(), reach(0).c_str(), reach(1).c_str());
    }
    std::printf("  ln L_A - ln L_B = %s; likelihood ratio L_A / L_B = %s\n",
                interval_text(r.log_ratio, r.log_ratio_interval).c_str(),
                interval_text(std::exp(r.log_ratio),
                              {std::exp(r.log_ratio_interval.low), std::exp(r.log_ratio_interval.high)})
                    .c_str());
    std::printf(
        "  conservative ln L_A - ln L_B = %s (each lower bound's fraction at the 95 %% Clopper-Pearson end "
        "least\n  favourable to the hypothesis the ratio favours)\n",
        number_text(r.log_ratio_conservative).c_str());
  }
  return kExitOk;
}

}  // namespace

int command_compare(const std::vector<std::string>& args) {
  po::options_description options("breakup compare options");
  std::string directory_a, directory_b, measured, bodies;
  double saturation_limit = 0.0;
  int resamples = 1000;
  options.add_options()("a", po::value(&directory_a)->required(), "campaign directory of hypothesis A")(
      "b", po::value(&directory_b), "campaign directory of hypothesis B (not with --bodies)")(
      "bodies", po::value(&bodies),
      "A,B: two tracks of the one campaign DIR_A as the hypotheses (a body or component:X each)")(
      "bootstrap", po::value(&resamples)->default_value(1000),
      "bootstrap resamples over the runs (--bodies)")("measured", po::value(&measured)->required(),
                                                      "measured data CSV (as for breakup report)")(
      "saturation-limit", po::value(&saturation_limit),
      "measurements at or above this value are lower bounds (censored), e.g. 300 deg/s");
  po::positional_options_description positional;
  positional.add("a", 1).add("b", 1);
  po::variables_map values;
  if (!parse_options("compare",
                     "DIR_A DIR_B --measured FILE.csv [--saturation-limit X]\n"
                     "       breakup compare DIR --measured FILE.csv --bodies A,B [--bootstrap B]",
                     options, positional, args, values)) {
    return kExitOk;
  }
  const std::optional<double> limit =
      values.count("saturation-limit") ? std::optional<double>(saturation_limit) : std::nullopt;
  const std::vector<statistics::MeasuredSeries> series = statistics::read_measured_csv(measured);
  if (!bodies.empty()) {
    const auto comma = bodies.find(',');
    if (!directory_b.empty()) throw UsageError("--bodies compares two tracks of one campaign: give one DIR");
    if (comma == std::string::npos || comma == 0 || comma + 1 == bodies.size() ||
        bodies.find(',', comma + 1) != std::string::npos)
      throw UsageError("--bodies takes two tracks, A,B (e.g. rebr,component:equipped_bay)");
    if (resamples < 0) throw UsageError("--bootstrap must be >= 0");
    try {
      return compare_tracks(directory_a, series, bodies.substr(0, comma), bodies.substr(comma + 1), limit,
                            resamples);
    } catch (const io::H5Error& error) {
      throw io::InputError(error.file, 0, 0, error.object, error.reason);
    }
  }
  if (directory_b.empty()) throw UsageError("compare needs DIR_A DIR_B, or one DIR with --bodies A,B");
  std::vector<statistics::MeasuredEvaluation> a, b;
  try {
    a = statistics::evaluate_measurements(fs::path(directory_a) / io::campaign_layout::kFileName, series,
                                          limit);
    b = statistics::evaluate_measurements(fs::path(directory_b) / io::campaign_layout::kFileName, series,
                                          limit);
  } catch (const io::H5Error& error) {
    throw io::InputError(error.file, 0, 0, error.object, error.reason);
  }
  const statistics::Comparison comparison = statistics::compare_evaluations(a, b);
  std::printf(
      "score: sum over measured points of ln p(value), p the Gaussian kernel density of the runs at that\n"
      "       abscissa (Silverman bandwidth); a saturated point contributes ln P(Y >= limit)\n");
  for (std::size_t s = 0; s < series.size(); ++s) {
    const statistics::SeriesComparison& scored = comparison.series[s];
    std::printf("\n%s (%zu points, %lld scored by both)\n", series[s].column.c_str(), series[s].values.size(),
                static_cast<long long>(scored.common));
    std::printf("  %-2s %-40s %8s %8s %8s %8s %8s %8s %14s\n", "", "campaign", "in 1sd", "in 2sd", "in 3sd",
                "in P1", "in P2", "in P3", "ln L (common)");
    const auto row = [&](const char* label, const std::string& directory,
                         const statistics::MeasuredEvaluation& e, double score) {
      std::printf("  %-2s %-40s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %14.6g\n", label, directory.c_str(),
                  e.inside_sigma[0], e.inside_sigma[1], e.inside_sigma[2], e.inside_percentile[0],
                  e.inside_percentile[1], e.inside_percentile[2], score);
    };
    row("A", directory_a, a[s], scored.score_a);
    row("B", directory_b, b[s], scored.score_b);
  }
  const double difference = comparison.difference;
  switch (comparison.verdict) {
    case statistics::Verdict::no_verdict:
      std::printf("\nno measured point is covered by at least 2 live runs of both campaigns: no verdict\n");
      return kExitOk;
    case statistics::Verdict::indistinguishable:
      std::printf(
          "\nverdict: indistinguishable: |ln L_A - ln L_B| = %.3g < %g over %lld points (a likelihood ratio "
          "below "
          "e: Kass & Raftery's 'not worth more than a bare mention')\n",
          std::abs(difference), statistics::kIndistinguishableNats,
          static_cast<long long>(comparison.common));
      return kExitOk;
    case statistics::Verdict::a_better:
    case statistics::Verdict::b_better:
      break;
  }
  std::printf(
      "\nverdict: %s explains the measurements better: ln L_A - ln L_B = %.6g over %lld points "
      "(%.4g per point; likelihood ratio exp(%.4g))\n",
      comparison.verdict == statistics::Verdict::a_better ? "A" : "B", difference,
      static_cast<long long>(comparison.common), difference / static_cast<double>(comparison.common),
      std::abs(difference));
  return kExitOk;
}

}  // namespace breakup::campaign
