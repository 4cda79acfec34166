#pragma once
// The single-run output file run.h5. Schema (documented in docs/output.md):
//   /             attributes: schema, provenance, status, counters
//   /bodies/<name>/<field>   one dataset per engine::kBodySampleFields entry, with `unit` and `description`
//   /events/<column>         one 1-D dataset per kEventNumberColumns / kEventTextColumns entry
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "engine/record.hpp"

namespace breakup::io {

/// Version of the run.h5 layout, stored in the root attribute `schema_version`.
inline constexpr std::int32_t kRunFileSchemaVersion = 2;

/// Provenance stored with a run's results.
struct RunFileMetadata {
  std::string case_name;
  std::string case_path;
  std::string case_text;     ///< the case file's text, verbatim
  std::string code_version;  ///< e.g. "0.1.0+<git sha>"
  std::uint64_t campaign_seed = 0;
  std::int64_t run_id = -1;  ///< -1 when the run is not part of a campaign
};

/// A float64 column of /events.
struct EventNumberColumn {
  std::string_view name;
  std::string_view unit;
  std::string_view description;
  double engine::Event::*member;
};

/// A fixed-length string column of /events.
struct EventTextColumn {
  std::string_view name;
  std::string_view description;
  std::string engine::Event::*member;
};

inline constexpr std::array<EventNumberColumn, 2> kEventNumberColumns{{
    {"t_s", "s", "flight time of the event", &engine::Event::t_s},
    {"altitude_m", "m", "WGS-84 geodetic height of the body concerned", &engine::Event::altitude_m},
}};

inline constexpr std::array<EventTextColumn, 3> kEventTextColumns{{
    {"kind", "what happened: termination, demise, fragmentation, ...", &engine::Event::kind},
    {"body", "name of the body concerned", &engine::Event::body},
    {"detail", "free text", &engine::Event::detail},
}};

/// Writes `path` (normally DIR/run.h5) atomically: the content goes to DIR/.run.h5.tmp-<pid>, which is
/// closed, fsynced and renamed over `path`, then DIR is fsynced. On any failure the temporary file is removed
/// and nothing appears at `path`. Throws H5Error (HDF5 failure, invalid body name) or
/// std::filesystem::filesystem_error.
void write_run_file(const std::filesystem::path& path, const engine::RunRecord& record,
                    const RunFileMetadata& meta);

/// Reads a file written by write_run_file; fills `meta` when given. Throws InputError (file, key = object
/// path inside the file) when it is missing, truncated, of another schema version, or lacks or misshapes a
/// dataset or attribute.
engine::RunRecord read_run_file(const std::filesystem::path& path, RunFileMetadata* meta = nullptr);

}  // namespace breakup::io
