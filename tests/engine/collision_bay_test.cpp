// reference/collision.md §3 #8 "cargo bay": a fragment bouncing inside a closed box of zero-thickness,
// inward-facing walls for 10^5 steps, e = 1, zero g: it never escapes and keeps its kinetic energy; a
// variant with the bay kinematic and tumbling at 0.5 rad/s; an axis-aligned box with analytic bounce counts.
// Coarse meshes (a 128-triangle capsule, 12-triangle walls) keep the 10^5 steps within the Debug budget.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/collision.hpp"
#include "engine/primitives.hpp"
#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

constexpr double kBaySide = 1.0;

/// Largest coordinate of any vertex of `mesh` in the bay's frame, per axis (|x|, |y|, |z|).
double largest_bay_coordinate(const TriangleMesh& mesh, const CollisionBody& body, const CollisionBody& bay) {
  const Mat3 to_bay = bay.q_OB.toRotationMatrix().transpose();
  double largest = 0.0;
  for (const Vec3& v : world_vertices(mesh, body)) {
    largest = std::max(largest, (to_bay * (v - bay.r_BO_O_m)).cwiseAbs().maxCoeff());
  }
  return largest;
}

void run_capsule_in_bay(const Vec3& bay_omega_rad_s, bool check_energy) {
  ContactSettings settings;
  settings.restitution = 1.0;  // default PGS cap (50 sweeps)
  Stepper stepper(settings);
  CollisionBody bay;
  bay.omega_B_rad_s = bay_omega_rad_s;  // kinematic: infinite mass, moves at constant rate
  stepper.add(make_bay(kBaySide, 1), bay);
  const TriangleMesh capsule = make_capsule(0.05, 0.2, 8, 8);
  const double mass = 4.0;
  const Mat3 inertia = Vec3(0.018, 0.018, 0.005).asDiagonal();
  CollisionBody c = dynamic_body(Vec3(0.1, -0.05, 0.02), mass, inertia);
  c.v_BO_O_m_s = Vec3(61.0, -37.0, 23.0);  // |v| = 75 m/s
  c.omega_B_rad_s = Vec3(3.0, -7.0, 11.0);
  stepper.add(capsule, c);
  const double ke0 = kinetic_energy(stepper.bodies[1]);
  int impacts_checked = 0;
  if (check_energy) {
    stepper.on_resolve = [&](const std::vector<CollisionBody>& before,
                             const std::vector<CollisionBody>& after) {
      // §3 #8: with e = 1 and mu = 0 each bounce keeps KE to 1e-6 relative (static walls do no work).
      EXPECT_NEAR(kinetic_energy(after[1]), kinetic_energy(before[1]), 1e-6 * kinetic_energy(before[1]));
      ++impacts_checked;
    };
  }
  const double dt = 1e-4;
  for (int k = 0; k < 100000; ++k) {
    stepper.step(dt);
    // Containment exact to the slop: every vertex inside the bay, in the bay's frame.
    ASSERT_LE(largest_bay_coordinate(capsule, stepper.bodies[1], stepper.bodies[0]),
              0.5 * kBaySide + settings.slop_m)
        << "step " << k;
  }
  EXPECT_GT(stepper.impacts, 1000);  // 75 m/s over 10 s in a 1 m box: thousands of wall hits
  EXPECT_FALSE(stepper.overflow);
  if (check_energy) {
    EXPECT_GT(impacts_checked, 1000);
    EXPECT_NEAR(kinetic_energy(stepper.bodies[1]), ke0, 1e-6 * ke0 * impacts_checked);
  }
}

TEST(CollisionBay, CapsuleNeverEscapesAClosedBayOverOneHundredThousandSteps) {
  run_capsule_in_bay(Vec3::Zero(), false);
}

// About one bounce in 1,500 meets ghost contacts of the wall's internal diagonal edge (5 points within
// 0.5 mm, normals up to 37 deg apart) that PGS would need 3,000 sweeps for; collision.cpp drops them.
TEST(CollisionBay, CapsuleKeepsItsEnergyOverOneHundredThousandSteps) {
  run_capsule_in_bay(Vec3::Zero(), true);
}

TEST(CollisionBay, CapsuleNeverEscapesATumblingKinematicBay) {
  run_capsule_in_bay(Vec3(0.0, 0.5, 0.0), false);
}

// An axis-aligned cube translating without rotation between the walls: its faces hit the walls every
// (L - s)/|v_axis| (s = side + 2 skin + the stopping band, see below), so the wall hits per axis are
// countable in closed form.
TEST(CollisionBay, AxisAlignedBoxBounceCountIsAnalytic) {
  ContactSettings settings;
  settings.restitution = 1.0;
  Stepper stepper(settings);
  stepper.add(make_bay(kBaySide, 1), CollisionBody{});
  const double side = 0.1;
  CollisionBody c = dynamic_body(Vec3::Zero(), 1.0, box_inertia(1.0, Vec3::Constant(side)));
  const Vec3 v(7.0, 3.0, 1.3);
  c.v_BO_O_m_s = v;
  stepper.add(engine::make_box(Vec3::Constant(side)), c);
  Vec3 previous_v = v;
  int hits[3] = {0, 0, 0};
  const double dt = 1e-4, duration = 2.0;
  for (int k = 0; k < static_cast<int>(std::lround(duration / dt)); ++k) {
    stepper.step(dt);
    for (int axis = 0; axis < 3; ++axis) {
      if (stepper.bodies[1].v_BO_O_m_s[axis] * previous_v[axis] < 0.0) ++hits[axis];
    }
    previous_v = stepper.bodies[1].v_BO_O_m_s;
  }
  for (int axis = 0; axis < 3; ++axis) {
    // The face stops at separation in [m/2, 3m/4] (ToI band), so the centre travels between walls
    // L - side - 2 skin - 2 x (that separation): first hit after half of it, then one per full length.
    const double lo = kBaySide - side - 2 * settings.skin_m - 1.5 * settings.margin_m;
    const double hi = kBaySide - side - 2 * settings.skin_m - 1.0 * settings.margin_m;
    const double travel = std::abs(v[axis]) * duration;
    const int most = static_cast<int>(std::floor((travel - 0.5 * lo) / lo)) + 1;
    const int least = static_cast<int>(std::floor((travel - 0.5 * hi) / hi)) + 1;
    EXPECT_GE(hits[axis], least) << "axis " << axis;
    EXPECT_LE(hits[axis], most) << "axis " << axis;
  }
  EXPECT_NEAR(stepper.bodies[1].v_BO_O_m_s.cwiseAbs().x(), v.x(), 1e-9 * v.norm());
  // Four corner contacts per wall hit: PGS stops at a relative impulse change of 1e-10, which leaves a
  // spin of order 1e-10 x 2 m |v| x (r / I) ~ 4e-8 rad/s per hit at most; ~60 hits here.
  EXPECT_LT(stepper.bodies[1].omega_B_rad_s.norm(), 60 * 4e-8);
}

}  // namespace
}  // namespace breakup::test
