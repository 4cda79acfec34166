#pragma once
// `breakup report` / `breakup compare`: reads DIR/campaign.h5 (layout agreed in docs/statistics.md and the
// campaign.h5 schema), computes the campaign statistics in run-id order, writes them to /stats of campaign.h5
// and to CSV files under DIR/report/csv/, compares measured series with the bands, and runs
// scripts/report.py.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "campaign/statistics.hpp"
#include "engine/record.hpp"

namespace breakup::campaign {

/// The fixed grids of the [statistics] table of a campaign file (defaults when a key is absent).
struct StatisticsConfig {
  std::vector<double> time_grid_s;      ///< [s] ascending; default 0 .. 365 step 0.5
  std::vector<double> altitude_grid_m;  ///< [m] descending; default 130 km .. 60 km step -0.25 km
  std::vector<double> time_bin_edges_s{282.92, 299.29, 315.58,
                                       331.87, 348.16, 364.45};  ///< [s] the study's bins
  std::vector<std::pair<std::string, std::string>> pairs;  ///< body pairs for relative speed and distance
};

/// Parses the [statistics] table of a campaign TOML text: time_grid_s = {start, stop, step},
/// altitude_grid_km = {start, stop, step}, time_bins_s = [edges], pairs = [["a", "b"], ...]. Other tables are
/// the campaign parser's and are ignored. Throws io::InputError naming `file` and the key.
StatisticsConfig parse_statistics_config(const std::string& campaign_text, const std::string& file);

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

struct ReportOptions {
  std::filesystem::path directory;  ///< campaign directory (campaign.h5) or run directory (run.h5)
  std::optional<std::filesystem::path> measured_csv;  ///< measured data to compare with the bands
  std::optional<double> saturation_limit;  ///< [quantity unit] measurements >= this are lower bounds
  std::vector<std::string> figure_bodies;  ///< bodies of the study's figure set; empty = first two
  std::size_t memory_budget_bytes = std::size_t{256} << 20;  ///< [bytes] for the per-grid-point run values
  int bootstrap_resamples = 1000;                            ///< [1] B of the percentile bootstrap
  std::optional<std::filesystem::path> script;  ///< report.py; default: found beside the source tree
  bool draw_figures = true;                     ///< run report.py after the statistics
};

/// What compute_statistics did, for the command's summary line.
struct ReportSummary {
  std::int64_t runs = 0;
  std::int64_t completed = 0;
  std::size_t bodies = 0;
  std::size_t scalars = 0;
  std::size_t under_supported_points = 0;    ///< band grid points below the 3-sigma percentile support
  std::int64_t failed_interpenetration = 0;  ///< runs with status failed_interpenetration
  std::int64_t deepest_run = -1;             ///< run with the deepest interpenetration, -1 when none
  engine::Interpenetration
      deepest;  ///< its depth, time and pair (component_solid and vertex not in the store)
};

/// Computes every statistic of DIR/campaign.h5 and replaces its /stats group; writes DIR/report/csv/*.csv.
ReportSummary compute_statistics(const ReportOptions& options);

/// Locates scripts/report.py: the option, else $BREAKUP_SOURCE_DIR/scripts, else upwards from the executable.
std::filesystem::path find_report_script(const std::optional<std::filesystem::path>& option);

/// "a, b, c" (or "(none)"): body names in a message.
std::string joined(const std::vector<std::string>& names);

/// Removes what a report writes (*.png, *.html, *.csv, also in csv/) from `folder`, so that it holds only the
/// next report; other files are left.
void clear_report_folder(const std::filesystem::path& folder);

/// Runs `/usr/bin/python3 report.py DIR [--bodies a,b]`; returns its exit code.
int run_report_script(const ReportOptions& options);

}  // namespace breakup::campaign
