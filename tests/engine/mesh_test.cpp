// Mass properties, panels, transforms and the mesh checker.
#include "engine/mesh.hpp"
#include "engine/primitives.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace breakup::engine {
namespace {

/// Solid cuboid of sides (a, b, c) about its centre, per unit density (standard table, e.g. Beer and
/// Johnston, Vector Mechanics for Engineers, moments of inertia of common shapes):
/// I_xx = V (b^2 + c^2) / 12 and cyclic, no products.
Mat3 box_inertia(const Vec3& size) {
  const double volume = size.prod();
  const Vec3 squared = size.cwiseProduct(size);
  return (volume / 12.0 *
          Vec3(squared.y() + squared.z(), squared.x() + squared.z(), squared.x() + squared.y()))
      .asDiagonal();
}

void expect_matrix_near(const Mat3& actual, const Mat3& expected, double relative) {
  EXPECT_LE((actual - expected).norm(), relative * expected.norm()) << "actual\n"
                                                                    << actual << "\nexpected\n"
                                                                    << expected;
}

bool contains(const std::vector<std::string>& messages, const std::string& fragment) {
  return std::any_of(messages.begin(), messages.end(),
                     [&fragment](const std::string& m) { return m.find(fragment) != std::string::npos; });
}

/// The same box as a triangle soup: every triangle with its own three vertices, as STL stores it.
TriangleMesh as_soup(const TriangleMesh& mesh) {
  TriangleMesh soup;
  for (const auto& t : mesh.triangles) {
    const auto first = static_cast<std::uint32_t>(soup.vertices_m.size());
    for (const auto v : t) soup.vertices_m.push_back(mesh.vertices_m[v]);
    soup.triangles.push_back({first, first + 1, first + 2});
  }
  return soup;
}

TEST(MassProperties, BoxMatchesClosedForm) {
  const Vec3 size(2.0, 3.0, 5.0);
  const MassProperties props = compute_mass_properties(make_box(size));
  EXPECT_NEAR(props.volume_m3, 30.0, 1e-12 * 30.0);  // V = a b c
  EXPECT_LE(props.centroid_m.norm(), 1e-15);
  expect_matrix_near(props.inertia_about_centroid_m5, box_inertia(size), 1e-12);
}

TEST(MassProperties, RotatedTranslatedBoxHasProductsOfInertia) {
  // A rotated body's inertia is R I R^T (tensor transformation); translation moves only the centroid.
  const Vec3 size(1.0, 2.0, 4.0);
  const Mat3 rotation = Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, 3.0).normalized()).toRotationMatrix();
  const Vec3 translation(3.0, -2.0, 7.5);
  TriangleMesh box = make_box(size);
  transform_mesh(box, rotation, translation);
  const MassProperties props = compute_mass_properties(box);
  const Mat3 expected = rotation * box_inertia(size) * rotation.transpose();
  EXPECT_GT(std::abs(expected(0, 1)), 0.1);  // the check is meaningful: products are far from zero
  EXPECT_NEAR(props.volume_m3, 8.0, 1e-12 * 8.0);
  EXPECT_LE((props.centroid_m - translation).norm(), 1e-12 * translation.norm());
  expect_matrix_near(props.inertia_about_centroid_m5, expected, 1e-9);
}

TEST(MassProperties, FarFromTheOriginStaysExact) {
  // 10,000 km away: summing about the world origin would cancel ~1e14 of the second moment in
  // double precision; the shifted sums keep it (same closed form as above).
  const Vec3 size(1.0, 2.0, 4.0);
  TriangleMesh box = make_box(size);
  const Vec3 far(6.4e6, -3.1e6, 1.2e6);
  transform_mesh(box, Mat3::Identity(), far);
  const MassProperties props = compute_mass_properties(box);
  EXPECT_NEAR(props.volume_m3, 8.0, 1e-9 * 8.0);
  EXPECT_LE((props.centroid_m - far).norm(), 1e-9 * far.norm());
  expect_matrix_near(props.inertia_about_centroid_m5, box_inertia(size), 1e-9);
}

TEST(MassProperties, EmptyMeshIsZero) {
  const MassProperties props = compute_mass_properties(TriangleMesh{});
  EXPECT_EQ(props.volume_m3, 0.0);
  EXPECT_EQ(props.inertia_about_centroid_m5, Mat3::Zero());
}

TEST(RigidMass, DensityScalesAndCombineIsParallelAxis) {
  // Two unit cubes side by side along x make a 2 x 1 x 1 box (closed form above, times density).
  const double density = 2700.0;
  TriangleMesh left = make_box(Vec3::Ones());
  TriangleMesh right = make_box(Vec3::Ones());
  transform_mesh(left, Mat3::Identity(), Vec3(-0.5, 0.0, 0.0));
  transform_mesh(right, Mat3::Identity(), Vec3(0.5, 0.0, 0.0));
  const RigidMass a = rigid_mass(compute_mass_properties(left), density);
  const RigidMass b = rigid_mass(compute_mass_properties(right), density);
  EXPECT_NEAR(a.mass_kg, density, 1e-12 * density);
  const RigidMass both = combine(a, b);
  EXPECT_NEAR(both.mass_kg, 2.0 * density, 1e-12 * density);
  EXPECT_LE(both.center_of_mass_m.norm(), 1e-15);
  expect_matrix_near(both.inertia_kg_m2, density * box_inertia(Vec3(2.0, 1.0, 1.0)), 1e-12);

  // Off-axis and unequal: combine() agrees with the divergence theorem on the merged mesh.
  TriangleMesh tilted = make_box(Vec3(0.5, 1.5, 0.25));
  transform_mesh(tilted, Eigen::AngleAxisd(1.1, Vec3(0.0, 1.0, 1.0).normalized()).toRotationMatrix(),
                 Vec3(2.0, 3.0, -1.0));
  TriangleMesh merged = left;
  append_mesh(merged, tilted);
  EXPECT_EQ(merged.triangles.size(), 24U);
  const RigidMass expected = rigid_mass(compute_mass_properties(merged), density);
  const RigidMass combined = combine(a, rigid_mass(compute_mass_properties(tilted), density));
  EXPECT_NEAR(combined.mass_kg, expected.mass_kg, 1e-12 * expected.mass_kg);
  EXPECT_LE((combined.center_of_mass_m - expected.center_of_mass_m).norm(), 1e-12);
  expect_matrix_near(combined.inertia_kg_m2, expected.inertia_kg_m2, 1e-12);
}

TEST(Panels, BoxFacesAndClosedSurfaceBalance) {
  const Vec3 size(2.0, 3.0, 5.0);
  const PanelSet panels = compute_panels(make_box(size));
  ASSERT_EQ(panels.area_m2.size(), 12U);
  double total_area = 0.0;
  Vec3 area_vector = Vec3::Zero();
  for (std::size_t i = 0; i < panels.area_m2.size(); ++i) {
    total_area += panels.area_m2[i];
    area_vector += panels.area_m2[i] * panels.normal[i];
    // Outward: the normal points the same way as the centroid (box centred at the origin), along an axis.
    EXPECT_GT(panels.normal[i].dot(panels.centroid_m[i]), 0.0);
    EXPECT_NEAR(panels.normal[i].cwiseAbs().maxCoeff(), 1.0, 1e-15);
  }
  EXPECT_NEAR(total_area, 2.0 * (6.0 + 10.0 + 15.0), 1e-12);  // 2 (ab + ac + bc)
  // Divergence theorem with a constant field: the area vectors of a closed surface sum to zero.
  EXPECT_LE(area_vector.norm(), 1e-12);

  const PanelSet sphere = compute_panels(make_sphere(1.0, 4));
  Vec3 sphere_area_vector = Vec3::Zero();
  for (std::size_t i = 0; i < sphere.area_m2.size(); ++i)
    sphere_area_vector += sphere.area_m2[i] * sphere.normal[i];
  EXPECT_LE(sphere_area_vector.norm(), 1e-12);
}

TEST(BoundingBox, ExtentsOfATranslatedBox) {
  TriangleMesh box = make_box(Vec3(2.0, 3.0, 5.0));
  transform_mesh(box, Mat3::Identity(), Vec3(1.0, 1.0, 1.0));
  const Aabb aabb = bounding_box(box);
  EXPECT_EQ(aabb.min_m, Vec3(0.0, -0.5, -1.5));
  EXPECT_EQ(aabb.max_m, Vec3(2.0, 2.5, 3.5));
  EXPECT_EQ(largest_extent_m(box), 5.0);
}

TEST(Repair, CleanMeshNeedsNothing) {
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 1e-9);
  EXPECT_TRUE(diagnosis.repairs.empty());
  EXPECT_TRUE(diagnosis.problems.empty());
  EXPECT_EQ(box.triangles.size(), 12U);
}

TEST(Repair, WeldsATriangleSoup) {
  TriangleMesh soup = as_soup(make_box(Vec3(1.0, 2.0, 3.0)));
  // Jitter below the tolerance, as exporters writing floats produce.
  for (std::size_t i = 0; i < soup.vertices_m.size(); ++i)
    soup.vertices_m[i].x() += (i % 3 == 0) ? 1e-12 : 0.0;
  ASSERT_EQ(soup.vertices_m.size(), 36U);
  const MeshDiagnosis diagnosis = diagnose_and_repair(soup, 1e-9);
  EXPECT_TRUE(diagnosis.problems.empty());
  EXPECT_EQ(soup.vertices_m.size(), 8U);  // a box has 8 corners
  ASSERT_EQ(diagnosis.repairs.size(), 1U);
  EXPECT_TRUE(contains(diagnosis.repairs, "welded 28 vertices")) << diagnosis.repairs.front();
  EXPECT_NEAR(compute_mass_properties(soup).volume_m3, 6.0, 1e-9);
}

TEST(Repair, ReorientsFlippedTriangles) {
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  const TriangleMesh original = box;
  std::swap(box.triangles[0][1], box.triangles[0][2]);
  std::swap(box.triangles[7][0], box.triangles[7][1]);
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 0.0);
  EXPECT_TRUE(diagnosis.problems.empty());
  ASSERT_EQ(diagnosis.repairs.size(), 1U);
  EXPECT_EQ(diagnosis.repairs.front(), "re-oriented 2 of 12 triangles to a consistent outward winding");
  // Same oriented triangles as the original (a cyclic rotation of the indices is the same triangle).
  const PanelSet repaired = compute_panels(box);
  const PanelSet expected = compute_panels(original);
  for (std::size_t i = 0; i < 12; ++i) EXPECT_LE((repaired.normal[i] - expected.normal[i]).norm(), 1e-15);
  EXPECT_NEAR(compute_mass_properties(box).volume_m3, 6.0, 1e-12);
}

TEST(Repair, SeedOnAFlippedTriangleStillEndsOutward) {
  // The flood fill starts from triangle 0; when that is the wrong one, the whole shell is turned after.
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  std::swap(box.triangles[0][1], box.triangles[0][2]);
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 0.0);
  EXPECT_TRUE(diagnosis.problems.empty());
  EXPECT_EQ(diagnosis.repairs.front(), "re-oriented 1 of 12 triangles to a consistent outward winding");
  EXPECT_NEAR(compute_mass_properties(box).volume_m3, 6.0, 1e-12);
}

TEST(Repair, FlipsAnInsideOutMesh) {
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  for (auto& t : box.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(compute_mass_properties(box).volume_m3, -6.0, 1e-12);
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 0.0);
  EXPECT_TRUE(diagnosis.problems.empty());
  ASSERT_EQ(diagnosis.repairs.size(), 1U);
  EXPECT_EQ(diagnosis.repairs.front(),
            "reversed the winding of all 12 triangles: the mesh was inside out (negative enclosed volume)");
  EXPECT_NEAR(compute_mass_properties(box).volume_m3, 6.0, 1e-12);
}

TEST(Repair, KeepsACavityShellInward) {
  // A sealed hollow box is two shells; the inner one bounds the cavity and must stay inward-facing,
  // even when both arrive inside out. Volume = outer - inner box.
  TriangleMesh shell = make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.25, std::nullopt);
  for (auto& t : shell.triangles) std::swap(t[1], t[2]);
  const MeshDiagnosis diagnosis = diagnose_and_repair(shell, 1e-9);
  EXPECT_TRUE(diagnosis.problems.empty());
  EXPECT_TRUE(contains(diagnosis.repairs, "reversed the winding of all 24 triangles"));
  EXPECT_NEAR(compute_mass_properties(shell).volume_m3, 8.0 - 1.5 * 1.5 * 1.5, 1e-12);
}

TEST(Repair, ReportsAnOpenMesh) {
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  box.triangles.erase(box.triangles.begin(), box.triangles.begin() + 2);  // one face (two triangles)
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 0.0);
  ASSERT_EQ(diagnosis.problems.size(), 1U);
  EXPECT_EQ(diagnosis.problems.front(), "not closed: 4 boundary edges used by only one triangle");
}

TEST(Repair, ReportsANonManifoldEdge) {
  // A fin glued to one box edge: that edge has three triangles, the fin's other two edges are open.
  TriangleMesh box = make_box(Vec3(1.0, 1.0, 1.0));
  const auto [a, b, unused] = box.triangles[0];
  box.vertices_m.emplace_back(5.0, 5.0, 5.0);
  box.triangles.push_back({a, b, static_cast<std::uint32_t>(box.vertices_m.size() - 1)});
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 0.0);
  EXPECT_TRUE(contains(diagnosis.problems, "non-manifold: 1 edge is shared by more than two triangles"));
  EXPECT_TRUE(contains(diagnosis.problems, "not closed: 2 boundary edges"));
}

TEST(Repair, ReportsANonOrientableStrip) {
  // A Moebius strip (12 quads, a half twist): one side only, so no consistent winding exists.
  constexpr int quads = 12;
  TriangleMesh strip;
  for (int i = 0; i < quads; ++i) {
    const double u = 2.0 * std::numbers::pi * i / quads;
    for (const double w : {-0.3, 0.3}) {
      strip.vertices_m.emplace_back((1.0 + w * std::cos(0.5 * u)) * std::cos(u),
                                    (1.0 + w * std::cos(0.5 * u)) * std::sin(u), w * std::sin(0.5 * u));
    }
  }
  for (std::uint32_t i = 0; i < quads; ++i) {
    const std::uint32_t top = 2 * i;
    const std::uint32_t bottom = 2 * i + 1;
    const bool last = i + 1 == quads;
    const std::uint32_t next_top = last ? 1 : 2 * i + 2;  // the twist swaps the sides
    const std::uint32_t next_bottom = last ? 0 : 2 * i + 3;
    strip.triangles.push_back({top, bottom, next_bottom});
    strip.triangles.push_back({top, next_bottom, next_top});
  }
  const MeshDiagnosis diagnosis = diagnose_and_repair(strip, 0.0);
  EXPECT_TRUE(contains(diagnosis.problems, "non-orientable"));
  EXPECT_TRUE(contains(diagnosis.problems, "not closed: 24 boundary edges"));  // its one rim: 2 x 12 edges
}

TEST(Repair, RemovesDegenerateAndDuplicateTriangles) {
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  const std::uint32_t a = box.triangles[3][0];
  const std::uint32_t b = box.triangles[3][1];
  box.vertices_m.push_back(0.5 * (box.vertices_m[a] + box.vertices_m[b]));  // on edge ab: zero area
  box.triangles.push_back({a, b, static_cast<std::uint32_t>(box.vertices_m.size() - 1)});
  box.triangles.push_back(box.triangles[5]);
  box.triangles.push_back({a, a, b});
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 1e-9);
  EXPECT_TRUE(diagnosis.problems.empty());
  EXPECT_TRUE(contains(diagnosis.repairs, "removed 2 degenerate (zero-area) triangles"));
  EXPECT_TRUE(contains(diagnosis.repairs, "removed 1 duplicate triangle"));
  EXPECT_TRUE(contains(diagnosis.repairs, "removed 1 unreferenced vertex"));
  EXPECT_EQ(box.triangles.size(), 12U);
  EXPECT_EQ(box.vertices_m.size(), 8U);
}

TEST(Repair, KeepsASliverThatClosesTheSurface) {
  // Split the box edge under triangles 0 and (its neighbour across the edge) with a T-junction: the
  // triangle on one side is cut in two at the edge midpoint m, and the zero-area triangle (a, m, b) fills
  // the other side's edge. Removing it would open three edges; the solid is unchanged with it.
  TriangleMesh box = make_box(Vec3(1.0, 2.0, 3.0));
  const auto [a, b, c] = box.triangles[0];
  box.vertices_m.push_back(0.5 * (box.vertices_m[a] + box.vertices_m[b]));
  const auto m = static_cast<std::uint32_t>(box.vertices_m.size() - 1);
  box.triangles[0] = {a, m, c};
  box.triangles.push_back({m, b, c});
  box.triangles.push_back({a, b, m});  // edge b->a is the neighbour's; a->b and the halves close here
  const MeshDiagnosis diagnosis = diagnose_and_repair(box, 1e-9);
  EXPECT_TRUE(diagnosis.problems.empty()) << ::testing::PrintToString(diagnosis.problems);
  EXPECT_TRUE(diagnosis.repairs.empty()) << ::testing::PrintToString(diagnosis.repairs);
  EXPECT_EQ(box.triangles.size(), 14U);
  EXPECT_NEAR(compute_mass_properties(box).volume_m3, 6.0, 1e-12);
}

TEST(Repair, ReportsBadInputWithoutCrashing) {
  TriangleMesh empty;
  EXPECT_EQ(diagnose_and_repair(empty, 0.0).problems, std::vector<std::string>{"empty mesh: no triangles"});
  TriangleMesh out_of_range = make_box(Vec3::Ones());
  out_of_range.triangles[2][1] = 99;
  EXPECT_TRUE(
      contains(diagnose_and_repair(out_of_range, 0.0).problems, "1 triangle refers to a vertex index"));
  TriangleMesh not_finite = make_box(Vec3::Ones());
  not_finite.vertices_m[4].y() = std::nan("");
  EXPECT_TRUE(contains(diagnose_and_repair(not_finite, 0.0).problems, "1 vertex has non-finite coordinates"));
}

}  // namespace
}  // namespace breakup::engine
