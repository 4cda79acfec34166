#include "engine/collision_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

namespace breakup::engine::collision_detail {

bool edge_axes_separate(const Triangle& a, const Triangle& b, double gap_m) {
  const double gap2 = gap_m * gap_m;
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec3& a0 = a[i];
    const Vec3& a_off = a[(i + 2) % 3];  // the vertex off edge i: a's other projection
    const Vec3 edge_a = a[(i + 1) % 3] - a0;
    for (std::size_t j = 0; j < 3; ++j) {
      const Vec3& b0 = b[j];
      const Vec3& b_off = b[(j + 2) % 3];
      const Vec3 axis = edge_a.cross(b[(j + 1) % 3] - b0);
      const double pa0 = axis.dot(a0);
      const double pa1 = axis.dot(a_off);
      const double pb0 = axis.dot(b0);
      const double pb1 = axis.dot(b_off);
      const double gap =
          std::max(std::min(pb0, pb1) - std::max(pa0, pa1), std::min(pa0, pa1) - std::max(pb0, pb1));
      // gap / |axis| > gap_m without the square root (a zero axis, from parallel edges, never passes)
      if (gap > 0.0 && gap * gap > gap2 * axis.squaredNorm()) return true;
    }
  }
  return false;
}

double point_distance_m(const Shape& shape, const Vec3& p, double beyond_m,
                        std::vector<std::int32_t>& stack) {
  double best = beyond_m;
  if (shape.nodes.empty()) return best;
  stack.resize(static_cast<std::size_t>(shape.depth) + 2);
  std::size_t top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const BvhNode& node = shape.nodes[static_cast<std::size_t>(stack[--top])];
    if (((p - node.center_m).cwiseAbs() - node.half_m).cwiseMax(0.0).norm() >= best) continue;
    if (node.count > 0) {
      for (std::int32_t i = node.first; i < node.first + node.count; ++i) {
        const Triangle& t = shape.triangles[static_cast<std::size_t>(i)];
        best = std::min(best, (closest_point_on_triangle(p, t) - p).norm());
      }
      continue;
    }
    // The nearer child last, so that it is walked first and tightens `best` for the other.
    const BvhNode& first = shape.nodes[static_cast<std::size_t>(node.first)];
    const BvhNode& second = shape.nodes[static_cast<std::size_t>(node.first + 1)];
    const bool first_nearer = (p - first.center_m).squaredNorm() <= (p - second.center_m).squaredNorm();
    stack[top++] = first_nearer ? node.first + 1 : node.first;
    stack[top++] = first_nearer ? node.first : node.first + 1;
  }
  return best;
}

Vec3 closest_point_on_triangle(const Vec3& p, const Triangle& t) {
  const Vec3& a = t[0];
  const Vec3& b = t[1];
  const Vec3& c = t[2];
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denominator = va + vb + vc;
  if (!(denominator > 0.0)) {  // degenerate (collinear) triangle: nearest of its three edges
    Vec3 best = a;
    double best_d2 = (p - a).squaredNorm();
    const std::array<std::array<Vec3, 2>, 3> edges{{{a, b}, {b, c}, {c, a}}};
    for (const auto& edge : edges) {
      Vec3 on_edge;
      Vec3 unused;
      const double d = closest_points_of_segments(edge[0], edge[1], p, p, on_edge, unused);
      if (d < best_d2) {
        best_d2 = d;
        best = on_edge;
      }
    }
    return best;
  }
  return a + ab * (vb / denominator) + ac * (vc / denominator);
}

double closest_points_of_segments(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, Vec3& on_p,
                                  Vec3& on_q) {
  const Vec3 d1 = p1 - p0;
  const Vec3 d2 = q1 - q0;
  const Vec3 r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  double s = 0.0;
  double t = 0.0;
  if (a <= 0.0 && e <= 0.0) {
    on_p = p0;
    on_q = q0;
    return r.squaredNorm();
  }
  if (a <= 0.0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0.0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denominator = a * e - b * b;
      s = denominator > 0.0 ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  on_p = p0 + d1 * s;
  on_q = q0 + d2 * t;
  return (on_p - on_q).squaredNorm();
}

namespace {

/// Point where edge [p, q] of one triangle crosses triangle t (not coplanar), if it does. `normal` is t's
/// (unnormalised) normal, dp and dq are normal . (p - t[0]) and normal . (q - t[0]).
bool segment_crosses_triangle(const Vec3& p, const Vec3& q, double dp, double dq, const Triangle& t,
                              const Vec3& normal, Vec3& crossing) {
  if ((dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0) || dp == dq) return false;
  const Vec3 x = p + (q - p) * (dp / (dp - dq));
  // Inside test by the signs of the three edge normals (closed triangle).
  for (int i = 0; i < 3; ++i) {
    const Vec3& u = t[static_cast<std::size_t>(i)];
    const Vec3& v = t[static_cast<std::size_t>((i + 1) % 3)];
    if ((v - u).cross(x - u).dot(normal) < 0.0) return false;
  }
  crossing = x;
  return true;
}

}  // namespace

TriangleDistance triangle_distance(const Triangle& a, const Triangle& b) {
  TriangleDistance best;
  // Each triangle's normal and the other's vertices along it, once for the six edge crossings.
  const Vec3 normal_a = (a[1] - a[0]).cross(a[2] - a[0]);
  const Vec3 normal_b = (b[1] - b[0]).cross(b[2] - b[0]);
  std::array<double, 3> a_along_b{};
  std::array<double, 3> b_along_a{};
  for (std::size_t k = 0; k < 3; ++k) {
    a_along_b[k] = normal_b.dot(a[k] - b[0]);
    b_along_a[k] = normal_a.dot(b[k] - a[0]);
  }
  for (int i = 0; i < 3; ++i) {
    Vec3 crossing;
    const auto i0 = static_cast<std::size_t>(i);
    const auto i1 = static_cast<std::size_t>((i + 1) % 3);
    if (segment_crosses_triangle(a[i0], a[i1], a_along_b[i0], a_along_b[i1], b, normal_b, crossing) ||
        segment_crosses_triangle(b[i0], b[i1], b_along_a[i0], b_along_a[i1], a, normal_a, crossing)) {
      best.distance_m = 0.0;
      best.on_a = crossing;
      best.on_b = crossing;
      return best;
    }
  }
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec3 on_b = closest_point_on_triangle(a[i], b);
    const double d2_ab = (on_b - a[i]).squaredNorm();
    if (d2_ab < best_d2) {
      best_d2 = d2_ab;
      best.on_a = a[i];
      best.on_b = on_b;
    }
    const Vec3 on_a = closest_point_on_triangle(b[i], a);
    const double d2_ba = (on_a - b[i]).squaredNorm();
    if (d2_ba < best_d2) {
      best_d2 = d2_ba;
      best.on_a = on_a;
      best.on_b = b[i];
    }
  }
  // Edge pairs: only closest points inside both edges can beat the vertex-face distances above (a closest
  // point at an edge's end is a vertex, whose distance to the other triangle is already in), so parallel
  // edges and pairs whose infinite lines meet closest outside either edge are skipped unclamped.
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec3& p0 = a[i];
    const Vec3 d1 = a[(i + 1) % 3] - p0;
    const double length2_a = d1.squaredNorm();
    for (std::size_t j = 0; j < 3; ++j) {
      const Vec3& q0 = b[j];
      const Vec3 d2 = b[(j + 1) % 3] - q0;
      const Vec3 r = p0 - q0;
      const double length2_b = d2.squaredNorm();
      const double along = d1.dot(d2);
      const double denominator = length2_a * length2_b - along * along;
      if (!(denominator > 0.0)) continue;
      const double f = d2.dot(r);
      const double s = (along * f - d1.dot(r) * length2_b) / denominator;
      if (!(s > 0.0 && s < 1.0)) continue;
      const double t = (along * s + f) / length2_b;
      if (!(t > 0.0 && t < 1.0)) continue;
      const Vec3 on_a = p0 + d1 * s;
      const Vec3 on_b = q0 + d2 * t;
      const double distance2 = (on_a - on_b).squaredNorm();
      if (distance2 < best_d2) {
        best_d2 = distance2;
        best.on_a = on_a;
        best.on_b = on_b;
      }
    }
  }
  best.distance_m = std::sqrt(best_d2);
  return best;
}

namespace {

struct BuildContext {
  const std::vector<Triangle>& triangles;
  std::vector<std::uint32_t>& order;
  std::vector<Vec3> centroids;
  std::vector<BvhNode>& nodes;
  int max_depth = 0;
};

constexpr std::int32_t kLeafSize = 2;

void fit(BvhNode& node, const BuildContext& context, std::size_t begin, std::size_t end) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  double radius = 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    for (const Vec3& v : context.triangles[context.order[k]]) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
      radius = std::max(radius, v.norm());
    }
  }
  node.center_m = 0.5 * (lo + hi);
  node.half_m = 0.5 * (hi - lo);
  node.max_radius_m = radius;
}

double half_area(const Vec3& lo, const Vec3& hi) {
  const Vec3 e = (hi - lo).cwiseMax(0.0);
  return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
}

// Surface-area heuristic: the split (axis, position in centroid order) minimising
// area(left) * n_left + area(right) * n_right. A hollow body then gets leaves that hug its walls
// instead of boxes spanning the cavity (which an object-median split produces).
void build_node(BuildContext& context, std::size_t node_index, std::size_t begin, std::size_t end,
                int depth) {
  context.max_depth = std::max(context.max_depth, depth);
  fit(context.nodes[node_index], context, begin, end);
  const std::size_t n = end - begin;
  if (n <= static_cast<std::size_t>(kLeafSize)) {
    context.nodes[node_index].first = static_cast<std::int32_t>(begin);
    context.nodes[node_index].count = static_cast<std::int32_t>(n);
    return;
  }
  const auto first = context.order.begin() + static_cast<std::ptrdiff_t>(begin);
  const auto last = context.order.begin() + static_cast<std::ptrdiff_t>(end);
  const auto by_axis = [&](int axis) {
    return [&context, axis](std::uint32_t x, std::uint32_t y) {  // ties by index: deterministic trees
      const double cx = context.centroids[x][axis];
      const double cy = context.centroids[y][axis];
      return cx < cy || (cx == cy && x < y);
    };
  };
  std::vector<double> right_area(n);
  double best_cost = std::numeric_limits<double>::infinity();
  int best_axis = 0;
  std::size_t best_split = n / 2;
  for (int axis = 0; axis < 3; ++axis) {
    std::sort(first, last, by_axis(axis));
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = -lo;
    for (std::size_t k = n; k-- > 1;) {
      for (const Vec3& v : context.triangles[context.order[begin + k]])
        lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      right_area[k] = half_area(lo, hi) * static_cast<double>(n - k);
    }
    lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (std::size_t k = 1; k < n; ++k) {
      for (const Vec3& v : context.triangles[context.order[begin + k - 1]])
        lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      const double cost = half_area(lo, hi) * static_cast<double>(k) + right_area[k];
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = k;
      }
    }
  }
  std::sort(first, last, by_axis(best_axis));
  const std::size_t middle = begin + best_split;
  const std::size_t child = context.nodes.size();
  context.nodes.emplace_back();
  context.nodes.emplace_back();
  context.nodes[node_index].first = static_cast<std::int32_t>(child);
  context.nodes[node_index].count = 0;
  build_node(context, child, begin, middle, depth + 1);
  build_node(context, child + 1, middle, end, depth + 1);
}

/// Shape::features per input triangle: feature edges and the vertices they touch.
std::vector<std::uint8_t> feature_bits(const TriangleMesh& mesh, const std::vector<Triangle>& input,
                                       double internal_edge_angle_rad) {
  // Vertices matched by position (a triangle soup has no shared indices).
  std::vector<std::uint32_t> by_position(mesh.vertices_m.size());
  std::iota(by_position.begin(), by_position.end(), 0u);
  const auto less = [&](std::uint32_t x, std::uint32_t y) {
    const Vec3& p = mesh.vertices_m[x];
    const Vec3& q = mesh.vertices_m[y];
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  };
  std::sort(by_position.begin(), by_position.end(), less);
  std::vector<std::uint32_t> welded(mesh.vertices_m.size());
  for (std::size_t k = 0; k < by_position.size(); ++k) {
    const bool same = k > 0 && mesh.vertices_m[by_position[k]] == mesh.vertices_m[by_position[k - 1]];
    welded[by_position[k]] = same ? welded[by_position[k - 1]] : by_position[k];
  }
  struct Edge {
    std::uint32_t low, high, triangle;
    int slot;
  };
  std::vector<Edge> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = welded[mesh.triangles[t][static_cast<std::size_t>(k)]];
      const std::uint32_t v = welded[mesh.triangles[t][static_cast<std::size_t>((k + 1) % 3)]];
      edges.push_back({std::min(u, v), std::max(u, v), static_cast<std::uint32_t>(t), k});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return std::tie(x.low, x.high, x.triangle, x.slot) < std::tie(y.low, y.high, y.triangle, y.slot);
  });
  const auto unit_normal = [&](std::uint32_t t) -> Vec3 {
    const Triangle& tri = input[t];
    const Vec3 n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    return n.norm() > 0.0 ? Vec3(n.normalized()) : Vec3::Zero();
  };
  const double cos_internal = std::cos(internal_edge_angle_rad);
  std::vector<std::uint8_t> bits(mesh.triangles.size(), 0);
  std::vector<char> feature_vertex(mesh.vertices_m.size(), 0);
  for (std::size_t begin = 0; begin < edges.size();) {
    std::size_t end = begin + 1;
    while (end < edges.size() && edges[end].low == edges[begin].low && edges[end].high == edges[begin].high)
      ++end;
    const bool internal =
        end - begin == 2 &&
        unit_normal(edges[begin].triangle).dot(unit_normal(edges[begin + 1].triangle)) >= cos_internal;
    if (!internal) {
      for (std::size_t k = begin; k < end; ++k) bits[edges[k].triangle] |= std::uint8_t(1u << edges[k].slot);
      feature_vertex[edges[begin].low] = 1;
      feature_vertex[edges[begin].high] = 1;
    }
    begin = end;
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (feature_vertex[welded[mesh.triangles[t][k]]]) bits[t] |= std::uint8_t(1u << (3 + k));
    }
  }
  return bits;
}

}  // namespace

std::uint8_t feature_of(const Vec3& p, const Triangle& t) {
  const Vec3 e1 = t[1] - t[0];
  const Vec3 e2 = t[2] - t[0];
  const Vec3 d = p - t[0];
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const double denominator = d11 * d22 - d12 * d12;
  if (!(denominator > 1e-12 * d11 * d22)) return 0x3F;
  const double b1 = (d22 * e1.dot(d) - d12 * e2.dot(d)) / denominator;
  const double b2 = (d11 * e2.dot(d) - d12 * e1.dot(d)) / denominator;
  const std::array<double, 3> barycentric{1.0 - b1 - b2, b1, b2};
  constexpr double kZero = 1e-9;
  int zeros = 0;
  int zero = 0;
  int nonzero = 0;
  for (int k = 0; k < 3; ++k) {
    if (barycentric[static_cast<std::size_t>(k)] <= kZero) {
      ++zeros;
      zero = k;
    } else {
      nonzero = k;
    }
  }
  if (zeros == 0) return 0;
  if (zeros == 1) return std::uint8_t(1u << ((zero + 1) % 3));  // the edge opposite vertex `zero`
  return std::uint8_t(1u << (3 + nonzero));
}

Shape build_shape(const TriangleMesh& mesh, double internal_edge_angle_rad) {
  std::vector<Triangle> input;
  input.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    input.push_back({mesh.vertices_m[t[0]], mesh.vertices_m[t[1]], mesh.vertices_m[t[2]]});
  Shape shape;
  if (input.empty()) return shape;
  const std::vector<std::uint8_t> features = feature_bits(mesh, input, internal_edge_angle_rad);
  std::vector<std::uint32_t> order(input.size());
  std::iota(order.begin(), order.end(), 0u);
  shape.nodes.reserve(2 * input.size());
  shape.nodes.emplace_back();
  BuildContext context{input, order, {}, shape.nodes, 0};
  context.centroids.reserve(input.size());
  for (const Triangle& t : input) context.centroids.push_back((t[0] + t[1] + t[2]) / 3.0);
  build_node(context, 0, 0, input.size(), 1);
  shape.depth = context.max_depth;
  shape.original = order;
  shape.triangles.reserve(input.size());
  for (const std::uint32_t index : order) {
    const Triangle& t = input[index];
    shape.triangles.push_back(t);
    shape.features.push_back(features[index]);
    const Vec3 normal = (t[1] - t[0]).cross(t[2] - t[0]);
    const double length = normal.norm();
    shape.normals.push_back(length > 0.0 ? Vec3(normal / length) : Vec3::Zero());
    const double radius = std::max({t[0].norm(), t[1].norm(), t[2].norm()});
    shape.max_radius_m.push_back(radius);
    shape.bounding_radius_m = std::max(shape.bounding_radius_m, radius);
  }
  return shape;
}

}  // namespace breakup::engine::collision_detail
