// Built-in shapes: closed and outward, placed as documented, mass properties against closed forms.
#include "engine/primitives.hpp"

#include "engine/mesh.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

namespace breakup::engine {
namespace {

constexpr double pi = std::numbers::pi;

/// Solid cuboid about its centre per unit density (standard table, e.g. Beer and Johnston, Vector
/// Mechanics for Engineers): I_xx = V (b^2 + c^2) / 12 and cyclic.
Mat3 box_inertia(const Vec3& size) {
  const Vec3 s2 = size.cwiseProduct(size);
  return (size.prod() / 12.0 * Vec3(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y())).asDiagonal();
}

/// Parallel-axis (Huygens-Steiner) term: inertia of a point volume V at d.
Mat3 steiner(double volume, const Vec3& d) {
  return volume * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
}

void expect_matrix_near(const Mat3& actual, const Mat3& expected, double relative) {
  EXPECT_LE((actual - expected).norm(), relative * expected.norm()) << "actual\n"
                                                                    << actual << "\nexpected\n"
                                                                    << expected;
}

/// Moments about the origin of a solid along x whose cross-section at x is a fixed shape scaled by r(x):
/// area k r^2, polar second moment j r^4, and (for shapes with N-fold symmetry, N >= 3) an isotropic
/// in-plane second moment j r^4 / 2 about each transverse axis. Circle: k = pi, j = pi/2. Regular N-gon
/// inscribed in radius r (N triangles of apex angle d = 2 pi/N from the centre): k = N sin(d)/2 and, from
/// a triangle's polar moment (A/6)(|p|^2 + |q|^2 + p.q), j = N sin(d) (2 + cos d)/12.
struct SlabMoments {
  double volume = 0.0;
  double first_x = 0.0;            ///< integral x dV
  double axial = 0.0;              ///< I_xx about the x axis
  double transverse_origin = 0.0;  ///< I_yy = I_zz about the origin
  SlabMoments& operator+=(const SlabMoments& o) {
    volume += o.volume;
    first_x += o.first_x;
    axial += o.axial;
    transverse_origin += o.transverse_origin;
    return *this;
  }
  SlabMoments& operator-=(const SlabMoments& o) {
    volume -= o.volume;
    first_x -= o.first_x;
    axial -= o.axial;
    transverse_origin -= o.transverse_origin;
    return *this;
  }
  double centroid_x() const { return first_x / volume; }
  Mat3 inertia_about_centroid() const {
    const double transverse = transverse_origin - volume * centroid_x() * centroid_x();
    return Vec3(axial, transverse, transverse).asDiagonal();
  }
};

struct SectionShape {
  double k;
  double j;
};
constexpr SectionShape circle{pi, pi / 2.0};
SectionShape polygon(int sides) {
  const double d = 2.0 * pi / sides;
  return {sides * std::sin(d) / 2.0, sides * std::sin(d) * (2.0 + std::cos(d)) / 12.0};
}

/// Slab integration by 5-point Gauss-Legendre on [x0, x1]: exact when r^2(x) is a polynomial of degree
/// <= 2 (the integrands are then of degree <= 6 < 10) - true for every shape here.
SlabMoments slab_integral(SectionShape shape, double x0, double x1, const std::function<double(double)>& r2) {
  const std::array<double, 5> nodes{0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                    0.9061798459386640};
  const std::array<double, 5> weights{0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                      0.2369268850561891, 0.2369268850561891};
  SlabMoments m;
  const double half = 0.5 * (x1 - x0);
  const double middle = 0.5 * (x1 + x0);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const double x = middle + half * nodes[i];
    const double w = half * weights[i];
    const double area = shape.k * r2(x);
    const double polar = shape.j * r2(x) * r2(x);
    m.volume += w * area;
    m.first_x += w * area * x;
    m.axial += w * polar;
    m.transverse_origin += w * (0.5 * polar + area * x * x);
  }
  return m;
}

/// Frustum slab: r linear from r0 at x0 to r1 at x1.
SlabMoments frustum_slab(SectionShape shape, double x0, double x1, double r0, double r1) {
  return slab_integral(shape, x0, x1, [=](double x) {
    const double r = r0 + (r1 - r0) * (x - x0) / (x1 - x0);
    return r * r;
  });
}

double relative_error(double actual, double expected) {
  return std::abs(actual - expected) / std::abs(expected);
}

double inertia_relative_error(const Mat3& actual, const Mat3& expected) {
  return (actual - expected).norm() / expected.norm();
}

void expect_closed_and_outward(const TriangleMesh& mesh) {
  TriangleMesh copy = mesh;
  const MeshDiagnosis diagnosis = diagnose_and_repair(copy, 1e-9 * largest_extent_m(mesh));
  EXPECT_TRUE(diagnosis.repairs.empty()) << diagnosis.repairs.front();
  EXPECT_TRUE(diagnosis.problems.empty()) << diagnosis.problems.front();
  EXPECT_GT(compute_mass_properties(mesh).volume_m3, 0.0);
}

TEST(SlabOracle, MatchesStandardTables) {
  // Solid cylinder r, L (centred): V = pi r^2 L, I_xx = V r^2/2, I_yy = V (3 r^2 + L^2)/12.
  const double r = 0.7;
  const double length = 2.3;
  const SlabMoments cylinder = frustum_slab(circle, -length / 2, length / 2, r, r);
  EXPECT_NEAR(cylinder.volume, pi * r * r * length, 1e-14);
  expect_matrix_near(cylinder.inertia_about_centroid(),
                     Vec3(cylinder.volume * r * r / 2, cylinder.volume * (3 * r * r + length * length) / 12,
                          cylinder.volume * (3 * r * r + length * length) / 12)
                         .asDiagonal(),
                     1e-14);
  // Cone, base radius r at x = 0, apex at x = h: V = pi r^2 h/3, centroid h/4 above the base,
  // I_xx = 3/10 V r^2, I_yy about the centroid = V (3 r^2/20 + 3 h^2/80).
  const double h = 1.9;
  const SlabMoments cone = frustum_slab(circle, 0.0, h, r, 0.0);
  EXPECT_NEAR(cone.volume, pi * r * r * h / 3, 1e-14);
  EXPECT_NEAR(cone.centroid_x(), h / 4, 1e-14);
  expect_matrix_near(cone.inertia_about_centroid(),
                     Vec3(0.3 * cone.volume * r * r, cone.volume * (3 * r * r / 20 + 3 * h * h / 80),
                          cone.volume * (3 * r * r / 20 + 3 * h * h / 80))
                         .asDiagonal(),
                     1e-14);
  // Spherical cap of height c on a sphere of radius R (r^2 = 2 R x - x^2 from the pole):
  // V = pi c^2 (3 R - c)/3.
  const double big_r = 1.5;
  const double c = 0.4;
  const SlabMoments cap = slab_integral(circle, 0.0, c, [=](double x) { return 2 * big_r * x - x * x; });
  EXPECT_NEAR(cap.volume, pi * c * c * (3 * big_r - c) / 3, 1e-14);
  // Whole sphere: I = 2/5 V R^2.
  const SlabMoments ball =
      slab_integral(circle, -big_r, big_r, [=](double x) { return big_r * big_r - x * x; });
  EXPECT_NEAR(ball.volume, 4.0 / 3.0 * pi * std::pow(big_r, 3), 1e-13);
  expect_matrix_near(ball.inertia_about_centroid(), (0.4 * ball.volume * big_r * big_r) * Mat3::Identity(),
                     1e-14);
}

TEST(Box, ExactMassPropertiesAndPlacement) {
  const Vec3 size(0.4, 1.2, 2.5);
  const TriangleMesh box = make_box(size);
  EXPECT_EQ(box.triangles.size(), 12U);
  expect_closed_and_outward(box);
  const Aabb aabb = bounding_box(box);
  EXPECT_EQ(aabb.min_m, -0.5 * size);
  EXPECT_EQ(aabb.max_m, 0.5 * size);
  const MassProperties props = compute_mass_properties(box);
  EXPECT_NEAR(props.volume_m3, size.prod(), 1e-12 * size.prod());
  expect_matrix_near(props.inertia_about_centroid_m5, box_inertia(size), 1e-12);
}

TEST(HollowBox, SealedIsOuterMinusInnerBox) {
  const Vec3 outer(2.0, 1.0, 3.0);
  const double wall = 0.1;
  const TriangleMesh shell = make_hollow_box(outer, wall, std::nullopt);
  EXPECT_EQ(shell.triangles.size(), 24U);
  expect_closed_and_outward(shell);
  // Difference of two concentric boxes (box table above).
  const Vec3 inner = outer - Vec3::Constant(2 * wall);
  const MassProperties props = compute_mass_properties(shell);
  EXPECT_NEAR(props.volume_m3, outer.prod() - inner.prod(), 1e-12);
  EXPECT_LE(props.centroid_m.norm(), 1e-14);
  expect_matrix_near(props.inertia_about_centroid_m5, box_inertia(outer) - box_inertia(inner), 1e-9);
}

TEST(HollowBox, OpenOnEachFaceIsACupWithARim) {
  const Vec3 outer(2.0, 1.0, 3.0);
  const double wall = 0.1;
  const std::array<const char*, 6> names{"-x", "+x", "-y", "+y", "-z", "+z"};
  for (int face = 0; face < 6; ++face) {
    SCOPED_TRACE(names[static_cast<std::size_t>(face)]);
    ASSERT_EQ(parse_face(names[static_cast<std::size_t>(face)]), face);
    const TriangleMesh cup = make_hollow_box(outer, wall, face);
    EXPECT_EQ(cup.triangles.size(), 28U);  // 5 outer + 5 cavity faces + 4 rim quads, 2 triangles each
    expect_closed_and_outward(cup);
    // The cavity: outer - 2t across, outer - t deep, its centre moved t/2 towards the open face.
    const int axis = face / 2;
    const double side = face % 2 == 1 ? 1.0 : -1.0;
    Vec3 cavity = outer - Vec3::Constant(2 * wall);
    cavity[axis] = outer[axis] - wall;
    Vec3 cavity_centre = Vec3::Zero();
    cavity_centre[axis] = side * wall / 2;
    const double volume = outer.prod() - cavity.prod();
    const Vec3 centroid = -cavity.prod() * cavity_centre / volume;
    const Mat3 about_origin =
        box_inertia(outer) - (box_inertia(cavity) + steiner(cavity.prod(), cavity_centre));
    const Mat3 expected = about_origin - steiner(volume, centroid);
    const MassProperties props = compute_mass_properties(cup);
    EXPECT_NEAR(props.volume_m3, volume, 1e-12 * volume);
    EXPECT_LE((props.centroid_m - centroid).norm(), 1e-12);
    expect_matrix_near(props.inertia_about_centroid_m5, expected, 1e-9);
    // The open side: no outer face there, the bounding box is still the outer box.
    EXPECT_EQ(bounding_box(cup).max_m, 0.5 * outer);
  }
  EXPECT_EQ(parse_face("x"), std::nullopt);
  EXPECT_EQ(parse_face("+X"), std::nullopt);
}

TEST(Cylinder, ExactForThePolygonalPrismAndConvergesToTheCircle) {
  const double r = 0.5;
  const double length = 1.7;
  double previous_error = std::numeric_limits<double>::infinity();
  for (const int n : {8, 16, 32, 64, 128, 256}) {
    SCOPED_TRACE(n);
    const TriangleMesh mesh = make_cylinder(r, length, n);
    EXPECT_EQ(mesh.triangles.size(), 4U * static_cast<std::size_t>(n));
    expect_closed_and_outward(mesh);
    const Aabb aabb = bounding_box(mesh);
    EXPECT_EQ(aabb.min_m.x(), -length / 2);
    EXPECT_EQ(aabb.max_m.x(), length / 2);
    EXPECT_EQ(aabb.max_m.y(), r);  // azimuth 0 on +y
    const MassProperties props = compute_mass_properties(mesh);
    const SlabMoments prism = frustum_slab(polygon(n), -length / 2, length / 2, r, r);
    EXPECT_NEAR(props.volume_m3, prism.volume, 1e-12 * prism.volume);
    EXPECT_LE(props.centroid_m.norm(), 1e-14);
    expect_matrix_near(props.inertia_about_centroid_m5, prism.inertia_about_centroid(), 1e-9);
    // Inscribed polygon: the area ratio is exactly sin(d)/d, d = 2 pi/N.
    const SlabMoments round = frustum_slab(circle, -length / 2, length / 2, r, r);
    const double d = 2 * pi / n;
    const double error = relative_error(props.volume_m3, round.volume);
    EXPECT_NEAR(error, 1 - std::sin(d) / d, 1e-12);
    EXPECT_LT(error, previous_error / 3.9);  // second order: / 4 per doubling
    previous_error = error;
  }
}

TEST(HollowCylinder, ExactDifferenceOfPrisms) {
  const double outer = 0.6;
  const double inner = 0.45;
  const double length = 1.1;
  for (const int n : {6, 24, 96}) {
    SCOPED_TRACE(n);
    const TriangleMesh tube = make_hollow_cylinder(outer, inner, length, n);
    EXPECT_EQ(tube.triangles.size(), 8U * static_cast<std::size_t>(n));
    expect_closed_and_outward(tube);
    SlabMoments expected = frustum_slab(polygon(n), -length / 2, length / 2, outer, outer);
    expected -= frustum_slab(polygon(n), -length / 2, length / 2, inner, inner);
    const MassProperties props = compute_mass_properties(tube);
    EXPECT_NEAR(props.volume_m3, expected.volume, 1e-12 * expected.volume);
    expect_matrix_near(props.inertia_about_centroid_m5, expected.inertia_about_centroid(), 1e-9);
  }
  // Continuous tube (standard table): V = pi (ro^2 - ri^2) L, I_xx = V (ro^2 + ri^2)/2; at N = 256 the
  // polygon's area ratio sin(d)/d bounds the error.
  const MassProperties fine = compute_mass_properties(make_hollow_cylinder(outer, inner, length, 256));
  const double volume = pi * (outer * outer - inner * inner) * length;
  const double d = 2 * pi / 256;
  EXPECT_NEAR(relative_error(fine.volume_m3, volume), 1 - std::sin(d) / d, 1e-12);
  EXPECT_LT(
      relative_error(fine.inertia_about_centroid_m5(0, 0), volume * (outer * outer + inner * inner) / 2),
      2 * (1 - std::sin(d) / d));
}

TEST(Frustum, ExactForThePolygonalFrustumAndCone) {
  const double length = 0.9;
  for (const auto& [start, end] :
       std::vector<std::pair<double, double>>{{0.5, 0.2}, {0.2, 0.5}, {0.4, 0.0}, {0.0, 0.3}}) {
    for (const int n : {5, 32}) {
      SCOPED_TRACE(std::to_string(start) + " " + std::to_string(end) + " " + std::to_string(n));
      const TriangleMesh mesh = make_frustum(start, end, length, n);
      // Side: two triangles per quad, or one per sector towards an apex; one fan per end cap.
      const std::size_t per_sector =
          (start > 0 && end > 0 ? 2U : 1U) + (start > 0 ? 1U : 0U) + (end > 0 ? 1U : 0U);
      EXPECT_EQ(mesh.triangles.size(), per_sector * static_cast<std::size_t>(n));
      expect_closed_and_outward(mesh);
      const Aabb aabb = bounding_box(mesh);
      EXPECT_EQ(aabb.min_m.x(), 0.0);
      EXPECT_EQ(aabb.max_m.x(), length);
      const SlabMoments expected = frustum_slab(polygon(n), 0.0, length, start, end);
      const MassProperties props = compute_mass_properties(mesh);
      EXPECT_NEAR(props.volume_m3, expected.volume, 1e-12 * expected.volume);
      EXPECT_NEAR(props.centroid_m.x(), expected.centroid_x(), 1e-12);
      EXPECT_LE(props.centroid_m.tail<2>().norm(), 1e-14);
      expect_matrix_near(props.inertia_about_centroid_m5, expected.inertia_about_centroid(), 1e-9);
    }
  }
}

TEST(Sphere, IcosphereConvergesWithinTheInscribedBounds) {
  const double r = 1.3;
  const double volume = 4.0 / 3.0 * pi * r * r * r;  // ball: V = 4/3 pi R^3, I = 2/5 V R^2
  double previous_error = std::numeric_limits<double>::infinity();
  for (int n = 0; n <= 5; ++n) {
    SCOPED_TRACE(n);
    const TriangleMesh mesh = make_sphere(r, n);
    EXPECT_EQ(mesh.triangles.size(), 20U * (1U << (2 * n)));
    expect_closed_and_outward(mesh);
    const PanelSet panels = compute_panels(mesh);
    // Convex polyhedron with its vertices on the sphere: it contains the ball of radius r_in (the least
    // distance from the centre to a face plane) and lies in the sphere. Volume, the (non-negative
    // integrand) inertia and the surface area are monotone under inclusion of convex bodies.
    double r_in = r;
    double area = 0.0;
    for (std::size_t i = 0; i < panels.area_m2.size(); ++i) {
      r_in = std::min(r_in, panels.normal[i].dot(panels.centroid_m[i]));
      area += panels.area_m2[i];
    }
    const MassProperties props = compute_mass_properties(mesh);
    EXPECT_LE(props.centroid_m.norm(), 1e-14);
    EXPECT_GT(props.volume_m3, 4.0 / 3.0 * pi * std::pow(r_in, 3));
    EXPECT_LT(props.volume_m3, volume);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_GT(props.inertia_about_centroid_m5(axis, axis), 0.4 * 4.0 / 3.0 * pi * std::pow(r_in, 5));
      EXPECT_LT(props.inertia_about_centroid_m5(axis, axis), 0.4 * volume * r * r);
    }
    EXPECT_GT(area, 4 * pi * r_in * r_in);
    EXPECT_LT(area, 4 * pi * r * r);
    const double error = relative_error(props.volume_m3, volume);
    EXPECT_LT(error, previous_error / 3.0);  // second order in the edge length, which halves per level
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-3);  // level 5 (20480 triangles): measured 5.4e-4
}

TEST(SphereCone, PlacementAndConvergenceToCapPlusFrustum) {
  const double nose = 0.3;
  const double base = 0.9;
  const double half_angle = 20.0 * pi / 180.0;
  const double tangent_x = nose * (1 - std::sin(half_angle));
  const double tangent_r = nose * std::cos(half_angle);
  const double base_x = tangent_x + (base - tangent_r) / std::tan(half_angle);
  // Spherical cap r^2 = 2 R x - x^2 up to the tangent point, then the cone (slab oracle checked against
  // the tables in SlabOracle.MatchesStandardTables).
  SlabMoments exact = slab_integral(circle, 0.0, tangent_x, [=](double x) { return 2 * nose * x - x * x; });
  exact += frustum_slab(circle, tangent_x, base_x, tangent_r, base);
  double previous_error = std::numeric_limits<double>::infinity();
  for (const int n : {16, 32, 64, 128, 256}) {
    SCOPED_TRACE(n);
    const TriangleMesh mesh = make_sphere_cone(nose, base, half_angle, n);
    expect_closed_and_outward(mesh);
    const Aabb aabb = bounding_box(mesh);
    EXPECT_EQ(aabb.min_m.x(), 0.0);  // nose tip at the origin
    EXPECT_NEAR(aabb.max_m.x(), base_x, 1e-15);
    EXPECT_EQ(aabb.max_m.y(), base);
    const MassProperties props = compute_mass_properties(mesh);
    const double error = relative_error(props.volume_m3, exact.volume);
    const double inertia_error =
        inertia_relative_error(props.inertia_about_centroid_m5, exact.inertia_about_centroid());
    // All vertices on the true surface of a convex body: the mesh is inside it. Both the azimuthal polygon
    // (area ratio sin(d)/d ~ 1 - d^2/6) and the meridian chords (sagitta R d^2/8 at step d) lose O(d^2).
    const double d = 2 * pi / n;
    EXPECT_LT(props.volume_m3, exact.volume);
    EXPECT_LT(error, d * d / 6 + d * d / 4);
    EXPECT_LT(inertia_error, 2 * (d * d / 6 + d * d / 4));
    EXPECT_NEAR(props.centroid_m.x(), exact.centroid_x(), 2 * d * d * base_x);
    EXPECT_LT(error, previous_error / 3.5);
    previous_error = error;
  }
}

}  // namespace
}  // namespace breakup::engine
