// Collisions in flight: a capsule sealed in a hollow box gets no aerodynamic load while the box is slowed
// by drag, so the capsule runs into the box's front wall; the contacts keep it inside (every vertex within
// the cavity, in the box frame, to the stabilisation slop) and the step lands on the first contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

constexpr double kCavityHalf_m = 0.95;  // 2 m box, 5 cm walls

CaseSpec capsule_in_closed_box() {
  CaseSpec spec;
  spec.name = "capsule_in_box";
  spec.components.push_back(test_component("box", make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt)));
  TriangleMesh capsule = make_sphere(0.3, 2);
  transform_mesh(capsule, Mat3::Identity(), Vec3(0.013, -0.021, 0.017));  // off-centre: see the shadow test
  spec.components.push_back(test_component("capsule", std::move(capsule)));
  // 75 km, 7 km/s: q ~ 1 kPa, the box decelerates by ~3 m/s^2 and the shadowed capsule not at all.
  spec.initial.altitude_m = 75e3;
  spec.initial.speed_m_s = 7000.0;
  spec.initial.flight_path_angle_rad = 0.0;
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 6.0;
  return spec;
}

// Largest |coordinate| of the capsule's vertices (body 1) in the box's frame (body 0) [m]:
// x_box = R_FB_box^T (r_capsule + R_FB_capsule v - r_box), about the box's component origin.
double capsule_extent_in_box(const State& state) {
  const BodyState& box = state.bodies[0];
  const BodyState& capsule = state.bodies[1];
  double extent_m = 0.0;
  for (const Vec3& vertex : capsule.model->mesh_B.vertices_m) {
    const Vec3 in_box = box.q_FB.conjugate() * (capsule.r_BF_F_m - box.r_BF_F_m + capsule.q_FB * vertex) +
                        box.model->com_in_vehicle_m;
    extent_m = std::max(extent_m, in_box.cwiseAbs().maxCoeff());
  }
  return extent_m;
}

// The energy budget (EnergyBudget) explains both bodies' energy at every sample of a run with impacts and
// resting contact: each part's residual (what no source explains) is within 1e-9 of the largest term of its
// budget, while the contact changes it must explain are far larger than that. The box barely turns (its
// rotational energy ~1e-31 J): below 1e-12 J the rotational terms are rounding (rates from the impulses of
// 7 km/s velocities held to 1e-16 of themselves), so that is the least scale.
TEST(MultibodyCollision, BudgetsExplainTheKineticEnergyAndAngularMomentumAtEverySample) {
  const Model model = build_model(capsule_in_closed_box());
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_GT(state.counters.collisions.contact_steps, 0u);
  const std::size_t width = body_sample_width();
  const auto column = [&](const BodyTrack& track, std::size_t row, std::string_view name) {
    return track.rows[row * width + body_sample_offset(name)];
  };
  const std::array<std::string_view, 7> translation{"energy_translation_J",
                                                    "energy_translation_created_J",
                                                    "work_aero_force_J",
                                                    "work_gravity_J",
                                                    "work_frame_J",
                                                    "work_held_force_J",
                                                    "energy_contacts_translation_J"};
  const std::array<std::string_view, 5> rotation{"energy_rotation_J", "energy_rotation_created_J",
                                                 "work_aero_moment_J", "work_held_moment_J",
                                                 "energy_contacts_rotation_J"};
  double contacts_J = 0.0;
  for (const BodyTrack& track : record.bodies) {
    for (std::size_t row = 0; row < track.sample_count(); ++row) {
      double scale_translation_J = 0.0, scale_rotation_J = 1e-12;
      for (const auto name : translation)
        scale_translation_J = std::max(scale_translation_J, std::abs(column(track, row, name)));
      for (const auto name : rotation)
        scale_rotation_J = std::max(scale_rotation_J, std::abs(column(track, row, name)));
      EXPECT_LE(std::abs(column(track, row, "energy_translation_residual_J")), 1e-9 * scale_translation_J)
          << track.name << " row " << row;
      EXPECT_LE(std::abs(column(track, row, "energy_rotation_residual_J")), 1e-9 * scale_rotation_J)
          << track.name << " row " << row;
    }
    const std::size_t last = track.sample_count() - 1;
    contacts_J += std::abs(column(track, last, "energy_contacts_translation_J")) +
                  std::abs(column(track, last, "energy_contacts_rotation_J"));
  }
  EXPECT_GT(contacts_J, 1.0);  // [J] the contacts changed the energies by far more than the residuals

  // The angular-momentum budget (AngularMomentumBudget) of the same run likewise: each body's residual vector
  // within 1e-9 of the largest term of its budget at every sample, while the contacts changed the momenta by
  // far more.
  const auto vector = [&](const BodyTrack& track, std::size_t row, std::string_view name) {
    const double* v = &track.rows[row * width + body_sample_offset(name)];
    return Vec3(v[0], v[1], v[2]);
  };
  const std::array<std::string_view, 6> momentum_terms{
      "angular_momentum_I_N_m_s",          "angular_momentum_created_I_N_m_s",
      "angular_impulse_aero_I_N_m_s",      "angular_impulse_held_I_N_m_s",
      "angular_momentum_contacts_I_N_m_s", "angular_momentum_mass_loss_I_N_m_s"};
  double contacts_N_m_s = 0.0;
  for (const BodyTrack& track : record.bodies) {
    for (std::size_t row = 0; row < track.sample_count(); ++row) {
      double scale = 0.0;
      for (const auto name : momentum_terms) scale = std::max(scale, vector(track, row, name).norm());
      EXPECT_LE(vector(track, row, "angular_momentum_residual_I_N_m_s").norm(), 1e-9 * scale)
          << track.name << " row " << row;
    }
    contacts_N_m_s += vector(track, track.sample_count() - 1, "angular_momentum_contacts_I_N_m_s").norm();
  }
  EXPECT_GT(contacts_N_m_s, 1e-3);  // [N m s]
}

// An elastic (e = 1), frictionless impact at one point conserves the pair's kinetic energy (Newton's law of
// restitution at a single contact: the normal relative velocity reverses, the impulse does no net work).
// A faceted sphere strikes a cube's face 0.25 m off its centre at 1 m/s in vacuum (400 km, drag ~1e-9 g):
// the cube takes up translation and spin, and the two bodies' contact terms in their energy budgets cancel
// to the rounding of the energies they are differences of (~8e10 J each at 7.6 km/s, kept to ~1e-16).
TEST(MultibodyCollision, AnElasticImpactLeavesThePairsContactEnergiesSummingToZero) {
  CaseSpec spec;
  spec.name = "elastic_pair";
  spec.components.push_back(test_component("cube", make_box(Vec3(1.0, 1.0, 1.0)), Vec3(1.0, 0.0, 0.0)));
  spec.components.push_back(test_component("ball", make_sphere(0.3, 2), Vec3(-1.0, 0.25, 0.1)));
  spec.collision.contact.restitution = 1.0;
  spec.collision.contact.friction = 0.0;
  spec.initial.altitude_m = 400e3;
  spec.initial.speed_m_s = 7600.0;
  spec.initial.flight_path_angle_rad = 0.0;
  spec.termination.altitude_m = 100e3;
  spec.termination.time_s = 3.0;
  const Model model = build_model(spec);
  State state = initial_state(model);
  ASSERT_EQ(state.bodies.size(), 2u);
  // The ball flies at the cube along the vehicle's x axis at 1 m/s relative (the gap is 1.2 m).
  const Vec3 x_F = state.bodies[0].q_FB * Vec3::UnitX();
  state.bodies[1].v_BF_F_m_s += 1.0 * x_F;
  double frame_energy_J = 0.0;
  for (BodyState& body : state.bodies) {
    start_budgets(body, Quat::Identity());
    frame_energy_J += kinetic_energy(body).translation_J;
  }
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_GT(state.counters.collisions.contact_steps, 0u);
  const std::size_t width = body_sample_width();
  double sum_J = 0.0, cube_spin_J = 0.0, ball_translation_J = 0.0;
  for (const BodyTrack& track : record.bodies) {
    const double* last = &track.rows[(track.sample_count() - 1) * width];
    const double translation_J = last[body_sample_offset("energy_contacts_translation_J")];
    const double rotation_J = last[body_sample_offset("energy_contacts_rotation_J")];
    sum_J += translation_J + rotation_J;
    if (track.name == "cube") cube_spin_J = rotation_J;
    if (track.name == "ball") ball_translation_J = translation_J;
  }
  // The impact did exchange energy: the cube spins up (~21 J, from the ~300 kg ball's momentum arriving
  // 0.25 m off its centre) and the ball hands millions of joules of frame energy to the cube.
  EXPECT_GT(cube_spin_J, 1.0);
  EXPECT_LT(ball_translation_J, -1e6);
  // An inelastic impact (e < 1) would lose (1 - e^2) of the ~135 J of relative normal motion.
  EXPECT_LE(std::abs(sum_J), 1e-15 * frame_energy_J) << "sum " << sum_J << " J";
}

TEST(MultibodyCollision, CapsuleStaysInsideTheClosedBoxThroughImpactsAndRest) {
  const CaseSpec spec = capsule_in_closed_box();
  const Model model = build_model(spec);
  ASSERT_EQ(model.bodies.size(), 2u);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  record_sample(model, state, workspace, record);
  ++state.output_index;
  const double slop_m = model.collision.contact.slop_m;
  double deepest_m = -1.0;  // largest vertex coordinate of the capsule in the box frame, over the run
  std::uint64_t steps = 0;
  while (!state.finished) {
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    ++steps;
    const double extent_m = capsule_extent_in_box(state);
    deepest_m = std::max(deepest_m, extent_m);
    ASSERT_LE(extent_m, kCavityHalf_m + slop_m) << "escaped at t = " << state.t_s;
    // Sealed in the box: exactly no load and no heat at every step (issue 3 §2; the oracle of
    // shadow_test ClosedBoxBlocksEveryRayFromInside: a closed surface blocks every ray from inside).
    const BodyLoads capsule_loads = body_loads(model, state, 1, workspace);
    ASSERT_EQ(capsule_loads.aero.force_B_N.norm(), 0.0) << "t = " << state.t_s;
    ASSERT_EQ(capsule_loads.aero.heat_rate_W, 0.0) << "t = " << state.t_s;
  }
  // It did reach the wall (within the margin of the cavity's face).
  EXPECT_GT(deepest_m, kCavityHalf_m - model.collision.contact.margin_m);
  EXPECT_GT(state.counters.collisions.contact_steps, 0u);
  EXPECT_GT(state.counters.collisions.toi_limited_steps, 0u);
  EXPECT_LE(state.counters.collisions.max_penetration_m, 10.0 * slop_m);
  std::printf(
      "  %llu steps, %llu with contacts, %llu landed on a contact, %llu ToI iterations, deepest %.6f m, "
      "max penetration %.2e m\n",
      static_cast<unsigned long long>(steps),
      static_cast<unsigned long long>(state.counters.collisions.contact_steps),
      static_cast<unsigned long long>(state.counters.collisions.toi_limited_steps),
      static_cast<unsigned long long>(state.counters.collisions.toi_iterations), deepest_m,
      state.counters.collisions.max_penetration_m);
}

TEST(MultibodyCollision, TheCollisionSurfaceCollidesNotTheFlownOne) {
  // The box collides through a smaller hollow box (cavity half-width 0.80 m against the flown 0.95 m;
  // ComponentSpec::collision_mesh): the capsule, driven into the front wall by the box's drag, stops at the
  // collision surface's wall. Oracle: the same containment bound as above, on the smaller cavity; with the
  // flown mesh in the CollisionWorld it would travel on to 0.95 m.
  constexpr double kCollisionCavityHalf_m = 0.80;
  CaseSpec spec = capsule_in_closed_box();
  spec.components[0].collision_mesh =
      make_hollow_box(Vec3(1.7, 1.7, 1.7), 0.05, std::nullopt);  // 1.7 m box, 5 cm walls
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  const double slop_m = model.collision.contact.slop_m;
  double deepest_m = -1.0;
  while (!state.finished) {
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    const double extent_m = capsule_extent_in_box(state);
    deepest_m = std::max(deepest_m, extent_m);
    ASSERT_LE(extent_m, kCollisionCavityHalf_m + slop_m) << "t = " << state.t_s;
  }
  EXPECT_GT(deepest_m, kCollisionCavityHalf_m - model.collision.contact.margin_m);
  EXPECT_GT(state.counters.collisions.contact_steps, 0u);
}

TEST(MultibodyCollision, PhaseTimesArePartsOfTheRunsWallTime) {
  // The phase timers (RunRecord::phase_times) time disjoint scopes: each is positive in a run that has
  // aerodynamics, shadowing and contacts, and together they do not exceed the run's wall time measured
  // around engine::run (a nested or doubly counted timer would).
  const Model model = build_model(capsule_in_closed_box());
  State state = initial_state(model);
  Workspace workspace(model);
  const auto start = std::chrono::steady_clock::now();
  const RunRecord record = run(model, state, workspace);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_GT(record.counters.contact_steps, 0u);
  EXPECT_GT(record.phase_times.aero_s, 0.0);
  EXPECT_GT(record.phase_times.shadow_s, 0.0);
  EXPECT_GT(record.phase_times.collision_s, 0.0);
  EXPECT_LE(record.phase_times.aero_s + record.phase_times.shadow_s + record.phase_times.collision_s, wall_s);
}

TEST(MultibodyCollision, ContactCapacityOverflowEndsTheRunNamingTheSetting) {
  // The capsule resting on the box's front wall touches it with several points (a face of the icosphere
  // against the wall: up to 4 per manifold); one contact of room is too little (issue 3 §1 capacities).
  CaseSpec spec = capsule_in_closed_box();
  spec.collision.contact.max_contacts = 1;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  EXPECT_EQ(record.status, RunStatus::failed_capacity);
  EXPECT_NE(record.message.find("collision.max_contacts = 1 "), std::string::npos) << record.message;
  EXPECT_LT(state.t_s, spec.termination.time_s);
}

// configs/examples/capsule_in_box.toml in code: the capsule is mounted in a closed box (a cup open at +x
// closed by a lid) pitching at 30 deg/s; the mounting lets go at 111 km, the lid at 105 km. The freed
// lid collides with the box; pressed onto the rim by the drag, it comes off only because the tumble flings
// it (at 10 deg/s it stays on, and the capsule is never loaded).
CaseSpec capsule_released_in_tumbling_box() {
  constexpr double deg = 3.14159265358979323846 / 180.0;
  CaseSpec spec;
  spec.name = "capsule_in_box";
  spec.components.push_back(
      test_component("box", make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, parse_face("+x"))));
  TriangleMesh lid = make_box(Vec3(0.05, 2.0, 2.0));
  transform_mesh(lid, Mat3::Identity(), Vec3(1.025, 0.0, 0.0));
  spec.components.push_back(test_component("lid", std::move(lid)));
  TriangleMesh capsule = make_sphere(0.3, 2);
  transform_mesh(capsule, Mat3::Identity(), Vec3(0.013, -0.021, 0.017));
  spec.components.push_back(test_component("capsule", std::move(capsule)));
  spec.joints.push_back({"lid_hinges", {0, 1}, {TriggerSpec::Quantity::altitude, 105e3, 0}});
  spec.releases.push_back({2, {0}, {TriggerSpec::Quantity::altitude, 111e3, 0}});
  spec.body_names.push_back({"bay", 0});
  spec.initial.altitude_m = 112e3;
  spec.initial.speed_m_s = 7400.0;
  spec.initial.flight_path_angle_rad = -1.5 * deg;
  spec.initial.omega_BI_B_rad_s = Vec3(0.0, 30.0 * deg, 0.0);
  spec.collision.contact.restitution_threshold_m_s = 2.0 * 9.80665 * spec.engine.dt_s;  // as io's default
  spec.termination.altitude_m = 100e3;
  spec.termination.time_s = 200.0;
  return spec;
}

std::size_t index_of(const State& state, const std::string& name) {
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (state.bodies[i].alive && state.bodies[i].model->name == name) return i;
  }
  return state.bodies.size();
}

TEST(MultibodyCollision, ReleasedCapsuleStaysInTheClosedTumblingBoxUnloadedAndIsLoadedOnceTheLidGoes) {
  const Model model = build_model(capsule_released_in_tumbling_box());
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  record_sample(model, state, workspace, record);
  ++state.output_index;
  fire_due_triggers(model, state, workspace, record);
  const double slop_m = model.collision.contact.slop_m;
  // Inner walls of the closed box in the vehicle frame: x in [-0.95, 1.0] (the lid's face), |y|, |z| <= 0.95.
  const Vec3 cavity_low(-0.95, -0.95, -0.95), cavity_high(1.0, 0.95, 0.95);
  double inradius_m = 0.3;  // the capsule mesh holds the ball of its least face-plane distance
  bool lid_gone = false, released = false;
  std::uint64_t closed_steps = 0;
  double loaded_after_lid_N = 0.0;
  std::vector<double> closed_until;  // times at which the box was still closed with the capsule free
  while (!state.finished) {
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    const std::size_t capsule = index_of(state, "capsule");
    if (capsule == state.bodies.size()) continue;  // still mounted
    if (!released) {
      released = true;
      const TriangleMesh& mesh = state.bodies[capsule].model->mesh_B;
      for (const auto& t : mesh.triangles) {
        const Vec3 a = mesh.vertices_m[t[0]], b = mesh.vertices_m[t[1]], c = mesh.vertices_m[t[2]];
        inradius_m = std::min(inradius_m, std::abs((b - a).cross(c - a).normalized().dot(a)));
      }
    }
    lid_gone = lid_gone || index_of(state, "lid") != state.bodies.size();
    const BodyLoads loads = body_loads(model, state, capsule, workspace);
    if (lid_gone) {
      loaded_after_lid_N = std::max(loaded_after_lid_N, loads.aero.force_B_N.norm());
      continue;
    }
    ++closed_steps;
    closed_until.push_back(state.t_s);
    // Closed: exactly no load and no heat (the cavity is sealed; multibody_shadow_test).
    ASSERT_EQ(loads.aero.force_B_N.norm(), 0.0) << "t = " << state.t_s;
    ASSERT_EQ(loads.aero.heat_rate_W, 0.0) << "t = " << state.t_s;
    // Containment, every step: every capsule vertex inside the inner walls (to the slop) and so the centre
    // inside them by the inradius.
    const BodyState& box = state.bodies[index_of(state, "bay")];
    const BodyState& ball = state.bodies[capsule];
    const auto in_vehicle = [&](const Vec3& r_F) {
      return Vec3(box.q_FB.conjugate() * (r_F - box.r_BF_F_m) + box.model->com_in_vehicle_m);
    };
    for (const Vec3& vertex : ball.model->mesh_B.vertices_m) {
      const Vec3 x = in_vehicle(ball.r_BF_F_m + ball.q_FB * vertex);
      ASSERT_TRUE(((x - cavity_low).array() >= -slop_m).all() && ((cavity_high - x).array() >= -slop_m).all())
          << "vertex out at t = " << state.t_s << ": " << x.transpose();
    }
    const Vec3 centre = in_vehicle(ball.r_BF_F_m);
    ASSERT_TRUE(((centre - cavity_low).array() >= inradius_m - slop_m).all() &&
                ((cavity_high - centre).array() >= inradius_m - slop_m).all())
        << "centre out at t = " << state.t_s;
  }
  EXPECT_EQ(record.status, RunStatus::completed) << record.message;
  EXPECT_TRUE(released);
  EXPECT_TRUE(lid_gone);
  EXPECT_GT(closed_steps, 0u);
  EXPECT_GT(loaded_after_lid_N, 0.0);
  EXPECT_GT(state.counters.collisions.contact_steps, 0u);
  // The recorded samples of the closed phase: capsule unloaded (drag and largest panel heat flux 0), and
  // its centre inside the box by the inradius.
  const auto track = [&](const std::string& name) {
    return std::find_if(record.bodies.begin(), record.bodies.end(),
                        [&](const BodyTrack& t) { return t.name == name; });
  };
  const auto capsule_track = track("capsule");
  ASSERT_NE(capsule_track, record.bodies.end());
  std::size_t checked = 0;
  for (std::size_t row = 0; row < capsule_track->sample_count(); ++row) {
    const double* sample = capsule_track->rows.data() + row * body_sample_width();
    const double t = sample[body_sample_offset("t_s")];
    if (closed_until.empty() || t > closed_until.back()) continue;
    EXPECT_EQ(sample[body_sample_offset("drag_N")], 0.0) << "t = " << t;
    EXPECT_EQ(sample[body_sample_offset("heat_flux_max_W_m2")], 0.0) << "t = " << t;
    ++checked;
  }
  EXPECT_GT(checked, 0u);
  std::printf(
      "  %llu steps closed, %llu contact steps, %llu contacts, %llu ToI-limited, largest load after the "
      "lid %.3g N, max penetration %.2e m\n",
      static_cast<unsigned long long>(closed_steps),
      static_cast<unsigned long long>(state.counters.collisions.contact_steps),
      static_cast<unsigned long long>(state.counters.collisions.contacts),
      static_cast<unsigned long long>(state.counters.collisions.toi_limited_steps), loaded_after_lid_N,
      state.counters.collisions.max_penetration_m);
}

}  // namespace
}  // namespace breakup::engine
