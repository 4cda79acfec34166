#pragma once
// The data of `breakup report`: reads DIR/campaign.h5 (layout: io/campaign_layout.hpp, docs/statistics.md),
// computes the campaign statistics in run-id order, writes them to /stats of campaign.h5 and to CSV files
// under DIR/report/csv/, and compares measured series with the bands. The figures (scripts/report.py) are
// drawn by the command line (campaign/report_script.hpp).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/record.hpp"
#include "statistics/measured.hpp"
#include "statistics/statistics.hpp"

namespace breakup::statistics {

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

/// What the statistics of a campaign directory are computed from.
struct ReportOptions {
  std::filesystem::path directory;                    ///< campaign directory (campaign.h5)
  std::optional<std::filesystem::path> measured_csv;  ///< measured data to compare with the bands
  std::optional<double> saturation_limit;  ///< [quantity unit] measurements >= this are lower bounds
  std::vector<std::string> figure_bodies;  ///< bodies of the study's figure set; each must be in /bodies
  /// Two tracks (a body or component:X each) whose runs stand for two hypotheses of the measured record:
  /// /stats/hypotheses (docs/statistics.md "Two hypotheses of one campaign"); empty: none
  std::vector<std::string> hypotheses;
  std::size_t memory_budget_bytes = std::size_t{256} << 20;  ///< [bytes] for the per-grid-point run values
  int bootstrap_resamples = 1000;                            ///< [1] B of the percentile bootstrap
};

/// A report asks for what the campaign does not hold (a figure body not in /bodies); nothing was written.
/// what() names the request, the file and what it holds.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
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
/// Throws RequestError for a figure body not in /bodies, io::InputError for a bad [statistics] table or
/// measured CSV, io::H5Error for a damaged store.
ReportSummary compute_statistics(const ReportOptions& options);

/// "a, b, c" (or "(none)"): body names in a message.
std::string joined(const std::vector<std::string>& names);

/// Removes what a report writes (*.png, *.html, *.csv, also in csv/) from `folder`, so that it holds only the
/// next report; other files are left.
void clear_report_folder(const std::filesystem::path& folder);

/// The name of a track (a body or `component:X`) in report file names: ':' replaced by '-'.
std::string file_stem(const std::string& track);

/// `value` as the report's CSV files write it: "%.17g" (round-trips), "nan" for NaN.
std::string exact_text(double value);

}  // namespace breakup::statistics
