#pragma once
// The figures of `breakup report`: scripts/report.py run on a campaign directory (after the statistics of
// statistics/report.hpp) or a run directory.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace breakup::campaign {

/// What report.py is run with.
struct ReportScript {
  std::filesystem::path directory;              ///< campaign directory or run directory
  std::vector<std::string> figure_bodies;       ///< --bodies; empty = the script's default
  std::optional<double> saturation_limit;       ///< --saturation-limit
  std::optional<std::filesystem::path> script;  ///< report.py; default: found beside the source tree
};

/// Locates scripts/report.py: the option, else $BREAKUP_SOURCE_DIR/scripts, else upwards from the executable.
std::filesystem::path find_report_script(const std::optional<std::filesystem::path>& option);

/// Runs `/usr/bin/python3 report.py DIR [--bodies a,b] [--saturation-limit X]`; returns its exit code.
int run_report_script(const ReportScript& options);

}  // namespace breakup::campaign
