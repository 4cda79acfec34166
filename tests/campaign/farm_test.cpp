// The campaign farm end to end with real processes, signals and files (issue 5 §6, reference/campaign.md §c
// T6, T7): worker counts, kill -9 of the driver, injected crash / hang / out of memory / deterministic
// failure, a worker killed mid-write, corrupted run files, changed inputs, bad input, rerun, extend, shards,
// SIGTERM. Equality of two campaign stores is h5diff's (every dataset and attribute) with the provenance
// column /runs/wall_s excluded.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "io/campaign_store.hpp"
#include "io/hdf5.hpp"
#include "tests/campaign/campaign_fixtures.hpp"
#include "tests/support/support.hpp"

namespace breakup {
namespace {

namespace fs = std::filesystem;
using test::breakup;
using test::Result;
using test::store_difference;
using test::write_campaign;

/// A finished reference campaign of `runs` runs with one worker.
fs::path reference_campaign(const fs::path& campaign, const std::string& tag) {
  const fs::path directory = test::fresh_temp_dir(tag) / "out";
  const Result result =
      breakup("campaign " + campaign.string() + " -o " + directory.string() + " --workers 1");
  EXPECT_EQ(result.code, 0) << result.output;
  return directory;
}

std::vector<std::int32_t> read_int32(const fs::path& store, const std::string& group,
                                     const std::string& name) {
  const io::H5File file = io::H5File::open_read(store);
  return file.root().open_group(group).open_dataset(name).read_int32();
}

/// Starts `breakup ARGS` in the background with stdout/stderr to `log`; returns its pid.
pid_t start_breakup(const std::vector<std::string>& arguments, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string binary = test::campaign_breakup_binary().string();
    std::vector<char*> argv{const_cast<char*>(binary.c_str())};
    for (const std::string& argument : arguments) argv.push_back(const_cast<char*>(argument.c_str()));
    argv.push_back(nullptr);
    std::freopen(log.c_str(), "w", stdout);
    ::dup2(::fileno(stdout), STDERR_FILENO);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_exit_code(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::size_t count_run_files(const fs::path& directory) {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(directory / "runs"))
    if (entry.path().filename().string().rfind("run_", 0) == 0) ++count;
  return count;
}

TEST(Farm, WorkerCountsGiveIdenticalStores) {
  const fs::path campaign = write_campaign("farm_workers", 10);
  const fs::path root = test::fresh_temp_dir("farm_workers_out");
  for (int workers : {1, 2, 3}) {
    const Result result =
        breakup("campaign " + campaign.string() + " -o " + (root / std::to_string(workers)).string() +
                " --workers " + std::to_string(workers));
    ASSERT_EQ(result.code, 0) << result.output;
    EXPECT_NE(result.output.find("10 of 10 runs ended, 10 completed, 0 failed"), std::string::npos)
        << result.output;
  }
  EXPECT_EQ(store_difference(root / "1/campaign.h5", root / "2/campaign.h5"), "");
  EXPECT_EQ(store_difference(root / "1/campaign.h5", root / "3/campaign.h5"), "");
  EXPECT_EQ(read_int32(root / "2/campaign.h5", "runs", "attempts"), std::vector<std::int32_t>(10, 1));

  // The schema as an h5py reader sees it (docs/campaign.md).
  std::string output;
  const int code = test::run_command("/usr/bin/python3 " +
                                         (test::source_dir() / "tests/campaign/read_campaign.py").string() +
                                         " " + (root / "2/campaign.h5").string() +
                                         " 10 entry_altitude:1 initial_attitude:4 initial_rotation_rate:3 "
                                         "density_factor:1",
                                     output);
  EXPECT_EQ(code, 0) << output;
  EXPECT_EQ(output, "ok\n");

  // Export: a header and one line per run.
  const Result exported = breakup("export " + (root / "2").string() + " --csv");
  ASSERT_EQ(exported.code, 0) << exported.output;
  std::ifstream csv(root / "2/campaign.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("run_id,status,attempts,entry_altitude,initial_attitude_0,", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 10);

  const Result status = breakup("status " + (root / "3").string());
  EXPECT_NE(status.output.find("10 of 10 have a run file"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("state     finished"), std::string::npos) << status.output;
}

TEST(Farm, KilledDriverResumesToTheSameStore) {
  const fs::path campaign = write_campaign("farm_kill", 12);
  const fs::path reference = reference_campaign(campaign, "farm_kill_reference");
  const fs::path directory = test::fresh_temp_dir("farm_kill_out") / "out";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + directory.string()).code, 0);
  // Every run sleeps 250 ms first, and the driver is killed as soon as a new run file appears (or after 5 s),
  // five times: each kill interrupts runs in flight whatever the machine's speed.
  std::string slow_runs;
  for (int run = 0; run < 12; ++run) slow_runs += (run == 0 ? "slow:" : ",slow:") + std::to_string(run);
  for (int kill = 0; kill < 5; ++kill) {
    const std::size_t before = count_run_files(directory);
    ::setenv("BREAKUP_INJECT_FAULTS", slow_runs.c_str(), 1);  // inherited by the driver's workers
    const pid_t driver =
        start_breakup({"resume", directory.string(), "--workers", "2"}, directory.parent_path() / "log");
    ::unsetenv("BREAKUP_INJECT_FAULTS");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (count_run_files(directory) == before && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(driver, SIGKILL);
    wait_exit_code(driver);
  }
  EXPECT_LT(count_run_files(directory), 12u) << "the kills came too late to interrupt anything";
  const Result resumed = breakup("resume " + directory.string() + " --workers 2");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "");
  for (const auto& entry : fs::directory_iterator(directory / "runs"))
    EXPECT_EQ(entry.path().filename().string().rfind("run_", 0), 0u) << "left over: " << entry.path();
}

TEST(Farm, FailuresAreIsolatedRecordedAndNotReplaced) {
  const fs::path campaign = write_campaign("farm_faults", 8);
  const fs::path directory = test::fresh_temp_dir("farm_faults_out") / "out";
#if defined(__SANITIZE_ADDRESS__)
  // No address-space limit under AddressSanitizer, which reserves terabytes of it (docs/campaign.md).
  const std::string oom, memory_limit;
#else
  const std::string oom = ",oom:5", memory_limit = " --memory-limit-mb 1024";
#endif
  const Result result =
      breakup("campaign " + campaign.string() + " -o " + directory.string() +
                  " --workers 2 --max-attempts 2 --run-timeout 3" + memory_limit,
              "BREAKUP_INJECT_FAULTS=crash:1,hang:2,die_writing:3:1,fail:4,crash:6:1" + oom);
  EXPECT_EQ(result.code, 1) << result.output;  // some runs failed, the campaign completed
  const fs::path store = directory / "campaign.h5";
  const std::vector<std::int32_t> status = read_int32(store, "runs", "status");
  const std::vector<std::int32_t> attempts = read_int32(store, "runs", "attempts");
  // Expected from the injected faults and the status codes of docs/campaign.md: crash -> 10 after 2 attempts,
  // hang
  // -> 11 after 2 attempts, killed mid-write once -> completed on attempt 2, deterministic failure -> 1 after
  // 1 attempt, out of memory -> 12 after 2 attempts, crash once -> completed on attempt 2.
  EXPECT_EQ(status, (std::vector<std::int32_t>{0, 10, 11, 0, 1, oom.empty() ? 0 : 12, 0, 0}));
  EXPECT_EQ(attempts, (std::vector<std::int32_t>{1, 2, 2, 2, 1, oom.empty() ? 1 : 2, 2, 1}));
  const io::H5File file = io::H5File::open_read(store);
  const std::vector<std::string> messages =
      file.root().open_group("runs").open_dataset("message").read_strings();
  EXPECT_NE(messages[1].find("signal 6"), std::string::npos) << messages[1];
  EXPECT_NE(messages[2].find("timeout"), std::string::npos) << messages[2];
  EXPECT_EQ(messages[4], "injected deterministic failure (BREAKUP_INJECT_FAULTS)");
  // No failed run was replaced: no run file beyond N, and only the committed files count.
  EXPECT_FALSE(fs::exists(directory / "runs/run_000008.h5"));
  for (const auto& entry : fs::directory_iterator(directory / "runs"))
    EXPECT_EQ(entry.path().filename().string().rfind("run_", 0), 0u) << "left over: " << entry.path();
  EXPECT_EQ(count_run_files(directory), oom.empty() ? 6u : 5u);  // runs 1, 2 (and 5) have none
  // Resuming a finished campaign runs nothing: exhausted runs stay as they are.
  const Result resumed =
      breakup("resume " + directory.string() + " --max-attempts 2", "BREAKUP_INJECT_FAULTS=crash:0");
  EXPECT_EQ(resumed.code, 1) << resumed.output;
  EXPECT_EQ(read_int32(store, "runs", "attempts"), attempts);
}

TEST(Farm, CorruptedRunFileIsRerunAndEditedCopiesAreRefused) {
  const fs::path campaign = write_campaign("farm_corrupt", 6);
  const fs::path reference = reference_campaign(campaign, "farm_corrupt_reference");
  const fs::path directory = test::fresh_temp_dir("farm_corrupt_copy") / "out";
  fs::copy(reference, directory, fs::copy_options::recursive);
  const fs::path victim = directory / "runs/run_000002.h5";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  const Result resumed = breakup("resume " + directory.string() + " --workers 2");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "");
  EXPECT_NE(io::read_text_file(directory / "journal").find("invalid run file removed"), std::string::npos);

  // The directory's copy of the campaign file edited (not the original: the campaign runs from its copies,
  // docs/campaign.md "Resume semantics"): refused, nothing changed.
  const io::CampaignPaths paths{directory};
  const io::CampaignManifest manifest = io::read_manifest(paths);
  const fs::path copy = io::input_copy(paths, manifest, manifest.campaign_file);
  ASSERT_EQ(copy, directory / "inputs" / campaign.lexically_relative(manifest.source_root));
  std::ofstream(copy, std::ios::app) << "# edited\n";
  const std::string before = io::read_text_file(directory / "campaign.h5");
  const Result refused = breakup("resume " + directory.string());
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find(copy.string() + ": the campaign directory's copy of the campaign file " +
                                campaign.string() + " changed since planning"),
            std::string::npos)
      << refused.output;
  EXPECT_EQ(io::read_text_file(directory / "campaign.h5"), before);
}

TEST(Farm, ChangedMaterialsOrTableOfTheCaseAreReportedAndTheCopiesRun) {
  // The case names a materials file and an atmosphere table (copies in the test's folder): both are hashed
  // into plan.toml and copied into DIR/inputs (issue 5 §4, issue 23). Edited afterwards, they are named by
  // `status`, and resume runs from the copies.
  const fs::path folder = test::fresh_temp_dir("farm_dependencies");
  fs::copy_file(test::source_dir() / "configs/materials.toml", folder / "my_materials.toml");
  fs::copy_file(test::source_dir() / "configs/atmospheres/ussa76_composition.csv", folder / "air.csv");
  std::string case_text = io::read_text_file(test::source_dir() / "configs/examples/point_mass_short.toml");
  case_text.replace(case_text.find("name = \"point_mass_short\"\n"), 0,
                    "materials_file = \"my_materials.toml\"\n");
  case_text.replace(case_text.find("density_factor = 1.0"), 0, "atmosphere = { table = \"air.csv\" }\n");
  test::write_file(folder / "case.toml", case_text);
  std::string campaign_text = io::read_text_file(write_campaign("farm_dependencies_campaign", 2));
  campaign_text.replace(campaign_text.find("case = \""), campaign_text.find('\n') + 1,
                        "case = \"case.toml\"\n");
  const fs::path campaign = test::write_file(folder / "campaign.toml", campaign_text);
  const fs::path directory = folder / "out";
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + directory.string()).code, 0);
  const std::string manifest = io::read_text_file(directory / "plan.toml");
  EXPECT_NE(manifest.find((folder / "my_materials.toml").string()), std::string::npos) << manifest;
  EXPECT_NE(manifest.find((folder / "air.csv").string()), std::string::npos) << manifest;
  // Every input beside the campaign file: the snapshot mirrors the folder.
  for (const char* input : {"air.csv", "my_materials.toml", "case.toml", "campaign.toml"})
    EXPECT_EQ(io::read_text_file(directory / "inputs" / input), io::read_text_file(folder / input)) << input;

  for (const char* input : {"air.csv", "my_materials.toml"}) {
    const std::string original = io::read_text_file(folder / input);
    std::ofstream(folder / input, std::ios::app) << "# edited\n";
    const Result status = breakup("status " + directory.string());
    EXPECT_EQ(status.code, 0) << status.output;
    EXPECT_NE(status.output.find("sources   changed since planning; the campaign runs from its copies in " +
                                 (directory / "inputs").string()),
              std::string::npos)
        << status.output;
    EXPECT_NE(status.output.find("changed   " + (folder / input).string() + " changed (SHA-256 " +
                                 io::sha256_hex(original).substr(0, 12) + "... planned, now " +
                                 io::sha256_hex(original + "# edited\n").substr(0, 12) + "...)"),
              std::string::npos)
        << status.output;
    test::write_file(folder / input, original);
  }
  std::ofstream(folder / "air.csv", std::ios::app) << "# edited\n";
  const Result resumed = breakup("resume " + directory.string() + " --workers 2");
  EXPECT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(count_run_files(directory), 2u);
}

/// `folder` holds a copy of configs/materials.toml and configs/examples/point_mass_short.toml as
/// examples/case.toml, and examples/campaign.toml (write_campaign's, naming case.toml): a checkout in small.
fs::path write_small_checkout(const fs::path& folder, int runs) {
  fs::create_directories(folder / "examples");
  fs::copy_file(test::source_dir() / "configs/materials.toml", folder / "materials.toml");
  fs::copy_file(test::source_dir() / "configs/examples/point_mass_short.toml", folder / "examples/case.toml");
  std::string campaign_text = io::read_text_file(write_campaign("farm_checkout_campaign", runs));
  campaign_text.replace(0, campaign_text.find('\n') + 1, "case = \"case.toml\"\n");
  return test::write_file(folder / "examples/campaign.toml", campaign_text);
}

// Issue 23: a campaign directory stands on its own. After (a) a comment added to the source campaign file,
// (b) a material added to the source materials.toml, (c) the source checkout deleted, resume runs the
// missing runs from DIR/inputs, and campaign.h5 equals the uninterrupted campaign's (h5diff, /runs/wall_s
// excluded); `status` names what changed. Two run files are removed before each resume, as an interrupted
// session leaves them missing.
TEST(Farm, ResumeRunsFromTheDirectorysCopiesWhenTheSourcesChangeOrGo) {
  const fs::path root = test::fresh_temp_dir("farm_checkout");
  const fs::path reference =
      reference_campaign(write_small_checkout(root / "reference_checkout", 6), "farm_checkout_reference");
  const fs::path checkout = root / "checkout";
  const fs::path campaign = write_small_checkout(checkout, 6);
  const fs::path directory = root / "out";
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + directory.string() + " --workers 2").code, 0);
  EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "");
  EXPECT_NE(breakup("status " + directory.string())
                .output.find("sources   unchanged since planning; the campaign runs from its copies in " +
                             (directory / "inputs").string()),
            std::string::npos);

  const auto interrupt_and_resume = [&](const std::string& change, const std::vector<std::string>& reported) {
    fs::remove(directory / "runs/run_000001.h5");
    fs::remove(directory / "runs/run_000004.h5");
    const Result status = breakup("status " + directory.string());
    EXPECT_NE(status.output.find("sources   changed since planning; the campaign runs from its copies in " +
                                 (directory / "inputs").string()),
              std::string::npos)
        << change << ": " << status.output;
    for (const std::string& line : reported)
      EXPECT_NE(status.output.find("changed   " + line), std::string::npos)
          << change << ": " << status.output;
    const Result resumed = breakup("resume " + directory.string() + " --workers 2");
    ASSERT_EQ(resumed.code, 0) << change << ": " << resumed.output;
    EXPECT_NE(resumed.output.find("6 of 6 runs ended, 6 completed, 0 failed"), std::string::npos)
        << change << ": " << resumed.output;
    EXPECT_EQ(count_run_files(directory), 6u) << change;
    EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "") << change;
  };

  // (a) A comment in the campaign file.
  const std::string campaign_text = io::read_text_file(campaign);
  std::ofstream(campaign, std::ios::app) << "# a comment added after planning\n";
  interrupt_and_resume("comment", {campaign.string() + " changed (SHA-256 " +
                                   io::sha256_hex(campaign_text).substr(0, 12) + "... planned, now "});
  // (b) A material added to the shared library (which the case finds in a parent folder).
  std::ofstream(checkout / "materials.toml", std::ios::app)
      << "\n[added_later]\ndensity_kg_m3 = 1000.0\ncp_J_kgK_by_K = [[293.0, 877.5], [906.15, 1131.6]]\n"
         "emissivity_by_K = [[250.0, 0.105], [800.0, 0.16]]\nmelt_temperature_K = 906.15\n"
         "latent_heat_J_kg = 361.5e3\n";
  interrupt_and_resume("material",
                       {campaign.string() + " changed", (checkout / "materials.toml").string() + " changed"});
  // (c) The checkout gone (moved away or deleted).
  fs::remove_all(checkout);
  interrupt_and_resume("checkout removed",
                       {campaign.string() + " gone", (checkout / "examples/case.toml").string() + " gone",
                        (checkout / "materials.toml").string() + " gone"});
}

// The snapshot holds the case's meshes too, a mesh named relative to the case and one named by absolute path
// (read from its copy through io::SnapshotReads): with both originals deleted, resume gives the store of the
// campaign run before the deletion from the same files (h5diff, /runs/wall_s excluded).
TEST(Farm, MeshesNamedRelativelyOrByAbsolutePathAreReadFromTheCopies) {
  const fs::path root = test::fresh_temp_dir("farm_meshes");
  const fs::path campaign = write_small_checkout(root / "checkout", 3);
  // A unit cube (tests/fuzz/corpus/mesh/cube_stl without its format byte), twice.
  const std::string cube =
      io::read_text_file(test::source_dir() / "tests/fuzz/corpus/mesh/cube_stl").substr(1);
  const fs::path relative_mesh = test::write_file(root / "checkout/meshes/cube.stl", cube);
  const fs::path absolute_mesh = test::write_file(root / "elsewhere/lid.stl", cube);
  const fs::path case_file = root / "checkout/examples/case.toml";
  std::string case_text = io::read_text_file(case_file);
  case_text.replace(case_text.find("shape = { type = \"sphere\", radius_m = 1.0, subdivisions = 1 }"),
                    std::string("shape = { type = \"sphere\", radius_m = 1.0, subdivisions = 1 }").size(),
                    "mesh = \"../meshes/cube.stl\"");
  case_text.replace(case_text.find("[initial]"), 0,
                    "[[component]]\nname = \"lid\"\nmesh = \"" + absolute_mesh.string() +
                        "\"\nmaterial = \"aluminium\"\nmass_kg = 10.0\nposition_m = [3.0, 0.0, 0.0]\n\n");
  test::write_file(case_file, case_text);
  const fs::path reference = root / "reference";
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + reference.string() + " --workers 1").code, 0);
  const fs::path directory = root / "out";
  ASSERT_EQ(breakup("campaign " + campaign.string() + " -o " + directory.string() + " --workers 2").code, 0);
  EXPECT_EQ(io::read_text_file(directory / "inputs/checkout/meshes/cube.stl"), cube);
  EXPECT_EQ(io::read_text_file(directory / "inputs/elsewhere/lid.stl"), cube);

  fs::remove_all(root / "checkout/meshes");
  fs::remove_all(root / "elsewhere");
  fs::remove(directory / "runs/run_000001.h5");
  const Result status = breakup("status " + directory.string());
  EXPECT_NE(status.output.find("changed   " + relative_mesh.string() + " gone"), std::string::npos)
      << status.output;
  EXPECT_NE(status.output.find("changed   " + absolute_mesh.string() + " gone"), std::string::npos)
      << status.output;
  const Result resumed = breakup("resume " + directory.string() + " --workers 2");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(count_run_files(directory), 3u);
  EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "");
}

TEST(Farm, ResumeWithMoreAttemptsRetriesExhaustedRuns) {
  // docs/campaign.md: a resume with a larger --max-attempts gives exhausted runs attempts up to it;
  // --retry-failed gives them another --max-attempts. Attempts are numbered on across sessions.
  const fs::path campaign = write_campaign("farm_attempts", 4);
  const fs::path directory = test::fresh_temp_dir("farm_attempts_out") / "out";
  const fs::path store = directory / "campaign.h5";
  const Result first =
      breakup("campaign " + campaign.string() + " -o " + directory.string() + " --workers 2 --max-attempts 2",
              "BREAKUP_INJECT_FAULTS=crash:1,crash:2");
  EXPECT_EQ(first.code, 1) << first.output;
  EXPECT_EQ(read_int32(store, "runs", "status"), (std::vector<std::int32_t>{0, 10, 10, 0}));
  EXPECT_EQ(read_int32(store, "runs", "attempts"), (std::vector<std::int32_t>{1, 2, 2, 1}));

  // Attempt 3 of run 1 succeeds, run 2 crashes again.
  const Result more = breakup("resume " + directory.string() + " --workers 2 --max-attempts 3",
                              "BREAKUP_INJECT_FAULTS=crash:1:2,crash:2");
  EXPECT_EQ(more.code, 1) << more.output;
  EXPECT_EQ(read_int32(store, "runs", "status"), (std::vector<std::int32_t>{0, 0, 10, 0}));
  EXPECT_EQ(read_int32(store, "runs", "attempts"), (std::vector<std::int32_t>{1, 3, 3, 1}));

  // --retry-failed --max-attempts 1: run 2 gets exactly one more attempt (its 4th), which succeeds.
  const Result retried = breakup("resume " + directory.string() + " --retry-failed --max-attempts 1",
                                 "BREAKUP_INJECT_FAULTS=crash:2:3");
  EXPECT_EQ(retried.code, 0) << retried.output;
  EXPECT_EQ(read_int32(store, "runs", "status"), (std::vector<std::int32_t>{0, 0, 0, 0}));
  EXPECT_EQ(read_int32(store, "runs", "attempts"), (std::vector<std::int32_t>{1, 3, 4, 1}));
}

TEST(Farm, BadInputChangesNothingOnDisk) {
  const fs::path campaign = write_campaign("farm_bad", 4);
  const fs::path bad =
      test::write_file(campaign.parent_path() / "bad.toml", io::read_text_file(campaign) +
                                                                "\n[[parameter]]\nname = \"x\"\n"
                                                                "target = \"environment.density_factor\"\n"
                                                                "distribution = { uniform = { low = 1 } }\n");
  const fs::path fresh = campaign.parent_path() / "never";
  const Result rejected = breakup("campaign " + bad.string() + " -o " + fresh.string());
  EXPECT_EQ(rejected.code, 2) << rejected.output;
  EXPECT_NE(rejected.output.find(bad.string() +
                                 ":29:28: parameter[4].distribution.uniform.high: missing required key"),
            std::string::npos)
      << rejected.output;
  EXPECT_FALSE(fs::exists(fresh));

  // A directory holding a different campaign.
  const fs::path other = write_campaign("farm_bad_other", 5);
  const fs::path directory = campaign.parent_path() / "planned";
  ASSERT_EQ(breakup("plan " + other.string() + " -o " + directory.string()).code, 0);
  const std::string manifest = io::read_text_file(directory / "plan.toml");
  const std::string store = io::read_text_file(directory / "campaign.h5");
  const Result refused = breakup("campaign " + campaign.string() + " -o " + directory.string());
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("holds a different campaign"), std::string::npos) << refused.output;
  EXPECT_EQ(io::read_text_file(directory / "plan.toml"), manifest);
  EXPECT_EQ(io::read_text_file(directory / "campaign.h5"), store);
  EXPECT_EQ(count_run_files(directory), 0u);
}

TEST(Farm, RerunAndRunFromCampaignReproduceRuns) {
  const fs::path campaign = write_campaign("farm_rerun", 6);
  const fs::path reference = reference_campaign(campaign, "farm_rerun_reference");
  const fs::path again = reference.parent_path() / "again";
  const Result rerun =
      breakup("rerun " + reference.string() + " --runs 4,2 -o " + again.string() + " --workers 2");
  ASSERT_EQ(rerun.code, 0) << rerun.output;
  EXPECT_EQ(count_run_files(again), 2u);
  for (const char* run : {"run_000002.h5", "run_000004.h5"})
    EXPECT_EQ(store_difference(reference / "runs" / run, again / "runs" / run, "/bodies /bodies"), "") << run;
  const std::vector<std::int32_t> status = read_int32(again / "campaign.h5", "runs", "status");
  EXPECT_EQ(status, (std::vector<std::int32_t>{14, 14, 0, 14, 0, 14}));  // 14 = missing

  const fs::path single = reference.parent_path() / "single";
  const Result run =
      breakup("run " + (test::source_dir() / "configs/examples/point_mass_short.toml").string() +
              " --from-campaign " + reference.string() + " --run-id 3 -o " + single.string());
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(store_difference(reference / "runs/run_000003.h5", single / "run.h5", "/bodies /bodies"), "");
  EXPECT_EQ(store_difference(reference / "runs/run_000003.h5", single / "run.h5", "/events /events"), "");
}

TEST(Farm, ExtendKeepsTheFirstRunsAndEqualsTheLargerCampaign) {
  const fs::path small = write_campaign("farm_extend_small", 4);
  const fs::path large = write_campaign("farm_extend_large", 8);
  const fs::path extended = reference_campaign(small, "farm_extend_out");
  const fs::path direct = reference_campaign(large, "farm_extend_direct");
  const Result result = breakup("extend " + extended.string() + " --runs 8 --workers 2");
  ASSERT_EQ(result.code, 0) << result.output;
  for (const char* group : {"/runs/run_id", "/runs/status", "/runs/attempts", "/runs/message", "/inputs",
                            "/inputs_standard", "/bodies", "/events", "/scalars"})
    EXPECT_EQ(
        store_difference(direct / "campaign.h5", extended / "campaign.h5", std::string(group) + " " + group),
        "")
        << group;
  const Result refused = breakup(
      "extend " +
      reference_campaign(write_campaign("farm_extend_lhs", 4, "latin_hypercube"), "farm_extend_lhs_out")
          .string() +
      " --runs 8");
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.output.find("only monte_carlo campaigns extend"), std::string::npos) << refused.output;
}

TEST(Farm, ShardsMergeToTheSingleMachineStore) {
  const fs::path campaign = write_campaign("farm_shards", 7);
  const fs::path reference = reference_campaign(campaign, "farm_shards_reference");
  const fs::path root = reference.parent_path();
  // Shards run in reverse order (reference/campaign.md §c T6).
  for (const char* shard : {"2/3", "1/3", "0/3"}) {
    const std::string name = std::string("shard") + shard[0];
    const Result result = breakup("campaign " + campaign.string() + " -o " + (root / name).string() +
                                  " --shard " + shard + " --workers 1");
    ASSERT_EQ(result.code, 0) << result.output;
  }
  EXPECT_EQ(count_run_files(root / "shard0"), 2u);  // [0, 7/3) = {0, 1}
  EXPECT_EQ(count_run_files(root / "shard2"), 3u);  // [14/3, 7) = {4, 5, 6}
  const Result merged = breakup("merge " + (root / "merged").string() + " " + (root / "shard0").string() +
                                " " + (root / "shard1").string() + " " + (root / "shard2").string());
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_EQ(store_difference(reference / "campaign.h5", root / "merged/campaign.h5"), "");
}

TEST(Farm, SlurmArrayScriptsRunLocallyMergeToTheSingleMachineStore) {
  // scripts/slurm/ without slurmctld (reference/campaign.md §B4): each array task is the task script with
  // SLURM_ARRAY_TASK_ID set; task 1 "was pre-empted" (not run) until missing_shards.sh lists it.
  const fs::path campaign = write_campaign("farm_slurm", 7);
  const fs::path reference = reference_campaign(campaign, "farm_slurm_reference");
  const fs::path out = reference.parent_path() / "array";
  const fs::path scripts = test::source_dir() / "scripts/slurm";
  const std::string environment = "BREAKUP=" + test::campaign_breakup_binary().string() +
                                  " BREAKUP_CAMPAIGN=" + campaign.string() + " BREAKUP_OUT=" + out.string() +
                                  " BREAKUP_SHARDS=3 SLURM_CPUS_PER_TASK=1";
  const auto run_task = [&](int task) {
    std::string output;
    const int code = test::run_command(environment + " SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                                           " bash " + (scripts / "campaign_array.sbatch").string(),
                                       output);
    EXPECT_EQ(code, 0) << output;
  };
  const auto missing = [&] {
    std::string output;
    EXPECT_EQ(test::run_command("bash " + (scripts / "missing_shards.sh").string() + " " + campaign.string() +
                                    " " + out.string() + " 3",
                                output),
              0)
        << output;
    return output;
  };
  run_task(2);
  run_task(0);
  EXPECT_EQ(missing(), "1\n");
  run_task(1);
  EXPECT_EQ(missing(), "\n");
  std::string output;
  ASSERT_EQ(test::run_command(environment + " bash " + (scripts / "merge.sbatch").string(), output), 0)
      << output;
  EXPECT_EQ(store_difference(reference / "campaign.h5", out / "all/campaign.h5"), "");
}

TEST(Farm, SigtermLeavesAResumableDirectory) {
  const fs::path campaign = write_campaign("farm_sigterm", 10);
  const fs::path reference = reference_campaign(campaign, "farm_sigterm_reference");
  const fs::path directory = reference.parent_path() / "stopped";
  const fs::path log = reference.parent_path() / "log";
  const pid_t driver =
      start_breakup({"campaign", campaign.string(), "-o", directory.string(), "--workers", "2"}, log);
  while (!fs::exists(directory / "runs/run_000001.h5"))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(driver, SIGTERM);
  EXPECT_EQ(wait_exit_code(driver), 130);
  const std::string said = io::read_text_file(log);
  EXPECT_NE(said.find("breakup resume " + directory.string()), std::string::npos) << said;
  EXPECT_LT(count_run_files(directory), 10u);
  const Result resumed = breakup("resume " + directory.string() + " --workers 3");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(store_difference(reference / "campaign.h5", directory / "campaign.h5"), "");
}

}  // namespace
}  // namespace breakup
