#pragma once
// A campaign directory on disk (layout in docs/campaign.md) and its single-writer store DIR/campaign.h5
// (schema agreed in docs/campaign.md): the manifest, run-file validation, the journal's failure history, the
// merge and the CSV export.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/record.hpp"
#include "io/campaign_file.hpp"
#include "io/campaign_layout.hpp"
#include "io/case_file.hpp"

namespace breakup::io {

/// Version of the campaign.h5 layout (root attribute `schema_version`).
inline constexpr std::int32_t kCampaignSchemaVersion = 1;

/// /runs/status codes: engine::RunStatus values 0..4 for runs that produced a file, then the farm's outcomes.
enum class RunOutcome : std::int32_t {
  completed = 0,
  failed_nonfinite = 1,
  failed_step_size = 2,
  failed_capacity = 3,
  failed_interpenetration = 4,  ///< bodies inside each other beyond collision.max_interpenetration_m
  failed_embree = 5,            ///< Embree reported a device or scene error (the flow shadows are unknown)
  crashed = 10,                 ///< the worker died by a signal or exited with an unexpected code
  timeout = 11,                 ///< killed after the per-run timeout
  out_of_memory = 12,           ///< the worker ran out of its memory limit
  invalid_file = 13,            ///< the worker reported success but its run file did not validate
  missing = 14,                 ///< never ran (not yet dispatched, or dispatch halted)
};

/// "0=completed,1=failed_nonfinite,...": the `codes` attribute of /runs/status.
std::string run_outcome_codes();
std::string_view to_string(RunOutcome outcome);
/// Farm outcomes (crashed, timeout, out_of_memory, invalid_file) are retried; simulation outcomes are not.
bool is_transient(RunOutcome outcome);

/// A file and the SHA-256 of its bytes.
struct FileDigest {
  std::filesystem::path path;  ///< absolute
  std::string sha256;
  bool operator==(const FileDigest&) const = default;
};

/// DIR/plan.toml: what a campaign directory holds and where its inputs came from.
struct CampaignManifest {
  std::filesystem::path campaign_file;  ///< the original campaign file, absolute
  std::filesystem::path case_file;      ///< the original case file, absolute
  std::string campaign_sha256;          ///< of the copy DIR/campaign.toml
  std::string case_sha256;              ///< of the copy DIR/case.toml
  std::uint64_t run_count = 0;          ///< [1] N (breakup extend raises it above the campaign file's `runs`)
  std::uint64_t first_run = 0;          ///< [1] this directory's slice of run ids: [first_run, end_run)
  std::uint64_t end_run = 0;            ///< [1] exclusive; N for a whole campaign
  std::vector<std::uint64_t> only_runs;  ///< when not empty, only these run ids (breakup rerun)
  std::vector<FileDigest> dependencies;  ///< the case's materials, meshes and tables (io::case_dependencies)
  /// The deepest folder holding the campaign file, the case file and every dependency, absolute: DIR/inputs
  /// mirrors the tree below it (input_copy). Empty in a directory planned before the snapshot existed, which
  /// runs from the original files.
  std::filesystem::path source_root;
};

/// The digests of `files` (io::case_dependencies of a case); InputError naming a file that is unreadable.
std::vector<FileDigest> digest_files(const std::vector<std::filesystem::path>& files);

/// Paths inside a campaign directory.
struct CampaignPaths {
  std::filesystem::path root;
  std::filesystem::path manifest() const { return root / "plan.toml"; }
  std::filesystem::path campaign_copy() const { return root / "campaign.toml"; }
  std::filesystem::path case_copy() const { return root / "case.toml"; }
  std::filesystem::path store() const { return root / campaign_layout::kFileName; }
  std::filesystem::path journal() const { return root / "journal"; }
  std::filesystem::path progress() const { return root / "progress.json"; }
  std::filesystem::path lock() const { return root / ".lock"; }
  std::filesystem::path runs() const { return root / "runs"; }
  std::filesystem::path logs() const { return root / "logs"; }
  /// The snapshot of the inputs: the campaign file, the case file and its dependencies, at their places
  /// relative to CampaignManifest::source_root (input_copy).
  std::filesystem::path inputs() const { return root / "inputs"; }
  /// DIR/runs/run_<k:06d>.h5
  std::filesystem::path run_file(std::uint64_t run_id) const;
};

/// Writes `text` to `path` atomically: a hidden temporary in the same folder, fsync, rename, folder fsync.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

/// Writes DIR/plan.toml atomically (temporary + fsync + rename).
void write_manifest(const CampaignPaths& paths, const CampaignManifest& manifest);
/// Reads DIR/plan.toml; InputError when missing or malformed (not a campaign directory).
CampaignManifest read_manifest(const CampaignPaths& paths);

/// The campaign of a directory, parsed from its copy DIR/campaign.toml (no access to the original files),
/// with run_count from the manifest; its case_path is the snapshot's case (input_copy).
CampaignSpec stored_campaign(const CampaignPaths& paths, const CampaignManifest& manifest);

/// The deepest folder that holds every one of `files` (absolute, lexically normal).
std::filesystem::path common_folder(const std::vector<std::filesystem::path>& files);

/// Where the directory keeps its copy of `original` (the campaign file, the case file or one of
/// manifest.dependencies): DIR/inputs/<original relative to manifest.source_root>. The case's relative
/// references (meshes, tables, the materials.toml found in a parent folder) resolve among the copies as they
/// did among the originals. `original` itself when the directory has no snapshot (no source_root).
std::filesystem::path input_copy(const CampaignPaths& paths, const CampaignManifest& manifest,
                                 const std::filesystem::path& original);

/// While alive, the case and campaign readers read the snapshot's copy of every original named by absolute
/// path (io::InputRedirect from each original to its input_copy); nothing without a snapshot. Relative
/// references need no redirect: they resolve among the copies.
class SnapshotReads {
 public:
  SnapshotReads(const CampaignPaths& paths, const CampaignManifest& manifest);

 private:
  InputRedirect redirect_;
};

/// Writes the snapshot DIR/inputs: `campaign_text` and `case_text` (the bytes the manifest's digests were
/// taken of) and a copy of every dependency, each written atomically, then checks every copy against its
/// planned SHA-256 (InputError naming the original when it changed while planning). Needs source_root.
void write_input_snapshot(const CampaignPaths& paths, const CampaignManifest& manifest,
                          const std::string& campaign_text, const std::string& case_text);

/// Throws InputError naming the file unless every input the directory runs from is there with its planned
/// SHA-256: the copies in DIR/inputs (editing them would change runs already made), or, in a directory
/// planned before snapshots (no source_root), the originals.
void verify_inputs(const CampaignPaths& paths, const CampaignManifest& manifest);

/// How the original files differ from what was planned, one entry per file ("PATH changed (SHA-256
/// 1a2b3c4d5e6f... planned, now ...)", "PATH gone"); empty when none changed.
std::vector<std::string> source_changes(const CampaignManifest& manifest);

/// What a run file says, once validated.
struct RunFileSummary {
  RunOutcome outcome = RunOutcome::missing;
  std::string message;
  double wall_s = 0.0;  ///< [s] the run's wall time
  /// The deepest interpenetration of the run (engine::RunRecord::deepest; zeros and empty names when none,
  /// and in a run file written before the monitor existed).
  engine::Interpenetration deepest;
};

/// How much of a run file validate_run_file reads.
enum class RunFileCheck {
  full,        ///< every dataset (resume, merge)
  attributes,  ///< open (HDF5 rejects a truncated file) and the root attributes: the driver's check per
               ///< attempt
};

/// Reads and checks DIR/runs/run_<k>.h5 (schema version, seed, run id, status; with `full` every dataset).
/// Returns nullopt and sets `problem` when it is absent or invalid.
std::optional<RunFileSummary> validate_run_file(const std::filesystem::path& path, std::uint64_t seed,
                                                std::uint64_t run_id, std::string* problem = nullptr,
                                                RunFileCheck check = RunFileCheck::full);

/// The history of failed attempts from the journal (a torn last line is ignored). Only runs with journaled
/// failures appear: the map stays small however many runs succeed.
struct FailureHistory {
  int attempts = 0;  ///< failed attempts recorded
  RunOutcome last = RunOutcome::missing;
  std::string message;
  double wall_s = 0.0;  ///< [s] of the last failed attempt
};
std::map<std::uint64_t, FailureHistory> read_failures(const std::filesystem::path& journal);

/// DIR/journal: one tab-separated line per event, appended and fsynced line by line (docs/campaign.md):
///   start <run> <attempt> <pid> | end <run> <attempt> <status code> <wall_s> <message> | note <text>
class Journal {
 public:
  explicit Journal(const std::filesystem::path& path);  ///< opens for appending, creating it
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  void start(std::uint64_t run_id, int attempt, long pid);  ///< not fsynced: the next end line carries it
  void end(std::uint64_t run_id, int attempt, RunOutcome outcome, double wall_s, std::string_view message);
  void note(std::string_view text);

 private:
  void append(std::string line, bool sync = true);
  std::filesystem::path path_;
  int fd_ = -1;
};

/// Rebuilds DIR/campaign.h5 from the manifest, the campaign copy, the journal and the run files, in run-id
/// order (independent of completion order and worker count), written to a temporary and renamed. Returns the
/// number of runs with a valid run file. Each run file that exists but is not valid (unreadable, another
/// run's, its content digest changed, non-finite samples in a completed run) counts as invalid_file and, when
/// `dropped` is given, is named there with the reason.
std::uint64_t merge_campaign(const CampaignPaths& paths, const std::string& code_version,
                             std::vector<std::string>* dropped = nullptr);

/// DIR/campaign.csv (or `output`): run_id, status, attempts, every input column, every /scalars column, from
/// campaign.h5. Numbers round-trip exactly.
/// What DIR/campaign.h5 /runs/status holds: the count of each outcome over its runs (empty without a store).
/// Throws InputError naming the store when it cannot be read.
std::map<RunOutcome, std::uint64_t> store_outcomes(const CampaignPaths& paths);

void export_csv(const CampaignPaths& paths, const std::filesystem::path& output);

}  // namespace breakup::io
