#pragma once
// Campaign sampling: counter-based random streams, distributions and designs.
// Run k's inputs are a pure function of (seed, k, the parameter list): reference/campaign.md §B1, §B2.
// No global state, no files, no exceptions: bad parameters are reported by validate() as text.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace breakup::samplers {

// ---------------------------------------------------------------------------------------------------------------
// Streams
// ---------------------------------------------------------------------------------------------------------------

/// Slot ranges of the Philox counter's second word (campaign.md §B1.2 reserves slots per variable; here
/// campaign parameters are keyed by a hash of their name so that no list edit can move another parameter's
/// slot): [0, kFirstParameterSlot) simulator-internal stochastic models, [kFirstParameterSlot,
/// kFirstPostProcessingSlot) campaign parameters, [kFirstPostProcessingSlot, 2^32) post-processing (bootstrap
/// resamples and the like).
inline constexpr std::uint32_t kFirstParameterSlot = 0x0001'0000u;
inline constexpr std::uint32_t kFirstPostProcessingSlot = 0xFFFF'0000u;

/// Run ids at or above this value are reserved for design-level draws (Latin hypercube permutations, Sobol
/// shifts); campaigns have fewer runs (validate() checks).
inline constexpr std::uint64_t kFirstReservedRunId = std::uint64_t{1} << 63;

/// The slot of a campaign parameter: 64-bit FNV-1a of its name folded into the parameter slot range.
std::uint32_t parameter_slot(std::string_view name);

/// Counter-based uniform stream of one (seed, run, slot): Philox4x32-10 (Random123) with the layout of
/// campaign.md §B1.2: key = {seed low 32 bits, seed high 32 bits}, counter = {draw block, slot, run low, run
/// high}. Each Philox block yields four 32-bit words, i.e. two 64-bit draws. A value type; copying it is
/// free.
class Stream {
 public:
  Stream(std::uint64_t seed, std::uint64_t run_id, std::uint32_t slot);

  /// Largest draw index + 1: the draw block is one 32-bit counter word.
  static constexpr std::uint64_t kDrawCount = std::uint64_t{1} << 33;

  /// 64 random bits of draw `draw` (< kDrawCount): words 2h and 2h+1 (h = draw & 1, high word first) of the
  /// Philox block `draw >> 1`.
  std::uint64_t bits(std::uint64_t draw) const;

  /// Uniform on the open interval (0,1): (k + 1/2) 2^-52 with k the top 52 bits of bits(draw). Every value is
  /// an exact double in [2^-53, 1 - 2^-53] and the set is symmetric under u -> 1 - u. (The 53-bit variant (k
  /// + 1/2) 2^-53 of campaign.md §B1.3 is not representable above 1/2 and rounds to 1.0 for k = 2^53 - 1.)
  double uniform01(std::uint64_t draw) const;

 private:
  std::array<std::uint32_t, 2> key_;
  std::uint32_t slot_;
  std::uint32_t run_low_;
  std::uint32_t run_high_;
};

// ---------------------------------------------------------------------------------------------------------------
// Standard-space transforms (pure functions of uniforms in (0,1))
// ---------------------------------------------------------------------------------------------------------------

/// Standard normal CDF, 0.5 erfc(-x / sqrt 2); exact limits 0 and 1 at -inf and +inf.
double normal_cdf(double x);

/// Inverse standard normal CDF by Wichura's algorithm AS241 (PPND16, Applied Statistics 37(3) 1988, 477-484),
/// relative accuracy about 1e-16. Returns -inf for p <= 0 and +inf for p >= 1.
double inverse_normal_cdf(double p);

/// N(0,1) truncated to [low_z, high_z] (either may be infinite) by inverse-CDF truncation (campaign.md §B2):
/// z = Phi^-1(Phi(low_z) + u (Phi(high_z) - Phi(low_z))), evaluated on the tail side where Phi has no
/// cancellation. One uniform per variate, never clamping the distribution and never rejecting.
double truncated_standard_normal(double u, double low_z, double high_z);

/// mean + sigma Phi^-1(u).
double normal(double mean, double sigma, double u);

/// low + (high - low) u.
double uniform(double low, double high, double u);

/// Haar-uniform unit quaternion (w, x, y, z) from three uniforms by Shoemake's method (Graphics Gems III,
/// 1992, pp. 124-132; campaign.md §B2): r1 = sqrt(1 - u1), r2 = sqrt(u1), t1 = 2 pi u2, t2 = 2 pi u3, (x, y,
/// z, w) = (r1 sin t1, r1 cos t1, r2 sin t2, r2 cos t2). Not canonicalised: w may be negative.
std::array<double, 4> haar_quaternion_wxyz(double u1, double u2, double u3);

/// Index i chosen with probability weights[i] / sum(weights): the first i whose cumulative weight exceeds
/// u sum(weights). Zero weights are never chosen.
std::size_t choice_index(std::span<const double> weights, double u);

// ---------------------------------------------------------------------------------------------------------------
// Distributions and designs
// ---------------------------------------------------------------------------------------------------------------

/// Normal(mean, sigma), optionally truncated to [low, high] by inverse CDF (campaign.md §B2).
struct Normal {
  double mean = 0.0;   ///< [target unit] mean of the untruncated normal
  double sigma = 1.0;  ///< [target unit] standard deviation of the untruncated normal, > 0
  std::optional<double> low = std::nullopt;   ///< [target unit] lower truncation bound, none = -inf
  std::optional<double> high = std::nullopt;  ///< [target unit] upper truncation bound, none = +inf
};

/// Uniform on (low, high).
struct Uniform {
  double low = 0.0;   ///< [target unit] lower bound
  double high = 1.0;  ///< [target unit] upper bound, > low
};

/// Haar-uniform (uniform over SO(3)) attitude quaternion, wxyz.
struct HaarQuaternion {};

/// Multivariate normal N(mean, covariance), x = mean + L z with L the lower Cholesky factor (Eigen LLT).
struct MultivariateNormal {
  Eigen::VectorXd mean;        ///< [target unit] mean vector, size n >= 1
  Eigen::MatrixXd covariance;  ///< [target unit^2] symmetric positive definite, n x n
};

/// One of `values`, chosen with probability proportional to `weights`.
struct Choice {
  std::vector<double> values;   ///< [target unit] the candidates
  std::vector<double> weights;  ///< [1] non-negative, same size as values, positive sum
};

using Distribution = std::variant<Normal, Uniform, HaarQuaternion, MultivariateNormal, Choice>;

/// Number of uniforms (standard-space values) one sample uses: 1, 1, 3, n, 1.
int dimension(const Distribution& distribution);

/// Number of physical values one sample produces: 1, 1, 4 (wxyz), n, 1.
int value_width(const Distribution& distribution);

/// Empty if the distribution is usable, else what is wrong (one sentence naming the field).
std::string validate(const Distribution& distribution);

/// A named uncertain input. The name keys the parameter's random slot (parameter_slot).
struct Parameter {
  std::string name;
  Distribution distribution;
};

enum class Design {
  monte_carlo,      ///< independent uniforms from the run's stream
  latin_hypercube,  ///< per dimension, run k falls in stratum pi(k) of N, plus a jitter from the run's stream
  sobol,  ///< point k of a digitally shifted (XOR by a seed-derived word per dimension) Sobol sequence
};

/// Empty if `parameters` can be sampled with this design and run count, else what is wrong (names the
/// parameter). Checks every distribution, unique names, distinct slots, 1 <= run_count <= 2^63 (Latin
/// hypercube: <= 2^32), and the Sobol dimension limit of the Boost direction-number table.
std::string validate(const std::vector<Parameter>& parameters, std::uint64_t run_count, Design design);

/// One parameter's values for one run: `standard` has dimension() entries (the standard variate z = (x -
/// mean) / sigma for a normal, truncated or not; the uniform u for uniform and choice, Shoemake's u1, u2, u3
/// for a quaternion, the n N(0,1) variates z for a multivariate normal); `physical` has value_width() entries
/// in the target's unit.
struct Sample {
  std::vector<double> standard;
  std::vector<double> physical;
};

/// The inputs of run `run_id` (< run_count) of a campaign, one Sample per parameter, in parameter order.
/// Precondition: validate(parameters, run_count, design) is empty.
/// Stream stability: under Monte Carlo and Latin hypercube a parameter's values depend only on (seed, run_id,
/// run_count, its name, its distribution), so adding, removing or reordering other parameters never changes
/// them; Monte Carlo does not depend on run_count either. Under Sobol a parameter's dimensions are allocated
/// in parameter order, so appending a parameter leaves the others unchanged, inserting one before them does
/// not.
std::vector<Sample> sample_run(std::uint64_t seed, std::uint64_t run_id, std::uint64_t run_count,
                               const std::vector<Parameter>& parameters, Design design);

/// The Latin hypercube stratum (0 .. run_count - 1) of run `run_id` in dimension `dimension` of slot `slot`:
/// a Feistel-network permutation keyed by (seed, slot, dimension), cycle-walked onto [0, run_count),
/// evaluated in O(1) expected time without materialising the permutation.
std::uint64_t latin_hypercube_stratum(std::uint64_t seed, std::uint32_t slot, std::uint32_t dimension,
                                      std::uint64_t run_id, std::uint64_t run_count);

/// Point `index` of the unshifted Sobol sequence (Joe-Kuo direction numbers from Boost.Random's sobol table;
/// index 0 is the origin) as 64-bit binary fractions, one per coordinate; coordinates.size() <=
/// kSobolMaxDimension.
void sobol_point(std::uint64_t index, std::span<std::uint64_t> coordinates);

/// Largest Sobol dimension of Boost 1.74's direction-number table.
inline constexpr std::size_t kSobolMaxDimension = 3667;

}  // namespace breakup::samplers
