// Atmosphere::at cost per call (called several times per integration step): USSA-76 below and above 86 km,
// and a 1-km table like TITAN's NRLMSISE-00 profile (1001 rows, binary search).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "engine/atmosphere.hpp"

namespace {

using breakup::engine::Atmosphere;

/// Altitudes sweeping [low, high] in a pseudo-random order, so branch prediction does not see one altitude.
std::vector<double> altitudes(double low_m, double high_m) {
  std::vector<double> z(1024);
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double u = std::fmod(0.6180339887498949 * static_cast<double>(i), 1.0);
    z[i] = low_m + u * (high_m - low_m);
  }
  return z;
}

void run(benchmark::State& state, const Atmosphere& atmosphere, const std::vector<double>& z) {
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(atmosphere.at(z[i], 1.1));
    i = (i + 1) & (z.size() - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Ussa76Below86Km(benchmark::State& state) {
  run(state, Atmosphere::ussa76(), altitudes(0.0, 85.9e3));
}
void BM_Ussa76Above86Km(benchmark::State& state) {
  run(state, Atmosphere::ussa76(), altitudes(86e3, 200e3));
}
void BM_Ussa76Reentry(benchmark::State& state) {
  run(state, Atmosphere::ussa76(), altitudes(60e3, 130e3));
}

void BM_Table1Km(benchmark::State& state) {
  const Atmosphere ussa = Atmosphere::ussa76();
  std::vector<breakup::engine::AtmosphereRow> rows;
  for (int km = 0; km <= 1000; ++km) {
    const auto gas = ussa.at(km * 1e3);
    rows.push_back({.altitude_m = km * 1e3,
                    .temperature_K = gas.temperature_K,
                    .density_kg_m3 = gas.density_kg_m3,
                    .molar_mass_kg_mol = gas.molar_mass_kg_mol,
                    .gamma = gas.gamma});
  }
  run(state, Atmosphere::from_table(rows), altitudes(60e3, 130e3));
}

BENCHMARK(BM_Ussa76Below86Km);
BENCHMARK(BM_Ussa76Above86Km);
BENCHMARK(BM_Ussa76Reentry);
BENCHMARK(BM_Table1Km);

}  // namespace
