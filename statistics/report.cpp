#include "statistics/report.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>

#include "io/campaign_layout.hpp"
#include "io/campaign_store.hpp"
#include "io/csv.hpp"
#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "samplers/samplers.hpp"
#include "statistics/campaign_data.hpp"

namespace breakup::statistics {

namespace fs = std::filesystem;
namespace layout = io::campaign_layout;
namespace stats_layout = io::campaign_layout::stats;

namespace {

constexpr std::int32_t kStatsSchemaVersion = 1;
constexpr auto kStatusCompleted = static_cast<std::int32_t>(io::RunOutcome::completed);
constexpr auto kStatusMissing = static_cast<std::int32_t>(io::RunOutcome::missing);
constexpr auto kStatusFailedInterpenetration =
    static_cast<std::int32_t>(io::RunOutcome::failed_interpenetration);

// ---------------------------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------------------------

std::vector<double> range_grid(const toml::table& table, const std::string& key, double scale,
                               const std::string& file, std::vector<double> fallback) {
  const toml::node* node = table.get(key);
  if (node == nullptr) return fallback;
  const auto fail = [&](const std::string& message) {
    const auto& where = node->source().begin;
    return io::InputError(file, static_cast<int>(where.line), static_cast<int>(where.column),
                          "statistics." + key, message);
  };
  const toml::table* range = node->as_table();
  if (range == nullptr) throw fail("expected a table {start, stop, step}");
  const auto number = [&](const char* name) {
    const toml::node* value = range->get(name);
    if (value == nullptr || !(value->is_number())) throw fail(std::string("missing number '") + name + "'");
    return value->value<double>().value();
  };
  const double start = number("start"), stop = number("stop"), step = number("step");
  if (step == 0.0 || (stop - start) / step < 0.0)
    throw fail("step must be non-zero and lead from start to stop");
  const auto count = static_cast<std::size_t>(std::floor((stop - start) / step + 1e-9)) + 1;
  if (count > 10'000'000) throw fail("more than 10^7 grid points");
  std::vector<double> grid(count);
  for (std::size_t i = 0; i < count; ++i) grid[i] = (start + static_cast<double>(i) * step) * scale;
  return grid;
}

std::vector<double> default_grid(double start, double stop, double step, double scale) {
  const auto count = static_cast<std::size_t>(std::floor((stop - start) / step + 1e-9)) + 1;
  std::vector<double> grid(count);
  for (std::size_t i = 0; i < count; ++i) grid[i] = (start + static_cast<double>(i) * step) * scale;
  return grid;
}

// ---------------------------------------------------------------------------------------------------------------
// Bands over a grid, a block of grid points at a time
// ---------------------------------------------------------------------------------------------------------------

struct BandSeries {
  std::vector<std::int64_t> live;
  std::vector<std::int32_t> support;
  std::vector<double> mean, std, min, max, percentiles;  // percentiles [G, 7]

  explicit BandSeries(std::size_t points)
      : live(points),
        support(points),
        mean(points),
        std(points),
        min(points),
        max(points),
        percentiles(points * kBandProbabilities.size()) {}

  void set(std::size_t g, const BandPoint& point) {
    live[g] = point.live;
    support[g] = supported_sigma_level(point.live);
    mean[g] = point.mean;
    std[g] = point.std;
    min[g] = point.min;
    max[g] = point.max;
    std::copy(point.percentiles.begin(), point.percentiles.end(),
              percentiles.begin() + static_cast<std::ptrdiff_t>(g * 7));
  }
};

/// Buffers of the band pass, kept by a worker from body to body (no re-allocation and page faulting).
struct BandWorkspace {
  std::vector<double> values;  // [q][g][run] of one block of grid points
  std::vector<double> rows;    // [run in tile][q][g] of a tile of runs
};

/// Runs filled before their values are transposed into the [q][g][run] layout together: each (q, g) then
/// receives a cache line of consecutive runs instead of one value per run.
constexpr std::size_t kRunTile = 16;

/// Streams the runs through the band statistics of every grid point: load(first) reads the batch of runs
/// first .. end - 1 and returns end; fill(run, grid_block, out) writes out[q * grid_block.size() + g] for
/// every quantity q of the pass, for a run of the loaded batch. The runs are read once per block of grid
/// points.
template <class Load, class Fill>
std::vector<BandSeries> band_pass(std::span<const double> grid, std::size_t runs, std::size_t quantities,
                                  std::size_t memory_budget_bytes, BandWorkspace& workspace, Load&& load,
                                  Fill&& fill) {
  std::vector<BandSeries> series(quantities, BandSeries(grid.size()));
  if (grid.empty() || quantities == 0) return series;
  const std::size_t per_point = std::max<std::size_t>(1, quantities * runs * sizeof(double));
  const std::size_t block = std::clamp<std::size_t>(memory_budget_bytes / per_point, 1, grid.size());
  if (workspace.values.size() < quantities * block * runs) workspace.values.resize(quantities * block * runs);
  if (workspace.rows.size() < kRunTile * quantities * block)
    workspace.rows.resize(kRunTile * quantities * block);
  std::vector<double>& values = workspace.values;
  for (std::size_t g0 = 0; g0 < grid.size(); g0 += block) {
    const std::size_t length = std::min(block, grid.size() - g0);
    const std::size_t row_size = quantities * length;
    std::size_t tile_first = 0;
    const auto transpose_tile = [&](std::size_t tile_end) {
      for (std::size_t q = 0; q < quantities; ++q) {
        for (std::size_t g = 0; g < length; ++g) {
          double* out = values.data() + (q * block + g) * runs;
          for (std::size_t run = tile_first; run < tile_end; ++run)
            out[run] = workspace.rows[(run - tile_first) * row_size + q * length + g];
        }
      }
      tile_first = tile_end;
    };
    for (std::size_t run = 0; run < runs;) {
      for (const std::size_t end = load(run); run < end; ++run) {
        fill(run, grid.subspan(g0, length),
             std::span<double>(workspace.rows.data() + (run - tile_first) * row_size, row_size));
        if (run + 1 - tile_first == kRunTile) transpose_tile(run + 1);
      }
    }
    transpose_tile(runs);
    for (std::size_t q = 0; q < quantities; ++q) {
      for (std::size_t g = 0; g < length; ++g) {
        series[q].set(g0 + g,
                      summarize_values(std::span<double>(values.data() + (q * block + g) * runs, runs)));
      }
    }
  }
  return series;
}

/// Quantities of the altitude axis: all but altitude itself.
std::vector<BodyQuantity> altitude_quantities() {
  std::vector<BodyQuantity> list;
  for (const BodyQuantity q : kAllBodyQuantities) {
    if (q != BodyQuantity::altitude_km) list.push_back(q);
  }
  return list;
}

/// Value edges of the time-binned marginal histograms (attitude and rates, the study's figures).
struct HistogramSpec {
  BodyQuantity quantity;
  double low, high;
  int bins;
};
constexpr std::array<HistogramSpec, 7> kHistogramSpecs{{
    {BodyQuantity::roll_deg, -180.0, 180.0, 72},
    {BodyQuantity::pitch_deg, -90.0, 90.0, 36},
    {BodyQuantity::yaw_deg, -180.0, 180.0, 72},
    {BodyQuantity::omega_x_deg_s, -400.0, 400.0, 80},
    {BodyQuantity::omega_y_deg_s, -400.0, 400.0, 80},
    {BodyQuantity::omega_z_deg_s, -400.0, 400.0, 80},
    {BodyQuantity::omega_norm_deg_s, 0.0, 500.0, 50},
}};

struct TimeBinnedMarginals {
  std::vector<std::vector<Histogram>> histograms;  // [spec][time bin]
  std::vector<std::int64_t> live_runs, ended_before;
};

/// load(first) of band_pass for one body: reads a batch of runs with `hdf5` held.
auto batch_loader(TrackReader& body, std::mutex& hdf5, std::size_t budget_bytes) {
  return [&body, &hdf5, budget_bytes](std::size_t first) {
    const std::size_t end = body.batch_end(first, batch_rows(body, budget_bytes));
    const std::lock_guard lock(hdf5);
    body.load(first, end);
    return end;
  };
}

/// Grid points first .. first + count - 1 of a band series.
BandSeries slice(const BandSeries& all, std::size_t first, std::size_t count) {
  BandSeries part(count);
  const auto at = [first](std::size_t width) { return static_cast<std::ptrdiff_t>(first * width); };
  const auto copy = [&](const auto& from, auto& to, std::size_t width) {
    std::copy_n(from.begin() + at(width), count * width, to.begin());
  };
  copy(all.live, part.live, 1);
  copy(all.support, part.support, 1);
  copy(all.mean, part.mean, 1);
  copy(all.std, part.std, 1);
  copy(all.min, part.min, 1);
  copy(all.max, part.max, 1);
  copy(all.percentiles, part.percentiles, kBandProbabilities.size());
  return part;
}

struct BodyBands {
  std::vector<BandSeries> time_series;      // kAllBodyQuantities
  std::vector<BandSeries> altitude_series;  // altitude_quantities()
};

/// The bands of one body on both grids and its time-binned marginals, in one pass over its runs (each run
/// read once, whatever the grids).
BodyBands body_bands(TrackReader& body, std::mutex& hdf5, std::span<const double> time_grid,
                     std::span<const double> altitude_grid, std::size_t runs, std::size_t budget,
                     std::span<const double> bin_edges, TimeBinnedMarginals& marginals,
                     BandWorkspace& workspace) {
  std::vector<double> grid(time_grid.begin(), time_grid.end());  // time points, then altitude points
  grid.insert(grid.end(), altitude_grid.begin(), altitude_grid.end());
  const std::size_t time_points = time_grid.size();
  const std::size_t bins = bin_edges.size() - 1;
  std::vector<int> bin_of(time_points, -1);
  for (std::size_t g = 0; g < time_points; ++g) {
    for (std::size_t b = 0; b < bins; ++b) {
      if (grid[g] >= bin_edges[b] &&
          (grid[g] < bin_edges[b + 1] || (b + 1 == bins && grid[g] == bin_edges[b + 1]))) {
        bin_of[g] = static_cast<int>(b);
      }
    }
  }
  marginals.histograms.assign(kHistogramSpecs.size(), {});
  for (std::size_t s = 0; s < kHistogramSpecs.size(); ++s) {
    const auto& spec = kHistogramSpecs[s];
    marginals.histograms[s].assign(bins, Histogram(even_edges(spec.low, spec.high, spec.bins)));
  }
  marginals.live_runs.assign(bins, 0);
  marginals.ended_before.assign(bins, 0);
  std::vector<std::vector<bool>> live_in_bin(runs, std::vector<bool>(bins, false));
  std::vector<GridLocation> locations(grid.size());
  auto fill = [&](std::size_t run, std::span<const double> block, std::span<double> out) {
    const TrackView track = body.view(run);
    const auto g0 = static_cast<std::size_t>(block.data() - grid.data());
    const std::size_t in_time = g0 < time_points ? std::min(block.size(), time_points - g0) : 0;
    const std::span<GridLocation> at(locations.data(), block.size());
    locate_in_time({track.t_s, track.samples}, block.first(in_time), at.first(in_time));
    locate_in_altitude({track.altitude_m, track.samples}, block.subspan(in_time), at.subspan(in_time));
    std::array<double, kBodyQuantityCount> all{};
    for (std::size_t g = 0; g < block.size(); ++g) {
      body_quantities_at(track, at[g], all);
      for (std::size_t q = 0; q < kBodyQuantityCount; ++q) out[q * block.size() + g] = all[q];
    }
    if (g0 == 0 && track.samples > 0) {
      for (std::size_t b = 0; b < bins; ++b)
        marginals.ended_before[b] += track.t_s[track.samples - 1] < bin_edges[b] ? 1 : 0;
    }
    for (std::size_t g = 0; g < in_time; ++g) {
      const int b = bin_of[g0 + g];
      if (b < 0 || !at[g].live()) continue;
      live_in_bin[run][static_cast<std::size_t>(b)] = true;
      for (std::size_t s = 0; s < kHistogramSpecs.size(); ++s) {
        const auto q = static_cast<std::size_t>(kHistogramSpecs[s].quantity);
        marginals.histograms[s][static_cast<std::size_t>(b)].add(out[q * block.size() + g]);
      }
    }
  };
  const auto both = band_pass(grid, runs, kAllBodyQuantities.size(), budget, workspace,
                              batch_loader(body, hdf5, budget), fill);
  for (std::size_t run = 0; run < runs; ++run) {
    for (std::size_t b = 0; b < bins; ++b) marginals.live_runs[b] += live_in_bin[run][b] ? 1 : 0;
  }
  BodyBands bands;
  for (const BandSeries& series : both) bands.time_series.push_back(slice(series, 0, time_points));
  for (const BodyQuantity q : altitude_quantities())
    bands.altitude_series.push_back(
        slice(both[static_cast<std::size_t>(q)], time_points, altitude_grid.size()));
  return bands;
}

double time_at(const TrackView& track, const GridLocation& at) {
  if (!at.live()) return kNaN;
  const auto i = static_cast<std::size_t>(at.index);
  return at.weight == 0.0 ? track.t_s[i] : (1.0 - at.weight) * track.t_s[i] + at.weight * track.t_s[i + 1];
}

/// The bands of a pair of bodies on the time grid, then on the altitude grid (at a's crossing time), in one
/// pass over the runs of both bodies.
std::vector<BandSeries> pair_bands(TrackReader& a, TrackReader& b, std::span<const double> time_grid,
                                   std::span<const double> altitude_grid, std::size_t runs,
                                   std::size_t budget, BandWorkspace& workspace,
                                   std::vector<BandSeries>& altitude_series) {
  std::vector<double> grid(time_grid.begin(), time_grid.end());  // time points, then altitude points
  grid.insert(grid.end(), altitude_grid.begin(), altitude_grid.end());
  const std::size_t time_points = time_grid.size();
  auto load = [&](std::size_t first) {
    const std::size_t end = std::min(a.batch_end(first, batch_rows(a, budget / 2)),
                                     b.batch_end(first, batch_rows(b, budget / 2)));
    a.load(first, end);
    b.load(first, end);
    return end;
  };
  std::vector<GridLocation> locations(grid.size());
  auto fill = [&](std::size_t run, std::span<const double> block, std::span<double> out) {
    const TrackView ta = a.view(run);
    const TrackView tb = b.view(run);
    const auto g0 = static_cast<std::size_t>(block.data() - grid.data());
    const std::size_t in_time = g0 < time_points ? std::min(block.size(), time_points - g0) : 0;
    const std::span<GridLocation> at(locations.data(), block.size());
    locate_in_altitude({ta.altitude_m, ta.samples}, block.subspan(in_time), at.subspan(in_time));
    for (std::size_t q = 0; q < kPairQuantityCount; ++q) {
      for (std::size_t g = 0; g < block.size(); ++g) {
        const double t = g < in_time ? block[g] : time_at(ta, at[g]);
        out[q * block.size() + g] =
            std::isnan(t) ? kNaN : pair_quantity_at(ta, tb, static_cast<PairQuantity>(q), t);
      }
    }
  };
  const auto both = band_pass(grid, runs, kPairQuantityCount, budget, workspace, load, fill);
  std::vector<BandSeries> time_series;
  altitude_series.clear();
  for (const BandSeries& series : both) {
    time_series.push_back(slice(series, 0, time_points));
    altitude_series.push_back(slice(series, time_points, altitude_grid.size()));
  }
  return time_series;
}

// ---------------------------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------------------------

void write_doubles(const io::H5Group& group, std::string_view name, const std::vector<double>& values,
                   std::size_t columns = 0) {
  group.write_dataset(name, values, {columns == 0 ? values.size() : values.size() / columns, columns});
}
void write_int64(const io::H5Group& group, std::string_view name, const std::vector<std::int64_t>& values,
                 std::size_t columns = 0) {
  group.write_dataset(name, values, {columns == 0 ? values.size() : values.size() / columns, columns});
}

void write_series(const io::H5Group& parent, std::string_view name, const BandSeries& series,
                  std::string_view unit) {
  const io::H5Group group = parent.create_group(name);
  group.write_attribute(layout::kUnit, unit);
  write_int64(group, stats_layout::band::kLive, series.live);
  group.write_dataset(stats_layout::band::kSupport, series.support, {series.support.size(), 0});
  write_doubles(group, stats_layout::band::kMean, series.mean);
  write_doubles(group, stats_layout::band::kStd, series.std);
  write_doubles(group, stats_layout::band::kMin, series.min);
  write_doubles(group, stats_layout::band::kMax, series.max);
  write_doubles(group, stats_layout::band::kPercentiles, series.percentiles, kBandProbabilities.size());
}

std::string number(double value) {
  return exact_text(value);
}

constexpr std::array<std::string_view, 7> kPercentileLabels{"p00135", "p02275", "p15866", "p50",
                                                            "p84134", "p97725", "p99865"};

/// CSV of several band series over one grid: abscissa, then per series live, support, mean, std, min, max,
/// p*.
std::string bands_csv(const std::string& abscissa_name, std::span<const double> abscissa,
                      double abscissa_scale, const std::vector<std::string>& names,
                      const std::vector<const BandSeries*>& series) {
  std::ostringstream out;
  out << abscissa_name;
  for (const std::string& name : names) {
    out << ',' << name << ".live," << name << ".support," << name << ".mean," << name << ".std," << name
        << ".min," << name << ".max";
    for (const auto label : kPercentileLabels) out << ',' << name << '.' << label;
  }
  out << '\n';
  for (std::size_t g = 0; g < abscissa.size(); ++g) {
    out << number(abscissa[g] * abscissa_scale);
    for (const BandSeries* s : series) {
      out << ',' << s->live[g] << ',' << s->support[g] << ',' << number(s->mean[g]) << ','
          << number(s->std[g]) << ',' << number(s->min[g]) << ',' << number(s->max[g]);
      for (std::size_t k = 0; k < 7; ++k) out << ',' << number(s->percentiles[g * 7 + k]);
    }
    out << '\n';
  }
  return out.str();
}

std::size_t under_supported(const BandSeries& series) {
  std::size_t count = 0;
  for (std::size_t g = 0; g < series.live.size(); ++g)
    count += (series.live[g] > 0 && series.support[g] < 3) ? 1 : 0;
  return count;
}

// ---------------------------------------------------------------------------------------------------------------
// Scalars, failures, sensitivity
// ---------------------------------------------------------------------------------------------------------------

struct InputColumns {
  std::string name;            // parameter
  std::size_t width = 1;       // columns
  std::vector<double> values;  // [N, width]
};

void write_scalars_and_sensitivity(const CampaignData& data, const io::H5Group& stats,
                                   const ReportOptions& options, const fs::path& csv_directory,
                                   ReportSummary& summary) {
  const io::H5Group root = data.file.root();
  std::vector<std::string> names;
  std::vector<std::vector<double>> scalars;
  if (root.contains(layout::scalars::kGroup)) {
    const io::H5Group group = root.open_group(layout::scalars::kGroup);
    for (const std::string& name : group.child_names()) {
      std::vector<double> values = group.open_dataset(name).read_doubles();
      if (values.size() != data.runs) {
        throw io::H5Error(group.file(), group.path() + "/" + name, "expected run_count values");
      }
      for (std::size_t k = 0; k < data.runs; ++k) {
        if (data.status[k] != kStatusCompleted) values[k] = kNaN;  // only completed runs define results
      }
      names.push_back(name);
      scalars.push_back(std::move(values));
    }
  }
  summary.scalars = names.size();

  // Failure fraction: failed / (runs that ran), missing runs (never ran) excluded.
  {
    std::map<std::int32_t, std::int64_t> by_code;
    std::int64_t ran = 0, failed = 0;
    for (const std::int32_t s : data.status) {
      ++by_code[s];
      if (s == kStatusMissing) continue;
      ++ran;
      failed += s != kStatusCompleted ? 1 : 0;
    }
    const io::H5Group group = stats.create_group(stats_layout::failures::kGroup);
    const Interval ci = clopper_pearson(failed, ran);
    group.write_attribute(stats_layout::failures::kRunsRan, ran);
    group.write_attribute(stats_layout::failures::kRunsFailed, failed);
    group.write_attribute(stats_layout::failures::kFraction,
                          ran > 0 ? static_cast<double>(failed) / static_cast<double>(ran) : kNaN);
    group.write_attribute(stats_layout::failures::kFractionLow, ci.low);
    group.write_attribute(stats_layout::failures::kFractionHigh, ci.high);
    group.write_attribute(stats_layout::failures::kConfidence, 0.95);
    std::vector<std::int32_t> codes;
    std::vector<std::int64_t> counts;
    std::ostringstream csv;
    csv << "status_code,count\n";
    for (const auto& [code, count] : by_code) {
      codes.push_back(code);
      counts.push_back(count);
      csv << code << ',' << count << '\n';
    }
    group.write_dataset(stats_layout::failures::kStatusCodes, codes, {codes.size(), 0});
    write_int64(group, stats_layout::failures::kStatusCounts, counts);
    csv << "# failed " << failed << " of " << ran << ", fraction "
        << number(ran > 0 ? double(failed) / double(ran) : kNaN) << ", 95% Clopper-Pearson ["
        << number(ci.low) << ", " << number(ci.high) << "]\n";
    // The interpenetration monitor (docs/output.md): runs ended by it, and the deepest over all runs.
    const auto interpenetrating = by_code.find(kStatusFailedInterpenetration);
    summary.failed_interpenetration = interpenetrating == by_code.end() ? 0 : interpenetrating->second;
    const io::H5Group runs = root.open_group(layout::runs::kGroup);
    if (runs.contains(layout::runs::kMaxInterpenetration)) {  // stores merged before the monitor have none
      const std::vector<double> depth = runs.open_dataset(layout::runs::kMaxInterpenetration).read_doubles();
      const std::vector<double> when = runs.open_dataset(layout::runs::kDeepestTime).read_doubles();
      const std::vector<std::string> inside =
          runs.open_dataset(layout::runs::kDeepestBodyInside).read_strings();
      const std::vector<std::string> solid =
          runs.open_dataset(layout::runs::kDeepestBodySolid).read_strings();
      for (std::size_t k = 0; k < depth.size() && k < data.runs; ++k) {
        if (!(depth[k] > 0.0) || (summary.deepest_run >= 0 && !(depth[k] > summary.deepest.depth_m)))
          continue;
        summary.deepest_run = static_cast<std::int64_t>(k);
        summary.deepest.depth_m = depth[k];
        summary.deepest.t_s = when.at(k);
        summary.deepest.body_inside = inside.at(k);
        summary.deepest.body_solid = solid.at(k);
      }
    }
    group.write_attribute(stats_layout::failures::kRunsFailedInterpenetration,
                          summary.failed_interpenetration);
    group.write_attribute(stats_layout::failures::kDeepestDepth,
                          summary.deepest_run >= 0 ? summary.deepest.depth_m : 0.0);
    group.write_attribute(stats_layout::failures::kDeepestRunId, summary.deepest_run);
    group.write_attribute(stats_layout::failures::kDeepestTime,
                          summary.deepest_run >= 0 ? summary.deepest.t_s : kNaN);
    group.write_attribute(stats_layout::failures::kDeepestBodyInside, summary.deepest.body_inside);
    group.write_attribute(stats_layout::failures::kDeepestBodySolid, summary.deepest.body_solid);
    csv << "# failed_interpenetration " << summary.failed_interpenetration << "; deepest interpenetration "
        << number(summary.deepest_run >= 0 ? summary.deepest.depth_m : 0.0) << " m";
    if (summary.deepest_run >= 0)
      csv << " in run " << summary.deepest_run << " (" << summary.deepest.body_inside << " inside "
          << summary.deepest.body_solid << " at t = " << number(summary.deepest.t_s) << " s)";
    csv << "\n";
    io::write_text_file_atomically(csv_directory / "failures.csv", csv.str());
  }

  // Moments, percentiles with bootstrap intervals, convergence.
  const std::size_t s_count = names.size();
  std::vector<std::int64_t> count(s_count);
  std::vector<double> mean(s_count), mean_low(s_count), mean_high(s_count), sd(s_count), sd_low(s_count),
      sd_high(s_count), lowest(s_count), highest(s_count), pct(s_count * 7), pct_low(s_count * 7),
      pct_high(s_count * 7);
  const io::H5Group scalar_group = stats.create_group(stats_layout::scalars::kGroup);
  const io::H5Group convergence_group = stats.create_group(stats_layout::convergence::kGroup);
  std::ostringstream scalars_csv, convergence_csv;
  scalars_csv << "scalar,count,mean,mean_low,mean_high,std,std_low,std_high,min,max";
  for (const auto label : kPercentileLabels)
    scalars_csv << ',' << label << ',' << label << "_low," << label << "_high";
  scalars_csv << '\n';
  convergence_csv << "scalar,count,mean,std,mean_half_width,mean_cov\n";
  for (std::size_t s = 0; s < s_count; ++s) {
    const MomentSummary m = summarize_moments(scalars[s]);
    count[s] = m.count;
    mean[s] = m.mean;
    mean_low[s] = m.mean_interval.low;
    mean_high[s] = m.mean_interval.high;
    sd[s] = m.std;
    sd_low[s] = m.std_interval.low;
    sd_high[s] = m.std_interval.high;
    lowest[s] = m.min;
    highest[s] = m.max;
    std::vector<double> finite;
    for (const double v : scalars[s]) {
      if (std::isfinite(v)) finite.push_back(v);
    }
    std::vector<double> sorted = finite;
    std::sort(sorted.begin(), sorted.end());
    const BootstrapSettings bootstrap{options.bootstrap_resamples, 0.95, data.seed, bootstrap_slot(names[s])};
    const auto intervals = bootstrap_percentile_intervals(finite, kBandProbabilities, bootstrap);
    for (std::size_t k = 0; k < 7; ++k) {
      pct[s * 7 + k] = percentile_type7(sorted, kBandProbabilities[k]);
      pct_low[s * 7 + k] = intervals[k].low;
      pct_high[s * 7 + k] = intervals[k].high;
    }
    scalars_csv << names[s] << ',' << count[s] << ',' << number(mean[s]) << ',' << number(mean_low[s]) << ','
                << number(mean_high[s]) << ',' << number(sd[s]) << ',' << number(sd_low[s]) << ','
                << number(sd_high[s]) << ',' << number(lowest[s]) << ',' << number(highest[s]);
    for (std::size_t k = 0; k < 7; ++k) {
      scalars_csv << ',' << number(pct[s * 7 + k]) << ',' << number(pct_low[s * 7 + k]) << ','
                  << number(pct_high[s * 7 + k]);
    }
    scalars_csv << '\n';
    const auto rows = convergence_table(scalars[s]);
    std::vector<std::int64_t> c_count;
    std::vector<double> c_mean, c_std, c_half, c_cov;
    for (const ConvergenceRow& row : rows) {
      c_count.push_back(row.count);
      c_mean.push_back(row.mean);
      c_std.push_back(row.std);
      c_half.push_back(row.mean_half_width);
      c_cov.push_back(row.mean_cov);
      convergence_csv << names[s] << ',' << row.count << ',' << number(row.mean) << ',' << number(row.std)
                      << ',' << number(row.mean_half_width) << ',' << number(row.mean_cov) << '\n';
    }
    const io::H5Group table = convergence_group.create_group(names[s]);
    write_int64(table, stats_layout::convergence::kCount, c_count);
    write_doubles(table, stats_layout::convergence::kMean, c_mean);
    write_doubles(table, stats_layout::convergence::kStd, c_std);
    write_doubles(table, stats_layout::convergence::kMeanHalfWidth, c_half);
    write_doubles(table, stats_layout::convergence::kMeanCov, c_cov);
  }
  scalar_group.write_attribute(stats_layout::scalars::kConfidence, 0.95);
  scalar_group.write_attribute(stats_layout::scalars::kBootstrapResamples,
                               static_cast<std::int64_t>(options.bootstrap_resamples));
  scalar_group.write_strings(stats_layout::scalars::kNames, names);
  write_int64(scalar_group, stats_layout::scalars::kCount, count);
  write_doubles(scalar_group, stats_layout::scalars::kMean, mean);
  write_doubles(scalar_group, stats_layout::scalars::kMeanLow, mean_low);
  write_doubles(scalar_group, stats_layout::scalars::kMeanHigh, mean_high);
  write_doubles(scalar_group, stats_layout::scalars::kStd, sd);
  write_doubles(scalar_group, stats_layout::scalars::kStdLow, sd_low);
  write_doubles(scalar_group, stats_layout::scalars::kStdHigh, sd_high);
  write_doubles(scalar_group, stats_layout::scalars::kMin, lowest);
  write_doubles(scalar_group, stats_layout::scalars::kMax, highest);
  write_doubles(scalar_group, stats_layout::scalars::kPercentiles, pct, 7);
  write_doubles(scalar_group, stats_layout::scalars::kPercentilesLow, pct_low, 7);
  write_doubles(scalar_group, stats_layout::scalars::kPercentilesHigh, pct_high, 7);
  io::write_text_file_atomically(csv_directory / "scalars.csv", scalars_csv.str());
  io::write_text_file_atomically(csv_directory / "convergence.csv", convergence_csv.str());

  // Sensitivity against the standard-space inputs (independent scalars per column; groups = parameters).
  std::vector<InputColumns> inputs;
  if (root.contains(layout::inputs::kStandardGroup)) {
    const io::H5Group group = root.open_group(layout::inputs::kStandardGroup);
    for (const std::string& name : group.child_names()) {
      const io::H5Dataset dataset = group.open_dataset(name);
      const io::H5Extent extent = dataset.extent();
      if (extent.rows != data.runs)
        throw io::H5Error(group.file(), dataset.path(), "expected run_count rows");
      inputs.push_back({name, std::max<std::size_t>(1, extent.columns), dataset.read_doubles()});
    }
  }
  std::vector<std::string> input_columns, groups;
  for (const InputColumns& input : inputs) {
    groups.push_back(input.name);
    for (std::size_t c = 0; c < input.width; ++c) {
      input_columns.push_back(input.width == 1 ? input.name : input.name + "[" + std::to_string(c) + "]");
    }
  }
  const std::size_t c_total = input_columns.size();
  std::vector<double> spearman(s_count * c_total, kNaN), binned(s_count * c_total, kNaN),
      ranked(s_count * c_total, kNaN), grouped(s_count * groups.size(), kNaN);
  std::vector<std::int64_t> used(s_count, 0);
  std::map<std::pair<std::size_t, std::vector<bool>>, std::vector<std::size_t>> neighbour_cache;
  for (std::size_t s = 0; s < s_count; ++s) {
    std::vector<bool> mask(data.runs, false);
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < data.runs; ++k) {
      bool ok = std::isfinite(scalars[s][k]);
      for (const InputColumns& input : inputs) {
        for (std::size_t c = 0; c < input.width && ok; ++c)
          ok = std::isfinite(input.values[k * input.width + c]);
      }
      mask[k] = ok;
      if (ok) rows.push_back(k);
    }
    used[s] = static_cast<std::int64_t>(rows.size());
    std::vector<double> y;
    for (const std::size_t k : rows) y.push_back(scalars[s][k]);
    std::size_t column = 0;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      const InputColumns& input = inputs[i];
      std::vector<double> points;
      for (const std::size_t k : rows) {
        for (std::size_t c = 0; c < input.width; ++c) points.push_back(input.values[k * input.width + c]);
      }
      for (std::size_t c = 0; c < input.width; ++c, ++column) {
        std::vector<double> x;
        for (std::size_t r = 0; r < rows.size(); ++r) x.push_back(points[r * input.width + c]);
        spearman[s * c_total + column] = spearman_correlation(x, y);
        binned[s * c_total + column] = sobol_first_order_binned(x, y);
        ranked[s * c_total + column] = sobol_first_order_rank(x, y);
      }
      auto key = std::make_pair(i, mask);
      auto found = neighbour_cache.find(key);
      if (found == neighbour_cache.end()) {
        found = neighbour_cache.emplace(std::move(key), nearest_neighbours(points, input.width)).first;
      }
      grouped[s * groups.size() + i] = sobol_first_order_neighbours(y, found->second);
    }
  }
  const io::H5Group sensitivity = stats.create_group(stats_layout::sensitivity::kGroup);
  sensitivity.write_attribute(stats_layout::sensitivity::kInputs,
                              "standard-space draws /inputs_standard, one group per parameter");
  sensitivity.write_strings(stats_layout::sensitivity::kScalars, names);
  sensitivity.write_strings(stats_layout::sensitivity::kInputColumns, input_columns);
  sensitivity.write_strings(stats_layout::sensitivity::kGroups, groups);
  write_int64(sensitivity, stats_layout::sensitivity::kCount, used);
  if (s_count > 0 && c_total > 0) {
    write_doubles(sensitivity, stats_layout::sensitivity::kSpearman, spearman, c_total);
    write_doubles(sensitivity, stats_layout::sensitivity::kSobolBinned, binned, c_total);
    write_doubles(sensitivity, stats_layout::sensitivity::kSobolRank, ranked, c_total);
    write_doubles(sensitivity, stats_layout::sensitivity::kSobolGroup, grouped, groups.size());
  }
  std::ostringstream csv;
  csv << "scalar,input,count,spearman,sobol_binned,sobol_rank\n";
  for (std::size_t s = 0; s < s_count; ++s) {
    for (std::size_t c = 0; c < c_total; ++c) {
      csv << names[s] << ',' << input_columns[c] << ',' << used[s] << ',' << number(spearman[s * c_total + c])
          << ',' << number(binned[s * c_total + c]) << ',' << number(ranked[s * c_total + c]) << '\n';
    }
  }
  io::write_text_file_atomically(csv_directory / "sensitivity.csv", csv.str());
  std::ostringstream group_csv;
  group_csv << "scalar,group,count,sobol_group\n";
  for (std::size_t s = 0; s < s_count; ++s) {
    for (std::size_t g = 0; g < groups.size(); ++g) {
      group_csv << names[s] << ',' << groups[g] << ',' << used[s] << ','
                << number(grouped[s * groups.size() + g]) << '\n';
    }
  }
  io::write_text_file_atomically(csv_directory / "sensitivity_groups.csv", group_csv.str());
}

void write_measured(const io::H5Group& stats, const std::vector<MeasuredEvaluation>& evaluations,
                    std::optional<double> saturation_limit, const fs::path& csv_directory) {
  const io::H5Group group = stats.create_group(stats_layout::measured::kGroup);
  if (saturation_limit) group.write_attribute(stats_layout::measured::kSaturationLimit, *saturation_limit);
  group.write_attribute(
      stats_layout::measured::kScore,
      "ln Gaussian KDE density (Silverman bandwidth) per point; saturated: ln P(Y >= limit)");
  for (const MeasuredEvaluation& e : evaluations) {
    const io::H5Group series = group.create_group(e.series.column);
    series.write_attribute(stats_layout::measured::kBody, e.series.body);
    series.write_attribute(stats_layout::measured::kQuantity, name_of(e.series.quantity));
    series.write_attribute(stats_layout::measured::kAxis,
                           e.series.against_altitude ? "altitude_m" : "time_s");
    series.write_attribute(stats_layout::measured::kPointsCompared, e.points_compared);
    series.write_attribute(stats_layout::measured::kLogLikelihood, e.log_likelihood);
    for (int k = 1; k <= 3; ++k) {
      series.write_attribute(std::string(stats_layout::measured::kInsideSigmaPrefix) + std::to_string(k),
                             e.inside_sigma[static_cast<std::size_t>(k - 1)]);
      series.write_attribute(std::string(stats_layout::measured::kInsidePercentilePrefix) + std::to_string(k),
                             e.inside_percentile[static_cast<std::size_t>(k - 1)]);
    }
    const std::size_t n = e.points.size();
    std::vector<double> abscissa(n), value(n), mean(n), sd(n), z(n), rank(n), score(n), pct(n * 7);
    std::vector<std::int64_t> live(n);
    std::vector<std::int32_t> saturated(n), lower_bound(n);
    std::vector<double> abscissa_end(n);
    std::ostringstream csv;
    csv << (e.series.against_altitude ? "altitude_km" : "time_s")
        << ",value,saturated,live,mean,std,z,percentile_rank,log_score";
    for (const auto label : kPercentileLabels) csv << ',' << label;
    csv << '\n';
    for (std::size_t i = 0; i < n; ++i) {
      const MeasuredPoint& p = e.points[i];
      abscissa[i] = p.abscissa;
      value[i] = p.value;
      saturated[i] = p.saturated ? 1 : 0;
      abscissa_end[i] = p.abscissa_end;
      lower_bound[i] = e.series.lower_bound[i];
      live[i] = p.band.live;
      mean[i] = p.band.mean;
      sd[i] = p.band.std;
      z[i] = p.z;
      rank[i] = p.percentile_rank;
      score[i] = p.log_score;
      std::copy(p.band.percentiles.begin(), p.band.percentiles.end(),
                pct.begin() + static_cast<std::ptrdiff_t>(i * 7));
      csv << number(e.series.against_altitude ? p.abscissa / 1000.0 : p.abscissa) << ',' << number(p.value)
          << ',' << saturated[i] << ',' << live[i] << ',' << number(mean[i]) << ',' << number(sd[i]) << ','
          << number(z[i]) << ',' << number(rank[i]) << ',' << number(score[i]);
      for (std::size_t k = 0; k < 7; ++k) csv << ',' << number(pct[i * 7 + k]);
      csv << '\n';
    }
    write_doubles(series, stats_layout::measured::kAbscissa, abscissa);
    write_doubles(series, stats_layout::measured::kValue, value);
    series.write_dataset(stats_layout::measured::kSaturated, saturated, {n, 0});
    write_doubles(series, stats_layout::measured::kAbscissaEnd, abscissa_end);
    series.write_dataset(stats_layout::measured::kLowerBound, lower_bound, {n, 0});
    write_int64(series, stats_layout::measured::kLive, live);
    write_doubles(series, stats_layout::measured::kMean, mean);
    write_doubles(series, stats_layout::measured::kStd, sd);
    write_doubles(series, stats_layout::measured::kPercentiles, pct, 7);
    write_doubles(series, stats_layout::measured::kZ, z);
    write_doubles(series, stats_layout::measured::kPercentileRank, rank);
    write_doubles(series, stats_layout::measured::kLogScore, score);
    io::write_text_file_atomically(csv_directory / ("measured_" + e.series.column + ".csv"), csv.str());
  }
}
void write_hypotheses(const io::H5Group& stats, const std::vector<MeasuredEvaluation>& measured,
                      const std::vector<TwoHypotheses>& results, const std::vector<std::string>& tracks,
                      const fs::path& csv_directory) {
  namespace hl = stats_layout::hypotheses;
  const io::H5Group group = stats.create_group(hl::kGroup);
  std::ostringstream csv;
  csv << "series,track,rows_compared,runs,bootstrap_resamples";
  for (int k = 1; k <= 3; ++k) csv << ",inside_p" << k << ",inside_p" << k << "_low,inside_p" << k << "_high";
  csv << ",log_likelihood,log_likelihood_low,log_likelihood_high,log_ratio,log_ratio_low,log_ratio_high,"
         "log_ratio_conservative\n";
  for (std::size_t s = 0; s < results.size(); ++s) {
    const TwoHypotheses& r = results[s];
    const io::H5Group series = group.create_group(measured[s].series.column);
    series.write_attribute(hl::kBodyA, tracks[0]);
    series.write_attribute(hl::kBodyB, tracks[1]);
    series.write_attribute(hl::kRowsCompared, r.rows_compared);
    series.write_attribute(hl::kRuns, static_cast<std::int64_t>(r.runs));
    series.write_attribute(hl::kResamples, static_cast<std::int64_t>(r.resamples));
    series.write_attribute(hl::kConfidence, r.confidence);
    series.write_attribute(hl::kLogRatio, r.log_ratio);
    series.write_attribute(hl::kLogRatioLow, r.log_ratio_interval.low);
    series.write_attribute(hl::kLogRatioHigh, r.log_ratio_interval.high);
    series.write_attribute(hl::kLogRatioConservative, r.log_ratio_conservative);
    for (std::size_t h = 0; h < 2; ++h) {
      const io::H5Group track = series.create_group(tracks[h]);
      csv << measured[s].series.column << ',' << tracks[h] << ',' << r.rows_compared << ',' << r.runs << ','
          << r.resamples;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::string name = std::string(hl::kInsidePrefix) + std::to_string(k + 1);
        track.write_attribute(name, r.score[h].inside[k]);
        track.write_attribute(name + "_low", r.inside_interval[h][k].low);
        track.write_attribute(name + "_high", r.inside_interval[h][k].high);
        csv << ',' << number(r.score[h].inside[k]) << ',' << number(r.inside_interval[h][k].low) << ','
            << number(r.inside_interval[h][k].high);
      }
      const std::string ll(hl::kLogLikelihood);
      track.write_attribute(ll, r.score[h].log_likelihood);
      track.write_attribute(ll + "_low", r.log_likelihood_interval[h].low);
      track.write_attribute(ll + "_high", r.log_likelihood_interval[h].high);
      std::vector<std::int64_t> live = r.score[h].live, reach = r.score[h].reach;
      write_int64(track, hl::kLive, live);
      write_int64(track, hl::kReach, reach);
      if (r.runs > 0) write_doubles(track, hl::kRunValues, r.run_values[h], r.runs);
      csv << ',' << number(r.score[h].log_likelihood) << ',' << number(r.log_likelihood_interval[h].low)
          << ',' << number(r.log_likelihood_interval[h].high) << ',' << number(r.log_ratio) << ','
          << number(r.log_ratio_interval.low) << ',' << number(r.log_ratio_interval.high) << ','
          << number(r.log_ratio_conservative) << '\n';
    }
  }
  io::write_text_file_atomically(csv_directory / "hypotheses.csv", csv.str());
}

}  // namespace

StatisticsConfig parse_statistics_config(const std::string& campaign_text, const std::string& file) {
  StatisticsConfig config;
  config.time_grid_s = default_grid(0.0, 365.0, 0.5, 1.0);
  config.altitude_grid_m = default_grid(130.0, 60.0, -0.25, 1000.0);
  toml::table document;
  try {
    document = toml::parse(campaign_text, file);
  } catch (const toml::parse_error& error) {
    const auto& where = error.source().begin;
    throw io::InputError(file, static_cast<int>(where.line), static_cast<int>(where.column), "",
                         std::string(error.description()));
  }
  const toml::table* statistics = document["statistics"].as_table();
  if (statistics == nullptr) return config;
  config.time_grid_s = range_grid(*statistics, "time_grid_s", 1.0, file, config.time_grid_s);
  config.altitude_grid_m = range_grid(*statistics, "altitude_grid_km", 1000.0, file, config.altitude_grid_m);
  if (config.time_grid_s.size() > 1 && config.time_grid_s[1] < config.time_grid_s[0]) {
    throw io::InputError(file, 0, 0, "statistics.time_grid_s", "must ascend (step > 0)");
  }
  if (config.altitude_grid_m.size() > 1 && config.altitude_grid_m[1] > config.altitude_grid_m[0]) {
    throw io::InputError(file, 0, 0, "statistics.altitude_grid_km", "must descend (step < 0)");
  }
  if (const toml::array* bins = (*statistics)["time_bins_s"].as_array()) {
    std::vector<double> edges;
    for (const toml::node& edge : *bins) {
      if (!edge.is_number() || (!edges.empty() && !(edge.value<double>().value() > edges.back()))) {
        const auto& where = edge.source().begin;
        throw io::InputError(file, static_cast<int>(where.line), static_cast<int>(where.column),
                             "statistics.time_bins_s", "expected strictly ascending numbers");
      }
      edges.push_back(edge.value<double>().value());
    }
    if (edges.size() < 2)
      throw io::InputError(file, 0, 0, "statistics.time_bins_s", "needs at least two edges");
    config.time_bin_edges_s = edges;
  }
  if (const toml::array* pairs = (*statistics)["pairs"].as_array()) {
    for (const toml::node& pair : *pairs) {
      const toml::array* names = pair.as_array();
      if (names == nullptr || names->size() != 2 || !(*names)[0].is_string() || !(*names)[1].is_string()) {
        const auto& where = pair.source().begin;
        throw io::InputError(file, static_cast<int>(where.line), static_cast<int>(where.column),
                             "statistics.pairs", "expected [\"body_a\", \"body_b\"]");
      }
      config.pairs.emplace_back(*(*names)[0].value<std::string>(), *(*names)[1].value<std::string>());
    }
  }
  return config;
}

ReportSummary compute_statistics(const ReportOptions& options) {
  const fs::path campaign_file = options.directory / layout::kFileName;
  std::vector<MeasuredEvaluation> measured;  // first: HDF5 refuses a second, read-only open of an open file
  std::vector<TwoHypotheses> hypotheses;     // per measured series, when options.hypotheses names two tracks
  if (!options.hypotheses.empty() && options.hypotheses.size() != 2)
    throw RequestError("--hypotheses takes two tracks, A,B (e.g. rebr,component:equipped_bay)");
  if (options.measured_csv) {
    const std::vector<MeasuredSeries> series = read_measured_csv(*options.measured_csv);
    measured =
        evaluate_measurements(campaign_file, series, options.saturation_limit, options.memory_budget_bytes);
    if (options.hypotheses.size() == 2) {
      for (const MeasuredSeries& s : series) {
        hypotheses.push_back(two_hypotheses_of_campaign(
            campaign_file, s, options.hypotheses[0], options.hypotheses[1], options.saturation_limit,
            options.bootstrap_resamples, options.memory_budget_bytes));
      }
    }
  } else if (!options.hypotheses.empty()) {
    throw RequestError("--hypotheses compares a measured record with two tracks: it needs --measured");
  }
  CampaignData data = open_campaign(campaign_file, true);
  const StatisticsConfig config =
      parse_statistics_config(data.campaign_text, campaign_file.string() + "@campaign_text");
  // The tracks with bands: every body, then every `component:X` a pair, --bodies or a measured column names.
  std::vector<std::string> tracks = data.bodies;
  const auto add_track = [&](const std::string& selector) {
    if (std::find(tracks.begin(), tracks.end(), selector) == tracks.end()) tracks.push_back(selector);
  };
  for (const auto& [a, b] : config.pairs) {
    for (const std::string& name : {a, b}) {
      if (track_bodies(data.bodies, name).empty()) {
        throw io::InputError(
            campaign_file.string() + "@campaign_text", 0, 0, "statistics.pairs",
            (is_component_selector(name) ? "no body holds '" : "no body named '") + name + "' in /bodies");
      }
      add_track(name);
    }
  }
  for (const std::string& name : options.figure_bodies) {
    if (track_bodies(data.bodies, name).empty())
      throw RequestError("--bodies " + name +
                         (is_component_selector(name) ? ": no body holds that component in "
                                                      : ": no body of that name in ") +
                         campaign_file.string() + "; its bodies are: " + joined(data.bodies));
    add_track(name);
  }
  for (const MeasuredEvaluation& evaluation : measured) add_track(evaluation.series.body);
  for (const std::string& name : options.hypotheses) add_track(name);
  std::vector<std::string> reported = options.figure_bodies;  // the tracks with CSV copies under --bodies
  reported.insert(reported.end(), options.hypotheses.begin(), options.hypotheses.end());
  for (const MeasuredEvaluation& evaluation : measured) reported.push_back(evaluation.series.body);
  for (const auto& [a, b] : config.pairs) reported.insert(reported.end(), {a, b});
  // The report folder holds only this report: what an earlier report wrote (figures of other bodies, CSV of
  // other measurements) goes first.
  clear_report_folder(options.directory / "report");
  const fs::path csv_directory = options.directory / "report" / "csv";
  fs::create_directories(csv_directory);

  ReportSummary summary;
  summary.runs = static_cast<std::int64_t>(data.runs);
  summary.completed = std::count(data.status.begin(), data.status.end(), kStatusCompleted);
  summary.bodies = data.bodies.size();

  const io::H5Group root = data.file.root();
  if (root.contains(stats_layout::kGroup)) root.remove(stats_layout::kGroup);
  const io::H5Group stats = root.create_group(stats_layout::kGroup);
  stats.write_attribute(stats_layout::kSchemaVersion, kStatsSchemaVersion);
  stats.write_attribute(stats_layout::kPercentileDefinition, "Hyndman-Fan type 7 (linear, numpy default)");
  stats.write_attribute(stats_layout::kRunCount, static_cast<std::int64_t>(data.runs));
  stats.write_attribute(stats_layout::kCompletedRuns, summary.completed);
  stats.write_attribute(stats_layout::kComplete, std::int32_t{0});
  write_doubles(stats, stats_layout::kBandProbabilities,
                {kBandProbabilities.begin(), kBandProbabilities.end()});
  write_doubles(stats, stats_layout::kTimeGrid, config.time_grid_s);
  write_doubles(stats, stats_layout::kAltitudeGrid, config.altitude_grid_m);
  write_doubles(stats, stats_layout::kTimeBinEdges, config.time_bin_edges_s);
  std::vector<double> sigma_support_runs;
  for (int k = 1; k <= 3; ++k) {
    sigma_support_runs.push_back(static_cast<double>(
        order_statistic_minimum_runs(kBandProbabilities[static_cast<std::size_t>(3 + k)])));
  }
  write_doubles(stats, stats_layout::kSupportMinimumRuns, sigma_support_runs);

  std::optional<io::H5Group> bodies_group;  // absent when no run recorded a body
  if (!data.bodies.empty()) bodies_group.emplace(root.open_group(layout::bodies::kGroup));
  const io::H5Group bands = stats.create_group(stats_layout::kBands);
  const io::H5Group hist = stats.create_group(stats_layout::hist::kGroup);
  std::ostringstream hist_csv;
  hist_csv << "body,quantity,time_low_s,time_high_s,value_low,value_high,count\n";
  std::ostringstream hist_totals_csv;
  hist_totals_csv
      << "body,quantity,time_low_s,time_high_s,underflow,overflow,live_samples,live_runs,ended_before\n";
  const std::vector<BodyQuantity> h_quantities = altitude_quantities();
  // Bodies are independent: computed on all cores (HDF5 reads serialised), written afterwards in body order.
  struct BodyResult {
    std::vector<BandSeries> time_series, altitude_series;
    TimeBinnedMarginals marginals;
  };
  std::vector<BodyResult> results(tracks.size());
  {
    const std::size_t workers = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1,
                                                        std::max<std::size_t>(1, tracks.size()));
    const std::size_t budget = std::max<std::size_t>(1, options.memory_budget_bytes / workers);
    std::atomic<std::size_t> next{0};
    std::mutex read_mutex;
    std::exception_ptr failure;
    auto work = [&] {
      BandWorkspace workspace;
      for (std::size_t i = next++; i < tracks.size(); i = next++) {
        try {
          std::optional<TrackReader> body;
          {
            const std::lock_guard lock(read_mutex);
            if (failure) return;
            body.emplace(*bodies_group, track_bodies(data.bodies, tracks[i]), data.runs, false);
          }
          BodyResult& result = results[i];
          const auto close = [&] {
            const std::lock_guard lock(read_mutex);
            body.reset();
          };
          try {
            BodyBands computed =
                body_bands(*body, read_mutex, config.time_grid_s, config.altitude_grid_m, data.runs, budget,
                           config.time_bin_edges_s, result.marginals, workspace);
            result.time_series = std::move(computed.time_series);
            result.altitude_series = std::move(computed.altitude_series);
          } catch (...) {
            close();
            throw;
          }
          close();
        } catch (...) {
          const std::lock_guard lock(read_mutex);
          if (!failure) failure = std::current_exception();
          return;
        }
      }
    };
    std::vector<std::thread> threads;
    for (std::size_t w = 1; w < workers; ++w) threads.emplace_back(work);
    work();
    for (std::thread& thread : threads) thread.join();
    if (failure) std::rethrow_exception(failure);
  }
  for (std::size_t body_index = 0; body_index < tracks.size(); ++body_index) {
    const std::string& name = tracks[body_index];
    const std::string stem = file_stem(name);
    const auto& time_series = results[body_index].time_series;
    const auto& altitude_series = results[body_index].altitude_series;
    const TimeBinnedMarginals& marginals = results[body_index].marginals;
    const io::H5Group body_group = bands.create_group(name);
    if (is_component_selector(name))
      body_group.write_attribute(stats_layout::band::kStitchedBodies,
                                 joined(track_bodies(data.bodies, name)));
    const io::H5Group time_group = body_group.create_group(stats_layout::band::kTimeAxis);
    const io::H5Group altitude_group = body_group.create_group(stats_layout::band::kAltitudeAxis);
    std::vector<std::string> time_names, altitude_names;
    std::vector<const BandSeries*> time_ptrs, altitude_ptrs;
    for (std::size_t q = 0; q < kAllBodyQuantities.size(); ++q) {
      write_series(time_group, name_of(kAllBodyQuantities[q]), time_series[q],
                   unit_of(kAllBodyQuantities[q]));
      time_names.emplace_back(name_of(kAllBodyQuantities[q]));
      time_ptrs.push_back(&time_series[q]);
      summary.under_supported_points += under_supported(time_series[q]);
    }
    for (std::size_t q = 0; q < h_quantities.size(); ++q) {
      write_series(altitude_group, name_of(h_quantities[q]), altitude_series[q], unit_of(h_quantities[q]));
      altitude_names.emplace_back(name_of(h_quantities[q]));
      altitude_ptrs.push_back(&altitude_series[q]);
      summary.under_supported_points += under_supported(altitude_series[q]);
    }
    // CSV copies of what the report shows: with --bodies, of the tracks it names (and those of pairs,
    // measured columns and hypotheses); without, of every track. /stats holds every track either way.
    const bool with_csv =
        options.figure_bodies.empty() || std::find(reported.begin(), reported.end(), name) != reported.end();
    if (with_csv) {
      io::write_text_file_atomically(csv_directory / ("bands_time_" + stem + ".csv"),
                                     bands_csv("time_s", config.time_grid_s, 1.0, time_names, time_ptrs));
      io::write_text_file_atomically(
          csv_directory / ("bands_altitude_" + stem + ".csv"),
          bands_csv("altitude_km", config.altitude_grid_m, 1e-3, altitude_names, altitude_ptrs));
    }

    const io::H5Group hist_body = hist.create_group(name);
    const std::size_t bins = config.time_bin_edges_s.size() - 1;
    for (std::size_t s = 0; s < kHistogramSpecs.size(); ++s) {
      const auto quantity_name = name_of(kHistogramSpecs[s].quantity);
      const io::H5Group group = hist_body.create_group(quantity_name);
      group.write_attribute(layout::kUnit, unit_of(kHistogramSpecs[s].quantity));
      const auto& histograms = marginals.histograms[s];
      std::vector<std::int64_t> counts, underflow, overflow, live_samples;
      for (std::size_t b = 0; b < bins; ++b) {
        const Histogram& h = histograms[b];
        counts.insert(counts.end(), h.counts.begin(), h.counts.end());
        underflow.push_back(h.underflow);
        overflow.push_back(h.overflow);
        live_samples.push_back(h.total());
        for (std::size_t v = 0; with_csv && v < h.counts.size(); ++v) {
          hist_csv << name << ',' << quantity_name << ',' << number(config.time_bin_edges_s[b]) << ','
                   << number(config.time_bin_edges_s[b + 1]) << ',' << number(h.edges[v]) << ','
                   << number(h.edges[v + 1]) << ',' << h.counts[v] << '\n';
        }
        if (with_csv)
          hist_totals_csv << name << ',' << quantity_name << ',' << number(config.time_bin_edges_s[b]) << ','
                          << number(config.time_bin_edges_s[b + 1]) << ',' << h.underflow << ',' << h.overflow
                          << ',' << h.total() << ',' << marginals.live_runs[b] << ','
                          << marginals.ended_before[b] << '\n';
      }
      write_int64(group, stats_layout::hist::kCounts, counts, histograms.front().counts.size());
      write_doubles(group, stats_layout::hist::kEdges, histograms.front().edges);
      write_int64(group, stats_layout::hist::kUnderflow, underflow);
      write_int64(group, stats_layout::hist::kOverflow, overflow);
      write_int64(group, stats_layout::hist::kLiveSamples, live_samples);
      write_int64(group, stats_layout::hist::kLiveRuns, marginals.live_runs);
      write_int64(group, stats_layout::hist::kEndedBefore, marginals.ended_before);
    }
  }
  io::write_text_file_atomically(csv_directory / "hist.csv", hist_csv.str());
  io::write_text_file_atomically(csv_directory / "hist_totals.csv", hist_totals_csv.str());

  const io::H5Group pairs = stats.create_group(stats_layout::pairs::kGroup);
  BandWorkspace pair_workspace;
  for (const auto& [a_name, b_name] : config.pairs) {
    TrackReader a(*bodies_group, track_bodies(data.bodies, a_name), data.runs, true);
    TrackReader b(*bodies_group, track_bodies(data.bodies, b_name), data.runs, true);
    const std::string pair_name = a_name + std::string(stats_layout::pairs::kSeparator) + b_name;
    const io::H5Group pair = pairs.create_group(pair_name);
    pair.write_attribute(stats_layout::pairs::kBodyA, a_name);
    pair.write_attribute(stats_layout::pairs::kBodyB, b_name);
    std::vector<std::string> names;
    for (std::size_t q = 0; q < kPairQuantityCount; ++q)
      names.emplace_back(name_of(static_cast<PairQuantity>(q)));
    std::vector<BandSeries> altitude_series;
    const std::vector<BandSeries> time_series =
        pair_bands(a, b, config.time_grid_s, config.altitude_grid_m, data.runs, options.memory_budget_bytes,
                   pair_workspace, altitude_series);
    for (const bool altitude_axis : {false, true}) {
      const auto& grid = altitude_axis ? config.altitude_grid_m : config.time_grid_s;
      const auto& series = altitude_axis ? altitude_series : time_series;
      const io::H5Group axis = pair.create_group(altitude_axis ? stats_layout::band::kAltitudeAxis
                                                               : stats_layout::band::kTimeAxis);
      std::vector<const BandSeries*> ptrs;
      for (std::size_t q = 0; q < kPairQuantityCount; ++q) {
        write_series(axis, names[q], series[q], "m/s or m");
        ptrs.push_back(&series[q]);
      }
      io::write_text_file_atomically(
          csv_directory /
              ("pairs_" + std::string(altitude_axis ? "altitude_" : "time_") + file_stem(pair_name) + ".csv"),
          bands_csv(altitude_axis ? "altitude_km" : "time_s", grid, altitude_axis ? 1e-3 : 1.0, names, ptrs));
    }
  }

  write_scalars_and_sensitivity(data, stats, options, csv_directory, summary);
  write_measured(stats, measured, options.saturation_limit, csv_directory);
  if (!hypotheses.empty()) write_hypotheses(stats, measured, hypotheses, options.hypotheses, csv_directory);
  stats.write_attribute(stats_layout::kComplete, std::int32_t{1});
  return summary;
}

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text.empty() ? "(none)" : text;
}

void clear_report_folder(const fs::path& folder) {
  if (!fs::is_directory(folder)) return;
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    const std::string extension = entry.path().extension().string();
    if (entry.is_regular_file() && (extension == ".png" || extension == ".html" || extension == ".csv"))
      fs::remove(entry.path());
  }
}

std::string file_stem(const std::string& track) {
  std::string stem = track;
  std::replace(stem.begin(), stem.end(), ':', '-');
  return stem;
}

std::string exact_text(double value) {
  if (std::isnan(value)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

}  // namespace breakup::statistics
