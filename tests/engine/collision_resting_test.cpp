// CollisionWorld::resting_forces: the contact forces that hold touching bodies over a step, against
// statics (a body at rest carries its own weight; a stack passes the weight down; an incline with Coulomb
// friction) and against the velocity terms of Baraff's resting-contact problem (a pair spinning apart, a
// body carried round by a spinning host, a body sliding on a tilting plate).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "engine/collision.hpp"
#include "engine/primitives.hpp"
#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

using engine::BodyAcceleration;
using engine::BodyWrench;
using engine::CollisionWorld;
using engine::make_box;
using engine::RestingReport;

struct Held {
  std::vector<BodyWrench> wrenches;
  RestingReport report;
};

/// [m] Surface distance of the touching bodies below: 10 um inside the skin (separation -1e-5 m), as a
/// resolve leaves a resting contact, so that rounding cannot put them just outside.
double touching_distance_m(const CollisionWorld& world) {
  return world.settings().skin_m - 1e-5;
}

/// A 0.2 m box of `mass_kg` touching (or `lift_m` above that) a static 4 m plate at z = 0.
struct BoxOnPlate {
  CollisionWorld world;
  std::vector<CollisionBody> bodies;
  BoxOnPlate(const ContactSettings& settings, double mass_kg, double lift_m = 0.0) : world(settings) {
    const Vec3 size(0.2, 0.2, 0.2);
    world.add_body(make_plate(4.0, 4));
    world.add_body(make_box(size));
    bodies = {CollisionBody{}, dynamic_body(Vec3(0, 0, 0.1 + touching_distance_m(world) + lift_m), mass_kg,
                                            box_inertia(mass_kg, size))};
  }
};

/// The contacts of `bodies` (at rest unless their velocities say otherwise), then their resting forces for
/// a step of `dt_s` under `accelerations`.
Held hold(CollisionWorld& world, const std::vector<CollisionBody>& bodies,
          const std::vector<BodyAcceleration>& accelerations, double dt_s = 1e-2) {
  std::vector<Contact> contacts;
  contacts.reserve(world.settings().max_contacts);
  world.find_contacts(bodies, contacts);
  EXPECT_FALSE(contacts.empty());
  Held held;
  held.wrenches.resize(bodies.size());
  held.report = world.resting_forces(bodies, contacts, accelerations, dt_s, held.wrenches);
  return held;
}

TEST(CollisionResting, BoxOnAFloorCarriesItsWeightWithNoMoment) {
  // Statics: the floor pushes up m g at the centre of pressure under the centre of mass, so no moment.
  // A 2 kg, 0.2 m box touching a static plate, gravity 9.81 m/s^2 down.
  const double g = 9.81, mass = 2.0;
  BoxOnPlate scene(ContactSettings{}, mass);
  const Held held = hold(scene.world, scene.bodies, {BodyAcceleration{}, {Vec3(0, 0, -g), Vec3::Zero()}});
  EXPECT_TRUE(held.report.converged);
  EXPECT_EQ(held.report.contacts, 4u);  // the face's manifold
  EXPECT_NEAR((held.wrenches[1].force_O_N - Vec3(0, 0, mass * g)).norm(), 0.0, 1e-9 * mass * g);
  EXPECT_LT(held.wrenches[1].moment_O_Nm.norm(), 1e-9 * mass * g * 0.1);
  EXPECT_EQ(held.wrenches[0].force_O_N, Vec3::Zero());  // static body: nothing to hold
}

TEST(CollisionResting, StackPassesTheWeightDownAndEachBodyIsHeldAgainstItsOwn) {
  // Two boxes on a floor: the lower one gets (m1 + m2) g from the floor and m2 g down from the upper one, so
  // each body's net held force is its own weight, up (statics).
  // PGS converges slowly on a stack (the iteration cap of 50 leaves 2e-7 here): the cap is raised so the
  // answer of the LCP itself is checked, to 1e-8 (PGS stops when a sweep changes the impulses by 1e-10 of
  // the largest; with a contraction near 1 per sweep that leaves ~1e-9).
  const double g = 9.81, lower_kg = 1.0, upper_kg = 3.0;
  ContactSettings settings;
  settings.max_iterations = 1000;
  CollisionWorld world{settings};
  const double gap = touching_distance_m(world);
  const Vec3 size(0.2, 0.2, 0.2);
  world.add_body(make_plate(4.0, 4));
  world.add_body(make_box(size));
  world.add_body(make_box(size));
  const std::vector<CollisionBody> bodies{
      CollisionBody{}, dynamic_body(Vec3(0, 0, 0.1 + gap), lower_kg, box_inertia(lower_kg, size)),
      dynamic_body(Vec3(0, 0, 0.3 + 2 * gap), upper_kg, box_inertia(upper_kg, size))};
  const BodyAcceleration falling{Vec3(0, 0, -g), Vec3::Zero()};
  const Held held = hold(world, bodies, {BodyAcceleration{}, falling, falling});
  EXPECT_TRUE(held.report.converged);
  EXPECT_NEAR((held.wrenches[1].force_O_N - Vec3(0, 0, lower_kg * g)).norm(), 0.0, 1e-8 * upper_kg * g);
  EXPECT_NEAR((held.wrenches[2].force_O_N - Vec3(0, 0, upper_kg * g)).norm(), 0.0, 1e-8 * upper_kg * g);
}

TEST(CollisionResting, InclineHoldsWithinTheFrictionConeAndLetsSlipBeyondIt) {
  // A box on a 20 deg incline (gravity tilted in the plate's frame). mu = 0.5 >= tan 20 deg = 0.364: the
  // contact holds the whole weight (normal m g cos, friction m g sin). mu = 0.2: the normal force is m g cos
  // and friction mu m g cos up the slope, leaving g (sin - mu cos) down it (reference/collision.md §3 #11).
  const double g = 9.81, theta = 20.0 * std::numbers::pi / 180.0, mass = 1.0;
  const Vec3 gravity = g * Vec3(std::sin(theta), 0, -std::cos(theta));
  for (const double mu : {0.5, 0.2}) {
    ContactSettings settings;
    settings.friction = mu;
    settings.max_iterations = 1000;  // the LCP's answer to 1e-8 (as in the stack), not the 50-sweep cap's
    BoxOnPlate scene(settings, mass);
    const Held held = hold(scene.world, scene.bodies, {BodyAcceleration{}, {gravity, Vec3::Zero()}});
    const Vec3 net_m_s2 = gravity + held.wrenches[1].force_O_N / mass;
    EXPECT_NEAR(held.wrenches[1].force_O_N.z(), mass * g * std::cos(theta), 1e-8 * mass * g) << "mu " << mu;
    const double expected_m_s2 = mu >= std::tan(theta) ? 0.0 : g * (std::sin(theta) - mu * std::cos(theta));
    // Sliding, the four contacts' friction discs settle more slowly across the slope: 1.4e-8 g measured.
    EXPECT_NEAR(net_m_s2.x(), expected_m_s2, 1e-7 * g) << "mu " << mu;
    EXPECT_NEAR(net_m_s2.y(), 0.0, 1e-7 * g) << "mu " << mu;
    EXPECT_NEAR(net_m_s2.z(), 0.0, 1e-8 * g) << "mu " << mu;
  }
}

TEST(CollisionResting, PairSpinningApartNeedsForceOnlyBeyondItsCentripetalTerm) {
  // Two 1 m cubes face to face (normal +x at the origin), co-rotating at w about z: the contact points
  // move alike, but the face of b accelerates away from a's by w^2 d, d = 1 m + gap the distance of the
  // centres (the velocity terms, Baraff 1994: the centripetal accelerations of the contact point as a
  // point of each body, w^2 d / 2 each). A push of b towards a by p w^2:
  // - p = 0.5: the faces still part, no force;
  // - p = 2: the force makes the relative normal acceleration 0, F (1/m_a + 1/m_b) = (p - d) w^2, along
  //   the line of centres (no moment).
  const double w = 0.8, mass = 5.0;
  CollisionWorld world{ContactSettings{}};
  const double gap = touching_distance_m(world);
  const Vec3 size(1.0, 1.0, 1.0);
  world.add_body(make_box(size));
  world.add_body(make_box(size));
  const auto spinning = [&](double x) {
    CollisionBody body = dynamic_body(Vec3(x, 0, 0), mass, box_inertia(mass, size));
    body.omega_B_rad_s = Vec3(0, 0, w);
    body.v_BO_O_m_s = Vec3(0, 0, w).cross(body.r_BO_O_m);
    return body;
  };
  const std::vector<CollisionBody> bodies{spinning(-0.5 - 0.5 * gap), spinning(0.5 + 0.5 * gap)};
  for (const double push : {0.5, 2.0}) {
    const Held held = hold(world, bodies, {BodyAcceleration{}, {Vec3(-push * w * w, 0, 0), Vec3::Zero()}});
    const double expected_N = std::max(0.0, (push - (1.0 + gap)) * w * w) / (2.0 / mass);
    EXPECT_NEAR(held.wrenches[1].force_O_N.x(), expected_N, 1e-9 * mass * w * w) << "push " << push;
    EXPECT_NEAR(held.wrenches[0].force_O_N.x(), -expected_N, 1e-9 * mass * w * w) << "push " << push;
    EXPECT_LT(held.wrenches[1].moment_O_Nm.norm(), 1e-9 * mass * w * w) << "push " << push;
  }
}

TEST(CollisionResting, BodyCarriedRoundBySpinningHostGetsItsCentripetalForce) {
  // A 0.2 m cube rides on the inner +x wall of a 2 m bay spinning at w about z through its centre (both
  // rigidly co-rotating, no other load). Its contact points move alike, but the wall's accelerate towards
  // the axis by w^2 (R_b + 0.1) against the cube's w^2 R_b + w^2 0.1 about its own centre: c = -w^2 R_b,
  // and the wall must push the cube inwards with m w^2 R_b, R_b the distance of its centre from the axis.
  const double w = 1.5, mass = 2.0;
  CollisionWorld world{ContactSettings{}};
  const Vec3 size(0.2, 0.2, 0.2);
  world.add_body(make_bay(2.0, 4));
  world.add_body(make_box(size));
  CollisionBody bay;
  bay.omega_B_rad_s = Vec3(0, 0, w);
  const double radius_m = 1.0 - 0.1 - touching_distance_m(world);
  CollisionBody cube = dynamic_body(Vec3(radius_m, 0, 0), mass, box_inertia(mass, size));
  cube.omega_B_rad_s = Vec3(0, 0, w);
  cube.v_BO_O_m_s = Vec3(0, 0, w).cross(cube.r_BO_O_m);
  const Held held = hold(world, {bay, cube}, {BodyAcceleration{}, BodyAcceleration{}});
  EXPECT_GT(held.report.contacts, 0u);
  EXPECT_NEAR(held.wrenches[1].force_O_N.x(), -mass * w * w * radius_m, 1e-9 * mass * w * w);
  EXPECT_NEAR(held.wrenches[1].force_O_N.tail<2>().norm(), 0.0, 1e-9 * mass * w * w);
  EXPECT_LT(held.wrenches[1].moment_O_Nm.norm(), 1e-9 * mass * w * w);
  EXPECT_EQ(held.wrenches[1].turn_rate_O_rad_s, Vec3(0, 0, w));  // turns with the bay
}

TEST(CollisionResting, BodySlidingOnATiltingPlateIsHeldLessWhereTheTurningNormalPartsIt) {
  // A square pyramid stands on its apex on a plate that tilts about the x axis through the apex at w
  // (kinematic: no mass), and slides along y at u. With the normal n(t) = z - w t y and p_b - p_a = u t y,
  // the separation d = n.(p_b - p_a) = -w u t^2 has d'' = 2 (w x n).v_rel = -2 w u: the normal's turning
  // enters twice (Baraff's d'' = n''.(p_b - p_a) + 2 n'.(v_b - v_a) + n.(a_b - a_a), the first term 0 at
  // contact). Pushed onto the plate at p, the pyramid then needs m max(0, p + 2 w u) to stay on it: less
  // for u < 0 (the tilt parts it), more for u > 0 (the plate tilts into it). A slipping contact is held
  // only to the lower of that and m p: the held force, fixed on the apex, would do work -F n'.v_rel dt^2 / 2
  // > 0 on the pressing side (resting_forces), so what the tilt presses is left to the impulses. The apex
  // lies within the skin of the axis, so the plate's centripetal terms shift c by at most 3 w^2 skin.
  const double w = 0.5, mass = 3.0;
  CollisionWorld world{ContactSettings{}};
  world.add_body(make_plate(4.0, 4));
  engine::TriangleMesh pyramid = engine::make_frustum(0.0, 0.2, 0.3, 4);  // apex at x = 0, axis +x
  engine::transform_mesh(pyramid, Eigen::AngleAxisd(-std::numbers::pi / 2, Vec3::UnitY()).toRotationMatrix(),
                         Vec3::Zero());  // axis +z, apex at the origin
  const Vec3 centroid_m = engine::compute_mass_properties(pyramid).centroid_m;
  engine::transform_mesh(pyramid, Mat3::Identity(), -centroid_m);
  world.add_body(pyramid);
  CollisionBody plate;
  plate.omega_B_rad_s = Vec3(w, 0, 0);
  const double tolerance_m_s2 = 3.0 * w * w * world.settings().skin_m;
  for (const double u : {-1.0, 1.0}) {
    for (const double push : {0.5, 2.0, 3.0}) {
      CollisionBody body = dynamic_body(centroid_m + Vec3(0, 0, touching_distance_m(world)), mass,
                                        box_inertia(mass, Vec3(0.2, 0.2, 0.3)));
      body.v_BO_O_m_s = Vec3(0, u, 0);
      const Held held = hold(world, {plate, body}, {BodyAcceleration{}, {Vec3(0, 0, -push), Vec3::Zero()}});
      ASSERT_EQ(held.report.contacts, 1u) << "u " << u << " push " << push;
      const double expected_m_s2 = std::max(0.0, push + std::min(0.0, 2.0 * w * u));
      EXPECT_NEAR(held.wrenches[1].force_O_N.z() / mass, expected_m_s2, tolerance_m_s2)
          << "u " << u << " push " << push;
      EXPECT_NEAR(held.wrenches[1].force_O_N.head<2>().norm(), 0.0, 1e-12 * mass) << "u " << u;
      // Both turn with the plate, the larger body.
      EXPECT_EQ(held.wrenches[1].turn_rate_O_rad_s, Vec3(w, 0, 0));
    }
  }
}

TEST(CollisionResting, OpeningAndDistantContactsAreNotHeld) {
  // Resting means touching (separation <= 0) and not opening past the slop within the step: a box lifting
  // off at 1 m/s, or hovering 0.05 mm above the skin (a contact within the 1 mm margin), gets no force: a
  // force on bodies that do not touch would push them apart.
  const double g = 9.81, mass = 2.0, dt = 1e-2;
  // Lifts above touching (10 um inside the skin): 0, and 60 um, i.e. 50 um above the skin.
  for (const auto& [lift_m, speed_m_s] : {std::pair{0.0, 1.0}, std::pair{6e-5, 0.0}}) {
    BoxOnPlate scene(ContactSettings{}, mass, lift_m);
    scene.bodies[1].v_BO_O_m_s = Vec3(0, 0, speed_m_s);
    const Held held =
        hold(scene.world, scene.bodies, {BodyAcceleration{}, {Vec3(0, 0, -g), Vec3::Zero()}}, dt);
    EXPECT_EQ(held.report.contacts, 0u);
    EXPECT_EQ(held.wrenches[1].force_O_N, Vec3::Zero());
  }
}

}  // namespace
}  // namespace breakup::test
