// Two bays of the ATV-3's size and mass (radius 2.25 m; 10,784 kg and 4,757 kg, the study's equipped and
// propulsion bays, reference/000 mass table) bolted end to end, the bolts failing at 0.05 s, in the flow at
// 72 km and 7.4 km/s while the pair tumbles at 20 deg/s: whichever bay leads takes the drag and shadows the
// other, so the wake presses the trailing bay onto the leading one, and the tumble turns the cut into a
// hinge and swaps the roles. The interpenetration monitor, which knows nothing of the contacts, checks every
// step: no vertex of either bay may be inside the other's solid by more than the skin.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

/// A cylinder bay along x from `x_start_m` of `length_m`, flown with 48 sides and colliding with 16 (as
/// configs/atv3/nominal.toml's bays), of `mass_kg`.
ComponentSpec bay(const std::string& name, double x_start_m, double length_m, double mass_kg) {
  const double radius_m = 2.25;
  const Vec3 centre(x_start_m + 0.5 * length_m, 0.0, 0.0);
  TriangleMesh flown = make_cylinder(radius_m, length_m, 48);
  ComponentSpec spec = test_component(name, flown, centre);
  TriangleMesh colliding = make_cylinder(radius_m, length_m, 16);
  transform_mesh(colliding, Mat3::Identity(), centre);
  spec.collision_mesh = colliding;
  spec.density_kg_m3 = mass_kg / compute_mass_properties(spec.mesh).volume_m3;
  return spec;
}

CaseSpec pressed_tumbling_bays() {
  CaseSpec spec;
  spec.name = "bays";
  spec.components.push_back(bay("equipped_bay", 0.0, 3.0, 10784.0));
  spec.components.push_back(bay("propulsion_bay", -2.0, 2.0, 4757.0));
  spec.joints.push_back({"separation", {0, 1}, {TriggerSpec::Quantity::time, 0.05, 0}});
  spec.initial.altitude_m = 72e3;
  spec.initial.speed_m_s = 7400.0;
  spec.initial.flight_path_angle_rad = -1.5 * kDegToRad;
  spec.initial.omega_BI_B_rad_s = Vec3(0.0, 20.0 * kDegToRad, 2.0 * kDegToRad);
  spec.collision.contact.restitution_threshold_m_s = 2.0 * 9.80665 * spec.engine.dt_s;  // case-file default
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 30.0;
  spec.output.interval_s = 0.5;
  return spec;
}

TEST(MultibodyPressedBays, WakePressedTumblingBaysNeverPassIntoEachOther) {
  const Model model = build_model(pressed_tumbling_bays());
  ASSERT_NEAR(model.bodies[0].mass_kg, 10784.0 + 4757.0, 1e-6);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  std::uint64_t checked_steps = 0;
  double largest_gap_m = 0.0;  // centres' distance less the touching 2.5 m: how far the pair ever parts
  double deepest_m = 0.0;
  while (!state.finished) {
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    if (state.bodies.size() < 3) continue;
    RunRecord monitored;
    ASSERT_TRUE(check_interpenetration(model, state, monitored)) << monitored.message;
    deepest_m = std::max(deepest_m, monitored.deepest.depth_m);
    largest_gap_m =
        std::max(largest_gap_m, (state.bodies[1].r_BF_F_m - state.bodies[2].r_BF_F_m).norm() - 2.5);
    ++checked_steps;
  }
  EXPECT_EQ(record.status, RunStatus::completed) << record.message;
  std::printf(
      "  %llu steps checked, deepest %.3g m; %llu steps holding resting forces, %llu contact steps; "
      "the centres at most %.3f m farther apart than at the split\n",
      static_cast<unsigned long long>(checked_steps), deepest_m,
      static_cast<unsigned long long>(state.counters.collisions.resting_steps),
      static_cast<unsigned long long>(state.counters.collisions.contact_steps), largest_gap_m);
  EXPECT_GT(checked_steps, 100u);
  EXPECT_LE(deepest_m, model.collision.contact.skin_m);
  // The case does what it is for: the bays are pressed together (resting forces held) through the tumble.
  EXPECT_GT(state.counters.collisions.resting_steps, 50u);
  EXPECT_GE(state.t_s, 30.0);
}

}  // namespace
}  // namespace breakup::engine
