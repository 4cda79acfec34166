// Flow shadowing of the ATV-3 nominal run, per body (issue 25). Before every step the benchmark makes the
// queries that step's update_shadowing makes (same poses, flows and ray sets; the step's own call follows its
// contact resolution, which can change velocities, so the counts are those of the run to within that) and
// tallies them per body: queries, queries with leeward rays too, rays cast, traced by Embree, blocked, flags
// that differ from the body's previous query, and the time of ShadowScene::compute_shadowed. The run's own
// flags are put back after each tally, so the run flown is the nominal run. With BREAKUP_SHADOW_TALLY_CSV
// set, the table is written to that file (tests/benchmarks/results/shadow_nominal_per_body.csv).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "io/io.hpp"

namespace breakup::engine {
namespace {

struct Tally {
  std::size_t panels = 0;
  bool convex = false;
  std::size_t queries = 0;
  std::size_t all_panels_queries = 0;
  std::size_t cast = 0;
  std::size_t traced = 0;
  std::size_t blocked = 0;
  std::size_t flags_changed = 0;
  std::size_t queries_changed = 0;
  double seconds = 0.0;
};

void BM_NominalShadowTally(benchmark::State& bench) {
  const Model model = build_model(io::load_case(BREAKUP_SOURCE_DIR "/configs/atv3/nominal.toml", {}));
  std::map<std::string, Tally> tally;
  std::size_t steps = 0;
  for (auto _ : bench) {
    tally.clear();
    steps = 0;
    State state = initial_state(model);
    Workspace workspace(model);
    RunRecord record = start_run(model, state, workspace);
    std::vector<std::vector<std::uint8_t>> kept;
    std::vector<std::vector<std::uint8_t>> previous;  // per body index: the flags of its last tallied query
    std::vector<std::uint8_t> flags;
    while (record.status == RunStatus::completed && !state.finished) {
      kept.clear();
      for (const BodyState& body : state.bodies) kept.push_back(body.shadowed);
      update_shadowing(model, state, workspace);  // commits the poses as the step's call will
      ShadowScene& scene = workspace.shadow_scene();
      previous.resize(state.bodies.size());
      for (std::size_t i = 0; i < state.bodies.size(); ++i) {
        const BodyState& body = state.bodies[i];
        if (!body.alive || body.demised || body.model->point_mass) continue;
        const Vec3 flow_dir_B = -(body.q_FB.conjugate() * body.v_BF_F_m_s).normalized();
        if (!flow_dir_B.allFinite()) continue;
        const double height_m = ecef_to_geodetic(body.r_BF_F_m).height_m;
        const double knudsen =
            model.atmosphere.at(height_m, model.environment.density_factor).mean_free_path_m /
            body.model->reference_length_m;
        const ShadowRays rays = leeward_panels_loaded(knudsen, model.engine.aero) ? ShadowRays::all_panels
                                                                                  : ShadowRays::windward_only;
        flags.assign(body.shadowed.size(), 0);
        std::size_t traced = 0;
        const auto start = std::chrono::steady_clock::now();
        const std::size_t cast = scene.compute_shadowed(static_cast<int>(i), body.model->panels_B, flow_dir_B,
                                                        flags, rays, &traced);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        Tally& t = tally[body.model->name];
        t.panels = flags.size();
        t.convex = scene.is_convex(static_cast<int>(i));
        ++t.queries;
        t.all_panels_queries += rays == ShadowRays::all_panels ? 1 : 0;
        t.cast += cast;
        t.traced += traced;
        t.blocked += static_cast<std::size_t>(std::count(flags.begin(), flags.end(), std::uint8_t{1}));
        t.seconds += seconds;
        if (previous[i].size() == flags.size()) {
          std::size_t changed = 0;
          for (std::size_t k = 0; k < flags.size(); ++k) changed += flags[k] != previous[i][k] ? 1 : 0;
          t.flags_changed += changed;
          t.queries_changed += changed > 0 ? 1 : 0;
        }
        previous[i] = flags;
      }
      for (std::size_t i = 0; i < kept.size(); ++i) state.bodies[i].shadowed = kept[i];
      ++steps;
      if (step(model, state, workspace, record) == StepOutcome::failed) break;
    }
    if (record.status != RunStatus::completed) bench.SkipWithError(record.message.c_str());
  }
  Tally total;
  for (const auto& [name, t] : tally) {
    total.queries += t.queries;
    total.cast += t.cast;
    total.traced += t.traced;
    total.blocked += t.blocked;
    total.seconds += t.seconds;
  }
  bench.counters["steps"] = static_cast<double>(steps);
  bench.counters["queries"] = static_cast<double>(total.queries);
  bench.counters["rays_cast"] = static_cast<double>(total.cast);
  bench.counters["rays_traced"] = static_cast<double>(total.traced);
  bench.counters["rays_blocked"] = static_cast<double>(total.blocked);
  bench.counters["compute_shadowed_s"] = total.seconds;
  if (const char* path = std::getenv("BREAKUP_SHADOW_TALLY_CSV")) {
    std::ofstream out(path);
    out << "body,panels,convex,queries,all_panels_queries,rays_cast,rays_traced,rays_blocked,flags_changed,"
           "queries_with_a_change,compute_shadowed_s\n";
    for (const auto& [name, t] : tally) {
      out << name << ',' << t.panels << ',' << (t.convex ? 1 : 0) << ',' << t.queries << ','
          << t.all_panels_queries << ',' << t.cast << ',' << t.traced << ',' << t.blocked << ','
          << t.flags_changed << ',' << t.queries_changed << ',' << t.seconds << '\n';
    }
  }
}
BENCHMARK(BM_NominalShadowTally)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace breakup::engine
