// Cost of sampling one run of the study's parameter set, and of its building blocks.
#include <benchmark/benchmark.h>

#include "samplers/samplers.hpp"

namespace {

using namespace breakup::samplers;

constexpr std::uint64_t kSeed = 20121003;

std::vector<Parameter> study_parameters() {
  return {
      {"propulsion_bay_separation", Normal{.mean = 73.0, .sigma = 2.0}},
      {"equipped_bay_separation", Normal{.mean = 71.2, .sigma = 2.0}},
      {"rebr_release", Normal{.mean = 69.4, .sigma = 2.0}},
      {"initial_attitude", HaarQuaternion{}},
      {"initial_rotation_rate",
       MultivariateNormal{Eigen::Vector3d(0.0, 10.0, 0.0), 9.0 * Eigen::Matrix3d::Identity()}},
      {"density_factor", Uniform{.low = 0.8, .high = 1.2}},
  };
}

void sample_study_run(benchmark::State& state, Design design) {
  const std::vector<Parameter> parameters = study_parameters();
  constexpr std::uint64_t kRuns = 823;
  std::uint64_t run = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sample_run(kSeed, run, kRuns, parameters, design));
    run = (run + 1) % kRuns;
  }
}
BENCHMARK_CAPTURE(sample_study_run, monte_carlo, Design::monte_carlo);
BENCHMARK_CAPTURE(sample_study_run, latin_hypercube, Design::latin_hypercube);
BENCHMARK_CAPTURE(sample_study_run, sobol, Design::sobol);

void stream_bits(benchmark::State& state) {
  const Stream stream(kSeed, 12, kFirstParameterSlot);
  std::uint64_t draw = 0;
  for (auto _ : state) benchmark::DoNotOptimize(stream.bits(draw++ & 0xffff));
}
BENCHMARK(stream_bits);

void inverse_normal(benchmark::State& state) {
  double p = 0.0001;
  for (auto _ : state) {
    benchmark::DoNotOptimize(inverse_normal_cdf(p));
    p = p < 0.9998 ? p + 0.0001 : 0.0001;
  }
}
BENCHMARK(inverse_normal);

void latin_hypercube_permutation(benchmark::State& state) {
  const auto runs = static_cast<std::uint64_t>(state.range(0));
  std::uint64_t run = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(latin_hypercube_stratum(kSeed, kFirstParameterSlot, 0, run, runs));
    run = (run + 1) % runs;
  }
}
BENCHMARK(latin_hypercube_permutation)->Arg(823)->Arg(1 << 20);

// Sobol point k from k (Gray-code jump through Boost's seed()), including building the direction table.
void sobol_jump(benchmark::State& state) {
  std::vector<std::uint64_t> point(static_cast<std::size_t>(state.range(0)));
  std::uint64_t index = 1;
  for (auto _ : state) {
    sobol_point(index, point);
    benchmark::DoNotOptimize(point.data());
    index = index * 6364136223846793005ull + 1442695040888963407ull;  // arbitrary 64-bit indices
  }
}
BENCHMARK(sobol_jump)->Arg(10)->Arg(100);

}  // namespace
