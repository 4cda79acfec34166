#pragma once
// Internal to the collision library: exact triangle-triangle distance and a bounding-volume tree built
// once per body in its body frame, traversed tree against tree under the relative transform of two
// bodies (no rebuild for rigid motion).
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "engine/mesh.hpp"

namespace breakup::engine::collision_detail {

using Triangle = std::array<Vec3, 3>;

/// Closest points of two triangles.
struct TriangleDistance {
  double distance_m = 0.0;   ///< [m] 0 when the triangles intersect
  Vec3 on_a = Vec3::Zero();  ///< [m] closest point on the first triangle
  Vec3 on_b = Vec3::Zero();  ///< [m] closest point on the second triangle
};

/// Exact distance between two (possibly degenerate) triangles: zero if an edge of one crosses the other,
/// else the least of the 6 vertex-triangle and 9 edge-edge distances.
TriangleDistance triangle_distance(const Triangle& a, const Triangle& b);

/// Whether the projections of triangles a and b onto one of the nine cross products of an edge of `a`
/// with an edge of `b` are more than `gap_m` apart, which proves their distance exceeds gap_m (the gap along
/// any unit direction bounds it from below). 4 dot products per direction (each triangle projects to two
/// values, its edge being perpendicular), stopping at the first that separates: a cheap reject for the
/// pairs the face planes cannot separate (triangles crossing each other's planes).
bool edge_axes_separate(const Triangle& a, const Triangle& b, double gap_m);

/// Closest point to p on triangle t (Voronoi regions of vertices, edges, face).
Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t);

/// Closest points of segments [p0, p1] and [q0, q1]; returns the squared distance.
double closest_points_of_segments(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, Vec3& on_p,
                                  Vec3& on_q);

/// Axis-aligned box node in the body frame.
struct BvhNode {
  Vec3 center_m = Vec3::Zero();
  Vec3 half_m = Vec3::Zero();
  double max_radius_m = 0.0;  ///< [m] largest distance of a vertex below this node from the body origin
  std::int32_t first = 0;     ///< leaf: first triangle; inner: index of the first child (second = first + 1)
  std::int32_t count = 0;     ///< triangles in a leaf, 0 for an inner node
};

/// One body's collision shape: triangles reordered by the tree, in body axes about the centre of mass.
struct Shape {
  std::vector<Triangle> triangles;
  std::vector<Vec3> normals;            ///< [-] unit right-hand normal (zero for a degenerate triangle)
  std::vector<double> max_radius_m;     ///< [m] largest vertex distance from the origin, per triangle
  std::vector<std::uint32_t> original;  ///< index of each triangle in the mesh given to add_body
  /// Per triangle: bit k (0..2) set when edge k (vertex k to k + 1) is a feature edge (on the boundary,
  /// non-manifold, or between faces whose normals differ by more than the internal-edge angle); bit 3 + k
  /// set when vertex k touches a feature edge. Contacts on the other (internal) edges and vertices of a
  /// nearly flat region are covered by the neighbouring faces.
  std::vector<std::uint8_t> features;
  std::vector<BvhNode> nodes;      ///< nodes[0] is the root
  int depth = 0;                   ///< levels of the tree
  double bounding_radius_m = 0.0;  ///< [m] largest vertex distance from the origin
};

/// [m] distance from point p (shape axes) to the nearest triangle of `shape` when that is below `beyond_m`,
/// else beyond_m: a walk of the tree that skips every node farther than the nearest triangle found so far.
/// `stack` is scratch (resized to the tree's depth).
double point_distance_m(const Shape& shape, const Vec3& p, double beyond_m, std::vector<std::int32_t>& stack);

/// Builds the tree; edges between faces whose normals differ by at most `internal_edge_angle_rad` are
/// internal. Vertices are matched by position, so a mesh given as a triangle soup is handled too.
Shape build_shape(const TriangleMesh& mesh, double internal_edge_angle_rad);

/// Where p lies on triangle t, as a feature bit of Shape::features: 0 for the face interior, 1 << k for
/// edge k, 1 << (3 + k) for vertex k (barycentric coordinates within `1e-9` of 0 count as 0); a
/// degenerate triangle reports all its bits.
std::uint8_t feature_of(const Vec3& p, const Triangle& t);

/// Shape b's boxes, triangles and face normals in A's frame (x_A = R x_B + t) at one pose, each computed
/// on first use: in a traversal a node or triangle of b meets many of a's. `begin` starts a pose (traverse
/// calls it); `reserve` sizes the storage once, outside the hot loop.
class PosedShape {
 public:
  void reserve(const Shape& shape) {
    if (node_stamp_.size() < shape.nodes.size()) {
      centers_m_.resize(shape.nodes.size());
      halves_m_.resize(shape.nodes.size());
      node_stamp_.resize(shape.nodes.size(), 0u);
    }
    if (triangle_stamp_.size() < shape.triangles.size()) {
      triangles_.resize(shape.triangles.size());
      normals_.resize(shape.triangles.size());
      triangle_stamp_.resize(shape.triangles.size(), 0u);
    }
  }
  void begin(const Shape& shape, const Mat3& rotation_AB, const Vec3& translation_AB) {
    shape_ = &shape;
    rotation_ = rotation_AB;
    abs_rotation_ = rotation_AB.cwiseAbs();
    translation_ = translation_AB;
    if (++current_ == 0) {  // the stamp wrapped: forget every entry
      std::fill(node_stamp_.begin(), node_stamp_.end(), 0u);
      std::fill(triangle_stamp_.begin(), triangle_stamp_.end(), 0u);
      current_ = 1;
    }
  }
  /// Lower bound on the distance between box a (frame A) and node ib of the posed shape (their gap along A's
  /// axes, b's box enlarged to the axis-aligned box around it).
  double box_distance(const BvhNode& a, std::size_t ib) {
    if (node_stamp_[ib] != current_) {
      node_stamp_[ib] = current_;
      centers_m_[ib] = rotation_ * shape_->nodes[ib].center_m + translation_;
      halves_m_[ib] = abs_rotation_ * shape_->nodes[ib].half_m;
    }
    const Vec3 gap = ((centers_m_[ib] - a.center_m).cwiseAbs() - a.half_m - halves_m_[ib]).cwiseMax(0.0);
    return gap.norm();
  }
  /// Triangle j in A's frame; `normal` gets its face normal there.
  const Triangle& triangle(std::size_t j, const Vec3*& normal) {
    if (triangle_stamp_[j] != current_) {
      triangle_stamp_[j] = current_;
      const Triangle& t = shape_->triangles[j];
      triangles_[j] = {rotation_ * t[0] + translation_, rotation_ * t[1] + translation_,
                       rotation_ * t[2] + translation_};
      normals_[j] = rotation_ * shape_->normals[j];
    }
    normal = &normals_[j];
    return triangles_[j];
  }

 private:
  std::vector<Vec3> centers_m_, halves_m_;
  std::vector<Triangle> triangles_;
  std::vector<Vec3> normals_;
  std::vector<std::uint32_t> node_stamp_, triangle_stamp_;
  std::uint32_t current_ = 0;
  const Shape* shape_ = nullptr;
  Mat3 rotation_ = Mat3::Identity(), abs_rotation_ = Mat3::Identity();
  Vec3 translation_ = Vec3::Zero();
};

/// traverse_nodes (below) from the node pair `start` (node indices of a and b) down, with `posed_b` already
/// begun at the pose.
template <class Visit, class LeafNodes>
void traverse_nodes_from(const Shape& a, const Shape& b, std::array<std::int32_t, 2> start,
                         std::vector<std::array<std::int32_t, 2>>& stack, PosedShape& posed_b, Visit&& visit,
                         LeafNodes&& leaf_nodes) {
  std::size_t top = 0;
  stack[top++] = start;
  while (top > 0) {
    const auto [ia, ib] = stack[--top];
    const BvhNode& na = a.nodes[static_cast<std::size_t>(ia)];
    const BvhNode& nb = b.nodes[static_cast<std::size_t>(ib)];
    if (!visit(na, nb, posed_b.box_distance(na, static_cast<std::size_t>(ib)))) continue;
    if (na.count > 0 && nb.count > 0) {
      leaf_nodes(ia, ib);
      continue;
    }
    const bool split_a =
        nb.count > 0 || (na.count == 0 && na.half_m.squaredNorm() >= nb.half_m.squaredNorm());
    if (split_a) {
      stack[top++] = {na.first + 1, ib};
      stack[top++] = {na.first, ib};
    } else {
      stack[top++] = {ia, nb.first + 1};
      stack[top++] = {ia, nb.first};
    }
  }
}

/// Depth-first traversal of the node pairs of two trees. `visit(node_a, node_b, lower_bound_distance)`
/// returns false to prune the pair; `leaf_nodes(index_a, index_b)` is called for the unpruned pairs of
/// leaves, and may read b's posed boxes and triangles from `posed_b`. The order is independent of the pose
/// (the larger box in body axes is split). `stack` is scratch of at least 2 (depth_a + depth_b) + 2 entries;
/// `posed_b` is reserved for b.
template <class Visit, class LeafNodes>
void traverse_nodes(const Shape& a, const Shape& b, const Mat3& rotation_AB, const Vec3& translation_AB,
                    std::vector<std::array<std::int32_t, 2>>& stack, PosedShape& posed_b, Visit&& visit,
                    LeafNodes&& leaf_nodes) {
  posed_b.begin(b, rotation_AB, translation_AB);
  traverse_nodes_from(a, b, {0, 0}, stack, posed_b, visit, leaf_nodes);
}

/// traverse_nodes' `leaf_nodes` for a `leaf(triangle_a, triangle_b)` called on every triangle pair below an
/// unpruned pair of leaves.
template <class Leaf>
auto each_triangle_pair(const Shape& a, const Shape& b, Leaf& leaf) {
  return [&a, &b, &leaf](std::int32_t ia, std::int32_t ib) {
    const BvhNode& na = a.nodes[static_cast<std::size_t>(ia)];
    const BvhNode& nb = b.nodes[static_cast<std::size_t>(ib)];
    for (std::int32_t i = na.first; i < na.first + na.count; ++i) {
      for (std::int32_t j = nb.first; j < nb.first + nb.count; ++j) leaf(i, j);
    }
  };
}

/// traverse_nodes down to the triangles: `leaf(triangle_a, triangle_b)` for the triangle pairs below
/// unpruned leaf pairs.
template <class Visit, class Leaf>
void traverse(const Shape& a, const Shape& b, const Mat3& rotation_AB, const Vec3& translation_AB,
              std::vector<std::array<std::int32_t, 2>>& stack, PosedShape& posed_b, Visit&& visit,
              Leaf&& leaf) {
  traverse_nodes(a, b, rotation_AB, translation_AB, stack, posed_b, visit, each_triangle_pair(a, b, leaf));
}

}  // namespace breakup::engine::collision_detail
