// The ATV-3 nominal case (issue 4 §5: 365 s of flight on one core under 10 s). Two phases: the intact vehicle
// from the entry interface to the solar-array release at 92 km (one body, 83 components), and the whole
// run as configs/atv3/nominal.toml has it. Reports wall time, steps and the engine's work counters.
#include <benchmark/benchmark.h>

#include <vector>

#include "engine/engine.hpp"
#include "io/io.hpp"

namespace {

void fly(benchmark::State& bench, const std::vector<breakup::io::CaseOverride>& overrides) {
  const breakup::engine::Model model = breakup::engine::build_model(
      breakup::io::load_case(BREAKUP_SOURCE_DIR "/configs/atv3/nominal.toml", overrides));
  std::uint64_t steps = 0, evaluations = 0, rays = 0;
  for (auto _ : bench) {
    breakup::engine::State state = breakup::engine::initial_state(model);
    breakup::engine::Workspace workspace(model);
    const breakup::engine::RunRecord record = breakup::engine::run(model, state, workspace);
    if (record.status != breakup::engine::RunStatus::completed) bench.SkipWithError(record.message.c_str());
    steps += record.counters.steps_accepted;
    evaluations += record.counters.aero_evaluations;
    rays += record.counters.shadow_rays;
    bench.counters["flight_s"] = state.t_s;
  }
  const double runs = static_cast<double>(bench.iterations());
  bench.counters["steps_per_run"] = static_cast<double>(steps) / runs;
  bench.counters["aero_evaluations_per_run"] = static_cast<double>(evaluations) / runs;
  bench.counters["shadow_rays_per_run"] = static_cast<double>(rays) / runs;
}

void BM_Atv3IntactTo92km(benchmark::State& bench) {
  fly(bench, {{"termination.altitude_km", {92.0}}});
}
BENCHMARK(BM_Atv3IntactTo92km)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Atv3Nominal(benchmark::State& bench) {
  fly(bench, {});
}
BENCHMARK(BM_Atv3Nominal)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

// The interpenetration monitor's cost (issue 21: under 5 % of the nominal run): one check of every body pair
// on the nominal path's state at `time_s` (330 s: bays pressed, the REBR in its closed bay; 365 s: the end).
// A run checks at every recorded sample (0.5 s) and event, 740 times for the nominal run: the share is
// 740 x time per check over the run's wall time (BM_Atv3Nominal).
void monitor_at(benchmark::State& bench, double time_s) {
  const std::vector<breakup::io::CaseOverride> overrides{{"termination.time_s", {time_s}}};
  const breakup::engine::Model model = breakup::engine::build_model(
      breakup::io::load_case(BREAKUP_SOURCE_DIR "/configs/atv3/nominal.toml", overrides));
  breakup::engine::State state = breakup::engine::initial_state(model);
  breakup::engine::Workspace workspace(model);
  const breakup::engine::RunRecord flown = breakup::engine::run(model, state, workspace);
  if (flown.status != breakup::engine::RunStatus::completed) bench.SkipWithError(flown.message.c_str());
  std::size_t alive = 0;
  for (const auto& body : state.bodies) alive += body.alive && !body.demised ? 1 : 0;
  for (auto _ : bench) {
    breakup::engine::RunRecord record;
    benchmark::DoNotOptimize(breakup::engine::check_interpenetration(model, state, record));
  }
  bench.counters["bodies_alive"] = static_cast<double>(alive);
}

void BM_Atv3MonitorCheckAt330s(benchmark::State& bench) {
  monitor_at(bench, 330.0);
}
BENCHMARK(BM_Atv3MonitorCheckAt330s)->Unit(benchmark::kMicrosecond);

void BM_Atv3MonitorCheckAt365s(benchmark::State& bench) {
  monitor_at(bench, 365.0);
}
BENCHMARK(BM_Atv3MonitorCheckAt365s)->Unit(benchmark::kMicrosecond);
