// Shadowing across bodies (all bodies in one Embree scene, posed in a floating origin): a capsule sealed
// inside a hollow box gets exactly no load and no heat, in continuum and in rarefied flow; with the box
// wall that faces the flow missing, the flow reaches it. An Embree error fails the run (failed_embree).
#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/shadow.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

// A 2 m box with 5 cm walls and a 0.3 m capsule near its centre: two bodies (no joint). Heading north with
// zero attitude, so the body x axis points along the velocity and the +x wall faces the flow. The capsule
// sits a few centimetres off the centre: at the exact centre the icosphere has a panel whose normal ray
// runs along the box diagonal straight through the corner vertices of both shells, and Embree's default
// (non-robust) triangle test lets such a ray through a shared vertex.
CaseSpec capsule_in_box(std::optional<int> open_face, double altitude_m) {
  CaseSpec spec;
  spec.name = "capsule_in_box";
  spec.components.push_back(test_component("box", make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, open_face),
                                           Vec3::Zero(), 2700.0, 900.0));
  TriangleMesh capsule = make_sphere(0.3, 3);
  transform_mesh(capsule, Mat3::Identity(), Vec3(0.013, -0.021, 0.017));
  spec.components.push_back(test_component("capsule", std::move(capsule), Vec3::Zero(), 2700.0, 900.0));
  spec.initial.altitude_m = altitude_m;
  spec.initial.speed_m_s = 7000.0;
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 100.0;
  return spec;
}

struct CapsuleLoads {
  double force_N = 0.0;
  double moment_Nm = 0.0;
  double heat_W = 0.0;
  double box_force_N = 0.0;
  Vec3 r_F_m = Vec3::Zero();  // where the capsule is
  Vec3 v_F_m_s = Vec3::Zero();
};

CapsuleLoads loads(const CaseSpec& spec) {
  const Model model = build_model(spec);
  EXPECT_EQ(model.bodies.size(), 2u);
  State state = initial_state(model);
  Workspace workspace(model);
  update_shadowing(model, state, workspace);
  const BodyLoads capsule = body_loads(model, state, 1, workspace);
  const BodyLoads box = body_loads(model, state, 0, workspace);
  return {capsule.aero.force_B_N.norm(), capsule.aero.moment_B_Nm.norm(), capsule.aero.heat_rate_W,
          box.aero.force_B_N.norm(),     state.bodies[1].r_BF_F_m,        state.bodies[1].v_BF_F_m_s};
}

TEST(MultibodyShadow, CapsuleInAClosedBoxGetsNoLoadAndNoHeat) {
  // 70 km: continuum (Kn ~ 1e-3 on 0.6 m); 120 km: rarefied, leeward panels get their own visibility rays.
  for (const double altitude_m : {70e3, 120e3}) {
    const CapsuleLoads closed = loads(capsule_in_box(std::nullopt, altitude_m));
    EXPECT_EQ(closed.force_N, 0.0) << altitude_m;
    EXPECT_EQ(closed.moment_Nm, 0.0) << altitude_m;
    EXPECT_EQ(closed.heat_W, 0.0) << altitude_m;
    EXPECT_GT(closed.box_force_N, 0.0) << altitude_m;  // the box itself is in the flow
  }
}

TEST(MultibodyShadow, OpeningTheWallFacingTheFlowExposesTheCapsule) {
  // 60 km: continuum (Kn ~ 2e-4, leeward panels unloaded); 120 km rarefied.
  for (const double altitude_m : {60e3, 120e3}) {
    const CapsuleLoads open = loads(capsule_in_box(parse_face("+x"), altitude_m));
    // Through a 1.9 m opening the whole windward half of the 0.3 m sphere sees the flow: its drag is that
    // of the sphere alone (a lone convex body is never shadowed).
    CaseSpec alone = capsule_in_box(std::nullopt, altitude_m);
    alone.components.erase(alone.components.begin());
    const Model model = build_model(alone);
    State state = initial_state(model);
    state.bodies[0].r_BF_F_m = open.r_F_m;  // the same flow as in the box
    state.bodies[0].v_BF_F_m_s = open.v_F_m_s;
    Workspace workspace(model);
    update_shadowing(model, state, workspace);
    const BodyLoads lone = body_loads(model, state, 0, workspace);
    EXPECT_GT(open.force_N, 0.0) << altitude_m;
    EXPECT_GT(open.heat_W, 0.0) << altitude_m;
    if (altitude_m == 60e3) {
      // Continuum: only windward panels load, and none of them is behind a wall.
      EXPECT_NEAR(open.force_N / lone.aero.force_B_N.norm(), 1.0, 1e-12);
      EXPECT_NEAR(open.heat_W / lone.aero.heat_rate_W, 1.0, 1e-12);
    } else {
      // Rarefied: the leeward half looks into the box's back wall and is blocked, so less than alone.
      EXPECT_LT(open.force_N, lone.aero.force_B_N.norm());
    }
  }
}

// A split creates the new bodies' geometry in the one scene: a capsule released inside the closed box
// (its release mounting is a time trigger) is shadowed by the box right after the release.
TEST(MultibodyShadow, BodiesCreatedBySplitsAreShadowedToo) {
  CaseSpec spec = capsule_in_box(std::nullopt, 70e3);
  spec.releases.push_back({1, {0}, {TriggerSpec::Quantity::time, 0.0, 0}});
  const Model model = build_model(spec);
  ASSERT_EQ(model.bodies.size(), 1u);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  ASSERT_TRUE(fire_due_triggers(model, state, workspace, record));
  ASSERT_EQ(state.bodies.size(), 3u);
  update_shadowing(model, state, workspace);
  EXPECT_EQ(state.bodies[2].model->name, "capsule");
  const BodyLoads capsule = body_loads(model, state, 2, workspace);
  EXPECT_EQ(capsule.aero.force_B_N.norm(), 0.0);
  EXPECT_EQ(capsule.aero.heat_rate_W, 0.0);
}

// Embree errors end the run (issue 23): a device that cannot be made leaves every panel unshadowed, which
// would let the capsule inside the closed box take the full flow; the run must not be reported completed.
// Oracle: rtcNewDevice("threads=abc") returns no device and rtcGetDeviceError(nullptr) gives 1
// (RTC_ERROR_UNKNOWN) with Debian 12's Embree 3.13.5 (tried on its own, outside the engine), and
// engine::RunStatus::failed_embree = 5 (engine/record.hpp, docs/output.md).
TEST(MultibodyShadow, AFailedEmbreeDeviceFailsTheRunNamingTheError) {
  CaseSpec spec = capsule_in_box(std::nullopt, 70e3);
  spec.termination.time_s = 0.5;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model, "threads=abc");
  const RunRecord record = run(model, state, workspace);
  EXPECT_EQ(record.status, RunStatus::failed_embree);
  EXPECT_EQ(static_cast<int>(record.status), 5);
  EXPECT_EQ(to_string(record.status), "failed_embree");
  EXPECT_EQ(record.message,
            "flow shadowing failed at t = 0.000000 s: rtcNewDevice(\"threads=abc\") failed: Embree error 1 "
            "(RTC_ERROR_UNKNOWN) (the panels' shadows are unknown; engine.shadowing = false runs "
            "without Embree)");
  EXPECT_EQ(state.t_s, 0.0);  // no step was taken on unknown shadows
}

// Without shadowing the engine never asks Embree, so a failed device changes nothing: the run completes
// to its time limit (0.5 s, termination.time_s) exactly as with a working device.
TEST(MultibodyShadow, AFailedEmbreeDeviceDoesNotMatterWithShadowingOff) {
  CaseSpec spec = capsule_in_box(std::nullopt, 70e3);
  spec.termination.time_s = 0.5;
  spec.engine.aero.shadowing = false;
  const Model model = build_model(spec);
  State failed_state = initial_state(model);
  Workspace failed_device(model, "threads=abc");
  const RunRecord without = run(model, failed_state, failed_device);
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord with = run(model, state, workspace);
  EXPECT_EQ(without.status, RunStatus::completed) << without.message;
  EXPECT_EQ(with.status, RunStatus::completed) << with.message;
  EXPECT_EQ(failed_state.t_s, 0.5);
  EXPECT_EQ(failed_state.bodies[1].r_BF_F_m, state.bodies[1].r_BF_F_m);
}

// A scene error during the run (injected through ShadowScene::record_error_for_test, as Embree's error
// callback would record it: RTC_ERROR_INVALID_OPERATION = 3 in embree3/rtcore_device.h) ends the run at the
// next step with the error in the message; the steps before it stand.
TEST(MultibodyShadow, AnEmbreeSceneErrorDuringTheRunFailsItAtTheNextStep) {
  CaseSpec spec = capsule_in_box(std::nullopt, 70e3);
  spec.termination.time_s = 0.5;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record = start_run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(step(model, state, workspace, record), StepOutcome::advanced);
  const double t_s = state.t_s;
  ASSERT_GT(t_s, 0.0);
  workspace.shadow_scene().record_error_for_test(3, "injected scene error");
  EXPECT_EQ(step(model, state, workspace, record), StepOutcome::failed);
  finish_run(model, state, workspace, record);
  EXPECT_EQ(record.status, RunStatus::failed_embree);
  EXPECT_EQ(record.message, "flow shadowing failed at t = " + std::to_string(t_s) +
                                " s: Embree error 3 (RTC_ERROR_INVALID_OPERATION): injected scene error (the "
                                "panels' shadows are unknown; engine.shadowing = false runs without Embree)");
  EXPECT_EQ(state.t_s, t_s);
}

}  // namespace
}  // namespace breakup::engine
