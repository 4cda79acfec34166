#include "engine/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numbers>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

namespace breakup::engine {

namespace {

using Triangle = std::array<std::uint32_t, 3>;

Vec3 bounding_box_center(const TriangleMesh& mesh) {
  const Aabb box = bounding_box(mesh);
  return 0.5 * (box.min_m + box.max_m);
}

/// Welds vertices closer than `tolerance_m` onto the first such vertex seen (vertex order), through
/// a hash grid of cell size `tolerance_m`. Returns the old-to-new index map; `mesh.vertices_m` is
/// reduced to the kept vertices.
std::vector<std::uint32_t> weld_vertices(TriangleMesh& mesh, double tolerance_m) {
  const std::size_t count = mesh.vertices_m.size();
  std::vector<std::uint32_t> new_index(count);
  std::vector<Vec3> kept;
  kept.reserve(count);

  if (!(tolerance_m > 0.0)) {
    std::map<std::array<double, 3>, std::uint32_t> exact;
    for (std::size_t i = 0; i < count; ++i) {
      const Vec3& p = mesh.vertices_m[i];
      const auto [it, inserted] =
          exact.try_emplace({p.x(), p.y(), p.z()}, static_cast<std::uint32_t>(kept.size()));
      if (inserted) kept.push_back(p);
      new_index[i] = it->second;
    }
    mesh.vertices_m = std::move(kept);
    return new_index;
  }

  using Cell = std::array<std::int64_t, 3>;
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      const auto mix = [](std::uint64_t h, std::int64_t v) {
        return (h ^ static_cast<std::uint64_t>(v)) * 0x100000001b3ULL;
      };
      return static_cast<std::size_t>(mix(mix(mix(0xcbf29ce484222325ULL, c[0]), c[1]), c[2]));
    }
  };
  const auto cell_of = [tolerance_m](const Vec3& p) {
    // Clamped so that absurd coordinate/tolerance ratios cannot overflow the integer conversion.
    constexpr double limit = 4.0e18;
    Cell c{};
    for (int axis = 0; axis < 3; ++axis) {
      c[axis] = static_cast<std::int64_t>(std::clamp(std::floor(p[axis] / tolerance_m), -limit, limit));
    }
    return c;
  };

  std::unordered_map<Cell, std::vector<std::uint32_t>, CellHash> grid;
  const double tolerance_squared = tolerance_m * tolerance_m;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3& p = mesh.vertices_m[i];
    const Cell home = cell_of(p);
    std::uint32_t match = static_cast<std::uint32_t>(kept.size());
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto found = grid.find(Cell{home[0] + dx, home[1] + dy, home[2] + dz});
          if (found == grid.end()) continue;
          for (const std::uint32_t candidate : found->second) {
            if (candidate < match && (kept[candidate] - p).squaredNorm() <= tolerance_squared) {
              match = candidate;
            }
          }
        }
      }
    }
    if (match == kept.size()) {
      kept.push_back(p);
      grid[home].push_back(match);
    }
    new_index[i] = match;
  }
  mesh.vertices_m = std::move(kept);
  return new_index;
}

/// Removes vertices no triangle uses; returns how many were removed.
std::size_t drop_unreferenced_vertices(TriangleMesh& mesh) {
  constexpr std::uint32_t unused = 0xffffffffU;
  std::vector<std::uint32_t> new_index(mesh.vertices_m.size(), unused);
  std::vector<Vec3> kept;
  kept.reserve(mesh.vertices_m.size());
  for (Triangle& triangle : mesh.triangles) {
    for (std::uint32_t& v : triangle) {
      if (new_index[v] == unused) {
        new_index[v] = static_cast<std::uint32_t>(kept.size());
        kept.push_back(mesh.vertices_m[v]);
      }
      v = new_index[v];
    }
  }
  const std::size_t removed = mesh.vertices_m.size() - kept.size();
  mesh.vertices_m = std::move(kept);
  return removed;
}

/// Height over the longest edge within the tolerance: a sliver thinner than the weld tolerance.
bool has_no_area(const TriangleMesh& mesh, const Triangle& t, double tolerance_m) {
  const Vec3& a = mesh.vertices_m[t[0]];
  const Vec3& b = mesh.vertices_m[t[1]];
  const Vec3& c = mesh.vertices_m[t[2]];
  const double twice_area = (b - a).cross(c - a).norm();
  const double longest_edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  return twice_area <= tolerance_m * longest_edge;
}

/// One directed use of an undirected edge by a triangle.
struct EdgeUse {
  std::uint32_t low = 0;
  std::uint32_t high = 0;
  std::uint32_t triangle = 0;
  bool forward = false;  ///< the triangle traverses the edge from low to high
};

/// Signed solid angle [sr] of triangle (a, b, c) seen from the origin (Van Oosterom and Strackee 1983).
double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double la = a.norm();
  const double lb = b.norm();
  const double lc = c.norm();
  const double numerator = a.dot(b.cross(c));
  const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(numerator, denominator);
}

std::string short_number(double value) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.3g", value);
  return text.data();
}

std::string count_text(std::size_t n, const char* singular, const char* plural) {
  return std::to_string(n) + " " + (n == 1 ? singular : plural);
}

}  // namespace

PanelSet compute_panels(const TriangleMesh& mesh) {
  PanelSet panels;
  const std::size_t count = mesh.triangles.size();
  panels.centroid_m.reserve(count);
  panels.normal.reserve(count);
  panels.area_m2.reserve(count);
  for (const Triangle& t : mesh.triangles) {
    const Vec3& a = mesh.vertices_m[t[0]];
    const Vec3& b = mesh.vertices_m[t[1]];
    const Vec3& c = mesh.vertices_m[t[2]];
    const Vec3 area_vector_twice = (b - a).cross(c - a);
    const double twice_area = area_vector_twice.norm();
    panels.centroid_m.push_back((a + b + c) / 3.0);
    panels.normal.push_back(twice_area > 0.0 ? Vec3(area_vector_twice / twice_area) : Vec3::Zero());
    panels.area_m2.push_back(0.5 * twice_area);
  }
  return panels;
}

MassProperties compute_mass_properties(const TriangleMesh& mesh) {
  // Each triangle and the reference point o span a tetrahedron of signed volume det[a b c]/6 (a, b, c
  // relative to o), first moment vol (a+b+c)/4 and second moment
  // integral x x^T dV = det/120 (a a^T + b b^T + c c^T + s s^T), s = a+b+c: the canonical tetrahedron's
  // covariance det/120 [[2,1,1],[1,2,1],[1,1,2]] mapped to the vertices (Tonon 2005, J. Math. Stat. 1(1)).
  // Summing over a closed surface gives the solid's moments.
  // Taking o at the bounding-box centre keeps the sums free of cancellation far from the origin.
  MassProperties result;
  if (mesh.triangles.empty()) return result;
  const Vec3 origin = bounding_box_center(mesh);
  double six_volume = 0.0;
  Vec3 first_moment_times_24 = Vec3::Zero();
  Mat3 second_moment_times_120 = Mat3::Zero();
  for (const Triangle& t : mesh.triangles) {
    const Vec3 a = mesh.vertices_m[t[0]] - origin;
    const Vec3 b = mesh.vertices_m[t[1]] - origin;
    const Vec3 c = mesh.vertices_m[t[2]] - origin;
    const double det = a.dot(b.cross(c));
    const Vec3 s = a + b + c;
    six_volume += det;
    first_moment_times_24 += det * s;
    second_moment_times_120 +=
        det * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (six_volume == 0.0) return result;
  const double volume = six_volume / 6.0;
  const Vec3 centroid_offset = first_moment_times_24 / (4.0 * six_volume);
  // Second moment about the centroid, then I = tr(C) 1 - C.
  const Mat3 covariance =
      second_moment_times_120 / 120.0 - volume * (centroid_offset * centroid_offset.transpose());
  result.volume_m3 = volume;
  result.centroid_m = origin + centroid_offset;
  result.inertia_about_centroid_m5 = covariance.trace() * Mat3::Identity() - covariance;
  return result;
}

Aabb bounding_box(const TriangleMesh& mesh) {
  Aabb box;
  if (mesh.vertices_m.empty()) return box;
  box.min_m = mesh.vertices_m.front();
  box.max_m = mesh.vertices_m.front();
  for (const Vec3& p : mesh.vertices_m) {
    box.min_m = box.min_m.cwiseMin(p);
    box.max_m = box.max_m.cwiseMax(p);
  }
  return box;
}

double largest_extent_m(const TriangleMesh& mesh) {
  const Aabb box = bounding_box(mesh);
  return (box.max_m - box.min_m).maxCoeff();
}

void transform_mesh(TriangleMesh& mesh, const Mat3& rotation, const Vec3& translation_m) {
  for (Vec3& p : mesh.vertices_m) p = rotation * p + translation_m;
}

void append_mesh(TriangleMesh& into, const TriangleMesh& part) {
  const auto offset = static_cast<std::uint32_t>(into.vertices_m.size());
  into.vertices_m.insert(into.vertices_m.end(), part.vertices_m.begin(), part.vertices_m.end());
  into.triangles.reserve(into.triangles.size() + part.triangles.size());
  for (const Triangle& t : part.triangles)
    into.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

RigidMass rigid_mass(const MassProperties& properties, double density_kg_m3) {
  RigidMass result;
  result.mass_kg = density_kg_m3 * properties.volume_m3;
  result.center_of_mass_m = properties.centroid_m;
  result.inertia_kg_m2 = density_kg_m3 * properties.inertia_about_centroid_m5;
  return result;
}

RigidMass combine(const RigidMass& a, const RigidMass& b) {
  RigidMass result;
  result.mass_kg = a.mass_kg + b.mass_kg;
  if (result.mass_kg == 0.0) {
    result.inertia_kg_m2 = a.inertia_kg_m2 + b.inertia_kg_m2;
    return result;
  }
  result.center_of_mass_m =
      (a.mass_kg * a.center_of_mass_m + b.mass_kg * b.center_of_mass_m) / result.mass_kg;
  // Parallel-axis (Huygens-Steiner) theorem: I_o = I_c + m (|d|^2 1 - d d^T), d from o to the part's centre.
  const auto steiner = [](double mass, const Vec3& d) {
    return Mat3(mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
  };
  result.inertia_kg_m2 = a.inertia_kg_m2 + steiner(a.mass_kg, a.center_of_mass_m - result.center_of_mass_m) +
                         b.inertia_kg_m2 + steiner(b.mass_kg, b.center_of_mass_m - result.center_of_mass_m);
  return result;
}

MeshDiagnosis diagnose_and_repair(TriangleMesh& mesh, double weld_tolerance_m) {
  MeshDiagnosis diagnosis;
  if (mesh.triangles.empty()) {
    diagnosis.problems.push_back("empty mesh: no triangles");
    return diagnosis;
  }
  const std::size_t non_finite = static_cast<std::size_t>(std::count_if(
      mesh.vertices_m.begin(), mesh.vertices_m.end(), [](const Vec3& p) { return !p.allFinite(); }));
  if (non_finite > 0) {
    diagnosis.problems.push_back(count_text(non_finite, "vertex has", "vertices have") +
                                 " non-finite coordinates");
    return diagnosis;
  }
  const std::size_t bad_index = static_cast<std::size_t>(
      std::count_if(mesh.triangles.begin(), mesh.triangles.end(), [&mesh](const Triangle& t) {
        return std::any_of(t.begin(), t.end(),
                           [&mesh](std::uint32_t v) { return v >= mesh.vertices_m.size(); });
      }));
  if (bad_index > 0) {
    diagnosis.problems.push_back(count_text(bad_index, "triangle refers", "triangles refer") +
                                 " to a vertex index beyond the " + std::to_string(mesh.vertices_m.size()) +
                                 " vertices");
    return diagnosis;
  }

  // 1. Weld coincident vertices (STL stores every triangle's corners separately).
  const std::size_t vertices_before = mesh.vertices_m.size();
  const std::vector<std::uint32_t> welded = weld_vertices(mesh, weld_tolerance_m);
  for (Triangle& t : mesh.triangles) {
    for (std::uint32_t& v : t) v = welded[v];
  }
  if (mesh.vertices_m.size() < vertices_before) {
    diagnosis.repairs.push_back("welded " +
                                count_text(vertices_before - mesh.vertices_m.size(), "vertex", "vertices") +
                                " onto coincident ones (tolerance " + short_number(weld_tolerance_m) +
                                " m), leaving " + std::to_string(mesh.vertices_m.size()));
  }

  // 2. Degenerate and duplicate triangles. A triangle with a repeated corner (an edge collapsed by the
  // weld) goes. A sliver with three distinct corners goes only where that opens no edge: inside a closed
  // surface (filling a T-junction) it is part of the topology and, with no area, harmless.
  std::size_t degenerate = static_cast<std::size_t>(std::erase_if(
      mesh.triangles, [](const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }));
  {
    std::vector<std::pair<Triangle, std::uint32_t>> sorted_corners;
    sorted_corners.reserve(mesh.triangles.size());
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      Triangle key = mesh.triangles[i];
      std::sort(key.begin(), key.end());
      sorted_corners.emplace_back(key, static_cast<std::uint32_t>(i));
    }
    std::sort(sorted_corners.begin(), sorted_corners.end());
    std::vector<bool> duplicate(mesh.triangles.size(), false);
    for (std::size_t i = 1; i < sorted_corners.size(); ++i) {
      if (sorted_corners[i].first == sorted_corners[i - 1].first) duplicate[sorted_corners[i].second] = true;
    }
    std::vector<Triangle> unique;
    unique.reserve(mesh.triangles.size());
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      if (!duplicate[i]) unique.push_back(mesh.triangles[i]);
    }
    const std::size_t duplicates = mesh.triangles.size() - unique.size();
    mesh.triangles = std::move(unique);
    if (duplicates > 0) {
      diagnosis.repairs.push_back("removed " +
                                  count_text(duplicates, "duplicate triangle", "duplicate triangles"));
    }
  }
  {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    edges.reserve(3 * mesh.triangles.size());
    const auto edge = [](const Triangle& t, std::size_t k) {
      const std::uint32_t from = t[k];
      const std::uint32_t to = t[(k + 1) % 3];
      return std::pair{std::min(from, to), std::max(from, to)};
    };
    for (const Triangle& t : mesh.triangles) {
      for (std::size_t k = 0; k < 3; ++k) edges.push_back(edge(t, k));
    }
    std::sort(edges.begin(), edges.end());
    const auto opens_an_edge = [&edges, &edge](const Triangle& t) {
      for (std::size_t k = 0; k < 3; ++k) {
        const auto [first, last] = std::equal_range(edges.begin(), edges.end(), edge(t, k));
        if (last - first == 2) return true;
      }
      return false;
    };
    degenerate += static_cast<std::size_t>(
        std::erase_if(mesh.triangles, [&mesh, weld_tolerance_m, &opens_an_edge](const Triangle& t) {
          return has_no_area(mesh, t, weld_tolerance_m) && !opens_an_edge(t);
        }));
  }
  if (degenerate > 0) {
    diagnosis.repairs.push_back("removed " + count_text(degenerate, "degenerate (zero-area) triangle",
                                                        "degenerate (zero-area) triangles"));
  }
  const std::size_t unreferenced = drop_unreferenced_vertices(mesh);
  if (unreferenced > 0) {
    diagnosis.repairs.push_back("removed " +
                                count_text(unreferenced, "unreferenced vertex", "unreferenced vertices"));
  }
  if (mesh.triangles.empty()) {
    diagnosis.problems.push_back("empty mesh: no triangles left after removing degenerate ones");
    return diagnosis;
  }

  // 3. Edge adjacency.
  const std::size_t triangle_count = mesh.triangles.size();
  std::vector<EdgeUse> uses;
  uses.reserve(3 * triangle_count);
  for (std::size_t i = 0; i < triangle_count; ++i) {
    const Triangle& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t from = t[static_cast<std::size_t>(k)];
      const std::uint32_t to = t[static_cast<std::size_t>((k + 1) % 3)];
      uses.push_back({std::min(from, to), std::max(from, to), static_cast<std::uint32_t>(i), from < to});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return std::tie(x.low, x.high, x.triangle) < std::tie(y.low, y.high, y.triangle);
  });
  struct Neighbour {
    std::uint32_t triangle;
    bool same_direction;  ///< both traverse the shared edge the same way: their windings disagree
  };
  std::vector<std::vector<Neighbour>> neighbours(triangle_count);
  std::size_t boundary_edges = 0;
  std::size_t non_manifold_edges = 0;
  for (std::size_t begin = 0; begin < uses.size();) {
    std::size_t end = begin + 1;
    while (end < uses.size() && uses[end].low == uses[begin].low && uses[end].high == uses[begin].high) ++end;
    const std::size_t sharing = end - begin;
    if (sharing == 1) {
      ++boundary_edges;
    } else if (sharing > 2) {
      ++non_manifold_edges;
    } else {
      const EdgeUse& x = uses[begin];
      const EdgeUse& y = uses[begin + 1];
      const bool same = x.forward == y.forward;
      neighbours[x.triangle].push_back({y.triangle, same});
      neighbours[y.triangle].push_back({x.triangle, same});
    }
    begin = end;
  }
  if (boundary_edges > 0) {
    diagnosis.problems.push_back(
        "not closed: " + count_text(boundary_edges, "boundary edge", "boundary edges") +
        " used by only one triangle");
  }
  if (non_manifold_edges > 0) {
    diagnosis.problems.push_back("non-manifold: " + count_text(non_manifold_edges, "edge is", "edges are") +
                                 " shared by more than two triangles");
  }

  // 4. Consistent winding per shell by flood fill across manifold edges.
  constexpr std::uint32_t unvisited = 0xffffffffU;
  std::vector<std::uint32_t> shell_of(triangle_count, unvisited);
  std::vector<bool> flip(triangle_count, false);
  std::vector<std::uint32_t> queue;
  queue.reserve(triangle_count);
  std::uint32_t shell_count = 0;
  for (std::size_t seed = 0; seed < triangle_count; ++seed) {
    if (shell_of[seed] != unvisited) continue;
    shell_of[seed] = shell_count;
    queue.assign(1, static_cast<std::uint32_t>(seed));
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::uint32_t current = queue[head];
      for (const Neighbour& n : neighbours[current]) {
        if (shell_of[n.triangle] != unvisited) continue;
        shell_of[n.triangle] = shell_count;
        flip[n.triangle] = flip[current] != n.same_direction;
        queue.push_back(n.triangle);
      }
    }
    ++shell_count;
  }
  std::size_t conflicting_edges = 0;
  for (std::size_t i = 0; i < triangle_count; ++i) {
    for (const Neighbour& n : neighbours[i]) {
      if (n.triangle > i && (flip[i] != flip[n.triangle]) != n.same_direction) ++conflicting_edges;
    }
  }
  if (conflicting_edges > 0) {
    diagnosis.problems.push_back("non-orientable: the winding cannot be made consistent (" +
                                 count_text(conflicting_edges, "edge disagrees", "edges disagree") +
                                 " after re-orientation)");
  }

  // 5. Outward orientation per shell: a shell inside an odd number of others bounds a cavity and must
  // enclose negative volume; all others positive. Nesting from the winding number of each other shell at
  // a point of this shell (sum of solid angles / 4 pi).
  const Vec3 origin = bounding_box_center(mesh);
  const auto corners = [&mesh, &flip](std::size_t i) {
    const Triangle& t = mesh.triangles[i];
    return flip[i] ? Triangle{t[0], t[2], t[1]} : t;
  };
  std::vector<double> shell_six_volume(shell_count, 0.0);
  std::vector<Aabb> shell_box(shell_count);
  std::vector<bool> shell_box_set(shell_count, false);
  std::vector<std::uint32_t> shell_first_triangle(shell_count, 0);
  for (std::size_t i = 0; i < triangle_count; ++i) {
    const Triangle t = corners(i);
    const std::uint32_t s = shell_of[i];
    const Vec3 a = mesh.vertices_m[t[0]] - origin;
    const Vec3 b = mesh.vertices_m[t[1]] - origin;
    const Vec3 c = mesh.vertices_m[t[2]] - origin;
    shell_six_volume[s] += a.dot(b.cross(c));
    for (const std::uint32_t v : t) {
      const Vec3& p = mesh.vertices_m[v];
      if (!shell_box_set[s]) {
        shell_box[s] = Aabb{p, p};
        shell_box_set[s] = true;
        shell_first_triangle[s] = static_cast<std::uint32_t>(i);
      }
      shell_box[s].min_m = shell_box[s].min_m.cwiseMin(p);
      shell_box[s].max_m = shell_box[s].max_m.cwiseMax(p);
    }
  }
  std::vector<bool> reverse_shell(shell_count, false);
  for (std::uint32_t s = 0; s < shell_count; ++s) {
    if (shell_six_volume[s] == 0.0) continue;
    int depth = 0;
    if (shell_count > 1) {
      const Triangle probe_triangle = mesh.triangles[shell_first_triangle[s]];
      const Vec3 probe = (mesh.vertices_m[probe_triangle[0]] + mesh.vertices_m[probe_triangle[1]] +
                          mesh.vertices_m[probe_triangle[2]]) /
                         3.0;
      std::vector<double> winding(shell_count, 0.0);
      for (std::size_t i = 0; i < triangle_count; ++i) {
        const std::uint32_t other = shell_of[i];
        if (other == s || shell_six_volume[other] == 0.0) continue;
        const Aabb& box = shell_box[other];
        if ((probe.array() < box.min_m.array()).any() || (probe.array() > box.max_m.array()).any()) continue;
        const Triangle t = corners(i);
        winding[other] += solid_angle(mesh.vertices_m[t[0]] - probe, mesh.vertices_m[t[1]] - probe,
                                      mesh.vertices_m[t[2]] - probe);
      }
      for (std::uint32_t other = 0; other < shell_count; ++other) {
        // Winding number of that shell made outward (its signed volume positive).
        const double outward_winding =
            (shell_six_volume[other] > 0.0 ? winding[other] : -winding[other]) / (4.0 * std::numbers::pi);
        if (outward_winding > 0.5) ++depth;
      }
    }
    const bool want_positive = depth % 2 == 0;
    reverse_shell[s] = (shell_six_volume[s] > 0.0) != want_positive;
  }
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < triangle_count; ++i) {
    if (flip[i] != reverse_shell[shell_of[i]]) {
      std::swap(mesh.triangles[i][1], mesh.triangles[i][2]);
      ++flipped;
    }
  }
  if (flipped == triangle_count) {
    diagnosis.repairs.push_back("reversed the winding of all " + std::to_string(triangle_count) +
                                " triangles: the mesh was inside out (negative enclosed volume)");
  } else if (flipped > 0) {
    diagnosis.repairs.push_back("re-oriented " + std::to_string(flipped) + " of " +
                                std::to_string(triangle_count) +
                                " triangles to a consistent outward winding");
  }

  if (boundary_edges == 0 && non_manifold_edges == 0 && conflicting_edges == 0) {
    const double volume = compute_mass_properties(mesh).volume_m3;
    if (!(volume > 0.0)) {
      diagnosis.problems.push_back("encloses no volume (" + short_number(volume) + " m^3)");
    }
  }
  return diagnosis;
}

}  // namespace breakup::engine
