// One full aerothermal evaluation (shadow rays + panel loads + heat) of a sphere, and its two parts.
// Issue 2 §10 targets on one core: <= 0.2 ms at 3,164 facets, <= 10 ms at 100,000 facets.
// Geodesic spheres of frequency f (each icosahedron face cut into f^2 triangles, welded): f = 13 gives
// 3,380 facets (closest to 3,164), f = 71 gives 100,820; f = 3 (180) and f = 6 (720) are the sizes of the
// ATV-3 case's bodies, whose evaluations are dominated by the per-evaluation constants.
// Scenes: 0 "alone" is the sphere by itself (convex: compute_shadowed casts no ray); 1 "pair" adds a small
// box 50 m away (as in a multi-body scene): every ray is cast, none is blocked, and the bounds test clears
// all but the few leeward rays that point at the box; 2 "dented" is the sphere alone with one vertex pushed
// in by 1 % of the radius: not convex, yet only the rays of the few panels near the dent (which have a
// vertex in front of their plane) are traced; 3 "tandem" puts a second copy of the sphere 3 m upstream,
// 0.5 m off the axis, so most windward rays and the leeward rays pointing upstream are traced, and part
// of them blocked.
// Regimes: 0 is Kn = 1e-4 continuum (windward rays only, no erf/exp per panel); 1 is Kn = 1 transitional
// (rays for all panels, both models on windward panels, free-molecular on leeward ones); 2 is Kn = 1e3 free
// molecular (rays for all panels, Schaaf-Chambre alone).
// Run: taskset -c 0 ./aerothermo_bench
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/aerothermo.hpp"
#include "engine/mesh.hpp"
#include "engine/primitives.hpp"
#include "engine/shadow.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {
namespace {

TriangleMesh geodesic_sphere(double radius_m, int frequency) {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::array<Vec3, 12> v{Vec3(-1, phi, 0), Vec3(1, phi, 0), Vec3(-1, -phi, 0), Vec3(1, -phi, 0),
                               Vec3(0, -1, phi), Vec3(0, 1, phi), Vec3(0, -1, -phi), Vec3(0, 1, -phi),
                               Vec3(phi, 0, -1), Vec3(phi, 0, 1), Vec3(-phi, 0, -1), Vec3(-phi, 0, 1)};
  const std::array<std::array<int, 3>, 20> faces{
      {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
       {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
       {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}}};
  TriangleMesh mesh;
  const int f = frequency;
  for (const auto& face : faces) {
    const Vec3& a = v[static_cast<std::size_t>(face[0])];
    const Vec3& b = v[static_cast<std::size_t>(face[1])];
    const Vec3& c = v[static_cast<std::size_t>(face[2])];
    const auto first = static_cast<std::uint32_t>(mesh.vertices_m.size());
    auto index = [&](int i, int j) {  // row i from a towards b, column j towards c, j <= f - i
      return first + static_cast<std::uint32_t>(i * (f + 1) - i * (i - 1) / 2 + j);
    };
    for (int i = 0; i <= f; ++i) {
      for (int j = 0; j <= f - i; ++j) {
        const Vec3 p = a + (b - a) * (static_cast<double>(i) / f) + (c - a) * (static_cast<double>(j) / f);
        mesh.vertices_m.push_back(radius_m * p.normalized());
      }
    }
    for (int i = 0; i < f; ++i) {
      for (int j = 0; j < f - i; ++j) {
        mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i, j + 1)});
        if (j + 1 < f - i) mesh.triangles.push_back({index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)});
      }
    }
  }
  // Make the winding outward where the face list has it the other way round, then weld the shared edges
  // of the icosahedron faces (closed mesh, as the simulation gets it from diagnose_and_repair).
  for (auto& t : mesh.triangles) {
    const Vec3& p0 = mesh.vertices_m[t[0]];
    const Vec3 n = (mesh.vertices_m[t[1]] - p0).cross(mesh.vertices_m[t[2]] - p0);
    if (n.dot(p0) < 0.0) std::swap(t[1], t[2]);
  }
  diagnose_and_repair(mesh, 1e-9 * radius_m);
  return mesh;
}

GasState air_70km() {  // physics.md §1.3, USSA-76 at 70 km
  GasState g;
  g.temperature_K = 219.59;
  g.density_kg_m3 = 8.2829e-5;
  g.gamma = 1.4;
  g.gas_constant_J_kgK = 287.053;
  g.pressure_Pa = g.density_kg_m3 * g.gas_constant_J_kgK * g.temperature_K;
  g.cp_J_kgK = 3.5 * g.gas_constant_J_kgK;
  g.speed_of_sound_m_s = std::sqrt(1.4 * g.gas_constant_J_kgK * g.temperature_K);
  g.viscosity_Pa_s = 1.4377e-5;
  g.conductivity_W_mK = 0.0197;
  g.mean_free_path_m = 9.81e-4;
  return g;
}

struct Fixture {
  TriangleMesh mesh;
  PanelSet panels;
  AeroPanels aero_panels;
  ShadowScene scene;
  int body = 0;
  ShadowRays rays = ShadowRays::windward_only;
  std::vector<std::uint8_t> flags;
  AeroInput in;

  Fixture(int frequency, int regime, int scene_kind)
      : mesh(geodesic_sphere(1.0, frequency)), panels(compute_panels(mesh)) {
    if (scene_kind == 2) {
      mesh.vertices_m[0] *= 0.99;
      panels = compute_panels(mesh);
    }
    aero_panels = make_aero_panels(panels);
    body = scene.add_body(mesh);
    in.v_air_B_m_s = Vec3(-0.3, 0.5, -0.81).normalized() * 7500.0;
    if (scene_kind == 1) {
      const int far_box = scene.add_body(make_box(Vec3(0.1, 0.1, 0.1)));
      scene.set_pose(far_box, Mat3::Identity(), Vec3(50.0, 0.0, 0.0));
    }
    if (scene_kind == 3) {
      const Vec3 upstream = -in.v_air_B_m_s.normalized();
      const Vec3 aside = upstream.cross(Vec3::UnitX()).normalized();
      scene.set_pose(scene.add_body(mesh), Mat3::Identity(), 3.0 * upstream + 0.5 * aside);
    }
    scene.commit();
    flags.resize(panels.normal.size());
    in.gas = air_70km();
    const double knudsen = regime == 0 ? 1e-4 : regime == 1 ? 1.0 : 1e3;
    in.reference_length_m = in.gas.mean_free_path_m / knudsen;
    rays =
        leeward_panels_loaded(knudsen, AeroSettings{}) ? ShadowRays::all_panels : ShadowRays::windward_only;
  }
};

// rays_per_s: rays cast (answered by the bounds test or by Embree); traced_per_s: rays Embree traced.
void report_rays(benchmark::State& state, const Fixture& fx, std::size_t rays, std::size_t traced) {
  state.counters["facets"] = static_cast<double>(fx.panels.normal.size());
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["traced_per_s"] =
      benchmark::Counter(static_cast<double>(traced), benchmark::Counter::kIsRate);
}

// Arguments: frequency, regime (0 continuum, 1 transitional, 2 free molecular), scene (0 alone, 1 pair, 2
// dented, 3 tandem).
void BM_FullEvaluation(benchmark::State& state) {
  Fixture fx(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
             static_cast<int>(state.range(2)));
  const AeroSettings settings;
  AeroResult result;
  std::size_t rays = 0;
  std::size_t traced = 0;
  for (auto _ : state) {
    std::size_t traced_now = 0;
    rays += fx.scene.compute_shadowed(fx.body, fx.panels, fx.in.v_air_B_m_s, fx.flags, fx.rays, &traced_now);
    traced += traced_now;
    evaluate_aerothermo(fx.aero_panels, fx.flags, fx.in, settings, result);
    benchmark::DoNotOptimize(result);
  }
  report_rays(state, fx, rays, traced);
}

// Arguments: frequency, regime (0 continuum: windward rays; 1 transitional: leeward rays too), scene (1
// pair, 2 dented, 3 tandem).
void BM_ShadowRays(benchmark::State& state) {
  Fixture fx(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
             static_cast<int>(state.range(2)));
  std::size_t rays = 0;
  std::size_t traced = 0;
  for (auto _ : state) {
    std::size_t traced_now = 0;
    rays += fx.scene.compute_shadowed(fx.body, fx.panels, fx.in.v_air_B_m_s, fx.flags, fx.rays, &traced_now);
    traced += traced_now;
    benchmark::DoNotOptimize(fx.flags.data());
  }
  report_rays(state, fx, rays, traced);
}

// Arguments: frequency, regime (0 continuum, 1 transitional, 2 free molecular); nothing shadowed.
void BM_PanelLoads(benchmark::State& state) {
  Fixture fx(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 0);
  const AeroSettings settings;
  AeroResult result;
  for (auto _ : state) {
    evaluate_aerothermo(fx.aero_panels, fx.flags, fx.in, settings, result);
    benchmark::DoNotOptimize(result);
  }
  state.counters["facets"] = static_cast<double>(fx.panels.normal.size());
}

// Arguments: frequency, dented (0/1). Building a body's Embree scene; a non-convex (dented) body also gets
// its per-panel self-clearance flags.
void BM_AddBody(benchmark::State& state) {
  TriangleMesh mesh = geodesic_sphere(1.0, static_cast<int>(state.range(0)));
  if (state.range(1) != 0) mesh.vertices_m[0] *= 0.99;
  for (auto _ : state) {
    ShadowScene scene;
    benchmark::DoNotOptimize(scene.add_body(mesh));
  }
  state.counters["facets"] = static_cast<double>(mesh.triangles.size());
}

BENCHMARK(BM_FullEvaluation)
    ->ArgsProduct({{3, 13, 71}, {0, 1, 2}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ShadowRays)->ArgsProduct({{13, 71}, {0, 1}, {1, 2, 3}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PanelLoads)->ArgsProduct({{3, 6, 13, 71}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AddBody)->ArgsProduct({{13, 71}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace breakup::engine
