// Flow shadowing with Embree against geometry with known shadows and a brute-force ray/triangle oracle.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "engine/aerothermo.hpp"
#include "engine/mesh.hpp"
#include "engine/primitives.hpp"
#include "engine/shadow.hpp"

namespace breakup::engine {
namespace {

constexpr double pi = std::numbers::pi;

Mat3 rotation(double angle_rad, const Vec3& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).matrix();
}

std::size_t count_windward(const PanelSet& panels, const Vec3& flow_dir) {
  std::size_t n = 0;
  for (const Vec3& normal : panels.normal) n += normal.dot(flow_dir) < 0.0 ? 1 : 0;
  return n;
}

/// Windward area projected on the plane normal to the flow, split into shadowed and total.
std::pair<double, double> projected_shadowed_and_total(const PanelSet& panels, const Vec3& flow_dir,
                                                       const std::vector<std::uint8_t>& flags) {
  double shadowed = 0.0;
  double total = 0.0;
  const Vec3 f = flow_dir.normalized();
  for (std::size_t i = 0; i < panels.normal.size(); ++i) {
    const double sin_theta = -panels.normal[i].dot(f);
    if (sin_theta <= 0.0) continue;
    total += sin_theta * panels.area_m2[i];
    if (flags[i] != 0) shadowed += sin_theta * panels.area_m2[i];
  }
  return {shadowed, total};
}

TEST(ShadowScene, ConvexBodyAloneCastsNoRays) {
  // A ray leaving a convex surface outwards (upstream from a windward panel, or along a leeward panel's
  // normal) never meets the surface again, so the convex shortcut is exact: all zero, no ray cast.
  const TriangleMesh sphere = make_sphere(1.0, 4);
  const PanelSet panels = compute_panels(sphere);
  ShadowScene scene;
  const int body = scene.add_body(sphere);
  EXPECT_TRUE(scene.is_convex(body));
  scene.set_pose(body, rotation(0.7, Vec3(1.0, 2.0, -0.5)), Vec3(0.3, -0.2, 0.1));
  scene.commit();
  std::vector<std::uint8_t> flags(panels.normal.size(), 7);
  for (const Vec3& flow : {Vec3(-1.0, 0.0, 0.0), Vec3(0.3, -0.8, 0.52), Vec3(0.0, 0.0, 1.0)}) {
    for (const ShadowRays rays : {ShadowRays::windward_only, ShadowRays::all_panels}) {
      EXPECT_EQ(scene.compute_shadowed(body, panels, flow, flags, rays), 0u);
      for (const std::uint8_t f : flags) ASSERT_EQ(f, 0);
    }
  }
  // A box too (flat faces meeting at convex edges: coplanar triangle pairs are within the tolerance).
  const TriangleMesh box = make_box(Vec3(1.0, 2.0, 0.5));
  const PanelSet box_panels = compute_panels(box);
  ShadowScene box_scene;
  const int b = box_scene.add_body(box);
  EXPECT_TRUE(box_scene.is_convex(b));
  box_scene.commit();
  std::vector<std::uint8_t> box_flags(box_panels.normal.size(), 7);
  EXPECT_EQ(
      box_scene.compute_shadowed(b, box_panels, Vec3(-1.0, -1.0, -1.0), box_flags, ShadowRays::all_panels),
      0u);
  for (const std::uint8_t f : box_flags) EXPECT_EQ(f, 0);
  EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
}

TEST(ShadowScene, ConvexityDetection) {
  // Not convex: a tube (concave inner wall), a hollow box (two shells, the inner one inward), an open
  // mesh, two disjoint spheres in one mesh (each shell convex, the union not), and a sphere with one vertex
  // pushed inwards by 1 % of the radius (a dent well above the 1e-6 tolerance).
  ShadowScene scene;
  EXPECT_FALSE(scene.is_convex(scene.add_body(make_hollow_cylinder(1.0, 0.8, 2.0, 32))));
  EXPECT_FALSE(scene.is_convex(scene.add_body(make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.1, std::nullopt))));
  EXPECT_FALSE(scene.is_convex(scene.add_body(make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.1, 0))));
  TriangleMesh open = make_box(Vec3(1.0, 1.0, 1.0));
  open.triangles.pop_back();
  EXPECT_FALSE(scene.is_convex(scene.add_body(open)));
  TriangleMesh two = make_sphere(1.0, 2);
  TriangleMesh other = make_sphere(1.0, 2);
  transform_mesh(other, Mat3::Identity(), Vec3(3.0, 0.0, 0.0));
  append_mesh(two, other);
  EXPECT_FALSE(scene.is_convex(scene.add_body(two)));
  TriangleMesh dented = make_sphere(1.0, 3);
  dented.vertices_m[0] *= 0.99;
  EXPECT_FALSE(scene.is_convex(scene.add_body(dented)));
  EXPECT_TRUE(scene.is_convex(scene.add_body(make_cylinder(1.0, 2.0, 64))));
  EXPECT_TRUE(scene.is_convex(scene.add_body(make_frustum(1.0, 0.3, 2.0, 48))));
  EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
}

TEST(ShadowScene, RaysAreCastUnlessTheQueriedConvexBodyIsAlone) {
  // Concave body alone: one ray per windward panel (windward_only) or per panel (all_panels). Two convex
  // bodies: rays again; disabling the other one brings the shortcut back.
  const TriangleMesh tube = make_hollow_cylinder(1.0, 0.8, 2.0, 32);
  const PanelSet tube_panels = compute_panels(tube);
  ShadowScene scene;
  const int tube_id = scene.add_body(tube);
  scene.commit();
  const Vec3 flow(0.3, -1.0, 0.2);
  std::vector<std::uint8_t> tube_flags(tube_panels.normal.size());
  EXPECT_EQ(scene.compute_shadowed(tube_id, tube_panels, flow, tube_flags),
            count_windward(tube_panels, flow));
  EXPECT_EQ(scene.compute_shadowed(tube_id, tube_panels, flow, tube_flags, ShadowRays::all_panels),
            tube_panels.normal.size());

  const TriangleMesh sphere = make_sphere(1.0, 3);
  const PanelSet panels = compute_panels(sphere);
  ShadowScene pair;
  const int first = pair.add_body(sphere);
  const int second = pair.add_body(sphere);
  pair.set_pose(second, Mat3::Identity(), Vec3(5.0, 0.0, 0.0));
  pair.commit();
  std::vector<std::uint8_t> flags(panels.normal.size());
  EXPECT_EQ(pair.compute_shadowed(first, panels, flow, flags), count_windward(panels, flow));
  EXPECT_EQ(pair.compute_shadowed(first, panels, flow, flags, ShadowRays::all_panels), panels.normal.size());
  pair.set_enabled(second, false);
  pair.commit();
  EXPECT_EQ(pair.compute_shadowed(first, panels, flow, flags, ShadowRays::all_panels), 0u);
  EXPECT_TRUE(pair.first_error().empty()) << pair.first_error();
}

TEST(ShadowScene, LeeSideInAnotherBodysWake) {
  // Sphere of radius R at the origin, the air moving along -x, a square plate (side 2a) at x = -d behind
  // it. A leeward panel's normal ray from R n meets the plane x = -d at (n_y, n_z) d / |n_x| (n_x < 0),
  // so it is blocked iff both |n_y| and |n_z| are below a |n_x| / d: the slow analytic oracle. Panels
  // within 1e-3 of that boundary (the centroid sits inside the sphere by the sagitta) are not compared.
  const double a = 1.5;
  const double d = 3.0;
  const TriangleMesh sphere = make_sphere(1.0, 4);
  const PanelSet panels = compute_panels(sphere);
  ShadowScene scene;
  const int ball = scene.add_body(sphere);
  const int plate = scene.add_body(make_box(Vec3(0.02, 2.0 * a, 2.0 * a)));
  scene.set_pose(plate, Mat3::Identity(), Vec3(-d, 0.0, 0.0));
  scene.commit();
  const Vec3 flow(-1.0, 0.0, 0.0);
  std::vector<std::uint8_t> flags(panels.normal.size());
  scene.compute_shadowed(ball, panels, flow, flags, ShadowRays::all_panels);
  std::size_t blocked = 0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < panels.normal.size(); ++i) {
    const Vec3& n = panels.normal[i];
    if (n.dot(flow) < 0.0) {
      EXPECT_EQ(flags[i], 0) << i;  // windward: nothing upstream
      continue;
    }
    if (!(n.x() < 0.0)) {
      EXPECT_EQ(flags[i], 0) << i;  // the normal ray never reaches x = -d
      continue;
    }
    const double limit = a * std::abs(n.x()) / d;
    const double margin = std::max(std::abs(n.y()), std::abs(n.z())) - limit;
    if (std::abs(margin) < 1e-3) continue;
    ++compared;
    const bool expected = margin < 0.0;
    blocked += expected ? 1 : 0;
    EXPECT_EQ(flags[i] != 0, expected) << i;
  }
  EXPECT_GT(blocked, compared / 10);
  EXPECT_GT(compared, panels.normal.size() / 3);
}

TEST(ShadowScene, SphereBehindSquarePlate) {
  // A square plate of side 2a (a < R) upstream of a sphere of radius R, centred on the flow axis: the
  // shadowed part of the windward projected area is 4 a^2 / (pi R^2). Icosphere with 6 subdivisions
  // (81 920 facets): a facet is shadowed or not by its centroid, so the shadow edge is resolved to a facet
  // size (0.016 R), which averages out along the square's perimeter: tolerance 0.5 % (the brief's).
  const double radius = 1.0;
  const double a = 0.6;
  const TriangleMesh sphere = make_sphere(radius, 6);
  const PanelSet panels = compute_panels(sphere);
  ShadowScene scene;
  const int plate = scene.add_body(make_box(Vec3(0.02, 2.0 * a, 2.0 * a)));
  const int ball = scene.add_body(sphere);
  scene.set_pose(plate, Mat3::Identity(), Vec3(3.0, 0.0, 0.0));  // upstream: the air moves along -x
  const Mat3 R_OB = rotation(1.1, Vec3(0.2, 1.0, 0.4));          // the sphere's body axes turned: same answer
  scene.set_pose(ball, R_OB, Vec3::Zero());
  scene.commit();
  const Vec3 flow_O(-1.0, 0.0, 0.0);
  const Vec3 flow_B = R_OB.transpose() * flow_O;
  std::vector<std::uint8_t> flags(panels.normal.size());
  const std::size_t rays = scene.compute_shadowed(ball, panels, flow_B, flags);
  EXPECT_EQ(rays, count_windward(panels, flow_B));
  const auto [shadowed, total] = projected_shadowed_and_total(panels, flow_B, flags);
  const double expected = 4.0 * a * a / (pi * radius * radius);
  EXPECT_NEAR(shadowed / total, expected, 0.005 * expected);
  RecordProperty("shadowed_fraction", std::to_string(shadowed / total));
  // With leeward rays too: the windward flags are the same and no leeward normal ray meets the plate.
  std::vector<std::uint8_t> all_flags(panels.normal.size());
  EXPECT_EQ(scene.compute_shadowed(ball, panels, flow_B, all_flags, ShadowRays::all_panels),
            panels.normal.size());
  EXPECT_EQ(all_flags, flags);

  // Disabled, the plate casts no shadow.
  scene.set_enabled(plate, false);
  scene.commit();
  scene.compute_shadowed(ball, panels, flow_B, flags);
  for (const std::uint8_t f : flags) ASSERT_EQ(f, 0);
  EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
}

// ---- Brute-force oracle
// -------------------------------------------------------------------------------------

struct OracleHit {
  bool hit = false;
  bool ambiguous = false;  // within the tolerance of an edge, of the ray origin, or parallel to a triangle
};

/// Moller-Trumbore in double against every triangle (already in O). A ray counts as ambiguous when some
/// triangle's barycentric coordinates are within `edge_margin` of its boundary, or the hit distance is
/// within `near_margin_m` of the origin, or the ray is within 1e-9 of parallel to a triangle it crosses the
/// plane of near the triangle: there float Embree and the double oracle may legitimately disagree.
OracleHit oracle_occluded(const Vec3& origin, const Vec3& dir,
                          const std::vector<std::array<Vec3, 3>>& triangles) {
  constexpr double edge_margin = 1e-5;
  constexpr double near_margin_m = 1e-5;
  OracleHit result;
  for (const auto& tri : triangles) {
    const Vec3 e1 = tri[1] - tri[0];
    const Vec3 e2 = tri[2] - tri[0];
    const Vec3 p = dir.cross(e2);
    const double det = e1.dot(p);
    const double scale = e1.norm() * e2.norm();
    if (std::abs(det) < 1e-9 * scale) continue;  // parallel: no proper crossing
    const Vec3 s = origin - tri[0];
    const double u = s.dot(p) / det;
    const Vec3 q = s.cross(e1);
    const double v = dir.dot(q) / det;
    const double t = e2.dot(q) / det;
    const double w = 1.0 - u - v;
    const double inside_margin = std::min({u, v, w});
    if (t < -near_margin_m) continue;
    if (std::abs(inside_margin) < edge_margin || std::abs(t) < near_margin_m) {
      if (inside_margin > -edge_margin) result.ambiguous = true;
      continue;
    }
    if (inside_margin > 0.0 && t > 0.0) result.hit = true;
  }
  return result;
}

/// Triangle soup of `count` random triangles of size ~0.5 m in a 2 m cube (uniform doubles from the raw
/// mt19937 output, which the standard fixes, not from a std:: distribution).
TriangleMesh random_soup(std::mt19937& rng, int count) {
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  TriangleMesh mesh;
  for (int k = 0; k < count; ++k) {
    const Vec3 centre(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0));
    const auto first = static_cast<std::uint32_t>(mesh.vertices_m.size());
    for (int j = 0; j < 3; ++j) {
      mesh.vertices_m.push_back(centre +
                                0.3 * Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)));
    }
    mesh.triangles.push_back({first, first + 1, first + 2});
  }
  return mesh;
}

/// Appends the triangles of `mesh` posed at (R, r) in O, as the oracle takes them.
void append_posed_triangles(const TriangleMesh& mesh, const Mat3& R, const Vec3& r,
                            std::vector<std::array<Vec3, 3>>& triangles_O) {
  for (const auto& t : mesh.triangles) {
    triangles_O.push_back(
        {R * mesh.vertices_m[t[0]] + r, R * mesh.vertices_m[t[1]] + r, R * mesh.vertices_m[t[2]] + r});
  }
}

/// Counts of one oracle comparison (summed over trials).
struct OracleTally {
  std::size_t compared = 0;  ///< flags checked against an unambiguous oracle answer
  std::size_t hits = 0;      ///< of those, shadowed
  std::size_t cast = 0;      ///< rays compute_shadowed reports as cast
  std::size_t traced = 0;    ///< rays it handed to Embree
};

/// One flow direction: compute_shadowed for `body` (posed at R, r; rays lifted by `lift_m` as documented),
/// then every ray it answers checked against the oracle (windward rays upstream, with `all_panels` leeward
/// rays along the panel normal). Mismatches are test failures naming `trial` and the panel.
void check_flow_against_oracle(ShadowScene& scene, int body, const PanelSet& panels, const Mat3& R,
                               const Vec3& r, double lift_m,
                               const std::vector<std::array<Vec3, 3>>& triangles_O, const Vec3& flow_B,
                               bool all_panels, int trial, std::vector<std::uint8_t>& flags,
                               OracleTally& tally) {
  std::size_t traced_now = 0;
  tally.cast +=
      scene.compute_shadowed(body, panels, flow_B, flags,
                             all_panels ? ShadowRays::all_panels : ShadowRays::windward_only, &traced_now);
  tally.traced += traced_now;
  for (std::size_t i = 0; i < panels.normal.size(); ++i) {
    const bool windward = panels.normal[i].dot(flow_B) < 0.0;
    if (!windward && !all_panels) continue;
    const Vec3 origin = R * (panels.centroid_m[i] + lift_m * panels.normal[i]) + r;
    const Vec3 direction = windward ? Vec3(-(R * flow_B)) : Vec3(R * panels.normal[i]);
    const OracleHit expected = oracle_occluded(origin, direction, triangles_O);
    if (expected.ambiguous) continue;
    ++tally.compared;
    tally.hits += expected.hit ? 1 : 0;
    EXPECT_EQ(flags[i] != 0, expected.hit) << "trial " << trial << " panel " << i;
  }
}

TEST(ShadowScene, AgreesWithBruteForceOracle) {
  // Two random triangle soups (self-shadowing and mutual shadowing) at random poses, many flow directions;
  // the oracle reproduces the documented ray: origin lifted along the normal by 1e-5 of the body scale.
  std::mt19937 rng(20240611u);
  const TriangleMesh soup_a = random_soup(rng, 80);
  const TriangleMesh soup_b = random_soup(rng, 80);
  const std::array<Mat3, 2> R{rotation(0.4, Vec3(1.0, -1.0, 0.3)), rotation(2.1, Vec3(0.0, 1.0, 1.0))};
  const std::array<Vec3, 2> r{Vec3(0.2, 0.1, -0.3), Vec3(0.9, -0.6, 0.5)};
  ShadowScene scene;
  const std::array<int, 2> ids{scene.add_body(soup_a), scene.add_body(soup_b)};
  for (int k = 0; k < 2; ++k)
    scene.set_pose(ids[static_cast<std::size_t>(k)], R[static_cast<std::size_t>(k)],
                   r[static_cast<std::size_t>(k)]);
  scene.commit();

  std::vector<std::array<Vec3, 3>> triangles_O;
  const std::array<const TriangleMesh*, 2> meshes{&soup_a, &soup_b};
  for (std::size_t k = 0; k < 2; ++k) append_posed_triangles(*meshes[k], R[k], r[k], triangles_O);
  const PanelSet panels = compute_panels(soup_a);
  double body_radius = 0.0;
  for (const Vec3& v : soup_a.vertices_m) body_radius = std::max(body_radius, v.norm());
  const double lift = 1e-5 * (body_radius + r[0].norm());

  // Odd trials use ShadowRays::all_panels: leeward rays go along the panel's own normal.
  std::size_t compared = 0;
  std::size_t ambiguous = 0;
  std::size_t hits = 0;
  std::size_t leeward_compared = 0;
  std::vector<std::uint8_t> flags(panels.normal.size());
  for (int trial = 0; trial < 200; ++trial) {
    const double z = 2.0 * (static_cast<double>(rng()) / 4294967296.0) - 1.0;
    const double phi = 2.0 * pi * (static_cast<double>(rng()) / 4294967296.0);
    const Vec3 flow_B(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
    const bool all_panels = trial % 2 == 1;
    scene.compute_shadowed(ids[0], panels, flow_B, flags,
                           all_panels ? ShadowRays::all_panels : ShadowRays::windward_only);
    for (std::size_t i = 0; i < panels.normal.size(); ++i) {
      const bool windward = panels.normal[i].dot(flow_B) < 0.0;
      if (!windward && !all_panels) {
        EXPECT_EQ(flags[i], 0);
        continue;
      }
      const Vec3 origin = R[0] * (panels.centroid_m[i] + lift * panels.normal[i]) + r[0];
      const Vec3 direction = windward ? Vec3(-(R[0] * flow_B)) : Vec3(R[0] * panels.normal[i]);
      const OracleHit expected = oracle_occluded(origin, direction, triangles_O);
      if (expected.ambiguous) {
        ++ambiguous;
        continue;
      }
      ++compared;
      leeward_compared += windward ? 0 : 1;
      hits += expected.hit ? 1 : 0;
      EXPECT_EQ(flags[i] != 0, expected.hit) << "trial " << trial << " panel " << i;
    }
  }
  RecordProperty("compared", static_cast<int>(compared));
  RecordProperty("ambiguous", static_cast<int>(ambiguous));
  RecordProperty("hits", static_cast<int>(hits));
  EXPECT_GT(compared, 5000u);
  EXPECT_GT(leeward_compared, compared / 5);
  EXPECT_GT(hits, compared / 10);             // the soups really do shadow themselves and each other
  EXPECT_LT(ambiguous, compared / 1000 + 1);  // edge cases are rare
}

TEST(ShadowScene, BodyInsideClosedHollowBoxGetsNoLoad) {
  // Every upstream or normal ray from the inner sphere meets the box walls, so the sphere gets zero force
  // and heat in every regime; the box's inner walls are shadowed by its outer walls (windward) or by the
  // opposite wall (leeward), so the box loads like a solid box.
  const TriangleMesh hollow = make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.1, std::nullopt);
  const TriangleMesh ball = make_sphere(0.5, 3);
  const PanelSet hollow_panels = compute_panels(hollow);
  const PanelSet ball_panels = compute_panels(ball);
  const PanelSet solid_panels = compute_panels(make_box(Vec3(2.0, 2.0, 2.0)));
  ShadowScene scene;
  const int box_id = scene.add_body(hollow);
  const int ball_id = scene.add_body(ball);
  scene.set_pose(box_id, rotation(0.3, Vec3(0.0, 0.0, 1.0)), Vec3(0.05, 0.0, 0.0));
  scene.set_pose(ball_id, rotation(0.3, Vec3(0.0, 0.0, 1.0)), Vec3(0.1, 0.2, -0.1));
  scene.commit();

  GasState gas;  // 70 km USSA-76 (physics.md §1.3) in the free-molecular regime via a tiny L_ref below
  gas.temperature_K = 219.59;
  gas.density_kg_m3 = 8.2829e-5;
  gas.gamma = 1.4;
  gas.gas_constant_J_kgK = 287.053;
  gas.pressure_Pa = gas.density_kg_m3 * gas.gas_constant_J_kgK * gas.temperature_K;
  gas.speed_of_sound_m_s = std::sqrt(1.4 * gas.gas_constant_J_kgK * gas.temperature_K);
  gas.cp_J_kgK = 3.5 * gas.gas_constant_J_kgK;
  gas.viscosity_Pa_s = 1.4377e-5;
  gas.conductivity_W_mK = 0.0197;
  gas.mean_free_path_m = 9.81e-4;
  for (const Vec3& flow : {Vec3(-1.0, 0.0, 0.0), Vec3(0.5, -0.7, 0.2), Vec3(0.0, 0.0, 1.0)}) {
    std::vector<std::uint8_t> ball_flags(ball_panels.normal.size());
    std::vector<std::uint8_t> box_flags(hollow_panels.normal.size());
    for (const double knudsen : {1e-4, 1.0, 1e3}) {
      // What the simulation passes: leeward rays whenever leeward panels carry loads.
      const ShadowRays rays =
          leeward_panels_loaded(knudsen, AeroSettings{}) ? ShadowRays::all_panels : ShadowRays::windward_only;
      EXPECT_EQ(
          scene.compute_shadowed(ball_id, ball_panels, flow, ball_flags, rays),
          rays == ShadowRays::all_panels ? ball_panels.normal.size() : count_windward(ball_panels, flow));
      scene.compute_shadowed(box_id, hollow_panels, flow, box_flags, rays);
      AeroInput in;
      in.gas = gas;
      in.v_air_B_m_s = 7500.0 * flow.normalized();
      in.reference_length_m = gas.mean_free_path_m / knudsen;
      AeroResult r;
      evaluate_aerothermo(ball_panels, ball_flags, in, AeroSettings{}, r);
      EXPECT_EQ(r.force_B_N, Vec3::Zero());
      EXPECT_EQ(r.heat_rate_W, 0.0);
      EXPECT_EQ(r.wetted_area_m2, 0.0);
      AeroResult hollow_result, solid_result;
      evaluate_aerothermo(hollow_panels, box_flags, in, AeroSettings{}, hollow_result);
      evaluate_aerothermo(solid_panels, {}, in, AeroSettings{}, solid_result);
      EXPECT_NEAR((hollow_result.force_B_N - solid_result.force_B_N).norm(), 0.0,
                  1e-12 * solid_result.force_B_N.norm());
      EXPECT_NEAR(hollow_result.heat_rate_W, solid_result.heat_rate_W, 1e-12 * solid_result.heat_rate_W);
    }
  }
}

TEST(ShadowScene, ClosedBoxBlocksEveryRayFromInside) {
  // Oracle: a closed surface blocks every ray that starts inside it. The cavity of a 2 m box with 5 cm
  // walls (|x|, |y|, |z| <= 0.95) holds probe panels whose rays run exactly onto the cavity's face
  // diagonals (make_hollow_box splits every face of both shells along the same diagonal), its edges and
  // corners, along and across the diagonals, and with direction components of -1e-21: the failing step
  // of MultibodyCollision.CapsuleStaysInsideTheClosedBoxThroughImpactsAndRest (issue 3 §2) had four such
  // leeward rays (normals perpendicular to the flow, box pose below) that Embree's packet traversal let
  // through while its single-ray traversal blocked them.
  const TriangleMesh hollow = make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt);
  const TriangleMesh capsule = make_sphere(0.3, 2);
  // R_OB of the box at that step (ECEF axes): box x along O z, with rounding entries of 1e-19.
  Mat3 recorded_pose;
  recorded_pose << 0.0, 8.5360763616302548e-06, -0.99999999996356803, -9.8255821881498839e-20,
      0.9999999999635677, 8.5360763616302565e-06, 1.0000000000000002, 9.7408788934244539e-20, 0.0;
  const double inner = 0.95;
  for (const Mat3& R_OB : {Mat3(Mat3::Identity()), recorded_pose, rotation(0.7, Vec3(1.0, -2.0, 0.5))}) {
    ShadowScene scene;
    const int box_id = scene.add_body(hollow);
    const int probe_id = scene.add_body(capsule);  // a second instance, as in the flight scene
    scene.set_pose(box_id, R_OB, Vec3::Zero());
    scene.set_pose(probe_id, R_OB, Vec3(0.013, -0.021, 0.017));
    scene.commit();
    // Probe rays in box axes. Upstream rays (windward): one flow per set, centroids on the lines whose
    // rays meet the -flow face on its diagonal, on its edges and in its corners.
    const std::vector<Vec3> flows_B{Vec3(-1.0, 0.0, 0.0),      Vec3(0.0, -1.0, 0.0),  Vec3(0.0, 0.0, -1.0),
                                    Vec3(-1.0, -1e-21, 1e-21), Vec3(-1.0, -1.0, 0.0), Vec3(-1.0, -1.0, -1.0)};
    for (const Vec3& flow_B : flows_B) {
      PanelSet probes;
      const Vec3 up = -flow_B.normalized();
      for (int a = -4; a <= 4; ++a) {
        const double t = inner * static_cast<double>(a) / 4.0;  // -0.95 .. 0.95, the ends on the edges
        for (const Vec3& offset : {Vec3(t, t, t), Vec3(t, -t, t), Vec3(t, inner, t), Vec3(-inner, t, t),
                                   Vec3(t, t, inner), Vec3(inner, -inner, t)}) {
          probes.centroid_m.push_back(0.5 * offset - 0.6 * up);  // inside the cavity, with the ray ahead
          probes.normal.push_back(up);
        }
      }
      probes.area_m2.assign(probes.normal.size(), 1.0);
      std::vector<std::uint8_t> flags(probes.normal.size());
      // Probe panels belong to the capsule body, posed by R_OB: express them in its axes.
      PanelSet probes_B = probes;
      for (std::size_t i = 0; i < probes.normal.size(); ++i) {
        probes_B.centroid_m[i] = probes.centroid_m[i] - R_OB.transpose() * Vec3(0.013, -0.021, 0.017);
      }
      EXPECT_EQ(scene.compute_shadowed(probe_id, probes_B, flow_B, flags, ShadowRays::windward_only),
                probes.normal.size());
      for (std::size_t i = 0; i < flags.size(); ++i) {
        EXPECT_EQ(flags[i], 1) << "flow " << flow_B.transpose() << " probe at "
                               << probes.centroid_m[i].transpose();
      }
    }
    // Leeward rays (all_panels) along their own normals: flow along -x, normals across it (exactly zero
    // along x, as on the capsule's icosphere faces) mixed with normals leaning downstream, rays from the
    // capsule surface; with the recorded pose the old rtcOccluded1M streams let 32 of these through.
    PanelSet probes;
    for (int k = 0; k < 64; ++k) {
      const double azimuth = 2.0 * pi * static_cast<double>(k) / 64.0;
      const Vec3 across(0.0, std::cos(azimuth), std::sin(azimuth));
      for (const Vec3& normal : {across, Vec3(across - Vec3(0.4, 0.0, 0.0)).normalized()}) {
        probes.normal.push_back(normal);
        probes.centroid_m.push_back(0.3 * normal);
      }
    }
    probes.area_m2.assign(probes.normal.size(), 1.0);
    std::vector<std::uint8_t> flags(probes.normal.size());
    EXPECT_EQ(scene.compute_shadowed(probe_id, probes, Vec3(-1.0, 0.0, 0.0), flags, ShadowRays::all_panels),
              probes.normal.size());
    for (std::size_t i = 0; i < flags.size(); ++i) {
      EXPECT_EQ(flags[i], 1) << "normal " << probes.normal[i].transpose();
    }
  }
}

TEST(ShadowScene, NonFiniteInputsCastNothingAndMovesKeepWorking) {
  const TriangleMesh sphere = make_sphere(1.0, 2);
  PanelSet panels = compute_panels(sphere);
  ShadowScene original;
  const int body = original.add_body(sphere);
  // A second body far off, so that the convex shortcut does not apply and rays are cast.
  const int far_box = original.add_body(make_box(Vec3(0.1, 0.1, 0.1)));
  original.set_pose(far_box, Mat3::Identity(), Vec3(50.0, 0.0, 0.0));
  original.commit();
  ShadowScene scene = std::move(original);
  std::vector<std::uint8_t> flags(panels.normal.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(scene.compute_shadowed(body, panels, Vec3(nan, 0.0, 1.0), flags), 0u);
  EXPECT_EQ(scene.compute_shadowed(body, panels, Vec3::Zero(), flags), 0u);
  const Vec3 flow(0.0, 0.0, -1.0);
  const std::size_t windward = count_windward(panels, flow);
  std::size_t poisoned = 0;
  for (std::size_t i = 0; i < panels.normal.size(); ++i) {
    if (panels.normal[i].dot(flow) < 0.0 && poisoned < 3) {
      panels.centroid_m[i].x() = nan;  // a NaN ray would abort inside Embree
      ++poisoned;
    }
  }
  EXPECT_EQ(scene.compute_shadowed(body, panels, flow, flags), windward - 3);
  for (const std::uint8_t f : flags) EXPECT_EQ(f, 0);
  EXPECT_EQ(scene.compute_shadowed(body, panels, flow, flags, ShadowRays::all_panels),
            panels.normal.size() - 3);
  for (const std::uint8_t f : flags) EXPECT_EQ(f, 0);
  EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
}

TEST(ShadowScene, TinyDirectionComponentsDoNotLeak) {
  // Oracle: a closed surface blocks every ray that starts inside it. Rays from probe panels in the cavity
  // of a closed box, traced in packets, with direction components that are tiny but not zero (+-1e-21,
  // +-1e-300, +-1e-19, below Embree's 1e-18 reciprocal clamp), signed zeros, and +-1e-17 (just above it),
  // under the identity pose and under a pose whose off-diagonal entries are +-1e-21.
  const TriangleMesh hollow = make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt);
  const TriangleMesh capsule = make_sphere(0.3, 2);
  Mat3 tiny_pose;
  tiny_pose << 1.0, -1e-21, 1e-21, 1e-21, 1.0, -1e-21, -1e-21, 1e-21, 1.0;
  Mat3 recorded_pose;  // ClosedBoxBlocksEveryRayFromInside's pose from issue 3 §2
  recorded_pose << 0.0, 8.5360763616302548e-06, -0.99999999996356803, -9.8255821881498839e-20,
      0.9999999999635677, 8.5360763616302565e-06, 1.0000000000000002, 9.7408788934244539e-20, 0.0;
  const std::vector<double> tiny{1e-21, -1e-21, 1e-300, -1e-300, 1e-19, -1e-19, 0.0, -0.0, 1e-17, -1e-17};
  for (const Mat3& R_OB : {Mat3(Mat3::Identity()), tiny_pose, recorded_pose}) {
    ShadowScene scene;
    const int box_id = scene.add_body(hollow);
    const int probe_id = scene.add_body(capsule);
    scene.set_pose(box_id, R_OB, Vec3::Zero());
    scene.set_pose(probe_id, R_OB, Vec3::Zero());
    scene.commit();
    for (const double e : tiny) {
      // Windward: every axis direction with the two other components e and -e; probes on a 5^3 grid in the
      // cavity (|x|, |y|, |z| <= 0.9), all facing upstream.
      for (int axis = 0; axis < 3; ++axis) {
        for (const double sign : {-1.0, 1.0}) {
          Vec3 flow_B(e, -e, e);
          flow_B[axis] = sign;
          PanelSet probes;
          for (int i = -2; i <= 2; ++i) {
            for (int j = -2; j <= 2; ++j) {
              for (int k = -2; k <= 2; ++k) {
                probes.centroid_m.push_back(0.45 * Vec3(i, j, k));
                probes.normal.push_back(-flow_B.normalized());
              }
            }
          }
          probes.area_m2.assign(probes.normal.size(), 1.0);
          std::vector<std::uint8_t> flags(probes.normal.size());
          std::size_t traced = 0;
          EXPECT_EQ(
              scene.compute_shadowed(probe_id, probes, flow_B, flags, ShadowRays::windward_only, &traced),
              probes.normal.size());
          EXPECT_EQ(traced, probes.normal.size());  // the box's bounds hold every probe
          for (std::size_t i = 0; i < flags.size(); ++i) {
            ASSERT_EQ(flags[i], 1) << "flow " << flow_B.transpose() << " probe at "
                                   << probes.centroid_m[i].transpose();
          }
        }
      }
      // Leeward: flow along -x, normals across it with an x component e, or leaning downstream by -0.4 + e,
      // from the capsule surface.
      PanelSet probes;
      for (int k = 0; k < 64; ++k) {
        const double azimuth = 2.0 * pi * static_cast<double>(k) / 64.0;
        for (const double lean : {e, -0.4 + e}) {
          probes.normal.push_back(Vec3(lean, std::cos(azimuth), std::sin(azimuth)));
          probes.centroid_m.push_back(0.3 * probes.normal.back());
        }
      }
      probes.area_m2.assign(probes.normal.size(), 1.0);
      std::vector<std::uint8_t> flags(probes.normal.size());
      EXPECT_EQ(scene.compute_shadowed(probe_id, probes, Vec3(-1.0, 0.0, 0.0), flags, ShadowRays::all_panels),
                probes.normal.size());
      for (std::size_t i = 0; i < flags.size(); ++i) {
        ASSERT_EQ(flags[i], 1) << "normal " << probes.normal[i].transpose();
      }
    }
  }
}

TEST(ShadowScene, BoundsTestAgreesWithBruteForceOracle) {
  // A convex sphere among four convex boxes at random poses: rays the bounds test clears and rays it hands
  // to Embree both have to match the double-precision oracle (every triangle of every body).
  std::mt19937 rng(20261214u);
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  const TriangleMesh sphere = make_sphere(1.0, 3);
  const PanelSet panels = compute_panels(sphere);
  ShadowScene scene;
  const int ball = scene.add_body(sphere);
  const Mat3 R_ball = rotation(0.9, Vec3(0.3, -1.0, 0.2));
  const Vec3 r_ball(0.4, -0.3, 0.2);
  scene.set_pose(ball, R_ball, r_ball);
  std::vector<std::array<Vec3, 3>> triangles_O;
  for (int k = 0; k < 4; ++k) {
    const TriangleMesh box = make_box(Vec3(uniform(0.3, 1.5), uniform(0.3, 1.5), uniform(0.05, 0.5)));
    const Mat3 R = rotation(uniform(0.0, pi), Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), 1.0));
    const Vec3 direction = Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)).normalized();
    const Vec3 r = r_ball + uniform(2.5, 4.0) * direction;
    scene.set_pose(scene.add_body(box), R, r);
    append_posed_triangles(box, R, r, triangles_O);
  }
  scene.commit();
  double body_radius = 0.0;
  for (const Vec3& v : sphere.vertices_m) body_radius = std::max(body_radius, v.norm());
  const double lift = 1e-5 * (body_radius + r_ball.norm());

  OracleTally tally;
  std::vector<std::uint8_t> flags(panels.normal.size());
  for (int trial = 0; trial < 60; ++trial) {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * pi);
    const Vec3 flow_B(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
    check_flow_against_oracle(scene, ball, panels, R_ball, r_ball, lift, triangles_O, flow_B, trial % 2 == 1,
                              trial, flags, tally);
  }
  RecordProperty("compared", static_cast<int>(tally.compared));
  RecordProperty("hits", static_cast<int>(tally.hits));
  RecordProperty("cast", static_cast<int>(tally.cast));
  RecordProperty("traced", static_cast<int>(tally.traced));
  EXPECT_GT(tally.compared, 10000u);
  EXPECT_GT(tally.hits, tally.compared / 200);  // the boxes do shadow the sphere
  EXPECT_LT(tally.traced, tally.cast);          // and the bounds test cleared some rays
  EXPECT_GT(tally.traced, tally.cast / 50);
}

TEST(ShadowScene, SelfClearanceAgreesWithBruteForceOracle) {
  // Non-convex bodies alone: a tube (its inner wall shadows itself, its outer wall and end rings cannot)
  // and a sphere with one vertex pushed in by 5 %. Rays of panels with no vertex in front of their plane
  // are not traced; every flag still has to match the double-precision oracle.
  std::mt19937 rng(20261215u);
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  TriangleMesh dented = make_sphere(1.0, 3);
  dented.vertices_m[5] *= 0.95;
  for (const TriangleMesh& mesh : {make_hollow_cylinder(1.0, 0.8, 2.0, 32), dented}) {
    const PanelSet panels = compute_panels(mesh);
    ShadowScene scene;
    const int body = scene.add_body(mesh);
    ASSERT_FALSE(scene.is_convex(body));
    const Mat3 R = rotation(0.6, Vec3(1.0, 0.5, -0.2));
    const Vec3 r(0.1, 0.2, -0.3);
    scene.set_pose(body, R, r);
    scene.commit();
    std::vector<std::array<Vec3, 3>> triangles_O;
    append_posed_triangles(mesh, R, r, triangles_O);
    double body_radius = 0.0;
    for (const Vec3& v : mesh.vertices_m) body_radius = std::max(body_radius, v.norm());
    const double lift = 1e-5 * (body_radius + r.norm());
    OracleTally tally;
    std::vector<std::uint8_t> flags(panels.normal.size());
    for (int trial = 0; trial < 20; ++trial) {
      const double z = uniform(-1.0, 1.0);
      const double phi = uniform(0.0, 2.0 * pi);
      const Vec3 flow_B(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
      check_flow_against_oracle(scene, body, panels, R, r, lift, triangles_O, flow_B, trial % 2 == 1, trial,
                                flags, tally);
    }
    RecordProperty("cast", static_cast<int>(tally.cast));
    RecordProperty("traced", static_cast<int>(tally.traced));
    RecordProperty("hits", static_cast<int>(tally.hits));
    EXPECT_GT(tally.compared, tally.cast * 9 / 10);
    EXPECT_GT(tally.hits, 0u);
    EXPECT_LT(tally.traced, tally.cast);  // the clear panels' rays were not traced
    EXPECT_GT(tally.traced, 0u);          // the others were
  }
}

TEST(ShadowScene, BodiesSharingTheQueriedBodysMaskBitStillShadowIt) {
  // Rays clear of the queried body skip its Embree instance through a 32-bit mask, so body 32 shares body
  // 0's bit. A plate upstream of a sphere shadows the same panels whether the plate is body 1 (its own
  // bit) or body 32 (behind 31 far-off boxes): oracle, the two-body scene.
  const TriangleMesh sphere = make_sphere(1.0, 3);
  const PanelSet panels = compute_panels(sphere);
  const TriangleMesh plate = make_box(Vec3(0.02, 1.2, 1.2));
  const Vec3 flow(-1.0, 0.1, 0.05);
  const auto shadow_flags = [&](int fillers, ShadowRays rays) {
    ShadowScene scene;
    const int ball = scene.add_body(sphere);
    for (int k = 0; k < fillers; ++k) {
      scene.set_pose(scene.add_body(make_box(Vec3(0.1, 0.1, 0.1))), Mat3::Identity(),
                     Vec3(0.0, 40.0 + k, 0.0));
    }
    const int blocker = scene.add_body(plate);
    EXPECT_EQ(blocker, fillers + 1);
    scene.set_pose(blocker, Mat3::Identity(), Vec3(3.0, 0.0, 0.0));
    scene.commit();
    std::vector<std::uint8_t> flags(panels.normal.size());
    scene.compute_shadowed(ball, panels, flow, flags, rays);
    return flags;
  };
  for (const ShadowRays rays : {ShadowRays::windward_only, ShadowRays::all_panels}) {
    const std::vector<std::uint8_t> two_bodies = shadow_flags(0, rays);
    EXPECT_GT(std::count(two_bodies.begin(), two_bodies.end(), std::uint8_t{1}), 20);
    EXPECT_EQ(shadow_flags(31, rays), two_bodies);
  }
}

/// An ATV-like composite: a closed hull with bays, racks and tanks inside, wings outside.
TriangleMesh atv_like_hull() {
  TriangleMesh hull = make_hollow_cylinder(2.25, 2.2, 4.8, 48);
  append_mesh(hull, [] {
    TriangleMesh cap = make_frustum(1.1, 2.25, 0.5, 48);
    transform_mesh(cap, Mat3::Identity(), Vec3(-2.65, 0.0, 0.0));
    return cap;
  }());
  append_mesh(hull, [] {
    TriangleMesh aft = make_cylinder(2.25, 0.3, 48);
    transform_mesh(aft, Mat3::Identity(), Vec3(2.55, 0.0, 0.0));
    return aft;
  }());
  for (int k = 0; k < 4; ++k) {
    TriangleMesh rack = make_box(Vec3(4.6, 1.2, 0.35));
    transform_mesh(rack, rotation(0.5 * pi * k, Vec3::UnitX()),
                   rotation(0.5 * pi * k, Vec3::UnitX()) * Vec3(0.0, 0.2, 1.2));
    append_mesh(hull, rack);
    TriangleMesh tank = make_sphere(0.25, 1);
    transform_mesh(tank, Mat3::Identity(), rotation(0.5 * pi * k + 0.3, Vec3::UnitX()) * Vec3(2.3, 1.5, 0.0));
    append_mesh(hull, tank);
    TriangleMesh wing = make_box(Vec3(0.08, 6.0, 1.2));
    transform_mesh(wing, rotation(0.4 + 0.5 * pi * k, Vec3::UnitX()),
                   rotation(0.4 + 0.5 * pi * k, Vec3::UnitX()) * Vec3(2.0, 5.5, 0.0));
    append_mesh(hull, wing);
  }
  return hull;
}

/// A scene holding `meshes` as bodies 0, 1, ... (enabled, identity poses), and their panels.
struct SceneWithPanels {
  ShadowScene scene;
  std::vector<PanelSet> panels;
};

SceneWithPanels scene_with_panels(const std::vector<TriangleMesh>& meshes) {
  SceneWithPanels result;
  for (const TriangleMesh& mesh : meshes) {
    result.scene.add_body(mesh);
    result.panels.push_back(compute_panels(mesh));
  }
  return result;
}

TEST(ShadowScene, FastLoopGivesTheReferenceFlagsBitForBit) {
  // compute_shadowed's per-ray loop writes Eigen's products out by hand; compute_shadowed_reference is the
  // same loop written plainly. Same rays in the same packets: every packet handed to Embree (logged through
  // log_rays_for_test) must be the same bit for bit, and the flags, the cast and the traced counts agree
  // exactly on every query, over scenes like the benchmark's (a sphere alone, dented, in tandem, beside a far
  // box), an ATV-like composite (a closed hull with bays, racks and tanks inside, wings outside, a second
  // body in its wake), soups, a body sealed in a closed box, more than 64 bodies within reach, disabled
  // bodies, panels other than the body's own, random poses away from the floating origin and both ray sets.
  std::mt19937 rng(20261224u);
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  const auto random_rotation = [&]() {
    return rotation(uniform(0.0, 2.0 * pi), Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)));
  };
  const auto random_direction = [&]() {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * pi);
    return Vec3(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
  };

  const TriangleMesh hull = atv_like_hull();
  TriangleMesh dented = make_sphere(1.0, 3);
  dented.vertices_m[7] *= 0.97;
  std::mt19937 soup_rng(7u);
  const TriangleMesh soup = random_soup(soup_rng, 120);

  struct Scene {
    std::vector<TriangleMesh> meshes;
    double spread_m;  // bodies placed within this distance of the first
    Vec3 origin_offset_m;
  };
  std::vector<Scene> scenes;
  scenes.push_back({{make_sphere(1.0, 4), make_box(Vec3(0.1, 0.1, 0.1))}, 50.0, Vec3::Zero()});
  scenes.push_back({{dented}, 0.0, Vec3(0.3, -0.2, 0.1)});
  scenes.push_back({{make_sphere(1.0, 3), make_sphere(1.0, 3)}, 3.0, Vec3::Zero()});
  scenes.push_back(
      {{hull, make_box(Vec3(1.0, 2.0, 2.0)), make_sphere(0.15, 2)}, 12.0, Vec3(20.0, -15.0, 8.0)});
  scenes.push_back({{soup, soup, make_hollow_cylinder(1.0, 0.8, 2.0, 24)}, 2.0, Vec3::Zero()});
  scenes.push_back({{make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt), make_sphere(0.3, 3)},
                    0.0,
                    Vec3(0.0, 0.0, 0.0)});
  {
    Scene many;
    many.meshes.push_back(make_hollow_cylinder(1.0, 0.9, 1.5, 16));
    for (int k = 0; k < 70; ++k) many.meshes.push_back(make_box(Vec3(0.2, 0.3, 0.1)));
    many.spread_m = 4.0;
    many.origin_offset_m = Vec3(1.0, 2.0, 3.0);
    scenes.push_back(std::move(many));
  }

  std::size_t queries = 0;
  std::size_t rays = 0;
  std::size_t traced_rays = 0;
  std::size_t blocked = 0;
  for (std::size_t sc = 0; sc < scenes.size(); ++sc) {
    const Scene& scene_spec = scenes[sc];
    auto [scene, panels] = scene_with_panels(scene_spec.meshes);
    // No self-hit proofs passed: both loops hand every ray past the bounds test to Embree.
    for (int pose = 0; pose < 40; ++pose) {
      const Vec3 first_r = scene_spec.origin_offset_m * uniform(0.0, 1.0);
      for (int k = 0; k < scene.body_count(); ++k) {
        const Vec3 r =
            k == 0 ? first_r : Vec3(first_r + uniform(0.2, 1.0) * scene_spec.spread_m * random_direction());
        // Scenes 5 (a body sealed in a box) keep the inner body inside: a small offset only.
        scene.set_pose(k, random_rotation(), sc == 5 ? Vec3(first_r + 0.02 * random_direction()) : r);
        scene.set_enabled(k, pose % 4 != 3 || k % 3 != 1);
      }
      scene.commit();
      for (int k = 0; k < scene.body_count(); ++k) {
        if (sc == 6 && k > 2) break;  // the small boxes of the 70-body scene: a few are enough
        // Odd poses also query a copy of the panels moved by one ulp-scale step: not the body's own panels.
        PanelSet query = panels[static_cast<std::size_t>(k)];
        if (pose % 2 == 1 && !query.centroid_m.empty())
          query.centroid_m[query.centroid_m.size() / 2].x() += 1e-9;
        for (int flow = 0; flow < 4; ++flow) {
          const Vec3 flow_B = flow == 3 ? Vec3(-1.0, 1e-20, -1e-20) : random_direction();
          for (const ShadowRays mode : {ShadowRays::windward_only, ShadowRays::all_panels}) {
            std::vector<std::uint8_t> fast(query.normal.size(), 7);
            std::vector<std::uint8_t> reference(query.normal.size(), 9);
            std::size_t traced_fast = 0;
            std::size_t traced_reference = 0;
            std::vector<std::uint32_t> rays_fast;
            std::vector<std::uint32_t> rays_reference;
            scene.log_rays_for_test(&rays_fast);
            const std::size_t cast_fast = scene.compute_shadowed(k, query, flow_B, fast, mode, &traced_fast);
            scene.log_rays_for_test(&rays_reference);
            const std::size_t cast_reference =
                scene.compute_shadowed_reference(k, query, flow_B, reference, mode, &traced_reference);
            scene.log_rays_for_test(nullptr);
            // Embree gets the same packets, bit for bit (so its answers cannot differ), and the flags agree.
            ASSERT_EQ(rays_fast, rays_reference) << "scene " << sc << " pose " << pose << " body " << k;
            ASSERT_EQ(fast, reference)
                << "scene " << sc << " pose " << pose << " body " << k << " flow " << flow;
            ASSERT_EQ(cast_fast, cast_reference);
            ASSERT_EQ(traced_fast, traced_reference);
            ++queries;
            rays += cast_fast;
            traced_rays += traced_fast;
            blocked += static_cast<std::size_t>(std::count(fast.begin(), fast.end(), std::uint8_t{1}));
          }
        }
      }
    }
    EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
  }
  RecordProperty("queries", static_cast<int>(queries));
  RecordProperty("rays", static_cast<int>(rays));
  RecordProperty("traced", static_cast<int>(traced_rays));
  RecordProperty("blocked", static_cast<int>(blocked));
  EXPECT_GT(rays, 500000u);
  EXPECT_GT(blocked, rays / 10);
  EXPECT_LT(traced_rays, rays);  // the bounds and self-clearance shortcuts were exercised too
}

// ---- Self-hit proofs
// ------------------------------------------------------------------------------------------

/// A scene flown along a smooth trajectory, as the engine queries it from step to step: every body turns
/// at its own rate about its own axis and drifts away from the floating origin (so the ray lift, 1e-5 of
/// the body's scale in O, changes too), under a flow that wobbles slowly.
struct Flight {
  std::vector<TriangleMesh> meshes;
  std::vector<Vec3> start_m;  ///< [m] body origins in O at the first query
  double turn_per_query_rad;  ///< largest turn of a body between queries
  double drift_per_query_m;   ///< [m] drift of each body between queries
};

/// Per body: the rotation axis, the drift direction and the pose of query q.
struct FlightPoses {
  std::vector<Vec3> axis;
  std::vector<Vec3> drift;
  std::vector<Mat3> start_R;
  std::vector<double> rate;
};

FlightPoses flight_poses(const Flight& flight, std::mt19937& rng) {
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  FlightPoses poses;
  for (std::size_t k = 0; k < flight.meshes.size(); ++k) {
    poses.axis.push_back(Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)).normalized());
    poses.drift.push_back(Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)).normalized());
    poses.start_R.push_back(
        rotation(uniform(0.0, 2.0 * pi), Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), 1.0)));
    poses.rate.push_back(uniform(0.2, 1.0) * flight.turn_per_query_rad);
  }
  return poses;
}

TEST(ShadowScene, SelfHitProofsGiveTheReferenceFlagsAlongFlownTrajectories) {
  // compute_shadowed answers many of a concave body's own rays from the proofs it keeps (see the header);
  // compute_shadowed_reference answers every ray with Embree. Along trajectories like the engine's steps,
  // turning by up to 0.3-2 deg per query with both ray sets, the two give the same flags and the same cast
  // count on every query, while the proofs answer a large share of the rays (26 % of those cast): the
  // ATV-like hull (bays, racks and tanks inside), that hull beside a second body, a body sealed in a hollow
  // box, a dented sphere in a hollow cylinder, and a soup (no edge neighbours to move proofs to).
  std::mt19937 rng(20261224u);
  const TriangleMesh hull = atv_like_hull();
  TriangleMesh dented = make_sphere(1.0, 3);
  dented.vertices_m[7] *= 0.97;
  std::mt19937 soup_rng(11u);
  std::vector<Flight> flights;
  flights.push_back({{hull}, {Vec3(0.0, 0.0, 0.0)}, 0.035, 0.0});
  flights.push_back(
      {{hull, make_box(Vec3(1.0, 2.0, 2.0))}, {Vec3(20.0, -15.0, 8.0), Vec3(26.0, -14.0, 8.0)}, 0.02, 0.01});
  flights.push_back({{make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt), make_sphere(0.3, 3)},
                     {Vec3::Zero(), Vec3(0.1, 0.0, 0.0)},
                     0.01,
                     0.002});
  flights.push_back({{make_hollow_cylinder(1.5, 1.3, 3.0, 32), dented},
                     {Vec3(1.0, 2.0, 3.0), Vec3(1.0, 2.0, 3.0)},
                     0.005,
                     0.001});
  flights.push_back({{random_soup(soup_rng, 150)}, {Vec3(0.5, 0.0, 0.0)}, 0.01, 0.003});

  std::size_t queries = 0;
  std::size_t cast = 0;
  std::size_t traced_with_proofs = 0;
  std::size_t traced_reference = 0;
  std::size_t proved = 0;
  for (std::size_t f = 0; f < flights.size(); ++f) {
    const Flight& flight = flights[f];
    auto [scene, panels] = scene_with_panels(flight.meshes);
    std::vector<SelfHitProofs> proofs(flight.meshes.size());  // as the engine keeps them in its State
    const FlightPoses poses = flight_poses(flight, rng);
    const Vec3 flow_O = Vec3(-1.0, 0.3, 0.2).normalized();
    for (int q = 0; q < 150; ++q) {
      std::vector<Mat3> R(flight.meshes.size());
      for (std::size_t k = 0; k < flight.meshes.size(); ++k) {
        R[k] = rotation(poses.rate[k] * q, poses.axis[k]) * poses.start_R[k];
        scene.set_pose(static_cast<int>(k), R[k],
                       flight.start_m[k] + flight.drift_per_query_m * q * poses.drift[k]);
      }
      scene.commit();
      const Vec3 wobble_O = rotation(0.002 * q, Vec3(0.0, 0.0, 1.0)) * flow_O;
      for (std::size_t k = 0; k < flight.meshes.size(); ++k) {
        const Vec3 flow_B = R[k].transpose() * wobble_O;
        // Both ray sets, in runs of 25 queries, as a body passes from continuum into rarefied flow.
        const ShadowRays mode = (q / 25) % 2 == 0 ? ShadowRays::all_panels : ShadowRays::windward_only;
        std::vector<std::uint8_t> with_proofs(panels[k].normal.size(), 7);
        std::vector<std::uint8_t> reference(panels[k].normal.size(), 9);
        std::size_t traced = 0;
        std::size_t traced_ref = 0;
        const std::size_t cast_now = scene.compute_shadowed(static_cast<int>(k), panels[k], flow_B,
                                                            with_proofs, mode, &traced, &proofs[k]);
        const std::size_t cast_ref = scene.compute_shadowed_reference(static_cast<int>(k), panels[k], flow_B,
                                                                      reference, mode, &traced_ref);
        ASSERT_EQ(with_proofs, reference) << "flight " << f << " query " << q << " body " << k;
        ASSERT_EQ(cast_now, cast_ref);
        ASSERT_LE(traced, traced_ref);
        ++queries;
        cast += cast_now;
        traced_with_proofs += traced;
        traced_reference += traced_ref;
      }
    }
    EXPECT_TRUE(scene.first_error().empty()) << scene.first_error();
    proved += scene.proved_rays();
  }
  RecordProperty("queries", static_cast<int>(queries));
  RecordProperty("cast", static_cast<int>(cast));
  RecordProperty("traced_with_proofs", static_cast<int>(traced_with_proofs));
  RecordProperty("traced_reference", static_cast<int>(traced_reference));
  RecordProperty("proved", static_cast<int>(proved));
  // The rays not traced with proofs are the bounds test's (as in the reference) and the proofs'.
  EXPECT_EQ(traced_reference - traced_with_proofs, proved);
  EXPECT_GT(proved, cast / 5);  // about a quarter of the rays cast here
}

/// Whether the ray o + t d (t > 0) meets triangle (v0, v1, v2), in long double (64-bit mantissa): Moller
/// and Trumbore's barycentric coordinates, all > 0, and t > 0. `inside` receives the smallest coordinate.
bool exact_ray_hits(const Vec3& o, const Vec3& d, const Vec3& v0, const Vec3& v1, const Vec3& v2,
                    long double& inside) {
  using L = long double;
  const std::array<L, 3> e1{L(v1.x()) - L(v0.x()), L(v1.y()) - L(v0.y()), L(v1.z()) - L(v0.z())};
  const std::array<L, 3> e2{L(v2.x()) - L(v0.x()), L(v2.y()) - L(v0.y()), L(v2.z()) - L(v0.z())};
  const std::array<L, 3> dl{L(d.x()), L(d.y()), L(d.z())};
  const std::array<L, 3> sl{L(o.x()) - L(v0.x()), L(o.y()) - L(v0.y()), L(o.z()) - L(v0.z())};
  const auto cross = [](const std::array<L, 3>& a, const std::array<L, 3>& b) {
    return std::array<L, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  const auto dot = [](const std::array<L, 3>& a, const std::array<L, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const std::array<L, 3> p = cross(dl, e2);
  const L det = dot(e1, p);
  if (det == 0.0L) return false;
  const L u = dot(sl, p) / det;
  const std::array<L, 3> q = cross(sl, e1);
  const L v = dot(dl, q) / det;
  const L t = dot(e2, q) / det;
  inside = std::min({u, v, 1.0L - u - v});
  return inside > 0.0L && t > 0.0L;
}

TEST(ShadowScene, SelfHitProofsHoldAgainstAnExactRayTriangleTest) {
  // Every standing proof, after flights like the test above, is checked without Embree: directions aimed at
  // points in and around its triangle, from its own origin and from origins moved by up to 1e-4 m, are
  // proved blocked only if the ray meets that triangle in long double; directions at the triangle's edges,
  // or within 1e-7 rad of them, are never proved (a proof keeps at least 1e-5 rad from every face).
  std::mt19937 rng(4711u);
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) / 4294967296.0);
  };
  const std::vector<TriangleMesh> meshes{atv_like_hull(),
                                         make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt),
                                         make_hollow_cylinder(1.5, 1.3, 3.0, 32)};
  std::size_t proofs = 0;
  std::size_t proved_directions = 0;
  std::size_t refused_directions = 0;
  for (const TriangleMesh& mesh : meshes) {
    ShadowScene scene;
    const int body = scene.add_body(mesh);
    const PanelSet panels = compute_panels(mesh);
    std::vector<std::uint8_t> flags(panels.normal.size());
    SelfHitProofs held;
    for (int q = 0; q < 120; ++q) {
      scene.set_pose(body, rotation(0.01 * q, Vec3(0.3, 1.0, -0.2)), Vec3(3.0 + 0.01 * q, 0.0, 0.0));
      scene.commit();
      const Vec3 flow_B = rotation(0.05 * (q / 20), Vec3(0.0, 1.0, 1.0)) * Vec3(-1.0, 0.2, 0.1);
      scene.compute_shadowed(body, panels, flow_B, flags, ShadowRays::all_panels, nullptr, &held);
    }
    for (const std::vector<SelfHitProof>& kind : held) {
      for (std::size_t panel = 0; panel < kind.size(); ++panel) {
        const SelfHitProof& proof = kind[panel];
        if (proof.kind != SelfHitProof::Kind::cone) continue;
        ++proofs;
        const auto& corners = mesh.triangles[proof.triangle];
        const Vec3& v0 = mesh.vertices_m[corners[0]];
        const Vec3& v1 = mesh.vertices_m[corners[1]];
        const Vec3& v2 = mesh.vertices_m[corners[2]];
        for (int trial = 0; trial < 20; ++trial) {
          // A point with barycentric coordinates in [-0.3, 1.3]: inside the triangle or around it.
          const double u = uniform(-0.3, 1.3);
          const double v = uniform(-0.3, 1.3 - u);
          const Vec3 target = v0 + u * (v1 - v0) + v * (v2 - v0);
          const double shift = trial % 2 == 0 ? 0.0 : std::pow(10.0, uniform(-9.0, -4.0));
          const Vec3 origin =
              proof.origin_B + shift * Vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0));
          const Vec3 direction = (target - origin).normalized();
          if (!proof.blocks(origin, direction)) continue;
          ++proved_directions;
          long double inside = 0.0L;
          EXPECT_TRUE(exact_ray_hits(origin, direction, v0, v1, v2, inside))
              << "panel " << panel << " triangle " << proof.triangle << " smallest coordinate "
              << static_cast<double>(inside);
        }
        // At an edge (one coordinate 0), and 1e-7 rad inside it: never proved.
        for (int edge = 0; edge < 3; ++edge) {
          const Vec3& a = edge == 0 ? v0 : (edge == 1 ? v1 : v2);
          const Vec3& b = edge == 0 ? v1 : (edge == 1 ? v2 : v0);
          const Vec3& c = edge == 0 ? v2 : (edge == 1 ? v0 : v1);
          const Vec3 on_edge = a + uniform(0.05, 0.95) * (b - a);
          const Vec3 to_edge = (on_edge - proof.origin_B).normalized();
          const Vec3 to_inside = (c - on_edge).normalized();
          const Vec3 slightly_inside =
              (to_edge + 1e-7 * (to_inside - to_inside.dot(to_edge) * to_edge)).normalized();
          for (const Vec3& direction : {to_edge, slightly_inside}) {
            EXPECT_FALSE(proof.blocks(proof.origin_B, direction)) << "panel " << panel << " edge " << edge;
            ++refused_directions;
          }
        }
      }
    }
  }
  RecordProperty("proofs", static_cast<int>(proofs));
  RecordProperty("proved_directions", static_cast<int>(proved_directions));
  EXPECT_GT(proofs, 500u);  // 796 standing proofs at the end of these flights
  EXPECT_GT(proved_directions, proofs);
  EXPECT_EQ(refused_directions, 6 * proofs);
}

}  // namespace
}  // namespace breakup::engine
