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
inline constexpr int kExitRunFailed = 1;    ///< a run ended with a failure status
inline constexpr int kExitBadInput = 2;     ///< bad input or usage: nothing was written
inline constexpr int kExitOutOfMemory = 3;  ///< an allocation failed
/// The system refused a file operation (read-only or full file system, no permission, a path below a regular
/// file): the message names the path and the reason.
inline constexpr int kExitStorage = 4;
inline constexpr int kExitInternal = 70;  ///< an unexpected exception (a bug): its message is printed
/// An interrupted campaign command (SIGINT/SIGTERM): the directory is resumable.
inline constexpr int kExitInterrupted = 130;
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

/// `value` in its shortest round-trip form (0.05, not 0.050000000000000003): --help defaults and messages.
std::string shown(double value);

/// "PATH: what failed: reason" of a file-system error (libstdc++'s what() without its prefix).
std::string filesystem_message(const std::filesystem::filesystem_error& error);

/// Refuses a path that cannot be created or written: the nearest existing folder at or above it is not a
/// directory (a path below a regular file) or not writable (read-only, no permission). UsageError naming the
/// path and the reason.
void check_writable_destination(const std::filesystem::path& target);

/// Refuses an existing, non-empty output directory unless `force` (UsageError), and one that cannot be
/// created or written (below a regular file, read-only, no permission): UsageError naming the path and the
/// reason, before anything runs.
void check_output_directory(const std::filesystem::path& directory, bool force);

/// The same rule for an output file (CSV, VTK): its folder must be writable, and an existing file is
/// overwritten only with `force` (UsageError naming the file otherwise).
void check_output_file(const std::filesystem::path& file, bool force);

// The subcommands: command_<name>.cpp each, except the eight on a campaign directory (plan, campaign, resume,
// status, merge, export, rerun, extend), which share command_campaign.cpp.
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
