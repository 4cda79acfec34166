// One whole deterministic run of the built-in demo case (issue 2 §10: the 365 s sphere flight in under 1 s on
// one core). Reports wall time per run, steps and aerothermal evaluations per second.
#include <benchmark/benchmark.h>

#include "engine/engine.hpp"
#include "io/io.hpp"

namespace {

void BM_SphereRun365s(benchmark::State& bench) {
  const breakup::engine::CaseSpec spec =
      breakup::io::load_case(BREAKUP_SOURCE_DIR "/configs/examples/sphere.toml");
  const breakup::engine::Model model = breakup::engine::build_model(spec);
  std::uint64_t steps = 0, evaluations = 0;
  for (auto _ : bench) {
    breakup::engine::State state = breakup::engine::initial_state(model);
    breakup::engine::Workspace workspace(model);
    const breakup::engine::RunRecord record = breakup::engine::run(model, state, workspace);
    steps += record.counters.steps_accepted;
    evaluations += record.counters.aero_evaluations;
    benchmark::DoNotOptimize(record.bodies.data());
  }
  bench.counters["steps_per_run"] = benchmark::Counter(static_cast<double>(steps) / bench.iterations());
  bench.counters["aero_evaluations_per_s"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SphereRun365s)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace
