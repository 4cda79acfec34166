#pragma once
// The campaign file: which case to fly, how many runs, the seed, the design and the uncertain parameters,
// parsed once into a typed CampaignSpec. Keys and units are documented in docs/campaign.md. Every bad input
// (unknown key, wrong type, invalid distribution, a target the case does not have) throws InputError naming
// file:line:column.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "samplers/samplers.hpp"

namespace breakup::io {

/// A campaign parameter: a named distribution bound to a case-file key path.
struct CampaignParameter {
  std::string name;    ///< dataset name under /inputs, keys the parameter's random slot
  std::string target;  ///< case-file key path, e.g. "initial.angular_velocity_deg_s"
  std::string unit;    ///< unit of the target key from its suffix ("km", "deg/s", "1")
  samplers::Distribution distribution;
  int distribution_line = 0;    ///< [1] where `distribution` is in the campaign file (0: not from a file)
  int distribution_column = 0;  ///< [1]
};

/// An evenly spaced grid start, start + step, ... up to and including stop (within step / 1e9).
struct GridSpec {
  double start = 0.0;  ///< [grid unit] first point
  double stop = 0.0;   ///< [grid unit] last point
  double step = 0.0;   ///< [grid unit] spacing, non-zero, with the sign of stop - start
};

/// Output grids for the statistics (DESIGN.md §6); read by `breakup report`.
struct StatisticsSpec {
  std::optional<GridSpec> time_grid_s;                     ///< [s] time grid of the bands
  std::optional<GridSpec> altitude_grid_km;                ///< [km] altitude grid of the bands
  std::vector<double> time_bins_s;                         ///< [s] times of the marginal histograms
  std::vector<std::pair<std::string, std::string>> pairs;  ///< body pairs for relative quantities
};

/// [1] the most runs a campaign may have. Planning samples every run's inputs in memory (about 300 B a run:
/// 0.3 GB and 9 s at the limit) and campaign.h5 keeps a row per run (113 MB at the limit); `status` and
/// `resume` look at every run id. Larger studies split into campaigns of different seeds.
inline constexpr std::uint64_t kMaxRunCount = 1'000'000;

/// "N runs: above the limit of ... (why)": the message of a run count beyond kMaxRunCount.
std::string run_count_limit_message(std::uint64_t runs);

/// A parsed campaign file.
struct CampaignSpec {
  std::string name;                   ///< `name`, default the file's stem
  std::filesystem::path source_path;  ///< the campaign file, absolute
  std::string source_text;            ///< its text, verbatim
  std::filesystem::path case_path;    ///< `case`, resolved against the campaign file's folder, absolute
  std::uint64_t run_count = 0;        ///< [1] N
  std::uint64_t seed = 0;             ///< [1] 64-bit campaign seed
  samplers::Design design = samplers::Design::monte_carlo;
  std::vector<CampaignParameter> parameters;
  StatisticsSpec statistics;

  /// The parameters as the samplers take them (same order).
  std::vector<samplers::Parameter> sampler_parameters() const;
};

/// Reads and checks a campaign file: strict keys, distributions (samplers::validate), the design against the
/// run count, and every target against the case (io::validate_override_target). Throws InputError.
CampaignSpec load_campaign(const std::filesystem::path& campaign_file);

/// Parses campaign text without looking at the case file (targets unchecked); `file_name` names it in errors
/// and resolves `case`.
CampaignSpec parse_campaign(const std::filesystem::path& file_name, std::string_view text);

/// "monte_carlo", "latin_hypercube", "sobol".
std::string_view design_name(samplers::Design design);

/// Unit of a case key path from its suffix: "_km" -> "km", "_deg_s" -> "deg/s", "_m_s" -> "m/s", none -> "1".
std::string unit_of_key(std::string_view key_path);

/// The files a case file reads besides itself, absolute, sorted, each once: its materials file
/// (`materials_file`, or the materials.toml the case parser finds in the case's folder or a parent), every
/// `component[].mesh`, `environment.atmosphere.table` and `engine.point_mass.cd_table`. Paths only (load_case
/// checks the files); InputError when the case is not TOML.
std::vector<std::filesystem::path> case_dependencies(const std::filesystem::path& case_file);

/// SHA-256 (FIPS 180-4) of `bytes` as 64 lowercase hex digits.
std::string sha256_hex(std::string_view bytes);

/// The whole content of a file; InputError naming it when unreadable.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace breakup::io
