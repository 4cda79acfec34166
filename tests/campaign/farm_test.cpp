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
#include "tests/support/support.hpp"

namespace breakup {
namespace {

namespace fs = std::filesystem;

/// A campaign file of `runs` runs of the 20 s point-mass case, in a fresh folder.
fs::path write_campaign(const std::string& tag, int runs, const std::string& design = "monte_carlo") {
  const fs::path folder = test::fresh_temp_dir(tag);
  const std::string text =
      "case = \"" + (test::source_dir() / "configs/examples/point_mass_short.toml").string() +
      "\"\nruns = " + std::to_string(runs) + "\nseed = 987654321\ndesign = \"" + design + "\"\n" + R"(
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
  return test::write_file(folder / "campaign.toml", text);
}

/// The `breakup` executable: BREAKUP_BINARY when CTest sets it, else the build tree's campaign/breakup beside
/// tests/campaign/ (cmake/BreakupTargets.cmake passes its two ENVIRONMENT entries as one list, which CTest
/// splits so that only the first arrives).
fs::path breakup_binary() {
  if (std::getenv("BREAKUP_BINARY") != nullptr) return test::breakup_binary();
  return fs::read_symlink("/proc/self/exe").parent_path().parent_path().parent_path() / "campaign/breakup";
}

struct Result {
  int code = 0;
  std::string output;
};

Result breakup(const std::string& arguments, const std::string& environment = "") {
  Result result;
  result.code =
      test::run_command(environment + " " + breakup_binary().string() + " " + arguments, result.output);
  return result;
}

/// h5diff of two stores (or of `objects` in them); empty when equal.
std::string store_difference(const fs::path& a, const fs::path& b, const std::string& objects = "") {
  std::string output;
  const int code = test::run_command(
      "h5diff --exclude-path /runs/wall_s " + a.string() + " " + b.string() + " " + objects, output);
  return code == 0 ? std::string() : "h5diff exit " + std::to_string(code) + ":\n" + output;
}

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
    const std::string binary = breakup_binary().string();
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

TEST(Farm, CorruptedRunFileIsRerunAndChangedInputsAreRefused) {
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

  // A changed campaign file: refused, nothing changed.
  std::ofstream(campaign, std::ios::app) << "# edited\n";
  const std::string before = io::read_text_file(directory / "campaign.h5");
  const Result refused = breakup("resume " + directory.string());
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("the campaign file changed since"), std::string::npos) << refused.output;
  EXPECT_EQ(io::read_text_file(directory / "campaign.h5"), before);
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
