#include "statistics/measured.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <span>

#include "io/campaign_layout.hpp"
#include "io/csv.hpp"
#include "io/errors.hpp"
#include "statistics/campaign_data.hpp"

namespace breakup::statistics {

namespace fs = std::filesystem;
namespace layout = io::campaign_layout;

namespace {

BodyQuantity quantity_named(const std::string& name, bool& found) {
  for (const BodyQuantity q : kAllBodyQuantities) {
    if (name_of(q) == name) {
      found = true;
      return q;
    }
  }
  found = false;
  return BodyQuantity::omega_norm_deg_s;
}

}  // namespace

std::vector<MeasuredSeries> read_measured_csv(const fs::path& path) {
  const io::CsvTable table = io::read_csv(path);
  const bool altitude = table.columns.front() == "altitude_km";
  if (!altitude && table.columns.front() != "time_s") {
    throw io::InputError(table.file, 1, 1, table.columns.front(),
                         "the first column must be time_s or altitude_km");
  }
  std::vector<MeasuredSeries> all;
  for (std::size_t c = 1; c < table.columns.size(); ++c) {
    const std::string& column = table.columns[c];
    const auto dot = column.find('.');
    bool known = false;
    const BodyQuantity quantity = dot == std::string::npos ? BodyQuantity::omega_norm_deg_s
                                                           : quantity_named(column.substr(dot + 1), known);
    if (!known || dot == 0) {
      std::string list;
      for (const BodyQuantity q : kAllBodyQuantities)
        list += (list.empty() ? "" : ", ") + std::string(name_of(q));
      throw io::InputError(table.file, 1, static_cast<int>(c + 1), column,
                           "expected <body>.<quantity> with quantity one of: " + list);
    }
    MeasuredSeries series;
    series.column = column;
    series.body = column.substr(0, dot);
    series.quantity = quantity;
    series.against_altitude = altitude;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
      series.abscissa.push_back(altitude ? table.rows[r][0] * 1000.0 : table.rows[r][0]);
      series.values.push_back(table.rows[r][c]);
      series.lines.push_back(table.lines[r]);
    }
    all.push_back(std::move(series));
  }
  return all;
}

std::vector<MeasuredEvaluation> evaluate_measurements(const fs::path& campaign_file,
                                                      const std::vector<MeasuredSeries>& series,
                                                      std::optional<double> saturation_limit,
                                                      std::size_t memory_budget_bytes) {
  const CampaignData data = open_campaign(campaign_file, false);
  const io::H5Group bodies = data.file.root().open_group(layout::bodies::kGroup);
  std::vector<MeasuredEvaluation> evaluations;
  for (const MeasuredSeries& s : series) {
    const std::vector<std::string> names = track_bodies(data.bodies, s.body);
    if (names.empty()) {
      throw io::InputError(
          s.column, 0, 0, s.body,
          (is_component_selector(s.body) ? "no body holds that component in " : "no such body in ") +
              campaign_file.string());
    }
    TrackReader body(bodies, names, data.runs, false);
    const std::size_t rows = batch_rows(body, memory_budget_bytes);
    const std::size_t n = s.abscissa.size();
    // grid order: ascending time or descending altitude, mapped back to the CSV's order
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return s.against_altitude ? s.abscissa[a] > s.abscissa[b] : s.abscissa[a] < s.abscissa[b];
    });
    std::vector<double> grid(n);
    for (std::size_t i = 0; i < n; ++i) grid[i] = s.abscissa[order[i]];
    std::vector<double> values(n * data.runs);  // [point][run]
    std::vector<GridLocation> at(n);
    for (std::size_t run = 0; run < data.runs;) {
      const std::size_t end = body.batch_end(run, rows);
      body.load(run, end);
      for (; run < end; ++run) {
        const TrackView track = body.view(run);
        if (s.against_altitude) {
          locate_in_altitude({track.altitude_m, track.samples}, grid, at);
        } else {
          locate_in_time({track.t_s, track.samples}, grid, at);
        }
        for (std::size_t i = 0; i < n; ++i)
          values[order[i] * data.runs + run] = body_quantity_at(track, s.quantity, at[i]);
      }
    }
    MeasuredEvaluation e;
    e.series = s;
    std::array<std::int64_t, 3> in_sigma{}, in_percentile{};
    for (std::size_t i = 0; i < n; ++i) {
      MeasuredPoint p;
      p.abscissa = s.abscissa[i];
      p.value = s.values[i];
      p.saturated = saturation_limit.has_value() && p.value >= *saturation_limit;
      const std::span<double> live_values(values.data() + i * data.runs, data.runs);
      p.band = summarize_values(live_values);  // live values now at the front
      const std::span<double> sorted(live_values.data(), static_cast<std::size_t>(p.band.live));
      std::sort(sorted.begin(), sorted.end());
      if (p.band.live >= 2) {
        ++e.points_compared;
        const double observed = p.saturated ? *saturation_limit : p.value;
        p.z = (p.value - p.band.mean) / p.band.std;
        p.percentile_rank = percentile_rank(sorted, observed);
        const double bandwidth = silverman_bandwidth(sorted);
        p.log_score = p.saturated ? kde_log_survival(sorted, observed, bandwidth)
                                  : kde_log_density(sorted, observed, bandwidth);
        e.log_likelihood += p.log_score;
        for (std::size_t k = 0; k < 3; ++k) {
          const double half = static_cast<double>(k + 1) * p.band.std;
          const double p_low = p.band.percentiles[2 - k], p_high = p.band.percentiles[4 + k];
          // a saturated (lower-bound) point is consistent with a band that reaches its limit
          const bool sigma =
              p.saturated ? p.band.mean + half >= observed : std::abs(p.value - p.band.mean) <= half;
          const bool percentile = p.saturated ? p_high >= observed : (p_low <= p.value && p.value <= p_high);
          in_sigma[k] += sigma ? 1 : 0;
          in_percentile[k] += percentile ? 1 : 0;
        }
      }
      e.points.push_back(p);
    }
    for (std::size_t k = 0; k < 3; ++k) {
      const double compared = static_cast<double>(e.points_compared);
      e.inside_sigma[k] = e.points_compared > 0 ? static_cast<double>(in_sigma[k]) / compared : kNaN;
      e.inside_percentile[k] =
          e.points_compared > 0 ? static_cast<double>(in_percentile[k]) / compared : kNaN;
    }
    evaluations.push_back(std::move(e));
  }
  return evaluations;
}

Comparison compare_evaluations(const std::vector<MeasuredEvaluation>& a,
                               const std::vector<MeasuredEvaluation>& b) {
  Comparison comparison;
  for (std::size_t s = 0; s < a.size() && s < b.size(); ++s) {
    // compare on the points both campaigns can score
    SeriesComparison series;
    for (std::size_t i = 0; i < a[s].points.size(); ++i) {
      if (a[s].points[i].band.live < 2 || b[s].points[i].band.live < 2) continue;
      ++series.common;
      series.score_a += a[s].points[i].log_score;
      series.score_b += b[s].points[i].log_score;
    }
    comparison.total_a += series.score_a;
    comparison.total_b += series.score_b;
    comparison.common += series.common;
    comparison.series.push_back(series);
  }
  comparison.difference = comparison.total_a - comparison.total_b;
  if (comparison.common == 0) {
    comparison.verdict = Verdict::no_verdict;
  } else if (std::abs(comparison.difference) < kIndistinguishableNats) {
    comparison.verdict = Verdict::indistinguishable;
  } else {
    comparison.verdict = comparison.difference >= 0.0 ? Verdict::a_better : Verdict::b_better;
  }
  return comparison;
}

}  // namespace breakup::statistics
