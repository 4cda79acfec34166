// Designs (Monte Carlo, Latin hypercube, Sobol) and the per-run sampler.
#include <algorithm>
#include <bit>
#include <cassert>
#include <limits>
#include <set>
#include <type_traits>
#include <utility>

#include <Eigen/Cholesky>
#include <boost/random/sobol.hpp>

#include "samplers/samplers.hpp"

namespace breakup::samplers {
namespace {

static_assert(kSobolMaxDimension == boost::random::default_sobol_table::max_dimension);

// Design-level draws use pseudo run ids above every real one (validate() keeps run_count <= 2^63):
// run kPermutationRunBase + d keys the Feistel round functions of dimension d, kSobolShiftRun the digital
// shifts.
constexpr std::uint64_t kPermutationRunBase = 0xFFFF'FFFF'0000'0000ull;
constexpr std::uint64_t kSobolShiftRun = 0xFFFF'FFFE'0000'0000ull;
static_assert(kSobolShiftRun >= kFirstReservedRunId);

// Rounds of the balanced Feistel network (Luby-Rackoff: four rounds already give a pseudo-random
// permutation).
constexpr std::uint64_t kFeistelRounds = 6;

// Latin hypercube stratum count limit: the jitter keeps >= 19 bits and each round input fits a draw index.
constexpr std::uint64_t kLatinHypercubeMaxRuns = std::uint64_t{1} << 32;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// (k + 1/2) 2^-52 with k the top 52 bits of `bits`, as Stream::uniform01.
double open_unit_from_bits(std::uint64_t bits) {
  return (static_cast<double>(bits >> 12) + 0.5) * 0x1p-52;
}

/// A uniform in stratum `stratum` of `run_count`: (stratum 2^m + j + 1/2) / (run_count 2^m) with m the jitter
/// bits and j the top m bits of `jitter_bits`. Numerator and denominator are exact doubles below 2^52, so the
/// quotient is strictly inside (0,1) after rounding.
double stratified_unit(std::uint64_t stratum, std::uint64_t run_count, std::uint64_t jitter_bits) {
  const int jitter_width = 52 - std::bit_width(run_count);
  const std::uint64_t jitter = jitter_bits >> (64 - jitter_width);
  const double numerator = static_cast<double>((stratum << jitter_width) | jitter) + 0.5;
  return numerator / static_cast<double>(run_count << jitter_width);
}

/// Fills `standard` and `physical` from the uniforms `u` of one parameter.
void transform(const Distribution& distribution, std::span<const double> u, Sample& sample) {
  std::visit(
      [&](const auto& d) {
        using D = std::decay_t<decltype(d)>;
        if constexpr (std::is_same_v<D, Normal>) {
          const double z = (d.low || d.high) ? truncated_standard_normal(
                                                   u[0], d.low ? (*d.low - d.mean) / d.sigma : -kInfinity,
                                                   d.high ? (*d.high - d.mean) / d.sigma : kInfinity)
                                             : inverse_normal_cdf(u[0]);
          double x = d.mean + d.sigma * z;
          // Rounding guard on mean + sigma z (ulps), as in truncated_standard_normal.
          if (d.low) x = std::max(x, *d.low);
          if (d.high) x = std::min(x, *d.high);
          sample.standard = {z};
          sample.physical = {x};
        } else if constexpr (std::is_same_v<D, Uniform>) {
          sample.standard = {u[0]};
          sample.physical = {uniform(d.low, d.high, u[0])};
        } else if constexpr (std::is_same_v<D, HaarQuaternion>) {
          const std::array<double, 4> q = haar_quaternion_wxyz(u[0], u[1], u[2]);
          sample.standard.assign(u.begin(), u.end());
          sample.physical.assign(q.begin(), q.end());
        } else if constexpr (std::is_same_v<D, MultivariateNormal>) {
          Eigen::VectorXd z(static_cast<Eigen::Index>(u.size()));
          for (Eigen::Index i = 0; i < z.size(); ++i)
            z[i] = inverse_normal_cdf(u[static_cast<std::size_t>(i)]);
          const Eigen::VectorXd x = d.mean + Eigen::LLT<Eigen::MatrixXd>(d.covariance).matrixL() * z;
          sample.standard.assign(z.begin(), z.end());
          sample.physical.assign(x.begin(), x.end());
        } else {
          static_assert(std::is_same_v<D, Choice>);
          sample.standard = {u[0]};
          sample.physical = {d.values[choice_index(d.weights, u[0])]};
        }
      },
      distribution);
}

int total_dimension(const std::vector<Parameter>& parameters) {
  int total = 0;
  for (const Parameter& parameter : parameters) total += dimension(parameter.distribution);
  return total;
}

}  // namespace

std::string validate(const std::vector<Parameter>& parameters, std::uint64_t run_count, Design design) {
  if (run_count < 1) return "runs must be >= 1";
  if (run_count > kFirstReservedRunId) return "runs must be <= 2^63";
  if (design == Design::latin_hypercube && run_count > kLatinHypercubeMaxRuns)
    return "runs must be <= 2^32 for a latin_hypercube design";
  std::set<std::string> names;
  for (const Parameter& parameter : parameters) {
    if (parameter.name.empty()) return "a parameter has an empty name";
    if (!names.insert(parameter.name).second) return "parameter '" + parameter.name + "' is declared twice";
    const std::string problem = validate(parameter.distribution);
    if (!problem.empty()) return "parameter '" + parameter.name + "': " + problem;
  }
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (parameter_slot(parameters[i].name) == parameter_slot(parameters[j].name))
        return "parameters '" + parameters[j].name + "' and '" + parameters[i].name +
               "' hash to the same random slot; rename one";
    }
  }
  if (design == Design::sobol && static_cast<std::size_t>(total_dimension(parameters)) > kSobolMaxDimension)
    return "a sobol design supports at most " + std::to_string(kSobolMaxDimension) +
           " dimensions, these parameters use " + std::to_string(total_dimension(parameters));
  return {};
}

std::uint64_t latin_hypercube_stratum(std::uint64_t seed, std::uint32_t slot, std::uint32_t dimension,
                                      std::uint64_t run_id, std::uint64_t run_count) {
  assert(run_id < run_count && run_count <= kLatinHypercubeMaxRuns);
  if (run_count == 1) return 0;
  // Balanced Feistel network on 2 * half_width bits (a bijection whatever the round functions are),
  // cycle-walked until the image falls inside [0, run_count): still a bijection of [0, run_count). The domain
  // is < 4 run_count, so fewer than 4 passes are expected.
  const int half_width = (std::bit_width(run_count - 1) + 1) / 2;
  const std::uint64_t half_mask = (std::uint64_t{1} << half_width) - 1;
  const Stream round_functions(seed, kPermutationRunBase + dimension, slot);
  std::uint64_t value = run_id;
  do {
    std::uint64_t left = value >> half_width;
    std::uint64_t right = value & half_mask;
    for (std::uint64_t round = 0; round < kFeistelRounds; ++round) {
      const std::uint64_t mixed = left ^ (round_functions.bits((right << 8) | round) & half_mask);
      left = right;
      right = mixed;
    }
    value = (left << half_width) | right;
  } while (value >= run_count);
  return value;
}

void sobol_point(std::uint64_t index, std::span<std::uint64_t> coordinates) {
  assert(coordinates.size() <= kSobolMaxDimension);
  if (index == 0 || coordinates.empty()) {
    std::fill(coordinates.begin(), coordinates.end(), 0);
    return;
  }
  // Boost's engine starts at the sequence's point 1 (it skips the origin); seed(i) jumps to its point i + 1
  // by the Gray code of i + 1 in O(64 * dimension).
  boost::random::sobol_engine<std::uint64_t, 64> engine(coordinates.size());
  engine.seed(index - 1);
  for (std::uint64_t& coordinate : coordinates) coordinate = engine();
}

std::vector<Sample> sample_run(std::uint64_t seed, std::uint64_t run_id, std::uint64_t run_count,
                               const std::vector<Parameter>& parameters, Design design) {
  assert(validate(parameters, run_count, design).empty() && run_id < run_count);
  std::vector<std::uint64_t> sobol;
  if (design == Design::sobol) {
    sobol.resize(static_cast<std::size_t>(total_dimension(parameters)));
    sobol_point(run_id, sobol);
  }
  std::vector<Sample> samples(parameters.size());
  std::vector<double> u;
  std::size_t sobol_offset = 0;
  for (std::size_t p = 0; p < parameters.size(); ++p) {
    const std::uint32_t slot = parameter_slot(parameters[p].name);
    const Stream stream(seed, run_id, slot);
    u.resize(static_cast<std::size_t>(dimension(parameters[p].distribution)));
    for (std::size_t d = 0; d < u.size(); ++d) {
      switch (design) {
        case Design::monte_carlo:
          u[d] = stream.uniform01(d);
          break;
        case Design::latin_hypercube:
          u[d] = stratified_unit(
              latin_hypercube_stratum(seed, slot, static_cast<std::uint32_t>(d), run_id, run_count),
              run_count, stream.bits(d));
          break;
        case Design::sobol:
          u[d] = open_unit_from_bits(sobol[sobol_offset + d] ^ Stream(seed, kSobolShiftRun, slot).bits(d));
          break;
      }
    }
    sobol_offset += u.size();
    transform(parameters[p].distribution, u, samples[p]);
  }
  return samples;
}

}  // namespace breakup::samplers
