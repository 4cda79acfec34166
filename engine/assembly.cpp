#include "engine/assembly.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "engine/collision_geometry.hpp"

namespace breakup::engine {

namespace {

std::size_t find_root(std::span<std::size_t> parent, std::size_t c) {
  while (parent[c] != c) {
    parent[c] = parent[parent[c]];
    c = parent[c];
  }
  return c;
}

// Moller-Trumbore: the ray p + t d meets triangle (a, b, c) at some t > 0.
bool ray_hits(const Vec3& p, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;
  const Vec3 s = p - a;
  const double u = s.dot(h) / det;
  if (u < 0.0 || u > 1.0) return false;
  const Vec3 q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0.0 || u + v > 1.0) return false;
  return e2.dot(q) / det > 0.0;
}

}  // namespace

Assembly build_assembly(const CaseSpec& spec) {
  Assembly assembly;
  assembly.component_count = spec.components.size();
  for (const JointSpec& joint : spec.joints) {
    const std::size_t trigger = assembly.triggers.size();
    assembly.triggers.push_back({joint.name, joint.trigger, joint.components, false});
    for (std::size_t i = 1; i < joint.components.size(); ++i) {
      assembly.links.push_back({joint.components.front(), joint.components[i], trigger});
    }
  }
  for (const ReleaseSpec& release : spec.releases) {
    const std::size_t trigger = assembly.triggers.size();
    std::vector<std::size_t> connected{release.component};
    connected.insert(connected.end(), release.hosts.begin(), release.hosts.end());
    assembly.triggers.push_back(
        {"release " + spec.components[release.component].name, release.trigger, connected, true});
    for (std::size_t host : release.hosts) assembly.links.push_back({release.component, host, trigger});
  }
  return assembly;
}

void partition(const Assembly& assembly, std::span<const std::uint8_t> fired, std::span<std::size_t> group) {
  for (std::size_t c = 0; c < group.size(); ++c) group[c] = c;
  for (const Link& link : assembly.links) {
    if (fired[link.trigger] != 0) continue;
    const std::size_t a = find_root(group, link.a), b = find_root(group, link.b);
    if (a != b) group[std::max(a, b)] = std::min(a, b);
  }
  for (std::size_t c = 0; c < group.size(); ++c) group[c] = find_root(group, c);
}

std::vector<std::vector<std::size_t>> groups_of(std::span<const std::size_t> group) {
  std::map<std::size_t, std::vector<std::size_t>> by_root;
  for (std::size_t c = 0; c < group.size(); ++c) by_root[group[c]].push_back(c);
  std::vector<std::vector<std::size_t>> groups;
  for (auto& [root, members] : by_root) groups.push_back(std::move(members));
  return groups;
}

RigidMotion split_motion(const RigidMotion& parent, const Vec3& r_child_m) {
  return {r_child_m, parent.v_m_s + parent.omega_rad_s.cross(r_child_m - parent.r_m), parent.omega_rad_s};
}

double overlap_depth_m(const TriangleMesh& a, const TriangleMesh& b) {
  const Aabb box_b = bounding_box(b);
  // A direction no face of a primitive is parallel to, so parity rays do not graze edges.
  const Vec3 direction = Vec3(0.5773, 0.5776, 0.5779).normalized();
  // Sample points: the vertices and the triangle centroids (faces that overlap another's faces in their
  // plane have every vertex on the other's surface).
  std::vector<Vec3> points = a.vertices_m;
  for (const auto& t : a.triangles) {
    points.push_back((a.vertices_m[t[0]] + a.vertices_m[t[1]] + a.vertices_m[t[2]]) / 3.0);
  }
  double depth = 0.0;
  for (const Vec3& p : points) {
    if ((p.array() < box_b.min_m.array()).any() || (p.array() > box_b.max_m.array()).any()) continue;
    int crossings = 0;
    double distance = std::numeric_limits<double>::infinity();
    for (const auto& t : b.triangles) {
      const Vec3& v0 = b.vertices_m[t[0]];
      const Vec3& v1 = b.vertices_m[t[1]];
      const Vec3& v2 = b.vertices_m[t[2]];
      if (ray_hits(p, direction, v0, v1, v2)) ++crossings;
      distance =
          std::min(distance, (collision_detail::closest_point_on_triangle(p, {v0, v1, v2}) - p).norm());
    }
    if (crossings % 2 == 1) depth = std::max(depth, distance);
  }
  return depth;
}

}  // namespace breakup::engine
