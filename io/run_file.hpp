#pragma once
// The single-run output file run.h5. Schema (documented in docs/output.md):
//   /             attributes: schema, provenance, status, counters
//   /bodies/<name>/<field>   one dataset per engine::kBodySampleFields entry, with `unit` and `description`
//   /bodies/<name>/segments/ t_start_s [k], com_in_vehicle_m [k,3], components [k] (newline-joined names)
//   /events/<column>         one 1-D dataset per kEventNumberColumns / kEventTextColumns entry
//   /interpenetration/<column>  one row per monitor finding (kInterpenetrationNumberColumns, ...TextColumns,
//                               vertex_F_m [m,3]), written with 0 rows when there is none
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "engine/record.hpp"

namespace breakup::io {

/// Version of the run.h5 layout, stored in the root attribute `schema_version`.
inline constexpr std::int32_t kRunFileSchemaVersion = 4;  // 3: the energy budget, 4: the angular momentum

/// Provenance stored with a run's results.
struct RunFileMetadata {
  std::string case_name;
  std::string case_path;
  std::string case_text;     ///< the case file's text, verbatim
  std::string code_version;  ///< e.g. "0.1.0+<git sha>"
  std::uint64_t campaign_seed = 0;
  std::int64_t run_id = -1;  ///< -1 when the run is not part of a campaign
};

/// A float64 column of a table of `Row`s (/events, /interpenetration): one member of each row.
template <class Row>
struct NumberColumn {
  std::string_view name;
  std::string_view unit;
  std::string_view description;
  double Row::*member;
};

/// A fixed-length string column of a table of `Row`s.
template <class Row>
struct TextColumn {
  std::string_view name;
  std::string_view description;
  std::string Row::*member;
};

using EventNumberColumn = NumberColumn<engine::Event>;
using EventTextColumn = TextColumn<engine::Event>;

inline constexpr std::array<EventNumberColumn, 2> kEventNumberColumns{{
    {"t_s", "s", "flight time of the event", &engine::Event::t_s},
    {"altitude_m", "m", "WGS-84 geodetic height of the body concerned", &engine::Event::altitude_m},
}};

inline constexpr std::array<EventTextColumn, 3> kEventTextColumns{{
    {"kind", "what happened: termination, demise, fragmentation, ...", &engine::Event::kind},
    {"body", "name of the body concerned", &engine::Event::body},
    {"detail", "free text", &engine::Event::detail},
}};

/// The columns of /interpenetration (each also a root attribute of the deepest row).
using InterpenetrationNumberColumn = NumberColumn<engine::Interpenetration>;
using InterpenetrationTextColumn = TextColumn<engine::Interpenetration>;

inline constexpr std::array<InterpenetrationNumberColumn, 2> kInterpenetrationNumberColumns{{
    {"t_s", "s", "flight time of the monitor check", &engine::Interpenetration::t_s},
    {"depth_m", "m", "distance of the deepest vertex of body_inside to the surface of component_solid",
     &engine::Interpenetration::depth_m},
}};

inline constexpr std::array<InterpenetrationTextColumn, 3> kInterpenetrationTextColumns{{
    {"body_inside", "the body whose vertex lies inside the other", &engine::Interpenetration::body_inside},
    {"body_solid", "the body whose closed collision solid holds that vertex",
     &engine::Interpenetration::body_solid},
    {"component_solid", "the component of body_solid that holds it",
     &engine::Interpenetration::component_solid},
}};

/// The group of a body's segments, /bodies/<name>/segments, and the interpenetration table.
inline constexpr std::string_view kSegmentsGroup = "segments";
inline constexpr std::string_view kInterpenetrationGroup = "interpenetration";
/// The /interpenetration vertex column ([m,3]) and the deepest's root attribute ([3]).
inline constexpr std::string_view kInterpenetrationVertexColumn = "vertex_F_m";
/// Prefix of the root attributes of RunRecord::deepest: `deepest_interpenetration_<column>`.
inline constexpr std::string_view kDeepestPrefix = "deepest_interpenetration_";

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

/// Root attributes that run_file_digest leaves out: provenance that legitimately differs between two runs of
/// the same case with the same code (docs/output.md "Content digest" says why, one by one).
inline constexpr std::array<std::string_view, 7> kDigestExcludedRootAttributes{
    "code_version",  "case_path",        "wall_time_s",   "aero_time_s",
    "shadow_time_s", "collision_time_s", "content_sha256"};

/// Root attribute holding run_file_digest of the file as written (write_run_file), checked by
/// verify_run_file_digest.
inline constexpr std::string_view kContentDigestAttribute = "content_sha256";

/// SHA-256 (64 lower-case hex digits) of a run file's content: every group, dataset and attribute, visited
/// in name order, each as its path, type (class, size, sign), shape and stored bytes, except the root
/// attributes of kDigestExcludedRootAttributes. Independent of the HDF5 storage (chunking, compression,
/// object addresses), so equal results give equal digests. Throws InputError naming the file and object.
std::string run_file_digest(const std::filesystem::path& path);

/// Empty when `path`'s stored content_sha256 equals its run_file_digest (or when it has none, as older
/// files), else what differs: a value changed after the file was written (a flipped bit, an edit).
std::string verify_run_file_digest(const std::filesystem::path& path);

}  // namespace breakup::io
