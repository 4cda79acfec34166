#pragma once
// Shared pieces of the subcommands: option parsing with --help, exit codes, usage errors, output directories.
#include <boost/program_options.hpp>

#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace breakup::campaign {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;  ///< a run ended with a failure status
inline constexpr int kExitBadInput = 2;   ///< bad input or usage: nothing was written
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;

/// Bad command-line usage: printed like bad input, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Parses `args` of subcommand `name` against `options` (adds --help). Returns false after printing the help.
/// Throws UsageError naming the subcommand on unknown or malformed options.
bool parse_options(const std::string& name, const std::string& usage,
                   boost::program_options::options_description& options,
                   const boost::program_options::positional_options_description& positional,
                   const std::vector<std::string>& args, boost::program_options::variables_map& values);

/// Refuses an existing, non-empty output directory unless `force` (UsageError).
void check_output_directory(const std::filesystem::path& directory, bool force);

// The subcommands (one file each).
int command_run(const std::vector<std::string>& args);
int command_export_vtk(const std::vector<std::string>& args);
int command_inspect(const std::vector<std::string>& args);
int command_aero(const std::vector<std::string>& args);
int command_plan(const std::vector<std::string>& args);
int command_campaign(const std::vector<std::string>& args);
int command_resume(const std::vector<std::string>& args);
int command_status(const std::vector<std::string>& args);
int command_merge(const std::vector<std::string>& args);
int command_export(const std::vector<std::string>& args);
int command_rerun(const std::vector<std::string>& args);
int command_extend(const std::vector<std::string>& args);
int command_worker(const std::vector<std::string>& args);
int command_report(const std::vector<std::string>& args);
int command_compare(const std::vector<std::string>& args);

}  // namespace breakup::campaign
