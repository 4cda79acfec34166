#include "engine/interpenetration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <utility>

#include "engine/collision_geometry.hpp"
#include "engine/model.hpp"

namespace breakup::engine {
namespace {

/// Whether every edge of `mesh` is shared by exactly two triangles (a closed surface has an inside).
/// Vertices are matched by position, so a primitive with separate vertices along a seam still closes.
bool is_closed(const TriangleMesh& mesh) {
  std::map<std::array<double, 3>, std::uint32_t> welded;
  std::vector<std::uint32_t> id(mesh.vertices_m.size());
  for (std::size_t i = 0; i < mesh.vertices_m.size(); ++i) {
    const Vec3& v = mesh.vertices_m[i];
    id[i] =
        welded.try_emplace({v.x(), v.y(), v.z()}, static_cast<std::uint32_t>(welded.size())).first->second;
  }
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const auto& t : mesh.triangles) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t i = id[t[k]];
      const std::uint32_t j = id[t[(k + 1) % 3]];
      ++edges[{std::min(i, j), std::max(i, j)}];
    }
  }
  return !mesh.triangles.empty() &&
         std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
}

/// Ray parity along `direction`: whether `p` is inside the closed surface. Returns false in `clean` when a
/// crossing falls within rounding of an edge or the ray grazes a face (then another direction decides).
bool parity_inside(const std::vector<std::array<Vec3, 3>>& triangles, const Vec3& p, const Vec3& direction,
                   bool& clean) {
  constexpr double kEdge = 1e-9;
  int crossings = 0;
  clean = true;
  for (const auto& t : triangles) {
    const Vec3 e1 = t[1] - t[0];
    const Vec3 e2 = t[2] - t[0];
    const Vec3 h = direction.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) continue;  // ray parallel to the face
    const Vec3 s = p - t[0];
    const double u = s.dot(h) / det;
    if (u < -kEdge || u > 1.0 + kEdge) continue;
    const Vec3 q = s.cross(e1);
    const double v = direction.dot(q) / det;
    if (v < -kEdge || u + v > 1.0 + kEdge) continue;
    const double distance = e2.dot(q) / det;
    if (distance <= 0.0) continue;
    if (u < kEdge || v < kEdge || u + v > 1.0 - kEdge) clean = false;
    ++crossings;
  }
  return crossings % 2 == 1;
}

}  // namespace

std::optional<SolidPiece> solid_piece(const std::string& component, const TriangleMesh& mesh_B) {
  if (!is_closed(mesh_B)) return std::nullopt;
  SolidPiece piece;
  piece.component = component;
  const std::vector<Vec3>& vertices = mesh_B.vertices_m;
  piece.box_min_B_m = piece.box_max_B_m = vertices.front();
  for (const Vec3& v : vertices) {
    piece.box_min_B_m = piece.box_min_B_m.cwiseMin(v);
    piece.box_max_B_m = piece.box_max_B_m.cwiseMax(v);
  }
  const double extent_m = (piece.box_max_B_m - piece.box_min_B_m).norm();
  const double rounding_m = 1e-9 * std::max(extent_m, 1.0);
  piece.convex = true;
  for (const auto& t : mesh_B.triangles) {
    const std::array<Vec3, 3> triangle{vertices[t[0]], vertices[t[1]], vertices[t[2]]};
    piece.triangles.push_back(triangle);
    const Vec3 cross = (triangle[1] - triangle[0]).cross(triangle[2] - triangle[0]);
    if (cross.norm() <= 1e-300) continue;  // a zero-area sliver has no plane
    const Vec3 n = cross.normalized();
    const double d = n.dot(triangle[0]);
    const bool known = std::any_of(piece.planes.begin(), piece.planes.end(), [&](const Eigen::Vector4d& e) {
      return e.head<3>().dot(n) > 1.0 - 1e-12 && std::abs(e[3] - d) <= rounding_m;
    });
    if (!known) piece.planes.emplace_back(n.x(), n.y(), n.z(), d);
  }
  for (const Eigen::Vector4d& plane : piece.planes) {
    for (const Vec3& v : vertices) {
      if (plane.head<3>().dot(v) - plane[3] > rounding_m) piece.convex = false;
    }
  }
  if (piece.convex) {
    piece.triangles.clear();
  } else {
    piece.planes.clear();
  }
  return piece;
}

BodySolid build_body_solid(const Model& model, const BodyModel& body) {
  BodySolid solid;
  solid.vertices_B_m = body.collision_mesh_B.vertices_m;
  for (const Vec3& v : solid.vertices_B_m)
    solid.bounding_radius_m = std::max(solid.bounding_radius_m, v.norm());
  for (const std::size_t c : body.components) {
    const ComponentModel& component = model.components[c];
    TriangleMesh mesh_B = component.collision_mesh_V;
    for (Vec3& v : mesh_B.vertices_m) v -= body.com_in_vehicle_m;
    if (auto piece = solid_piece(component.name, mesh_B)) solid.pieces.push_back(std::move(*piece));
  }
  return solid;
}

double depth_inside(const SolidPiece& piece, const Vec3& p_B_m, Vec3* outward_normal_B) {
  if ((p_B_m.array() < piece.box_min_B_m.array()).any() || (p_B_m.array() > piece.box_max_B_m.array()).any())
    return 0.0;
  if (piece.convex) {
    // Inside a convex polyhedron the nearest surface point lies on the nearest face plane.
    double depth_m = INFINITY;
    const Eigen::Vector4d* nearest = nullptr;
    for (const Eigen::Vector4d& plane : piece.planes) {
      const double to_plane_m = plane[3] - plane.head<3>().dot(p_B_m);
      if (to_plane_m <= 0.0) return 0.0;
      if (to_plane_m < depth_m) {
        depth_m = to_plane_m;
        nearest = &plane;
      }
    }
    if (outward_normal_B != nullptr && nearest != nullptr) *outward_normal_B = nearest->head<3>();
    return depth_m;
  }
  // Generic directions (no face of a primitive is parallel to them); a crossing near an edge asks the next.
  static const std::array<Vec3, 3> kDirections{Vec3(0.5372, 0.7182, 0.4424).normalized(),
                                               Vec3(-0.6123, 0.2711, 0.7426).normalized(),
                                               Vec3(0.3077, -0.8264, 0.4715).normalized()};
  int votes = 0;
  bool inside = false;
  for (const Vec3& direction : kDirections) {
    bool clean = true;
    const bool this_inside = parity_inside(piece.triangles, p_B_m, direction, clean);
    votes += this_inside ? 1 : 0;
    if (clean) {
      inside = this_inside;
      votes = -1;
      break;
    }
  }
  if (votes >= 0) inside = votes >= 2;
  if (!inside) return 0.0;
  double distance2 = INFINITY;
  const std::array<Vec3, 3>* nearest = nullptr;
  for (const auto& t : piece.triangles) {
    const double d2 = (p_B_m - collision_detail::closest_point_on_triangle(p_B_m, t)).squaredNorm();
    if (d2 < distance2) {
      distance2 = d2;
      nearest = &t;
    }
  }
  if (outward_normal_B != nullptr && nearest != nullptr) {
    const auto& t = *nearest;
    *outward_normal_B = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
  }
  return std::sqrt(distance2);
}

void visit_vertices_inside(const BodySolid& solid, const SolidPose& solid_pose, const BodySolid& inside,
                           const SolidPose& inside_pose,
                           const std::function<void(std::size_t, double, std::size_t, const Vec3&)>& visit) {
  if (solid.pieces.empty() || inside.vertices_B_m.empty()) return;
  // x_S = R_OS^T (R_OI x_I + r_I - r_S): the inside body's vertices in the solid body's axes.
  const Mat3 rotation_SI = solid_pose.rotation_OB.transpose() * inside_pose.rotation_OB;
  const Vec3 translation_S =
      solid_pose.rotation_OB.transpose() * (inside_pose.r_BO_O_m - solid_pose.r_BO_O_m);
  if (translation_S.norm() > solid.bounding_radius_m + inside.bounding_radius_m) return;
  for (std::size_t k = 0; k < inside.vertices_B_m.size(); ++k) {
    const Vec3 p = rotation_SI * inside.vertices_B_m[k] + translation_S;
    if (p.norm() > solid.bounding_radius_m) continue;
    double depth_m = 0.0;
    std::size_t deepest_piece = 0;
    Vec3 out_S = Vec3::Zero();
    for (std::size_t piece = 0; piece < solid.pieces.size(); ++piece) {
      Vec3 normal_S;
      const double d = depth_inside(solid.pieces[piece], p, &normal_S);
      if (d > depth_m) {
        depth_m = d;
        deepest_piece = piece;
        out_S = normal_S;
      }
    }
    if (depth_m > 0.0) visit(k, depth_m, deepest_piece, out_S);
  }
}

VertexInside deepest_vertex_inside(const BodySolid& solid, const SolidPose& solid_pose,
                                   const BodySolid& inside, const SolidPose& inside_pose) {
  VertexInside deepest;
  visit_vertices_inside(solid, solid_pose, inside, inside_pose,
                        [&](std::size_t vertex, double depth_m, std::size_t piece, const Vec3&) {
                          if (depth_m > deepest.depth_m) deepest = {depth_m, vertex, piece};
                        });
  return deepest;
}

}  // namespace breakup::engine
