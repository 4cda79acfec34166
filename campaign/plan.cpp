#include "campaign/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/farm.hpp"
#include "io/config_reader.hpp"
#include "io/parse_integer.hpp"

namespace breakup::campaign {

namespace fs = std::filesystem;

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash != std::string::npos) {
    const auto index = io::parse_whole_number<std::uint64_t>(std::string_view(text).substr(0, slash));
    const auto count = io::parse_whole_number<std::uint64_t>(std::string_view(text).substr(slash + 1));
    if (index && count && *count > 0 && *index < *count) return Shard{*index, *count};
  }
  throw UsageError("--shard " + text + ": expected i/S with 0 <= i < S, e.g. 3/100");
}

namespace {

/// The extreme values of scalar parameter `p` over the runs of `set`: its distribution's bounds where they
/// are finite (just inside an open uniform or truncation bound, as the draws are), else the smallest and
/// largest draw of the set's runs. Each entry: (value, where it comes from).
std::vector<std::pair<double, std::string>> extremes(const io::CampaignSpec& spec, std::size_t p,
                                                     const RunSet& set) {
  const samplers::Distribution& distribution = spec.parameters[p].distribution;
  std::vector<std::pair<double, std::string>> result;
  if (const auto* uniform = std::get_if<samplers::Uniform>(&distribution)) {
    result.emplace_back(std::nextafter(uniform->low, uniform->high), "the uniform's low bound");
    result.emplace_back(std::nextafter(uniform->high, uniform->low), "the uniform's high bound");
    return result;
  }
  if (const auto* choice = std::get_if<samplers::Choice>(&distribution)) {
    for (std::size_t i = 0; i < choice->values.size(); ++i)
      if (choice->weights.empty() || choice->weights[i] > 0.0)
        result.emplace_back(choice->values[i], "a choice value");
    return result;
  }
  const auto* normal = std::get_if<samplers::Normal>(&distribution);
  if (normal == nullptr) return result;  // quaternions and vectors: no scalar range to check
  if (normal->low && normal->high) {
    result.emplace_back(std::nextafter(*normal->low, normal->mean), "the truncation's low bound");
    result.emplace_back(std::nextafter(*normal->high, normal->mean), "the truncation's high bound");
    return result;
  }
  // Unbounded on a side: the smallest and largest value actually drawn (O(runs) time, O(1) memory).
  double low = std::numeric_limits<double>::infinity(), high = -low;
  std::uint64_t low_run = 0, high_run = 0;
  const std::vector<samplers::Parameter> parameters = spec.sampler_parameters();  // Sobol: all, in order
  for (std::optional<std::uint64_t> k = set.first_at_or_after(0); k; k = set.first_at_or_after(*k + 1)) {
    const double x =
        samplers::sample_run(spec.seed, *k, spec.run_count, parameters, spec.design)[p].physical[0];
    if (x < low) low = x, low_run = *k;
    if (x > high) high = x, high_run = *k;
  }
  if (std::isfinite(low)) result.emplace_back(low, "run " + std::to_string(low_run) + "'s draw");
  if (std::isfinite(high)) result.emplace_back(high, "run " + std::to_string(high_run) + "'s draw");
  return result;
}

/// Whether the snapshot's copies read each other: the copied campaign names the copied case, and the copied
/// case's inputs are the copies of the original's (relative references resolve among the copies, absolute
/// ones are redirected to them by io::SnapshotReads: a check that this holds).
bool snapshot_is_self_contained(const io::CampaignPaths& paths, const io::CampaignManifest& manifest) {
  const io::SnapshotReads copies(paths, manifest);
  const fs::path case_copy = io::input_copy(paths, manifest, manifest.case_file);
  if (io::stored_campaign(paths, manifest).case_path != case_copy) return false;
  std::vector<fs::path> expected;
  for (const io::FileDigest& file : manifest.dependencies)
    expected.push_back(io::input_copy(paths, manifest, file.path));
  std::sort(expected.begin(), expected.end());
  return io::case_dependencies(case_copy) == expected;
}

}  // namespace

void check_sampled_ranges(const io::CampaignSpec& spec, const io::CampaignManifest& manifest) {
  const RunSet set(manifest);
  const std::optional<std::uint64_t> first = set.first_at_or_after(0);
  if (!first) return;
  const std::vector<io::CaseOverride> base = run_overrides(spec, *first);
  for (std::size_t p = 0; p < spec.parameters.size(); ++p) {
    if (samplers::value_width(spec.parameters[p].distribution) != 1) continue;
    for (const auto& [value, origin] : extremes(spec, p, set)) {
      std::vector<io::CaseOverride> overrides = base;
      overrides[p].values = {value};
      try {
        io::load_case(spec.case_path, overrides);
      } catch (const io::InputError& error) {
        const io::CampaignParameter& parameter = spec.parameters[p];
        throw io::InputError(
            spec.source_path.string(), parameter.distribution_line, parameter.distribution_column,
            "parameter[" + std::to_string(p) + "].distribution",
            "draws reach " + io::format_number(value) + " (" + origin + ") for " + parameter.target +
                ", which the case refuses: " + error.what() + "; narrow the distribution to the key's range");
      }
    }
  }
}

io::CampaignManifest plan_directory(const fs::path& campaign_file, const io::CampaignPaths& paths,
                                    const PlanOptions& options, std::unique_ptr<DirectoryLock>* keep_lock) {
  io::CampaignSpec spec = io::load_campaign(campaign_file);
  if (options.run_count != 0) {
    if (spec.design != samplers::Design::monte_carlo && options.run_count != spec.run_count)
      throw UsageError("only a monte_carlo campaign has another N than its file's");
    spec.run_count = options.run_count;
  }
  const std::string case_text = io::read_text_file(spec.case_path);
  io::CampaignManifest manifest;
  manifest.campaign_file = spec.source_path;
  manifest.case_file = spec.case_path;
  manifest.campaign_sha256 = io::sha256_hex(spec.source_text);
  manifest.case_sha256 = io::sha256_hex(case_text);
  manifest.dependencies = io::digest_files(io::case_dependencies(spec.case_path));
  std::vector<fs::path> sources{manifest.campaign_file, manifest.case_file};
  for (const io::FileDigest& file : manifest.dependencies) sources.push_back(file.path);
  manifest.source_root = io::common_folder(sources);
  manifest.run_count = spec.run_count;
  manifest.first_run = options.shard.index * spec.run_count / options.shard.count;
  manifest.end_run = (options.shard.index + 1) * spec.run_count / options.shard.count;
  manifest.only_runs = options.only_runs;
  for (std::uint64_t run : options.only_runs)
    if (run >= spec.run_count)
      throw UsageError("run " + std::to_string(run) + " is not part of the campaign (runs 0.." +
                       std::to_string(spec.run_count - 1) + ")");
  io::load_case(spec.case_path,
                run_overrides(spec, manifest.first_run));  // the whole case, as run 0 flies it
  check_sampled_ranges(spec, manifest);

  check_writable_destination(paths.root);
  // Judged before anything is written: a directory that is neither new, empty nor breakup's (no DIR/.lock) is
  // refused as it is.
  const auto holds_only = [&](std::initializer_list<const char*> names) {
    for (const auto& entry : fs::directory_iterator(paths.root)) {
      const std::string name = entry.path().filename().string();
      if (std::find_if(names.begin(), names.end(), [&](const char* n) { return name == n; }) == names.end())
        return false;
    }
    return true;
  };
  if (fs::exists(paths.root)) {
    if (!fs::is_directory(paths.root))
      throw UsageError(paths.root.string() + ": exists and is not a directory");
    if (!fs::exists(paths.lock()) && !fs::exists(paths.manifest()) && !holds_only({}))
      throw UsageError(paths.root.string() + ": exists, is not empty and is not a campaign directory");
  }
  // The directory's lock before planning: of several commands started at once on one new directory, one plans
  // and the others are told that another driver holds it.
  fs::create_directories(paths.root);
  auto lock = std::make_unique<DirectoryLock>(paths);
  const auto keep = [&] {
    if (keep_lock != nullptr) *keep_lock = std::move(lock);
  };
  if (fs::exists(paths.manifest())) {
    const io::CampaignManifest existing = io::read_manifest(paths);
    if (existing.campaign_sha256 != manifest.campaign_sha256 ||
        existing.case_sha256 != manifest.case_sha256 || existing.dependencies != manifest.dependencies)
      throw UsageError(paths.root.string() + ": holds a different campaign (planned from " +
                       existing.campaign_file.string() + ", campaign SHA-256 " +
                       existing.campaign_sha256.substr(0, 12) + "..., case SHA-256 " +
                       existing.case_sha256.substr(0, 12) +
                       "..., or other materials, meshes or tables); choose another output directory");
    if (existing.first_run != manifest.first_run || existing.end_run != manifest.end_run ||
        existing.only_runs != manifest.only_runs)
      throw UsageError(paths.root.string() + ": holds another slice of this campaign");
    keep();
    return existing;
  }
  if (!holds_only({".lock"}))
    throw UsageError(paths.root.string() + ": exists, is not empty and is not a campaign directory");
  fs::create_directories(paths.runs());
  fs::create_directories(paths.logs());
  io::write_text_atomically(paths.campaign_copy(), spec.source_text);
  io::write_text_atomically(paths.case_copy(), case_text);
  io::write_input_snapshot(paths, manifest, spec.source_text, case_text);
  if (!snapshot_is_self_contained(paths, manifest)) {
    // Not expected (absolute references are redirected to their copies, relative ones resolve among them):
    // should a copy not read its copied inputs, the directory runs from the originals, which resume checks
    // against their planned SHA-256, as a directory planned before the snapshot does.
    fs::remove_all(paths.inputs());
    manifest.source_root.clear();
    std::fprintf(stderr,
                 "note: the copies of %s and its case do not read each other: the campaign directory runs "
                 "from the original files, which must not change\n",
                 spec.source_path.c_str());
  }
  io::write_manifest(paths, manifest);
  io::merge_campaign(paths, version());
  keep();
  return manifest;
}

std::vector<io::CaseOverride> run_overrides(const io::CampaignSpec& spec, std::uint64_t run_id) {
  const std::vector<samplers::Sample> samples =
      samplers::sample_run(spec.seed, run_id, spec.run_count, spec.sampler_parameters(), spec.design);
  std::vector<io::CaseOverride> overrides;
  overrides.reserve(samples.size());
  for (std::size_t p = 0; p < samples.size(); ++p)
    overrides.push_back({spec.parameters[p].target, samples[p].physical});
  return overrides;
}

}  // namespace breakup::campaign
