// The MPI backend end to end (issue 5 §5, reference/campaign.md §B4, §c T6/T7): `mpirun --oversubscribe -np 3
// breakup campaign ... --backend mpi` gives the same campaign.h5 as one local worker (h5diff, /runs/wall_s
// excluded), resumes the same way, and a crash injected into one run is recorded and retried while the job
// survives.
#include <unistd.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/campaign_store.hpp"
#include "io/hdf5.hpp"
#include "tests/campaign/campaign_fixtures.hpp"

namespace breakup {
namespace {

namespace fs = std::filesystem;
using test::breakup;
using test::Result;
using test::store_difference;
using test::write_campaign;

/// Environment of an mpirun command line: root needs OpenMPI's two opt-ins (open-mpi/ompi#5598); under
/// AddressSanitizer LeakSanitizer skips the allocations OpenMPI keeps until exit
/// (tests/campaign/lsan_mpi.supp), which it can name only with full unwinding and OpenMPI's and PMIx's
/// plugins kept loaded.
std::string mpi_environment(const std::string& faults = "") {
  std::string environment;
  if (::geteuid() == 0) environment += "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
  environment +=
      "LSAN_OPTIONS=suppressions=" + (test::source_dir() / "tests/campaign/lsan_mpi.supp").string() +
      ":print_suppressions=0:fast_unwind_on_malloc=0 OMPI_MCA_mca_base_component_disable_dlclose=1 "
      "PMIX_MCA_mca_base_component_disable_dlclose=1 ";
  if (!faults.empty()) environment += "BREAKUP_INJECT_FAULTS=" + faults + " ";
  return environment;
}

/// `mpirun --oversubscribe -np 3 breakup ARGUMENTS --backend mpi`, passing the environment to every rank.
Result mpi_breakup(const std::string& arguments, const std::string& faults = "") {
  Result result;
  result.code = test::run_command(
      mpi_environment(faults) +
          "mpirun --oversubscribe -np 3 -x LSAN_OPTIONS -x OMPI_MCA_mca_base_component_disable_dlclose "
          "-x PMIX_MCA_mca_base_component_disable_dlclose -x BREAKUP_INJECT_FAULTS " +
          test::campaign_breakup_binary().string() + " " + arguments + " --backend mpi",
      result.output);
  return result;
}

std::vector<std::int32_t> read_int32(const fs::path& store, const std::string& name) {
  const io::H5File file = io::H5File::open_read(store);
  return file.root().open_group("runs").open_dataset(name).read_int32();
}

TEST(Mpi, ThreeRanksGiveTheOneWorkerStore) {
  const fs::path campaign = write_campaign("mpi_workers", 9);
  const fs::path root = test::fresh_temp_dir("mpi_workers_out");
  const Result local =
      breakup("campaign " + campaign.string() + " -o " + (root / "local").string() + " --workers 1");
  ASSERT_EQ(local.code, 0) << local.output;
  const Result mpi = mpi_breakup("campaign " + campaign.string() + " -o " + (root / "mpi").string());
  ASSERT_EQ(mpi.code, 0) << mpi.output;
  EXPECT_NE(mpi.output.find("9 of 9 runs ended, 9 completed, 0 failed"), std::string::npos) << mpi.output;
  EXPECT_EQ(store_difference(root / "local/campaign.h5", root / "mpi/campaign.h5"), "");
  for (int run = 0; run < 9; ++run)
    EXPECT_EQ(
        store_difference(root / "local/runs" / ("run_00000" + std::to_string(run) + ".h5"),
                         root / "mpi/runs" / ("run_00000" + std::to_string(run) + ".h5"), "/bodies /bodies"),
        "")
        << run;

  // A resumed MPI campaign (run files removed as if the job had been pre-empted) equals it too.
  fs::remove(root / "mpi/runs/run_000003.h5");
  fs::remove(root / "mpi/runs/run_000007.h5");
  const Result resumed = mpi_breakup("resume " + (root / "mpi").string());
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(store_difference(root / "local/campaign.h5", root / "mpi/campaign.h5"), "");
}

TEST(Mpi, InjectedCrashIsRecordedAndRetriedAndTheJobSurvives) {
  const fs::path campaign = write_campaign("mpi_crash", 5);
  const fs::path directory = test::fresh_temp_dir("mpi_crash_out") / "out";
  // Run 1 crashes (SIGABRT) on its first attempt only, run 3 on every attempt.
  const Result result =
      mpi_breakup("campaign " + campaign.string() + " -o " + directory.string() + " --max-attempts 2",
                  "crash:1:1,crash:3");
  EXPECT_NE(result.output.find("5 of 5 runs ended, 4 completed, 1 failed"), std::string::npos)
      << result.output;
  EXPECT_NE(result.code, 0) << result.output;  // rank 0 exits 1: a run failed
  // Status codes of docs/campaign.md: 0 completed, 10 crashed; attempts = failed attempts (+ 1 with a file).
  EXPECT_EQ(read_int32(directory / "campaign.h5", "status"), (std::vector<std::int32_t>{0, 0, 0, 10, 0}));
  EXPECT_EQ(read_int32(directory / "campaign.h5", "attempts"), (std::vector<std::int32_t>{1, 2, 1, 2, 1}));
  const io::H5File file = io::H5File::open_read(directory / "campaign.h5");
  const std::vector<std::string> messages =
      file.root().open_group("runs").open_dataset("message").read_strings();
  EXPECT_NE(messages[3].find("signal 6"), std::string::npos) << messages[3];
}

}  // namespace
}  // namespace breakup
