// Multi-body step cost (issue 3 §6): one accepted step of the whole pipeline (shadowing across bodies,
// panel loads, thermal, integration, time of impact, contacts) for
// - the capsule-in-box example from the capsule's release to the end of the run, with collisions on and off:
//   time per step and per flight second, and collision_to_aero, collision time over aerodynamics time in
//   the run with collisions (issue 3 §6's target: at most 0.2), with collision_s and aero_s, the two times
//   (aero_s: panel loads, heating and shadowing) per run;
// - the same case at the sizes of issue 3 §6, a capsule of about 1,000 triangles in a bay of about 5,000
//   (sphere subdivided 3 times: 1,280; box walls and lid split into 14 x 14 and 6 x 6 per triangle: 4,704
//   and 432), with the fine meshes colliding too;
// - a 10-body scene: ten 0.5 m boxes flying in a column along the flow, 0.55 m apart, each in the wake
//   of the one ahead and close enough for the time-of-impact search to run on every neighbouring pair.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <string>
#include <utility>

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
  // Counted over the timed steps: each restart's counts are added before the state goes back to `start`.
  double resting_steps = 0.0, contact_steps = 0.0, toi_iterations = 0.0, shadow_rays = 0.0;
  const auto add_counts = [&] {
    const StepCounters& now = state.counters;
    const StepCounters& before = start.counters;
    resting_steps += static_cast<double>(now.collisions.resting_steps - before.collisions.resting_steps);
    contact_steps += static_cast<double>(now.collisions.contact_steps - before.collisions.contact_steps);
    toi_iterations += static_cast<double>(now.collisions.toi_iterations - before.collisions.toi_iterations);
    shadow_rays += static_cast<double>(now.shadow_rays - before.shadow_rays);
  };
  for (auto _ : bench) {
    const double t0_s = state.t_s;
    if (state.finished || step(model, state, workspace, record) != StepOutcome::advanced) {
      add_counts();
      state = start;
      record = RunRecord{};
    } else {
      flight_s += state.t_s - t0_s;
    }
  }
  add_counts();
  bench.counters["flight_s_per_step"] = benchmark::Counter(flight_s, benchmark::Counter::kAvgIterations);
  bench.counters["resting_steps"] = resting_steps;
  bench.counters["contact_steps"] = contact_steps;
  bench.counters["toi_iterations_per_step"] =
      benchmark::Counter(toi_iterations, benchmark::Counter::kAvgIterations);
  bench.counters["shadow_rays_per_step"] =
      benchmark::Counter(shadow_rays, benchmark::Counter::kAvgIterations);
}

/// `mesh` with each triangle split into k x k similar ones (same surface, same winding). A point on an edge
/// is computed from the edge's lower vertex index, so both triangles sharing the edge get the same bits and
/// the mesh stays closed.
TriangleMesh subdivided(const TriangleMesh& mesh, int k) {
  TriangleMesh out;
  out.vertices_m = mesh.vertices_m;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> edge_start;  // first of its k - 1 points
  const auto edge_point = [&](std::uint32_t from, std::uint32_t to, int step) {
    const bool flipped = from > to;
    const std::pair<std::uint32_t, std::uint32_t> edge{std::min(from, to), std::max(from, to)};
    auto [it, added] = edge_start.try_emplace(edge, static_cast<std::uint32_t>(out.vertices_m.size()));
    if (added) {
      const Vec3& p = mesh.vertices_m[edge.first];
      const Vec3& q = mesh.vertices_m[edge.second];
      for (int s = 1; s < k; ++s) out.vertices_m.push_back(p + (q - p) * (static_cast<double>(s) / k));
    }
    return it->second + static_cast<std::uint32_t>((flipped ? k - step : step) - 1);
  };
  for (const auto& [a, b, c] : mesh.triangles) {
    // grid[i][j]: a + (b - a) i / k + (c - a) j / k, i + j <= k
    std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(k + 1));
    for (int i = 0; i <= k; ++i) {
      for (int j = 0; i + j <= k; ++j) {
        std::uint32_t index = 0;
        if (i == 0 && j == 0) {
          index = a;
        } else if (i == k) {
          index = b;
        } else if (j == k) {
          index = c;
        } else if (j == 0) {
          index = edge_point(a, b, i);
        } else if (i == 0) {
          index = edge_point(a, c, j);
        } else if (i + j == k) {
          index = edge_point(b, c, j);
        } else {
          index = static_cast<std::uint32_t>(out.vertices_m.size());
          const Vec3& pa = mesh.vertices_m[a];
          out.vertices_m.push_back(pa + (mesh.vertices_m[b] - pa) * (static_cast<double>(i) / k) +
                                   (mesh.vertices_m[c] - pa) * (static_cast<double>(j) / k));
        }
        grid[static_cast<std::size_t>(i)].push_back(index);
      }
    }
    const auto at = [&](int i, int j) {
      return grid[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    };
    for (int i = 0; i < k; ++i) {
      for (int j = 0; i + j < k; ++j) {
        out.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < k) out.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  }
  return out;
}

bool capsule_free(const State& state) {
  for (const BodyState& body : state.bodies) {
    if (body.alive && body.model->name == "capsule") return true;
  }
  return false;
}

/// The capsule-in-box example from the capsule's release to the end of the run, with collisions on or off:
/// one iteration flies that whole stretch, so both settings cover the same flight (a window of some steps
/// would cover less of it with the shorter contact steps). Time per step and per flight second, and the
/// phase timers' collision time over the aerodynamics' (loads, heating, shadowing) within the run.
void time_capsule_in_box(benchmark::State& bench, CaseSpec spec) {
  spec.collision.enabled = bench.range(0) != 0;
  const Model model = build_model(spec);
  State start = initial_state(model);
  {
    Workspace workspace(model);
    RunRecord record;
    fire_due_triggers(model, start, workspace, record);
    while (!capsule_free(start) && step(model, start, workspace, record) == StepOutcome::advanced) {
    }
  }
  double steps = 0.0;
  double contact_steps = 0.0;
  double resting_steps = 0.0;
  double flight_s = 0.0;
  PhaseTimes phases;           // [s] summed over the iterations
  double shape_build_s = 0.0;  // [s] summed over the iterations
  for (auto _ : bench) {
    bench.PauseTiming();
    State state = start;
    Workspace workspace(model);  // its collision caches start empty, as in a run
    RunRecord record;
    // The split bodies' shapes (trees, Embree geometries) are built at the split, as in a run (an event's
    // one-off cost, outside the phase timers there too): timed apart, not charged to the steps.
    const auto build_start = std::chrono::steady_clock::now();
    workspace.sync(state);
    shape_build_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    bench.ResumeTiming();
    while (step(model, state, workspace, record) == StepOutcome::advanced) steps += 1.0;
    flight_s += state.t_s - start.t_s;
    contact_steps += static_cast<double>(state.counters.collisions.contact_steps -
                                         start.counters.collisions.contact_steps);
    phases.aero_s += workspace.phase_times.aero_s;
    phases.shadow_s += workspace.phase_times.shadow_s;
    phases.collision_s += workspace.phase_times.collision_s;
    resting_steps += static_cast<double>(state.counters.collisions.resting_steps -
                                         start.counters.collisions.resting_steps);
  }
  using benchmark::Counter;
  bench.counters["s_per_step"] = Counter(steps, Counter::kIsRate | Counter::kInvert);
  bench.counters["s_per_flight_s"] = Counter(flight_s, Counter::kIsRate | Counter::kInvert);
  bench.counters["steps"] = Counter(steps, Counter::kAvgIterations);
  bench.counters["contact_steps"] = Counter(contact_steps, Counter::kAvgIterations);
  bench.counters["resting_steps"] = Counter(resting_steps, Counter::kAvgIterations);
  // Within the same run: what collision handling adds to the aerodynamics (panel loads, heating, shadowing).
  // The on/off ratio of s_per_step also compares different flights (off, the capsule leaves through a wall).
  bench.counters["collision_to_aero"] = phases.collision_s / (phases.aero_s + phases.shadow_s);
  bench.counters["collision_s"] = Counter(phases.collision_s, Counter::kAvgIterations);
  bench.counters["aero_s"] = Counter(phases.aero_s + phases.shadow_s, Counter::kAvgIterations);
  bench.counters["shape_build_s"] = Counter(shape_build_s, Counter::kAvgIterations);
  std::size_t triangles = 0;
  for (const ComponentSpec& component : spec.components) triangles += component.mesh.triangles.size();
  bench.counters["triangles"] = static_cast<double>(triangles);
}

CaseSpec capsule_in_box() {
  return breakup::io::load_case(BREAKUP_SOURCE_DIR "/configs/examples/capsule_in_box.toml");
}

void BM_CapsuleInBoxStep(benchmark::State& bench) {
  time_capsule_in_box(bench, capsule_in_box());
}
BENCHMARK(BM_CapsuleInBoxStep)->ArgName("collisions")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_CapsuleInBayStep(benchmark::State& bench) {
  CaseSpec spec = capsule_in_box();
  for (ComponentSpec& component : spec.components) {
    if (component.name == "capsule") {
      const Aabb box = bounding_box(component.mesh);
      const Vec3 centre_m = 0.5 * (box.min_m + box.max_m);
      component.mesh = make_sphere(0.3, 3);
      transform_mesh(component.mesh, Mat3::Identity(), centre_m);
    } else {
      component.mesh = subdivided(component.mesh, component.name == "box" ? 14 : 6);
      const MeshDiagnosis diagnosis = diagnose_and_repair(component.mesh, 0.0);
      if (!diagnosis.problems.empty() || !diagnosis.repairs.empty()) {
        bench.SkipWithError(("subdivided " + component.name + " is not a clean closed mesh").c_str());
        return;
      }
    }
  }
  time_capsule_in_box(bench, std::move(spec));
}
BENCHMARK(BM_CapsuleInBayStep)->ArgName("collisions")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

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
