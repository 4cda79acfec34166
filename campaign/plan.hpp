#pragma once
// Planning a campaign directory (breakup plan / campaign / rerun) and turning run k's sample into case
// overrides.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "campaign/farm.hpp"
#include "io/campaign_file.hpp"
#include "io/campaign_store.hpp"
#include "io/case_file.hpp"

namespace breakup::campaign {

/// A static slice of the run ids (Slurm array task `index` of `count`): [index N / count, (index + 1) N /
/// count).
struct Shard {
  std::uint64_t index = 0;  ///< [1] 0-based
  std::uint64_t count = 1;  ///< [1] number of shards
};

/// Parses "i/S" (0 <= i < S); UsageError otherwise.
Shard parse_shard(const std::string& text);

/// What to plan: the whole campaign, a shard of it, or an explicit list of runs (breakup rerun).
struct PlanOptions {
  Shard shard;
  std::vector<std::uint64_t> only_runs;  ///< when not empty: just these ids (each < N)
  std::uint64_t run_count = 0;           ///< [1] N when not 0 (rerun of an extended Monte Carlo campaign)
};

/// Plans `paths.root` for `campaign_file`: copies the campaign and case files, writes plan.toml (with both
/// SHA-256) and an initial campaign.h5 holding /inputs and /inputs_standard with every run `missing`. A
/// directory that already holds the same plan is accepted as it is. Bad input, or a directory holding
/// something else, throws before anything is written. Plans under the directory's lock (DirectoryLock:
/// another driver holding it is a UsageError saying so), which is handed to `keep_lock` when given (to run
/// under it), else released.
io::CampaignManifest plan_directory(const std::filesystem::path& campaign_file,
                                    const io::CampaignPaths& paths, const PlanOptions& options = {},
                                    std::unique_ptr<DirectoryLock>* keep_lock = nullptr);

/// Refuses (InputError at the parameter's `distribution`) a scalar parameter whose draws reach a value the
/// case's key does not take (density_factor from U(-0.5, 1.2)): each parameter's bounds, or where unbounded
/// the smallest and largest draw of the directory's runs, are read through io::load_case with the other
/// parameters at the first run's values. Quaternion and vector parameters are not checked here.
void check_sampled_ranges(const io::CampaignSpec& spec, const io::CampaignManifest& manifest);

/// Run `run_id`'s case overrides: each parameter's physical values at its target.
std::vector<io::CaseOverride> run_overrides(const io::CampaignSpec& spec, std::uint64_t run_id);

}  // namespace breakup::campaign
