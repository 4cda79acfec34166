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
  const std::string end_name = altitude ? "altitude_end_km" : "time_end_s";
  const bool has_end = table.columns.size() > 1 && table.columns[1] == end_name;
  constexpr std::string_view kBoundSuffix = ".lower_bound";
  const auto is_bound_column = [&](const std::string& column) {
    return column.size() > kBoundSuffix.size() &&
           column.compare(column.size() - kBoundSuffix.size(), kBoundSuffix.size(), kBoundSuffix) == 0;
  };
  std::vector<MeasuredSeries> all;
  for (std::size_t c = has_end ? 2 : 1; c < table.columns.size(); ++c) {
    const std::string& column = table.columns[c];
    if (is_bound_column(column)) {
      const std::string of = column.substr(0, column.size() - kBoundSuffix.size());
      if (table.find(of) < 0) throw table.header_error(c, "names no series column '" + of + "' of this file");
      continue;
    }
    const auto dot = column.find('.');
    bool known = false;
    const BodyQuantity quantity = dot == std::string::npos ? BodyQuantity::omega_norm_deg_s
                                                           : quantity_named(column.substr(dot + 1), known);
    if (!known || dot == 0) {
      std::string list;
      for (const BodyQuantity q : kAllBodyQuantities)
        list += (list.empty() ? "" : ", ") + std::string(name_of(q));
      throw io::InputError(table.file, 1, static_cast<int>(c + 1), column,
                           "expected " + end_name + " (second column only), <body>.<quantity> or " +
                               "<body>.<quantity>.lower_bound, with quantity one of: " + list);
    }
    const int bound_column = table.find(column + std::string(kBoundSuffix));
    MeasuredSeries series;
    series.column = column;
    series.body = column.substr(0, dot);
    series.quantity = quantity;
    series.against_altitude = altitude;
    const double scale = altitude ? 1000.0 : 1.0;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
      const double from = table.rows[r][0], to = has_end ? table.rows[r][1] : from;
      std::uint8_t bound = 0;
      if (bound_column >= 0) {
        const double flag = table.rows[r][static_cast<std::size_t>(bound_column)];
        if (flag != 0.0 && flag != 1.0)
          throw table.cell_error(r, static_cast<std::size_t>(bound_column), "must be 0 or 1");
        bound = flag == 1.0 ? 1 : 0;
      }
      if (to != from) {
        if (altitude ? !(to < from) : !(to > from))
          throw table.cell_error(r, 1,
                                 altitude ? "a span descends: altitude_end_km must be below altitude_km"
                                          : "a span ascends: time_end_s must be after time_s");
        if (bound == 0)
          throw table.cell_error(r, c,
                                 "a span row bounds the maximum over the span: it must be a lower bound (" +
                                     column + std::string(kBoundSuffix) + " = 1)");
      }
      series.abscissa.push_back(from * scale);
      series.abscissa_end.push_back(to * scale);
      series.values.push_back(table.rows[r][c]);
      series.lower_bound.push_back(bound);
      series.lines.push_back(table.lines[r]);
    }
    all.push_back(std::move(series));
  }
  if (all.empty()) throw table.header_error(0, "no <body>.<quantity> column");
  return all;
}

double span_maximum(const TrackView& track, BodyQuantity quantity, bool against_altitude, double from,
                    double to) {
  if (track.samples == 0) return kNaN;
  const std::array<double, 2> grid{from, to};
  std::array<GridLocation, 2> at;
  if (against_altitude) {
    locate_in_altitude({track.altitude_m, track.samples}, grid, at);
  } else {
    locate_in_time({track.t_s, track.samples}, grid, at);
  }
  if (!at[0].live()) return kNaN;
  double largest = body_quantity_at(track, quantity, at[0]);
  // the recorded samples strictly inside the span, then its end (or the track's last sample)
  const auto first = static_cast<std::size_t>(at[0].index) + 1;
  const std::size_t last = at[1].live() ? static_cast<std::size_t>(at[1].index) : track.samples - 1;
  for (std::size_t k = first; k <= last && k < track.samples; ++k)
    largest = std::max(largest, body_quantity_at(track, quantity, {static_cast<std::ptrdiff_t>(k), 0.0}));
  if (at[1].live()) largest = std::max(largest, body_quantity_at(track, quantity, at[1]));
  return largest;
}

namespace {

/// [row][run] values of a series under a track: a point row at its abscissa (grid rules), a span row the
/// run's span_maximum.
std::vector<double> series_run_values(const CampaignData& data, const io::H5Group& bodies,
                                      const fs::path& campaign_file, const MeasuredSeries& s,
                                      const std::string& track_name, std::size_t memory_budget_bytes) {
  const std::vector<std::string> names = track_bodies(data.bodies, track_name);
  if (names.empty()) {
    throw io::InputError(
        s.column, 0, 0, track_name,
        (is_component_selector(track_name) ? "no body holds that component in " : "no such body in ") +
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
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t row = order[i];
        values[row * data.runs + run] = s.is_span(row) ? span_maximum(track, s.quantity, s.against_altitude,
                                                                      s.abscissa[row], s.abscissa_end[row])
                                                       : body_quantity_at(track, s.quantity, at[i]);
      }
    }
  }
  return values;
}

}  // namespace

std::vector<MeasuredEvaluation> evaluate_measurements(const fs::path& campaign_file,
                                                      const std::vector<MeasuredSeries>& series,
                                                      std::optional<double> saturation_limit,
                                                      std::size_t memory_budget_bytes) {
  const CampaignData data = open_campaign(campaign_file, false);
  const io::H5Group bodies = data.file.root().open_group(layout::bodies::kGroup);
  std::vector<MeasuredEvaluation> evaluations;
  for (const MeasuredSeries& s : series) {
    std::vector<double> values =
        series_run_values(data, bodies, campaign_file, s, s.body, memory_budget_bytes);
    const std::size_t n = s.abscissa.size();
    const std::vector<RecordRow> rows = record_rows(s, saturation_limit);
    MeasuredEvaluation e;
    e.series = s;
    std::array<std::int64_t, 3> in_sigma{}, in_percentile{};
    for (std::size_t i = 0; i < n; ++i) {
      MeasuredPoint p;
      p.abscissa = s.abscissa[i];
      p.abscissa_end = s.abscissa_end[i];
      p.value = s.values[i];
      p.saturated = rows[i].lower_bound;
      p.bound = p.saturated ? rows[i].value : kNaN;
      const std::span<double> live_values(values.data() + i * data.runs, data.runs);
      p.band = summarize_values(live_values);  // live values now at the front
      const std::span<double> sorted(live_values.data(), static_cast<std::size_t>(p.band.live));
      std::sort(sorted.begin(), sorted.end());
      if (p.band.live >= 2) {
        ++e.points_compared;
        const double observed = rows[i].value;
        p.z = (p.value - p.band.mean) / p.band.std;
        p.percentile_rank = percentile_rank(sorted, observed);
        const double bandwidth = silverman_bandwidth(sorted);
        p.log_score = p.saturated ? kde_log_survival(sorted, observed, bandwidth)
                                  : kde_log_density(sorted, observed, bandwidth);
        e.log_likelihood += p.log_score;
        for (std::size_t k = 0; k < 3; ++k) {
          const double half = static_cast<double>(k + 1) * p.band.std;
          const double p_low = p.band.percentiles[2 - k], p_high = p.band.percentiles[4 + k];
          // a saturated (lower-bound) point is consistent with a band that reaches its bound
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

std::vector<RecordRow> record_rows(const MeasuredSeries& series, std::optional<double> saturation_limit) {
  std::vector<RecordRow> rows(series.values.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double value = series.values[i];
    if (series.lower_bound[i] != 0) {
      rows[i] = {value, true};
    } else if (saturation_limit && value >= *saturation_limit) {
      rows[i] = {*saturation_limit, true};
    } else {
      rows[i] = {value, false};
    }
  }
  return rows;
}

RecordValues record_values(const fs::path& campaign_file, const MeasuredSeries& series,
                           const std::string& track, std::size_t memory_budget_bytes) {
  const CampaignData data = open_campaign(campaign_file, false);
  const io::H5Group bodies = data.file.root().open_group(layout::bodies::kGroup);
  return {data.runs, data.seed,
          series_run_values(data, bodies, campaign_file, series, track, memory_budget_bytes)};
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

namespace {

/// Type-7 quantile of ascending replicates that may hold +-inf: between two order statistics of which one is
/// infinite, the outer one (so an interval end is never NaN and never narrower than the data).
double quantile_with_infinities(std::span<const double> sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto below = static_cast<std::size_t>(std::floor(h));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double a = sorted[below], b = sorted[above];
  if (std::isfinite(a) && std::isfinite(b)) return a + (h - std::floor(h)) * (b - a);
  if (a == b || h == std::floor(h)) return a;
  return p < 0.5 ? a : b;
}

/// Scores both hypotheses on the runs `take` (indices into [0, runs), repeats allowed).
std::array<HypothesisScore, 2> score_both(std::span<const RecordRow> rows,
                                          const std::array<std::span<const double>, 2>& values,
                                          std::size_t runs, std::span<const std::size_t> take) {
  std::array<HypothesisScore, 2> scores;
  std::array<std::vector<double>, 2> live;
  std::array<std::array<std::int64_t, 3>, 2> inside{};
  for (HypothesisScore& score : scores) {
    score.live.assign(rows.size(), 0);
    score.reach.assign(rows.size(), 0);
  }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t h = 0; h < 2; ++h) {
      live[h].clear();
      for (const std::size_t run : take) {
        const double v = values[h][r * runs + run];
        if (std::isfinite(v)) live[h].push_back(v);
      }
      std::sort(live[h].begin(), live[h].end());
      scores[h].live[r] = static_cast<std::int64_t>(live[h].size());
      scores[h].reach[r] = static_cast<std::int64_t>(
          live[h].end() - std::lower_bound(live[h].begin(), live[h].end(), rows[r].value));
    }
    if (live[0].size() < 2 || live[1].size() < 2) continue;
    for (std::size_t h = 0; h < 2; ++h) {
      HypothesisScore& score = scores[h];
      const std::span<const double> sorted = live[h];
      ++score.rows_compared;
      const double x = rows[r].value;
      for (std::size_t k = 0; k < 3; ++k) {
        const double high = percentile_type7(sorted, kBandProbabilities[4 + k]);
        const double low = percentile_type7(sorted, kBandProbabilities[2 - k]);
        inside[h][k] += (rows[r].lower_bound ? high >= x : (low <= x && x <= high)) ? 1 : 0;
      }
      score.log_likelihood +=
          rows[r].lower_bound
              ? std::log(static_cast<double>(score.reach[r]) / static_cast<double>(sorted.size()))
              : kde_log_density(sorted, x, silverman_bandwidth(sorted));
    }
  }
  for (std::size_t h = 0; h < 2; ++h) {
    for (std::size_t k = 0; k < 3; ++k) {
      scores[h].inside[k] = scores[h].rows_compared > 0 ? static_cast<double>(inside[h][k]) /
                                                              static_cast<double>(scores[h].rows_compared)
                                                        : kNaN;
    }
  }
  return scores;
}

}  // namespace

TwoHypotheses compare_two_hypotheses(std::span<const RecordRow> rows, std::span<const double> values_a,
                                     std::span<const double> values_b, std::size_t runs,
                                     const BootstrapSettings& settings) {
  const std::array<std::span<const double>, 2> values{values_a, values_b};
  TwoHypotheses result;
  result.runs = runs;
  result.resamples = settings.resamples;
  result.confidence = settings.confidence;
  std::vector<std::size_t> all(runs);
  std::iota(all.begin(), all.end(), std::size_t{0});
  result.score = score_both(rows, values, runs, all);
  result.rows_compared = result.score[0].rows_compared;
  result.log_ratio = result.score[0].log_likelihood - result.score[1].log_likelihood;

  // the conservative ratio: each lower-bound row's k/n at the Clopper-Pearson end least favourable to the
  // hypothesis the ratio favours (lower for it, upper for the other)
  const std::size_t favoured = result.log_ratio >= 0.0 ? 0 : 1;
  std::array<double, 2> conservative{};
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::int64_t n_a = result.score[0].live[r], n_b = result.score[1].live[r];
    if (n_a < 2 || n_b < 2) continue;
    for (std::size_t h = 0; h < 2; ++h) {
      const HypothesisScore& score = result.score[h];
      if (!rows[r].lower_bound) {
        // the KDE term, unchanged: recomputed from the same live values
        std::vector<double> live;
        for (std::size_t run = 0; run < runs; ++run)
          if (std::isfinite(values[h][r * runs + run])) live.push_back(values[h][r * runs + run]);
        std::sort(live.begin(), live.end());
        conservative[h] += kde_log_density(live, rows[r].value, silverman_bandwidth(live));
        continue;
      }
      const Interval ci = clopper_pearson(score.reach[r], score.live[r], settings.confidence);
      conservative[h] += std::log(h == favoured ? ci.low : ci.high);
    }
  }
  result.log_ratio_conservative = conservative[0] - conservative[1];

  const auto resamples = static_cast<std::size_t>(std::max(settings.resamples, 0));
  if (resamples == 0 || runs == 0) return result;
  std::vector<double> replicates(
      9 * resamples);  // [statistic][resample]: inside A k, inside B k, lnL A, B, ratio
  for (std::size_t b = 0; b < resamples; ++b) {
    const std::vector<std::size_t> take = bootstrap_resample(settings, b, runs);
    const std::array<HypothesisScore, 2> s = score_both(rows, values, runs, take);
    for (std::size_t k = 0; k < 3; ++k) {
      replicates[k * resamples + b] = s[0].inside[k];
      replicates[(3 + k) * resamples + b] = s[1].inside[k];
    }
    replicates[6 * resamples + b] = s[0].log_likelihood;
    replicates[7 * resamples + b] = s[1].log_likelihood;
    replicates[8 * resamples + b] = s[0].log_likelihood - s[1].log_likelihood;
  }
  const double tail = 0.5 * (1.0 - settings.confidence);
  std::array<Interval, 9> intervals;
  for (std::size_t i = 0; i < 9; ++i) {
    const std::span<double> column(replicates.data() + i * resamples, resamples);
    // NaN replicates (a resample with no row scored, or inf - inf) are left out
    const auto finite_end =
        std::partition(column.begin(), column.end(), [](double v) { return !std::isnan(v); });
    const std::span<double> kept(column.begin(), finite_end);
    std::sort(kept.begin(), kept.end());
    intervals[i] = {quantile_with_infinities(kept, tail), quantile_with_infinities(kept, 1.0 - tail)};
  }
  for (std::size_t k = 0; k < 3; ++k) {
    result.inside_interval[0][k] = intervals[k];
    result.inside_interval[1][k] = intervals[3 + k];
  }
  result.log_likelihood_interval = {intervals[6], intervals[7]};
  result.log_ratio_interval = intervals[8];
  return result;
}

TwoHypotheses two_hypotheses_of_campaign(const fs::path& campaign_file, const MeasuredSeries& series,
                                         const std::string& track_a, const std::string& track_b,
                                         std::optional<double> saturation_limit, int resamples,
                                         std::size_t memory_budget_bytes) {
  const RecordValues a = record_values(campaign_file, series, track_a, memory_budget_bytes);
  const RecordValues b = record_values(campaign_file, series, track_b, memory_budget_bytes);
  const std::vector<RecordRow> rows = record_rows(series, saturation_limit);
  BootstrapSettings settings;
  settings.resamples = resamples;
  settings.seed = a.seed;
  settings.slot = bootstrap_slot("hypotheses:" + series.column);
  TwoHypotheses result = compare_two_hypotheses(rows, a.values, b.values, a.runs, settings);
  result.run_values = {a.values, b.values};
  return result;
}

}  // namespace breakup::statistics
