#pragma once
// Built-in shapes as closed triangle meshes with outward winding. Axisymmetric shapes have their axis
// along +x (the vehicle axis); a ring of `segments` vertices starts at +y (azimuth 0) and turns towards
// +z, so every cross-section is a regular polygon inscribed in the nominal circle. Preconditions are
// asserted (the engine has no exceptions); io/ validates configuration values before calling.
#include "engine/mesh.hpp"

#include <optional>
#include <string_view>

namespace breakup::engine {

/// Box of side lengths `size_m` (x, y, z), centred at the origin, edges along the axes: 8 vertices,
/// 12 triangles. Requires all sizes > 0.
TriangleMesh make_box(const Vec3& size_m);

/// Faces of an axis-aligned box, numbered 0..5 = -x, +x, -y, +y, -z, +z.
std::optional<int> parse_face(std::string_view name);

/// Box shell centred at the origin, walls of `wall_thickness_m` inside the outer box `outer_size_m`.
/// Without `open_face` the cavity is sealed (two shells: the outer box and an inward-facing inner box
/// of size outer - 2 t). With `open_face` in 0..5 (see parse_face) that face is missing: a cup whose
/// cavity (size outer - 2 t on the two other axes, outer - t on the open axis) reaches the open side,
/// closed there by a flat rim, so the mesh is still a closed solid. Requires t > 0 and 2 t < every
/// outer size.
TriangleMesh make_hollow_box(const Vec3& outer_size_m, double wall_thickness_m, std::optional<int> open_face);

/// Solid cylinder of `radius_m` on the x axis from x = -L/2 to x = +L/2 (centred), `segments` sides,
/// end caps fanned from a centre vertex. Requires radius, length > 0 and segments >= 3.
TriangleMesh make_cylinder(double radius_m, double length_m, int segments);

/// Tube on the x axis from x = -L/2 to x = +L/2 (centred), annular end faces. Requires
/// outer_radius > inner_radius > 0, length > 0 and segments >= 3.
TriangleMesh make_hollow_cylinder(double outer_radius_m, double inner_radius_m, double length_m,
                                  int segments);

/// Truncated cone on the x axis from x = 0 (radius `radius_start_m`) to x = L (radius `radius_end_m`);
/// a radius of 0 gives a cone with its apex vertex on the axis. Requires radii >= 0 and not both 0,
/// length > 0 and segments >= 3.
TriangleMesh make_frustum(double radius_start_m, double radius_end_m, double length_m, int segments);

/// Icosphere centred at the origin: the icosahedron subdivided `subdivisions` times (each triangle into
/// four), vertices on the sphere; 20 * 4^n triangles. Requires radius > 0 and 0 <= subdivisions <= 10.
TriangleMesh make_sphere(double radius_m, int subdivisions);

/// Blunted cone capsule on the x axis: the nose tip at x = 0 pointing to -x (the body extends towards
/// +x, so it flies nose-first when moving along -x, i.e. into a flow coming from -x), a spherical nose
/// cap of `nose_radius_m` (centre at x = nose_radius) tangent to a cone of `half_angle_rad` that widens
/// to `base_radius_m`, closed by a flat base disc at
/// x = R_n (1 - sin a) + (R_b - R_n cos a) / tan a. The cap meridian is cut at the same angular step as
/// the azimuth (2 pi / segments). Requires 0 < half_angle < pi/2, nose radius > 0,
/// base radius >= nose radius * cos(half angle) and segments >= 3.
TriangleMesh make_sphere_cone(double nose_radius_m, double base_radius_m, double half_angle_rad,
                              int segments);

}  // namespace breakup::engine
