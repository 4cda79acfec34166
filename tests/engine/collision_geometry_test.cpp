// Exact triangle-triangle distance against a dense sampling oracle, and the tree-vs-tree contact search
// against brute force over all triangle pairs.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine/collision.hpp"
#include "engine/collision_geometry.hpp"
#include "engine/interpenetration.hpp"
#include "engine/primitives.hpp"
#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

using engine::collision_detail::Triangle;
using engine::collision_detail::triangle_distance;

struct Lcg {
  std::uint64_t state;
  double operator()() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  }
  Vec3 vec() { return {(*this)(), (*this)(), (*this)()}; }
};

/// Pair k of a random set: vertices in the unit cube, b offset by up to 0.3 (every third pair, many of them
/// crossing a) or 1.5 (mostly apart).
std::array<Triangle, 2> random_triangle_pair(Lcg& random, int k) {
  const Vec3 offset = (k % 3 == 0 ? 0.3 : 1.5) * random.vec();
  const Triangle a{random.vec(), random.vec(), random.vec()};
  const Triangle b{random.vec() + offset, random.vec() + offset, random.vec() + offset};
  return {a, b};
}

/// Oracle: least distance between barycentric grids of n steps on both triangles. It is never below the
/// true distance and exceeds it by at most the grid's covering radius on each triangle.
double sampled_distance(const Triangle& a, const Triangle& b, int n, double& covering_m) {
  const auto grid = [n](const Triangle& t) {
    std::vector<Vec3> points;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j)
        points.push_back(t[0] + (t[1] - t[0]) * (i / double(n)) + (t[2] - t[0]) * (j / double(n)));
    }
    return points;
  };
  const auto longest = [](const Triangle& t) {
    return std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
  };
  covering_m = (longest(a) + longest(b)) / n;
  double least = std::numeric_limits<double>::infinity();
  const auto pa = grid(a);
  const auto pb = grid(b);
  for (const Vec3& p : pa) {
    for (const Vec3& q : pb) least = std::min(least, (p - q).squaredNorm());
  }
  return std::sqrt(least);
}

TEST(CollisionGeometry, TriangleDistanceMatchesSamplingOracle) {
  Lcg random{11};
  int intersecting = 0;
  for (int k = 0; k < 300; ++k) {
    const auto [a, b] = random_triangle_pair(random, k);
    const auto exact = triangle_distance(a, b);
    double covering = 0.0;
    const double sampled = sampled_distance(a, b, 40, covering);
    EXPECT_LE(exact.distance_m, sampled + 1e-12) << k;
    EXPECT_GE(exact.distance_m, sampled - covering) << k;
    EXPECT_NEAR((exact.on_a - exact.on_b).norm(), exact.distance_m, 1e-12) << k;
    if (exact.distance_m == 0.0) ++intersecting;
  }
  EXPECT_GT(intersecting, 10);  // the set exercises the crossing test too
}

TEST(CollisionGeometry, TriangleDistanceOfSeparatedTrianglesIsTheLeastOverAllFeaturePairs) {
  // Reference: the least of the 6 vertex-triangle and all 9 clamped edge-edge distances (the distance of
  // two separated triangles is attained by one of these feature pairs). triangle_distance skips the edge
  // pairs whose closest points fall outside an edge; it must agree to rounding, on random pairs and on the
  // near-parallel ones of meshes (neighbours sharing an edge, a face over a slightly tilted face).
  using engine::collision_detail::closest_point_on_triangle;
  using engine::collision_detail::closest_points_of_segments;
  const auto reference = [](const Triangle& a, const Triangle& b) {
    double least2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < 3; ++i) {
      least2 = std::min(least2, (closest_point_on_triangle(a[i], b) - a[i]).squaredNorm());
      least2 = std::min(least2, (closest_point_on_triangle(b[i], a) - b[i]).squaredNorm());
      for (std::size_t j = 0; j < 3; ++j) {
        Vec3 on_a, on_b;
        least2 = std::min(least2,
                          closest_points_of_segments(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3], on_a, on_b));
      }
    }
    return std::sqrt(least2);
  };
  Lcg random{29};
  int compared = 0;
  for (int k = 0; k < 3000; ++k) {
    auto [a, b] = random_triangle_pair(random, k);
    if (k % 3 == 1) {  // b: a copy of a lifted by up to 1 mm and tilted by up to 1e-3 rad
      const Vec3 normal = (a[1] - a[0]).cross(a[2] - a[0]).normalized();
      const Eigen::AngleAxisd tilt(1e-3 * random(), random.vec().normalized());
      for (std::size_t i = 0; i < 3; ++i)
        b[i] = tilt * (a[i] - a[0]) + a[0] + 1e-3 * std::abs(random()) * normal;
    } else if (k % 3 == 2) {  // b shares a's edge 0-1 shifted off it by up to 1 mm
      const Vec3 shift = 1e-3 * random.vec();
      b = {a[1] + shift, a[0] + shift, a[0] + a[1] - a[2] + 0.3 * random.vec()};
    }
    const double exact = triangle_distance(a, b).distance_m;
    if (exact == 0.0) continue;  // crossing: the crossing test's answer, not a feature pair's
    ++compared;
    EXPECT_NEAR(exact, reference(a, b), 1e-15 * (1.0 + exact)) << k;
  }
  EXPECT_GT(compared, 2000);
}

TEST(CollisionGeometry, TriangleDistanceOfKnownConfigurations) {
  // Parallel, overlapping in projection, 0.25 apart along z: distance 0.25 (face-face).
  const Triangle a{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const Triangle above{Vec3(0.1, 0.1, 0.25), Vec3(0.6, 0.1, 0.25), Vec3(0.1, 0.6, 0.25)};
  EXPECT_DOUBLE_EQ(triangle_distance(a, above).distance_m, 0.25);
  // Skew edges: the edge x in [0,1] at y = z = 0 and a triangle with an edge along y at x = 0.5, z = 0.3.
  const Triangle skew{Vec3(0.5, -1, 0.3), Vec3(0.5, 1, 0.3), Vec3(0.5, 0, 2)};
  EXPECT_NEAR(triangle_distance(a, skew).distance_m, 0.3, 1e-15);
  // Piercing: a vertical triangle through the interior of a.
  const Triangle pierce{Vec3(0.2, 0.2, -1), Vec3(0.3, 0.2, 1), Vec3(0.2, 0.3, 1)};
  EXPECT_EQ(triangle_distance(a, pierce).distance_m, 0.0);
}

// edge_axes_separate proves a distance: it never claims more than the exact distance (the projections onto
// a unit direction are never closer than the triangles), is exact when the closest features are two
// edges, and never separates triangles that cross.
TEST(CollisionGeometry, EdgeAxesSeparateOnlyTrianglesFartherApartThanTheGap) {
  using engine::collision_detail::edge_axes_separate;
  Lcg random{23};
  int separated = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto [a, b] = random_triangle_pair(random, k);
    const double exact = triangle_distance(a, b).distance_m;
    // The claim at the exact distance (less rounding) must fail, and at a quarter of it often holds.
    EXPECT_FALSE(edge_axes_separate(a, b, exact * (1 + 1e-12) + 1e-15)) << k;
    if (edge_axes_separate(a, b, 0.25 * exact)) ++separated;
    if (exact == 0.0) {
      EXPECT_FALSE(edge_axes_separate(a, b, 0.0)) << k;
    }
  }
  EXPECT_GT(separated, 500);  // the set exercises the bound, not only its failure
  // Crossed edges 0.3 apart, the closest features: a's edge along x at z = 0 and b's edge along y at
  // z = 0.3. Each triangle straddles the other's plane (a's is y = z, b's is x = 0), so the face normals
  // prove nothing; the edge axis x cross y = z proves the whole distance.
  const Triangle a{Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, -1)};
  const Triangle b{Vec3(0, -1, 0.3), Vec3(0, 1, 0.3), Vec3(0, 0, 2)};
  EXPECT_NEAR(triangle_distance(a, b).distance_m, 0.3, 1e-15);
  EXPECT_TRUE(edge_axes_separate(a, b, 0.999 * 0.3));
  EXPECT_FALSE(edge_axes_separate(a, b, 1.001 * 0.3));
}

// The tree walk for the distance from a point to a shape (time_of_impact's body-level advance) gives what a
// loop over all triangles gives, to the last bit (the same closest-point routine on the same triangles),
// for points inside and outside a bay and near its walls; and beyond_m when everything is farther.
TEST(CollisionGeometry, PointDistanceByTreeIsTheLeastOverAllTriangles) {
  using engine::collision_detail::closest_point_on_triangle;
  using engine::collision_detail::point_distance_m;
  const engine::collision_detail::Shape bay = engine::collision_detail::build_shape(make_bay(1.0, 6), 0.087);
  ASSERT_GT(bay.triangles.size(), 200u);
  std::vector<std::int32_t> stack;
  Lcg random{41};
  int near_walls = 0;
  for (int k = 0; k < 2000; ++k) {
    // inside (|x| < 0.5), straddling the walls and outside; every fourth point within 1 cm of a wall
    Vec3 p = (k % 2 == 0 ? 0.5 : 0.8) * random.vec();
    if (k % 4 == 1) p.x() = 0.5 + 0.01 * random();
    double least = std::numeric_limits<double>::infinity();
    for (const Triangle& t : bay.triangles)
      least = std::min(least, (closest_point_on_triangle(p, t) - p).norm());
    near_walls += least < 0.01 ? 1 : 0;
    EXPECT_EQ(point_distance_m(bay, p, 10.0, stack), least) << k;
    // a bound below the distance: the walk reports the bound (nothing nearer)
    EXPECT_EQ(point_distance_m(bay, p, 0.5 * least, stack), 0.5 * least) << k;
  }
  EXPECT_GT(near_walls, 200);  // the near-wall case is exercised (259 of the 500 points aimed there)
}

// The contact search with its bounding-volume trees finds exactly the triangle pairs a brute-force loop
// over all pairs finds within skin + margin.
TEST(CollisionGeometry, TreeSearchFindsTheSameCandidatesAsBruteForce) {
  ContactSettings settings;
  settings.margin_m = 0.02;  // a wide band so that many pairs qualify
  engine::CollisionWorld world(settings);
  const TriangleMesh bay = make_bay(1.0, 6);
  const TriangleMesh capsule = make_capsule(0.1, 0.3, 12, 8);
  world.add_body(bay);
  world.add_body(capsule);
  Lcg random{5};
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<CollisionBody> bodies(2);
    bodies[1].inverse_mass_1_kg = 1.0;
    bodies[1].q_OB = Eigen::Quaterniond(random(), random(), random(), random()).normalized();
    bodies[1].r_BO_O_m = Vec3(0.5 - 0.26 - 0.03 * (random() + 1.0), 0.2 * random(), 0.2 * random());
    std::vector<Contact> contacts;
    contacts.reserve(settings.max_contacts);
    const auto report = world.find_contacts(bodies, contacts);
    std::size_t brute = 0;
    const Mat3 rotation = bodies[1].q_OB.toRotationMatrix();
    for (const auto& ta : bay.triangles) {
      const Triangle a{bay.vertices_m[ta[0]], bay.vertices_m[ta[1]], bay.vertices_m[ta[2]]};
      for (const auto& tb : capsule.triangles) {
        Triangle b;
        for (std::size_t k = 0; k < 3; ++k) b[k] = rotation * capsule.vertices_m[tb[k]] + bodies[1].r_BO_O_m;
        if (triangle_distance(a, b).distance_m <= settings.skin_m + settings.margin_m) ++brute;
      }
    }
    EXPECT_EQ(report.candidates, brute) << "trial " << trial;
    EXPECT_LE(report.contacts, 4 * report.manifolds);
  }
}

// Two 1 m cubes face to face at x = 0, as a failed joint leaves them: every triangle pair of the interface
// and of its seams (the side faces continuing across x = 0, and each cube's side faces edge-on to the
// other's end face) is at distance 0, so every contact is at the full skin of penetration. Only the
// opposed end faces push, across the cut (+x, the left cube's outward normal), at the four corners of the
// shared square; the seams push nothing (continuing faces side by side, and corners where two side faces
// meet), so nothing holds the parts against sliding apart.
TEST(CollisionGeometry, FlushCutPushesOnlyAcrossTheInterface) {
  ContactSettings settings;
  engine::CollisionWorld world(settings);
  world.add_body(engine::make_box(Vec3(1.0, 1.0, 1.0)));
  world.add_body(engine::make_box(Vec3(1.0, 1.0, 1.0)));
  std::vector<CollisionBody> bodies(2);
  for (CollisionBody& body : bodies) body.inverse_mass_1_kg = 1.0;
  bodies[0].r_BO_O_m = Vec3(-0.5, 0.0, 0.0);
  bodies[1].r_BO_O_m = Vec3(0.5, 0.0, 0.0);
  std::vector<Contact> contacts;
  contacts.reserve(settings.max_contacts);
  const auto report = world.find_contacts(bodies, contacts);
  EXPECT_FALSE(report.overflow);
  ASSERT_EQ(contacts.size(), 4u);
  for (const Contact& contact : contacts) {
    EXPECT_NEAR((contact.normal_O - Vec3::UnitX()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(contact.separation_m, -settings.skin_m, 1e-15);
    EXPECT_NEAR(contact.point_O_m.x(), 0.0, 1e-15);
    EXPECT_NEAR(contact.point_O_m.y() * contact.point_O_m.y(), 0.25, 1e-12);  // a corner: |y| = |z| = 0.5
    EXPECT_NEAR(contact.point_O_m.z() * contact.point_O_m.z(), 0.25, 1e-12);
  }
}

/// The closed collision solid of a convex box mesh: one piece, its vertices, its bounding radius.
engine::BodySolid closed_solid(const TriangleMesh& mesh) {
  engine::BodySolid solid;
  solid.pieces.push_back(*engine::solid_piece("box", mesh));
  solid.vertices_B_m = mesh.vertices_m;
  for (const Vec3& v : mesh.vertices_m) solid.bounding_radius_m = std::max(solid.bounding_radius_m, v.norm());
  return solid;
}

// A 0.5 m cube pushed 5 cm into a 1 m cube through its +x face (centred at x = 0.7: x in [0.45, 0.95]),
// deeper than the skin, so their triangles cross and give no direction. With both bodies' closed solids
// the four vertices at x = 0.45 are the contacts: along the +x face's outward normal (the way out), as deep
// as they are (separation -(0.05 m + skin)), midway between each vertex and the face (x = 0.475).
TEST(CollisionGeometry, CrossingTrianglesGiveWayToTheVerticesInsideTheSolid) {
  ContactSettings settings;
  engine::CollisionWorld world(settings);
  const TriangleMesh large = engine::make_box(Vec3(1.0, 1.0, 1.0));
  const TriangleMesh small = engine::make_box(Vec3(0.5, 0.5, 0.5));
  const engine::BodySolid large_solid = closed_solid(large);
  const engine::BodySolid small_solid = closed_solid(small);
  world.add_body(large, &large_solid);
  world.add_body(small, &small_solid);
  std::vector<CollisionBody> bodies(2);
  for (CollisionBody& body : bodies) body.inverse_mass_1_kg = 1.0;
  bodies[1].r_BO_O_m = Vec3(0.7, 0.0, 0.0);
  std::vector<Contact> contacts;
  contacts.reserve(settings.max_contacts);
  world.find_contacts(bodies, contacts);
  ASSERT_EQ(contacts.size(), 4u);
  for (const Contact& contact : contacts) {
    EXPECT_NEAR((contact.normal_O - Vec3::UnitX()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(contact.separation_m, -(0.05 + settings.skin_m), 1e-12);
    EXPECT_NEAR(contact.point_O_m.x(), 0.475, 1e-12);
    EXPECT_NEAR(contact.point_O_m.tail<2>().cwiseAbs().maxCoeff(), 0.25, 1e-12);
  }
  // One resolve's split-impulse projection pushes the pair apart along x by beta (depth - slop) in all.
  const double gap_before_m = bodies[1].r_BO_O_m.x() - bodies[0].r_BO_O_m.x();
  world.resolve(bodies, contacts, 0.01);
  const double pushed_m = bodies[1].r_BO_O_m.x() - bodies[0].r_BO_O_m.x() - gap_before_m;
  EXPECT_NEAR(pushed_m, settings.split_impulse_beta * (0.05 + settings.skin_m - settings.slop_m), 1e-9);
}

// A 1 m x 1.5 m x 1.5 m box pressed 0.1 mm through the back face of a 0.5 m x 2 m x 2 m shield (the
// multibody resting-contact case): its rim edges cross the diagonals of the shield's face triangles inside
// the shield. The closest points of such an edge pair, 0.1 mm apart, join from the shield's diagonal into
// its own body; that direction once gave a contact pushing the box on into the shield. Every contact must
// push the box out, along the face's outward normal -x.
TEST(CollisionGeometry, RimPressedAcrossAFaceDiagonalIsPushedOutAlongTheFace) {
  ContactSettings settings;
  engine::CollisionWorld world(settings);
  const TriangleMesh shield = engine::make_box(Vec3(0.5, 2.0, 2.0));
  const TriangleMesh box = engine::make_box(Vec3(1.0, 1.5, 1.5));
  const engine::BodySolid shield_solid = closed_solid(shield);
  const engine::BodySolid box_solid = closed_solid(box);
  world.add_body(shield, &shield_solid);
  world.add_body(box, &box_solid);
  std::vector<CollisionBody> bodies(2);
  for (CollisionBody& body : bodies) body.inverse_mass_1_kg = 1.0;
  bodies[1].r_BO_O_m = Vec3(-0.75 + 1e-4, 0.0, 0.0);
  std::vector<Contact> contacts;
  contacts.reserve(settings.max_contacts);
  world.find_contacts(bodies, contacts);
  ASSERT_GE(contacts.size(), 4u);
  for (const Contact& contact : contacts) {
    EXPECT_NEAR((contact.normal_O + Vec3::UnitX()).norm(), 0.0, 1e-12)
        << "contact at " << contact.point_O_m.transpose() << " separation " << contact.separation_m;
    EXPECT_LT(contact.separation_m, 0.0);
  }
}

// The ATV's REBR (a sphere-cone: 7.5 cm nose, 15 cm base, 25.08 deg, 24 segments) nose first onto a wall.
// Its nose is a fan of 24 faces, each 6.8 deg off the axis, every edge and the apex internal (neighbours
// within 5 deg): a contact at the apex along the axis leans out of every fan face's normal cone, so each
// one alone looks like the ghost of a neighbour. With all of them dropped the pair had no contact at all
// and the nose ran into a rack (tests/io/atv3_run_test). A pair whose contacts are all ghosts keeps them.
TEST(CollisionGeometry, SmoothTipMeetingAWallHeadOnHasContacts) {
  ContactSettings settings;
  engine::CollisionWorld world(settings);
  world.add_body(make_plate(1.0, 2));
  TriangleMesh rebr = engine::make_sphere_cone(0.075, 0.15, 25.0798 * M_PI / 180.0, 24);
  // Nose down: make_sphere_cone puts the nose tip at the origin and the base towards +x, so -x turns to -z.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(-0.5 * M_PI, Vec3::UnitY()));
  world.add_body(rebr);
  double lowest_m = 1e9;
  for (const Vec3& v : rebr.vertices_m) lowest_m = std::min(lowest_m, (turn * v).z());
  std::vector<CollisionBody> bodies(2);
  bodies[1].inverse_mass_1_kg = 1.0 / 4.0;
  bodies[1].q_OB = turn;
  bodies[1].r_BO_O_m = Vec3(0.01, -0.02, 0.5 * settings.skin_m - lowest_m);  // tip half a skin above
  std::vector<Contact> contacts;
  contacts.reserve(settings.max_contacts);
  world.find_contacts(bodies, contacts);
  ASSERT_FALSE(contacts.empty());
  double deepest_m = 1e9;
  for (const Contact& contact : contacts) {
    EXPECT_GT(contact.normal_O.z(), std::cos(10.0 * M_PI / 180.0));  // out of the wall, near the axis
    deepest_m = std::min(deepest_m, contact.separation_m);
  }
  EXPECT_NEAR(deepest_m, -0.5 * settings.skin_m, 1e-9);  // the tip, half a skin from the wall
}

}  // namespace
}  // namespace breakup::test
