// Time of impact by conservative advancement (engine/collision.cpp): never past an impact (a brute-force
// oracle sampling the exact triangle distance along the motion), and not stopped by a spin that moves
// the surface along a wall rather than into it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "collision_harness.hpp"
#include "engine/collision_geometry.hpp"

namespace breakup::test {
namespace {

using engine::advance_pose;
using engine::CollisionWorld;
using engine::Contact;
using engine::ToiResult;

/// [m] smallest distance between any triangle of mesh a and any triangle of mesh b at the bodies' poses.
double brute_force_distance(const TriangleMesh& mesh_a, const CollisionBody& a, const TriangleMesh& mesh_b,
                            const CollisionBody& b) {
  const std::vector<Vec3> va = world_vertices(mesh_a, a);
  const std::vector<Vec3> vb = world_vertices(mesh_b, b);
  double least = std::numeric_limits<double>::infinity();
  for (const auto& ta : mesh_a.triangles) {
    const engine::collision_detail::Triangle pa{va[ta[0]], va[ta[1]], va[ta[2]]};
    for (const auto& tb : mesh_b.triangles) {
      const engine::collision_detail::Triangle pb{vb[tb[0]], vb[tb[1]], vb[tb[2]]};
      least = std::min(least, engine::collision_detail::triangle_distance(pa, pb).distance_m);
    }
  }
  return least;
}

/// A collision world holding meshes a and b as bodies 0 and 1.
CollisionWorld world_of(const TriangleMesh& mesh_a, const TriangleMesh& mesh_b,
                        const ContactSettings& settings) {
  CollisionWorld world(settings);
  world.add_body(mesh_a);
  world.add_body(mesh_b);
  return world;
}

/// Seeded draws for the oracle tests: numbers uniform in [-1, 1), and vectors of a given length along the
/// direction of a point uniform in the cube [-1, 1)^3 (not uniform on the sphere; any spread serves here).
struct RandomVectors {
  std::mt19937_64 random;
  std::uniform_real_distribution<double> unit{-1.0, 1.0};
  explicit RandomVectors(std::uint64_t seed) : random(seed) {}
  double operator()() { return unit(random); }  ///< uniform in [-1, 1)
  Vec3 vector(double length) {
    const Vec3 v(unit(random), unit(random), unit(random));
    return length * v.normalized();
  }
};

/// Whether the exact distance between the two meshes stays at or above `guaranteed_m` at `samples` + 1 times
/// in [0, toi_s] as both bodies move by advance_pose.
::testing::AssertionResult stays_apart(const TriangleMesh& mesh_a, const TriangleMesh& mesh_b,
                                       const std::vector<CollisionBody>& bodies, double toi_s, int samples,
                                       double guaranteed_m) {
  for (int k = 0; k <= samples; ++k) {
    const double t_s = toi_s * k / samples;
    std::vector<CollisionBody> moved = bodies;
    for (CollisionBody& body : moved) advance_pose(body, t_s);
    const double distance_m = brute_force_distance(mesh_a, moved[0], mesh_b, moved[1]);
    if (distance_m < guaranteed_m - 1e-12)
      return ::testing::AssertionFailure()
             << "distance " << distance_m << " m at " << t_s << " s of " << toi_s << " s";
  }
  return ::testing::AssertionSuccess();
}

// Conservative advancement guarantees that a pair farther apart than skin + margin at the start stays
// farther apart than skin + margin/2 until the returned time (engine/collision.hpp time_of_impact). Oracle:
// the exact distance, by brute force over all triangle pairs, at 100 times along the same motion
// (advance_pose), for 40 random configurations of a fast-spinning capsule near a plate: spins up to
// 40 rad/s (2,300 deg/s, twice the REBR's peak in the ATV-3 case) about random axes, speeds up to 5 m/s.
TEST(CollisionToi, NeverPassesTheFirstContactOfASpinningCapsule) {
  const TriangleMesh capsule = make_capsule(0.15, 0.1, 12, 6);
  const TriangleMesh plate = make_plate(1.0, 2);
  ContactSettings settings;
  const double guaranteed_m = settings.skin_m + 0.5 * settings.margin_m;
  RandomVectors unit(20261214);
  int impacts = 0;
  for (int trial = 0; trial < 40; ++trial) {
    CollisionWorld world = world_of(plate, capsule, settings);
    std::vector<CollisionBody> bodies(2);
    bodies[0].inverse_mass_1_kg = 0.0;  // the plate is static
    bodies[1] = dynamic_body(Vec3(0.1 * unit(), 0.1 * unit(), 0.2 + 0.05 * unit()), 4.0,
                             box_inertia(4.0, Vec3(0.3, 0.3, 0.4)));
    bodies[1].q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI * unit(), unit.vector(1.0)));
    bodies[1].v_BO_O_m_s = unit.vector(5.0 * std::abs(unit()));
    bodies[1].v_BO_O_m_s.z() = -std::abs(bodies[1].v_BO_O_m_s.z());  // towards the plate
    bodies[1].omega_B_rad_s = unit.vector(40.0 * std::abs(unit()));
    const double start_m = brute_force_distance(plate, bodies[0], capsule, bodies[1]);
    if (start_m <= settings.skin_m + settings.margin_m) continue;  // starts touching: another guarantee
    const ToiResult toi = world.time_of_impact(bodies, 0.1);
    if (toi.time_s < 0.1) ++impacts;
    ASSERT_TRUE(stays_apart(plate, capsule, bodies, toi.time_s, 100, guaranteed_m)) << "trial " << trial;
  }
  EXPECT_GT(impacts, 10);  // the oracle really saw impacts, not only misses
}

// The same guarantee for a capsule carried inside a tumbling closed box (1 m, zero-thickness walls), the case
// the rotating-frame bound serves: box rates up to 5 rad/s about random axes, the capsule moving with the
// box's rotation (v = omega x r) plus up to 3 m/s and spinning at up to 40 rad/s. Both body orders, so that
// each is once the frame body A of engine/collision.cpp's RelativeMotion.
TEST(CollisionToi, NeverPassesTheFirstContactOfACapsuleInATumblingBox) {
  const TriangleMesh capsule = make_capsule(0.1, 0.1, 8, 4);
  const TriangleMesh box = make_bay(1.0, 2);
  ContactSettings settings;
  const double guaranteed_m = settings.skin_m + 0.5 * settings.margin_m;
  RandomVectors unit(1214);
  int impacts = 0;
  int cleared_by_sphere = 0;
  std::size_t retested = 0;
  std::size_t rewalked = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const bool box_first = trial % 2 == 0;
    const TriangleMesh& first = box_first ? box : capsule;
    const TriangleMesh& second = box_first ? capsule : box;
    CollisionWorld world = world_of(first, second, settings);
    CollisionBody host = dynamic_body(Vec3(0.3, -0.2, 0.1), 500.0, box_inertia(500.0, Vec3(1.0, 1.0, 1.0)));
    host.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI * unit(), unit.vector(1.0)));
    host.v_BO_O_m_s = unit.vector(2.0);
    host.omega_B_rad_s = unit.vector(5.0 * std::abs(unit()));
    const Vec3 offset_O = host.q_OB * Vec3(0.25 * unit(), 0.25 * unit(), 0.25 * unit());
    CollisionBody rebr = dynamic_body(host.r_BO_O_m + offset_O, 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
    rebr.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI * unit(), unit.vector(1.0)));
    rebr.v_BO_O_m_s = host.v_BO_O_m_s + (host.q_OB * host.omega_B_rad_s).cross(offset_O) +
                      unit.vector(3.0 * std::abs(unit()));
    rebr.omega_B_rad_s = unit.vector(40.0 * std::abs(unit()));
    std::vector<CollisionBody> bodies =
        box_first ? std::vector<CollisionBody>{host, rebr} : std::vector<CollisionBody>{rebr, host};
    if (brute_force_distance(first, bodies[0], second, bodies[1]) <= settings.skin_m + settings.margin_m)
      continue;
    const ToiResult toi = world.time_of_impact(bodies, 0.2);
    if (toi.time_s < 0.2) ++impacts;
    cleared_by_sphere += toi.sphere_cleared;
    retested += toi.pairs_retested;
    rewalked += toi.node_pairs_rewalked;
    ASSERT_TRUE(stays_apart(first, second, bodies, toi.time_s, 60, guaranteed_m)) << "trial " << trial;
    // Also over a horizon short enough for the capsule's bounding sphere alone to keep it off the walls
    // in some trials (the body-level advance, engine/collision.cpp).
    const ToiResult short_toi = world.time_of_impact(bodies, 0.01);
    cleared_by_sphere += short_toi.sphere_cleared;
    ASSERT_TRUE(stays_apart(first, second, bodies, short_toi.time_s, 20, guaranteed_m)) << "trial " << trial;
  }
  EXPECT_GT(impacts, 10);
  EXPECT_GT(cleared_by_sphere, 10);  // the body-level path ran (33 of the calls)
  // The later advancement iterations ran on what the first left open: the triangle pairs not yet clear to
  // the horizon and the node pairs pruned only for the advance found so far (engine/collision.cpp).
  ::testing::Test::RecordProperty("pairs_retested", static_cast<int>(retested));
  ::testing::Test::RecordProperty("node_pairs_rewalked", static_cast<int>(rewalked));
  EXPECT_GT(retested, 0u);
  EXPECT_GT(rewalked, 0u);
}

/// [m] b's centre of mass in a's body axes once both have moved by advance_pose for t_s.
Vec3 centre_in_frame_of(const CollisionBody& a0, const CollisionBody& b0, double t_s) {
  CollisionBody a = a0;
  CollisionBody b = b0;
  advance_pose(a, t_s);
  advance_pose(b, t_s);
  return a.q_OB.conjugate() * (b.r_BO_O_m - a.r_BO_O_m);
}

/// [m/s^2] |d^2/dt^2| of centre_in_frame_of at t_s, by central differences (truncation ~1e-9 |omega|^4 |c|,
/// rounding ~1e-8 |r| for these speeds and sizes).
double frame_acceleration_m_s2(const CollisionBody& a, const CollisionBody& b, double t_s) {
  const double h_s = 1e-4;
  return ((centre_in_frame_of(a, b, t_s + h_s) - 2.0 * centre_in_frame_of(a, b, t_s) +
           centre_in_frame_of(a, b, t_s - h_s)) /
          (h_s * h_s))
      .norm();
}

// advance_pose for -t undoes advance_pose for t (the differences below look back in time): exactly in
// exact arithmetic, to rounding here, for a body moving at 7 km/s and spinning at 39.6 rad/s for 50 ms (a
// turn of 1.98 rad).
TEST(CollisionToi, AdvancePoseForANegativeTimeGoesBack) {
  CollisionBody body = dynamic_body(Vec3(1.0, -2.0, 3.0), 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
  body.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, -0.5).normalized()));
  body.v_BO_O_m_s = Vec3(7000.0, 30.0, -5.0);
  body.omega_B_rad_s = Vec3(-12.0, 35.0, 14.0);
  CollisionBody moved = body;
  advance_pose(moved, 0.05);
  EXPECT_NEAR(moved.q_OB.angularDistance(body.q_OB), body.omega_B_rad_s.norm() * 0.05, 1e-12);
  advance_pose(moved, -0.05);
  EXPECT_NEAR((moved.r_BO_O_m - body.r_BO_O_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR(moved.q_OB.angularDistance(body.q_OB), 0.0, 1e-12);
}

// The frame drift (engine/collision.cpp RelativeMotion): a bound on the acceleration of b's centre in A's
// rotating frame over the whole advance, on which time_of_impact's frame-velocity bounds rest. Oracle: that
// acceleration by central differences at 41 times in [0, horizon], for 200 random motions of a capsule in a
// tumbling box (host rates up to 5 rad/s, the capsule carried along plus up to 3 m/s, horizons 1 to 300 ms).
TEST(CollisionToi, FrameDriftBoundsTheAccelerationSeenFromTheFrameBody) {
  RandomVectors unit(20261221);
  for (int trial = 0; trial < 200; ++trial) {
    CollisionBody host = dynamic_body(unit.vector(1.0), 500.0, box_inertia(500.0, Vec3(1.0, 1.0, 1.0)));
    host.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI * unit(), unit.vector(1.0)));
    host.v_BO_O_m_s = unit.vector(2.0 * std::abs(unit()));
    host.omega_B_rad_s = unit.vector(5.0 * std::abs(unit()));
    const Vec3 offset_O = unit.vector(0.5 * std::abs(unit()));
    CollisionBody rebr = dynamic_body(host.r_BO_O_m + offset_O, 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
    rebr.v_BO_O_m_s = host.v_BO_O_m_s + (host.q_OB * host.omega_B_rad_s).cross(offset_O) +
                      unit.vector(3.0 * std::abs(unit()));
    const double horizon_s = 1e-3 + 0.299 * std::abs(unit());
    const double bound_m_s2 = engine::frame_drift_bound_m_s2(host, rebr, horizon_s);
    for (int k = 0; k <= 40; ++k) {
      const double t_s = horizon_s * k / 40;
      ASSERT_LE(frame_acceleration_m_s2(host, rebr, t_s), bound_m_s2 + 1e-6)
          << "trial " << trial << " at " << t_s << " s of " << horizon_s << " s";
    }
  }
}

// The same bound for a capsule riding along with a box turning at omega about z (v = omega x c, c = x_c
// along x): seen from the box, its centre c(t) = Rz(-omega t) (x_c, omega x_c t) accelerates at
// x_c omega^2 sqrt(1 + (omega t)^2), its centripetal acceleration at first; the Coriolis and centrifugal
// terms of the rotating frame partly cancel. The bound stays within 25 % of that over a 50 ms advance
// (1.20 times): a capsule resting on a tumbling bay's wall, between two steps. The term-by-term bound
// (2 omega |v| + omega^2 |c|) alone is 3.05 times (docs/physics-notes.md §1; what it costs the
// capsule-in-bay benchmark: tests/benchmarks/results/multibody_bench.csv).
TEST(CollisionToi, FrameDriftIsTightForABodyRidingAlongWithTheFrameBody) {
  const double omega_rad_s = 1.0;
  const double centre_x_m = 0.897;
  const double horizon_s = 0.05;
  CollisionBody box = dynamic_body(Vec3::Zero(), 500.0, box_inertia(500.0, Vec3(2.0, 2.0, 2.0)));
  box.omega_B_rad_s = Vec3(0.0, 0.0, omega_rad_s);
  CollisionBody rebr = dynamic_body(Vec3(centre_x_m, 0.0, 0.0), 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
  rebr.v_BO_O_m_s = Vec3(0.0, omega_rad_s * centre_x_m, 0.0);
  const auto analytic_m_s2 = [&](double t_s) {
    return centre_x_m * omega_rad_s * omega_rad_s * std::hypot(1.0, omega_rad_s * t_s);
  };
  EXPECT_NEAR(frame_acceleration_m_s2(box, rebr, 0.0), analytic_m_s2(0.0), 1e-6);
  EXPECT_NEAR(frame_acceleration_m_s2(box, rebr, horizon_s), analytic_m_s2(horizon_s), 1e-6);
  const double bound_m_s2 = engine::frame_drift_bound_m_s2(box, rebr, horizon_s);
  EXPECT_GE(bound_m_s2, analytic_m_s2(horizon_s));
  EXPECT_LE(bound_m_s2, 1.25 * analytic_m_s2(horizon_s));
}

// time_of_impact on that motion: the capsule (radius 0.1 m) riding along with a box (2 m) that turns at
// omega = 1 rad/s about z, its side 3 mm from the wall at x = +1 m (x_c = 0.897 m). Its attitude stays
// fixed in the box, and the wall's normal e(t) = (cos wt, sin wt) sees its centre at
// x_c (cos wt + wt sin wt): the gap closes by x_c (cos wt + wt sin wt - 1), to the free target
// (skin + margin/2 = 1 mm) at t1 = 66.8 ms and to the target plus its tolerance (1.25 mm) at t2 = 62.5 ms.
// The advance must stop in [t2, t1], the oracle confirming the guarantee, in a few iterations (3 here,
// 65.5 ms; 4 with the term-by-term frame drift).
TEST(CollisionToi, ACapsuleRidingAlongATumblingBoxStopsAtItsWall) {
  const TriangleMesh capsule = make_capsule(0.1, 0.1, 8, 4);
  const TriangleMesh box = make_bay(2.0, 4);
  ContactSettings settings;
  CollisionWorld world = world_of(box, capsule, settings);
  const double omega_rad_s = 1.0;
  std::vector<CollisionBody> bodies(2);
  bodies[0] = dynamic_body(Vec3::Zero(), 500.0, box_inertia(500.0, Vec3(2.0, 2.0, 2.0)));
  bodies[0].omega_B_rad_s = Vec3(0.0, 0.0, omega_rad_s);
  bodies[1] = dynamic_body(Vec3::Zero(), 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
  double farthest_x_m = 0.0;
  for (const Vec3& vertex : world_vertices(capsule, bodies[1]))
    farthest_x_m = std::max(farthest_x_m, vertex.x());
  const double gap_m = 0.003;
  const double centre_x_m = 1.0 - gap_m - farthest_x_m;
  bodies[1].r_BO_O_m.x() = centre_x_m;
  bodies[1].v_BO_O_m_s = Vec3(0.0, omega_rad_s * centre_x_m, 0.0);
  bodies[1].omega_B_rad_s = bodies[0].omega_B_rad_s;
  ASSERT_NEAR(brute_force_distance(box, bodies[0], capsule, bodies[1]), gap_m, 1e-12);
  // [s] when the gap has closed by `closing_m`, by bisection on the closed form above.
  const auto closed_by = [&](double closing_m) {
    double lo = 0.0;
    double hi = 1.0;
    for (int k = 0; k < 100; ++k) {
      const double t = 0.5 * (lo + hi);
      const double wt = omega_rad_s * t;
      (centre_x_m * (std::cos(wt) + wt * std::sin(wt) - 1.0) < closing_m ? lo : hi) = t;
    }
    return lo;
  };
  const double free_target_m = settings.skin_m + 0.5 * settings.margin_m;
  const double t1_s = closed_by(gap_m - free_target_m);
  const double t2_s = closed_by(gap_m - free_target_m - 0.25 * settings.margin_m);
  const ToiResult toi = world.time_of_impact(bodies, 0.2);
  EXPECT_LE(toi.time_s, t1_s);
  EXPECT_GE(toi.time_s, t2_s);
  EXPECT_FALSE(toi.iteration_cap_hit);
  EXPECT_LE(toi.iterations, 5);
  EXPECT_TRUE(stays_apart(box, capsule, bodies, toi.time_s, 100, free_target_m));
  // The closed form against the oracle at t1: the gap is then the free target.
  std::vector<CollisionBody> moved = bodies;
  for (CollisionBody& body : moved) advance_pose(body, t1_s);
  EXPECT_NEAR(brute_force_distance(box, moved[0], capsule, moved[1]), free_target_m, 1e-9);
}

// A wall sweeping into a resting capsule: a 3 m plate turning at 5 rad/s about its in-plane x axis, the
// capsule 0.5 m off the axis and 0.3 m above the plate. Seen from the plate, the capsule's approach speed
// grows from omega y = 2.5 m/s as the plate turns (the plate meets the capsule's lowest point once
// 0.5 tan(omega t) reaches its height, t ~ 0.1 s): a bound in the plate's frame that left out that growth
// (the frame drift of engine/collision.cpp's RelativeMotion) would advance past the contact.
TEST(CollisionToi, NeverPassesTheFirstContactOfAWallSweepingIntoACapsule) {
  const TriangleMesh capsule = make_capsule(0.1, 0.1, 8, 4);
  const TriangleMesh plate = make_plate(3.0, 6);
  ContactSettings settings;
  CollisionWorld world = world_of(plate, capsule, settings);
  std::vector<CollisionBody> bodies(2);
  bodies[0].omega_B_rad_s = Vec3(5.0, 0.0, 0.0);
  bodies[1] = dynamic_body(Vec3(0.0, 0.5, 1.15), 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
  const ToiResult toi = world.time_of_impact(bodies, 0.4);
  EXPECT_LT(toi.time_s, 0.221);
  EXPECT_TRUE(
      stays_apart(plate, capsule, bodies, toi.time_s, 200, settings.skin_m + 0.5 * settings.margin_m));
}

// A round body spinning in place next to a wall, its axis parallel to the wall: its surface moves along the
// wall, and the distance changes only by the faceting, r (1 - cos(pi / segments)) = 0.18 mm for r = 0.15 m
// and 64 segments, well inside the 2 mm of room to the target (gap 3 mm - skin - margin/2). The constant
// speed bound |n x omega| r = 17.5 rad/s x 0.15 m = 2.6 m/s would advance 2 mm / 2.6 m/s = 0.76 ms per
// iteration, 26 iterations for a 20 ms step; the spin bound (engine/collision.cpp spin_speed) needs a
// handful.
TEST(CollisionToi, SpinAlongAWallDoesNotStopTheAdvance) {
  const TriangleMesh capsule = make_capsule(0.15, 0.1, 64, 16);
  const TriangleMesh plate = make_plate(2.0, 8);
  ContactSettings settings;
  CollisionWorld world = world_of(plate, capsule, settings);
  std::vector<CollisionBody> bodies(2);
  bodies[1] = dynamic_body(Vec3::Zero(), 4.0, box_inertia(4.0, Vec3(0.3, 0.3, 0.4)));
  bodies[1].q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));  // capsule axis along y
  double lowest_z_m = 0.0;
  for (const Vec3& vertex : world_vertices(capsule, bodies[1])) lowest_z_m = std::min(lowest_z_m, vertex.z());
  bodies[1].r_BO_O_m.z() = 0.003 - lowest_z_m;     // lowest vertex 3 mm above the plate
  bodies[1].omega_B_rad_s = Vec3(0.0, 0.0, 17.5);  // about the capsule's own axis (body z)
  ASSERT_NEAR(brute_force_distance(plate, bodies[0], capsule, bodies[1]), 0.003, 1e-12);
  const ToiResult toi = world.time_of_impact(bodies, 0.02);
  EXPECT_EQ(toi.time_s, 0.02);
  EXPECT_LE(toi.iterations, 8);
}

// The touching list from the last contact search (engine/collision.hpp time_of_impact): a capsule 0.8 mm
// from a wall of the bay (within the band: skin 0.5 + margin 1 mm), closing at 0.1 m/s and spinning. Right
// after find_contacts, at the same poses up to the engine's renormalisation of the attitude, the query
// reuses the search and ends where a fresh world's query ends (the drift is rounding, 1e-12 m, and the
// pairs it could matter for are measured again); 1 mm further from the wall (drift > margin/4) it searches
// again and gives the fresh world's time exactly. Either way the triangles do not meet before the returned
// time.
TEST(CollisionToi, ReusesTheLastContactSearchOnlyWhileThePoseHasHardlyMoved) {
  const TriangleMesh bay = make_bay(1.0, 4);
  const TriangleMesh capsule = make_capsule(0.1, 0.1, 12, 6);
  ContactSettings settings;
  CollisionBody rebr = dynamic_body(Vec3::Zero(), 4.0, box_inertia(4.0, Vec3(0.2, 0.2, 0.3)));
  rebr.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  double lowest_z_m = 0.0;
  for (const Vec3& vertex : world_vertices(capsule, rebr)) lowest_z_m = std::min(lowest_z_m, vertex.z());
  rebr.r_BO_O_m.z() = -0.5 + settings.skin_m + 0.0008 - lowest_z_m;  // the bay's floor is z = -0.5 m
  rebr.v_BO_O_m_s = Vec3(0.05, 0.0, -0.1);
  rebr.omega_B_rad_s = Vec3(0.5, -0.3, 1.0);
  const double dt_s = 0.02;
  // Both body orders: the time of impact's frame body is the larger one, the contact search's the first.
  for (const bool bay_first : {true, false}) {
    const TriangleMesh& first = bay_first ? bay : capsule;
    const TriangleMesh& second = bay_first ? capsule : bay;
    const auto fresh_world = [&] {
      CollisionWorld world = world_of(first, second, settings);
      return world;
    };
    std::vector<CollisionBody> bodies(2);
    bodies[bay_first ? 1 : 0] = rebr;
    ASSERT_NEAR(brute_force_distance(first, bodies[0], second, bodies[1]), settings.skin_m + 0.0008, 1e-9);
    for (const double moved_m : {0.0, 0.001}) {
      SCOPED_TRACE(std::string(bay_first ? "bay first" : "capsule first") + ", moved " +
                   std::to_string(moved_m) + " m");
      CollisionWorld searched = fresh_world();
      std::vector<Contact> contacts;
      contacts.reserve(settings.max_contacts);
      searched.find_contacts(bodies, contacts);
      ASSERT_FALSE(contacts.empty());
      std::vector<CollisionBody> now = bodies;
      CollisionBody& moved = now[bay_first ? 1 : 0];
      moved.q_OB.normalize();
      moved.r_BO_O_m.z() += moved_m;
      const ToiResult reused = searched.time_of_impact(now, dt_s);
      const ToiResult fresh = fresh_world().time_of_impact(now, dt_s);
      EXPECT_EQ(fresh.touching_reused, 0);
      ASSERT_LT(fresh.time_s, dt_s);  // the approach is stopped inside the step
      EXPECT_EQ(reused.touching_reused, moved_m == 0.0 ? 1 : 0);
      if (moved_m == 0.0) {
        EXPECT_NEAR(reused.time_s, fresh.time_s, 1e-9);
      } else {
        EXPECT_EQ(reused.time_s, fresh.time_s);
      }
      EXPECT_TRUE(stays_apart(first, second, now, reused.time_s, 50, 1e-6));
    }
  }
}

// The queries' near pairs (triangle pairs kept from an earlier walk of the trees while the relative pose
// has moved less than the room left) change no answer: a capsule (e = 0.5, mu = 0.3, gravity) thrown into a
// bay, bouncing, sliding and coming to rest on its floor, stepped by a world that reuses them and by one
// that walks the trees at every query, ends every step in the same state bit for bit, with the same
// contacts; both body orders (the contact search's frame body is the first, the time of impact's the
// larger), with the bay at rest and tumbling (kinematic, 0.3 rad/s).
TEST(CollisionToi, NearPairsGiveTheSameAnswersAsWalkingTheTreesEveryTime) {
  const TriangleMesh bay = make_bay(1.0, 4);
  const TriangleMesh capsule = make_capsule(0.08, 0.2, 12, 6);
  for (const bool bay_first : {true, false}) {
    for (const double bay_rate_rad_s : {0.0, 0.3}) {
      SCOPED_TRACE(std::string(bay_first ? "bay first" : "capsule first") + ", bay rate " +
                   std::to_string(bay_rate_rad_s) + " rad/s");
      ContactSettings settings;
      settings.restitution = 0.5;
      settings.friction = 0.3;
      engine::ContactMethod walking;
      walking.reuse_near_pairs = false;
      Stepper reusing(settings);
      Stepper walks(settings, walking);
      CollisionBody host;
      host.omega_B_rad_s = Vec3(0.0, 0.0, bay_rate_rad_s);
      CollisionBody thrown =
          dynamic_body(Vec3(0.1, -0.2, 0.1), 4.0, box_inertia(4.0, Vec3(0.16, 0.16, 0.36)));
      thrown.v_BO_O_m_s = Vec3(1.5, 0.8, -0.5);
      thrown.omega_B_rad_s = Vec3(2.0, -1.0, 3.0);
      for (Stepper* stepper : {&reusing, &walks}) {
        stepper->gravity_m_s2 = Vec3(0, 0, -9.81);
        if (bay_first) stepper->add(bay, host);
        stepper->add(capsule, thrown);
        if (!bay_first) stepper->add(bay, host);
      }
      for (int step = 0; step < 1500; ++step) {
        reusing.step(2e-3);
        walks.step(2e-3);
        ASSERT_EQ(state_hash(reusing.bodies), state_hash(walks.bodies)) << "step " << step;
        ASSERT_EQ(reusing.contacts.size(), walks.contacts.size()) << "step " << step;
        for (std::size_t k = 0; k < reusing.contacts.size(); ++k) {
          const Contact& x = reusing.contacts[k];
          const Contact& y = walks.contacts[k];
          ASSERT_TRUE(x.point_O_m == y.point_O_m && x.normal_O == y.normal_O &&
                      x.separation_m == y.separation_m && x.triangle_a == y.triangle_a &&
                      x.triangle_b == y.triangle_b)
              << "step " << step << " contact " << k;
        }
      }
      EXPECT_GT(reusing.resolves, 500);  // in contact for most of the run
      EXPECT_EQ(walks.near_reused, 0u);
      EXPECT_GT(reusing.near_reused, static_cast<std::size_t>(reusing.resolves));  // the path under test ran
    }
  }
}

}  // namespace
}  // namespace breakup::test
