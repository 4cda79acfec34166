// Stepped collision scenarios of reference/collision.md §3: #1 bounce heights, #5 energy never increases,
// #6 no tunnelling (thin and zero-thickness plates at 1 and 7 km/s, grazing, spinning rod), #7 resting box,
// #9 time-of-impact accuracy, #13 determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/collision.hpp"
#include "engine/primitives.hpp"
#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

using engine::make_box;
using engine::make_sphere;

double lowest_z(const TriangleMesh& mesh) {
  double z = 0.0;
  for (const Vec3& v : mesh.vertices_m) z = std::min(z, v.z());
  return z;
}

// §3 #1: a ball dropped from h0 onto a static plane: apex after bounce n is e^(2n) h0.
TEST(CollisionDynamics, BounceHeightsFollowRestitutionSquared) {
  const double g = 9.81, h0 = 1.0, dt = 1e-3, radius = 0.1;
  const TriangleMesh ball = make_sphere(radius, 3);  // 1,280 triangles
  for (const double e : {0.0, 0.5, 0.9, 1.0}) {
    ContactSettings settings;
    settings.restitution = e;
    Stepper stepper(settings);
    stepper.gravity_m_s2 = Vec3(0, 0, -g);
    stepper.add(make_plate(4.0, 1), CollisionBody{});
    const double mass = 1.0;
    const double z_contact = settings.skin_m - lowest_z(ball);  // centre height when touching (separation 0)
    const Mat3 inertia = 0.4 * mass * radius * radius * Mat3::Identity();
    stepper.add(ball, dynamic_body(Vec3(0, 0, z_contact + h0), mass, inertia));
    const double v0 = std::sqrt(2 * g * h0);
    const double tolerance = 2 * v0 * dt + 1e-6 * h0;  // §3 #1 (epsilon_toi = 3/4 margin is smaller)
    std::vector<double> apexes;
    double apex = -1.0;
    double previous_vz = 0.0;
    const int bounces = e == 1.0 ? 10 : 3;
    for (int k = 0; k < 20000 && static_cast<int>(apexes.size()) < bounces; ++k) {
      stepper.step(dt);
      const CollisionBody& b = stepper.bodies[1];
      const double height = b.r_BO_O_m.z() - z_contact;
      if (b.v_BO_O_m_s.z() > 0.0) apex = std::max(apex, height);
      if (previous_vz > 0.0 && b.v_BO_O_m_s.z() <= 0.0) {
        // exact apex of the parabola through this sample
        apexes.push_back(height + b.v_BO_O_m_s.z() * b.v_BO_O_m_s.z() / (2 * g));
        apex = -1.0;
      }
      previous_vz = b.v_BO_O_m_s.z();
      if (e == 0.0 && k > 0 && stepper.impacts > 0 && k % 100 == 0) {
        // inelastic: at rest on the plane right after the impact (within the slop and one step of sag)
        EXPECT_LT(std::abs(b.v_BO_O_m_s.z()), 1e-6);
        EXPECT_NEAR(height, 0.0, settings.slop_m + g * dt * dt);
      }
    }
    if (e == 0.0) {
      EXPECT_TRUE(apexes.empty());
      continue;
    }
    ASSERT_EQ(static_cast<int>(apexes.size()), bounces);
    EXPECT_NEAR(apexes[0], e * e * h0, tolerance) << "e = " << e;
    double previous = h0;
    for (int n = 0; n < bounces; ++n) {
      const double h_n = apexes[static_cast<std::size_t>(n)];
      EXPECT_NEAR(h_n, std::pow(e, 2 * (n + 1)) * h0, tolerance) << "e = " << e << " bounce " << n + 1;
      if (e == 1.0) {
        EXPECT_LE(h_n, h0 * (1 + 1e-6)) << "energy gain at bounce " << n + 1;
        EXPECT_GE(h_n, previous * (1 - 0.01)) << "more than 1% loss at bounce " << n + 1;
      }
      previous = h_n;
    }
  }
}

// All twelve cases of collision.md §3 #5 (e in {0, 0.5, 1} x mu in {0, 0.5} x g off and on) at the
// fragments' starting draw (seed 7); ten other draws in collision_energy_sweep_test.cpp.
TEST(CollisionDynamics, EnergyNeverIncreasesForFragmentsInAClosedBox) {
  // At this draw every frictionless solve without gravity converges within the 1,000 sweeps.
  expect_closed_box_cases(7, true);
}

// Signed distance of the lowest vertex to the plane z = z_plane (plates lie in z = const).
double lowest_vertex_above(const TriangleMesh& mesh, const CollisionBody& b, double z_plane) {
  double least = std::numeric_limits<double>::infinity();
  for (const Vec3& v : world_vertices(mesh, b)) least = std::min(least, v.z() - z_plane);
  return least;
}

// §3 #6: a 1 cm fragment at 1 and 7 km/s onto a 1 mm plate and onto a single zero-thickness triangle, at
// normal and 10 deg grazing incidence, dt = 1 ms (7 m per step): it never crosses, e = 1 reflects v_n.
TEST(CollisionDynamics, FastFragmentNeverTunnelsThroughThinOrZeroThicknessPlates) {
  const Vec3 size(0.01, 0.01, 0.01);
  const TriangleMesh fragment = make_box(size);
  TriangleMesh single_triangle;
  single_triangle.vertices_m = {Vec3(-40, -40, 0), Vec3(40, -40, 0), Vec3(0, 60, 0)};
  single_triangle.triangles = {{0, 1, 2}};
  const TriangleMesh thin_plate = make_box(Vec3(60, 60, 0.001));  // top face at z = +0.5 mm
  for (const bool zero_thickness : {false, true}) {
    for (const double speed : {1000.0, 7000.0}) {
      for (const double incidence_deg : {90.0, 10.0}) {
        ContactSettings settings;
        settings.restitution = 1.0;
        Stepper stepper(settings);
        stepper.add(zero_thickness ? single_triangle : thin_plate, CollisionBody{});
        const double surface = zero_thickness ? 0.0 : 0.0005;
        const double angle = incidence_deg * M_PI / 180.0;
        // 0.3 m above the surface, aimed at x = 0
        CollisionBody b =
            dynamic_body(Vec3(-0.3 / std::tan(angle), 0, surface + 0.3), 0.0027, box_inertia(0.0027, size));
        b.v_BO_O_m_s = speed * Vec3(std::cos(angle), 0, -std::sin(angle));
        const double vn_in = b.v_BO_O_m_s.z();
        stepper.add(fragment, b);
        for (int k = 0; k < 3; ++k) {
          stepper.step(1e-3);
          ASSERT_GE(lowest_vertex_above(fragment, stepper.bodies[1], surface), -settings.slop_m)
              << "speed " << speed << " incidence " << incidence_deg << " thin " << zero_thickness;
        }
        ASSERT_EQ(stepper.impacts, 1);
        EXPECT_NEAR(stepper.bodies[1].v_BO_O_m_s.z(), -vn_in, 1e-6 * std::abs(vn_in));
      }
    }
  }
}

// §3 #6: a 1 m rod spinning at 50 rad/s about an axis parallel to a zero-thickness plate passes its centre
// 0.4 m above it: the tips (radius 0.5 m) would sweep through the plane; dt = 10 ms = 0.5 rad per step.
TEST(CollisionDynamics, SpinningRodNeverTunnelsThroughAPlate) {
  ContactSettings settings;
  settings.restitution = 1.0;
  Stepper stepper(settings);
  stepper.add(make_plate(20.0, 4), CollisionBody{});
  const Vec3 size(1.0, 0.02, 0.02);
  const TriangleMesh rod = make_box(size);
  CollisionBody b = dynamic_body(Vec3(-1.0, 0, 0.4), 1.0, box_inertia(1.0, size));
  b.v_BO_O_m_s = Vec3(5.0, 0, 0);
  b.omega_B_rad_s = Vec3(0, 50.0, 0);
  stepper.add(rod, b);
  for (int k = 0; k < 100; ++k) {
    stepper.step(1e-2);
    ASSERT_GE(lowest_vertex_above(rod, stepper.bodies[1], 0.0), -settings.slop_m) << "step " << k;
  }
  EXPECT_GE(stepper.impacts, 1);
}

// §3 #7: a box resting on a plane, e = 0, g on, 10 s at 1 ms, split impulse: settles without drift and
// without energy gain above m g s. Where it settles depends on the resting forces:
// - held (the engine's way): the first step's flight, before any contact, sinks it by g dt^2 / 2; from
//   then on the floor holds it there. So (a) ends g dt^2 / 2 = 4.9 um deep, 95 um above the z_rest - s of
//   the reference (which assumes a body that keeps sinking to the slop), (b) is pushed out to the slop, and
//   (c) stays where it was, as the reference has it, within g dt^2 / 2.
// - impulses alone: gravity sinks a resting body by g dt^2 / 2 in every flight before the push-out, so
//   (a), (b) and (c) all end at the slop; with g off (c) stays where it is.
TEST(CollisionDynamics, RestingBoxSettlesAtTheSlopWithoutDriftOrEnergyGain) {
  const double g = 9.81, dt = 1e-3, mass = 1.0;
  const Vec3 size(0.2, 0.2, 0.2);
  struct Case {
    double start_penetration_in_slops;
    bool gravity;
  };
  for (const bool held : {true, false}) {
    for (const Case c : {Case{0.0, true}, Case{2.0, true}, Case{0.1, true}, Case{0.1, false}}) {
      SCOPED_TRACE(std::string(held ? "held" : "impulses alone") + ", start " +
                   std::to_string(c.start_penetration_in_slops) + " slops" +
                   (c.gravity ? ", g on" : ", g off"));
      ContactSettings settings;
      settings.restitution = 0.0;
      engine::ContactMethod method;
      method.hold_resting_contacts = held;
      Stepper stepper(settings, method);
      stepper.gravity_m_s2 = Vec3(0, 0, c.gravity ? -g : 0.0);
      stepper.add(make_plate(4.0, 3), CollisionBody{});
      const double z_rest = 0.1 + settings.skin_m;
      const double start_depth_m = c.start_penetration_in_slops * settings.slop_m;
      const Vec3 start(0.013, -0.021, z_rest - start_depth_m);
      stepper.add(make_box(size), dynamic_body(start, mass, box_inertia(mass, size)));
      double max_ke = 0.0;
      for (int k = 1; k <= 10000; ++k) {
        stepper.step(dt);
        const CollisionBody& b = stepper.bodies[1];
        max_ke = std::max(max_ke, kinetic_energy(b));
        if (k > 500) {
          // Resting: held, nothing moves; with impulses alone each step's flight picks up g dt, which the
          // next step's resolve takes away again (the velocity here is the one after the flight).
          const Vec3 v_after_flight_m_s = held ? Vec3::Zero() : Vec3(stepper.gravity_m_s2 * dt);
          ASSERT_LT((b.v_BO_O_m_s - v_after_flight_m_s).norm(), 1e-6) << "step " << k;
          ASSERT_LT((b.omega_B_rad_s).norm(), 1e-6) << "step " << k;
        }
      }
      const CollisionBody& b = stepper.bodies[1];
      const double sag_m = c.gravity ? 0.5 * g * dt * dt : 0.0;
      const double end_depth_m = !c.gravity ? start_depth_m
                                 : held     ? std::min(start_depth_m + sag_m, settings.slop_m)
                                            : settings.slop_m;
      EXPECT_NEAR(b.r_BO_O_m.z(), z_rest - end_depth_m, 1e-5);  // [m], collision.md §3 #7
      EXPECT_LT((b.r_BO_O_m.head<2>() - start.head<2>()).norm(), 1e-6);
      EXPECT_LT(max_ke, mass * g * settings.slop_m);
    }
  }
}

// §1.6: velocity Baumgarte at the study's beta = 0.6 turns a 2 s penetration into real velocity
// beta (2s - s)/dt = 0.06 m/s, i.e. a kinetic energy above m g s: the failure split impulse avoids.
TEST(CollisionDynamics, VelocityBaumgarteAtBetaPointSixPopsAPenetratingBox) {
  ContactSettings settings;
  settings.restitution = 0.0;
  settings.stabilisation = ContactSettings::Stabilisation::baumgarte;
  settings.baumgarte_beta = 0.6;
  Stepper stepper(settings);
  const double g = 9.81, dt = 1e-3, mass = 1.0;
  stepper.gravity_m_s2 = Vec3(0, 0, -g);
  stepper.add(make_plate(4.0, 3), CollisionBody{});
  const Vec3 size(0.2, 0.2, 0.2);
  stepper.add(make_box(size), dynamic_body(Vec3(0, 0, 0.1 + settings.skin_m - 2 * settings.slop_m), mass,
                                           box_inertia(mass, size)));
  double max_ke = 0.0;
  for (int k = 0; k < 100; ++k) {
    stepper.step(dt);
    max_ke = std::max(max_ke, kinetic_energy(stepper.bodies[1]));
  }
  EXPECT_GT(max_ke, mass * g * settings.slop_m);
}

// §3 #9: two boxes closing at v from face gap d: the impact is reported when the separation enters
// [margin/2, 3 margin/4], i.e. at t = (d - skin - margin/2)/v within epsilon_toi = margin/(4 v).
TEST(CollisionDynamics, TimeOfImpactAccuracy) {
  const Vec3 size(0.2, 0.2, 0.2);
  for (const double v : {0.1, 10.0, 7000.0}) {
    for (const double gap : {0.05, 0.5}) {
      ContactSettings settings;
      engine::CollisionWorld world(settings);
      world.add_body(make_box(size));
      world.add_body(make_box(size));
      std::vector<CollisionBody> bodies(2);
      bodies[0] = dynamic_body(Vec3(0, 0, 0), 1.0, box_inertia(1.0, size));
      bodies[1] = dynamic_body(Vec3(0.2 + gap, 0.03, 0), 1.0, box_inertia(1.0, size));
      bodies[0].v_BO_O_m_s = Vec3(0.5 * v, 0, 0);
      bodies[1].v_BO_O_m_s = Vec3(-0.5 * v, 0, 0);
      const double expected = (gap - settings.skin_m - 0.5 * settings.margin_m) / v;
      const auto toi = world.time_of_impact(bodies, 2 * gap / v);
      ASSERT_EQ(toi.body_a, 0);
      ASSERT_EQ(toi.body_b, 1);
      EXPECT_NEAR(toi.time_s, expected, 0.25 * settings.margin_m / v) << "v " << v << " gap " << gap;
      EXPECT_LE(toi.time_s, expected + 1e-12 * expected);  // conservative: never after the target
      EXPECT_GE(toi.separation_m, 0.5 * settings.margin_m - 1e-12);
      EXPECT_LE(toi.separation_m, 0.75 * settings.margin_m);
    }
  }
  // A rotation-driven impact: a rod of half-length 0.5 spinning at omega about y, centre 0.4 above a plate;
  // its tip reaches the plane at angle asin(0.4/0.5) from the horizontal: t* = that angle / omega.
  ContactSettings settings;
  engine::CollisionWorld world(settings);
  world.add_body(make_plate(4.0, 2));
  const Vec3 rod(1.0, 0.02, 0.02);
  world.add_body(make_box(rod));
  std::vector<CollisionBody> bodies(2);
  bodies[1] = dynamic_body(Vec3(0, 0, 0.4), 1.0, box_inertia(1.0, rod));
  const double omega = 50.0;
  bodies[1].omega_B_rad_s = Vec3(0, omega, 0);  // +y turns the +x tip towards -z
  const auto toi = world.time_of_impact(bodies, 0.1);
  // lowest point of the rod's end face: corner at (0.5, ., -0.01) in body axes
  const double reach = std::hypot(0.5, 0.01);
  const double corner_angle = std::atan2(0.01, 0.5);
  const double drop = 0.4 - settings.skin_m;  // the corner is this far below the centre at contact
  const double t_contact = (std::asin(drop / reach) - corner_angle) / omega;
  // Stopped at a separation in [m/2, 3m/4]: earlier than t_contact by that over the corner's normal speed,
  // omega times its horizontal lever sqrt(reach^2 - drop^2) (the angle changes by 1e-3 rad meanwhile).
  const double normal_speed = omega * std::sqrt(reach * reach - drop * drop);
  EXPECT_LE(toi.time_s, t_contact);
  EXPECT_GE(toi.separation_m, 0.5 * settings.margin_m - 1e-12);
  EXPECT_LE(toi.separation_m, 0.75 * settings.margin_m);
  EXPECT_NEAR(toi.time_s, t_contact - 0.625 * settings.margin_m / normal_speed,
              (0.125 + 0.01) * settings.margin_m / normal_speed);
}

// §3 #13: the same inputs give a bitwise-identical state (hash of poses and velocities).
TEST(CollisionDynamics, DeterministicStateHash) {
  const auto run = [] {
    ContactSettings settings;
    settings.restitution = 0.7;
    settings.friction = 0.3;
    Stepper stepper(settings);
    stepper.gravity_m_s2 = Vec3(0, 0, -9.81);
    stepper.add(make_bay(1.0, 2), CollisionBody{});
    for (int k = 0; k < 6; ++k) {
      CollisionBody b =
          dynamic_body(Vec3(-0.3 + 0.12 * k, 0.05 * k, 0.1), 0.4, box_inertia(0.4, Vec3(0.05, 0.05, 0.05)));
      b.v_BO_O_m_s = Vec3(std::sin(k), std::cos(3.0 * k), 0.5);
      b.omega_B_rad_s = Vec3(k, -1.0, 2.0);
      stepper.add(make_box(Vec3(0.05, 0.05, 0.05)), b);
    }
    for (int s = 0; s < 1000; ++s) stepper.step(1e-3);
    EXPECT_GT(stepper.impacts, 0);
    return state_hash(stepper.bodies);
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace breakup::test
