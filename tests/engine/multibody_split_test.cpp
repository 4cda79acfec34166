// Fragmentation: a split conserves mass, linear and angular momentum (rigid-body kinematics, so to
// rounding); triggers fire where they are due (altitude within event_tolerance_m, times exactly); bodies
// keep stable names across splits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/frames.hpp"
#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

TriggerSpec at_time(double t_s) {
  return {TriggerSpec::Quantity::time, t_s, 0};
}

// Three unequal parts (a box, a plate, a sphere) off any symmetry axis, spinning fast.
CaseSpec three_parts() {
  CaseSpec spec;
  spec.name = "vehicle";
  spec.components.push_back(
      test_component("core", make_box(Vec3(2.0, 1.0, 1.5)), Vec3(0.0, 0.0, 0.0), 2700.0));
  spec.components.push_back(
      test_component("plate", make_box(Vec3(0.1, 1.2, 0.8)), Vec3(1.05, 0.3, -0.2), 4400.0));
  spec.components.push_back(test_component("ball", make_sphere(0.4, 2), Vec3(-0.2, 0.9, 0.6), 8000.0));
  spec.joints.push_back({"plate_bolts", {0, 1}, at_time(1.0)});
  spec.joints.push_back({"ball_mount", {0, 2}, at_time(2.0)});
  spec.initial.altitude_m = 200e3;
  spec.initial.speed_m_s = 7500.0;
  spec.initial.flight_path_angle_rad = -0.02;
  spec.initial.heading_rad = 1.0;
  spec.initial.q_NB_wxyz = {0.8, 0.2, -0.4, 0.4};
  spec.initial.omega_BI_B_rad_s = Vec3(0.5, -0.3, 0.7);
  spec.termination.altitude_m = 100e3;
  spec.termination.time_s = 10.0;
  return spec;
}

struct Totals {
  double mass_kg = 0.0;
  Vec3 momentum = Vec3::Zero();  // sum m v_F
  Vec3 angular = Vec3::Zero();   // sum m r x v_F + R_FB I omega_BF_B, about the ECEF origin
};

// Momenta with Earth-relative velocities and the matching Earth-relative body rates: the split is rigid
// in F, so these are conserved exactly (as are the inertial ones, which differ by omega_E terms alike).
Totals totals(const Model& model, const State& state) {
  Totals sum;
  const Vec3 omega_E_F(0.0, 0.0, model.environment.earth_rate_rad_s);
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    const Vec3 omega_BF_B = body.omega_BI_B_rad_s - body.q_FB.conjugate() * omega_E_F;
    sum.mass_kg += body.mass_kg;
    sum.momentum += body.mass_kg * body.v_BF_F_m_s;
    sum.angular += body.mass_kg * body.r_BF_F_m.cross(body.v_BF_F_m_s) +
                   body.q_FB * (body.model->inertia_B_kg_m2 * omega_BF_B);
  }
  return sum;
}

TEST(MultibodySplit, ConservesMassMomentumAndAngularMomentum) {
  const Model model = build_model(three_parts());
  ASSERT_EQ(model.bodies.size(), 1u);
  EXPECT_EQ(model.bodies.front().name, "vehicle");  // the whole vehicle: the case name
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  const Totals before = totals(model, state);

  state.t_s = 2.0;  // both time triggers due at once: the vehicle splits into three
  ASSERT_TRUE(fire_due_triggers(model, state, workspace, record));
  const Totals after = totals(model, state);
  EXPECT_EQ(
      std::count_if(state.bodies.begin(), state.bodies.end(), [](const BodyState& b) { return b.alive; }), 3);
  EXPECT_NEAR(after.mass_kg / before.mass_kg - 1.0, 0.0, 1e-12);
  EXPECT_LT((after.momentum - before.momentum).norm() / before.momentum.norm(), 1e-12);
  // The orbital part m r x v dominates |L|; the spin part is ~1e-9 of it, so test it on its own too, in
  // the parent's centre-of-mass frame where the numbers are of order one (in ECEF a 1 m/s difference of
  // 7.5 km/s velocities holds only ~1e-12 of itself): sum m d x v + I omega equals I_parent omega.
  const BodyState& parent = state.bodies.front();
  const Vec3 omega(0.5, -0.3, 0.7);
  const RigidMotion at_rest{Vec3::Zero(), Vec3::Zero(), omega};
  const Vec3 spin_before = parent.model->inertia_B_kg_m2 * omega;
  Vec3 spin_after = Vec3::Zero();
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    const RigidMotion motion =
        split_motion(at_rest, body.model->com_in_vehicle_m - parent.model->com_in_vehicle_m);
    spin_after += body.model->mass_kg * motion.r_m.cross(motion.v_m_s) + body.model->inertia_B_kg_m2 * omega;
  }
  EXPECT_LT((spin_after - spin_before).norm() / spin_before.norm(), 1e-12);

  // One event naming the triggers, the parent and the children; one track per body.
  ASSERT_EQ(record.events.size(), 1u);
  EXPECT_EQ(record.events[0].kind, "fragmentation");
  EXPECT_EQ(record.events[0].body, "vehicle");
  EXPECT_EQ(record.events[0].detail, "plate_bolts, ball_mount: vehicle -> core, plate, ball");
  ASSERT_EQ(record.bodies.size(), 4u);
  EXPECT_EQ(record.bodies[1].name, "core");
}

// A rigid split hands the parent's kinetic energy to its children (EnergyBudget::*.created_J): the sum
// of the children's equals the parent's at the split, to rounding, without the Earth's rotation. (With it,
// the children's velocities carry the parent's Earth-relative rate and their rotation its inertial rate,
// and the sum differs by sum m |(omega_BF x d)|^2 - |(omega_BI x d)|^2 / 2 over the offsets d.)
TEST(MultibodySplit, ChildrenStartWithTheParentsKineticEnergy) {
  CaseSpec spec = three_parts();
  spec.environment.earth_rate_rad_s = 0.0;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  const KineticEnergy parent = kinetic_energy(state.bodies.front());
  EXPECT_EQ(state.bodies.front().budget.translation.created_J, parent.translation_J);
  EXPECT_EQ(state.bodies.front().budget.rotation.created_J, parent.rotation_J);
  state.t_s = 2.0;
  ASSERT_TRUE(fire_due_triggers(model, state, workspace, record));
  double children_J = 0.0;
  for (const BodyState& body : state.bodies) {
    if (body.alive) children_J += body.budget.translation.created_J + body.budget.rotation.created_J;
  }
  const double parent_J = parent.translation_J + parent.rotation_J;
  EXPECT_NEAR(children_J / parent_J - 1.0, 0.0, 1e-13);
}

// ... and its angular momentum about its centre of mass (AngularMomentumBudget::created_I_N_m_s): the
// children's created momenta plus their orbital parts m d x (v_i - v_parent) (inertial velocities, so with
// the Earth's rate omega_E x d added to the Earth-relative difference) sum to the parent's at the split. The
// parallel-axis theorem makes that exact for rigid children; rounding of 7.5 km/s velocities leaves ~1e-12.
TEST(MultibodySplit, ChildrenStartWithTheParentsAngularMomentum) {
  CaseSpec spec = three_parts();
  spec.initial.omega_BI_B_rad_s = Vec3(0.5, -0.3, 0.7);
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  const BodyState parent = state.bodies.front();
  EXPECT_EQ(parent.momentum_budget.created_I_N_m_s, angular_momentum_I(parent, Quat::Identity()));
  state.t_s = 2.0;
  const Quat q_IF = rotation_IF(model.environment.earth_rate_rad_s, state.t_s);
  const Vec3 parent_I = angular_momentum_I(parent, q_IF);
  ASSERT_TRUE(fire_due_triggers(model, state, workspace, record));
  const Vec3 omega_E_F(0.0, 0.0, model.environment.earth_rate_rad_s);
  Vec3 children_I = Vec3::Zero();
  int children = 0;
  for (const BodyState& body : state.bodies) {
    if (!body.alive) continue;
    ++children;
    const Vec3 d_F = body.r_BF_F_m - parent.r_BF_F_m;
    const Vec3 v_relative_F = body.v_BF_F_m_s - parent.v_BF_F_m_s + omega_E_F.cross(d_F);
    children_I += body.momentum_budget.created_I_N_m_s + q_IF * (body.mass_kg * d_F.cross(v_relative_F));
    EXPECT_EQ(body.momentum_budget.created_I_N_m_s, angular_momentum_I(body, q_IF));
  }
  EXPECT_EQ(children, 3);
  EXPECT_LT((children_I - parent_I).norm(), 1e-9 * parent_I.norm());
}

TEST(MultibodySplit, TriggersFireAtTheirTimeAndAltitude) {
  CaseSpec spec = three_parts();
  spec.joints[1].trigger = {TriggerSpec::Quantity::altitude, 199.5e3, 0};
  spec.engine.aero.shadowing = true;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  std::vector<Event> splits;
  std::copy_if(record.events.begin(), record.events.end(), std::back_inserter(splits),
               [](const Event& e) { return e.kind == "fragmentation"; });
  ASSERT_EQ(splits.size(), 2u);
  EXPECT_EQ(splits[0].t_s, 1.0);  // landed on exactly
  EXPECT_EQ(splits[0].detail, "plate_bolts: vehicle -> core+ball, plate");
  // The ball's mounting fails when the body holding the core descends through 199.5 km (to 1 m).
  EXPECT_EQ(splits[1].body, "core+ball");
  EXPECT_NEAR(splits[1].altitude_m, 199.5e3, spec.engine.event_tolerance_m);
  EXPECT_GT(splits[1].t_s, 1.0);
  // Tracks: each body's rows lie in its lifetime; the parent ends and the children start at the split.
  for (const BodyTrack& track : record.bodies) {
    const double first = track.rows[body_sample_offset("t_s")];
    const double last =
        track.rows[(track.sample_count() - 1) * body_sample_width() + body_sample_offset("t_s")];
    if (track.name == "vehicle") {
      EXPECT_EQ(last, 1.0);
    }
    if (track.name == "plate") {
      EXPECT_EQ(first, 1.0);
    }
    if (track.name == "core+ball") {
      EXPECT_EQ(first, 1.0);
      EXPECT_EQ(last, splits[1].t_s);
    }
    if (track.name == "ball") {
      EXPECT_EQ(first, splits[1].t_s);
    }
  }
  EXPECT_EQ(record.bodies.size(), 5u);  // vehicle, core+ball, plate, core, ball
}

TEST(MultibodySplit, NamedBodiesKeepTheirNameAcrossSplits) {
  CaseSpec spec = three_parts();
  spec.body_names.push_back({"equipped_bay", 0});
  spec.joints[1] = {"ball_mount", {0, 2}, {TriggerSpec::Quantity::none, 0.0, 0}};
  spec.releases.push_back({2, {0}, at_time(2.0)});
  spec.joints.erase(spec.joints.begin() + 1);
  const Model model = build_model(spec);
  EXPECT_EQ(model.bodies.front().name, "equipped_bay");
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  std::vector<std::string> names;
  for (const BodyTrack& track : record.bodies) names.push_back(track.name);
  // The body holding the core is "equipped_bay" before and after both splits: one track, rows going on.
  EXPECT_EQ(names, (std::vector<std::string>{"equipped_bay", "plate", "ball"}));
  const BodyTrack& bay = record.bodies.front();
  const auto mass_at = [&](std::size_t row) {
    return bay.rows[row * body_sample_width() + body_sample_offset("mass_kg")];
  };
  EXPECT_GT(mass_at(0), mass_at(bay.sample_count() - 1));
  // Its final mass is the core's alone (mesh.hpp rigid_mass; no melting at these temperatures).
  EXPECT_NEAR(mass_at(bay.sample_count() - 1), 2.0 * 1.0 * 1.5 * 2700.0, 1e-9);
}

}  // namespace
}  // namespace breakup::engine
