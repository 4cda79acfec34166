#pragma once
// The interpenetration monitor: how deep the bodies of a run are inside each other, measured from their
// closed collision solids alone, independently of the contact search that is meant to keep them apart.
// The contact model cannot report it: a contact's depth is the skin less the distance of two triangles,
// so it is at most the skin once triangles cross, however far one body has passed into the other.
//
// A body's solid is the union of its components' closed collision meshes. The depth of a point inside a
// component is its distance to that component's surface (exact for the convex primitives: the least
// distance to a face plane; for other meshes the least distance to a triangle, the inside test by ray
// parity). For a point inside several components of a body the deepest counts; a point in a component
// buried in a neighbour's volume gets its depth in that component only, so the monitor can under-state a
// depth but never reports one where the solids do not overlap. Only vertices are tested: two boxes
// crossing edge through edge with no vertex inside read as zero.
#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/mesh.hpp"

namespace breakup::engine {

struct Model;
struct BodyModel;

/// One component's closed collision mesh in its body's axes about the body's centre of mass.
struct SolidPiece {
  std::string component;                ///< the case's component name
  Vec3 box_min_B_m = Vec3::Zero();      ///< [m] axis-aligned bounds, body axes
  Vec3 box_max_B_m = Vec3::Zero();      ///< [m]
  bool convex = false;                  ///< every vertex on the inner side of every face plane
  std::vector<Eigen::Vector4d> planes;  ///< convex: distinct face planes (n, d), n.x <= d inside, |n| = 1
  std::vector<std::array<Vec3, 3>> triangles;  ///< [m] not convex: the surface, outward winding
};

/// What the monitor knows of one body: its pieces and the vertices it tests against other bodies.
struct BodySolid {
  std::vector<SolidPiece> pieces;  ///< closed components only (an open one has no inside)
  std::vector<Vec3> vertices_B_m;  ///< [m] every vertex of the body's collision mesh, body axes
  double bounding_radius_m = 0.0;  ///< [m] largest vertex distance from the centre of mass
};

/// The piece a closed mesh (body axes) bounds; none for a mesh with boundary edges (no inside).
std::optional<SolidPiece> solid_piece(const std::string& component, const TriangleMesh& mesh_B);

/// The solid of `body` from the case's component collision meshes. Allocates: built when a body appears.
BodySolid build_body_solid(const Model& model, const BodyModel& body);

/// [m] Depth of point `p_B_m` (body axes of the piece's body) inside the piece: its distance to the piece's
/// surface when inside, 0 when outside or on it. With `outward_normal_B`, a point inside also gets the
/// outward normal of the nearest face (the way out).
double depth_inside(const SolidPiece& piece, const Vec3& p_B_m, Vec3* outward_normal_B = nullptr);

/// A rigid placement: x_O = rotation_OB x_B + r_BO_O_m.
struct SolidPose {
  Mat3 rotation_OB = Mat3::Identity();
  Vec3 r_BO_O_m = Vec3::Zero();  ///< [m] the body's centre of mass in a common frame O
};

/// The deepest vertex of one body inside another's solid.
struct VertexInside {
  double depth_m = 0.0;    ///< [m] 0 when no vertex is inside
  std::size_t vertex = 0;  ///< index into BodySolid::vertices_B_m of the inside body
  std::size_t piece = 0;   ///< index into BodySolid::pieces of the solid body
};

/// Every vertex of `inside` that lies within `solid` (both placed in one frame O), with its depth in the
/// piece it is deepest in, that piece and the piece's outward normal there (the solid's body axes):
/// visit(vertex index, depth [m], piece index, outward normal). The monitor and the contacts beyond the skin
/// (CollisionWorld::find_contacts) both read the solids through it.
void visit_vertices_inside(const BodySolid& solid, const SolidPose& solid_pose, const BodySolid& inside,
                           const SolidPose& inside_pose,
                           const std::function<void(std::size_t, double, std::size_t, const Vec3&)>& visit);

/// The deepest vertex of `inside` within `solid`, both placed in one frame O.
VertexInside deepest_vertex_inside(const BodySolid& solid, const SolidPose& solid_pose,
                                   const BodySolid& inside, const SolidPose& inside_pose);

}  // namespace breakup::engine
