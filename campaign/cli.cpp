// The `breakup` command line: a table of subcommands, each with its own --help (Boost.program_options).
#include <linux/magic.h>
#include <signal.h>
#include <sys/statfs.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <new>
#include <string>
#include <typeinfo>
#include <vector>

#include "breakup_version.hpp"  // generated at build time: BREAKUP_VERSION
#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/farm.hpp"
#include "io/hdf5.hpp"
#include "io/io.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

struct Subcommand {
  std::string summary;
  std::function<int(const std::vector<std::string>&)> handler;
};

const std::map<std::string, Subcommand>& subcommands() {
  static const std::map<std::string, Subcommand> table{
      {"run", {"one deterministic run of a case -> DIR/run.h5", command_run}},
      {"export-vtk",
       {"a run's body surfaces over time as a ParaView time series (.vtp + .pvd)", command_export_vtk}},
      {"inspect", {"mass properties, bounding boxes and mesh repairs of a case", command_inspect}},
      {"aero", {"aerothermodynamics of a case's body at one condition or over a sweep", command_aero}},
      {"plan", {"sample a campaign's inputs into DIR without running anything", command_plan}},
      {"campaign", {"run a Monte Carlo campaign (or a planned DIR) on worker processes", command_campaign}},
      {"resume", {"continue an interrupted campaign directory", command_resume}},
      {"status", {"done / failed / running and ETA of a campaign directory", command_status}},
      {"merge", {"rebuild DIR/campaign.h5 from the run files (and gather shard directories)", command_merge}},
      {"export", {"write a campaign's inputs and per-run scalars as CSV", command_export}},
      {"rerun", {"reproduce chosen runs of a campaign in a new directory", command_rerun}},
      {"extend", {"add runs N..M-1 to a Monte Carlo campaign", command_extend}},
      {"worker", {"(internal) one run of a campaign, started by the driver", command_worker}},
      {"report", {"campaign statistics (/stats, CSV) and the HTML report of DIR", command_report}},
      {"compare", {"which of two campaigns explains measured data better", command_compare}},
  };
  return table;
}

void print_usage(std::ostream& out) {
  out << "usage: breakup <subcommand> [options]   (breakup <subcommand> --help)\n\nsubcommands:\n";
  for (const auto& [name, subcommand] : subcommands()) {
    out << "  " << name << std::string(name.size() < 12 ? 12 - name.size() : 1, ' ') << subcommand.summary
        << "\n";
  }
}

}  // namespace

bool parse_options(const std::string& name, const std::string& usage, po::options_description& options,
                   const po::positional_options_description& positional, const std::vector<std::string>& args,
                   po::variables_map& values) {
  options.add_options()("help,h", "show this help");
  try {
    const po::parsed_options parsed =
        po::command_line_parser(args).options(options).positional(positional).run();
    // Boost's lexical_cast turns "-1" into 2^64 - 1 for an unsigned option: a count given with a sign is
    // refused here, before it can size anything.
    for (const po::option& option : parsed.options) {
      const po::option_description* description = options.find_nothrow(option.string_key, false);
      if (description == nullptr) continue;
      const auto* typed = dynamic_cast<const po::typed_value_base*>(description->semantic().get());
      if (typed == nullptr) continue;
      const std::type_info& type = typed->value_type();
      if (type != typeid(unsigned) && type != typeid(unsigned long) && type != typeid(unsigned long long))
        continue;
      for (const std::string& token : option.value)
        if (token.find_first_not_of("0123456789") != std::string::npos || token.empty())
          throw UsageError("breakup " + name + ": --" + option.string_key + " " + token +
                           ": expected a whole number >= 0 (see breakup " + name + " --help)");
    }
    po::store(parsed, values);
    if (values.count("help")) {
      std::cout << "usage: breakup " << name << " " << usage << "\n\n" << options << "\n";
      return false;
    }
    po::notify(values);
  } catch (const po::error& error) {
    throw UsageError("breakup " + name + ": " + error.what() + " (see breakup " + name + " --help)");
  }
  return true;
}

namespace {

/// The nearest existing folder at or above `target`, checked: a directory, not on a kernel file system
/// (/proc, /sys), writable by this process. `named` is what the message calls the output.
void check_destination(const fs::path& target, const fs::path& named) {
  fs::path probe = fs::absolute(target).lexically_normal();
  if (!probe.has_filename()) probe = probe.parent_path();
  std::error_code error;
  while (!fs::exists(probe, error) && probe.has_relative_path()) probe = probe.parent_path();
  const std::string prefix = named.string() + ": cannot be written: ";
  if (!fs::is_directory(probe, error))
    throw UsageError(prefix + probe.string() + " is not a directory; choose another output path");
  struct statfs system {};
  if (::statfs(probe.c_str(), &system) == 0 &&
      (system.f_type == PROC_SUPER_MAGIC || system.f_type == SYSFS_MAGIC))
    throw UsageError(prefix + probe.string() +
                     " is on a kernel file system (/proc, /sys), not storage; choose another output path");
  if (::access(probe.c_str(), W_OK | X_OK) != 0)
    throw UsageError(prefix + probe.string() + ": " + std::strerror(errno) + "; choose another output path");
}

}  // namespace

void check_writable_destination(const fs::path& target) {
  check_destination(target, target);
}

void check_output_file(const fs::path& file, bool force) {
  const fs::path absolute = fs::absolute(file).lexically_normal();
  check_destination(absolute.parent_path(), file);
  if (!fs::is_directory(absolute.parent_path()))
    throw UsageError(file.string() + ": cannot be written: its folder " + absolute.parent_path().string() +
                     " does not exist");
  if (fs::is_directory(absolute)) throw UsageError(file.string() + ": is a directory; name a file");
  if (fs::exists(absolute) && !force) throw UsageError(file.string() + ": exists; pass --force to overwrite");
}

void check_output_directory(const fs::path& directory, bool force) {
  check_writable_destination(directory);
  if (fs::exists(directory) && !fs::is_directory(directory)) {
    throw UsageError(directory.string() + ": exists and is not a directory");
  }
  if (fs::exists(directory) && !fs::is_empty(directory) && !force) {
    throw UsageError(directory.string() +
                     ": output directory exists and is not empty; pass --force to overwrite");
  }
}

std::string shown(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string filesystem_message(const fs::filesystem_error& error) {
  // libstdc++: "filesystem error: cannot create directories: Read-only file system [/x/y]"
  std::string what = error.what();
  const std::string prefix = "filesystem error: ";
  if (what.rfind(prefix, 0) == 0) what.erase(0, prefix.size());
  const std::size_t bracket = what.find(" [");
  if (bracket != std::string::npos) what.erase(bracket);
  std::string path = error.path1().string();
  if (path.empty()) path = "(no path)";
  return path + ": " + what;
}

std::string version() {
  return BREAKUP_VERSION;
}

int main(int argc, char** argv) {
  // A file-size limit (RLIMIT_FSIZE) then fails the write with EFBIG, which is reported, instead of killing
  // the process with SIGXFSZ. Inherited by the workers.
  ::signal(SIGXFSZ, SIG_IGN);
  if (argc < 2) {
    print_usage(std::cerr);
    return kExitBadInput;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_usage(std::cout);
    return kExitOk;
  }
  if (name == "--version") {
    std::cout << "breakup " << version() << "\n";
    return kExitOk;
  }
  const auto found = subcommands().find(name);
  if (found == subcommands().end()) {
    std::cerr << "breakup: unknown subcommand '" << name << "'\n";
    print_usage(std::cerr);
    return kExitBadInput;
  }
  try {
    return found->second.handler(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const io::InputError& error) {
    std::cerr << "error: " << error.what() << "\n";
    return kExitBadInput;
  } catch (const UsageError& error) {
    std::cerr << "error: " << error.what() << "\n";
    return kExitBadInput;
  } catch (const FarmError& error) {
    std::cerr << "error: " << error.what() << "\n";
    return kExitBadInput;
  } catch (const fs::filesystem_error& error) {
    // A directory that cannot be created or written (read-only, below a regular file, /proc, a full
    // disk): one line naming the path and the reason.
    std::cerr << "error: " << filesystem_message(error) << "\n";
    return kExitStorage;
  } catch (const io::H5Error& error) {
    // A refused write is one line (the library's stack repeats the reason a dozen times); bad input in full.
    const std::string storage = io::storage_reason(error.what());
    if (!storage.empty()) {
      std::cerr << "error: " << error.file << ": the storage refused a write: " << storage << "\n";
      return kExitStorage;
    }
    std::cerr << "error: " << error.what() << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: breakup " << name << ": out of memory\n";
    return kExitOutOfMemory;
  } catch (const std::exception& error) {
    std::cerr << "error: breakup " << name << ": " << error.what() << "\n";
    return kExitInternal;
  }
}

}  // namespace breakup::campaign
