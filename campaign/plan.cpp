#include "campaign/plan.hpp"

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"

namespace breakup::campaign {

namespace fs = std::filesystem;

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      std::size_t used_index = 0, used_count = 0;
      const std::string index_text = text.substr(0, slash), count_text = text.substr(slash + 1);
      const unsigned long long index = std::stoull(index_text, &used_index);
      const unsigned long long count = std::stoull(count_text, &used_count);
      if (used_index == index_text.size() && used_count == count_text.size() && count > 0 && index < count)
        return Shard{index, count};
    }
  } catch (const std::exception&) {
  }
  throw UsageError("--shard " + text + ": expected i/S with 0 <= i < S, e.g. 3/100");
}

io::CampaignManifest plan_directory(const fs::path& campaign_file, const io::CampaignPaths& paths,
                                    const PlanOptions& options) {
  const io::CampaignSpec spec = io::load_campaign(campaign_file);
  const std::string case_text = io::read_text_file(spec.case_path);
  io::CampaignManifest manifest;
  manifest.campaign_file = spec.source_path;
  manifest.case_file = spec.case_path;
  manifest.campaign_sha256 = io::sha256_hex(spec.source_text);
  manifest.case_sha256 = io::sha256_hex(case_text);
  manifest.dependencies = io::digest_files(io::case_dependencies(spec.case_path));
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

  if (fs::exists(paths.root)) {
    if (!fs::is_directory(paths.root))
      throw UsageError(paths.root.string() + ": exists and is not a directory");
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
      return existing;
    }
    if (!fs::is_empty(paths.root))
      throw UsageError(paths.root.string() + ": exists, is not empty and is not a campaign directory");
  }
  fs::create_directories(paths.runs());
  fs::create_directories(paths.logs());
  io::write_text_atomically(paths.campaign_copy(), spec.source_text);
  io::write_text_atomically(paths.case_copy(), case_text);
  io::write_manifest(paths, manifest);
  io::merge_campaign(paths, version());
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
