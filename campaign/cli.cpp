// The `breakup` command line: a table of subcommands, each with its own --help (Boost.program_options).
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "breakup_version.hpp"  // generated at build time: BREAKUP_VERSION
#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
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
    po::store(po::command_line_parser(args).options(options).positional(positional).run(), values);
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

void check_output_directory(const fs::path& directory, bool force) {
  if (fs::exists(directory) && !fs::is_directory(directory)) {
    throw UsageError(directory.string() + ": exists and is not a directory");
  }
  if (fs::exists(directory) && !fs::is_empty(directory) && !force) {
    throw UsageError(directory.string() +
                     ": output directory exists and is not empty; pass --force to overwrite");
  }
}

std::string version() {
  return BREAKUP_VERSION;
}

int main(int argc, char** argv) {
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
  }
}

}  // namespace breakup::campaign
