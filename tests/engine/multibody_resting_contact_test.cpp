// Resting contact in flight (CollisionWorld::resting_forces held over each step): a body pressed against
// another by a steady acceleration rides with it, instead of closing by a dt^2/2 in every step and having
// its steps cut to what the skin allows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

// A 2 m x 2 m x 0.5 m shield (+x, leading: the flow comes along -x) bolted to a 1 m x 1.5 m x 1.5 m box
// behind it; the bolts fail at t = 0.05 s. 75 km, 7 km/s, level, no rotation: the shield is slowed by
// ~q S Cd / m = 1.5 m/s^2, and the box, in its wake (its face against the shield's back is shadowed, its
// sides edge-on), by far less, so the box presses against the shield.
CaseSpec shield_and_box() {
  CaseSpec spec;
  spec.name = "shield_and_box";
  spec.components.push_back(test_component("shield", make_box(Vec3(0.5, 2.0, 2.0)), Vec3(0.25, 0.0, 0.0)));
  spec.components.push_back(test_component("box", make_box(Vec3(1.0, 1.5, 1.5)), Vec3(-0.5, 0.0, 0.0)));
  spec.joints.push_back({"bolts", {0, 1}, {TriggerSpec::Quantity::time, 0.05, 0}});
  spec.initial.altitude_m = 75e3;
  spec.initial.speed_m_s = 7000.0;
  spec.initial.flight_path_angle_rad = 0.0;
  spec.collision.contact.restitution_threshold_m_s = 2.0 * 9.80665 * spec.engine.dt_s;  // case-file default
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 5.0;
  spec.output.interval_s = 1.0;
  return spec;
}

struct PressedRun {
  double largest_gap_change_m = 0.0;        // |face gap - its value just after the split's first resolve|
  double largest_relative_speed_m_s = 0.0;  // |v_box - v_shield| over the run
  Vec3 centre_of_mass_velocity_m_s = Vec3::Zero();  // of shield and box together, at the end
  std::uint64_t steps = 0;
  std::uint64_t toi_limited_steps = 0;
  std::uint64_t resting_steps = 0;
};

/// `method`: ContactMethod::hold_resting_contacts off flies the pair on impulses alone.
PressedRun fly(const CaseSpec& spec, const ContactMethod& method = {}) {
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model, method);
  RunRecord record;
  PressedRun run;
  const auto advance = [&] {
    const StepOutcome outcome = step(model, state, workspace, record);
    EXPECT_NE(outcome, StepOutcome::failed) << record.message;
    ++run.steps;
  };
  while (state.bodies.size() == 1 && !state.finished) advance();
  const bool split = state.bodies.size() == 3;
  const std::size_t shield = split ? 1 : 0, box = split ? 2 : 0;
  const auto gap_m = [&] {
    const Vec3 x_shield_F = state.bodies[shield].q_FB * Vec3::UnitX();
    return (state.bodies[shield].r_BF_F_m - state.bodies[box].r_BF_F_m).dot(x_shield_F);
  };
  if (split) advance();  // the first resolve pushes the flush faces out to the skin less the slop
  const double gap_after_split_m = gap_m();
  while (!state.finished) {
    advance();
    run.largest_gap_change_m = std::max(run.largest_gap_change_m, std::abs(gap_m() - gap_after_split_m));
    run.largest_relative_speed_m_s =
        std::max(run.largest_relative_speed_m_s,
                 (state.bodies[box].v_BF_F_m_s - state.bodies[shield].v_BF_F_m_s).norm());
  }
  double mass_kg = 0.0;
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    run.centre_of_mass_velocity_m_s += body.mass_kg * body.v_BF_F_m_s;
    mass_kg += body.mass_kg;
  }
  run.centre_of_mass_velocity_m_s /= mass_kg;
  run.toi_limited_steps = state.counters.collisions.toi_limited_steps;
  run.resting_steps = state.counters.collisions.resting_steps;
  return run;
}

TEST(MultibodyRestingContact, PressedBodyRidesWithItsShieldAndNeedsNoShortSteps) {
  // The box, pressed against the shield's back by the shield's drag, must stay there: the faces neither
  // part nor close by more than the skin from where the first resolve put them (measured 1.6e-4 m), and no
  // step is cut short to land on a contact (measured: 15 steps in 5 s; with impulses alone 3,662 steps,
  // 1,133 of them cut, and the box works 9 cm into the shield through the flush interface, where the time
  // of impact leaves the faces to their contacts). Oracle for the motion: the same shield and box never
  // unbolted (trigger at 1e9 s), one rigid body with the same panels and shadow flags. The pair's centre of
  // mass moves as that body, to 1e-4 of its speed change over the 5 s (3.1 m/s; measured 6.5e-5, the same
  // at rtol 1e-12, so not integration error: each body takes its own Knudsen reference length).
  const PressedRun held = fly(shield_and_box());
  CaseSpec bolted = shield_and_box();
  bolted.joints.front().trigger.value = 1e9;
  const PressedRun rigid = fly(bolted);
  ContactMethod impulses_alone;
  impulses_alone.hold_resting_contacts = false;
  const PressedRun impulses = fly(shield_and_box(), impulses_alone);
  const auto print = [](const char* what, const PressedRun& run) {
    std::printf(
        "  %s: %llu steps (%llu landed on a contact, %llu held resting forces), gap change %.3e m, "
        "relative speed %.3e m/s, centre-of-mass speed %.9f m/s\n",
        what, static_cast<unsigned long long>(run.steps),
        static_cast<unsigned long long>(run.toi_limited_steps),
        static_cast<unsigned long long>(run.resting_steps), run.largest_gap_change_m,
        run.largest_relative_speed_m_s, run.centre_of_mass_velocity_m_s.norm());
  };
  print("held", held);
  print("rigid", rigid);
  print("impulses only", impulses);
  EXPECT_LE(held.largest_gap_change_m, ContactSettings{}.skin_m);
  EXPECT_EQ(held.toi_limited_steps, 0u);
  EXPECT_GT(held.resting_steps, 0u);
  const double speed_change_m_s = 7000.0 - rigid.centre_of_mass_velocity_m_s.norm();
  EXPECT_GT(speed_change_m_s, 2.0);
  EXPECT_LT((held.centre_of_mass_velocity_m_s - rigid.centre_of_mass_velocity_m_s).norm(),
            1e-4 * speed_change_m_s);
}

// The held wrench's work, integrated with each step as a 16th state component (engine/simulation.cpp
// derivative, power F.v + M.omega_BF): the stages' F.v sum to F.(r_end - r_start), as the same stages' v sum
// to the displacement, up to the force's turn at the held island's rate Omega (at most |Omega| dt / 2 of
// |F| |dr|) and the moment's work (at most |M| |omega_BF| dt). For the pair the two shares, each |F| times
// the 2-3.5 km flown in a step (1e7 J), cancel to F.(the box's displacement relative to the shield), the
// work the held forces do on the pair (0.1 J here), which its next resolve pays; the turns cancel with them
// (one island, one rate) but for |Omega| |F| |dv| dt^2 / 2, dv the relative velocity. Baumgarte
// stabilisation: the resolve at a step's start then changes velocities only (split impulse would also move
// the positions by up to the slop before the integration, outside the displacement the force acts over).
// Oracle: the positions before and after each step that held resting forces.
TEST(MultibodyRestingContact, HeldWorkIsTheHeldForceTimesTheDisplacement) {
  CaseSpec spec = shield_and_box();
  spec.collision.contact.stabilisation = ContactSettings::Stabilisation::baumgarte;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  while (state.bodies.size() == 1 && !state.finished) step(model, state, workspace, record);
  ASSERT_EQ(state.bodies.size(), 3u);
  const std::size_t shield = 1, box = 2;
  const double earth_rate_rad_s = model.environment.earth_rate_rad_s;
  int checked = 0;
  double largest_pair_work_J = 0.0;
  while (!state.finished) {
    const double t0_s = state.t_s;
    const Vec3 r0_shield = state.bodies[shield].r_BF_F_m;
    const Vec3 r0_box = state.bodies[box].r_BF_F_m;
    const double dv0_m_s = (state.bodies[box].v_BF_F_m_s - state.bodies[shield].v_BF_F_m_s).norm();
    const std::uint64_t resting_before = state.counters.collisions.resting_steps;
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    if (state.counters.collisions.resting_steps == resting_before) continue;
    const double dt_s = state.t_s - t0_s;
    const BodyState& s = state.bodies[shield];
    const BodyState& b = state.bodies[box];
    const Vec3& force_N = b.contact_force_F_N;
    ASSERT_GT(force_N.norm(), 0.0);
    EXPECT_LT((s.contact_force_F_N + force_N).norm(), 1e-9 * force_N.norm());
    EXPECT_EQ(s.contact_turn_rate_F_rad_s, b.contact_turn_rate_F_rad_s);
    const Vec3 dr_shield = s.r_BF_F_m - r0_shield;
    const Vec3 dr_box = b.r_BF_F_m - r0_box;
    // [J] the moment's work bound, |omega_BF| <= |omega_BI| + the Earth's rate (twice the end value: the
    // rates change by less than that within a step here).
    const auto moment_work_bound_J = [&](const BodyState& body) {
      return body.contact_moment_F_Nm.norm() * 2.0 * (body.omega_BI_B_rad_s.norm() + earth_rate_rad_s) * dt_s;
    };
    const double turn = 0.5 * b.contact_turn_rate_F_rad_s.norm() * dt_s;
    const double rounding_J = 1e-14 * force_N.norm() * dr_box.norm();
    // [J] what the turn leaves in the pair's sum (twice the larger end value of the relative speed)
    const double dv_m_s = 2.0 * std::max(dv0_m_s, (b.v_BF_F_m_s - s.v_BF_F_m_s).norm());
    const double pair_turn_J = turn * force_N.norm() * dv_m_s * dt_s;
    EXPECT_NEAR(s.contact_held.work_J, s.contact_force_F_N.dot(dr_shield),
                turn * force_N.norm() * dr_shield.norm() + moment_work_bound_J(s) + rounding_J);
    EXPECT_NEAR(b.contact_held.work_J, force_N.dot(dr_box),
                turn * force_N.norm() * dr_box.norm() + moment_work_bound_J(b) + rounding_J);
    const double pair_J = s.contact_held.work_J + b.contact_held.work_J;
    EXPECT_NEAR(pair_J, force_N.dot(dr_box - dr_shield),
                moment_work_bound_J(s) + moment_work_bound_J(b) + pair_turn_J + rounding_J);
    largest_pair_work_J = std::max(largest_pair_work_J, std::abs(pair_J));
    ++checked;
  }
  std::printf("  %d steps held resting forces; the pair's held work at most %.3e J per step\n", checked,
              largest_pair_work_J);
  EXPECT_GT(checked, 5);
}

// Total kinetic energy of the living bodies about their centre of mass: translation plus rotation [J].
double kinetic_energy_about_centre_J(const State& state) {
  double mass_kg = 0.0;
  Vec3 momentum = Vec3::Zero();
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    mass_kg += body.mass_kg;
    momentum += body.mass_kg * body.v_BF_F_m_s;
  }
  const Vec3 v_centre = momentum / mass_kg;
  double energy_J = 0.0;
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    const Mat3 inertia = body.model->inertia_B_kg_m2 * (body.mass_kg / body.model->mass_kg);
    energy_J += 0.5 * body.mass_kg * (body.v_BF_F_m_s - v_centre).squaredNorm() +
                0.5 * body.omega_BI_B_rad_s.dot(inertia * body.omega_BI_B_rad_s);
  }
  return energy_J;
}

TEST(MultibodyRestingContact, HeldForcesAddNoEnergyToACapsuleTumbledInAClosedBox) {
  // A 0.3 m ball released off-centre in a closed 2 m box tumbling at (25, 100, 40) deg/s, at 600 km with
  // the density scaled by 1e-9 (no load): contacts are the only forces between the two, so their kinetic
  // energy about the common centre of mass can only fall (e < 1) or stay (e = 1; 4e-6 measured, the
  // speculative and split-impulse rounding). The ball rides on the walls, pressed outwards, and most steps
  // hold resting contacts. A held force that supplied the centripetal acceleration would do work: were the
  // velocity terms allowed to add force, the energy at e = 0 would rise 3.6-fold in 200 s (by 10 % in
  // these 40 s).
  constexpr double deg = 3.14159265358979323846 / 180.0;
  for (const double restitution : {1.0, 0.0}) {
    CaseSpec spec;
    spec.name = "tumbling_box";
    spec.components.push_back(
        test_component("box", make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt)));
    TriangleMesh ball = make_sphere(0.3, 2);
    transform_mesh(ball, Mat3::Identity(), Vec3(0.213, -0.121, 0.117));
    spec.components.push_back(test_component("ball", std::move(ball)));
    spec.releases.push_back({1, {0}, {TriggerSpec::Quantity::time, 0.01, 0}});
    spec.initial.altitude_m = 600e3;
    spec.initial.speed_m_s = 7500.0;
    spec.environment.density_factor = 1e-9;
    spec.initial.omega_BI_B_rad_s = Vec3(25.0, 100.0, 40.0) * deg;
    spec.collision.contact.restitution = restitution;
    spec.collision.contact.restitution_threshold_m_s = 0.0;
    spec.termination.altitude_m = 100e3;
    spec.termination.time_s = 40.0;
    const Model model = build_model(spec);
    State state = initial_state(model);
    Workspace workspace(model);
    RunRecord record;
    while (state.bodies.size() < 3) ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed);
    const double initial_J = kinetic_energy_about_centre_J(state);
    double largest_J = initial_J;
    while (!state.finished) {
      ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
      largest_J = std::max(largest_J, kinetic_energy_about_centre_J(state));
    }
    std::printf("  e %.1f: largest energy %.7f of the initial, final %.7f; %llu steps, %llu holding forces\n",
                restitution, largest_J / initial_J, kinetic_energy_about_centre_J(state) / initial_J,
                static_cast<unsigned long long>(state.counters.steps_accepted),
                static_cast<unsigned long long>(state.counters.collisions.resting_steps));
    EXPECT_LE(largest_J, initial_J * (1.0 + 1e-5)) << "e " << restitution;
    if (restitution == 0.0) {
      EXPECT_GT(state.counters.collisions.resting_steps, 1000u);
    }
  }
}

}  // namespace
}  // namespace breakup::engine
