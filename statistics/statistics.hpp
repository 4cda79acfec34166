#pragma once
// Campaign statistics: pure computation, no files (docs/statistics.md). Band summaries with type-7
// percentiles, moments with confidence intervals, Clopper-Pearson, seeded bootstrap, convergence tables,
// Spearman and given-data first-order Sobol indices, fixed-edge histograms, kernel-density scores, and the
// sampling of one run's body track onto fixed time and altitude grids (reference/campaign.md §B7).
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

namespace breakup::statistics {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Probabilities of the percentile bands matching mean +-1/2/3 sigma: Phi(-3), Phi(-2), Phi(-1), 0.5, Phi(1),
/// Phi(2), Phi(3) (campaign.md §B7; two-sided coverage 68.269 / 95.450 / 99.730 %).
inline constexpr std::array<double, 7> kBandProbabilities{
    0.0013498980316301, 0.0227501319481792, 0.1586552539314571, 0.5,
    0.8413447460685429, 0.9772498680518208, 0.9986501019683699};

/// Hyndman-Fan type 7 percentile (linear interpolation, numpy's default) of ascending `sorted`, p in [0, 1]:
/// h = (n - 1) p, x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h]). NaN when empty. Reads only
/// those two positions.
double percentile_type7(std::span<const double> sorted, double p);

/// Smallest n for which the sample maximum exceeds the p-quantile with probability `confidence`
/// (order statistics, Wilks): ceil(ln(1 - confidence) / ln p). p = 0.99865, 0.95 -> 2218 (campaign.md §B7).
std::int64_t order_statistic_minimum_runs(double p, double confidence = 0.95);

/// Highest k in {0, 1, 2, 3} whose percentile band [Phi(-k), Phi(k)] is supported by `live` runs, i.e.
/// live >= order_statistic_minimum_runs(Phi(k)) (18, 131, 2218 runs).
int supported_sigma_level(std::int64_t live);

/// Statistics of the live values at one grid point.
struct BandPoint {
  std::int64_t live = 0;  ///< [1] number of finite values
  double mean = kNaN;     ///< arithmetic mean
  double std = kNaN;      ///< sample standard deviation (n - 1), NaN below 2 values
  double min = kNaN;      ///< smallest value
  double max = kNaN;      ///< largest value
  std::array<double, 7> percentiles{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};  ///< at kBandProbabilities
};

/// Summarises `values`, ignoring NaN. Reorders `values`, the live values first. The order statistics that
/// type 7 reads are selected, not sorted: the live values are counted into equal-width value buckets, and
/// only those of the buckets holding a wanted rank are searched (the values a full sort gives).
BandPoint summarize_values(std::span<double> values);

/// Welford's streaming mean and variance with min and max; values are added in a fixed (run-id) order.
class RunningMoments {
 public:
  void add(double value);
  std::int64_t count() const { return count_; }
  double mean() const { return count_ > 0 ? mean_ : kNaN; }
  double variance() const { return count_ > 1 ? sum_squares_ / static_cast<double>(count_ - 1) : kNaN; }
  double std() const;
  double min() const { return count_ > 0 ? min_ : kNaN; }
  double max() const { return count_ > 0 ? max_ : kNaN; }

 private:
  std::int64_t count_ = 0;
  double mean_ = 0.0;
  double sum_squares_ = 0.0;
  double min_ = kNaN;
  double max_ = kNaN;
};

/// A closed interval [low, high].
struct Interval {
  double low = kNaN;
  double high = kNaN;
};

/// Mean and standard deviation with two-sided confidence intervals (campaign.md §B7, Dakota):
/// mean +- t_{(1+c)/2, n-1} s / sqrt n; std in [s sqrt((n-1)/chi2_{(1+c)/2}), s sqrt((n-1)/chi2_{(1-c)/2})].
struct MomentSummary {
  std::int64_t count = 0;  ///< [1] finite values used
  double mean = kNaN;
  Interval mean_interval;
  double std = kNaN;
  Interval std_interval;
  double min = kNaN;
  double max = kNaN;
};

/// Moments of the finite entries of `values` (NaN and infinities excluded, count reports how many were used).
MomentSummary summarize_moments(std::span<const double> values, double confidence = 0.95);

/// Clopper-Pearson two-sided interval of a binomial proportion: [B^-1((1-c)/2; k, n-k+1), B^-1((1+c)/2; k+1,
/// n-k)] with B^-1 the inverse regularised incomplete beta; low = 0 when k = 0, high = 1 when k = n.
Interval clopper_pearson(std::int64_t successes, std::int64_t trials, double confidence = 0.95);

/// Seeded, reproducible bootstrap: resample r draws its n (< 2^32) indices from the counter-based stream
/// (seed, run id = r, slot): draw d gives indices 2d and 2d + 1 as floor(n w / 2^32) of its high and low
/// 32-bit words w.
struct BootstrapSettings {
  int resamples = 1000;      ///< [1] number of resamples B
  double confidence = 0.95;  ///< [1] two-sided level of the percentile intervals
  std::uint64_t seed = 0;    ///< campaign seed
  std::uint32_t slot = 0;    ///< stream slot, in the post-processing range of samplers::Stream
};

/// The bootstrap stream slot of a named statistic: samplers::kFirstPostProcessingSlot + an FNV-1a-style
/// 64-bit hash of the name mod 0xFFFF. Its offset basis is 1469598103934665603, not FNV's
/// 14695981039346656037 (samplers::parameter_slot uses that one): the reports' bootstrap streams are keyed by
/// this hash, so it stays.
std::uint32_t bootstrap_slot(std::string_view name);

/// The n indices (< n) of bootstrap resample r, in draw order: the stream bootstrap_intervals draws from.
std::vector<std::size_t> bootstrap_resample(const BootstrapSettings& settings, std::size_t r, std::size_t n);

/// Computes `statistic_count` statistics of one sample (the sample may be reordered by the callback).
using SampleStatistics = std::function<void(std::span<double> sample, std::span<double> statistics)>;

/// Percentile bootstrap intervals (type-7 quantiles (1-c)/2 and (1+c)/2 of the B resampled statistics) of
/// each of `statistic_count` statistics of `values`. NaN intervals when values is empty.
std::vector<Interval> bootstrap_intervals(std::span<const double> values, const SampleStatistics& statistics,
                                          std::size_t statistic_count, const BootstrapSettings& settings);

/// bootstrap_intervals of the type-7 percentiles at `probabilities` (the same resamples, hence the same
/// intervals) in O(n) per resample instead of a sort: a resample is a multiplicity per order statistic of
/// `values`, and its order statistics are read off the running sum of the multiplicities.
std::vector<Interval> bootstrap_percentile_intervals(std::span<const double> values,
                                                     std::span<const double> probabilities,
                                                     const BootstrapSettings& settings);

/// One row of a convergence table: the statistics of the first n finite values in run-id order.
struct ConvergenceRow {
  std::int64_t count = 0;
  double mean = kNaN;
  double std = kNaN;
  double mean_half_width = kNaN;  ///< t_{0.975, n-1} s / sqrt n
  double mean_cov = kNaN;         ///< coefficient of variation of the mean, s / (|mean| sqrt n)
};

/// Rows at n = 16, 32, 64, ... below the finite count, and at the finite count itself.
std::vector<ConvergenceRow> convergence_table(std::span<const double> values);

/// Ranks 1..n, ties receiving the average of their positions.
std::vector<double> average_ranks(std::span<const double> values);
/// Pearson correlation; NaN when either variance is zero or n < 2.
double pearson_correlation(std::span<const double> x, std::span<const double> y);
/// Spearman rank correlation: Pearson correlation of the average ranks.
double spearman_correlation(std::span<const double> x, std::span<const double> y);

/// Given-data first-order Sobol index of y on scalar x, binned (Dakota `vbd_sampling_method binned`):
/// floor(sqrt n) equal-count bins of x; S = (SS_between - (M - 1) MS_within) / SS_total, the ANOVA
/// estimate of Var(E[y|bin]) / Var(y) with the (M - 1) sigma_within^2 bias of the bin means removed.
double sobol_first_order_binned(std::span<const double> x, std::span<const double> y);

/// Given-data first-order Sobol index of y on scalar x by rank statistics (Gamboa, Klein, Lagnoux 2022;
/// OpenTURNS RankSobolSensitivityAlgorithm): with pi ordering x, S = [sum_j (y_pi(j) - ybar)(y_pi(j+1) -
/// ybar) / (n - 1)] / Var_n(y).
double sobol_first_order_rank(std::span<const double> x, std::span<const double> y);

/// For each of the n points (row-major, `dimension` coordinates each) the index of its nearest other point
/// (Euclidean; ties to the lowest index). O(n^2 dimension).
std::vector<std::size_t> nearest_neighbours(std::span<const double> points, std::size_t dimension);

/// Given-data first-order (closed) Sobol index of y on a group of inputs by nearest-neighbour pairs (the
/// multivariate form of the rank estimator, Azadkia-Chatterjee style): S = [mean_j (y_j - ybar)(y_nn(j) -
/// ybar)] / Var_n(y).
double sobol_first_order_neighbours(std::span<const double> y, std::span<const std::size_t> neighbours);

/// Fixed-edge histogram: edges ascending, bin b = [edges[b], edges[b+1]), the last bin closed.
struct Histogram {
  std::vector<double> edges;
  std::vector<std::int64_t> counts;  ///< edges.size() - 1 entries
  std::int64_t underflow = 0;        ///< values below edges.front()
  std::int64_t overflow = 0;         ///< values above edges.back()

  explicit Histogram(std::vector<double> bin_edges);
  /// Counts a finite value; NaN is ignored.
  void add(double value);
  std::int64_t total() const;  ///< counts + underflow + overflow
};

/// Evenly spaced edges from `low` to `high` in `bins` bins.
std::vector<double> even_edges(double low, double high, int bins);

/// Fraction of `sorted` below x plus half the fraction equal to x (mid-rank percentile rank), NaN when empty.
double percentile_rank(std::span<const double> sorted, double x);

/// Silverman's rule-of-thumb Gaussian kernel bandwidth 0.9 min(s, IQR / 1.349) n^(-1/5) of ascending
/// `sorted`; falls back to s, then to max(1e-12, 1e-6 |median|) when the spread is zero.
double silverman_bandwidth(std::span<const double> sorted);
/// ln of the Gaussian kernel density estimate at x.
double kde_log_density(std::span<const double> values, double x, double bandwidth);
/// ln P(Y >= limit) under the same kernel density estimate (a censored, lower-bound observation).
double kde_log_survival(std::span<const double> values, double limit, double bandwidth);

// ---------------------------------------------------------------------------------------------------------------
// Derived quantities of a body track and their sampling onto fixed grids
// ---------------------------------------------------------------------------------------------------------------

/// The recorded fields of one body over one run, as column pointers (n samples each; vectors row-major).
struct TrackView {
  std::size_t samples = 0;
  const double* t_s = nullptr;
  const double* altitude_m = nullptr;
  const double* latitude_deg = nullptr;
  const double* longitude_deg = nullptr;
  const double* speed_m_s = nullptr;
  const double* r_BF_F_m = nullptr;       ///< [n,3]
  const double* v_BF_F_m_s = nullptr;     ///< [n,3]
  const double* q_FB_wxyz = nullptr;      ///< [n,4]
  const double* omega_B_rad_s = nullptr;  ///< [n,3]
  const double* drag_N = nullptr;
  const double* heat_flux_stag_W_m2 = nullptr;
  const double* heat_flux_max_W_m2 = nullptr;
  const double* temperature_K = nullptr;
  const double* mass_kg = nullptr;
};

/// The per-body quantities the bands are computed for (in this order).
enum class BodyQuantity : int {
  omega_norm_deg_s,
  omega_x_deg_s,
  omega_y_deg_s,
  omega_z_deg_s,
  roll_deg,
  pitch_deg,
  yaw_deg,
  speed_m_s,
  altitude_km,
  temperature_K,
  heat_flux_max_W_m2,
  heat_flux_stag_W_m2,
  drag_N,
  mass_kg,
};
inline constexpr std::size_t kBodyQuantityCount = 14;
/// Every body quantity, in BodyQuantity order.
inline constexpr std::array<BodyQuantity, kBodyQuantityCount> kAllBodyQuantities{
    BodyQuantity::omega_norm_deg_s,
    BodyQuantity::omega_x_deg_s,
    BodyQuantity::omega_y_deg_s,
    BodyQuantity::omega_z_deg_s,
    BodyQuantity::roll_deg,
    BodyQuantity::pitch_deg,
    BodyQuantity::yaw_deg,
    BodyQuantity::speed_m_s,
    BodyQuantity::altitude_km,
    BodyQuantity::temperature_K,
    BodyQuantity::heat_flux_max_W_m2,
    BodyQuantity::heat_flux_stag_W_m2,
    BodyQuantity::drag_N,
    BodyQuantity::mass_kg};
std::string_view name_of(BodyQuantity quantity);
std::string_view unit_of(BodyQuantity quantity);

/// The quantities of a pair of bodies A, B.
enum class PairQuantity : int { relative_speed_m_s, distance_m };
inline constexpr std::size_t kPairQuantityCount = 2;
std::string_view name_of(PairQuantity quantity);

/// Where a grid point falls in a track: value = (1 - weight) sample[index] + weight sample[index + 1];
/// index < 0 when the run has no data there (not live).
struct GridLocation {
  std::ptrdiff_t index = -1;
  double weight = 0.0;
  bool live() const { return index >= 0; }
};

/// Locates ascending time grid points in a track with ascending t_s: live while t_first <= t <= t_last.
void locate_in_time(std::span<const double> t_s, std::span<const double> grid_t_s,
                    std::span<GridLocation> locations);

/// Locates descending altitude grid points at the track's first descending crossing (the first sample at or
/// below the grid altitude, all earlier ones above it); a run starting below a grid altitude, or never
/// reaching it, is not live there. campaign.md §B7.
void locate_in_altitude(std::span<const double> altitude_m, std::span<const double> grid_altitude_m,
                        std::span<GridLocation> locations);

/// Roll, pitch, yaw [rad] of the body axes relative to local north-east-down at geodetic (lat, lon) [rad]:
/// aerospace 3-2-1 sequence, R_NB = Rz(yaw) Ry(pitch) Rx(roll); roll, yaw in (-pi, pi], pitch in [-pi/2,
/// pi/2].
std::array<double, 3> roll_pitch_yaw_rad(const std::array<double, 4>& q_FB_wxyz, double latitude_rad,
                                         double longitude_rad);

/// The value of a body quantity at one location (NaN when not live). Vectors and angles are interpolated
/// before the non-linear map: |omega| of the interpolated vector, Euler angles of the normalised linear
/// quaternion blend (sign-aligned) at interpolated latitude/longitude.
double body_quantity_at(const TrackView& track, BodyQuantity quantity, const GridLocation& location);

/// Every body quantity at one location, in BodyQuantity order (the attitude computed once).
void body_quantities_at(const TrackView& track, const GridLocation& location,
                        std::span<double, kBodyQuantityCount> values);

/// Relative speed |v_A - v_B| or distance |r_A - r_B| at time t (NaN unless both tracks are live at t).
double pair_quantity_at(const TrackView& a, const TrackView& b, PairQuantity quantity, double t_s);

}  // namespace breakup::statistics
