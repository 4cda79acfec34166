// `breakup worker DIR --run-id K --attempt A`: one run of a campaign, started by the driver
// (campaign/farm.cpp). Exit codes are the worker protocol of campaign/farm.hpp.
//
// Fault injection for the farm's tests (documented in docs/campaign.md): the environment variable
// BREAKUP_INJECT_FAULTS = "KIND:RUN[:UP_TO_ATTEMPT],..." makes run RUN (on attempts 1..UP_TO_ATTEMPT, default
// all)
//   crash        abort() (SIGABRT)            hang         sleep until killed
//   fail         record a deterministic simulation failure (status failed_nonfinite), not retried
//   oom          reserve memory until the address-space limit refuses (exit 3)
//   die_writing  start the run file's temporary, then SIGKILL itself before the rename
//   slow         sleep 250 ms, then run normally (gives the kill tests a window independent of machine speed)
//   enospc       the run file's write fails with ENOSPC at the I/O seam (a full disk, without needing one)
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/farm.hpp"
#include "campaign/plan.hpp"
#include "engine/engine.hpp"
#include "io/hdf5.hpp"
#include "io/io.hpp"
#include "io/parse_integer.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

/// The injected fault for (run, attempt), or empty.
std::string injected_fault(std::uint64_t run_id, int attempt) {
  const char* spec = std::getenv("BREAKUP_INJECT_FAULTS");
  if (spec == nullptr) return {};
  std::string text(spec);
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, comma - begin);
    begin = comma + 1;
    const std::size_t first = item.find(':');
    if (first == std::string::npos) continue;
    const std::size_t second = item.find(':', first + 1);
    const std::optional<std::uint64_t> run =
        io::parse_whole_number<std::uint64_t>(item.substr(first + 1, second - first - 1));
    const std::optional<int> up_to =
        second == std::string::npos ? 1 << 30 : io::parse_whole_number<int>(item.substr(second + 1));
    if (run && up_to && *run == run_id && attempt <= *up_to) return item.substr(0, first);
  }
  return {};
}

void allocate_until_refused() {
  rlimit limit{};
  ::getrlimit(RLIMIT_AS, &limit);
  if (limit.rlim_cur == RLIM_INFINITY)
    throw std::bad_alloc();  // no limit to run into: do not eat the machine
  std::vector<char*> blocks;
  const std::size_t block_bytes = std::size_t{64} << 20;
  for (std::uint64_t total = 0; total <= 2 * limit.rlim_cur; total += block_bytes) {
    // RLIMIT_AS bounds address space, so reserving is enough: the pages need not be touched.
    char* block = static_cast<char*>(std::malloc(block_bytes));
    if (block == nullptr) throw std::bad_alloc();
    blocks.push_back(block);
  }
  throw std::bad_alloc();
}

void die_while_writing(const fs::path& run_file) {
  const fs::path temporary =
      run_file.parent_path() / ("." + run_file.filename().string() + ".tmp-" + std::to_string(::getpid()));
  io::H5File file = io::H5File::create(temporary);
  file.root().write_attribute("schema_version", std::int32_t{1});
  ::kill(::getpid(), SIGKILL);
}

int run_worker(const fs::path& directory, std::uint64_t run_id, int attempt) {
  const io::CampaignPaths paths{fs::absolute(directory)};
  const io::CampaignManifest manifest = io::read_manifest(paths);
  const io::CampaignSpec spec = io::stored_campaign(paths, manifest);
  if (run_id >= spec.run_count)
    throw UsageError("run " + std::to_string(run_id) +
                     " is not part of the campaign (N = " + std::to_string(spec.run_count) + ")");
  const std::string fault = injected_fault(run_id, attempt);
  if (fault == "crash") std::abort();
  if (fault == "hang")
    while (true) ::pause();
  if (fault == "oom") allocate_until_refused();
  if (fault == "die_writing") die_while_writing(paths.run_file(run_id));
  if (fault == "slow") ::usleep(250'000);

  const std::vector<io::CaseOverride> overrides = run_overrides(spec, run_id);
  // From the directory's copy of the case (with its copied materials, meshes and tables): the originals may
  // have changed or gone since planning. The run file names the original (provenance).
  const engine::CaseSpec case_spec = [&] {
    const io::SnapshotReads copies(paths, manifest);
    return io::load_case(io::input_copy(paths, manifest, manifest.case_file), overrides);
  }();
  engine::RunRecord record;
  if (fault == "fail") {
    record.status = engine::RunStatus::failed_nonfinite;
    record.message = "injected deterministic failure (BREAKUP_INJECT_FAULTS)";
  } else {
    const engine::Model model = engine::build_model(case_spec);
    engine::State state = engine::initial_state(model);
    engine::Workspace workspace(model);
    const auto start = std::chrono::steady_clock::now();
    record = engine::run(model, state, workspace);
    record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  io::RunFileMetadata metadata;
  metadata.case_name = case_spec.name;
  metadata.case_path = manifest.case_file.string();
  metadata.case_text = case_spec.source_text;
  metadata.code_version = version();
  metadata.campaign_seed = spec.seed;
  metadata.run_id = static_cast<std::int64_t>(run_id);
  if (fault == "enospc")
    throw fs::filesystem_error("write", paths.run_file(run_id),
                               std::make_error_code(std::errc::no_space_on_device));
  io::write_run_file(paths.run_file(run_id), record, metadata);
  return record.status == engine::RunStatus::completed ? kWorkerCompleted : kWorkerSimulationFailed;
}

}  // namespace

int command_worker(const std::vector<std::string>& args) {
  po::options_description options("breakup worker options (started by the campaign driver)");
  std::string directory;
  std::uint64_t run_id = 0;
  int attempt = 1;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory")(
      "run-id", po::value(&run_id)->required(), "run to compute")(
      "attempt", po::value(&attempt)->default_value(1), "attempt number (1-based)");
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("worker", "DIR --run-id K [--attempt A]", options, positional, args, values))
    return kExitOk;
  try {
    return run_worker(directory, run_id, attempt);
  } catch (const std::bad_alloc&) {
    std::cerr << "error: run " << run_id << ": out of memory\n";
    return kWorkerOutOfMemory;
  } catch (const fs::filesystem_error& error) {
    // A full disk, a quota, an I/O error, a file-size limit: the campaign stops, the attempt does not count.
    // Anything else of the file system is retried like a crash.
    const int code = error.code().value();
    const bool storage =
        error.code().category() == std::generic_category() ||
                error.code().category() == std::system_category()
            ? code == ENOSPC || code == EDQUOT || code == EIO || code == EFBIG || code == EROFS
            : false;
    std::cerr << "error: run " << run_id << ": " << filesystem_message(error) << "\n";
    return storage ? kWorkerStorageFailed : kExitInternal;
  } catch (const io::H5Error& error) {
    const std::string storage = io::storage_reason(error.what());
    std::cerr << "error: run " << run_id << ": "
              << (storage.empty() ? std::string(error.what())
                                  : error.file + ": the storage refused a write: " + storage)
              << "\n";
    return storage.empty() ? kExitInternal : kWorkerStorageFailed;
  }
}

}  // namespace breakup::campaign
