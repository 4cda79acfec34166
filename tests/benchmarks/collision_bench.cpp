// Collision cost for the study's case: a capsule (1,024 triangles) bouncing inside a payload bay
// (4,800 triangles, 2 m, zero-thickness walls). Per contact step: find_contacts + resolve; and the
// time-of-impact query for a step in free flight, a step that ends in a wall impact, and a step
// while touching the wall. The contact step and the touching step repeat at one pose: with
// reuse_near_pairs:1 (the default) they take the body pair's near triangle pairs from the previous call, as a
// body resting on another does; reuse_near_pairs:0 walks the trees every time.
#include <benchmark/benchmark.h>

#include <vector>

#include "engine/collision.hpp"
#include "tests/engine/collision_harness.hpp"

namespace {

using breakup::engine::CollisionBody;
using breakup::engine::CollisionWorld;
using breakup::engine::Contact;
using breakup::engine::ContactSettings;
using breakup::engine::Vec3;

constexpr double kStep_s = 1e-3;

breakup::engine::ContactMethod method_with_reuse(bool reuse) {
  breakup::engine::ContactMethod method;
  method.reuse_near_pairs = reuse;
  return method;
}

struct Scene {
  explicit Scene(bool reuse_near_pairs = true) : world(settings, method_with_reuse(reuse_near_pairs)) {
    setup();
  }
  ContactSettings settings;
  CollisionWorld world;
  std::vector<CollisionBody> bodies;
  std::vector<Contact> contacts;
  void setup() {
    world.add_body(breakup::test::make_bay(2.0, 20));                // 4,800 triangles
    world.add_body(breakup::test::make_capsule(0.15, 0.5, 32, 16));  // 1,024 triangles
    contacts.reserve(settings.max_contacts);
    bodies.resize(2);
    bodies[1] = breakup::test::dynamic_body(Vec3::Zero(), 4.0, Vec3(0.12, 0.12, 0.045).asDiagonal());
    bodies[1].q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Vec3(0.3, 0.2, 1.0).normalized()));
    bodies[1].v_BO_O_m_s = Vec3(3.0, -1.0, 0.5);
    bodies[1].omega_B_rad_s = Vec3(0.5, 1.0, -2.0);
  }
  /// Flies the capsule to its first wall impact.
  void move_to_wall() {
    for (int k = 0; k < 100000; ++k) {
      const auto toi = world.time_of_impact(bodies, kStep_s);
      for (auto& b : bodies) breakup::engine::advance_pose(b, toi.time_s);
      if (toi.body_a >= 0) return;
    }
  }
};

void BM_ContactStep(benchmark::State& state) {
  Scene scene(state.range(0) != 0);
  scene.move_to_wall();
  std::size_t contacts = 0;
  for (auto _ : state) {
    std::vector<CollisionBody> bodies = scene.bodies;
    const auto found = scene.world.find_contacts(bodies, scene.contacts);
    const auto solved = scene.world.resolve(bodies, scene.contacts, kStep_s);
    contacts = found.contacts;
    benchmark::DoNotOptimize(solved.residual_m_s);
  }
  state.counters["contacts"] = static_cast<double>(contacts);
}
BENCHMARK(BM_ContactStep)->ArgName("reuse_near_pairs")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_FindContactsFreeFlight(benchmark::State& state) {
  Scene scene;
  for (auto _ : state) benchmark::DoNotOptimize(scene.world.find_contacts(scene.bodies, scene.contacts));
}
BENCHMARK(BM_FindContactsFreeFlight)->Unit(benchmark::kMicrosecond);

void BM_ToiFreeStep(benchmark::State& state) {
  Scene scene;
  int iterations = 0;
  for (auto _ : state) iterations = scene.world.time_of_impact(scene.bodies, kStep_s).iterations;
  state.counters["ca_iterations"] = iterations;
}
BENCHMARK(BM_ToiFreeStep)->Unit(benchmark::kMicrosecond);

void BM_ToiStepEndingInImpact(benchmark::State& state) {
  Scene scene;
  scene.move_to_wall();
  for (auto& b : scene.bodies)
    breakup::engine::advance_pose(b, -0.5 * kStep_s);  // half a step before the wall
  int iterations = 0;
  for (auto _ : state) iterations = scene.world.time_of_impact(scene.bodies, kStep_s).iterations;
  state.counters["ca_iterations"] = iterations;
}
BENCHMARK(BM_ToiStepEndingInImpact)->Unit(benchmark::kMicrosecond);

void BM_ToiWhileTouching(benchmark::State& state) {
  Scene scene(state.range(0) != 0);
  scene.move_to_wall();
  scene.world.find_contacts(scene.bodies, scene.contacts);
  scene.world.resolve(scene.bodies, scene.contacts, kStep_s);  // now leaving the wall
  int iterations = 0;
  for (auto _ : state) iterations = scene.world.time_of_impact(scene.bodies, kStep_s).iterations;
  state.counters["ca_iterations"] = iterations;
}
BENCHMARK(BM_ToiWhileTouching)->ArgName("reuse_near_pairs")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
