#pragma once
// Shared by the campaign suites that drive `breakup` end to end: a small campaign of the 20 s point-mass
// case, running the executable, comparing two stores with h5diff, and the report page's rows of a store.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/support/support.hpp"

namespace breakup::test {

namespace fs = std::filesystem;

/// A campaign file of `runs` runs of the 20 s point-mass case, in a fresh folder.
inline fs::path write_campaign(const std::string& tag, int runs, const std::string& design = "monte_carlo") {
  const fs::path folder = fresh_temp_dir(tag);
  const std::string text = "case = \"" + (source_dir() / "configs/examples/point_mass_short.toml").string() +
                           "\"\nruns = " + std::to_string(runs) + "\nseed = 987654321\ndesign = \"" + design +
                           "\"\n" + R"(
[[parameter]]
name = "entry_altitude"
target = "initial.altitude_km"
distribution = { normal = { mean = 129.0, sigma = 2.0 } }

[[parameter]]
name = "initial_attitude"
target = "initial.attitude.quaternion_wxyz"
distribution = "haar_quaternion"

[[parameter]]
name = "initial_rotation_rate"
target = "initial.angular_velocity_deg_s"
distribution = { multivariate_normal = { mean = [0.0, 10.0, 0.0], covariance = [[9, 0, 0], [0, 9, 0], [0, 0, 9]] } }

[[parameter]]
name = "density_factor"
target = "environment.density_factor"
distribution = { uniform = { low = 0.8, high = 1.2 } }
)";
  return write_file(folder / "campaign.toml", text);
}

/// The `breakup` executable: BREAKUP_BINARY when CTest sets it, else the build tree's campaign/breakup beside
/// tests/campaign/ (cmake/BreakupTargets.cmake passes its two ENVIRONMENT entries as one list, which CTest
/// splits so that only the first arrives).
inline fs::path campaign_breakup_binary() {
  if (std::getenv("BREAKUP_BINARY") != nullptr) return breakup_binary();
  return fs::read_symlink("/proc/self/exe").parent_path().parent_path().parent_path() / "campaign/breakup";
}

struct Result {
  int code = 0;
  std::string output;
};

inline Result breakup(const std::string& arguments, const std::string& environment = "") {
  Result result;
  result.code =
      run_command(environment + " " + campaign_breakup_binary().string() + " " + arguments, result.output);
  return result;
}

/// h5diff of two stores (or of `objects` in them); empty when equal.
inline std::string store_difference(const fs::path& a, const fs::path& b, const std::string& objects = "") {
  std::string output;
  const int code = run_command(
      "h5diff --exclude-path /runs/wall_s " + a.string() + " " + b.string() + " " + objects, output);
  return code == 0 ? std::string() : "h5diff exit " + std::to_string(code) + ":\n" + output;
}

/// What scripts/report.py's `function(f['runs'], summary, *extra)` returns for the store `campaign_h5`,
/// printed into `output` as Python prints its summary rows and then its table rows; false (the error in
/// `output`) when the script failed.
inline bool report_rows(const fs::path& campaign_h5, const std::string& function, const std::string& extra,
                        std::string& output) {
  const fs::path script_dir = source_dir() / "scripts";
  const std::string script = "import sys, h5py; sys.path.insert(0, '" + script_dir.string() +
                             "'); import report\nwith h5py.File('" + campaign_h5.string() +
                             "') as f:\n    summary = []\n    rows = report." + function +
                             "(f['runs'], summary" + extra + ")\n    print(summary)\n    print(rows)\n";
  const fs::path script_file = write_file(campaign_h5.parent_path().parent_path() / "rows.py", script);
  return run_command("/usr/bin/python3 " + script_file.string(), output) == 0;
}

}  // namespace breakup::test
