#include "io/campaign_store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>
#include <utility>

#include <toml++/toml.h>

#include "engine/record.hpp"
#include "io/campaign_layout.hpp"
#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "io/parse_integer.hpp"
#include "io/run_file.hpp"

namespace breakup::io {
namespace {

namespace fs = std::filesystem;
namespace layout = campaign_layout;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void throw_errno(const char* what, const fs::path& path) {
  throw fs::filesystem_error(what, path, std::error_code(errno, std::generic_category()));
}

void fsync_path(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw_errno("open for fsync", path);
  const int status = ::fsync(fd);
  ::close(fd);
  if (status != 0) throw_errno("fsync", path);
}

}  // namespace

void write_text_atomically(const fs::path& target, const std::string& text) {
  const fs::path path = fs::absolute(target);
  const fs::path temporary =
      path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  try {
    // POSIX write(2), so that a full disk is reported as ENOSPC (an ofstream only says it failed).
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw_errno("open", temporary);
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int error = errno;
        ::close(fd);
        errno = error;
        throw_errno("write", temporary);
      }
      written += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) {
      const int error = errno;
      ::close(fd);
      errno = error;
      throw_errno("fsync", temporary);
    }
    ::close(fd);
    fs::rename(temporary, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);  // the old file stays whole
    throw;
  }
  fsync_path(path.parent_path(), O_RDONLY | O_DIRECTORY);
}

namespace {

std::string clean_field(std::string_view text) {
  std::string cleaned(text);
  for (char& c : cleaned)
    if (c == '\t' || c == '\n' || c == '\r') c = ' ';
  return cleaned;
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t tab = line.find('\t', begin);
    fields.push_back(line.substr(begin, tab == std::string::npos ? std::string::npos : tab - begin));
    if (tab == std::string::npos) return fields;
    begin = tab + 1;
  }
}

std::string number_text(double value) {
  std::array<char, 32> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.17g", value);
  return buffer.data();
}

/// A 1-D or 2-D float64 dataset grown row block by row block: chunked, shuffled, deflated, without time
/// stamps.
class AppendableColumn {
 public:
  AppendableColumn(const H5Group& group, const std::string& name, std::size_t width)
      : width_(width), file_(group.file()), path_(group.path() + "/" + name) {
    const int rank = width == 1 ? 1 : 2;
    const std::array<hsize_t, 2> dims{0, width};
    const std::array<hsize_t, 2> max_dims{H5S_UNLIMITED, width};
    H5Dataspace space(H5Screate_simple(rank, dims.data(), max_dims.data()));
    H5PropertyList dcpl(H5Pcreate(H5P_DATASET_CREATE));
    const std::array<hsize_t, 2> chunk{std::max<hsize_t>(1, kH5ChunkTargetBytes / (8 * width)), width};
    if (space.id() < 0 || dcpl.id() < 0 || H5Pset_chunk(dcpl.id(), rank, chunk.data()) < 0 ||
        H5Pset_shuffle(dcpl.id()) < 0 || H5Pset_deflate(dcpl.id(), kH5DeflateLevel) < 0 ||
        H5Pset_obj_track_times(dcpl.id(), 0) < 0 ||
        H5Pset_attr_creation_order(dcpl.id(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED) < 0)
      throw_library_failure(file_, path_, "creating the dataset properties");
    dataset_ = H5ObjectHandle(H5Dcreate2(group.id(), name.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT,
                                         dcpl.id(), H5P_DEFAULT));
    if (dataset_.id() < 0) throw_library_failure(file_, path_, "H5Dcreate");
  }

  /// Appends rows.size() / width rows.
  void append(std::span<const double> values) {
    if (values.empty()) return;
    const hsize_t new_rows = values.size() / width_;
    const std::array<hsize_t, 2> size{rows_ + new_rows, width_};
    if (H5Dset_extent(dataset_.id(), size.data()) < 0) throw_library_failure(file_, path_, "H5Dset_extent");
    H5Dataspace file_space(H5Dget_space(dataset_.id()));
    const std::array<hsize_t, 2> start{rows_, 0};
    const std::array<hsize_t, 2> count{new_rows, width_};
    H5Dataspace memory_space(H5Screate_simple(width_ == 1 ? 1 : 2, count.data(), nullptr));
    if (file_space.id() < 0 || memory_space.id() < 0 ||
        H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) <
            0 ||
        H5Dwrite(dataset_.id(), H5T_NATIVE_DOUBLE, memory_space.id(), file_space.id(), H5P_DEFAULT,
                 values.data()) < 0)
      throw_library_failure(file_, path_, "H5Dwrite of a row block");
    rows_ += new_rows;
  }
  std::uint64_t rows() const { return rows_; }

 private:
  std::size_t width_;
  std::string file_;
  std::string path_;
  H5ObjectHandle dataset_;
  hsize_t rows_ = 0;
};

/// The /bodies/<body> group being assembled: one appendable column per body sample field and the run offsets.
struct BodyColumns {
  std::vector<AppendableColumn> fields;
  std::vector<std::int64_t> run_offset;  ///< [N+1]
};

void append_track(BodyColumns& body, const engine::BodyTrack& track) {
  const std::size_t row_width = engine::body_sample_width();
  const std::size_t samples = track.sample_count();
  std::vector<double> column;
  std::size_t offset = 0;
  for (std::size_t f = 0; f < engine::kBodySampleFields.size(); ++f) {
    const auto width = static_cast<std::size_t>(engine::kBodySampleFields[f].width);
    column.resize(samples * width);
    for (std::size_t row = 0; row < samples; ++row)
      for (std::size_t j = 0; j < width; ++j)
        column[row * width + j] = track.rows[row * row_width + offset + j];
    body.fields[f].append(column);
    offset += width;
  }
}

/// Per-run scalar results of a completed run (docs/campaign.md lists them).
void collect_scalars(const engine::RunRecord& record, std::uint64_t run, std::uint64_t run_count,
                     std::map<std::string, std::vector<double>>& scalars) {
  const auto set = [&](const std::string& name, double value) {
    auto [entry, inserted] = scalars.try_emplace(name);
    if (inserted) entry->second.assign(run_count, kNaN);
    if (std::isnan(entry->second[run])) entry->second[run] = value;
  };
  const std::size_t width = engine::body_sample_width();
  for (const engine::BodyTrack& track : record.bodies) {
    const std::size_t samples = track.sample_count();
    if (samples == 0) continue;
    const auto at = [&](std::size_t row, std::string_view field) {
      return track.rows[row * width + engine::body_sample_offset(field)];
    };
    for (std::string_view field :
         {"t_s", "altitude_m", "latitude_deg", "longitude_deg", "speed_m_s", "mass_kg", "temperature_K"})
      set("final_" + std::string(field) + "__" + track.name, at(samples - 1, field));
    double peak_omega = 0.0, peak_heat = 0.0, peak_temperature = 0.0, peak_pressure = 0.0;
    for (std::size_t row = 0; row < samples; ++row) {
      const double* omega = track.rows.data() + row * width + engine::body_sample_offset("omega_B_rad_s");
      peak_omega =
          std::max(peak_omega, std::sqrt(omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]));
      peak_heat = std::max(peak_heat, at(row, "heat_flux_stag_W_m2"));
      peak_temperature = std::max(peak_temperature, at(row, "temperature_K"));
      peak_pressure = std::max(peak_pressure, at(row, "dynamic_pressure_Pa"));
    }
    set("peak_omega_rad_s__" + track.name, peak_omega);
    set("peak_heat_flux_W_m2__" + track.name, peak_heat);
    set("peak_temperature_K__" + track.name, peak_temperature);
    set("peak_dynamic_pressure_Pa__" + track.name, peak_pressure);
  }
  for (const engine::Event& event : record.events) {
    set("event_t_s__" + event.kind + "__" + event.body, event.t_s);
    set("event_altitude_m__" + event.kind + "__" + event.body, event.altitude_m);
  }
}

std::optional<engine::RunRecord> read_valid_run(const fs::path& path, std::uint64_t seed,
                                                std::uint64_t run_id, std::string* problem) {
  if (!fs::exists(path)) {
    if (problem != nullptr) *problem = "no run file";
    return std::nullopt;
  }
  try {
    RunFileMetadata meta;
    engine::RunRecord record = read_run_file(path, &meta);
    if (meta.campaign_seed != seed || meta.run_id != static_cast<std::int64_t>(run_id)) {
      if (problem != nullptr)
        *problem = path.string() + ": belongs to seed " + std::to_string(meta.campaign_seed) + " run " +
                   std::to_string(meta.run_id) + ", expected seed " + std::to_string(seed) + " run " +
                   std::to_string(run_id);
      return std::nullopt;
    }
    if (std::string changed = verify_run_file_digest(path); !changed.empty()) {
      if (problem != nullptr) *problem = std::move(changed);
      return std::nullopt;
    }
    // A completed run has finite samples (the engine ends a run failed_nonfinite otherwise).
    if (record.status == engine::RunStatus::completed)
      for (const engine::BodyTrack& track : record.bodies)
        for (std::size_t i = 0; i < track.rows.size(); ++i)
          if (!std::isfinite(track.rows[i])) {
            if (problem != nullptr)
              *problem = path.string() + ": /bodies/" + track.name + ": a non-finite value in sample " +
                         std::to_string(i / engine::body_sample_width()) + " of a completed run";
            return std::nullopt;
          }
    return record;
  } catch (const InputError& error) {
    if (problem != nullptr) *problem = error.what();
    return std::nullopt;
  }
}

}  // namespace

std::string_view to_string(RunOutcome outcome) {
  switch (outcome) {
    case RunOutcome::completed:
      return "completed";
    case RunOutcome::failed_nonfinite:
      return "failed_nonfinite";
    case RunOutcome::failed_step_size:
      return "failed_step_size";
    case RunOutcome::failed_capacity:
      return "failed_capacity";
    case RunOutcome::failed_interpenetration:
      return "failed_interpenetration";
    case RunOutcome::failed_embree:
      return "failed_embree";
    case RunOutcome::crashed:
      return "crashed";
    case RunOutcome::timeout:
      return "timeout";
    case RunOutcome::out_of_memory:
      return "out_of_memory";
    case RunOutcome::invalid_file:
      return "invalid_file";
    case RunOutcome::missing:
      return "missing";
  }
  return "unknown";
}

std::string run_outcome_codes() {
  std::string codes;
  for (RunOutcome outcome :
       {RunOutcome::completed, RunOutcome::failed_nonfinite, RunOutcome::failed_step_size,
        RunOutcome::failed_capacity, RunOutcome::failed_interpenetration, RunOutcome::failed_embree,
        RunOutcome::crashed, RunOutcome::timeout, RunOutcome::out_of_memory, RunOutcome::invalid_file,
        RunOutcome::missing})
    codes += (codes.empty() ? "" : ",") + std::to_string(static_cast<int>(outcome)) + "=" +
             std::string(to_string(outcome));
  return codes;
}

bool is_transient(RunOutcome outcome) {
  return outcome == RunOutcome::crashed || outcome == RunOutcome::timeout ||
         outcome == RunOutcome::out_of_memory || outcome == RunOutcome::invalid_file;
}

fs::path CampaignPaths::run_file(std::uint64_t run_id) const {
  std::array<char, 32> name{};
  std::snprintf(name.data(), name.size(), "run_%06llu.h5", static_cast<unsigned long long>(run_id));
  return runs() / name.data();
}

std::vector<FileDigest> digest_files(const std::vector<fs::path>& files) {
  std::vector<FileDigest> digests;
  digests.reserve(files.size());
  for (const fs::path& file : files) digests.push_back({file, sha256_hex(read_text_file(file))});
  return digests;
}

void write_manifest(const CampaignPaths& paths, const CampaignManifest& manifest) {
  toml::array only_runs;
  for (std::uint64_t run : manifest.only_runs) only_runs.push_back(static_cast<std::int64_t>(run));
  toml::array dependencies;
  for (const FileDigest& file : manifest.dependencies)
    dependencies.push_back(toml::table{{"path", file.path.string()}, {"sha256", file.sha256}});
  const toml::table table{
      {"schema_version", 1},
      {"campaign_file", manifest.campaign_file.string()},
      {"case_file", manifest.case_file.string()},
      {"campaign_sha256", manifest.campaign_sha256},
      {"case_sha256", manifest.case_sha256},
      {"runs", static_cast<std::int64_t>(manifest.run_count)},
      {"first_run", static_cast<std::int64_t>(manifest.first_run)},
      {"end_run", static_cast<std::int64_t>(manifest.end_run)},
      {"only_runs", only_runs},
      {"dependencies", dependencies},
  };
  toml::table written = table;
  if (!manifest.source_root.empty()) written.insert("source_root", manifest.source_root.string());
  std::ostringstream text;
  text << "# Written by breakup plan/campaign/extend: do not edit (docs/campaign.md).\n" << written << "\n";
  write_text_atomically(paths.manifest(), text.str());
}

CampaignManifest read_manifest(const CampaignPaths& paths) {
  const fs::path path = paths.manifest();
  if (!fs::is_regular_file(path))
    throw InputError(paths.root.string(), 0, 0, "", "not a campaign directory (no plan.toml)");
  toml::table table;
  try {
    table = toml::parse_file(path.string());
  } catch (const toml::parse_error& error) {
    throw InputError(path.string(), static_cast<int>(error.source().begin.line),
                     static_cast<int>(error.source().begin.column), "", std::string(error.description()));
  }
  const auto text = [&](const char* key) {
    const auto value = table[key].value<std::string>();
    if (!value) throw InputError(path.string(), 0, 0, key, "missing or not a string");
    return *value;
  };
  const auto count = [&](const char* key) {
    const auto value = table[key].value<std::int64_t>();
    if (!value || *value < 0) throw InputError(path.string(), 0, 0, key, "missing or not a count");
    return static_cast<std::uint64_t>(*value);
  };
  if (count("schema_version") != 1)
    throw InputError(path.string(), 0, 0, "schema_version", "unknown version");
  CampaignManifest manifest;
  manifest.campaign_file = text("campaign_file");
  manifest.case_file = text("case_file");
  manifest.campaign_sha256 = text("campaign_sha256");
  manifest.case_sha256 = text("case_sha256");
  manifest.run_count = count("runs");
  manifest.first_run = count("first_run");
  manifest.end_run = count("end_run");
  if (const toml::array* only = table["only_runs"].as_array())
    for (const toml::node& run : *only)
      manifest.only_runs.push_back(static_cast<std::uint64_t>(run.value_or(0)));
  if (const toml::array* dependencies = table["dependencies"].as_array())
    for (const toml::node& file : *dependencies)
      manifest.dependencies.push_back(
          {file.at_path("path").value_or(std::string()), file.at_path("sha256").value_or(std::string())});
  if (const auto root = table["source_root"].value<std::string>()) {
    manifest.source_root = *root;
    if (!manifest.source_root.is_absolute())
      throw InputError(path.string(), 0, 0, "source_root", "not an absolute path");
  }
  return manifest;
}

CampaignSpec stored_campaign(const CampaignPaths& paths, const CampaignManifest& manifest) {
  const SnapshotReads copies(paths, manifest);
  CampaignSpec spec = parse_campaign(input_copy(paths, manifest, manifest.campaign_file),
                                     read_text_file(paths.campaign_copy()));
  spec.run_count = manifest.run_count;
  return spec;
}

fs::path common_folder(const std::vector<fs::path>& files) {
  fs::path common;
  for (const fs::path& file : files) {
    const fs::path folder = file.lexically_normal().parent_path();
    if (common.empty()) {
      common = folder;
      continue;
    }
    fs::path shared;
    for (auto a = common.begin(), b = folder.begin(); a != common.end() && b != folder.end() && *a == *b;
         ++a, ++b)
      shared /= *a;
    common = shared;
  }
  return common;
}

fs::path input_copy(const CampaignPaths& paths, const CampaignManifest& manifest, const fs::path& original) {
  if (manifest.source_root.empty()) return original;
  return (paths.inputs() / original.lexically_normal().lexically_relative(manifest.source_root))
      .lexically_normal();
}

namespace {

std::map<fs::path, fs::path> copies_of(const CampaignPaths& paths, const CampaignManifest& manifest) {
  std::map<fs::path, fs::path> copies;
  if (manifest.source_root.empty()) return copies;
  copies.emplace(manifest.campaign_file.lexically_normal(),
                 input_copy(paths, manifest, manifest.campaign_file));
  copies.emplace(manifest.case_file.lexically_normal(), input_copy(paths, manifest, manifest.case_file));
  for (const FileDigest& file : manifest.dependencies)
    copies.emplace(file.path.lexically_normal(), input_copy(paths, manifest, file.path));
  return copies;
}

}  // namespace

SnapshotReads::SnapshotReads(const CampaignPaths& paths, const CampaignManifest& manifest)
    : redirect_(copies_of(paths, manifest)) {}

namespace {

/// The files of a snapshot with their planned digests: the campaign file, the case file, the dependencies.
std::vector<std::pair<FileDigest, const char*>> snapshot_files(const CampaignManifest& manifest) {
  std::vector<std::pair<FileDigest, const char*>> files{
      {{manifest.campaign_file, manifest.campaign_sha256}, "campaign"},
      {{manifest.case_file, manifest.case_sha256}, "case"}};
  for (const FileDigest& file : manifest.dependencies) files.push_back({file, "case's input"});
  return files;
}

}  // namespace

void write_input_snapshot(const CampaignPaths& paths, const CampaignManifest& manifest,
                          const std::string& campaign_text, const std::string& case_text) {
  for (const auto& [file, what] : snapshot_files(manifest)) {
    const fs::path copy = input_copy(paths, manifest, file.path);
    const std::string text = file.path == manifest.campaign_file ? campaign_text
                             : file.path == manifest.case_file   ? case_text
                                                                 : read_text_file(file.path);
    if (sha256_hex(text) != file.sha256)
      throw InputError(file.path.string(), 0, 0, "",
                       std::string("the ") + what + " file changed while " + paths.root.string() +
                           " was planned; plan again");
    fs::create_directories(copy.parent_path());
    write_text_atomically(copy, text);
  }
  verify_inputs(paths, manifest);
}

void verify_inputs(const CampaignPaths& paths, const CampaignManifest& manifest) {
  const bool snapshot = !manifest.source_root.empty();
  for (const auto& [file, what] : snapshot_files(manifest)) {
    const fs::path read = input_copy(paths, manifest, file.path);  // the original without a snapshot
    const std::string named =
        snapshot ? std::string("the campaign directory's copy of the ") + what + " file " + file.path.string()
                 : std::string("the ") + what + " file of campaign directory " + paths.root.string();
    if (!fs::is_regular_file(read))
      throw InputError(
          read.string(), 0, 0, "",
          named + " is gone; " +
              (snapshot ? "restore " + paths.inputs().string() : std::string("restore it to resume")));
    const std::string now = sha256_hex(read_text_file(read));
    if (now != file.sha256)
      throw InputError(
          read.string(), 0, 0, "",
          named + " changed since planning (SHA-256 " + file.sha256.substr(0, 12) + "..., now " +
              now.substr(0, 12) + "...): " +
              (snapshot ? std::string("the copies are the campaign's inputs and are not edited; "
                                      "restore it, or plan the changed campaign in a new directory")
                        : "restore it, or run the changed campaign in a new directory with "
                          "`breakup resume " +
                              paths.root.string() + " --new-directory NEW`"));
  }
}

std::vector<std::string> source_changes(const CampaignManifest& manifest) {
  std::vector<std::string> changes;
  for (const auto& [file, what] : snapshot_files(manifest)) {
    (void)what;
    std::error_code error;
    if (!fs::is_regular_file(file.path, error)) {
      changes.push_back(file.path.string() + " gone");
      continue;
    }
    std::string now;
    try {
      now = sha256_hex(read_text_file(file.path));
    } catch (const InputError&) {
      changes.push_back(file.path.string() + " unreadable");
      continue;
    }
    if (now != file.sha256)
      changes.push_back(file.path.string() + " changed (SHA-256 " + file.sha256.substr(0, 12) +
                        "... planned, now " + now.substr(0, 12) + "...)");
  }
  return changes;
}

std::optional<RunFileSummary> validate_run_file(const fs::path& path, std::uint64_t seed,
                                                std::uint64_t run_id, std::string* problem,
                                                RunFileCheck check) {
  if (check == RunFileCheck::attributes) {
    if (!fs::exists(path)) {
      if (problem != nullptr) *problem = "no run file";
      return std::nullopt;
    }
    try {
      const H5File file = H5File::open_read(path);
      const H5Group root = file.root();
      const auto version = root.read_attribute<std::int32_t>("schema_version");
      const auto file_seed = root.read_attribute<std::uint64_t>("campaign_seed");
      const auto file_run = root.read_attribute<std::int64_t>("run_id");
      const auto status = root.read_attribute<std::int32_t>("status_code");
      if (version != kRunFileSchemaVersion || file_seed != seed ||
          file_run != static_cast<std::int64_t>(run_id) || status < 0 ||
          status > static_cast<std::int32_t>(RunOutcome::failed_interpenetration)) {
        if (problem != nullptr)
          *problem = path.string() + ": schema " + std::to_string(version) + ", seed " +
                     std::to_string(file_seed) + ", run " + std::to_string(file_run) + ", status " +
                     std::to_string(status) + " do not match this campaign's run";
        return std::nullopt;
      }
      RunFileSummary summary{static_cast<RunOutcome>(status),
                             root.read_attribute<std::string>("message"),
                             root.read_attribute<double>("wall_time_s"),
                             {}};
      // The deepest interpenetration (docs/output.md); absent in files written before the monitor.
      const auto text = [&](std::string_view column) {
        const std::string name = std::string(kDeepestPrefix) + std::string(column);
        return root.has_attribute(name) ? root.read_attribute<std::string>(name) : std::string();
      };
      const auto number = [&](std::string_view name) {
        return root.has_attribute(name) ? root.read_attribute<double>(name) : 0.0;
      };
      summary.deepest.t_s = number(std::string(kDeepestPrefix) + "t_s");
      summary.deepest.depth_m = number("max_interpenetration_m");
      summary.deepest.body_inside = text("body_inside");
      summary.deepest.body_solid = text("body_solid");
      summary.deepest.component_solid = text("component_solid");
      return summary;
    } catch (const H5Error& error) {
      if (problem != nullptr) *problem = error.what();
      return std::nullopt;
    }
  }
  const std::optional<engine::RunRecord> record = read_valid_run(path, seed, run_id, problem);
  if (!record) return std::nullopt;
  return RunFileSummary{static_cast<RunOutcome>(record->status), record->message, record->wall_time_s,
                        record->deepest};
}

std::map<std::uint64_t, FailureHistory> read_failures(const fs::path& journal) {
  std::map<std::uint64_t, FailureHistory> failures;
  std::ifstream stream(journal, std::ios::binary);
  std::string content((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  std::size_t begin = 0;
  while (true) {
    const std::size_t newline = content.find('\n', begin);
    if (newline == std::string::npos) break;  // no line, or a torn last line
    const std::vector<std::string> fields = split_tabs(content.substr(begin, newline - begin));
    begin = newline + 1;
    if (fields.size() < 7 || fields[0] != "end") continue;
    const std::optional<std::int32_t> code = parse_whole_number<std::int32_t>(fields[3]);
    const std::optional<std::uint64_t> run = parse_whole_number<std::uint64_t>(fields[1]);
    if (!code || !run) continue;  // a garbled line: the journal is history, the run files are the truth
    try {
      const auto outcome = static_cast<RunOutcome>(*code);
      if (!is_transient(outcome)) continue;
      FailureHistory& history = failures[*run];
      ++history.attempts;
      history.last = outcome;
      history.wall_s = std::stod(fields[4]);
      history.message = fields[6];
    } catch (const std::exception&) {
      continue;  // a garbled line: the journal is history, the run files are the truth
    }
  }
  return failures;
}

Journal::Journal(const fs::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw_errno("open journal", path);
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::append(std::string line, bool sync) {
  line += '\n';
  // A line is appended whole or not at all: a short write (a full disk) is cut back off, so that the next
  // line does not continue a torn one.
  const off_t before = ::lseek(fd_, 0, SEEK_END);
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      if (before >= 0 && ::ftruncate(fd_, before) != 0) {
        // nothing more to do: the reader ignores a torn last line
      }
      errno = error;
      throw_errno("write journal", path_);
    }
    written += static_cast<std::size_t>(n);
  }
  if (sync && ::fdatasync(fd_) != 0) throw_errno("fdatasync journal", path_);
}

void Journal::start(std::uint64_t run_id, int attempt, long pid) {
  append("start\t" + std::to_string(run_id) + "\t" + std::to_string(attempt) + "\t" + std::to_string(pid),
         false);
}

void Journal::end(std::uint64_t run_id, int attempt, RunOutcome outcome, double wall_s,
                  std::string_view message) {
  // Seven fields: the sixth (empty) is reserved so that the message stays last.
  append("end\t" + std::to_string(run_id) + "\t" + std::to_string(attempt) + "\t" +
         std::to_string(static_cast<int>(outcome)) + "\t" + number_text(wall_s) + "\t" +
         std::string(to_string(outcome)) + "\t" + clean_field(message));
}

void Journal::note(std::string_view text) {
  append("note\t" + clean_field(text));
}

std::uint64_t merge_campaign(const CampaignPaths& paths, const std::string& code_version,
                             std::vector<std::string>* dropped) {
  const CampaignManifest manifest = read_manifest(paths);
  const CampaignSpec spec = stored_campaign(paths, manifest);
  const std::uint64_t n = manifest.run_count;
  const std::map<std::uint64_t, FailureHistory> failures = read_failures(paths.journal());
  const std::vector<samplers::Parameter> parameters = spec.sampler_parameters();
  const std::string campaign_text = read_text_file(paths.campaign_copy());
  const std::string case_text = read_text_file(paths.case_copy());

  const fs::path temporary =
      paths.root / ("." + std::string(layout::kFileName) + ".tmp-" + std::to_string(::getpid()));
  std::uint64_t valid_runs = 0;
  try {
    H5File file = H5File::create(temporary);
    {
      const H5Group root = file.root();
      root.write_attribute(layout::root::kSchemaVersion, kCampaignSchemaVersion);
      root.write_attribute(layout::root::kSeed, spec.seed);
      root.write_attribute(layout::root::kRng, "philox4x32-10");
      root.write_attribute(layout::root::kDesign, design_name(spec.design));
      root.write_attribute(layout::root::kRunCount, static_cast<std::int64_t>(n));
      root.write_attribute(layout::root::kCampaignText, campaign_text);
      root.write_attribute(layout::root::kCampaignSha256, manifest.campaign_sha256);
      root.write_attribute(layout::root::kCaseText, case_text);
      root.write_attribute(layout::root::kCaseSha256, manifest.case_sha256);
      root.write_attribute(layout::root::kCodeVersion, code_version);
      root.write_attribute(layout::root::kCampaignName, spec.name);

      std::vector<std::int64_t> run_id(n);
      std::vector<std::int32_t> status(n), attempts(n);
      std::vector<double> wall_s(n, 0.0);
      std::vector<std::string> message(n);
      // The deepest interpenetration of every run with a valid file (NaN and empty names otherwise).
      std::vector<double> deepest_depth(n, kNaN), deepest_t(n, kNaN);
      std::vector<std::string> deepest_inside(n), deepest_solid(n);
      std::vector<double> budget_residual(n, kNaN);
      std::vector<std::string> budget_body(n), budget_where(n);
      std::vector<std::vector<double>> inputs(parameters.size()), standard(parameters.size());
      for (std::size_t p = 0; p < parameters.size(); ++p) {
        inputs[p].reserve(n * static_cast<std::size_t>(samplers::value_width(parameters[p].distribution)));
        standard[p].reserve(n * static_cast<std::size_t>(samplers::dimension(parameters[p].distribution)));
      }
      std::map<std::string, std::vector<double>> scalars;
      const H5Group bodies_group = root.create_group(layout::bodies::kGroup);
      std::vector<std::pair<std::string, BodyColumns>> bodies;  // in order of first appearance
      std::vector<std::int64_t> event_run;
      std::vector<double> event_t, event_altitude;
      std::vector<std::string> event_kind, event_body, event_detail;

      for (std::uint64_t k = 0; k < n; ++k) {
        run_id[k] = static_cast<std::int64_t>(k);
        const std::vector<samplers::Sample> sample =
            samplers::sample_run(spec.seed, k, n, parameters, spec.design);
        for (std::size_t p = 0; p < parameters.size(); ++p) {
          inputs[p].insert(inputs[p].end(), sample[p].physical.begin(), sample[p].physical.end());
          standard[p].insert(standard[p].end(), sample[p].standard.begin(), sample[p].standard.end());
        }
        const auto failure = failures.find(k);
        const int failed_attempts = failure == failures.end() ? 0 : failure->second.attempts;
        std::string problem;
        const std::optional<engine::RunRecord> record =
            fs::exists(paths.run_file(k)) ? read_valid_run(paths.run_file(k), spec.seed, k, &problem)
                                          : std::nullopt;
        if (record) {
          ++valid_runs;
          status[k] = static_cast<std::int32_t>(record->status);
          attempts[k] = failed_attempts + 1;
          wall_s[k] = record->wall_time_s;
          message[k] = record->message;
          deepest_depth[k] = record->deepest.depth_m;
          deepest_t[k] = record->deepest.t_s;
          deepest_inside[k] = record->deepest.body_inside;
          deepest_solid[k] = record->deepest.body_solid;
          budget_residual[k] = 0.0;
          for (const engine::BodyTrack& track : record->bodies) {
            const engine::TrackBudgetCheck check = engine::check_budgets(track);
            const auto [part, worst] = check.worst();
            if (!(worst->relative > budget_residual[k])) continue;
            budget_residual[k] = worst->relative;
            budget_body[k] = track.name;
            char where[160];
            std::snprintf(where, sizeof where, "%.*s at t = %.3f s%s%.*s", static_cast<int>(part.size()),
                          part.data(), worst->t_s, worst->source.empty() ? "" : ", most changed: ",
                          static_cast<int>(worst->source.size()), worst->source.data());
            budget_where[k] = where;
          }
          for (const engine::Event& event : record->events) {
            event_run.push_back(static_cast<std::int64_t>(k));
            event_t.push_back(event.t_s);
            event_altitude.push_back(event.altitude_m);
            event_kind.push_back(event.kind);
            event_body.push_back(event.body);
            event_detail.push_back(event.detail);
          }
        } else if (!problem.empty()) {
          if (dropped != nullptr) dropped->push_back(problem);
          status[k] = static_cast<std::int32_t>(RunOutcome::invalid_file);
          attempts[k] = failed_attempts;
          message[k] = problem;
        } else if (failure != failures.end()) {
          status[k] = static_cast<std::int32_t>(failure->second.last);
          attempts[k] = failed_attempts;
          wall_s[k] = failure->second.wall_s;
          message[k] = failure->second.message;
        } else {
          status[k] = static_cast<std::int32_t>(RunOutcome::missing);
        }
        const bool completed = record && record->status == engine::RunStatus::completed;
        if (completed) {
          collect_scalars(*record, k, n, scalars);
          for (const engine::BodyTrack& track : record->bodies) {
            auto found = std::find_if(bodies.begin(), bodies.end(),
                                      [&](const auto& body) { return body.first == track.name; });
            if (found == bodies.end()) {
              const H5Group group = bodies_group.create_group(track.name);
              BodyColumns columns;
              for (const auto& field : engine::kBodySampleFields)
                columns.fields.emplace_back(group, std::string(field.name),
                                            static_cast<std::size_t>(field.width));
              columns.run_offset.assign(n + 1, 0);
              bodies.emplace_back(track.name, std::move(columns));
              found = std::prev(bodies.end());
            }
            append_track(found->second, track);
          }
        }
        for (auto& [name, columns] : bodies)
          columns.run_offset[k + 1] = static_cast<std::int64_t>(columns.fields.front().rows());
      }

      const H5Group runs = root.create_group(layout::runs::kGroup);
      runs.write_dataset(layout::runs::kRunId, run_id, H5Extent{n, 0});
      runs.write_dataset(layout::runs::kStatus, status, H5Extent{n, 0})
          .write_attribute(layout::runs::kStatusCodes, run_outcome_codes());
      runs.write_dataset(layout::runs::kAttempts, attempts, H5Extent{n, 0});
      runs.write_dataset(layout::runs::kWallTime, wall_s, H5Extent{n, 0}).write_attribute(layout::kUnit, "s");
      runs.write_strings(layout::runs::kMessage, message);
      runs.write_dataset(layout::runs::kMaxInterpenetration, deepest_depth, H5Extent{n, 0})
          .write_attribute(layout::kUnit, "m");
      runs.write_dataset(layout::runs::kDeepestTime, deepest_t, H5Extent{n, 0})
          .write_attribute(layout::kUnit, "s");
      runs.write_strings(layout::runs::kDeepestBodyInside, deepest_inside);
      runs.write_strings(layout::runs::kDeepestBodySolid, deepest_solid);
      runs.write_dataset(layout::runs::kBudgetResidual, budget_residual, H5Extent{n, 0})
          .write_attribute(layout::kUnit, "1");
      runs.write_strings(layout::runs::kBudgetResidualBody, budget_body);
      runs.write_strings(layout::runs::kBudgetResidualWhere, budget_where);

      const H5Group inputs_group = root.create_group(layout::inputs::kGroup);
      const H5Group standard_group = root.create_group(layout::inputs::kStandardGroup);
      for (std::size_t p = 0; p < parameters.size(); ++p) {
        const auto width = static_cast<std::size_t>(samplers::value_width(parameters[p].distribution));
        const auto dimension = static_cast<std::size_t>(samplers::dimension(parameters[p].distribution));
        const H5Dataset physical =
            inputs_group.write_dataset(parameters[p].name, inputs[p], H5Extent{n, width == 1 ? 0 : width});
        physical.write_attribute(layout::kUnit, spec.parameters[p].unit);
        physical.write_attribute(layout::inputs::kTarget, spec.parameters[p].target);
        standard_group
            .write_dataset(parameters[p].name, standard[p], H5Extent{n, dimension == 1 ? 0 : dimension})
            .write_attribute(layout::kUnit, "1");
      }

      for (auto& [name, columns] : bodies) {
        const H5Group group = bodies_group.open_group(name);
        for (const auto& field : engine::kBodySampleFields) {
          const H5Dataset dataset = group.open_dataset(field.name);
          dataset.write_attribute(layout::kUnit, field.unit);
          dataset.write_attribute(layout::bodies::kDescription, field.description);
        }
        columns.fields.clear();
        group.write_dataset(layout::bodies::kRunOffset, columns.run_offset, H5Extent{n + 1, 0});
      }

      const H5Group events = root.create_group(layout::events::kGroup);
      events.write_dataset(layout::events::kRunId, event_run, H5Extent{event_run.size(), 0});
      events.write_dataset(layout::events::kTime, event_t, H5Extent{event_t.size(), 0})
          .write_attribute(layout::kUnit, "s");
      events.write_dataset(layout::events::kAltitude, event_altitude, H5Extent{event_altitude.size(), 0})
          .write_attribute(layout::kUnit, "m");
      events.write_strings(layout::events::kKind, event_kind);
      events.write_strings(layout::events::kBody, event_body);
      events.write_strings(layout::events::kDetail, event_detail);

      const H5Group scalars_group = root.create_group(layout::scalars::kGroup);
      for (const auto& [name, values] : scalars) scalars_group.write_dataset(name, values, H5Extent{n, 0});
    }
    file.close();
    fsync_path(temporary, O_RDONLY);
    fs::rename(temporary, paths.store());
    fsync_path(paths.root, O_RDONLY | O_DIRECTORY);
  } catch (const H5Error& error) {
    // Named as the store the user knows, not as its temporary replacement.
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw H5Error(paths.store().string(), error.object, error.reason);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  return valid_runs;
}

std::map<RunOutcome, std::uint64_t> store_outcomes(const CampaignPaths& paths) {
  std::map<RunOutcome, std::uint64_t> counts;
  if (!fs::exists(paths.store())) return counts;
  try {
    const H5File file = H5File::open_read(paths.store());
    const H5Group runs = file.root().open_group(layout::runs::kGroup);
    for (const std::int32_t status : runs.open_dataset(layout::runs::kStatus).read_int32())
      ++counts[static_cast<RunOutcome>(status)];
  } catch (const std::exception& error) {
    throw InputError(
        paths.store().string(), 0, 0, "/runs/status",
        std::string("unreadable (") + error.what() + "); run `breakup merge " + paths.root.string() + "`");
  }
  return counts;
}

void export_csv(const CampaignPaths& paths, const fs::path& output) {
  const H5File file = H5File::open_read(paths.store());
  const H5Group root = file.root();
  const H5Group runs = root.open_group(layout::runs::kGroup);
  const std::vector<std::int64_t> run_id = runs.open_dataset(layout::runs::kRunId).read_int64();
  const std::vector<std::int32_t> status = runs.open_dataset(layout::runs::kStatus).read_int32();
  const std::vector<std::int32_t> attempts = runs.open_dataset(layout::runs::kAttempts).read_int32();
  struct Column {
    std::string header;
    std::vector<double> values;
    std::size_t width;
  };
  std::vector<Column> columns;
  for (const std::string_view group_name : {layout::inputs::kGroup, layout::scalars::kGroup}) {
    if (!root.contains(group_name)) continue;
    const H5Group group = root.open_group(group_name);
    for (const std::string& name : group.child_names()) {
      const H5Dataset dataset = group.open_dataset(name);
      const std::size_t width = std::max<std::size_t>(dataset.extent().columns, 1);
      columns.push_back({name, dataset.read_doubles(), width});
    }
  }
  // A damaged store (bit flips, a truncated copy) must not be read past its ends.
  const std::string store = paths.store().string();
  if (status.size() != run_id.size() || attempts.size() != run_id.size())
    throw H5Error(store, "/" + std::string(layout::runs::kGroup),
                  "status and attempts have " + std::to_string(status.size()) + " and " +
                      std::to_string(attempts.size()) + " rows for " + std::to_string(run_id.size()) +
                      " run ids");
  for (const Column& column : columns)
    if (column.values.size() != run_id.size() * column.width)
      throw H5Error(store, column.header,
                    std::to_string(column.values.size()) + " values for " + std::to_string(run_id.size()) +
                        " runs of width " + std::to_string(column.width));
  std::ostringstream text;
  text << "run_id,status,attempts";
  for (const Column& column : columns) {
    if (column.width == 1) {
      text << "," << column.header;
    } else {
      for (std::size_t j = 0; j < column.width; ++j) text << "," << column.header << "_" << j;
    }
  }
  text << "\n";
  for (std::size_t k = 0; k < run_id.size(); ++k) {
    text << run_id[k] << "," << to_string(static_cast<RunOutcome>(status[k])) << "," << attempts[k];
    for (const Column& column : columns)
      for (std::size_t j = 0; j < column.width; ++j) {
        const double value = column.values[k * column.width + j];
        text << "," << (std::isnan(value) ? std::string() : number_text(value));
      }
    text << "\n";
  }
  write_text_atomically(fs::absolute(output), text.str());
}

}  // namespace breakup::io
