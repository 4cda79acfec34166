// Bodies separated by a failed joint start in flush contact over their former interface. They collide from
// the split on as any pair does: parts that drift apart get no impulse from each other, and parts driven
// together bounce.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

// Two 1 m cubes bolted face to face at x = 0, spinning at 0.5 rad/s about z, 400 km up (drag ~1e-9 g).
CaseSpec bolted_cubes() {
  CaseSpec spec;
  spec.name = "cubes";
  spec.components.push_back(test_component("left", make_box(Vec3(1.0, 1.0, 1.0)), Vec3(-0.5, 0.0, 0.0)));
  spec.components.push_back(test_component("right", make_box(Vec3(1.0, 1.0, 1.0)), Vec3(0.5, 0.0, 0.0)));
  spec.joints.push_back({"bolts", {0, 1}, {TriggerSpec::Quantity::time, 0.05, 0}});
  spec.initial.altitude_m = 400e3;
  spec.initial.speed_m_s = 7600.0;
  spec.initial.flight_path_angle_rad = 0.0;
  spec.initial.omega_BI_B_rad_s = Vec3(0.0, 0.0, 0.5);
  spec.termination.altitude_m = 100e3;
  spec.termination.time_s = 100.0;
  return spec;
}

Vec3 momentum(const State& state) {
  Vec3 sum = Vec3::Zero();
  for (const BodyState& body : state.bodies) {
    if (body.alive) sum += body.mass_kg * body.v_BF_F_m_s;
  }
  return sum;
}

/// `before` advanced by one step of `dt_s` with collisions off: the motion without any contact impulse.
State step_without_collisions(const CaseSpec& spec, const State& before, double dt_s) {
  CaseSpec same_step = spec;
  same_step.collision.enabled = false;
  same_step.engine.dt_max_s = dt_s;
  const Model model = build_model(same_step);
  Workspace workspace(model);
  State twin = before;
  twin.dt_next_s = dt_s;
  RunRecord record;
  EXPECT_EQ(step(model, twin, workspace, record), StepOutcome::advanced);
  return twin;
}

TEST(MultibodyJointContact, SplitPartsDriftApartUntouchedThenCollideWhenDrivenTogether) {
  const CaseSpec spec = bolted_cubes();
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  while (state.bodies.size() == 1) ASSERT_EQ(step(model, state, workspace, record), StepOutcome::advanced);
  ASSERT_EQ(state.bodies.size(), 3u);
  const std::size_t left = 1, right = 2;

  // Both keep the parent's attitude and (torque-free cubes) its rate, so the faces stay parallel and the
  // face gap is (r_right - r_left) . x_left - 1 m; each moves straight on, so the gap opens as
  // cos(w t) + w t sin(w t) - 1 ~ (w t)^2 / 2. Contacts exist up to a triangle distance skin + margin.
  const double band_m = model.collision.contact.skin_m + model.collision.contact.margin_m;
  const auto gap_m = [&] {
    const Vec3 x_left_F = state.bodies[left].q_FB * Vec3::UnitX();
    return (state.bodies[right].r_BF_F_m - state.bodies[left].r_BF_F_m).dot(x_left_F) - 1.0;
  };
  EXPECT_NEAR(gap_m(), 0.0, 1e-12);
  // While they touch, the interface contacts are resolved every step (the first pushes the faces, which
  // start at distance 0, out to the skin less the slop, by moving the poses only), and the velocities stay
  // those of the same step without collisions: the parts separate by themselves, nothing pushes them.
  double gap_at_parting_m = -1.0;
  double largest_velocity_change_m_s = 0.0;
  for (int i = 0; i < 100000 && gap_at_parting_m < 0.0; ++i) {
    const double gap_before_m = gap_m();
    const State before = state;
    ASSERT_EQ(step(model, state, workspace, record), StepOutcome::advanced);
    const State twin = step_without_collisions(spec, before, state.t_s - before.t_s);
    for (const std::size_t body : {left, right}) {
      largest_velocity_change_m_s = std::max(
          largest_velocity_change_m_s, (state.bodies[body].v_BF_F_m_s - twin.bodies[body].v_BF_F_m_s).norm());
      // The rates keep their direction; they may only slow, by the first push's work against the
      // parts' differential loads, which the pair pays from its motion (ContactSolver::
      // pay_contact_work; 3.9e-10 rad/s, 8e-10 of the 0.5 rad/s rate, measured).
      const Vec3& w_with = state.bodies[body].omega_BI_B_rad_s;
      const Vec3& w_without = twin.bodies[body].omega_BI_B_rad_s;
      EXPECT_LT((w_with - w_with.norm() * w_without.normalized()).norm(), 1e-12);
      EXPECT_LE(w_with.norm(), w_without.norm() + 1e-12);
    }
    if (gap_m() > band_m) {
      gap_at_parting_m = gap_m();
    } else {
      EXPECT_LE(gap_before_m, band_m + 1e-9);
    }
  }
  EXPECT_GT(state.counters.collisions.contact_steps, 0u);
  EXPECT_LT(largest_velocity_change_m_s, 1e-9);  // rounding of the 7.6 km/s velocities
  EXPECT_GT(gap_at_parting_m, band_m);

  // Drive them back together at 1 m/s along the face normal (the gap opens at w^2 t ~ 0.1 m/s by now):
  // contacts again, momentum exchanged only between the two (the total equals that of the same step, same
  // length, without collisions).
  const Vec3 normal_F = state.bodies[left].q_FB * Vec3::UnitX();
  state.bodies[left].v_BF_F_m_s += 0.5 * normal_F;
  state.bodies[right].v_BF_F_m_s -= 0.5 * normal_F;
  const std::uint64_t contact_steps_apart = state.counters.collisions.contact_steps;
  bool collided = false;
  for (int i = 0; i < 100000 && !collided; ++i) {
    const State before = state;
    ASSERT_EQ(step(model, state, workspace, record), StepOutcome::advanced);
    collided = state.counters.collisions.contact_steps > contact_steps_apart;
    if (!collided) continue;
    const State twin = step_without_collisions(spec, before, state.t_s - before.t_s);
    ASSERT_EQ(twin.t_s, state.t_s);
    const double impulse_N_s =
        state.bodies[left].mass_kg * (state.bodies[left].v_BF_F_m_s - twin.bodies[left].v_BF_F_m_s).norm();
    EXPECT_GT(impulse_N_s, state.bodies[left].mass_kg * 0.4);  // at least stopped the approach
    // Newton's third law: the contact impulses cancel in the sum (to rounding of 7.6 km/s momenta).
    EXPECT_LT((momentum(state) - momentum(twin)).norm(), 1e-9 * impulse_N_s);
    const double closing_m_s = (state.bodies[left].v_BF_F_m_s - state.bodies[right].v_BF_F_m_s).dot(normal_F);
    EXPECT_LT(closing_m_s, 0.0);  // they bounce apart
  }
  EXPECT_TRUE(collided);
}

}  // namespace
}  // namespace breakup::engine
