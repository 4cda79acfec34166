// Issue 23: faults, sizes and stores around the input. Nothing aborts (no `terminate called`, no rc 134),
// nothing is lost, every refusal is one line naming what and why. Each test drives the `breakup` executable.
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "io/run_file.hpp"
#include "tests/campaign/campaign_fixtures.hpp"
#include "tests/support/support.hpp"

namespace breakup {
namespace {

namespace fs = std::filesystem;
using test::breakup;
using test::Result;
using test::write_campaign;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// No abort, no uncaught exception: the process ended through main's return.
void expect_clean_exit(const Result& result) {
  EXPECT_NE(result.code, 134) << result.output;
  EXPECT_EQ(result.output.find("terminate called"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("Aborted"), std::string::npos) << result.output;
}

/// The output has exactly one line starting with "error: ".
std::size_t error_lines(const std::string& output) {
  std::size_t count = 0;
  std::stringstream lines(output);
  for (std::string line; std::getline(lines, line);) count += line.rfind("error: ", 0) == 0 ? 1 : 0;
  return count;
}

// ---- row `--workers -1`: Boost turned "-1" into 2^64 - 1 workers (std::length_error, rc 134).

TEST(Faults, NegativeWorkerCountIsRefusedBeforeAnythingIsWritten) {
  const fs::path campaign = write_campaign("faults_workers", 2);
  const fs::path out = test::fresh_temp_dir("faults_workers_out") / "c";
  Result result = breakup("campaign " + campaign.string() + " -o " + out.string() + " --workers -1");
  EXPECT_EQ(result.code, 2) << result.output;
  expect_clean_exit(result);
  EXPECT_NE(result.output.find("--workers -1: expected a whole number >= 0"), std::string::npos)
      << result.output;
  EXPECT_FALSE(fs::exists(out)) << "a refused option must not leave a directory";
  // Past the bound (1024 local workers) the message names it.
  result = breakup("campaign " + campaign.string() + " -o " + out.string() + " --workers 100000");
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_NE(result.output.find("at most 1024"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(out));
  // Every unsigned option gets the same check (here report's --memory-mb).
  result = breakup("report " + out.string() + " --memory-mb -5");
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_NE(result.output.find("--memory-mb -5: expected a whole number >= 0"), std::string::npos)
      << result.output;
}

// ---- row `status`, `--help`: 0.90869002891950545 runs/s, ETA -1 s, (=0.050000000000000003).

TEST(Faults, HelpShowsDefaultsInShortestForm) {
  const Result result = breakup("campaign --help");
  EXPECT_EQ(result.code, 0) << result.output;
  // FarmSettings::halt_fail_fraction = 0.05 and run_timeout_s = 3600.
  EXPECT_NE(result.output.find("--halt-fail-fraction arg (=0.05)"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("--run-timeout arg (=3600)"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("0.0500000"), std::string::npos) << result.output;
}

TEST(Faults, StatusRoundsTheRateAndNeverShowsANegativeEta) {
  const fs::path campaign = write_campaign("faults_status", 4);
  const fs::path out = test::fresh_temp_dir("faults_status_out") / "c";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + out.string()).code, 0);
  const auto progress = [&](const std::string& state, const std::string& eta) {
    test::write_file(out / "progress.json",
                     "{\n  \"state\": \"" + state +
                         "\",\n  \"total\": 4,\n  \"runs_per_s\": 0.90869002891950545,\n"
                         "  \"eta_s\": " +
                         eta + ",\n  \"driver_pid\": " + std::to_string(::getpid()) +
                         ",\n  \"updated_unix_s\": 0\n}\n");
  };
  // A live driver (this test's pid) whose ETA is not known yet (-1 in progress.json).
  progress("running", "-1");
  Result result = breakup("status " + out.string());
  EXPECT_EQ(result.code, 0) << result.output;
  EXPECT_NE(result.output.find("rate      0.909 runs/s, ETA unknown\n"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("0.90869"), std::string::npos) << result.output;
  EXPECT_EQ(result.output.find("-1"), std::string::npos) << result.output;
  // 125.4 s rounds to 2 min 5 s.
  progress("running", "125.4");
  result = breakup("status " + out.string());
  EXPECT_NE(result.output.find("rate      0.909 runs/s, ETA 2m5s\n"), std::string::npos) << result.output;
  // A finished session has no ETA.
  progress("finished", "0");
  result = breakup("status " + out.string());
  EXPECT_NE(result.output.find("rate      0.909 runs/s (last session)\n"), std::string::npos)
      << result.output;
}

// ---- row `-o` on a read-only mount, below a regular file, under /proc: terminate called ... rc 134.

TEST(Faults, UnwritableOutputPathsAreOneLineNamingThePath) {
  const fs::path root = test::fresh_temp_dir("faults_output");
  const fs::path file = test::write_file(root / "plain_file", "not a directory\n");
  const fs::path case_file = test::source_dir() / "configs/examples/point_mass_short.toml";
  const fs::path campaign = write_campaign("faults_output_campaign", 2);
  const std::string below_file = (file / "sub").string();
  const std::string in_proc = "/proc/breakup_faults_test/out";
  for (const std::string& target : {below_file, in_proc}) {
    for (const std::string& command :
         {"run " + case_file.string() + " -o " + target, "campaign " + campaign.string() + " -o " + target,
          "plan " + campaign.string() + " -o " + target}) {
      const Result result = breakup(command);
      EXPECT_NE(result.code, 0) << command << "\n" << result.output;
      expect_clean_exit(result);
      EXPECT_EQ(error_lines(result.output), 1u) << command << "\n" << result.output;
      EXPECT_NE(result.output.find("error: " + target), std::string::npos) << command << "\n"
                                                                           << result.output;
    }
  }
  // export --csv to a file below a regular file, and under /proc.
  const fs::path planned = root / "planned";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + planned.string()).code, 0);
  for (const std::string& target : {below_file + "/x.csv", in_proc + ".csv"}) {
    const Result result = breakup("export " + planned.string() + " --csv -o " + target);
    EXPECT_NE(result.code, 0) << result.output;
    expect_clean_exit(result);
    EXPECT_EQ(error_lines(result.output), 1u) << result.output;
    EXPECT_NE(result.output.find("error: " + target), std::string::npos) << result.output;
  }
}

// A read-only output directory: mode 0555 for a user; root writes into that, so for root a read-only tmpfs
// mounted over the directory in a private mount namespace (unshare -m), the same refusal with the file
// system's reason.
TEST(Faults, ReadOnlyOutputDirectoryIsRefusedBeforeTheRun) {
  const fs::path root = test::fresh_temp_dir("faults_readonly");
  const fs::path locked = root / "locked";
  fs::create_directories(locked);
  const fs::path case_file = test::source_dir() / "configs/examples/point_mass_short.toml";
  const std::string run = test::campaign_breakup_binary().string() + " run " + case_file.string() + " -o " +
                          (locked / "out").string();
  Result result;
  std::string reason = "Permission denied";
  if (::geteuid() != 0) {
    ::chmod(locked.c_str(), 0555);
    result.code = test::run_command(run, result.output);
    ::chmod(locked.c_str(), 0755);
  } else {
    const std::string mount = "mount -t tmpfs -o ro breakup_ro " + locked.string();
    std::string probe;
    if (test::run_command("unshare -m sh -c '" + mount + "'", probe) != 0)
      GTEST_SKIP() << "as root, a read-only directory needs a private read-only mount, refused here: "
                   << probe;
    result.code = test::run_command("unshare -m sh -c '" + mount + " && exec " + run + "'", result.output);
    reason = "Read-only file system";
  }
  EXPECT_EQ(result.code, 2) << result.output;
  expect_clean_exit(result);
  EXPECT_NE(result.output.find(reason), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(locked / "out"));
}

// ---- row `aero --vtk`, `export --csv`: existing files overwritten silently.

TEST(Faults, ExportAndAeroFilesAreOverwrittenOnlyWithForce) {
  const fs::path root = test::fresh_temp_dir("faults_overwrite");
  const fs::path campaign = write_campaign("faults_overwrite_campaign", 2);
  const fs::path planned = root / "planned";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + planned.string()).code, 0);
  const fs::path csv = test::write_file(root / "table.csv", "keep me\n");
  Result result = breakup("export " + planned.string() + " --csv -o " + csv.string());
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_NE(result.output.find(csv.string() + ": exists; pass --force to overwrite"), std::string::npos)
      << result.output;
  EXPECT_EQ(read_text(csv), "keep me\n");
  result = breakup("export " + planned.string() + " --csv -o " + csv.string() + " --force");
  EXPECT_EQ(result.code, 0) << result.output;
  EXPECT_EQ(read_text(csv).rfind("run_id,status,attempts", 0), 0u) << read_text(csv);

  const std::string sphere = (test::source_dir() / "configs/examples/sphere.toml").string();
  const fs::path vtp = test::write_file(root / "field.vtp", "keep me too\n");
  const std::string aero = "aero " + sphere + " --altitude-km 90 --velocity-m-s 7500 --vtk " + vtp.string();
  result = breakup(aero);
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_NE(result.output.find("--force"), std::string::npos) << result.output;
  EXPECT_EQ(read_text(vtp), "keep me too\n");
  result = breakup(aero + " --force");
  EXPECT_EQ(result.code, 0) << result.output;
  EXPECT_NE(read_text(vtp).find("<VTKFile"), std::string::npos);
}

// ---- row: a truncated or corrupted campaign.h5 under `export --csv`: abort, rc 134.

TEST(Faults, DamagedStoreUnderExportSaysToMerge) {
  const fs::path campaign = write_campaign("faults_store", 4);
  const fs::path planned = test::fresh_temp_dir("faults_store_out") / "c";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + planned.string()).code, 0);
  const fs::path store = planned / "campaign.h5";
  const std::string bytes = read_text(store);
  // Truncated to 60 % (a copy cut short), then bytes of the middle zeroed (a damaged sector).
  for (int damage = 0; damage < 2; ++damage) {
    std::string damaged = bytes;
    if (damage == 0) {
      damaged.resize(bytes.size() * 6 / 10);
    } else {
      for (std::size_t i = bytes.size() / 3; i < bytes.size() * 2 / 3; ++i) damaged[i] = '\0';
    }
    test::write_file(store, damaged);
    const fs::path csv = planned / ("damaged_" + std::to_string(damage) + ".csv");
    const Result result = breakup("export " + planned.string() + " --csv -o " + csv.string());
    EXPECT_EQ(result.code, 2) << "damage " << damage << "\n" << result.output;
    expect_clean_exit(result);
    EXPECT_NE(result.output.find("run `breakup merge " + planned.string() + "`"), std::string::npos)
        << result.output;
    EXPECT_FALSE(fs::exists(csv));
  }
  // The run files are the truth: merge rebuilds the store and export works again.
  ASSERT_EQ(breakup("merge " + planned.string()).code, 0);
  EXPECT_EQ(breakup("export " + planned.string() + " --csv").code, 0);
}

// ---- row `density_factor` sampled from U(-0.5, 1.2): plan accepted, the campaign stopped at the first
// negative draw after running others.

/// A campaign of the point-mass case with one parameter on environment.density_factor (which must be > 0).
fs::path density_campaign(const std::string& tag, const std::string& distribution, int runs) {
  const fs::path folder = test::fresh_temp_dir(tag);
  return test::write_file(
      folder / "campaign.toml",
      "case = \"" + (test::source_dir() / "configs/examples/point_mass_short.toml").string() + "\"\nruns = " +
          std::to_string(runs) + "\nseed = 5\ndesign = \"monte_carlo\"\n\n[[parameter]]\nname = \"f\"\n" +
          "target = \"environment.density_factor\"\ndistribution = " + distribution + "\n");
}

TEST(Faults, SampledValuesOutsideTheKeysRangeAreRefusedAtPlanTime) {
  // Bounded: the uniform's low bound (just above -0.5, as the draws are) is out of density_factor's range.
  fs::path campaign = density_campaign("faults_range_uniform", "{ uniform = { low = -0.5, high = 1.2 } }", 4);
  const fs::path out = test::fresh_temp_dir("faults_range_out") / "c";
  Result result = breakup("plan " + campaign.string() + " -o " + out.string());
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_TRUE(std::regex_search(
      result.output,
      std::regex(campaign.string() +
                 R"(:9:16: parameter\[0\]\.distribution: draws reach -0\.4999+\d* \(the uniform's )"
                 R"(low bound\) for environment\.density_factor, which the case refuses: .*)"
                 R"(point_mass_short\.toml.*environment\.density_factor)")))
      << result.output;
  EXPECT_FALSE(fs::exists(out));
  // Unbounded: N(1, 0.6) over 200 runs draws below 0 (P(z < -1.67) = 4.8 % a run); named with its run.
  campaign = density_campaign("faults_range_normal", "{ normal = { mean = 1.0, sigma = 0.6 } }", 200);
  result = breakup("campaign " + campaign.string() + " -o " + out.string());
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_TRUE(std::regex_search(
      result.output,
      std::regex(R"(parameter\[0\]\.distribution: draws reach -[0-9.e-]+ \(run \d+'s draw\))")))
      << result.output;
  EXPECT_FALSE(fs::exists(out));
  // Inside the range: planned.
  campaign = density_campaign("faults_range_ok", "{ normal = { mean = 1.0, sigma = 0.05 } }", 200);
  result = breakup("plan " + campaign.string() + " -o " + out.string());
  EXPECT_EQ(result.code, 0) << result.output;
}

// ---- row: a run file with a flipped value (T = 1e6 K, altitude = NaN) passed resume; merge did not name it.

/// Sets element `index` of dataset `path` in an existing HDF5 file to `value` (the HDF5 C API directly: the
/// damage is done outside breakup's own writer). With `drop_digest` the file's content_sha256 goes too.
void set_value(const fs::path& file, const std::string& path, std::size_t index, double value,
               bool drop_digest = false) {
  const hid_t handle = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(handle, 0) << file;
  const hid_t dataset = H5Dopen2(handle, path.c_str(), H5P_DEFAULT);
  ASSERT_GE(dataset, 0) << path;
  const hid_t space = H5Dget_space(dataset);
  std::vector<double> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  ASSERT_LT(index, values.size());
  ASSERT_GE(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  values[index] = value;
  ASSERT_GE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  if (drop_digest) {
    ASSERT_GE(H5Adelete(handle, "content_sha256"), 0);
  }
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(handle);
}

// One int32 column of campaign.h5's /runs table (`name`: status, attempts).
std::vector<std::int32_t> runs_column(const fs::path& store, const std::string& name) {
  const hid_t handle = H5Fopen(store.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t dataset = H5Dopen2(handle, ("/runs/" + name).c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(dataset);
  std::vector<std::int32_t> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  H5Dread(dataset, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(handle);
  return values;
}

TEST(Faults, ChangedRunFilesAreFoundByTheirDigestNamedByMergeAndRunAgainByResume) {
  const fs::path campaign = write_campaign("faults_digest", 4);
  const fs::path out = test::fresh_temp_dir("faults_digest_out") / "c";
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + out.string() + " --workers 2").code, 0);
  const auto run_file = [&](int k) { return out / "runs" / ("run_00000" + std::to_string(k) + ".h5"); };
  // Run 1: a temperature of 1e6 K; run 2: an altitude of NaN (both still readable HDF5 of the right shape);
  // run 3: NaN in a file whose digest was removed too (as a file written before digests would be).
  set_value(run_file(1), "/bodies/ball/temperature_K", 5, 1e6);
  set_value(run_file(2), "/bodies/ball/altitude_m", 3, std::nan(""));
  set_value(run_file(3), "/bodies/ball/altitude_m", 3, std::nan(""), true);
  Result result = breakup("merge " + out.string());
  EXPECT_EQ(result.code, 0) << result.output;
  for (int k : {1, 2})
    EXPECT_NE(result.output.find("dropped   " + run_file(k).string() + ": content digest "),
              std::string::npos)
        << k << "\n"
        << result.output;
  EXPECT_NE(result.output.find("dropped   " + run_file(3).string() +
                               ": /bodies/ball: a non-finite value in sample 3 of a completed run"),
            std::string::npos)
      << result.output;
  EXPECT_NE(result.output.find("1 valid run files merged, 3 invalid ones dropped"), std::string::npos)
      << result.output;
  // invalid_file = 13 (docs/campaign.md /runs/status).
  EXPECT_EQ(runs_column(out / "campaign.h5", "status"), (std::vector<std::int32_t>{0, 13, 13, 13}));
  // Status says what the store holds beside what the (unchanged-looking) run files' attributes say.
  result = breakup("status " + out.string());
  EXPECT_EQ(result.code, 0) << result.output;
  EXPECT_NE(result.output.find("store     " + (out / "campaign.h5").string() +
                               " holds 1 completed, 3 invalid_file (of 4 runs)"),
            std::string::npos)
      << result.output;
  // Resume removes them (named), runs them again, and the store is whole.
  result = breakup("resume " + out.string() + " --workers 2");
  EXPECT_EQ(result.code, 0) << result.output;
  for (int k : {1, 2, 3})
    EXPECT_NE(result.output.find("invalid run file removed (the run goes again): " + run_file(k).string()),
              std::string::npos)
        << k << "\n"
        << result.output;
  EXPECT_EQ(runs_column(out / "campaign.h5", "status"), (std::vector<std::int32_t>{0, 0, 0, 0}));
}

// ---- row `extend cs --runs 10` then `rerun cs --runs 9`: "run 9 is not part of the campaign (runs 0..7)".

TEST(Faults, ExtendedRunsCanBeRerun) {
  const fs::path campaign = write_campaign("faults_extend", 3);
  const fs::path out = test::fresh_temp_dir("faults_extend_out") / "c";
  const fs::path again = out.parent_path() / "again";
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + out.string() + " --workers 2").code, 0);
  ASSERT_EQ(breakup("extend " + out.string() + " --runs 5 --workers 2").code, 0);
  const Result result = breakup("rerun " + out.string() + " --runs 4 -o " + again.string() + " --workers 1");
  ASSERT_EQ(result.code, 0) << result.output;
  // Run 4 is a pure function of (seed, 4): the rerun's file says what the extension's says.
  EXPECT_EQ(io::run_file_digest(again / "runs/run_000004.h5"),
            io::run_file_digest(out / "runs/run_000004.h5"));
  // Past the extended N the message names the extended range.
  const Result beyond = breakup("rerun " + out.string() + " --runs 5 -o " + (again.string() + "2"));
  EXPECT_EQ(beyond.code, 2) << beyond.output;
  EXPECT_NE(beyond.output.find("run 5 is not part of the campaign (runs 0..4)"), std::string::npos)
      << beyond.output;
}

// ---- rows `export-vtk` of sphere.toml's run (0 samples written, bodies built only after a trigger) and
// `export-vtk` from another folder (a relative case path stored in run.h5).

TEST(Faults, ExportVtkOfASingleBodyRunFromAnotherFolder) {
  const fs::path folder = test::fresh_temp_dir("faults_vtk");
  fs::copy_file(test::source_dir() / "configs/materials.toml", folder / "materials.toml");
  std::string text = read_text(test::source_dir() / "configs/examples/sphere.toml");
  const std::size_t at = text.find("time_s = 365.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 14, "time_s = 10.0");
  test::write_file(folder / "case.toml", text);
  // The case named relative to the folder the run starts in, as a user types it.
  Result result = breakup("run case.toml -o out", "cd " + folder.string() + " &&");
  ASSERT_EQ(result.code, 0) << result.output;
  result = breakup("export-vtk " + (folder / "out").string(), "cd / &&");
  ASSERT_EQ(result.code, 0) << result.output;
  // 10 s at output.interval_s = 0.5 s: samples at 0, 0.5, ..., 10 s, every one with the sphere.
  EXPECT_NE(result.output.find("samples   21 written, 0 without the frame body skipped"), std::string::npos)
      << result.output;
  const std::string pvd = read_text(folder / "out/vtk_earth/surfaces.pvd");
  std::size_t datasets = 0;
  for (std::size_t p = pvd.find("<DataSet"); p != std::string::npos; p = pvd.find("<DataSet", p + 1))
    ++datasets;
  EXPECT_EQ(datasets, 21u) << pvd;
  EXPECT_TRUE(fs::exists(folder / "out/vtk_earth/surfaces_000020.vtp"));
}

// ---- row: a campaign on a nearly full disk stops without counting attempts and leaves progress.json whole.
// The fault is a file-size limit (prlimit --fsize: no privileges needed) below a run file's size but above
// the driver's files, and a write failure injected at the run file's write.

TEST(Faults, AFullStorageStopsTheCampaignWithoutBurningAttempts) {
  const fs::path campaign = write_campaign("faults_storage", 3);
  const fs::path out = test::fresh_temp_dir("faults_storage_out") / "c";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + out.string()).code, 0);
  // The planned store (3 runs, nothing run) is about 19 kB, a run file of this case about 27 kB.
  const auto limit = static_cast<std::uintmax_t>(fs::file_size(out / "campaign.h5")) + 4096;
  ASSERT_LT(limit, 27000u);
  Result result =
      breakup("resume " + out.string() + " --workers 2", "prlimit --fsize=" + std::to_string(limit) + " ");
  EXPECT_EQ(result.code, 4) << result.output;
  expect_clean_exit(result);
  EXPECT_NE(result.output.find("error: campaign stopped: run "), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("the storage refused a write: File too large"), std::string::npos)
      << result.output;
  EXPECT_NE(result.output.find("no attempt was counted"), std::string::npos) << result.output;
  EXPECT_NE(read_text(out / "progress.json").find("\"state\": \"stopped_storage\""), std::string::npos)
      << read_text(out / "progress.json");
  EXPECT_EQ(read_text(out / "journal").find("end\t"), std::string::npos) << read_text(out / "journal");
  EXPECT_NE(breakup("status " + out.string()).output.find("state     stopped_storage"), std::string::npos);
  // ENOSPC injected at the run file's write (BREAKUP_INJECT_FAULTS=enospc): the same stop.
  result = breakup("resume " + out.string() + " --workers 1", "BREAKUP_INJECT_FAULTS=enospc:1");
  EXPECT_EQ(result.code, 4) << result.output;
  EXPECT_NE(result.output.find("No space left on device"), std::string::npos) << result.output;
  EXPECT_EQ(read_text(out / "journal").find("end\t1\t"), std::string::npos) << read_text(out / "journal");
  // With room again every run completes on its first counted attempt.
  result = breakup("resume " + out.string() + " --workers 2");
  EXPECT_EQ(result.code, 0) << result.output;
  EXPECT_EQ(runs_column(out / "campaign.h5", "attempts"), (std::vector<std::int32_t>{1, 1, 1}));
  EXPECT_EQ(runs_column(out / "campaign.h5", "status"), (std::vector<std::int32_t>{0, 0, 0}));
}

TEST(Faults, AJournalOrProgressWriteThatFailsLeavesTheOldFileWhole) {
  // A store whose merge cannot be written (the limit is below campaign.h5's size): the error is one line and
  // the previous campaign.h5 stays, byte for byte.
  const fs::path campaign = write_campaign("faults_merge_limit", 2);
  const fs::path out = test::fresh_temp_dir("faults_merge_limit_out") / "c";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + out.string()).code, 0);
  const std::string before = read_text(out / "campaign.h5");
  const Result result = breakup("merge " + out.string(), "prlimit --fsize=8192 ");
  EXPECT_EQ(result.code, 4) << result.output;
  expect_clean_exit(result);
  EXPECT_EQ(error_lines(result.output), 1u) << result.output;
  EXPECT_NE(result.output.find("the storage refused a write: File too large"), std::string::npos)
      << result.output;
  EXPECT_EQ(read_text(out / "campaign.h5"), before);
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// ---- row (continued): the storage fills at the campaign's final merge, after every run ended. The merge
// said "H5Dwrite of a row block failed" with no reason and exit 2, progress.json kept "finished", `status`
// said finished over a store holding no run, and `report` on that store failed on a missing body. The fault
// is a file-size limit between the largest run file and the merged store's size; the report's faults are
// limits on the copy it keeps of the store and on the /stats it writes into it.

TEST(Faults, AStorageThatFillsAtTheMergeOrTheReportLeavesTheStoreAndSaysSo) {
  const fs::path campaign = write_campaign("faults_late_storage", 3);
  const fs::path root = test::fresh_temp_dir("faults_late_storage_out");
  // The sizes of this case's files, from the same campaign run without a limit.
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + (root / "reference").string()).code, 0);
  const std::uintmax_t merged_size = fs::file_size(root / "reference/campaign.h5");
  std::uintmax_t largest_run_file = 0;
  for (const auto& entry : fs::directory_iterator(root / "reference/runs"))
    largest_run_file = std::max(largest_run_file, fs::file_size(entry.path()));
  const fs::path out = root / "c";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + out.string()).code, 0);
  const std::uintmax_t planned_size = fs::file_size(out / "campaign.h5");
  const std::uintmax_t limit = (std::max(largest_run_file, planned_size) + merged_size) / 2;
  ASSERT_LT(std::max(largest_run_file, planned_size) + 4096, merged_size) << "no room for the fault";
  const std::string planned = read_text(out / "campaign.h5");

  Result result =
      breakup("resume " + out.string() + " --workers 2", "prlimit --fsize=" + std::to_string(limit) + " ");
  EXPECT_EQ(result.code, 4) << result.output;
  expect_clean_exit(result);
  EXPECT_EQ(error_lines(result.output), 1u) << result.output;
  EXPECT_NE(
      result.output.find(
          "campaign.h5 not rebuilt, the previous one is kept (the storage refused a write: File too large); "
          "3 of 3 runs have ended: free space and run `breakup merge " +
          out.string() + "`"),
      std::string::npos)
      << result.output;
  EXPECT_EQ(read_text(out / "campaign.h5"), planned);
  EXPECT_NE(read_text(out / "progress.json").find("\"state\": \"stopped_storage\""), std::string::npos);
  result = breakup("status " + out.string());
  EXPECT_NE(result.output.find("state     stopped_storage"), std::string::npos) << result.output;
  EXPECT_NE(
      result.output.find("holds 3 missing (of 3 runs); behind the run files: 3 runs with a run file are "
                         "missing from it, run `breakup merge " +
                         out.string() + "`"),
      std::string::npos)
      << result.output;
  // The report refuses a store with no completed run, and says the run files hold more.
  result = breakup("report " + out.string() + " --no-figures");
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_EQ(error_lines(result.output), 1u) << result.output;
  EXPECT_NE(
      result.output.find("campaign.h5 holds no completed run (3 missing of 3 runs): nothing to report; the "
                         "run files hold more: run `breakup merge " +
                         out.string() + "`"),
      std::string::npos)
      << result.output;
  EXPECT_EQ(read_text(out / "campaign.h5"), planned);

  ASSERT_EQ(breakup("merge " + out.string()).code, 0);
  const std::string merged = read_text(out / "campaign.h5");
  // No room for the report's copy of the store: refused before /stats is touched.
  result = breakup("report " + out.string() + " --no-figures",
                   "prlimit --fsize=" + std::to_string(merged.size() / 2) + " ");
  EXPECT_EQ(result.code, 4) << result.output;
  EXPECT_EQ(error_lines(result.output), 1u) << result.output;
  EXPECT_NE(result.output.find("File too large"), std::string::npos) << result.output;
  EXPECT_EQ(read_text(out / "campaign.h5"), merged);
  // Room for the copy, not for what the report writes (its /stats, or a CSV copy of a band, whichever
  // crosses the limit first): the store is put back as it was.
  result = breakup("report " + out.string() + " --no-figures",
                   "prlimit --fsize=" + std::to_string(merged.size() + 2048) + " ");
  EXPECT_EQ(result.code, 4) << result.output;
  EXPECT_EQ(error_lines(result.output), 1u) << result.output;
  EXPECT_NE(result.output.find("File too large"), std::string::npos) << result.output;
  EXPECT_EQ(read_text(out / "campaign.h5"), merged);
  for (const auto& entry : fs::directory_iterator(out)) {
    EXPECT_EQ(entry.path().filename().string().find(".before-report"), std::string::npos) << entry.path();
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
  // With room the statistics are written; report.py on a storage that refuses its figures exits 4 too.
  ASSERT_EQ(breakup("report " + out.string() + " --no-figures").code, 0);
  std::string output;
  const int code =
      test::run_command("prlimit --fsize=1024 /usr/bin/python3 " +
                            (test::source_dir() / "scripts/report.py").string() + " " + out.string(),
                        output);
  EXPECT_EQ(code, 4) << output;
  EXPECT_NE(output.find("the storage refused a write: File too large"), std::string::npos) << output;
}

// ---- row: five `campaign` commands at once on one new directory: "exists ... not a campaign directory", one
// HDF5 abort.

TEST(Faults, ConcurrentCampaignsOnOneNewDirectoryLeaveOneDriver) {
  const fs::path campaign = write_campaign("faults_concurrent", 4);
  const fs::path root = test::fresh_temp_dir("faults_concurrent_out");
  const fs::path out = root / "c";
  // Every run sleeps 250 ms first (BREAKUP_INJECT_FAULTS slow): the first driver is still running when the
  // others start.
  std::string command = "export BREAKUP_INJECT_FAULTS=slow:0,slow:1,slow:2,slow:3; ";
  for (int i = 0; i < 5; ++i)
    command += "( " + test::campaign_breakup_binary().string() + " campaign " + campaign.string() + " -o " +
               out.string() + " --workers 1 > " + (root / ("log" + std::to_string(i))).string() +
               " 2>&1; echo $? > " + (root / ("rc" + std::to_string(i))).string() + " ) & ";
  command += "wait";
  std::string ignored;
  ASSERT_EQ(test::run_command(command, ignored), 0) << ignored;
  int winners = 0;
  for (int i = 0; i < 5; ++i) {
    const std::string log = read_text(root / ("log" + std::to_string(i)));
    const int code = std::stoi(read_text(root / ("rc" + std::to_string(i))));
    EXPECT_TRUE(code == 0 || code == 2) << code << "\n" << log;
    if (code == 0) ++winners;
    if (code == 2) {
      EXPECT_NE(log.find("another breakup driver holds this directory"), std::string::npos) << log;
    }
    EXPECT_EQ(log.find("not a campaign directory"), std::string::npos) << log;
    EXPECT_EQ(log.find("H5"), std::string::npos) << log;
  }
  EXPECT_GE(winners, 1);
  EXPECT_EQ(runs_column(out / "campaign.h5", "status"), (std::vector<std::int32_t>{0, 0, 0, 0}));
}

// ---- row `merge all cs cs2` with a shard of another campaign: rc 2, but all/ held copied run files; after a
// merge `status` said "planned".

TEST(Faults, MergeChecksEveryShardBeforeWritingAndStatusSaysWhatItHolds) {
  const fs::path campaign = write_campaign("faults_merge_a", 4);
  const fs::path other = write_campaign("faults_merge_b", 3);
  const fs::path root = test::fresh_temp_dir("faults_merge_out");
  ASSERT_EQ(
      breakup("campaign " + campaign.string() + " -o " + (root / "s0").string() + " --shard 0/2 --workers 2")
          .code,
      0);
  ASSERT_EQ(
      breakup("campaign " + campaign.string() + " -o " + (root / "s1").string() + " --shard 1/2 --workers 2")
          .code,
      0);
  ASSERT_EQ(breakup("campaign " + other.string() + " -o " + (root / "x").string() + " --workers 2").code, 0);
  Result result = breakup("merge " + (root / "all").string() + " " + (root / "s0").string() + " " +
                          (root / "x").string());
  EXPECT_EQ(result.code, 2) << result.output;
  EXPECT_NE(result.output.find((root / "x").string() + ": a shard of another campaign than " +
                               (root / "s0").string()),
            std::string::npos)
      << result.output;
  EXPECT_FALSE(fs::exists(root / "all")) << "a refused merge writes nothing";
  result = breakup("merge " + (root / "all").string() + " " + (root / "s0").string() + " " +
                   (root / "s1").string());
  ASSERT_EQ(result.code, 0) << result.output;
  EXPECT_NE(result.output.find("4 valid run files merged"), std::string::npos) << result.output;
  result = breakup("status " + (root / "all").string());
  EXPECT_NE(result.output.find("state     merged: every run has a valid run file (no driver ran here)"),
            std::string::npos)
      << result.output;
}

}  // namespace
}  // namespace breakup
