// `breakup report DIR`: campaign statistics into DIR/campaign.h5 /stats and DIR/report/csv, then the figures
// and DIR/report/index.html by scripts/report.py; for a run directory (run.h5 only) the single-run figures.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/cli_common.hpp"
#include "campaign/report_script.hpp"
#include "io/campaign_layout.hpp"
#include "io/campaign_store.hpp"
#include "io/csv.hpp"
#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "statistics/report.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

/// A copy of campaign.h5 taken before the report rewrites its /stats in place, put back when the report
/// fails (a disk that fills half way through /stats must not damage the merged runs) and removed once it
/// succeeded. A disk without room for the copy refuses the report before anything changed.
class StoreBackup {
 public:
  explicit StoreBackup(fs::path store)
      : store_(std::move(store)),
        copy_(store_.parent_path() / ("." + store_.filename().string() + ".before-report")) {
    io::copy_file_whole(store_, copy_);
  }
  StoreBackup(const StoreBackup&) = delete;
  StoreBackup& operator=(const StoreBackup&) = delete;
  ~StoreBackup() {
    std::error_code ignored;
    if (kept_new_) {
      fs::remove(copy_, ignored);
    } else {
      fs::rename(copy_, store_, ignored);
    }
  }
  void keep_new() { kept_new_ = true; }

 private:
  fs::path store_;
  fs::path copy_;
  bool kept_new_ = false;
};

/// Refuses a store that has nothing to report (no completed run), naming what it holds; a store behind its
/// run files (a merge that did not happen or failed) gets a note, since the report covers only what it holds.
void check_store_holds_runs(const fs::path& directory) {
  const io::CampaignPaths paths{directory};
  std::map<io::RunOutcome, std::uint64_t> held;
  try {
    held = io::store_outcomes(paths);
  } catch (const io::InputError&) {
    return;  // compute_statistics names what is wrong with the file
  }
  std::uint64_t missing = 0, total = 0, completed = 0;
  std::string counts;
  for (const auto& [outcome, count] : held) {
    counts +=
        (counts.empty() ? "" : ", ") + std::to_string(count) + " " + std::string(io::to_string(outcome));
    total += count;
    if (outcome == io::RunOutcome::missing) missing = count;
    if (outcome == io::RunOutcome::completed) completed = count;
  }
  std::uint64_t with_file = 0;
  if (fs::is_directory(paths.runs())) {
    for (const auto& entry : fs::directory_iterator(paths.runs()))
      if (entry.path().extension() == ".h5") ++with_file;
  }
  const bool behind = missing + with_file > total;
  const std::string merge = "run `breakup merge " + directory.string() + "`";
  if (completed == 0) {
    throw UsageError(paths.store().string() + " holds no completed run (" + counts + " of " +
                     std::to_string(total) + " runs): nothing to report" +
                     (behind ? "; the run files hold more: " + merge : ""));
  }
  if (behind) {
    std::printf("note        %s lacks %llu runs that have a run file: the report covers what it holds; %s\n",
                paths.store().c_str(), static_cast<unsigned long long>(missing + with_file - total),
                merge.c_str());
  }
}

}  // namespace

int command_report(const std::vector<std::string>& args) {
  po::options_description options("breakup report options");
  std::string directory, measured, bodies, hypotheses, script;
  double saturation_limit = 0.0;
  bool no_figures = false;
  statistics::ReportOptions report;
  options.add_options()("directory", po::value(&directory)->required(),
                        "campaign directory (campaign.h5) or run directory (run.h5)")(
      "measured", po::value(&measured),
      "measured data CSV: time_s or altitude_km, then <body>.<quantity> columns")(
      "saturation-limit", po::value(&saturation_limit),
      "measurements at or above this value (in the quantity's unit) are lower bounds, e.g. 300 deg/s")(
      "bodies", po::value(&bodies),
      "bodies of the study's figure set, comma separated (default: the first two)")(
      "hypotheses", po::value(&hypotheses),
      "A,B: two tracks (body or component:X) as two hypotheses of the --measured record, e.g. "
      "rebr,component:equipped_bay (docs/statistics.md)")(
      "bootstrap", po::value(&report.bootstrap_resamples)->default_value(1000), "bootstrap resamples B")(
      "memory-mb", po::value<std::size_t>()->default_value(256), "memory budget of the band pass [MiB]")(
      "script", po::value(&script), "report.py to run (default: scripts/report.py of the source tree)")(
      "no-figures", po::bool_switch(&no_figures), "statistics and CSV only, no figures or HTML");
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("report",
                     "DIR [--measured FILE.csv] [--saturation-limit X] [--bodies a,b] [--hypotheses a,b]",
                     options, positional, args, values)) {
    return kExitOk;
  }
  report.directory = directory;
  if (!measured.empty()) report.measured_csv = measured;
  if (values.count("saturation-limit")) report.saturation_limit = saturation_limit;
  report.figure_bodies = split_list(bodies);
  report.hypotheses = split_list(hypotheses);
  report.memory_budget_bytes = values["memory-mb"].as<std::size_t>() << 20;

  const fs::path store = report.directory / io::campaign_layout::kFileName;
  const bool campaign = fs::exists(store);
  if (!campaign && !fs::exists(report.directory / "run.h5")) {
    throw UsageError(directory + ": holds neither campaign.h5 nor run.h5");
  }
  if (campaign) {
    check_store_holds_runs(report.directory);
    StoreBackup backup(store);
    try {
      const statistics::ReportSummary summary = statistics::compute_statistics(report);
      backup.keep_new();
      std::printf("statistics  %lld runs (%lld completed), %zu bodies, %zu scalars -> %s /stats, %s\n",
                  static_cast<long long>(summary.runs), static_cast<long long>(summary.completed),
                  summary.bodies, summary.scalars, store.c_str(),
                  (report.directory / "report" / "csv").c_str());
      if (summary.deepest_run >= 0) {
        std::printf(
            "inside      %lld runs failed_interpenetration; deepest interpenetration %.4g m in run %lld: %s "
            "inside %s at t = %.3f s\n",
            static_cast<long long>(summary.failed_interpenetration), summary.deepest.depth_m,
            static_cast<long long>(summary.deepest_run), summary.deepest.body_inside.c_str(),
            summary.deepest.body_solid.c_str(), summary.deepest.t_s);
      } else {
        std::printf(
            "inside      %lld runs failed_interpenetration; no run has two bodies inside each other\n",
            static_cast<long long>(summary.failed_interpenetration));
      }
      if (summary.under_supported_points > 0) {
        std::printf(
            "note        %zu band grid points have fewer live runs than the 3-sigma percentile band needs "
            "(2218)\n",
            summary.under_supported_points);
      }
    } catch (const io::H5Error& error) {
      if (io::is_storage_failure(error.reason)) throw;  // exit 4, the store put back as it was
      throw io::InputError(error.file, 0, 0, error.object, error.reason);
    } catch (const statistics::RequestError& error) {
      throw UsageError(error.what());
    }
  } else if (report.measured_csv) {
    throw UsageError(directory + ": --measured needs a campaign directory (campaign.h5)");
  } else {
    // A run's bodies are named by their components joined with '+': a --bodies entry is a name or one of
    // them.
    std::vector<std::string> names;
    try {
      names = io::H5File::open_read(report.directory / "run.h5").root().open_group("bodies").child_names();
    } catch (const io::H5Error& error) {
      throw io::InputError(error.file, 0, 0, error.object, error.reason);
    }
    for (const std::string& wanted : report.figure_bodies) {
      const bool found = std::any_of(names.begin(), names.end(), [&](const std::string& name) {
        std::stringstream parts(name);
        for (std::string part; std::getline(parts, part, '+');)
          if (part == wanted) return true;
        return name == wanted;
      });
      if (!found)
        throw UsageError("--bodies " + wanted + ": no body of that name in " +
                         (report.directory / "run.h5").string() +
                         "; its bodies are: " + statistics::joined(names));
    }
    statistics::clear_report_folder(report.directory / "report");
  }
  if (no_figures) return kExitOk;
  const int status = run_report_script({report.directory, report.figure_bodies, report.saturation_limit,
                                        script.empty() ? std::nullopt : std::optional<fs::path>(script)});
  if (status == kExitStorage) return kExitStorage;  // report.py said which write the storage refused
  if (status != 0) {
    std::cerr << "error: report.py exited with status " << status << "\n";
    return kExitBadInput;
  }
  std::printf("report      %s\n", (report.directory / "report" / "index.html").c_str());
  return kExitOk;
}

}  // namespace breakup::campaign
