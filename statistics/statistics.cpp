#include "statistics/statistics.hpp"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/special_functions/beta.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "samplers/samplers.hpp"

namespace breakup::statistics {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

double lerp(const double* column, const GridLocation& at, std::size_t stride = 1, std::size_t component = 0) {
  const std::size_t i = static_cast<std::size_t>(at.index);
  const double a = column[i * stride + component];
  if (at.weight == 0.0) return a;
  const double b = column[(i + 1) * stride + component];
  return (1.0 - at.weight) * a + at.weight * b;
}

std::array<double, 3> lerp3(const double* column, const GridLocation& at) {
  return {lerp(column, at, 3, 0), lerp(column, at, 3, 1), lerp(column, at, 3, 2)};
}

double norm3(const std::array<double, 3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double student_t_quantile(std::int64_t degrees, double p) {
  return boost::math::quantile(boost::math::students_t(static_cast<double>(degrees)), p);
}

GridLocation locate_time(std::span<const double> t_s, double t) {
  if (t_s.empty() || !(t >= t_s.front()) || !(t <= t_s.back())) return {};
  const auto upper = std::upper_bound(t_s.begin(), t_s.end(), t);
  if (upper == t_s.end()) return {static_cast<std::ptrdiff_t>(t_s.size() - 1), 0.0};
  const std::ptrdiff_t i = (upper - t_s.begin()) - 1;
  const double t0 = t_s[static_cast<std::size_t>(i)];
  const double t1 = *upper;
  return {i, t == t0 ? 0.0 : (t - t0) / (t1 - t0)};
}

/// Type 7 of n ascending order statistics, order_statistic(i) giving the i-th (0-based).
template <class OrderStatistic>
double type7(std::size_t n, double p, OrderStatistic&& order_statistic) {
  if (n == 0) return kNaN;
  const double h = static_cast<double>(n - 1) * p;
  const double below = std::floor(h);
  const std::size_t i = static_cast<std::size_t>(below);
  if (i + 1 >= n) return order_statistic(n - 1);
  const double fraction = h - below;
  const double x = order_statistic(i);
  return fraction == 0.0 ? x : x + fraction * (order_statistic(i + 1) - x);
}

/// The n indices of bootstrap resample r, in draw order: draw d gives 2d and 2d + 1 as floor(n w / 2^32) of
/// its high and low 32-bit words w (n < 2^32).
template <class Use>
void resample_indices(const BootstrapSettings& settings, std::size_t r, std::size_t n, Use&& use) {
  const samplers::Stream stream(settings.seed, r, settings.slot);
  for (std::size_t j = 0; j < n; j += 2) {
    const std::uint64_t bits = stream.bits(j / 2);
    use(static_cast<std::size_t>(((bits >> 32) * n) >> 32));
    if (j + 1 < n) use(static_cast<std::size_t>(((bits & 0xFFFF'FFFFu) * n) >> 32));
  }
}

/// Puts the order statistics of the ascending distinct `ranks` (positions in [first, last)) at their sorted
/// positions: nth_element on the middle rank, then the ranks left and right of it in their own sub-ranges.
void select_ranks(std::span<double> values, std::span<const std::size_t> ranks, std::size_t first,
                  std::size_t last) {
  if (ranks.empty() || last - first < 2) return;
  const std::size_t middle = ranks.size() / 2;
  const std::size_t pivot = ranks[middle];
  std::nth_element(values.begin() + static_cast<std::ptrdiff_t>(first),
                   values.begin() + static_cast<std::ptrdiff_t>(pivot),
                   values.begin() + static_cast<std::ptrdiff_t>(last));
  select_ranks(values, ranks.first(middle), first, pivot);
  select_ranks(values, ranks.subspan(middle + 1), pivot + 1, last);
}

constexpr std::size_t kMaxSelectionBuckets = 1024;

/// Equal-width value buckets over [lowest, highest]; the bucket index is non-decreasing in the value (IEEE
/// subtraction, multiplication by a positive factor and truncation are all monotone), so bucket b holds
/// exactly the order statistics at sorted positions [start_b, start_b + count_b).
struct ValueBuckets {
  double lowest;
  double scale;
  std::size_t last;  // index of the top bucket
  std::size_t of(double v) const { return std::min(last, static_cast<std::size_t>((v - lowest) * scale)); }
};

/// The order statistics of `values` at the ascending distinct `ranks`, into `selected`: one pass moves the
/// values of the buckets that hold a rank to the front (a few per cent of them when the values spread), and
/// select_ranks finds the ranks among those. `counts` holds the bucket counts of `values`.
void select_ranks_bucketed(std::span<double> values, std::span<const std::size_t> ranks,
                           const ValueBuckets& buckets, std::span<const std::uint32_t> counts,
                           std::span<double> selected) {
  std::array<bool, kMaxSelectionBuckets> holds_rank;
  std::fill_n(holds_rank.begin(), counts.size(), false);
  std::array<std::size_t, 2 * kBandProbabilities.size()> bucket_of_rank{}, start_of_rank{};
  std::size_t bucket = 0, start = 0;
  for (std::size_t i = 0; i < ranks.size(); ++i) {
    while (start + counts[bucket] <= ranks[i]) start += counts[bucket++];
    holds_rank[bucket] = true;
    bucket_of_rank[i] = bucket;
    start_of_rank[i] = start;  // sorted position of the bucket's first value
  }
  std::size_t front = 0;
  for (double& v : values) {
    if (holds_rank[buckets.of(v)]) std::swap(v, values[front++]);
  }
  // In the front, the values of the rank-holding buckets in bucket order: bucket b starts at the counts of
  // the rank-holding buckets below b.
  std::array<std::size_t, 2 * kBandProbabilities.size()> local{};
  std::size_t below = 0;
  for (std::size_t i = 0, b = 0; i < ranks.size(); ++i) {
    for (; b < bucket_of_rank[i]; ++b) below += holds_rank[b] ? counts[b] : 0;
    local[i] = below + (ranks[i] - start_of_rank[i]);
  }
  select_ranks(values, std::span<const std::size_t>(local.data(), ranks.size()), 0, front);
  for (std::size_t i = 0; i < ranks.size(); ++i) selected[i] = values[local[i]];
}

}  // namespace

double percentile_type7(std::span<const double> sorted, double p) {
  return type7(sorted.size(), p, [&](std::size_t i) { return sorted[i]; });
}

std::int64_t order_statistic_minimum_runs(double p, double confidence) {
  return static_cast<std::int64_t>(std::ceil(std::log(1.0 - confidence) / std::log(p)));
}

int supported_sigma_level(std::int64_t live) {
  int level = 0;
  for (int k = 1; k <= 3; ++k) {
    if (live >= order_statistic_minimum_runs(kBandProbabilities[static_cast<std::size_t>(3 + k)])) level = k;
  }
  return level;
}

BandPoint summarize_values(std::span<double> values) {
  const auto finite_end =
      std::partition(values.begin(), values.end(), [](double v) { return !std::isnan(v); });
  const std::span<double> live(values.begin(), finite_end);
  BandPoint point;
  point.live = static_cast<std::int64_t>(live.size());
  if (live.empty()) return point;
  // two-pass mean and variance (no division per value, unlike the streaming form)
  double sum = 0.0, lowest = live.front(), highest = live.front();
  for (const double v : live) {
    sum += v;
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
  }
  const double n = static_cast<double>(live.size());
  point.mean = sum / n;
  point.min = lowest;
  point.max = highest;
  // Bucketing needs a finite, non-zero value range; otherwise (all equal, infinities) plain selection.
  const std::size_t bucket_count = std::clamp<std::size_t>(live.size() / 4, 1, kMaxSelectionBuckets);
  const double range = highest - lowest;
  const double scale = static_cast<double>(bucket_count) / range;
  const bool bucketed = bucket_count > 1 && range > 0.0 && std::isfinite(range) && std::isfinite(scale) &&
                        live.size() <= std::numeric_limits<std::uint32_t>::max();
  const ValueBuckets buckets{lowest, scale, bucket_count - 1};
  std::array<std::uint32_t, kMaxSelectionBuckets> counts;
  std::fill_n(counts.begin(), bucket_count, 0u);
  double squares = 0.0;
  for (const double v : live) {
    squares += (v - point.mean) * (v - point.mean);
    if (bucketed) ++counts[buckets.of(v)];
  }
  if (live.size() > 1) point.std = std::sqrt(squares / (n - 1.0));
  // Type 7 reads the order statistics floor(h) and floor(h) + 1 only: selecting those gives the values a
  // full sort would.
  std::array<std::size_t, 2 * kBandProbabilities.size()> ranks{};
  std::size_t count = 0;
  for (const double p : kBandProbabilities) {
    const auto below = static_cast<std::size_t>(std::floor(static_cast<double>(live.size() - 1) * p));
    for (const std::size_t rank : {below, below + 1}) {
      if (rank < live.size() && (count == 0 || rank > ranks[count - 1])) ranks[count++] = rank;
    }
  }
  const std::span<const std::size_t> wanted(ranks.data(), count);
  std::array<double, 2 * kBandProbabilities.size()> selected{};
  if (bucketed) {
    select_ranks_bucketed(live, wanted, buckets, std::span(counts.data(), bucket_count), selected);
  } else {
    select_ranks(live, wanted, 0, live.size());
    for (std::size_t i = 0; i < count; ++i) selected[i] = live[wanted[i]];
  }
  const auto order_statistic = [&](std::size_t rank) {
    return selected[static_cast<std::size_t>(std::find(wanted.begin(), wanted.end(), rank) - wanted.begin())];
  };
  for (std::size_t k = 0; k < kBandProbabilities.size(); ++k) {
    point.percentiles[k] = type7(live.size(), kBandProbabilities[k], order_statistic);
  }
  return point;
}

void RunningMoments::add(double value) {
  ++count_;
  const double delta = value - mean_;
  mean_ += delta / static_cast<double>(count_);
  sum_squares_ += delta * (value - mean_);
  min_ = count_ == 1 ? value : std::min(min_, value);
  max_ = count_ == 1 ? value : std::max(max_, value);
}

double RunningMoments::std() const {
  return std::sqrt(variance());
}

MomentSummary summarize_moments(std::span<const double> values, double confidence) {
  RunningMoments moments;
  for (const double v : values) {
    if (std::isfinite(v)) moments.add(v);
  }
  MomentSummary summary;
  summary.count = moments.count();
  summary.mean = moments.mean();
  summary.std = moments.std();
  summary.min = moments.min();
  summary.max = moments.max();
  if (summary.count < 2) return summary;
  const auto n = summary.count;
  const double upper_p = 0.5 * (1.0 + confidence);
  const double half_width =
      student_t_quantile(n - 1, upper_p) * summary.std / std::sqrt(static_cast<double>(n));
  summary.mean_interval = {summary.mean - half_width, summary.mean + half_width};
  const boost::math::chi_squared chi2(static_cast<double>(n - 1));
  const double scale = summary.std * std::sqrt(static_cast<double>(n - 1));
  summary.std_interval = {scale / std::sqrt(boost::math::quantile(chi2, upper_p)),
                          scale / std::sqrt(boost::math::quantile(chi2, 1.0 - upper_p))};
  return summary;
}

Interval clopper_pearson(std::int64_t successes, std::int64_t trials, double confidence) {
  if (trials <= 0 || successes < 0 || successes > trials) return {};
  const double alpha = 1.0 - confidence;
  const double k = static_cast<double>(successes);
  const double n = static_cast<double>(trials);
  Interval interval{0.0, 1.0};
  if (successes > 0) interval.low = boost::math::ibeta_inv(k, n - k + 1.0, 0.5 * alpha);
  if (successes < trials) interval.high = boost::math::ibeta_inv(k + 1.0, n - k, 1.0 - 0.5 * alpha);
  return interval;
}

namespace {

/// The central `confidence` interval of each statistic's bootstrap replicates (`replicates` holds them as
/// [statistic][resample], `resamples` per statistic; sorted in place): type-7 percentiles of the tails.
void percentile_intervals_of_replicates(std::vector<double>& replicates, std::size_t resamples,
                                        double confidence, std::vector<Interval>& intervals) {
  const double tail = 0.5 * (1.0 - confidence);
  for (std::size_t s = 0; s < intervals.size(); ++s) {
    const std::span<double> column(replicates.data() + s * resamples, resamples);
    std::sort(column.begin(), column.end());
    intervals[s] = {percentile_type7(column, tail), percentile_type7(column, 1.0 - tail)};
  }
}

}  // namespace

std::uint32_t bootstrap_slot(std::string_view name) {
  std::uint64_t hash = 1469598103934665603ull;  // not FNV's basis: see the header
  for (const char c : name) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return samplers::kFirstPostProcessingSlot + static_cast<std::uint32_t>(hash % 0xFFFFu);
}

std::vector<std::size_t> bootstrap_resample(const BootstrapSettings& settings, std::size_t r, std::size_t n) {
  std::vector<std::size_t> indices;
  indices.reserve(n);
  resample_indices(settings, r, n, [&](std::size_t index) { indices.push_back(index); });
  return indices;
}

std::vector<Interval> bootstrap_intervals(std::span<const double> values, const SampleStatistics& statistics,
                                          std::size_t statistic_count, const BootstrapSettings& settings) {
  std::vector<Interval> intervals(statistic_count);
  const std::size_t n = values.size();
  if (n == 0 || settings.resamples <= 0) return intervals;
  const auto resamples = static_cast<std::size_t>(settings.resamples);
  std::vector<double> replicates(statistic_count * resamples);  // [statistic][resample]
  std::vector<double> sample(n);
  std::vector<double> result(statistic_count);
  for (std::size_t r = 0; r < resamples; ++r) {
    std::size_t j = 0;
    resample_indices(settings, r, n, [&](std::size_t index) { sample[j++] = values[index]; });
    statistics(sample, result);
    for (std::size_t s = 0; s < statistic_count; ++s) replicates[s * resamples + r] = result[s];
  }
  percentile_intervals_of_replicates(replicates, resamples, settings.confidence, intervals);
  return intervals;
}

std::vector<Interval> bootstrap_percentile_intervals(std::span<const double> values,
                                                     std::span<const double> probabilities,
                                                     const BootstrapSettings& settings) {
  const std::size_t statistic_count = probabilities.size();
  std::vector<Interval> intervals(statistic_count);
  const std::size_t n = values.size();
  if (n == 0 || settings.resamples <= 0) return intervals;
  const auto resamples = static_cast<std::size_t>(settings.resamples);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> sorted(n);
  std::vector<std::size_t> rank_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    sorted[i] = values[order[i]];
    rank_of[order[i]] = i;
  }
  // the positions in a sorted resample that type 7 reads, ascending
  std::vector<std::size_t> positions;
  for (const double p : probabilities) {
    type7(n, p, [&](std::size_t i) {
      positions.push_back(i);
      return 0.0;
    });
  }
  std::sort(positions.begin(), positions.end());
  positions.erase(std::unique(positions.begin(), positions.end()), positions.end());
  std::vector<double> at_position(positions.size());
  std::vector<std::uint32_t> multiplicity(n);  // how often the resample drew each order statistic of values
  std::vector<double> replicates(statistic_count * resamples);  // [statistic][resample]
  for (std::size_t r = 0; r < resamples; ++r) {
    std::fill(multiplicity.begin(), multiplicity.end(), 0u);
    resample_indices(settings, r, n, [&](std::size_t index) { ++multiplicity[rank_of[index]]; });
    std::size_t below = 0, rank = 0;  // resample values below order statistic `rank` of values
    for (std::size_t k = 0; k < positions.size(); ++k) {
      while (below + multiplicity[rank] <= positions[k]) below += multiplicity[rank++];
      at_position[k] = sorted[rank];
    }
    const auto order_statistic = [&](std::size_t i) {
      return at_position[static_cast<std::size_t>(std::lower_bound(positions.begin(), positions.end(), i) -
                                                  positions.begin())];
    };
    for (std::size_t s = 0; s < statistic_count; ++s)
      replicates[s * resamples + r] = type7(n, probabilities[s], order_statistic);
  }
  percentile_intervals_of_replicates(replicates, resamples, settings.confidence, intervals);
  return intervals;
}

std::vector<ConvergenceRow> convergence_table(std::span<const double> values) {
  std::vector<ConvergenceRow> rows;
  RunningMoments moments;
  std::int64_t next = 16;
  std::int64_t finite = 0;
  for (const double v : values) finite += std::isfinite(v) ? 1 : 0;
  auto emit = [&] {
    ConvergenceRow row;
    row.count = moments.count();
    row.mean = moments.mean();
    row.std = moments.std();
    if (row.count >= 2) {
      const double root_n = std::sqrt(static_cast<double>(row.count));
      row.mean_half_width = student_t_quantile(row.count - 1, 0.975) * row.std / root_n;
      row.mean_cov = row.std / (std::abs(row.mean) * root_n);
    }
    rows.push_back(row);
  };
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    moments.add(v);
    if (moments.count() == next && next < finite) {
      emit();
      next *= 2;
    }
  }
  if (finite > 0) emit();
  return rows;
}

std::vector<double> average_ranks(std::span<const double> values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(n);
  for (std::size_t start = 0; start < n;) {
    std::size_t end = start + 1;
    while (end < n && values[order[end]] == values[order[start]]) ++end;
    const double rank = 0.5 * static_cast<double>(start + 1 + end);  // mean of positions start+1 .. end
    for (std::size_t i = start; i < end; ++i) ranks[order[i]] = rank;
    start = end;
  }
  return ranks;
}

double pearson_correlation(std::span<const double> x, std::span<const double> y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return kNaN;
  double mean_x = 0.0, mean_y = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean_x += x[i];
    mean_y += y[i];
  }
  mean_x /= static_cast<double>(n);
  mean_y /= static_cast<double>(n);
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - mean_x;
    const double dy = y[i] - mean_y;
    sxy += dx * dy;
    sxx += dx * dx;
    syy += dy * dy;
  }
  if (sxx == 0.0 || syy == 0.0) return kNaN;
  return sxy / std::sqrt(sxx * syy);
}

double spearman_correlation(std::span<const double> x, std::span<const double> y) {
  const std::vector<double> rx = average_ranks(x);
  const std::vector<double> ry = average_ranks(y);
  return pearson_correlation(rx, ry);
}

namespace {

std::vector<std::size_t> order_of(std::span<const double> x) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  return order;
}

double mean_of(std::span<const double> y) {
  double sum = 0.0;
  for (const double v : y) sum += v;
  return sum / static_cast<double>(y.size());
}

}  // namespace

double sobol_first_order_binned(std::span<const double> x, std::span<const double> y) {
  const std::size_t n = std::min(x.size(), y.size());
  const auto bins = static_cast<std::size_t>(std::floor(std::sqrt(static_cast<double>(n))));
  if (bins < 2 || n <= bins) return kNaN;
  const std::vector<std::size_t> order = order_of(x.first(n));
  const double mean = mean_of(y.first(n));
  double between = 0.0, within = 0.0, total = 0.0;
  for (std::size_t b = 0; b < bins; ++b) {
    const std::size_t begin = b * n / bins;
    const std::size_t end = (b + 1) * n / bins;
    double bin_mean = 0.0;
    for (std::size_t i = begin; i < end; ++i) bin_mean += y[order[i]];
    bin_mean /= static_cast<double>(end - begin);
    between += static_cast<double>(end - begin) * (bin_mean - mean) * (bin_mean - mean);
    for (std::size_t i = begin; i < end; ++i) {
      const double d = y[order[i]] - bin_mean;
      within += d * d;
    }
  }
  for (std::size_t i = 0; i < n; ++i) total += (y[i] - mean) * (y[i] - mean);
  if (total == 0.0) return kNaN;
  const double mean_square_within = within / static_cast<double>(n - bins);
  return (between - static_cast<double>(bins - 1) * mean_square_within) / total;
}

double sobol_first_order_rank(std::span<const double> x, std::span<const double> y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 3) return kNaN;
  const std::vector<std::size_t> order = order_of(x.first(n));
  const double mean = mean_of(y.first(n));
  double variance = 0.0;
  for (std::size_t i = 0; i < n; ++i) variance += (y[i] - mean) * (y[i] - mean);
  variance /= static_cast<double>(n);
  if (variance == 0.0) return kNaN;
  double neighbour_covariance = 0.0;
  for (std::size_t j = 0; j + 1 < n; ++j) {
    neighbour_covariance += (y[order[j]] - mean) * (y[order[j + 1]] - mean);
  }
  return neighbour_covariance / static_cast<double>(n - 1) / variance;
}

std::vector<std::size_t> nearest_neighbours(std::span<const double> points, std::size_t dimension) {
  const std::size_t n = dimension == 0 ? 0 : points.size() / dimension;
  std::vector<std::size_t> neighbours(n, 0);
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = points.data() + i * dimension;
    for (std::size_t j = i + 1; j < n; ++j) {
      const double* q = points.data() + j * dimension;
      double d2 = 0.0;
      for (std::size_t c = 0; c < dimension; ++c) d2 += (p[c] - q[c]) * (p[c] - q[c]);
      if (d2 < best[i]) {
        best[i] = d2;
        neighbours[i] = j;
      }
      if (d2 < best[j]) {
        best[j] = d2;
        neighbours[j] = i;
      }
    }
  }
  return neighbours;
}

double sobol_first_order_neighbours(std::span<const double> y, std::span<const std::size_t> neighbours) {
  const std::size_t n = std::min(y.size(), neighbours.size());
  if (n < 3) return kNaN;
  const double mean = mean_of(y.first(n));
  double variance = 0.0, covariance = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    variance += (y[i] - mean) * (y[i] - mean);
    covariance += (y[i] - mean) * (y[neighbours[i]] - mean);
  }
  return variance == 0.0 ? kNaN : covariance / variance;
}

Histogram::Histogram(std::vector<double> bin_edges)
    : edges(std::move(bin_edges)), counts(edges.size() > 1 ? edges.size() - 1 : 0, 0) {}

void Histogram::add(double value) {
  if (std::isnan(value) || counts.empty()) return;
  if (value < edges.front()) {
    ++underflow;
  } else if (value > edges.back()) {
    ++overflow;
  } else {
    const auto upper = std::upper_bound(edges.begin(), edges.end(), value);
    const auto bin =
        std::min<std::size_t>(static_cast<std::size_t>(upper - edges.begin()) - 1, counts.size() - 1);
    ++counts[bin];
  }
}

std::int64_t Histogram::total() const {
  return std::accumulate(counts.begin(), counts.end(), std::int64_t{0}) + underflow + overflow;
}

std::vector<double> even_edges(double low, double high, int bins) {
  std::vector<double> edges(static_cast<std::size_t>(bins) + 1);
  for (int i = 0; i <= bins; ++i) {
    edges[static_cast<std::size_t>(i)] =
        low + (high - low) * static_cast<double>(i) / static_cast<double>(bins);
  }
  return edges;
}

double percentile_rank(std::span<const double> sorted, double x) {
  if (sorted.empty()) return kNaN;
  const auto lower = std::lower_bound(sorted.begin(), sorted.end(), x);
  const auto upper = std::upper_bound(lower, sorted.end(), x);
  const double below = static_cast<double>(lower - sorted.begin());
  const double equal = static_cast<double>(upper - lower);
  return (below + 0.5 * equal) / static_cast<double>(sorted.size());
}

double silverman_bandwidth(std::span<const double> sorted) {
  const std::size_t n = sorted.size();
  if (n == 0) return kNaN;
  RunningMoments moments;
  for (const double v : sorted) moments.add(v);
  const double s = n > 1 ? moments.std() : 0.0;
  const double iqr = percentile_type7(sorted, 0.75) - percentile_type7(sorted, 0.25);
  double spread = iqr > 0.0 ? std::min(s, iqr / 1.349) : s;
  if (!(spread > 0.0)) spread = s;
  const double scale = 0.9 * std::pow(static_cast<double>(n), -0.2);
  if (spread > 0.0) return scale * spread;
  return std::max(1e-12, 1e-6 * std::abs(percentile_type7(sorted, 0.5)));
}

double kde_log_density(std::span<const double> values, double x, double bandwidth) {
  if (values.empty()) return -std::numeric_limits<double>::infinity();
  // log-sum-exp over the kernels, so far-away points give a finite (very negative) score
  double largest = -std::numeric_limits<double>::infinity();
  for (const double v : values)
    largest = std::max(largest, -0.5 * ((x - v) / bandwidth) * ((x - v) / bandwidth));
  double sum = 0.0;
  for (const double v : values)
    sum += std::exp(-0.5 * ((x - v) / bandwidth) * ((x - v) / bandwidth) - largest);
  return largest + std::log(sum / static_cast<double>(values.size())) -
         std::log(bandwidth * std::sqrt(2.0 * std::numbers::pi));
}

double kde_log_survival(std::span<const double> values, double limit, double bandwidth) {
  if (values.empty()) return -std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (const double v : values) sum += 0.5 * std::erfc((limit - v) / (bandwidth * std::numbers::sqrt2));
  if (sum > 0.0) return std::log(sum / static_cast<double>(values.size()));
  // every kernel's tail underflows: use the nearest kernel's asymptotic Gaussian tail
  const double z = (limit - *std::max_element(values.begin(), values.end())) / bandwidth;
  return -0.5 * z * z - std::log(z * std::sqrt(2.0 * std::numbers::pi)) -
         std::log(static_cast<double>(values.size()));
}

// ---------------------------------------------------------------------------------------------------------------

std::string_view name_of(BodyQuantity quantity) {
  static constexpr std::array<std::string_view, kBodyQuantityCount> names{"omega_norm_deg_s",
                                                                          "omega_x_deg_s",
                                                                          "omega_y_deg_s",
                                                                          "omega_z_deg_s",
                                                                          "roll_deg",
                                                                          "pitch_deg",
                                                                          "yaw_deg",
                                                                          "speed_m_s",
                                                                          "altitude_km",
                                                                          "temperature_K",
                                                                          "heat_flux_max_W_m2",
                                                                          "heat_flux_stag_W_m2",
                                                                          "drag_N",
                                                                          "mass_kg"};
  return names[static_cast<std::size_t>(quantity)];
}

std::string_view unit_of(BodyQuantity quantity) {
  static constexpr std::array<std::string_view, kBodyQuantityCount> units{
      "deg/s", "deg/s", "deg/s", "deg/s", "deg", "deg", "deg", "m/s", "km", "K", "W/m^2", "W/m^2", "N", "kg"};
  return units[static_cast<std::size_t>(quantity)];
}

std::string_view name_of(PairQuantity quantity) {
  return quantity == PairQuantity::relative_speed_m_s ? "relative_speed_m_s" : "distance_m";
}

void locate_in_time(std::span<const double> t_s, std::span<const double> grid_t_s,
                    std::span<GridLocation> locations) {
  std::size_t i = 0;
  const std::size_t n = t_s.size();
  for (std::size_t g = 0; g < grid_t_s.size(); ++g) {
    const double t = grid_t_s[g];
    if (n == 0 || !(t >= t_s.front()) || !(t <= t_s.back())) {
      locations[g] = {};
      continue;
    }
    while (i + 1 < n && t_s[i + 1] <= t) ++i;
    if (i + 1 == n || t == t_s[i]) {
      locations[g] = {static_cast<std::ptrdiff_t>(i), 0.0};
    } else {
      locations[g] = {static_cast<std::ptrdiff_t>(i), (t - t_s[i]) / (t_s[i + 1] - t_s[i])};
    }
  }
}

void locate_in_altitude(std::span<const double> altitude_m, std::span<const double> grid_altitude_m,
                        std::span<GridLocation> locations) {
  std::fill(locations.begin(), locations.end(), GridLocation{});
  const std::size_t n = altitude_m.size();
  const std::size_t grid = grid_altitude_m.size();
  if (n == 0) return;
  std::size_t g = 0;
  while (g < grid && grid_altitude_m[g] > altitude_m[0]) ++g;  // above the start: never crossed downwards
  while (g < grid && grid_altitude_m[g] == altitude_m[0]) locations[g++] = {0, 0.0};
  double lowest = altitude_m[0];
  for (std::size_t i = 0; i + 1 < n && g < grid; ++i) {
    const double next = altitude_m[i + 1];
    if (next < lowest) {
      // grid points in [next, lowest) are crossed for the first time in this interval; h < lowest <= alt_i
      const double above = altitude_m[i];
      while (g < grid && grid_altitude_m[g] >= next) {
        locations[g] = {static_cast<std::ptrdiff_t>(i), (above - grid_altitude_m[g]) / (above - next)};
        ++g;
      }
      lowest = next;
    }
  }
}

std::array<double, 3> roll_pitch_yaw_rad(const std::array<double, 4>& q, double latitude_rad,
                                         double longitude_rad) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  // R_FB (body -> ECEF) of the unit quaternion
  const double r_fb[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                             {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                             {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  const double sp = std::sin(latitude_rad), cp = std::cos(latitude_rad);
  const double sl = std::sin(longitude_rad), cl = std::cos(longitude_rad);
  // rows of R_NF: north, east, down unit vectors in ECEF components
  const double r_nf[3][3] = {{-sp * cl, -sp * sl, cp}, {-sl, cl, 0.0}, {-cp * cl, -cp * sl, -sp}};
  double r_nb[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      r_nb[i][j] = r_nf[i][0] * r_fb[0][j] + r_nf[i][1] * r_fb[1][j] + r_nf[i][2] * r_fb[2][j];
    }
  }
  const double pitch = std::asin(std::clamp(-r_nb[2][0], -1.0, 1.0));
  const double roll = std::atan2(r_nb[2][1], r_nb[2][2]);
  const double yaw = std::atan2(r_nb[1][0], r_nb[0][0]);
  return {roll, pitch, yaw};
}

namespace {

/// Roll, pitch, yaw [deg] of the blended quaternion at a live location.
std::array<double, 3> attitude_deg_at(const TrackView& track, const GridLocation& at) {
  const std::size_t i = static_cast<std::size_t>(at.index);
  std::array<double, 4> q{};
  const double* q0 = track.q_FB_wxyz + 4 * i;
  double latitude = track.latitude_deg[i];
  double longitude = track.longitude_deg[i];
  if (at.weight == 0.0) {
    q = {q0[0], q0[1], q0[2], q0[3]};
  } else {
    const double* q1 = q0 + 4;
    const double sign = (q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3]) < 0.0 ? -1.0 : 1.0;
    double norm = 0.0;
    for (std::size_t c = 0; c < 4; ++c) {
      q[c] = (1.0 - at.weight) * q0[c] + at.weight * sign * q1[c];
      norm += q[c] * q[c];
    }
    for (double& c : q) c /= std::sqrt(norm);
    latitude = lerp(track.latitude_deg, at);
    double d_longitude = track.longitude_deg[i + 1] - longitude;
    d_longitude -= 360.0 * std::round(d_longitude / 360.0);  // across the antimeridian
    longitude += at.weight * d_longitude;
  }
  const auto angles = roll_pitch_yaw_rad(q, latitude / kDegPerRad, longitude / kDegPerRad);
  return {angles[0] * kDegPerRad, angles[1] * kDegPerRad, angles[2] * kDegPerRad};
}

}  // namespace

double body_quantity_at(const TrackView& track, BodyQuantity quantity, const GridLocation& at) {
  if (!at.live()) return kNaN;
  switch (quantity) {
    case BodyQuantity::omega_norm_deg_s:
      return norm3(lerp3(track.omega_B_rad_s, at)) * kDegPerRad;
    case BodyQuantity::omega_x_deg_s:
      return lerp(track.omega_B_rad_s, at, 3, 0) * kDegPerRad;
    case BodyQuantity::omega_y_deg_s:
      return lerp(track.omega_B_rad_s, at, 3, 1) * kDegPerRad;
    case BodyQuantity::omega_z_deg_s:
      return lerp(track.omega_B_rad_s, at, 3, 2) * kDegPerRad;
    case BodyQuantity::roll_deg:
    case BodyQuantity::pitch_deg:
    case BodyQuantity::yaw_deg:
      return attitude_deg_at(
          track, at)[static_cast<std::size_t>(quantity) - static_cast<std::size_t>(BodyQuantity::roll_deg)];
    case BodyQuantity::speed_m_s:
      return lerp(track.speed_m_s, at);
    case BodyQuantity::altitude_km:
      return lerp(track.altitude_m, at) / 1000.0;
    case BodyQuantity::temperature_K:
      return lerp(track.temperature_K, at);
    case BodyQuantity::heat_flux_max_W_m2:
      return lerp(track.heat_flux_max_W_m2, at);
    case BodyQuantity::heat_flux_stag_W_m2:
      return lerp(track.heat_flux_stag_W_m2, at);
    case BodyQuantity::drag_N:
      return lerp(track.drag_N, at);
    case BodyQuantity::mass_kg:
      return lerp(track.mass_kg, at);
  }
  return kNaN;
}

void body_quantities_at(const TrackView& track, const GridLocation& at,
                        std::span<double, kBodyQuantityCount> values) {
  if (!at.live()) {
    std::fill(values.begin(), values.end(), kNaN);
    return;
  }
  const auto attitude = attitude_deg_at(track, at);
  for (std::size_t q = 0; q < kBodyQuantityCount; ++q) {
    const auto quantity = static_cast<BodyQuantity>(q);
    const bool angle = quantity == BodyQuantity::roll_deg || quantity == BodyQuantity::pitch_deg ||
                       quantity == BodyQuantity::yaw_deg;
    values[q] = angle ? attitude[q - static_cast<std::size_t>(BodyQuantity::roll_deg)]
                      : body_quantity_at(track, quantity, at);
  }
}

double pair_quantity_at(const TrackView& a, const TrackView& b, PairQuantity quantity, double t_s) {
  const GridLocation in_a = locate_time({a.t_s, a.samples}, t_s);
  const GridLocation in_b = locate_time({b.t_s, b.samples}, t_s);
  if (!in_a.live() || !in_b.live()) return kNaN;
  const double* column_a = quantity == PairQuantity::relative_speed_m_s ? a.v_BF_F_m_s : a.r_BF_F_m;
  const double* column_b = quantity == PairQuantity::relative_speed_m_s ? b.v_BF_F_m_s : b.r_BF_F_m;
  const auto va = lerp3(column_a, in_a);
  const auto vb = lerp3(column_b, in_b);
  return norm3({va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]});
}

}  // namespace breakup::statistics
