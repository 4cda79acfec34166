// The campaign subcommands: plan, campaign, resume, status, merge, export, rerun, extend (docs/campaign.md).
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/farm.hpp"
#include "campaign/mpi_backend.hpp"
#include "campaign/plan.hpp"
#include "io/hdf5.hpp"
#include "io/io.hpp"
#include "io/parse_integer.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

/// [1] the most local worker processes --workers accepts (each is a process with its own address-space
/// limit).
constexpr std::size_t kMaxWorkers = 1024;

/// The farm options every running subcommand takes.
struct FarmOptions {
  FarmSettings settings;
  double memory_limit_mb = 0.0;
  std::string backend = "local";

  void add_to(po::options_description& options) {
    options.add_options()("workers,j", po::value(&settings.workers)->default_value(0),
                          "worker processes (0 = number of cores; local backend)")(
        "backend", po::value(&backend)->default_value("local"),
        "local (worker processes on this machine) or mpi (under mpirun: rank 0 schedules, the other ranks "
        "run the attempts)")(
        "max-attempts", po::value(&settings.max_attempts)->default_value(settings.max_attempts),
        "attempts of a run that crashes, hangs, runs out of memory or writes an invalid file")(
        "run-timeout",
        po::value(&settings.run_timeout_s)
            ->default_value(settings.run_timeout_s, shown(settings.run_timeout_s)),
        "[s] hard cap on one attempt")(
        "timeout-factor",
        po::value(&settings.timeout_factor)
            ->default_value(settings.timeout_factor, shown(settings.timeout_factor)),
        "once 5 runs completed, an attempt is killed after this many times their median wall time")(
        "min-timeout",
        po::value(&settings.min_timeout_s)
            ->default_value(settings.min_timeout_s, shown(settings.min_timeout_s)),
        "[s] the median-based timeout is never shorter")(
        "halt-fail-fraction",
        po::value(&settings.halt_fail_fraction)
            ->default_value(settings.halt_fail_fraction, shown(settings.halt_fail_fraction)),
        "stop dispatching when more than this fraction of ended runs failed ...")(
        "halt-min-ended", po::value(&settings.halt_min_ended)->default_value(settings.halt_min_ended),
        "... once this many runs ended")(
        "grace", po::value(&settings.grace_s)->default_value(settings.grace_s, shown(settings.grace_s)),
        "[s] after SIGINT/SIGTERM, running attempts may finish this long before they are killed")(
        "memory-limit-mb", po::value(&memory_limit_mb)->default_value(0.0, "0"),
        "[MiB] address-space limit of each worker (0 = 90 % of RAM / workers)")(
        "progress-interval",
        po::value(&settings.progress_interval_s)
            ->default_value(settings.progress_interval_s, shown(settings.progress_interval_s)),
        "[s] when stderr is not a terminal (Slurm, a redirect): a progress line (done/total, failed, rate, "
        "ETA) this often, 0 = none; on a terminal the live line");
  }

  FarmSettings resolved() const {
    if (settings.max_attempts < 1) throw UsageError("--max-attempts must be >= 1");
    if (!(settings.run_timeout_s > 0.0)) throw UsageError("--run-timeout must be > 0");
    if (!(memory_limit_mb >= 0.0)) throw UsageError("--memory-limit-mb must be >= 0");
    if (settings.workers > kMaxWorkers)
      throw UsageError("--workers " + std::to_string(settings.workers) + ": at most " +
                       std::to_string(kMaxWorkers) +
                       " worker processes on one machine (0 = one per core); use --backend mpi to go wider");
    if (!(settings.timeout_factor > 0.0)) throw UsageError("--timeout-factor must be > 0");
    if (!(settings.min_timeout_s >= 0.0)) throw UsageError("--min-timeout must be >= 0");
    if (!(settings.halt_fail_fraction >= 0.0 && settings.halt_fail_fraction <= 1.0))
      throw UsageError("--halt-fail-fraction must be in [0, 1]");
    if (!(settings.grace_s >= 0.0)) throw UsageError("--grace must be >= 0");
    if (!(settings.progress_interval_s >= 0.0)) throw UsageError("--progress-interval must be >= 0");
    if (backend != "local" && backend != "mpi")
      throw UsageError("--backend " + backend + ": expected local or mpi");
    FarmSettings result = settings;
    result.memory_limit_bytes = static_cast<std::uint64_t>(memory_limit_mb * 1024.0 * 1024.0);
    result.executable = fs::read_symlink("/proc/self/exe");
    return result;
  }
};

io::CampaignPaths paths_of(const std::string& directory) {
  return io::CampaignPaths{fs::absolute(directory).lexically_normal()};
}

/// The exit code of a farm session: 0 completed, 1 runs failed or halted, 2 aborted on bad input, 4 the
/// storage refused a write, 130 interrupted.
int exit_code(FarmResult result) {
  switch (result) {
    case FarmResult::completed:
      return kExitOk;
    case FarmResult::runs_failed:
      return kExitRunFailed;
    case FarmResult::aborted:
      return kExitBadInput;
    case FarmResult::storage_failed:
      return kExitStorage;
    case FarmResult::interrupted:
      return kExitInterrupted;
  }
  return kExitInternal;
}

/// Runs `work` where the options say: on the local backend, or under --backend mpi on rank 0 (which plans
/// and schedules) while every other rank serves attempts until rank 0 is done or fails. Returns the exit code
/// of its session.
int on_backend(const FarmOptions& farm, const std::function<FarmResult(Backend&)>& work) {
  if (farm.backend == "local") {
    const std::unique_ptr<Backend> backend = make_local_backend();
    return exit_code(work(*backend));
  }
  MpiSession session;
  if (session.rank() != 0) {
    serve_attempts(session);
    return kExitOk;
  }
  const std::unique_ptr<Backend> backend = make_mpi_backend(session);
  const FarmResult result = work(*backend);
  session.release_serving_ranks();
  return exit_code(result);
}

std::vector<std::uint64_t> parse_run_list(const std::string& text) {
  std::vector<std::uint64_t> runs;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const std::optional<std::uint64_t> run = io::parse_whole_number<std::uint64_t>(item);
    if (!run) throw UsageError("--runs " + text + ": expected ids like 12,57");
    runs.push_back(*run);
  }
  if (runs.empty()) throw UsageError("--runs: no run ids given");
  return runs;
}

/// A field of progress.json (written by Dispatcher::write_progress, one `"key": value,` per line), without
/// quotes; empty when absent.
std::string progress_field(const std::string& json, const std::string& key) {
  const std::string label = "\"" + key + "\": ";
  const std::size_t at = json.find(label);
  if (at == std::string::npos) return {};
  std::size_t begin = at + label.size();
  if (begin < json.size() && json[begin] == '"') ++begin;
  const std::size_t end = json.find_first_of("\",\n", begin);
  return json.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

/// "0.909 runs/s, ETA 1h2m5s" from progress.json's runs_per_s and eta_s: three significant digits, and no ETA
/// while it is unknown (eta_s < 0) or when no driver is running.
std::string rate_line(const std::string& rate_text, const std::string& eta_text, bool running) {
  double rate = 0.0, eta = -1.0;
  try {
    rate = std::stod(rate_text);
    eta = eta_text.empty() ? -1.0 : std::stod(eta_text);
  } catch (const std::exception&) {
    return "unknown (progress.json unreadable)";
  }
  char text[64];
  std::snprintf(text, sizeof text, "%.3g runs/s", rate);
  std::string line = text;
  if (!running) return line + " (last session)";
  if (!(eta >= 0.0) || !std::isfinite(eta)) return line + ", ETA unknown";
  const auto total = static_cast<long long>(std::llround(eta));
  line += ", ETA ";
  if (total >= 3600) line += std::to_string(total / 3600) + "h";
  if (total >= 60) line += std::to_string((total % 3600) / 60) + "m";
  return line + std::to_string(total % 60) + "s";
}

}  // namespace

int command_plan(const std::vector<std::string>& args) {
  po::options_description options("breakup plan options");
  std::string campaign_file, output, shard;
  options.add_options()("campaign", po::value(&campaign_file)->required(), "campaign file (TOML)")(
      "output,o", po::value(&output)->required(), "campaign directory to create")(
      "shard", po::value(&shard), "plan only slice i/S of the run ids");
  po::positional_options_description positional;
  positional.add("campaign", 1);
  po::variables_map values;
  if (!parse_options("plan", "CAMPAIGN -o DIR [--shard i/S]", options, positional, args, values))
    return kExitOk;
  PlanOptions plan;
  if (!shard.empty()) plan.shard = parse_shard(shard);
  const io::CampaignPaths paths = paths_of(output);
  const io::CampaignManifest manifest = plan_directory(campaign_file, paths, plan);
  std::printf(
      "planned %llu runs (ids %llu..%llu of N = %llu) in %s; inputs in %s\nrun them with: breakup campaign "
      "%s\n",
      static_cast<unsigned long long>(RunSet(manifest).size()),
      static_cast<unsigned long long>(manifest.first_run),
      static_cast<unsigned long long>(manifest.end_run - 1),
      static_cast<unsigned long long>(manifest.run_count), paths.root.c_str(), paths.store().c_str(),
      paths.root.c_str());
  return kExitOk;
}

int command_campaign(const std::vector<std::string>& args) {
  po::options_description options("breakup campaign options");
  std::string source, output, shard;
  FarmOptions farm;
  options.add_options()("campaign", po::value(&source)->required(),
                        "campaign file (TOML) or a planned directory")(
      "output,o", po::value(&output), "campaign directory (required with a campaign file)")(
      "shard", po::value(&shard),
      "run only slice i/S of the run ids (Slurm arrays; merge with breakup merge)");
  farm.add_to(options);
  po::positional_options_description positional;
  positional.add("campaign", 1);
  po::variables_map values;
  if (!parse_options("campaign", "CAMPAIGN -o DIR [--workers P] [--shard i/S] | PLANNED_DIR", options,
                     positional, args, values))
    return kExitOk;
  const FarmSettings settings = farm.resolved();
  return on_backend(farm, [&](Backend& backend) {
    if (fs::is_directory(source) && fs::exists(fs::path(source) / "plan.toml")) {
      if (!output.empty() && paths_of(output).root != paths_of(source).root)
        throw UsageError(source + " is a planned directory: run it in place, without -o");
      return run_campaign_directory(paths_of(source), settings, backend);
    }
    if (output.empty()) throw UsageError("breakup campaign: -o DIR is required with a campaign file");
    PlanOptions plan;
    if (!shard.empty()) plan.shard = parse_shard(shard);
    const io::CampaignPaths paths = paths_of(output);
    std::unique_ptr<DirectoryLock> lock;
    plan_directory(source, paths, plan, &lock);
    return run_campaign_directory(paths, settings, backend, std::move(lock));
  });
}

int command_resume(const std::vector<std::string>& args) {
  po::options_description options("breakup resume options");
  std::string directory, new_directory;
  bool retry_failed = false;
  FarmOptions farm;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory")(
      "retry-failed", po::bool_switch(&retry_failed),
      "give runs that used up their attempts (crash, timeout, out of memory) another round")(
      "new-directory", po::value(&new_directory),
      "when the campaign or case file changed: plan and run the changed campaign in this new directory");
  farm.add_to(options);
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("resume", "DIR [--workers P] [--retry-failed] [--new-directory NEW]", options,
                     positional, args, values))
    return kExitOk;
  FarmSettings settings = farm.resolved();
  settings.retry_exhausted = retry_failed;
  return on_backend(farm, [&](Backend& backend) {
    const io::CampaignPaths paths = paths_of(directory);
    const io::CampaignManifest manifest = io::read_manifest(paths);
    if (!new_directory.empty()) {
      const io::CampaignPaths fresh = paths_of(new_directory);
      std::unique_ptr<DirectoryLock> lock;
      plan_directory(manifest.campaign_file, fresh, {}, &lock);
      return run_campaign_directory(fresh, settings, backend, std::move(lock));
    }
    return run_campaign_directory(paths, settings, backend);
  });
}

int command_status(const std::vector<std::string>& args) {
  po::options_description options("breakup status options");
  std::string directory;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory");
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("status", "DIR", options, positional, args, values)) return kExitOk;
  const io::CampaignPaths paths = paths_of(directory);
  const io::CampaignManifest manifest = io::read_manifest(paths);
  const RunSet set(manifest);
  std::uint64_t files = 0;
  // What the run files say (their root attributes only): outcomes, and the deepest interpenetration.
  const io::CampaignSpec spec = io::stored_campaign(paths, manifest);
  std::map<io::RunOutcome, std::uint64_t> outcomes;
  std::uint64_t invalid = 0;
  std::optional<std::pair<std::uint64_t, engine::Interpenetration>> deepest;
  for (std::optional<std::uint64_t> k = set.first_at_or_after(0); k; k = set.first_at_or_after(*k + 1)) {
    if (!fs::exists(paths.run_file(*k))) continue;
    ++files;
    const std::optional<io::RunFileSummary> summary =
        io::validate_run_file(paths.run_file(*k), spec.seed, *k, nullptr, io::RunFileCheck::attributes);
    if (!summary) {
      ++invalid;
      continue;
    }
    ++outcomes[summary->outcome];
    if (summary->deepest.depth_m > 0.0 && (!deepest || summary->deepest.depth_m > deepest->second.depth_m))
      deepest.emplace(*k, summary->deepest);
  }
  const std::map<std::uint64_t, io::FailureHistory> failures = io::read_failures(paths.journal());
  // Without progress.json no driver ran here (a plan, or a merge that gathered shards): say what the run
  // files say.
  std::string state = files == 0 ? "planned"
                      : files - invalid == set.size()
                          ? "merged: every run has a valid run file (no driver ran here)"
                          : "merged: some runs have no valid run file (no driver ran here)";
  std::string rate, eta, pid;
  if (fs::exists(paths.progress())) {
    const std::string json = io::read_text_file(paths.progress());
    state = progress_field(json, "state");
    rate = progress_field(json, "runs_per_s");
    eta = progress_field(json, "eta_s");
    pid = progress_field(json, "driver_pid");
    if (state == "running" && (pid.empty() || ::kill(std::stoi(pid), 0) != 0))
      state = "stopped (driver gone)";
  }
  std::printf(
      "campaign  %s\nstate     %s\nruns      %llu of %llu have a run file; %zu runs had failed attempts\n",
      paths.root.c_str(), state.c_str(), static_cast<unsigned long long>(files),
      static_cast<unsigned long long>(set.size()), failures.size());
  std::string counts;
  for (const auto& [outcome, count] : outcomes)
    counts +=
        (counts.empty() ? "" : ", ") + std::to_string(count) + " " + std::string(io::to_string(outcome));
  if (invalid > 0) counts += (counts.empty() ? "" : ", ") + std::to_string(invalid) + " invalid";
  if (files > 0) {
    const auto interpenetrating = outcomes.find(io::RunOutcome::failed_interpenetration);
    const std::uint64_t failed_inside = interpenetrating == outcomes.end() ? 0 : interpenetrating->second;
    std::printf("outcomes  %s (of %llu run files)\n", counts.c_str(), static_cast<unsigned long long>(files));
    std::printf("inside    %llu failed_interpenetration; ", static_cast<unsigned long long>(failed_inside));
    if (deepest) {
      const engine::Interpenetration& d = deepest->second;
      std::printf("deepest interpenetration %.4g m in run %llu: %s inside %s (component %s) at t = %.3f s\n",
                  d.depth_m, static_cast<unsigned long long>(deepest->first), d.body_inside.c_str(),
                  d.body_solid.c_str(), d.component_solid.c_str(), d.t_s);
    } else {
      std::printf("no run file has two bodies inside each other\n");
    }
  }
  // What the merged store holds, which a merge that dropped a damaged run file makes differ from the files.
  try {
    std::string held;
    std::uint64_t stored = 0;
    const std::map<io::RunOutcome, std::uint64_t> store = io::store_outcomes(paths);
    for (const auto& [outcome, count] : store) {
      held += (held.empty() ? "" : ", ") + std::to_string(count) + " " + std::string(io::to_string(outcome));
      stored += count;
    }
    // Runs with a run file that the store counts missing: the last merge did not happen or failed.
    const auto missing = store.find(io::RunOutcome::missing);
    const std::uint64_t missing_in_store = missing == store.end() ? 0 : missing->second;
    const std::uint64_t without_file = set.size() - files;
    const std::string behind =
        missing_in_store > without_file
            ? "; behind the run files: " + std::to_string(missing_in_store - without_file) +
                  " runs with a run file are missing from it, run `breakup merge " + paths.root.string() + "`"
            : "";
    if (stored > 0)
      std::printf("store     %s holds %s (of %llu runs)%s\n", paths.store().c_str(), held.c_str(),
                  static_cast<unsigned long long>(stored), behind.c_str());
  } catch (const io::InputError& error) {
    std::printf("store     %s\n", error.what());
  }
  // The originals against what was planned: the campaign runs from DIR/inputs either way (when it has them).
  const std::vector<std::string> changes = io::source_changes(manifest);
  if (manifest.source_root.empty()) {
    std::printf(
        "sources   %s (planned before input snapshots: resume reads the original files, which must "
        "not change)\n",
        changes.empty() ? "unchanged since planning" : "changed since planning");
  } else if (changes.empty()) {
    std::printf("sources   unchanged since planning; the campaign runs from its copies in %s\n",
                paths.inputs().c_str());
  } else {
    std::printf("sources   changed since planning; the campaign runs from its copies in %s\n",
                paths.inputs().c_str());
  }
  for (const std::string& change : changes) std::printf("changed   %s\n", change.c_str());
  if (!rate.empty()) std::printf("rate      %s\n", rate_line(rate, eta, state == "running").c_str());
  if (files < set.size() && state != "running")
    std::printf("resume    breakup resume %s\n", paths.root.c_str());
  return kExitOk;
}

int command_merge(const std::vector<std::string>& args) {
  po::options_description options("breakup merge options");
  std::string directory;
  std::vector<std::string> shards;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory (written)")(
      "shards", po::value(&shards)->multitoken(),
      "shard directories of the same campaign whose run files and journals are gathered into DIR first");
  po::positional_options_description positional;
  positional.add("directory", 1).add("shards", -1);
  po::variables_map values;
  if (!parse_options("merge", "DIR [SHARD_DIR ...]", options, positional, args, values)) return kExitOk;
  const io::CampaignPaths paths = paths_of(directory);
  std::unique_ptr<DirectoryLock> lock;
  if (!shards.empty()) {
    // Every shard is checked before anything is written: a refusal leaves DIR as it was.
    std::vector<io::CampaignPaths> shard_paths;
    std::vector<io::CampaignManifest> shard_manifests;
    for (const std::string& shard : shards) {
      shard_paths.push_back(paths_of(shard));
      shard_manifests.push_back(io::read_manifest(shard_paths.back()));
    }
    const bool planned = fs::exists(paths.manifest());
    const io::CampaignManifest reference = planned ? io::read_manifest(paths) : shard_manifests.front();
    const std::string reference_name = planned ? paths.root.string() : shard_paths.front().root.string();
    for (std::size_t i = 0; i < shards.size(); ++i) {
      const io::CampaignManifest& other = shard_manifests[i];
      if (other.campaign_sha256 != reference.campaign_sha256 || other.case_sha256 != reference.case_sha256 ||
          other.run_count != reference.run_count)
        throw UsageError(shards[i] + ": a shard of another campaign than " + reference_name +
                         " (campaign SHA-256 " + other.campaign_sha256.substr(0, 12) + "... against " +
                         reference.campaign_sha256.substr(0, 12) +
                         "..., N = " + std::to_string(other.run_count) + " against " +
                         std::to_string(reference.run_count) + "); nothing was written");
    }
    check_writable_destination(paths.root);
    if (!planned) {
      io::CampaignManifest whole = shard_manifests.front();
      whole.first_run = 0;
      whole.end_run = whole.run_count;
      whole.only_runs.clear();
      fs::create_directories(paths.runs());
      lock = std::make_unique<DirectoryLock>(paths);
      fs::copy_file(shard_paths.front().campaign_copy(), paths.campaign_copy(),
                    fs::copy_options::overwrite_existing);
      fs::copy_file(shard_paths.front().case_copy(), paths.case_copy(), fs::copy_options::overwrite_existing);
      if (fs::is_directory(shard_paths.front().inputs()))
        fs::copy(shard_paths.front().inputs(), paths.inputs(),
                 fs::copy_options::recursive | fs::copy_options::overwrite_existing);
      io::write_manifest(paths, whole);
    } else {
      lock = std::make_unique<DirectoryLock>(paths);
    }
    std::string journal_lines;
    for (std::size_t i = 0; i < shards.size(); ++i) {
      const RunSet set(shard_manifests[i]);
      for (std::optional<std::uint64_t> k = set.first_at_or_after(0); k; k = set.first_at_or_after(*k + 1))
        if (fs::exists(shard_paths[i].run_file(*k)) && !fs::exists(paths.run_file(*k)))
          fs::copy_file(shard_paths[i].run_file(*k), paths.run_file(*k));
      if (fs::exists(shard_paths[i].journal())) journal_lines += io::read_text_file(shard_paths[i].journal());
    }
    io::write_text_atomically(paths.journal(), journal_lines);
  }
  std::vector<std::string> dropped;
  const std::uint64_t valid = io::merge_campaign(paths, version(), &dropped);
  for (const std::string& problem : dropped) std::fprintf(stderr, "dropped   %s\n", problem.c_str());
  std::printf("%s: %llu valid run files merged", paths.store().c_str(),
              static_cast<unsigned long long>(valid));
  if (!dropped.empty())
    std::printf(", %zu invalid ones dropped (named above; `breakup resume %s` runs them again)",
                dropped.size(), paths.root.c_str());
  std::printf("\n");
  return kExitOk;
}

int command_export(const std::vector<std::string>& args) {
  po::options_description options("breakup export options");
  std::string directory, output;
  bool csv = false, force = false;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory")(
      "csv", po::bool_switch(&csv), "inputs and per-run scalar results as CSV")(
      "output,o", po::value(&output), "CSV file (default DIR/campaign.csv)")(
      "force", po::bool_switch(&force), "overwrite an existing CSV file");
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("export", "DIR --csv [-o FILE] [--force]", options, positional, args, values))
    return kExitOk;
  if (!csv) throw UsageError("breakup export: choose a format (--csv)");
  const io::CampaignPaths paths = paths_of(directory);
  io::read_manifest(paths);
  const fs::path target = output.empty() ? paths.root / "campaign.csv" : fs::path(output);
  check_output_file(target, force);
  if (!fs::exists(paths.store())) io::merge_campaign(paths, version());
  try {
    io::export_csv(paths, target);
  } catch (const io::H5Error& error) {
    if (io::is_storage_failure(error.what())) throw;
    throw UsageError(error.what() +
                     std::string("; campaign.h5 is unreadable or incomplete: run `breakup merge ") +
                     paths.root.string() + "` to rebuild it from the run files");
  }
  std::printf("%s\n", target.c_str());
  return kExitOk;
}

int command_rerun(const std::vector<std::string>& args) {
  po::options_description options("breakup rerun options");
  std::string directory, runs, output;
  FarmOptions farm;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory")(
      "runs", po::value(&runs)->required(), "run ids, e.g. 12,57")("output,o", po::value(&output)->required(),
                                                                   "new directory for the reruns");
  farm.add_to(options);
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("rerun", "DIR --runs 12,57 -o DIR2 [--workers P]", options, positional, args, values))
    return kExitOk;
  const FarmSettings settings = farm.resolved();
  return on_backend(farm, [&](Backend& backend) {
    const io::CampaignPaths paths = paths_of(directory);
    const io::CampaignManifest manifest = io::read_manifest(paths);
    io::verify_inputs(paths, manifest);
    PlanOptions plan;
    plan.only_runs = parse_run_list(runs);
    plan.run_count = manifest.run_count;  // extended runs are part of the campaign
    const io::CampaignPaths fresh = paths_of(output);
    std::unique_ptr<DirectoryLock> lock;
    // From the original files, which must still be those DIR was planned from (DIR2 gets its own copies).
    const std::vector<std::string> changes = io::source_changes(manifest);
    if (!changes.empty())
      throw UsageError("breakup rerun plans " + fresh.root.string() +
                       " from the original files, and they changed since " + paths.root.string() +
                       " was planned: " + changes.front() +
                       (changes.size() > 1 ? " (and " + std::to_string(changes.size() - 1) + " more)" : "") +
                       "; restore them");
    plan_directory(manifest.campaign_file, fresh, plan, &lock);
    return run_campaign_directory(fresh, settings, backend, std::move(lock));
  });
}

int command_extend(const std::vector<std::string>& args) {
  po::options_description options("breakup extend options");
  std::string directory;
  std::uint64_t runs = 0;
  FarmOptions farm;
  options.add_options()("directory", po::value(&directory)->required(), "campaign directory")(
      "runs", po::value(&runs)->required(), "new total number of runs (> the current N)");
  farm.add_to(options);
  po::positional_options_description positional;
  positional.add("directory", 1);
  po::variables_map values;
  if (!parse_options("extend", "DIR --runs M [--workers P]", options, positional, args, values))
    return kExitOk;
  const FarmSettings settings = farm.resolved();
  return on_backend(farm, [&](Backend& backend) {
    const io::CampaignPaths paths = paths_of(directory);
    io::CampaignManifest manifest = io::read_manifest(paths);
    io::verify_inputs(paths, manifest);
    const io::CampaignSpec spec = io::stored_campaign(paths, manifest);
    if (spec.design != samplers::Design::monte_carlo)
      throw UsageError(
          std::string("breakup extend: the ") + std::string(io::design_name(spec.design)) +
          " design depends on N, so runs 0..N-1 would change: only monte_carlo campaigns extend");
    if (runs <= manifest.run_count)
      throw UsageError("breakup extend: --runs " + std::to_string(runs) +
                       " must exceed the current N = " + std::to_string(manifest.run_count));
    if (runs > io::kMaxRunCount)
      throw UsageError("breakup extend: --runs " + io::run_count_limit_message(runs));
    if (!manifest.only_runs.empty() || manifest.first_run != 0 || manifest.end_run != manifest.run_count)
      throw UsageError("breakup extend: extend the whole campaign, not a shard or a rerun directory");
    manifest.run_count = runs;
    manifest.end_run = runs;
    io::write_manifest(paths, manifest);
    return run_campaign_directory(paths, settings, backend);
  });
}

}  // namespace breakup::campaign
