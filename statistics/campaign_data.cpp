#include "statistics/campaign_data.hpp"

#include <algorithm>

#include "io/campaign_layout.hpp"

namespace breakup::statistics {

namespace fs = std::filesystem;
namespace layout = io::campaign_layout;

CampaignData open_campaign(const fs::path& path, bool writable) {
  CampaignData data{
      writable ? io::H5File::open_read_write(path) : io::H5File::open_read(path), 0, 0, {}, {}, {}};
  const io::H5Group root = data.file.root();
  data.runs = static_cast<std::size_t>(root.read_attribute<std::int64_t>(layout::root::kRunCount));
  data.seed = root.read_attribute<std::uint64_t>(layout::root::kSeed);
  data.campaign_text = root.read_attribute<std::string>(layout::root::kCampaignText);
  data.status = root.open_group(layout::runs::kGroup).open_dataset(layout::runs::kStatus).read_int32();
  if (data.status.size() != data.runs) {
    throw io::H5Error(path.string(),
                      "/" + std::string(layout::runs::kGroup) + "/" + std::string(layout::runs::kStatus),
                      "expected run_count = " + std::to_string(data.runs) + " entries");
  }
  if (root.contains(layout::bodies::kGroup))
    data.bodies = root.open_group(layout::bodies::kGroup).child_names();
  return data;
}

BodyReader::BodyReader(const io::H5Group& bodies, const std::string& name, std::size_t runs,
                       bool with_vectors)
    : group_(bodies.open_group(name)) {
  offsets_ = group_.open_dataset(layout::bodies::kRunOffset).read_int64();
  if (offsets_.size() != runs + 1) {
    throw io::H5Error(
        group_.file(), group_.path() + "/" + std::string(layout::bodies::kRunOffset),
        "expected " + std::to_string(runs + 1) + " entries, found " + std::to_string(offsets_.size()));
  }
  const auto rows = static_cast<std::size_t>(offsets_.back());
  for (std::size_t f = 0; f < kFields.size(); ++f) {
    if (kFields[f].vector && !with_vectors) continue;
    io::H5Dataset dataset = group_.open_dataset(field_name(f));
    if (dataset.extent().size() != rows * width(f)) {
      throw io::H5Error(group_.file(), dataset.path(),
                        "expected " + std::to_string(rows * width(f)) + " values (run_offset), found " +
                            std::to_string(dataset.extent().size()));
    }
    columns_[f].dataset.emplace(std::move(dataset));
  }
}

std::size_t BodyReader::batch_end(std::size_t first, std::size_t budget_rows) const {
  std::size_t end = first + 1;
  while (end + 1 < offsets_.size() &&
         static_cast<std::size_t>(offsets_[end + 1] - offsets_[first]) <= budget_rows)
    ++end;
  return end;
}

void BodyReader::load(std::size_t first, std::size_t end) {
  first_row_ = static_cast<std::size_t>(offsets_[first]);
  const auto rows = static_cast<std::size_t>(offsets_[end]) - first_row_;
  for (std::size_t f = 0; f < kFields.size(); ++f) {
    Column& column = columns_[f];
    if (!column.dataset) continue;
    column.values.resize(rows * width(f));
    column.dataset->read_rows(first_row_, rows, column.values);
  }
}

TrackView BodyReader::view(std::size_t run) const {
  const auto first = static_cast<std::size_t>(offsets_[run]) - first_row_;
  TrackView track;
  track.samples = static_cast<std::size_t>(offsets_[run + 1] - offsets_[run]);
  auto at = [&](Field field) {
    const auto f = static_cast<std::size_t>(field);
    const Column& column = columns_[f];
    return column.dataset ? column.values.data() + first * width(f) : nullptr;
  };
  track.t_s = at(Field::t_s);
  track.altitude_m = at(Field::altitude_m);
  track.latitude_deg = at(Field::latitude_deg);
  track.longitude_deg = at(Field::longitude_deg);
  track.speed_m_s = at(Field::speed_m_s);
  track.r_BF_F_m = at(Field::r_BF_F_m);
  track.v_BF_F_m_s = at(Field::v_BF_F_m_s);
  track.q_FB_wxyz = at(Field::q_FB_wxyz);
  track.omega_B_rad_s = at(Field::omega_B_rad_s);
  track.drag_N = at(Field::drag_N);
  track.heat_flux_stag_W_m2 = at(Field::heat_flux_stag_W_m2);
  track.heat_flux_max_W_m2 = at(Field::heat_flux_max_W_m2);
  track.temperature_K = at(Field::temperature_K);
  track.mass_kg = at(Field::mass_kg);
  return track;
}

std::size_t BodyReader::row_width() const {
  std::size_t row = 0;
  for (std::size_t f = 0; f < kFields.size(); ++f) row += columns_[f].dataset ? width(f) : 0;
  return row;
}

std::size_t batch_rows(const BodyReader& body, std::size_t budget_bytes) {
  return std::max<std::size_t>(1, budget_bytes / 8 / (sizeof(double) * body.row_width()));
}

std::size_t batch_rows(const TrackReader& track, std::size_t budget_bytes) {
  return std::max<std::size_t>(1, budget_bytes / 8 / (sizeof(double) * track.row_width()));
}

bool is_component_selector(std::string_view selector) {
  return selector.starts_with(kComponentPrefix) && selector.size() > kComponentPrefix.size();
}

std::vector<std::string> track_bodies(const std::vector<std::string>& bodies, const std::string& selector) {
  std::vector<std::string> names;
  if (!is_component_selector(selector)) {
    if (std::find(bodies.begin(), bodies.end(), selector) != bodies.end()) names.push_back(selector);
    return names;
  }
  const std::string_view component = std::string_view(selector).substr(kComponentPrefix.size());
  for (const std::string& name : bodies) {
    std::string_view rest = name;
    for (;;) {
      const std::size_t plus = rest.find('+');
      if (rest.substr(0, plus) == component) {
        names.push_back(name);
        break;
      }
      if (plus == std::string_view::npos) break;
      rest.remove_prefix(plus + 1);
    }
  }
  return names;
}

namespace {

/// The columns of a TrackView and their widths [doubles per sample].
struct TrackColumn {
  const double* TrackView::*member;
  std::size_t width;
};
constexpr std::array<TrackColumn, 14> kTrackColumns{{{&TrackView::t_s, 1},
                                                     {&TrackView::altitude_m, 1},
                                                     {&TrackView::latitude_deg, 1},
                                                     {&TrackView::longitude_deg, 1},
                                                     {&TrackView::speed_m_s, 1},
                                                     {&TrackView::r_BF_F_m, 3},
                                                     {&TrackView::v_BF_F_m_s, 3},
                                                     {&TrackView::q_FB_wxyz, 4},
                                                     {&TrackView::omega_B_rad_s, 3},
                                                     {&TrackView::drag_N, 1},
                                                     {&TrackView::heat_flux_stag_W_m2, 1},
                                                     {&TrackView::heat_flux_max_W_m2, 1},
                                                     {&TrackView::temperature_K, 1},
                                                     {&TrackView::mass_kg, 1}}};

}  // namespace

TrackReader::TrackReader(const io::H5Group& bodies, const std::vector<std::string>& names, std::size_t runs,
                         bool with_vectors) {
  parts_.reserve(names.size());
  for (const std::string& name : names) parts_.emplace_back(bodies, name, runs, with_vectors);
  for (std::size_t c = 0; c < kTrackColumns.size(); ++c) {
    const double* TrackView::*member = kTrackColumns[c].member;
    present_[c] = with_vectors || (member != &TrackView::r_BF_F_m && member != &TrackView::v_BF_F_m_s);
  }
}

std::size_t TrackReader::batch_end(std::size_t first, std::size_t budget_rows) const {
  if (parts_.size() == 1) return parts_.front().batch_end(first, budget_rows);
  const std::size_t share = std::max<std::size_t>(1, budget_rows / (2 * parts_.size()));
  std::size_t end = parts_.front().batch_end(first, share);
  for (const BodyReader& part : parts_) end = std::min(end, part.batch_end(first, share));
  return end;
}

void TrackReader::load(std::size_t first, std::size_t end) {
  for (BodyReader& part : parts_) part.load(first, end);
  if (parts_.size() == 1) return;
  first_run_ = first;
  run_rows_.assign(1, 0);
  for (std::vector<double>& column : stitched_) column.clear();
  std::vector<TrackView> views;
  for (std::size_t run = first; run < end; ++run) {
    views.clear();
    for (const BodyReader& part : parts_) {
      const TrackView view = part.view(run);
      if (view.samples > 0) views.push_back(view);
    }
    std::stable_sort(views.begin(), views.end(),
                     [](const TrackView& a, const TrackView& b) { return a.t_s[0] < b.t_s[0]; });
    std::size_t rows = 0;
    for (std::size_t i = 0; i < views.size(); ++i) {
      const TrackView& view = views[i];
      // The rows before the next body's first sample: at a split its first sample is the split instant.
      const std::size_t take =
          i + 1 < views.size()
              ? static_cast<std::size_t>(
                    std::lower_bound(view.t_s, view.t_s + view.samples, views[i + 1].t_s[0]) - view.t_s)
              : view.samples;
      for (std::size_t c = 0; c < kTrackColumns.size(); ++c) {
        if (!present_[c]) continue;
        const double* from = view.*kTrackColumns[c].member;
        stitched_[c].insert(stitched_[c].end(), from, from + take * kTrackColumns[c].width);
      }
      rows += take;
    }
    run_rows_.push_back(run_rows_.back() + rows);
  }
}

TrackView TrackReader::view(std::size_t run) const {
  if (parts_.size() == 1) return parts_.front().view(run);
  const std::size_t k = run - first_run_;
  TrackView track;
  track.samples = run_rows_[k + 1] - run_rows_[k];
  for (std::size_t c = 0; c < kTrackColumns.size(); ++c) {
    if (present_[c])
      track.*kTrackColumns[c].member = stitched_[c].data() + run_rows_[k] * kTrackColumns[c].width;
  }
  return track;
}

}  // namespace breakup::statistics
