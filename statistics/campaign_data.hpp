#pragma once
// Reading DIR/campaign.h5 for the statistics (layout: io/campaign_layout.hpp): the root attributes and run
// status of a campaign, and the recorded columns of one body streamed a batch of runs at a time.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/record.hpp"
#include "io/hdf5.hpp"
#include "statistics/statistics.hpp"

namespace breakup::statistics {

/// The parts of campaign.h5 every statistic needs.
struct CampaignData {
  io::H5File file;
  std::size_t runs = 0;
  std::uint64_t seed = 0;
  std::string campaign_text;
  std::vector<std::int32_t> status;  ///< /runs/status, io::RunOutcome codes
  std::vector<std::string> bodies;   ///< the groups of /bodies, empty when no run recorded a body
};

/// Opens campaign.h5 (read-only or for writing /stats) and reads its root attributes, /runs/status and the
/// body names. Throws io::H5Error when /runs/status does not hold run_count entries.
CampaignData open_campaign(const std::filesystem::path& path, bool writable);

namespace detail {
/// The index of engine::kBodySampleFields' field `name` (the /bodies/<body>/<field> columns); not a constant
/// expression for another name, so a field renamed in the engine stops the build here.
constexpr std::size_t sample_field(std::string_view name) {
  for (std::size_t i = 0; i < engine::kBodySampleFields.size(); ++i)
    if (engine::kBodySampleFields[i].name == name) return i;
  throw "not a field of engine::kBodySampleFields";
}
}  // namespace detail

/// The recorded columns of one body, streamed a batch of runs at a time by hyperslab reads (the rows of run k
/// are offsets[k] .. offsets[k+1]-1); memory holds one batch, whatever the number of runs. Not thread-safe:
/// the caller serialises every HDF5 call, including construction and destruction.
class BodyReader {
 public:
  /// The columns of /bodies/<name>; the position and velocity vectors only `with_vectors` (the pair
  /// quantities). Throws io::H5Error when a column's size disagrees with run_offset.
  BodyReader(const io::H5Group& bodies, const std::string& name, std::size_t runs, bool with_vectors);

  /// The first run after `first` whose batch [first, end) stays within `budget_rows` rows (at least one run).
  std::size_t batch_end(std::size_t first, std::size_t budget_rows) const;

  /// Reads runs first .. end - 1 into the batch buffers.
  void load(std::size_t first, std::size_t end);

  /// The track of a run of the loaded batch.
  TrackView view(std::size_t run) const;

  /// [1] doubles per sample of the columns read
  std::size_t row_width() const;

 private:
  enum class Field : std::size_t {
    t_s,
    altitude_m,
    latitude_deg,
    longitude_deg,
    speed_m_s,
    r_BF_F_m,
    v_BF_F_m_s,
    q_FB_wxyz,
    omega_B_rad_s,
    drag_N,
    heat_flux_stag_W_m2,
    heat_flux_max_W_m2,
    temperature_K,
    mass_kg,
  };
  /// The engine's sample field (engine::kBodySampleFields, the /bodies/<body>/<field> columns) read into a
  /// TrackView member.
  struct FieldSpec {
    std::size_t sample_field;  // index into engine::kBodySampleFields
    bool vector;               // read only for the pair quantities
  };
  static constexpr std::array<FieldSpec, 14> kFields{{{detail::sample_field("t_s"), false},
                                                      {detail::sample_field("altitude_m"), false},
                                                      {detail::sample_field("latitude_deg"), false},
                                                      {detail::sample_field("longitude_deg"), false},
                                                      {detail::sample_field("speed_m_s"), false},
                                                      {detail::sample_field("r_BF_F_m"), true},
                                                      {detail::sample_field("v_BF_F_m_s"), true},
                                                      {detail::sample_field("q_FB_wxyz"), false},
                                                      {detail::sample_field("omega_B_rad_s"), false},
                                                      {detail::sample_field("drag_N"), false},
                                                      {detail::sample_field("heat_flux_stag_W_m2"), false},
                                                      {detail::sample_field("heat_flux_max_W_m2"), false},
                                                      {detail::sample_field("temperature_K"), false},
                                                      {detail::sample_field("mass_kg"), false}}};
  static constexpr std::size_t width(std::size_t f) {
    return static_cast<std::size_t>(engine::kBodySampleFields[kFields[f].sample_field].width);
  }
  static constexpr std::string_view field_name(std::size_t f) {
    return engine::kBodySampleFields[kFields[f].sample_field].name;
  }
  struct Column {
    std::optional<io::H5Dataset> dataset;
    std::vector<double> values;
  };
  io::H5Group group_;
  std::vector<std::int64_t> offsets_;
  std::array<Column, kFields.size()> columns_;
  std::size_t first_row_ = 0;
};

/// Rows of a body's read batch: an eighth of the memory budget of the pass (the rest holds band values).
std::size_t batch_rows(const BodyReader& body, std::size_t budget_bytes);

/// The prefix of a track selector that names "the body holding component X at each time"
/// (docs/statistics.md).
inline constexpr std::string_view kComponentPrefix = "component:";

/// Whether `selector` is `component:X`.
bool is_component_selector(std::string_view selector);

/// The /bodies names a track selector reads: a body name itself (when in `bodies`), or for `component:X`
/// every body whose name has X as one of its '+'-joined parts, in `bodies` order. Empty when none.
std::vector<std::string> track_bodies(const std::vector<std::string>& bodies, const std::string& selector);

/// The track of a selector (track_bodies) streamed like BodyReader: one body's columns as they are, or, for a
/// component, per run the tracks of the bodies holding it stitched in time order: the bodies with samples in
/// the run sorted by their first time, each cut before the next one's first time (at a split the parent's
/// last sample and the child's first share the split instant; the child's is kept). Not thread-safe, as
/// BodyReader.
class TrackReader {
 public:
  /// Throws io::H5Error (BodyReader); `names` not empty.
  TrackReader(const io::H5Group& bodies, const std::vector<std::string>& names, std::size_t runs,
              bool with_vectors);

  /// As BodyReader::batch_end; a stitched track's batch holds its bodies' rows twice (read and stitched).
  std::size_t batch_end(std::size_t first, std::size_t budget_rows) const;
  /// Reads (and stitches) runs first .. end - 1.
  void load(std::size_t first, std::size_t end);
  /// The track of a run of the loaded batch.
  TrackView view(std::size_t run) const;
  /// [1] doubles per sample of the columns read
  std::size_t row_width() const { return parts_.front().row_width(); }

 private:
  std::vector<BodyReader> parts_;
  std::size_t first_run_ = 0;
  std::vector<std::size_t> run_rows_;               // stitched row offsets of the batch's runs
  std::array<std::vector<double>, 14> stitched_{};  // per TrackView column
  std::array<bool, 14> present_{};                  // column read
};

/// Rows of a track's read batch (batch_rows of its bodies).
std::size_t batch_rows(const TrackReader& track, std::size_t budget_bytes);

}  // namespace breakup::statistics
