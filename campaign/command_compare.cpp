// `breakup compare DIR_A DIR_B --measured FILE.csv`: which of two campaigns (two hypotheses) explains
// measured series better, by band coverage and by a censored kernel-density log-likelihood
// (docs/statistics.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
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

int command_compare(const std::vector<std::string>& args) {
  po::options_description options("breakup compare options");
  std::string directory_a, directory_b, measured;
  double saturation_limit = 0.0;
  options.add_options()("a", po::value(&directory_a)->required(), "campaign directory of hypothesis A")(
      "b", po::value(&directory_b)->required(), "campaign directory of hypothesis B")(
      "measured", po::value(&measured)->required(), "measured data CSV (as for breakup report)")(
      "saturation-limit", po::value(&saturation_limit),
      "measurements at or above this value are lower bounds (censored), e.g. 300 deg/s");
  po::positional_options_description positional;
  positional.add("a", 1).add("b", 1);
  po::variables_map values;
  if (!parse_options("compare", "DIR_A DIR_B --measured FILE.csv [--saturation-limit X]", options, positional,
                     args, values)) {
    return kExitOk;
  }
  const std::optional<double> limit =
      values.count("saturation-limit") ? std::optional<double>(saturation_limit) : std::nullopt;
  const std::vector<statistics::MeasuredSeries> series = statistics::read_measured_csv(measured);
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
