// Multi-body step cost (issue 3 §6): one accepted step of the whole pipeline (shadowing across bodies,
// panel loads, thermal, integration, time of impact, contacts) for
// - the capsule-in-box example once the capsule is free in the closed box, with collisions on and off
//   (target: collisions add at most 20 % to the step; flight_s_per_step gives the cost per flight second);
// - a 10-body scene: ten 0.5 m boxes flying in a column along the flow, 0.55 m apart, each in the wake
//   of the one ahead and close enough for the time-of-impact search to run on every neighbouring pair.
#include <benchmark/benchmark.h>

#include <string>

#include "engine/engine.hpp"
#include "io/io.hpp"

namespace {

using namespace breakup::engine;

/// Steps `model` from `start` for the benchmark's iterations, restarting from `start` when a run ends.
void time_steps(benchmark::State& bench, const Model& model, const State& start) {
  State state = start;
  Workspace workspace(model);
  RunRecord record;
  double flight_s =
      0.0;  // [s] flown by the timed steps: the cost per flight second is Time / flight_s_per_step
  for (auto _ : bench) {
    const double t0_s = state.t_s;
    if (state.finished || step(model, state, workspace, record) != StepOutcome::advanced) {
      state = start;
      record = RunRecord{};
    } else {
      flight_s += state.t_s - t0_s;
    }
  }
  bench.counters["flight_s_per_step"] = benchmark::Counter(flight_s, benchmark::Counter::kAvgIterations);
  bench.counters["resting_steps"] = static_cast<double>(workspace.collisions.resting_steps);
  bench.counters["contact_steps"] = static_cast<double>(workspace.collisions.contact_steps);
  bench.counters["toi_iterations_per_step"] = benchmark::Counter(
      static_cast<double>(workspace.collisions.toi_iterations), benchmark::Counter::kAvgIterations);
  bench.counters["shadow_rays_per_step"] =
      benchmark::Counter(static_cast<double>(workspace.shadow_rays), benchmark::Counter::kAvgIterations);
}

bool capsule_free(const State& state) {
  for (const BodyState& body : state.bodies) {
    if (body.alive && body.model->name == "capsule") return true;
  }
  return false;
}

void BM_CapsuleInBoxStep(benchmark::State& bench) {
  CaseSpec spec = breakup::io::load_case(BREAKUP_SOURCE_DIR "/configs/examples/capsule_in_box.toml");
  spec.collision.enabled = bench.range(0) != 0;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  fire_due_triggers(model, state, workspace, record);
  while (!capsule_free(state) && step(model, state, workspace, record) == StepOutcome::advanced) {
  }
  time_steps(bench, model, state);
}
BENCHMARK(BM_CapsuleInBoxStep)->ArgName("collisions")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_TenBodyColumnStep(benchmark::State& bench) {
  CaseSpec spec;
  spec.name = "column";
  for (int k = 0; k < 10; ++k) {
    ComponentSpec box;
    box.name = "box_" + std::to_string(k);
    box.mesh = make_box(Vec3(0.5, 0.5, 0.5));
    transform_mesh(box.mesh, Mat3::Identity(), Vec3(-0.55 * k, 0.0, 0.0));
    box.density_kg_m3 = 2700.0;
    box.material.name = "aluminium";
    box.material.cp_J_kgK_by_K = {{293.0, 877.5}, {906.15, 1131.6}};
    box.material.emissivity_by_K = {{250.0, 0.105}, {800.0, 0.16}};
    box.material.melt_temperature_K = 906.15;
    box.material.latent_heat_J_kg = 361.5e3;
    spec.components.push_back(box);
  }
  spec.initial.altitude_m = 100e3;
  spec.initial.speed_m_s = 7400.0;
  spec.collision.enabled = bench.range(0) != 0;
  spec.termination.altitude_m = 60e3;
  spec.termination.time_s = 1000.0;
  const Model model = build_model(spec);
  time_steps(bench, model, initial_state(model));
}
BENCHMARK(BM_TenBodyColumnStep)->ArgName("collisions")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
