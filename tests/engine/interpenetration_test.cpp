// The interpenetration monitor against overlaps built by hand, whose depth follows from the geometry
// (the distance from the deepest vertex to the nearest face of the solid it lies in).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/interpenetration.hpp"
#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

/// Two free components (two bodies from the start) at rest in vacuum-like conditions for one sample.
CaseSpec pair_case(TriangleMesh first, const Vec3& first_at_m, TriangleMesh second, const Vec3& second_at_m) {
  CaseSpec spec;
  spec.name = "pair";
  spec.components.push_back(test_component("first", std::move(first), first_at_m));
  spec.components.push_back(test_component("second", std::move(second), second_at_m));
  spec.initial.altitude_m = 200e3;
  spec.initial.speed_m_s = 7000.0;
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 1.0;
  return spec;
}

/// [m] The deepest vertex of either body of a two-body model inside the other, at the initial state.
double deepest_between(const Model& model) {
  const State state = initial_state(model);
  const BodySolid first = build_body_solid(model, model.bodies[0]);
  const BodySolid second = build_body_solid(model, model.bodies[1]);
  const auto pose = [&](std::size_t i) {
    return SolidPose{state.bodies[i].q_FB.toRotationMatrix(), state.bodies[i].r_BF_F_m};
  };
  return std::max(deepest_vertex_inside(first, pose(0), second, pose(1)).depth_m,
                  deepest_vertex_inside(second, pose(1), first, pose(0)).depth_m);
}

/// [m] The same for `first` at `first_at_m` and `second` at `second_at_m` (vehicle frame).
double deepest_between(TriangleMesh first, const Vec3& first_at_m, TriangleMesh second,
                       const Vec3& second_at_m) {
  return deepest_between(
      build_model(pair_case(std::move(first), first_at_m, std::move(second), second_at_m)));
}

TEST(Interpenetration, DepthInsideABoxIsTheDistanceToItsNearestFace) {
  // A 2 x 1 x 1 m box about its centre: (0.3, 0.1, 0) is 0.7, 0.4 and 0.5 m from the faces it faces.
  CaseSpec spec = pair_case(make_box(Vec3(2.0, 1.0, 1.0)), Vec3::Zero(), make_box(Vec3(0.1, 0.1, 0.1)),
                            Vec3(10.0, 0.0, 0.0));
  const Model model = build_model(spec);
  const BodySolid solid = build_body_solid(model, model.bodies[0]);
  ASSERT_EQ(solid.pieces.size(), 1u);
  ASSERT_TRUE(solid.pieces[0].convex);
  EXPECT_EQ(solid.pieces[0].planes.size(), 6u);  // twelve triangles, six faces
  EXPECT_NEAR(depth_inside(solid.pieces[0], Vec3(0.3, 0.1, 0.0)), 0.4, 1e-12);
  EXPECT_NEAR(depth_inside(solid.pieces[0], Vec3(-0.95, 0.0, 0.0)), 0.05, 1e-12);
  EXPECT_EQ(depth_inside(solid.pieces[0], Vec3(1.2, 0.0, 0.0)), 0.0);
  EXPECT_EQ(depth_inside(solid.pieces[0], Vec3(0.0, 0.5, 0.0)), 0.0);  // on the surface
}

TEST(Interpenetration, BoxPushedIntoABoxReadsItsOverlap) {
  // A 0.5 m cube centred at x = 1.15 spans x in [0.9, 1.4]; the 2 m cube ends at x = 1. The small cube's
  // four vertices at x = 0.9 (|y|, |z| = 0.25) are 0.1 m inside; no vertex of the large cube is in the small.
  EXPECT_NEAR(deepest_between(make_box(Vec3(2.0, 2.0, 2.0)), Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)),
                              Vec3(1.15, 0.0, 0.0)),
              0.1, 1e-9);
  // Moved out to x = 1.25 + 1e-3 it is clear.
  EXPECT_EQ(deepest_between(make_box(Vec3(2.0, 2.0, 2.0)), Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)),
                            Vec3(1.251, 0.0, 0.0)),
            0.0);
}

TEST(Interpenetration, SphereThroughAPlateReadsItsPoleDepth) {
  // A 0.3 m icosphere (a vertex at each pole of the y axis from one subdivision on) centred at y = 0.4 on
  // a plate y in [-0.2, 0.2]: its lower pole at y = 0.1 is 0.1 m inside, the deepest of its vertices.
  EXPECT_NEAR(
      deepest_between(make_box(Vec3(2.0, 0.4, 2.0)), Vec3::Zero(), make_sphere(0.3, 2), Vec3(0.0, 0.4, 0.0)),
      0.1, 1e-9);
}

TEST(Interpenetration, ThinWallReadsAtMostHalfItsThickness) {
  // A 2 cm wall (y in [-0.01, 0.01]) and a 0.5 m cube whose lower face is at y = 0.004: 0.006 m from the
  // wall's upper face. A vertex can be at most half the thickness inside a wall: a body passed right
  // through a thin wall with no vertex inside it reads 0 (the monitor's blind spot, docs/config.md
  // "Assemblies").
  EXPECT_NEAR(deepest_between(make_box(Vec3(2.0, 0.02, 2.0)), Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)),
                              Vec3(0.0, 0.254, 0.0)),
              0.006, 1e-9);
  EXPECT_EQ(deepest_between(make_box(Vec3(2.0, 0.02, 2.0)), Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)),
                            Vec3(0.0, 0.05, 0.0)),
            0.0);
}

TEST(Interpenetration, HollowBoxCavityIsOutsideItsSolidAndItsWallIsInside) {
  // A 2 m hollow box with 5 cm walls: its cavity, |x|, |y|, |z| < 0.95, is no part of its solid. A 0.5 m cube
  // at the centre is clear; one centred at x = 0.72 reaches x = 0.97, 0.02 m into the wall (its nearest
  // face, the cavity's, at 0.95), which the non-convex path (ray parity, triangle distance) must find.
  const Model clear = build_model(pair_case(make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt),
                                            Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)), Vec3::Zero()));
  const BodySolid solid = build_body_solid(clear, clear.bodies[0]);
  ASSERT_EQ(solid.pieces.size(), 1u);
  EXPECT_FALSE(solid.pieces[0].convex);
  EXPECT_EQ(deepest_between(clear), 0.0);
  EXPECT_NEAR(deepest_between(make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt), Vec3::Zero(),
                              make_box(Vec3(0.5, 0.5, 0.5)), Vec3(0.72, 0.0, 0.0)),
              0.02, 1e-9);
}

TEST(Interpenetration, RunEndsFailedInterpenetrationNamingThePairTimeAndDepth) {
  // Two cubes started 0.1 m inside each other (the first check, at t = 0) with collisions on: the run
  // ends at once with its own status; with collisions off the overlap is recorded and the run goes on.
  CaseSpec spec = pair_case(make_box(Vec3(2.0, 2.0, 2.0)), Vec3::Zero(), make_box(Vec3(0.5, 0.5, 0.5)),
                            Vec3(1.15, 0.0, 0.0));
  spec.collision.max_interpenetration_m = 0.05;
  {
    const Model model = build_model(spec);
    State state = initial_state(model);
    Workspace workspace(model);
    const RunRecord record = run(model, state, workspace);
    EXPECT_EQ(record.status, RunStatus::failed_interpenetration);
    EXPECT_EQ(record.deepest.t_s, 0.0);
    EXPECT_NEAR(record.deepest.depth_m, 0.1, 1e-9);
    EXPECT_EQ(record.deepest.body_inside, "second");
    EXPECT_EQ(record.deepest.body_solid, "first");
    EXPECT_EQ(record.deepest.component_solid, "first");
    EXPECT_NE(record.message.find("max_interpenetration_m"), std::string::npos) << record.message;
    ASSERT_EQ(record.interpenetrations.size(), 1u);
    EXPECT_NEAR(record.counters.max_interpenetration_m, 0.1, 1e-9);
  }
  spec.collision.enabled = false;
  {
    const Model model = build_model(spec);
    State state = initial_state(model);
    Workspace workspace(model);
    const RunRecord record = run(model, state, workspace);
    EXPECT_EQ(record.status, RunStatus::completed) << record.message;
    EXPECT_GE(record.interpenetrations.size(), 2u);  // every sample while they fly together
    EXPECT_GE(record.counters.interpenetration_checks, 2u);
  }
}

}  // namespace
}  // namespace breakup::engine
