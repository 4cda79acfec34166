#include "engine/primitives.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <unordered_map>
#include <utility>
#include <vector>

namespace breakup::engine {

namespace {

using Index = std::uint32_t;

void add_quad(TriangleMesh& mesh, Index a, Index b, Index c, Index d) {
  mesh.triangles.push_back({a, b, c});
  mesh.triangles.push_back({a, c, d});
}

/// Appends the 8 corners of the box [lower, upper]; corner k has bit 0/1/2 set where it sits at the
/// upper x/y/z. Returns the index of corner 0.
Index add_box_corners(TriangleMesh& mesh, const Vec3& lower_m, const Vec3& upper_m) {
  const auto first = static_cast<Index>(mesh.vertices_m.size());
  for (int k = 0; k < 8; ++k) {
    mesh.vertices_m.emplace_back((k & 1) ? upper_m.x() : lower_m.x(), (k & 2) ? upper_m.y() : lower_m.y(),
                                 (k & 4) ? upper_m.z() : lower_m.z());
  }
  return first;
}

/// Corner indices of box face `face` (0..5 = -x, +x, -y, +y, -z, +z), counter-clockwise about the
/// face's outward normal.
std::array<Index, 4> face_corners(Index first_corner, int face) {
  const int axis = face / 2;
  const bool upper = face % 2 == 1;
  const int u = (axis + 1) % 3;  // e_u x e_v = e_axis
  const int v = (axis + 2) % 3;
  constexpr std::array<std::array<bool, 2>, 4> counter_clockwise{
      {{false, false}, {true, false}, {true, true}, {false, true}}};
  std::array<Index, 4> corners{};
  for (std::size_t q = 0; q < 4; ++q) {
    const int bits = (upper ? 1 << axis : 0) | (counter_clockwise[q][0] ? 1 << u : 0) |
                     (counter_clockwise[q][1] ? 1 << v : 0);
    corners[q] = first_corner + static_cast<Index>(bits);
  }
  if (!upper) std::swap(corners[1], corners[3]);  // seen from the -axis side
  return corners;
}

void add_box_face(TriangleMesh& mesh, Index first_corner, int face, bool inward) {
  const std::array<Index, 4> c = face_corners(first_corner, face);
  if (inward) {
    add_quad(mesh, c[0], c[3], c[2], c[1]);
  } else {
    add_quad(mesh, c[0], c[1], c[2], c[3]);
  }
}

/// A point of a meridian profile: axial position and distance from the x axis.
struct ProfilePoint {
  double x_m;
  double radius_m;
};

/// Solid of revolution about +x: `profile` is a closed loop in the (x, r) half-plane, traversed
/// clockwise with x to the right and r up (outward normals); points with r = 0 become single axis
/// vertices, every other point a ring of `segments` vertices.
TriangleMesh revolve(const std::vector<ProfilePoint>& profile, int segments) {
  assert(segments >= 3);
  const auto ring_size = static_cast<Index>(segments);
  TriangleMesh mesh;
  std::vector<double> cosines(ring_size);
  std::vector<double> sines(ring_size);
  for (Index k = 0; k < ring_size; ++k) {
    const double azimuth = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(ring_size);
    cosines[k] = std::cos(azimuth);
    sines[k] = std::sin(azimuth);
  }
  std::vector<Index> first_vertex(profile.size());
  for (std::size_t i = 0; i < profile.size(); ++i) {
    first_vertex[i] = static_cast<Index>(mesh.vertices_m.size());
    const ProfilePoint& p = profile[i];
    if (p.radius_m == 0.0) {
      mesh.vertices_m.emplace_back(p.x_m, 0.0, 0.0);
    } else {
      for (Index k = 0; k < ring_size; ++k) {
        mesh.vertices_m.emplace_back(p.x_m, p.radius_m * cosines[k], p.radius_m * sines[k]);
      }
    }
  }
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const std::size_t j = (i + 1) % profile.size();
    const bool p_on_axis = profile[i].radius_m == 0.0;
    const bool q_on_axis = profile[j].radius_m == 0.0;
    if (p_on_axis && q_on_axis) continue;
    for (Index k = 0; k < ring_size; ++k) {
      const Index next = (k + 1) % ring_size;
      const Index p_k = first_vertex[i] + (p_on_axis ? 0 : k);
      const Index p_next = first_vertex[i] + (p_on_axis ? 0 : next);
      const Index q_k = first_vertex[j] + (q_on_axis ? 0 : k);
      const Index q_next = first_vertex[j] + (q_on_axis ? 0 : next);
      if (p_on_axis) {
        mesh.triangles.push_back({p_k, q_next, q_k});
      } else if (q_on_axis) {
        mesh.triangles.push_back({p_k, p_next, q_k});
      } else {
        add_quad(mesh, p_k, p_next, q_next, q_k);
      }
    }
  }
  return mesh;
}

}  // namespace

TriangleMesh make_box(const Vec3& size_m) {
  assert((size_m.array() > 0.0).all());
  TriangleMesh mesh;
  const Index corners = add_box_corners(mesh, -0.5 * size_m, 0.5 * size_m);
  for (int face = 0; face < 6; ++face) add_box_face(mesh, corners, face, false);
  return mesh;
}

std::optional<int> parse_face(std::string_view name) {
  constexpr std::array<std::string_view, 6> names{"-x", "+x", "-y", "+y", "-z", "+z"};
  for (std::size_t face = 0; face < names.size(); ++face) {
    if (name == names[face]) return static_cast<int>(face);
  }
  return std::nullopt;
}

TriangleMesh make_hollow_box(const Vec3& outer_size_m, double wall_thickness_m,
                             std::optional<int> open_face) {
  assert(wall_thickness_m > 0.0);
  assert((outer_size_m.array() > 2.0 * wall_thickness_m).all());
  assert(!open_face || (*open_face >= 0 && *open_face < 6));
  const Vec3 half = 0.5 * outer_size_m;
  const Vec3 wall = Vec3::Constant(wall_thickness_m);
  Vec3 cavity_lower = -half + wall;
  Vec3 cavity_upper = half - wall;
  if (open_face) {
    const int axis = *open_face / 2;
    if (*open_face % 2 == 1) {
      cavity_upper[axis] = half[axis];
    } else {
      cavity_lower[axis] = -half[axis];
    }
  }
  TriangleMesh mesh;
  const Index outer = add_box_corners(mesh, -half, half);
  const Index cavity = add_box_corners(mesh, cavity_lower, cavity_upper);
  for (int face = 0; face < 6; ++face) {
    if (open_face && face == *open_face) continue;
    add_box_face(mesh, outer, face, false);
    add_box_face(mesh, cavity, face, true);
  }
  if (open_face) {
    // The rim: the frame between the outer face and the cavity's mouth, in the same plane.
    const std::array<Index, 4> o = face_corners(outer, *open_face);
    const std::array<Index, 4> c = face_corners(cavity, *open_face);
    for (std::size_t q = 0; q < 4; ++q) {
      const std::size_t next = (q + 1) % 4;
      add_quad(mesh, o[q], o[next], c[next], c[q]);
    }
  }
  return mesh;
}

TriangleMesh make_cylinder(double radius_m, double length_m, int segments) {
  assert(radius_m > 0.0 && length_m > 0.0);
  const double h = 0.5 * length_m;
  return revolve({{-h, 0.0}, {-h, radius_m}, {h, radius_m}, {h, 0.0}}, segments);
}

TriangleMesh make_hollow_cylinder(double outer_radius_m, double inner_radius_m, double length_m,
                                  int segments) {
  assert(outer_radius_m > inner_radius_m && inner_radius_m > 0.0 && length_m > 0.0);
  const double h = 0.5 * length_m;
  return revolve({{-h, inner_radius_m}, {-h, outer_radius_m}, {h, outer_radius_m}, {h, inner_radius_m}},
                 segments);
}

TriangleMesh make_frustum(double radius_start_m, double radius_end_m, double length_m, int segments) {
  assert(radius_start_m >= 0.0 && radius_end_m >= 0.0 && (radius_start_m > 0.0 || radius_end_m > 0.0));
  assert(length_m > 0.0);
  std::vector<ProfilePoint> profile{{0.0, 0.0}};
  if (radius_start_m > 0.0) profile.push_back({0.0, radius_start_m});
  if (radius_end_m > 0.0) profile.push_back({length_m, radius_end_m});
  profile.push_back({length_m, 0.0});
  return revolve(profile, segments);
}

TriangleMesh make_sphere(double radius_m, int subdivisions) {
  assert(radius_m > 0.0 && subdivisions >= 0 && subdivisions <= 10);
  const double golden = 0.5 * (1.0 + std::sqrt(5.0));
  TriangleMesh mesh;
  mesh.vertices_m = {{-1, golden, 0}, {1, golden, 0}, {-1, -golden, 0}, {1, -golden, 0},
                     {0, -1, golden}, {0, 1, golden}, {0, -1, -golden}, {0, 1, -golden},
                     {golden, 0, -1}, {golden, 0, 1}, {-golden, 0, -1}, {-golden, 0, 1}};
  for (Vec3& p : mesh.vertices_m) p = radius_m * p.normalized();
  mesh.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_m[t[0]];
    const Vec3 normal = (mesh.vertices_m[t[1]] - a).cross(mesh.vertices_m[t[2]] - a);
    if (normal.dot(a) < 0.0) std::swap(t[1], t[2]);  // convex and centred: outward means away from 0
  }
  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<std::uint64_t, Index> midpoint_of_edge;
    const auto midpoint = [&mesh, &midpoint_of_edge, radius_m](Index a, Index b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      const auto [it, inserted] =
          midpoint_of_edge.try_emplace(key, static_cast<Index>(mesh.vertices_m.size()));
      if (inserted) {
        const Vec3 middle = mesh.vertices_m[a] + mesh.vertices_m[b];
        mesh.vertices_m.push_back(radius_m * middle.normalized());
      }
      return it->second;
    };
    std::vector<std::array<Index, 3>> finer;
    finer.reserve(4 * mesh.triangles.size());
    for (const auto& t : mesh.triangles) {
      const Index ab = midpoint(t[0], t[1]);
      const Index bc = midpoint(t[1], t[2]);
      const Index ca = midpoint(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({t[1], bc, ab});
      finer.push_back({t[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    mesh.triangles = std::move(finer);
  }
  return mesh;
}

TriangleMesh make_sphere_cone(double nose_radius_m, double base_radius_m, double half_angle_rad,
                              int segments) {
  assert(nose_radius_m > 0.0 && segments >= 3);
  assert(half_angle_rad > 0.0 && half_angle_rad < 0.5 * std::numbers::pi);
  const double tangent_radius_m = nose_radius_m * std::cos(half_angle_rad);
  assert(base_radius_m >= tangent_radius_m);
  // The cap spans the polar angle 0..(pi/2 - half angle) measured from the nose at the sphere's centre.
  const double cap_angle = 0.5 * std::numbers::pi - half_angle_rad;
  const double step = 2.0 * std::numbers::pi / static_cast<double>(segments);
  const int cap_rings = std::max(1, static_cast<int>(std::ceil(cap_angle / step)));
  std::vector<ProfilePoint> profile{{0.0, 0.0}};
  for (int ring = 1; ring <= cap_rings; ++ring) {
    const double polar = cap_angle * static_cast<double>(ring) / static_cast<double>(cap_rings);
    profile.push_back({nose_radius_m * (1.0 - std::cos(polar)), nose_radius_m * std::sin(polar)});
  }
  const double tangent_x_m = nose_radius_m * (1.0 - std::sin(half_angle_rad));
  const double base_x_m = tangent_x_m + (base_radius_m - tangent_radius_m) / std::tan(half_angle_rad);
  if (base_radius_m > tangent_radius_m) profile.push_back({base_x_m, base_radius_m});
  profile.push_back({base_x_m, 0.0});
  return revolve(profile, segments);
}

}  // namespace breakup::engine
