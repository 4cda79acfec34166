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
