// The `breakup` command as a user meets it: exit codes, messages naming file:line:key, nothing written on bad
// input.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

#include "tests/support/support.hpp"

namespace breakup::test {
namespace {

namespace fs = std::filesystem;

std::string breakup() {
  return breakup_binary().string();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The sphere example with a few lines replaced, written next to the real one so materials.toml is found.
fs::path sphere_variant(const std::string& tag, const std::string& from, const std::string& to) {
  std::string text = read_text(source_dir() / "configs/examples/sphere.toml");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const fs::path dir = fresh_temp_dir(tag);
  fs::copy_file(source_dir() / "configs/materials.toml", dir / "materials.toml");
  return write_file(dir / "case.toml", text);
}

TEST(Cli, HelpListsTheSubcommandsAndEachHasItsOwnHelp) {
  std::string output;
  ASSERT_EQ(run_command(breakup() + " --help", output), 0);
  for (const char* name : {"run", "inspect", "aero"}) {
    EXPECT_NE(output.find(name), std::string::npos) << name;
    std::string sub;
    EXPECT_EQ(run_command(breakup() + " " + name + " --help", sub), 0) << name;
    EXPECT_NE(sub.find("usage: breakup " + std::string(name)), std::string::npos) << sub;
  }
  EXPECT_EQ(run_command(breakup() + " frobnicate", output), 2);
}

TEST(Cli, RunWritesRunFileAndRefusesToOverwriteWithoutForce) {
  // A short flight (10 s) of the example sphere: the run completes and writes DIR/run.h5.
  const fs::path case_file = sphere_variant("short", "time_s = 365.0", "time_s = 10.0");
  const fs::path out = fresh_temp_dir("run_out") / "result";
  std::string output;
  ASSERT_EQ(run_command(breakup() + " run " + case_file.string() + " -o " + out.string(), output), 0)
      << output;
  EXPECT_TRUE(fs::exists(out / "run.h5"));
  EXPECT_NE(output.find("time limit"), std::string::npos) << output;
  // One body: the interpenetration monitor finds nothing; the limit is the default 4 x skin_m
  // (docs/config.md).
  EXPECT_NE(output.find("inside    deepest interpenetration 0 m (limit 0.002 m): no body inside another"),
            std::string::npos)
      << output;
  const auto written = fs::last_write_time(out / "run.h5");
  // Existing results are never overwritten without --force (exit 2, file untouched).
  EXPECT_EQ(run_command(breakup() + " run " + case_file.string() + " -o " + out.string(), output), 2);
  EXPECT_NE(output.find("--force"), std::string::npos) << output;
  EXPECT_EQ(fs::last_write_time(out / "run.h5"), written);
  EXPECT_EQ(
      run_command(breakup() + " run " + case_file.string() + " -o " + out.string() + " --force", output), 0);
}

struct BadCase {
  const char* tag;
  const char* from;
  const char* to;
  const char* expected;  ///< regex the message must match: file:line and the key
};

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, ExitsTwoNamesFileLineKeyAndWritesNothing) {
  const BadCase& bad = GetParam();
  const fs::path case_file = sphere_variant(bad.tag, bad.from, bad.to);
  const fs::path out = fresh_temp_dir(std::string("bad_") + bad.tag) / "result";
  std::string output;
  EXPECT_EQ(run_command(breakup() + " run " + case_file.string() + " -o " + out.string(), output), 2)
      << output;
  EXPECT_TRUE(std::regex_search(output, std::regex(bad.expected))) << output;
  EXPECT_FALSE(fs::exists(out)) << "bad input must not create the output directory";
}

// Each case edits one line of configs/examples/sphere.toml (issue 2 §11).
INSTANTIATE_TEST_SUITE_P(
    Issue2Section11, CliBadInput,
    ::testing::Values(
        BadCase{"malformed", "name = \"sphere\"", "name = \"sphere", R"(case\.toml:\d+:\d+)"},
        BadCase{"unknown_key", "rtol = 1e-8", "rtool = 1e-8",
                R"(case\.toml:\d+:\d+: engine\.rtool: unknown key)"},
        BadCase{"negative_density", "material = \"aluminium\" ",
                "material = \"aluminium\"\ndensity_kg_m3 = -5.0",
                R"(case\.toml:\d+:\d+: component\[0\]\.density_kg_m3)"},
        BadCase{"missing_mesh", "shape = { type = \"sphere\", radius_m = 1.0, subdivisions = 4 }",
                "mesh = \"no_such_file.stl\"",
                R"(case\.toml:\d+:\d+: component\[0\]\.mesh: .*no_such_file\.stl)"},
        BadCase{"start_below_end", "altitude_km = 63.0", "altitude_km = 130.0",
                R"(case\.toml:\d+:\d+: initial\.altitude_km)"},
        BadCase{"impossible_tolerance", "rtol = 1e-8", "rtol = -1.0", R"(case\.toml:\d+:\d+: engine\.rtol)"}),
    [](const auto& test_info) { return std::string(test_info.param.tag); });

TEST(Cli, InspectJsonReportsExactMassProperties) {
  // A box of 2 x 1 x 0.5 m at 1000 kg/m^3: m = 1000 kg, Ixx = m (1^2 + 0.5^2)/12 (solid cuboid).
  const fs::path case_file =
      sphere_variant("inspect_box", "shape = { type = \"sphere\", radius_m = 1.0, subdivisions = 4 }",
                     "shape = { type = \"box\", size_m = [2.0, 1.0, 0.5] }\ndensity_kg_m3 = 1000.0");
  std::string output;
  ASSERT_EQ(run_command(breakup() + " inspect " + case_file.string() + " --json", output), 0) << output;
  EXPECT_NE(output.find("\"mass_kg\":1000"), std::string::npos) << output;
  EXPECT_NE(output.find("\"triangles\":12"), std::string::npos) << output;
  std::smatch match;
  ASSERT_TRUE(std::regex_search(output, match, std::regex(R"("inertia_kg_m2":\[\[([-0-9.e+]+),)"))) << output;
  EXPECT_NEAR(std::stod(match[1]), 1000.0 * (1.0 + 0.25) / 12.0, 1e-9);
}

TEST(Cli, AeroJsonHasExactlyTheDocumentedKeysAndTheNewtonianSphereDrag) {
  // Continuum (70 km, 1 m sphere: Kn ~ 5e-4) Modified Newtonian sphere: Cd = Cp_max/2 = 0.9197 at M ~ 25
  // (physics.md §2.3), on the visible frontal area; the 4-subdivision icosphere is within 1e-3.
  std::string output;
  const std::string case_file = (source_dir() / "configs/examples/sphere.toml").string();
  ASSERT_EQ(
      run_command(breakup() + " aero " + case_file + " --altitude-km 70 --velocity-m-s 7500 --json", output),
      0)
      << output;
  for (const char* key : {"mach", "knudsen", "regime", "mean_free_path_m", "viscosity_Pa_s", "force_B_N",
                          "moment_B_Nm", "cd", "reference_area_m2", "stagnation_heat_flux_W_m2",
                          "max_panel_pressure_Pa", "max_panel_shear_Pa", "max_panel_heat_flux_W_m2"}) {
    EXPECT_NE(output.find("\"" + std::string(key) + "\":"), std::string::npos) << key;
  }
  EXPECT_EQ(std::count(output.begin(), output.end(), ':'), 13) << output;
  std::smatch match;
  // The gas it used (issue 25): USSA-76's 70 km Sutherland viscosity 1.4377e-5 Pa s (physics.md §1.6), and
  // the default VHS mixture mean free path, 0.7613 x the standard's hard-sphere 9.81e-4 m (physics.md §1.3):
  // (5 - 2w)(7 - 2w)/24 (sigma/d)^2 with the sea-level w = 0.74694 and d = 3.75181e-10 m (§1.5).
  ASSERT_TRUE(std::regex_search(output, match, std::regex(R"("viscosity_Pa_s":([-0-9.e+]+))"))) << output;
  EXPECT_NEAR(std::stod(match[1]) / 1.4377e-5, 1.0, 5e-5);
  ASSERT_TRUE(std::regex_search(output, match, std::regex(R"("mean_free_path_m":([-0-9.e+]+))"))) << output;
  EXPECT_NEAR(std::stod(match[1]) / (0.7613 * 9.81e-4), 1.0, 1e-3);
  ASSERT_TRUE(std::regex_search(output, match, std::regex(R"("cd":([-0-9.e+]+))"))) << output;
  EXPECT_NEAR(std::stod(match[1]), 0.9197, 1e-3);
  EXPECT_NE(output.find("\"regime\":\"continuum\""), std::string::npos) << output;
}

TEST(Cli, AeroSweepWritesOneRowPerConditionAndVtkWritesTheField) {
  const fs::path dir = fresh_temp_dir("sweep");
  const fs::path sweep = write_file(
      dir / "conditions.csv", "altitude_km,velocity_m_s,alpha_deg\n70,7500,0\n90,7500,10\n120,7600,0\n");
  const fs::path table = dir / "table.csv";
  std::string output;
  const std::string case_file = (source_dir() / "configs/examples/sphere.toml").string();
  ASSERT_EQ(
      run_command(breakup() + " aero " + case_file + " --sweep " + sweep.string() + " -o " + table.string(),
                  output),
      0)
      << output;
  const std::string text = read_text(table);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4) << text;  // header + 3 rows
  const fs::path vtp = dir / "field.vtp";
  ASSERT_EQ(run_command(breakup() + " aero " + case_file + " --altitude-km 70 --velocity-m-s 7500 --vtk " +
                            vtp.string(),
                        output),
            0)
      << output;
  const std::string field = read_text(vtp);
  EXPECT_NE(field.find("NumberOfPolys=\"5120\""), std::string::npos);
  EXPECT_NE(field.find("Name=\"heat_flux_W_m2\""), std::string::npos);
  // A bad sweep row is an error naming the file, line and column key.
  const fs::path bad = write_file(dir / "bad.csv", "altitude_km,velocity_m_s\n70,7500\n80,fast\n");
  EXPECT_EQ(run_command(breakup() + " aero " + case_file + " --sweep " + bad.string(), output), 2);
  EXPECT_TRUE(std::regex_search(output, std::regex(R"(bad\.csv:3:\d+: velocity_m_s)"))) << output;
}

std::size_t count_run_files(const fs::path& directory) {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(directory / "runs"))
    count += entry.path().filename().string().rfind("run_", 0) == 0 ? 1 : 0;
  return count;
}

// Statistics do not depend on interruptions (reference/campaign.md §c T6 "statistics identical to the
// uninterrupted run"): a point-mass campaign whose driver is SIGKILLed once a run file exists, then resumed,
// gives /stats and CSV files identical to the uninterrupted one-worker campaign's.
TEST(Cli, StatisticsIdenticalAfterKilledDriverAndResume) {
  const fs::path root = fresh_temp_dir("report_resume");
  const fs::path campaign = write_file(
      root / "campaign.toml",
      "case = \"" + (source_dir() / "configs/examples/point_mass_short.toml").string() + "\"\n" + R"(runs = 12
seed = 4243
design = "monte_carlo"

[[parameter]]
name = "entry_altitude"
target = "initial.altitude_km"
distribution = { normal = { mean = 129.0, sigma = 2.0 } }

[[parameter]]
name = "density_factor"
target = "environment.density_factor"
distribution = { uniform = { low = 0.8, high = 1.2 } }

[statistics]
time_grid_s = { start = 0.0, stop = 20.0, step = 0.5 }
altitude_grid_km = { start = 134.0, stop = 120.0, step = -0.5 }
time_bins_s = [0.0, 5.0, 10.0, 15.0, 20.0]
)");
  std::string output;
  const fs::path reference = root / "reference", resumed = root / "resumed";
  ASSERT_EQ(
      run_command(breakup() + " campaign " + campaign.string() + " -o " + reference.string() + " --workers 1",
                  output),
      0)
      << output;
  ASSERT_EQ(run_command(breakup() + " plan " + campaign.string() + " -o " + resumed.string(), output), 0)
      << output;
  // Every run sleeps 250 ms first (BREAKUP_INJECT_FAULTS slow, results unchanged) and the driver is killed as
  // soon as the first run file appears: runs are in flight whatever the machine's speed.
  std::string slow_runs;
  for (int run = 0; run < 12; ++run) slow_runs += (run == 0 ? "slow:" : ",slow:") + std::to_string(run);
  const std::string binary = breakup();
  const std::string log = (root / "killed.log").string();
  const pid_t driver = ::fork();
  if (driver == 0) {
    ::setenv("BREAKUP_INJECT_FAULTS", slow_runs.c_str(), 1);
    const std::string directory = resumed.string();
    std::vector<char*> argv{
        const_cast<char*>(binary.c_str()), const_cast<char*>("resume"), const_cast<char*>(directory.c_str()),
        const_cast<char*>("--workers"),    const_cast<char*>("2"),      nullptr};
    std::freopen(log.c_str(), "w", stdout);
    ::dup2(::fileno(stdout), STDERR_FILENO);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (count_run_files(resumed) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(driver, SIGKILL);
  int status = 0;
  ::waitpid(driver, &status, 0);
  ASSERT_LT(count_run_files(resumed), 12u) << "the kill came too late to interrupt anything";
  ASSERT_EQ(run_command(breakup() + " resume " + resumed.string() + " --workers 2", output), 0) << output;
  for (const fs::path& directory : {reference, resumed}) {
    ASSERT_EQ(run_command(breakup() + " report " + directory.string() + " --no-figures", output), 0)
        << output;
  }
  EXPECT_EQ(run_command("h5diff " + (reference / "campaign.h5").string() + " " +
                            (resumed / "campaign.h5").string() + " /stats /stats",
                        output),
            0)
      << output;
  for (const auto& entry : fs::directory_iterator(reference / "report/csv")) {
    EXPECT_EQ(read_text(entry.path()), read_text(resumed / "report/csv" / entry.path().filename()))
        << entry.path().filename();
  }
  // the bands are not empty: all 12 runs are live at t = 10 s
  EXPECT_NE(read_text(reference / "report/csv/bands_time_ball.csv").find("\n10,12,"), std::string::npos);
}

}  // namespace
}  // namespace breakup::test
