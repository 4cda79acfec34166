#include "engine/shadow.hpp"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace breakup::engine {

namespace {

constexpr double origin_lift_relative = 1e-5;       // [-] of the body scale; see the header
constexpr double convex_tolerance_relative = 1e-6;  // [-] of the largest extent; see the header
constexpr double bounds_margin_relative = 1e-5;     // [-] of the body scales; see the header
constexpr std::size_t max_bounds_candidates = 64;   // more bodies within reach: trace without the bounds test
constexpr float tiny_direction = 1e-18f;            // Embree's smallest reciprocal input; see the header
// Self-hit proofs (see the header).
constexpr double proof_floor_rad = 1e-5;     // smallest angular margin from the cone's faces worth a proof
constexpr double proof_float_ulps = 32.0;    // float ulps of the body scale a proof's margin must exceed
constexpr double proof_storage_sine = 4e-7;  // storing a face's unit normal as float: below 2^-24 sqrt(3)
constexpr double proof_retry_chord2 = 1e-6;  // after a failed proof: retry once the ray turned 1e-3 rad
constexpr double proof_shift_factor = 1.01;  // asin(y) <= 1.01 y for y <= 1/6

/// Embree geometry mask of body k's instance: one of 32 bits (see the header).
unsigned int mask_bit(std::size_t body) {
  return 1u << (body % 32);
}

/// rtcOccluded16's context with, per lane (the ray's id), the instance and triangle of the hit that blocked
/// it: record_blocker, each body's occlusion filter, writes them and accepts every hit, so the answers are
/// Embree's without a filter.
struct OcclusionContext {
  RTCIntersectContext embree{};  // first: Embree hands the filter a pointer to it
  std::array<unsigned int, 16> instance{};
  std::array<unsigned int, 16> triangle{};
};

void record_blocker(const RTCFilterFunctionNArguments* args) {
  auto* context = reinterpret_cast<OcclusionContext*>(args->context);
  for (unsigned int k = 0; k < args->N; ++k) {
    if (args->valid[k] == 0) continue;
    const unsigned int lane = RTCRayN_id(args->ray, args->N, k);
    if (lane >= context->instance.size()) continue;
    context->instance[lane] = RTCHitN_instID(args->hit, args->N, k, 0);
    context->triangle[lane] = RTCHitN_primID(args->hit, args->N, k);
  }
}

struct Body {
  RTCScene scene = nullptr;
  RTCGeometry instance = nullptr;
  Mat3 R_OB = Mat3::Identity();
  Vec3 r_BO_O_m = Vec3::Zero();
  double radius_m = 0.0;                  // largest vertex distance from the body origin
  Vec3 bounds_center_B_m = Vec3::Zero();  // bounding sphere of the vertices, body axes
  double bounds_radius_m = 0.0;
  bool convex = false;
  // Not convex only: the mesh's own panels (compute_panels) and, per panel, 1 if no vertex of the mesh lies
  // more than the convexity tolerance in front of its plane (see the header).
  PanelSet own_panels_B;
  std::vector<std::uint8_t> clear_of_self;
  // Not convex only: the mesh (double, body axes) the self-hit proofs are made on, and its edge adjacency.
  TriangleMesh mesh_B;
  std::vector<std::array<std::uint32_t, 3>> neighbours;  // edge_neighbours(mesh_B)
  bool enabled = true;                                   // as last requested
  bool enabled_committed = true;                         // as the committed top-level scene has it
  bool pose_dirty = true;
};

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

/// The largest bounding-box extent of the mesh's vertices times the convexity tolerance.
double convex_tolerance_m(const TriangleMesh& mesh) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const auto& t : mesh.triangles) {
    for (const std::uint32_t v : t) {
      if (v >= mesh.vertices_m.size() || !mesh.vertices_m[v].allFinite()) continue;
      lo = lo.cwiseMin(mesh.vertices_m[v]);
      hi = hi.cwiseMax(mesh.vertices_m[v]);
    }
  }
  return lo.x() <= hi.x() ? convex_tolerance_relative * (hi - lo).maxCoeff() : 0.0;
}

/// One closed, consistently wound, edge-connected shell with every edge convex (see the header).
bool is_convex_shell(const TriangleMesh& mesh) {
  const std::size_t n = mesh.triangles.size();
  if (n < 4) return false;
  const std::size_t vertex_count = mesh.vertices_m.size();
  for (const auto& t : mesh.triangles) {
    for (const std::uint32_t v : t) {
      if (v >= vertex_count || !mesh.vertices_m[v].allFinite()) return false;
    }
  }
  struct Edge {
    std::uint32_t lo, hi;  // vertex indices, lo < hi
    std::uint32_t triangle;
    std::uint8_t corner;  // the triangle's vertex opposite the edge (0, 1, 2)
    bool forward;         // the triangle runs lo -> hi
  };
  std::vector<Edge> edges;
  edges.reserve(3 * n);
  for (std::size_t t = 0; t < n; ++t) {
    const auto& tri = mesh.triangles[t];
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = tri[(k + 1) % 3];
      const std::uint32_t b = tri[(k + 2) % 3];
      if (a == b) return false;
      edges.push_back({std::min(a, b), std::max(a, b), static_cast<std::uint32_t>(t), k, a < b});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& x, const Edge& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });

  const double tolerance_m = convex_tolerance_m(mesh);
  // Signed distance of `point` in front of triangle t's plane, or 0 for a degenerate triangle.
  const auto height_above = [&mesh](std::uint32_t t, const Vec3& point) {
    const auto& tri = mesh.triangles[t];
    const Vec3& a = mesh.vertices_m[tri[0]];
    const Vec3 normal = (mesh.vertices_m[tri[1]] - a).cross(mesh.vertices_m[tri[2]] - a);
    const double length = normal.norm();
    return length > 0.0 ? (point - a).dot(normal) / length : 0.0;
  };

  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  std::size_t shells = n;
  for (std::size_t e = 0; e < edges.size(); e += 2) {
    // Closed and manifold: every edge is used by exactly two triangles, in opposite directions.
    if (e + 1 >= edges.size()) return false;
    const Edge& x = edges[e];
    const Edge& y = edges[e + 1];
    if (x.lo != y.lo || x.hi != y.hi || x.forward == y.forward) return false;
    if (e + 2 < edges.size() && edges[e + 2].lo == x.lo && edges[e + 2].hi == x.hi) return false;
    const Vec3& opposite_x = mesh.vertices_m[mesh.triangles[x.triangle][x.corner]];
    const Vec3& opposite_y = mesh.vertices_m[mesh.triangles[y.triangle][y.corner]];
    if (height_above(x.triangle, opposite_y) > tolerance_m) return false;
    if (height_above(y.triangle, opposite_x) > tolerance_m) return false;
    const std::size_t root_x = find_root(parent, x.triangle);
    const std::size_t root_y = find_root(parent, y.triangle);
    if (root_x != root_y) {
      parent[root_x] = root_y;
      --shells;
    }
  }
  return shells == 1;
}

/// Per panel, 1 if no vertex of the mesh lies more than `tolerance_m` in front of the panel's plane (then
/// no ray leaving the plane forwards can meet the mesh), 0 otherwise or for a zero normal. The vertices are
/// sorted into a median-split box tree; a subtree is skipped when its box lies below the threshold.
std::vector<std::uint8_t> panels_clear_of_mesh(const TriangleMesh& mesh, const PanelSet& panels,
                                               double tolerance_m) {
  struct Node {
    Vec3 center = Vec3::Zero();
    Vec3 half = Vec3::Zero();
    std::uint32_t begin = 0;  // vertex range in `order` (leaves), or first child (inner nodes: +1 second)
    std::uint32_t end = 0;
    bool leaf = true;
  };
  constexpr std::uint32_t leaf_size = 32;
  std::vector<std::uint32_t> order;
  order.reserve(mesh.vertices_m.size());
  for (std::uint32_t v = 0; v < mesh.vertices_m.size(); ++v) {
    if (mesh.vertices_m[v].allFinite()) order.push_back(v);
  }
  std::vector<Node> nodes;
  nodes.reserve(2 * (order.size() / leaf_size + 1));
  const auto box_of = [&](std::uint32_t begin, std::uint32_t end) {
    Vec3 lo = mesh.vertices_m[order[begin]];
    Vec3 hi = lo;
    for (std::uint32_t k = begin + 1; k < end; ++k) {
      lo = lo.cwiseMin(mesh.vertices_m[order[k]]);
      hi = hi.cwiseMax(mesh.vertices_m[order[k]]);
    }
    Node node;
    node.center = 0.5 * (lo + hi);
    node.half = 0.5 * (hi - lo);
    node.begin = begin;
    node.end = end;
    return node;
  };
  std::vector<std::uint32_t> pending;  // nodes still to split
  if (!order.empty()) {
    nodes.push_back(box_of(0, static_cast<std::uint32_t>(order.size())));
    pending.push_back(0);
  }
  while (!pending.empty()) {
    const std::uint32_t index = pending.back();
    pending.pop_back();
    const Node node = nodes[index];
    if (node.end - node.begin <= leaf_size) continue;
    int axis = 0;
    node.half.maxCoeff(&axis);
    const std::uint32_t middle = node.begin + (node.end - node.begin) / 2;
    std::nth_element(order.begin() + node.begin, order.begin() + middle, order.begin() + node.end,
                     [&](std::uint32_t x, std::uint32_t y) {
                       return mesh.vertices_m[x][axis] < mesh.vertices_m[y][axis];
                     });
    const auto first_child = static_cast<std::uint32_t>(nodes.size());
    nodes.push_back(box_of(node.begin, middle));
    nodes.push_back(box_of(middle, node.end));
    nodes[index].leaf = false;
    nodes[index].begin = first_child;
    pending.push_back(first_child);
    pending.push_back(first_child + 1);
  }

  std::vector<std::uint8_t> clear(panels.normal.size(), 0);
  std::vector<std::uint32_t> stack;
  for (std::size_t i = 0; i < panels.normal.size(); ++i) {
    const Vec3& n = panels.normal[i];
    if (!(n.squaredNorm() > 0.0) || nodes.empty()) continue;
    const double threshold = n.dot(panels.centroid_m[i]) + tolerance_m;
    const Vec3 abs_n = n.cwiseAbs();
    const auto box_top = [&](const Node& node) { return n.dot(node.center) + abs_n.dot(node.half); };
    bool blocked = false;
    stack.assign(1, 0);
    while (!stack.empty() && !blocked) {
      const Node& node = nodes[stack.back()];
      stack.pop_back();
      if (box_top(node) <= threshold) continue;
      if (node.leaf) {
        for (std::uint32_t k = node.begin; k < node.end && !blocked; ++k)
          blocked = n.dot(mesh.vertices_m[order[k]]) > threshold;
        continue;
      }
      // The higher child last, so that it is searched first.
      const bool second_higher = box_top(nodes[node.begin + 1]) > box_top(nodes[node.begin]);
      stack.push_back(second_higher ? node.begin : node.begin + 1);
      stack.push_back(second_higher ? node.begin + 1 : node.begin);
    }
    clear[i] = blocked ? 0 : 1;
  }
  return clear;
}

/// Per triangle and edge k (corners k, k+1), the triangle across that edge, or no_neighbour when the edge is
/// a boundary or is shared by more than two triangles.
constexpr std::uint32_t no_neighbour = std::numeric_limits<std::uint32_t>::max();

std::vector<std::array<std::uint32_t, 3>> edge_neighbours(const TriangleMesh& mesh) {
  struct Edge {
    std::uint32_t lo, hi, triangle;
    std::uint8_t edge;
  };
  std::vector<Edge> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = mesh.triangles[t][k];
      const std::uint32_t b = mesh.triangles[t][(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), t, k});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return x.lo != y.lo ? x.lo < y.lo : (x.hi != y.hi ? x.hi < y.hi : x.triangle < y.triangle);
  });
  std::vector<std::array<std::uint32_t, 3>> neighbours(mesh.triangles.size(),
                                                       {no_neighbour, no_neighbour, no_neighbour});
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t end = e + 1;
    while (end < edges.size() && edges[end].lo == edges[e].lo && edges[end].hi == edges[e].hi) ++end;
    if (end - e == 2 && edges[e].triangle != edges[e + 1].triangle) {
      neighbours[edges[e].triangle][edges[e].edge] = edges[e + 1].triangle;
      neighbours[edges[e + 1].triangle][edges[e + 1].edge] = edges[e].triangle;
    }
    e = end;
  }
  return neighbours;
}

/// One face plane of a triangle's cone (see make_proof): through o, spanned by x and y (vectors from o),
/// with m = x cross y turned to the cone's side by `inward` (+1 or -1).
struct ConeFace {
  Vec3 m = Vec3::Zero();
  double inverse_length = 0.0;  // 1 / |m|; 0 for a degenerate face
  double rounding = 0.0;        // bound on the rounding of the sine to this face (see make_proof)
};

ConeFace cone_face(const Vec3& x, double x2, const Vec3& y, double y2, double inward) {
  constexpr double eps = std::numeric_limits<double>::epsilon();
  ConeFace face;
  face.m = inward * x.cross(y);
  const double length = face.m.norm();
  if (!(length > 0.0) || !std::isfinite(length)) return face;
  face.inverse_length = 1.0 / length;
  face.rounding = 8.0 * eps * ((x2 + y2) * face.inverse_length + 1.0);
  return face;
}

/// The sine of the angle from `u` (unit) to the face plane, positive on the cone's side, less its rounding;
/// -1 for a degenerate face.
double face_sine(const ConeFace& face, const Vec3& u) {
  return face.inverse_length > 0.0 ? face.m.dot(u) * face.inverse_length - face.rounding : -1.0;
}

/// A lower bound on the distance from o to the plane of a triangle whose corners are o + a_k, from its
/// orientation a_0 . (a_1 x a_2) and its normal, the sum of its three face normals (a_k x a_(k+1)), both
/// as computed, and A^2, the largest |a_k|^2 (see make_proof).
double plane_distance_lower(double orientation, const Vec3& normal, double largest2) {
  constexpr double eps = std::numeric_limits<double>::epsilon();
  const double largest = std::sqrt(largest2) * (1.0 + 2.0 * eps);
  const double numerator = std::abs(orientation) - 16.0 * eps * largest2 * largest;
  const double denominator = normal.norm() * (1.0 + 4.0 * eps) + 24.0 * eps * largest2;
  return numerator > 0.0 && denominator > 0.0 ? numerator / denominator * (1.0 - 4.0 * eps) : 0.0;
}

/// The proof that the ray from `o` along `u` (unit) meets `triangle` of `mesh` ahead (kind cone), or none
/// (kind failed, with `exit_face`, if given, set to the face u's ray passes, or 3). The rays from o that meet
/// the triangle are those whose direction is a non-negative combination of a_k = v_k - o: a cone bounded by
/// the three face planes through o and two corners. u lies inside it when its sine to every face plane, on
/// the inner side, is positive; the proof requires more than its rounding bound plus the margin a direction
/// Embree rounds to float needs, max(proof_floor_rad, 32 float ulps of the body scale `scale_m` over the
/// distance to the triangle's plane), so that Embree's ray is blocked too.
///
/// Rounding (eps = 2^-52, A = the largest |a_k|): a_k is one subtraction per component; a face normal's
/// error from a_k and from the cross product is below 4 eps |x| |y|, so a sine's is below
/// 8 eps ((|x|^2 + |y|^2) / |m| + 1) with the dot product, norm and division; the orientation's below
/// 16 eps A^3 and the triangle normal's (the three face normals summed) below 24 eps A^2.
SelfHitProof make_proof(const TriangleMesh& mesh, std::uint32_t triangle, const Vec3& o, const Vec3& u,
                        double scale_m, std::size_t* exit_face = nullptr) {
  constexpr double eps = std::numeric_limits<double>::epsilon();
  SelfHitProof proof;
  proof.kind = SelfHitProof::Kind::failed;
  proof.origin_B = u;  // a failed attempt keeps its direction
  proof.triangle = triangle;
  if (exit_face != nullptr) *exit_face = 3;
  if (triangle >= mesh.triangles.size()) return proof;
  const auto& corners = mesh.triangles[triangle];
  std::array<Vec3, 3> a;
  std::array<double, 3> a2{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (corners[k] >= mesh.vertices_m.size()) return proof;
    a[k] = mesh.vertices_m[corners[k]] - o;
    a2[k] = a[k].squaredNorm();
  }
  const double largest2 = std::max({a2[0], a2[1], a2[2]});
  const double orientation = a[0].cross(a[1]).dot(a[2]);
  if (!(std::abs(orientation) > 16.0 * eps * largest2 * std::sqrt(largest2) * (1.0 + 2.0 * eps)))
    return proof;
  const double inward = orientation > 0.0 ? 1.0 : -1.0;
  std::array<ConeFace, 3> faces;
  std::array<double, 3> sine{};
  for (std::size_t k = 0; k < 3; ++k) {
    faces[k] = cone_face(a[k], a2[k], a[(k + 1) % 3], a2[(k + 1) % 3], inward);
    sine[k] = face_sine(faces[k], u);
  }
  const double plane_distance_m =
      plane_distance_lower(orientation, inward * (faces[0].m + faces[1].m + faces[2].m), largest2);
  const double needed =
      plane_distance_m > 0.0
          ? std::max(proof_floor_rad, proof_float_ulps * 0x1p-24 * scale_m / plane_distance_m)
          : std::numeric_limits<double>::infinity();
  const std::size_t weakest =
      static_cast<std::size_t>(std::min_element(sine.begin(), sine.end()) - sine.begin());
  if (!(sine[weakest] > needed)) {
    if (exit_face != nullptr) *exit_face = weakest;
    return proof;
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const Vec3 unit = faces[k].m * faces[k].inverse_length;
    const double margin = (faces[k].rounding + needed + proof_storage_sine) * (1.0 + 1e-6);
    proof.face[k] = {static_cast<float>(unit.x()), static_cast<float>(unit.y()), static_cast<float>(unit.z()),
                     static_cast<float>(margin)};
  }
  proof.origin_B = o;
  proof.plane_distance_m = static_cast<float>(plane_distance_m * (1.0 - 1e-6));
  proof.kind = SelfHitProof::Kind::cone;
  return proof;
}

}  // namespace

// An origin moved by D since the proof: the points o' + s u at s >= d - 2D (d the plane distance, D <= d / 8)
/// are seen from o within asin(D / (d - 2D)) <= 1.01 D / (d - 2D) of u, and the first of them lies before the
/// plane; so if that angle is below every face's margin, the ray from o' crosses the plane inside the cone.
bool SelfHitProof::blocks(const Vec3& ray_origin_B, const Vec3& direction_B,
                          std::size_t* weakest_face) const {
  if (kind != Kind::cone) return false;
  double shift_sine = 0.0;
  if (ray_origin_B != origin_B) {
    const double distance = plane_distance_m;
    const double shift_m = (ray_origin_B - origin_B).norm() * (1.0 + 1e-15);
    if (!(8.0 * shift_m <= distance)) return false;
    shift_sine = proof_shift_factor * shift_m / (distance - 2.0 * shift_m);
  }
  double weakest = std::numeric_limits<double>::infinity();
  std::size_t weakest_k = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& f = face[k];
    const double excess = static_cast<double>(f[0]) * direction_B.x() +
                          static_cast<double>(f[1]) * direction_B.y() +
                          static_cast<double>(f[2]) * direction_B.z() - static_cast<double>(f[3]);
    if (excess < weakest) {
      weakest = excess;
      weakest_k = k;
    }
  }
  if (weakest_face != nullptr) *weakest_face = weakest_k;
  return weakest > shift_sine;
}

namespace {

/// Whether a ray that `proof` did not prove blocked is worth a new proof once Embree finds it blocked: unless
/// the last attempt failed at a direction within proof_retry_chord2 of this one.
bool worth_a_proof(const SelfHitProof& proof, const Vec3& direction_B) {
  return proof.kind != SelfHitProof::Kind::failed ||
         (direction_B - proof.origin_B).squaredNorm() > proof_retry_chord2;
}

/// The RTCError enumerator's name (embree3/rtcore_device.h).
std::string_view error_name(int code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN:
      return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION:
      return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED:
      return "RTC_ERROR_CANCELLED";
    default:
      return "unknown RTCError";
  }
}

/// Restores the caller's MXCSR on scope exit; sets flush-to-zero and denormals-are-zero for Embree.
class FlushDenormalsScope {
 public:
  FlushDenormalsScope() : saved_(_mm_getcsr()) {
    _mm_setcsr(saved_ | _MM_FLUSH_ZERO_ON | _MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormalsScope() { _mm_setcsr(saved_); }
  FlushDenormalsScope(const FlushDenormalsScope&) = delete;
  FlushDenormalsScope& operator=(const FlushDenormalsScope&) = delete;

 private:
  unsigned int saved_;
};

}  // namespace

struct ShadowScene::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<Body> bodies;
  bool needs_commit = true;
  std::string error;
  std::vector<std::uint32_t>* ray_log = nullptr;  // log_rays_for_test
  std::size_t proved_rays = 0;                    // rays answered by a proof, over the scene's life
  std::vector<std::pair<std::uint32_t, std::uint8_t>> proof_queue;  // (panel, 0 windward / 1 leeward)
  std::vector<std::array<unsigned int, 2>> blockers;                // per panel: (instance, triangle)

  static void on_error(void* user, RTCError code, const char* message) {
    static_cast<Impl*>(user)->record(static_cast<int>(code), message ? message : "");
  }

  void record(int code, std::string_view message) {
    if (!error.empty()) return;
    error = "Embree error " + std::to_string(code) + " (" + std::string(error_name(code)) +
            "): " + std::string(message);
  }

  [[nodiscard]] bool usable() const { return device != nullptr && top != nullptr; }

  ~Impl() {
    for (Body& body : bodies) {
      if (body.instance) rtcReleaseGeometry(body.instance);
      if (body.scene) rtcReleaseScene(body.scene);
    }
    if (top) rtcReleaseScene(top);
    if (device) rtcReleaseDevice(device);
  }
};

ShadowScene::ShadowScene(const char* device_config) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.device = rtcNewDevice(device_config);
  if (!s.device) {
    const int code = static_cast<int>(rtcGetDeviceError(nullptr));
    s.error = "rtcNewDevice(\"" + std::string(device_config ? device_config : "") +
              "\") failed: Embree error " + std::to_string(code) + " (" + std::string(error_name(code)) + ")";
    return;
  }
  rtcSetDeviceErrorFunction(s.device, &Impl::on_error, &s);
  s.top = rtcNewScene(s.device);
  if (!s.top) return;
  rtcSetSceneFlags(s.top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(s.top, RTC_BUILD_QUALITY_LOW);
}

ShadowScene::~ShadowScene() = default;
ShadowScene::ShadowScene(ShadowScene&&) noexcept = default;
ShadowScene& ShadowScene::operator=(ShadowScene&&) noexcept = default;

int ShadowScene::add_body(const TriangleMesh& mesh_B) {
  Impl& s = *impl_;
  Body body;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const Vec3& v : mesh_B.vertices_m) {
    if (!v.allFinite()) continue;
    body.radius_m = std::max(body.radius_m, v.norm());
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  if (lo.x() <= hi.x()) {
    body.bounds_center_B_m = 0.5 * (lo + hi);
    for (const Vec3& v : mesh_B.vertices_m) {
      if (v.allFinite())
        body.bounds_radius_m = std::max(body.bounds_radius_m, (v - body.bounds_center_B_m).norm());
    }
  }
  body.convex = is_convex_shell(mesh_B);
  if (!body.convex) {
    body.own_panels_B = compute_panels(mesh_B);
    body.clear_of_self = panels_clear_of_mesh(mesh_B, body.own_panels_B, convex_tolerance_m(mesh_B));
    body.mesh_B = mesh_B;
    body.neighbours = edge_neighbours(mesh_B);
  }
  const int index = static_cast<int>(s.bodies.size());
  if (!s.usable()) {
    s.bodies.push_back(body);
    return index;
  }
  body.scene = rtcNewScene(s.device);
  rtcSetSceneBuildQuality(body.scene, RTC_BUILD_QUALITY_HIGH);
  if (!mesh_B.triangles.empty()) {
    RTCGeometry triangles = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices =
        static_cast<float*>(rtcSetNewGeometryBuffer(triangles, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                    3 * sizeof(float), mesh_B.vertices_m.size()));
    auto* indices = static_cast<unsigned int*>(
        rtcSetNewGeometryBuffer(triangles, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned int), mesh_B.triangles.size()));
    if (vertices && indices) {
      for (std::size_t i = 0; i < mesh_B.vertices_m.size(); ++i) {
        for (int k = 0; k < 3; ++k) vertices[3 * i + k] = static_cast<float>(mesh_B.vertices_m[i][k]);
      }
      for (std::size_t t = 0; t < mesh_B.triangles.size(); ++t) {
        for (int k = 0; k < 3; ++k) indices[3 * t + k] = mesh_B.triangles[t][k];
      }
    }
    rtcSetGeometryOccludedFilterFunction(triangles, &record_blocker);
    rtcCommitGeometry(triangles);
    rtcAttachGeometry(body.scene, triangles);
    rtcReleaseGeometry(triangles);  // the scene holds it
  }
  rtcCommitScene(body.scene);

  body.instance = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(body.instance, body.scene);
  rtcSetGeometryTimeStepCount(body.instance, 1);
  rtcSetGeometryMask(body.instance, mask_bit(static_cast<std::size_t>(index)));
  const unsigned int geometry_id = rtcAttachGeometry(s.top, body.instance);
  assert(geometry_id == static_cast<unsigned int>(index));
  (void)geometry_id;
  s.bodies.push_back(body);
  s.needs_commit = true;
  return index;
}

void ShadowScene::set_pose(int body, const Mat3& R_OB, const Vec3& r_BO_O_m) {
  Impl& s = *impl_;
  assert(body >= 0 && body < body_count());
  Body& b = s.bodies[static_cast<std::size_t>(body)];
  b.R_OB = R_OB;
  b.r_BO_O_m = r_BO_O_m;
  b.pose_dirty = true;
  s.needs_commit = true;
}

void ShadowScene::set_enabled(int body, bool enabled) {
  Impl& s = *impl_;
  assert(body >= 0 && body < body_count());
  Body& b = s.bodies[static_cast<std::size_t>(body)];
  b.enabled = enabled;
  if (b.instance) {
    if (enabled) {
      rtcEnableGeometry(b.instance);
    } else {
      rtcDisableGeometry(b.instance);
    }
  }
  s.needs_commit = true;
}

void ShadowScene::commit() {
  Impl& s = *impl_;
  if (!s.usable()) return;
  for (Body& b : s.bodies) {
    b.enabled_committed = b.enabled;
    if (!b.pose_dirty || !b.instance) continue;
    std::array<float, 12> column_major{};  // 3x4: columns R e_x, R e_y, R e_z, translation
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r)
        column_major[static_cast<std::size_t>(3 * c + r)] = static_cast<float>(b.R_OB(r, c));
    }
    for (int r = 0; r < 3; ++r)
      column_major[static_cast<std::size_t>(9 + r)] = static_cast<float>(b.r_BO_O_m[r]);
    rtcSetGeometryTransform(b.instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, column_major.data());
    rtcCommitGeometry(b.instance);
    b.pose_dirty = false;
  }
  rtcCommitScene(s.top);
  s.needs_commit = false;
}

namespace {

/// A body's bounding sphere in O and its instance's mask bit.
struct Sphere {
  Vec3 center_O_m = Vec3::Zero();
  double radius_m = 0.0;
  unsigned int mask = 0;
};

/// Whether the half-line origin + t direction (t >= 0) comes within `radius_m` of `center`.
bool half_line_within(const Vec3& center, double radius_m, const Vec3& origin, const Vec3& direction) {
  const Vec3 w = center - origin;
  const double along = w.dot(direction);
  const double distance2 =
      along > 0.0 ? w.squaredNorm() - along * along / direction.squaredNorm() : w.squaredNorm();
  return distance2 <= radius_m * radius_m;
}

/// A direction component as Embree gets it: magnitudes below Embree's reciprocal clamp become +0 (see the
/// header).
float embree_direction(double component) {
  const float f = static_cast<float>(component);
  return std::abs(f) < tiny_direction ? 0.0f : f;
}

/// Collects occlusion rays and traces them 16 at a time with rtcOccluded16; flush() traces the rest.
/// flags[panel] = 1 for each blocked ray; `blockers`, if not empty, receives per blocked panel the
/// (instance, triangle) that blocked it.
class OcclusionPacket {
 public:
  static constexpr std::size_t width = 16;

  /// `log`, if given, receives every packet as Embree gets it (ShadowScene::log_rays_for_test).
  OcclusionPacket(RTCScene scene, std::span<std::uint8_t> flags, std::vector<std::uint32_t>* log = nullptr,
                  std::span<std::array<unsigned int, 2>> blockers = {})
      : scene_(scene), flags_(flags), log_(log), blockers_(blockers) {
    rtcInitIntersectContext(&context_.embree);
  }

  void add(std::size_t panel, const Vec3& origin_O, const Vec3& direction_O, unsigned int mask) {
    add(panel, origin_O,
        std::array<float, 3>{embree_direction(direction_O.x()), embree_direction(direction_O.y()),
                             embree_direction(direction_O.z())},
        mask);
  }

  /// The same with the direction already as Embree gets it (embree_direction of each component).
  void add(std::size_t panel, const Vec3& origin_O, const std::array<float, 3>& direction,
           unsigned int mask) {
    rays_.org_x[count_] = static_cast<float>(origin_O.x());
    rays_.org_y[count_] = static_cast<float>(origin_O.y());
    rays_.org_z[count_] = static_cast<float>(origin_O.z());
    rays_.tnear[count_] = 0.0f;
    rays_.dir_x[count_] = direction[0];
    rays_.dir_y[count_] = direction[1];
    rays_.dir_z[count_] = direction[2];
    rays_.time[count_] = 0.0f;
    rays_.tfar[count_] = std::numeric_limits<float>::infinity();
    rays_.mask[count_] = mask;
    rays_.id[count_] = static_cast<unsigned int>(count_);
    rays_.flags[count_] = 0;
    panel_[count_] = panel;
    if (++count_ == width) flush();
  }

  void flush() {
    if (count_ == 0) return;
    for (std::size_t k = 0; k < width; ++k) valid_[k] = k < count_ ? -1 : 0;
    if (log_ != nullptr) {
      log_->push_back(static_cast<std::uint32_t>(count_));
      for (std::size_t k = 0; k < count_; ++k) {
        for (const float f : {rays_.org_x[k], rays_.org_y[k], rays_.org_z[k], rays_.tnear[k], rays_.dir_x[k],
                              rays_.dir_y[k], rays_.dir_z[k], rays_.time[k], rays_.tfar[k]})
          log_->push_back(std::bit_cast<std::uint32_t>(f));
        log_->insert(log_->end(),
                     {rays_.mask[k], rays_.id[k], rays_.flags[k], static_cast<std::uint32_t>(panel_[k])});
      }
    }
    context_.instance.fill(RTC_INVALID_GEOMETRY_ID);
    rtcOccluded16(valid_.data(), scene_, &context_.embree, &rays_);
    for (std::size_t k = 0; k < count_; ++k) {
      if (!(rays_.tfar[k] < 0.0f)) continue;
      flags_[panel_[k]] = 1;
      if (!blockers_.empty()) blockers_[panel_[k]] = {context_.instance[k], context_.triangle[k]};
    }
    count_ = 0;
  }

 private:
  RTCScene scene_;
  std::span<std::uint8_t> flags_;
  std::vector<std::uint32_t>* log_;
  std::span<std::array<unsigned int, 2>> blockers_;
  OcclusionContext context_{};
  RTCRay16 rays_{};
  alignas(64) std::array<int, width> valid_{};
  std::array<std::size_t, width> panel_{};
  std::size_t count_ = 0;
};

/// What both per-ray loops of one query share: the flow in body axes and in O, the ray lift, the bodies
/// within reach of the windward and of the leeward rays, and the instance masks (see the header). No value:
/// the query casts no ray.
struct RayPlan {
  Vec3 flow_hat_B = Vec3::Zero();
  Vec3 upstream_O = Vec3::Zero();
  double lift_m = 0.0;
  bool leeward_rays = false;
  std::array<Sphere, max_bounds_candidates> windward_reach{};
  std::array<Sphere, max_bounds_candidates> leeward_reach{};
  std::size_t windward_count = 0;
  std::size_t leeward_count = 0;
  bool others_bounded = true;  // false: too many bodies within reach, trace every ray
  bool self_clear_all = false;
  bool own_panels = false;
  unsigned int windward_mask = ~0u;
  unsigned int leeward_mask = ~0u;

  [[nodiscard]] std::span<const Sphere> windward_span() const {
    return {windward_reach.data(), windward_count};
  }
  [[nodiscard]] std::span<const Sphere> leeward_span() const { return {leeward_reach.data(), leeward_count}; }
};

/// Also clears `flags` and `traced_rays` first, as a query's result starts.
std::optional<RayPlan> plan_rays(bool scene_usable, [[maybe_unused]] bool needs_commit,
                                 const std::vector<Body>& bodies, int body, const PanelSet& panels_B,
                                 const Vec3& flow_dir_B, std::span<std::uint8_t> flags, ShadowRays rays_for,
                                 std::size_t* traced_rays) {
  assert(flags.size() == panels_B.normal.size());
  std::fill(flags.begin(), flags.end(), std::uint8_t{0});
  if (traced_rays != nullptr) *traced_rays = 0;
  if (!scene_usable) return std::nullopt;
  assert(!needs_commit && "ShadowScene::commit() after changes");
  const Body& b = bodies[static_cast<std::size_t>(body)];
  bool others_enabled = false;
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    if (k != static_cast<std::size_t>(body) && bodies[k].enabled_committed) others_enabled = true;
  }
  if (!others_enabled && (b.convex || !b.enabled_committed)) return std::nullopt;

  RayPlan plan;
  const double flow_norm = flow_dir_B.norm();
  if (!(flow_norm > 0.0) || !std::isfinite(flow_norm)) return std::nullopt;
  plan.flow_hat_B = flow_dir_B / flow_norm;
  plan.upstream_O = -(b.R_OB * plan.flow_hat_B);
  if (!plan.upstream_O.allFinite()) return std::nullopt;
  const double source_scale_m = b.radius_m + b.r_BO_O_m.norm();
  plan.lift_m = origin_lift_relative * source_scale_m;
  plan.leeward_rays = rays_for == ShadowRays::all_panels;

  // Bounds test (see the header): the other bodies some windward or leeward ray of this body can reach.
  {
    const Vec3 source_center_O = b.R_OB * b.bounds_center_B_m + b.r_BO_O_m;
    const double source_radius_m = b.bounds_radius_m + plan.lift_m + bounds_margin_relative * source_scale_m;
    for (std::size_t k = 0; k < bodies.size() && plan.others_bounded; ++k) {
      const Body& other = bodies[k];
      if (k == static_cast<std::size_t>(body) || !other.enabled_committed) continue;
      const double scale_m = other.radius_m + other.r_BO_O_m.norm();
      const Sphere sphere{other.R_OB * other.bounds_center_B_m + other.r_BO_O_m,
                          other.bounds_radius_m + bounds_margin_relative * (scale_m + source_scale_m),
                          mask_bit(k)};
      const double reach_m = sphere.radius_m + source_radius_m;
      if (half_line_within(sphere.center_O_m, reach_m, source_center_O, plan.upstream_O)) {
        plan.others_bounded = plan.windward_count < max_bounds_candidates;
        if (plan.others_bounded) plan.windward_reach[plan.windward_count++] = sphere;
      }
      // Leeward rays run along normals with n . flow >= 0: they stay downstream of the source sphere's
      // upstream side.
      if (plan.leeward_rays && (sphere.center_O_m - source_center_O).dot(plan.upstream_O) <= reach_m) {
        plan.others_bounded = plan.others_bounded && plan.leeward_count < max_bounds_candidates;
        if (plan.others_bounded) plan.leeward_reach[plan.leeward_count++] = sphere;
      }
    }
  }

  // Which rays cannot meet the queried body itself (see the header): all of them when it is convex or
  // disabled; otherwise those of its own panels that no vertex lies in front of.
  plan.self_clear_all = b.convex || !b.enabled_committed;
  plan.own_panels = !plan.self_clear_all && panels_B.normal.size() == b.clear_of_self.size();

  // A ray clear of the queried body skips its instance (mask without its bit) unless a body within reach
  // shares that bit.
  const unsigned int own_bit = mask_bit(static_cast<std::size_t>(body));
  const auto mask_for = [&](std::span<const Sphere> reach) {
    const bool shared =
        std::any_of(reach.begin(), reach.end(), [&](const Sphere& sphere) { return sphere.mask == own_bit; });
    return plan.others_bounded && !shared ? ~own_bit : ~0u;
  };
  plan.windward_mask = mask_for(plan.windward_span());
  plan.leeward_mask = mask_for(plan.leeward_span());
  return plan;
}

}  // namespace

std::size_t ShadowScene::compute_shadowed(int body, const PanelSet& panels_B, const Vec3& flow_dir_B,
                                          std::span<std::uint8_t> flags, ShadowRays rays_for,
                                          std::size_t* traced_rays, SelfHitProofs* proofs) {
  assert(body >= 0 && body < body_count());
  Impl& s = *impl_;
  const std::optional<RayPlan> planned = plan_rays(s.usable() && !s.bodies.empty(), s.needs_commit, s.bodies,
                                                   body, panels_B, flow_dir_B, flags, rays_for, traced_rays);
  if (!planned) return 0;
  const RayPlan& plan = *planned;
  Body& b = s.bodies[static_cast<std::size_t>(body)];
  const std::size_t n = panels_B.normal.size();
  // Self-hit proofs: rays of the body's own panels that the body itself may block (see the header).
  const bool proofs_apply = proofs != nullptr && plan.own_panels;
  if (proofs_apply) {
    for (std::vector<SelfHitProof>& kind : *proofs) {
      if (kind.size() != n) kind.assign(n, SelfHitProof{});
    }
  }
  s.proof_queue.clear();
  const Vec3 upstream_B = -plan.flow_hat_B;

  // The per-ray loop: without proofs, the same rays as compute_shadowed_reference, in the same order and the
  // same packets, so Embree sees bit-identical input (with proofs, the proved rays are left out). The
  // products R_OB (c + lift n) + r and R_OB n are written out in the order Eigen evaluates them (((R_i0 x0 +
  // R_i1 x1) + R_i2 x2) + r_i, no contraction: -ffp-contract=off) because the compiler did not inline
  // Eigen's, and the windward direction is converted to float once.
  const double r00 = b.R_OB(0, 0), r01 = b.R_OB(0, 1), r02 = b.R_OB(0, 2);
  const double r10 = b.R_OB(1, 0), r11 = b.R_OB(1, 1), r12 = b.R_OB(1, 2);
  const double r20 = b.R_OB(2, 0), r21 = b.R_OB(2, 1), r22 = b.R_OB(2, 2);
  const double tx = b.r_BO_O_m.x(), ty = b.r_BO_O_m.y(), tz = b.r_BO_O_m.z();
  const std::array<float, 3> upstream_f{embree_direction(plan.upstream_O.x()),
                                        embree_direction(plan.upstream_O.y()),
                                        embree_direction(plan.upstream_O.z())};
  const double upstream_norm2 = plan.upstream_O.squaredNorm();
  const bool bounds_apply = plan.others_bounded;
  const bool pose_finite = b.R_OB.allFinite() && b.r_BO_O_m.allFinite();
  const double scale_m = plan.lift_m / origin_lift_relative;  // the body's scale in O (see plan_rays)
  const std::uint8_t* const clear_flags = plan.own_panels ? b.clear_of_self.data() : nullptr;
  const auto reaches = [](std::span<const Sphere> spheres, const Vec3& origin, const Vec3& direction,
                          double direction_norm2) {
    for (const Sphere& sphere : spheres) {
      const Vec3 w = sphere.center_O_m - origin;
      const double along = w.dot(direction);
      const double distance2 =
          along > 0.0 ? w.squaredNorm() - along * along / direction_norm2 : w.squaredNorm();
      if (distance2 <= sphere.radius_m * sphere.radius_m) return true;
    }
    return false;
  };

  FlushDenormalsScope denormals;
  if (proofs_apply && s.blockers.size() < n) s.blockers.resize(n);
  OcclusionPacket packet(s.top, flags, s.ray_log,
                         proofs_apply ? std::span<std::array<unsigned int, 2>>(s.blockers.data(), n)
                                      : std::span<std::array<unsigned int, 2>>{});
  std::size_t cast = 0;
  std::size_t traced = 0;
  std::size_t proved = 0;
  const Vec3* const normals = panels_B.normal.data();
  const Vec3* const centroids = panels_B.centroid_m.data();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& normal_B = normals[i];
    const bool windward = normal_B.dot(plan.flow_hat_B) < 0.0;
    if ((!windward && !plan.leeward_rays) || !(normal_B.squaredNorm() > 0.0)) continue;
    const Vec3& c = centroids[i];
    const double p0 = c.x() + plan.lift_m * normal_B.x();
    const double p1 = c.y() + plan.lift_m * normal_B.y();
    const double p2 = c.z() + plan.lift_m * normal_B.z();
    // A standing proof answers the ray in body axes: no transform to O, no Embree. (A proof holds only for
    // finite p and normal, so with a finite pose the ray would have been cast.)
    if (proofs_apply && pose_finite) {
      SelfHitProof& proof = (*proofs)[windward ? 0 : 1][i];
      const Vec3 origin_B(p0, p1, p2);
      const Vec3& direction_B = windward ? upstream_B : normal_B;
      std::size_t weakest = 3;
      bool blocked = proof.blocks(origin_B, direction_B, &weakest);
      if (!blocked && proof.kind == SelfHitProof::Kind::cone && weakest < 3) {
        // The ray left the triangle's cone (or came near its edge): the neighbour's cone past the weakest
        // face, else the same triangle's seen from the origin now.
        const std::uint32_t across = b.neighbours[proof.triangle][weakest];
        SelfHitProof moved = across != no_neighbour
                                 ? make_proof(b.mesh_B, across, origin_B, direction_B, scale_m)
                                 : SelfHitProof{};
        if (moved.kind != SelfHitProof::Kind::cone)
          moved = make_proof(b.mesh_B, proof.triangle, origin_B, direction_B, scale_m);
        blocked = moved.kind == SelfHitProof::Kind::cone;
        if (blocked) proof = moved;
      }
      if (blocked) {
        ++cast;
        flags[i] = 1;
        ++proved;
        continue;
      }
    }
    const Vec3 origin_O(((r00 * p0 + r01 * p1) + r02 * p2) + tx, ((r10 * p0 + r11 * p1) + r12 * p2) + ty,
                        ((r20 * p0 + r21 * p1) + r22 * p2) + tz);
    if (!origin_O.allFinite()) continue;
    Vec3 leeward_O = Vec3::Zero();
    if (!windward) {
      const double n0 = normal_B.x(), n1 = normal_B.y(), n2 = normal_B.z();
      leeward_O = Vec3((r00 * n0 + r01 * n1) + r02 * n2, (r10 * n0 + r11 * n1) + r12 * n2,
                       (r20 * n0 + r21 * n1) + r22 * n2);
      if (!leeward_O.allFinite()) continue;
    }
    ++cast;
    unsigned int mask = ~0u;
    const bool self_clear =
        plan.self_clear_all || (clear_flags != nullptr && clear_flags[i] != 0 &&
                                normal_B == b.own_panels_B.normal[i] && c == b.own_panels_B.centroid_m[i]);
    // Queued for a proof if Embree finds it blocked.
    if (proofs_apply && !self_clear &&
        worth_a_proof((*proofs)[windward ? 0 : 1][i], windward ? upstream_B : normal_B))
      s.proof_queue.emplace_back(static_cast<std::uint32_t>(i), windward ? 0 : 1);
    if (self_clear) {
      if (bounds_apply &&
          (windward ? !reaches(plan.windward_span(), origin_O, plan.upstream_O, upstream_norm2)
                    : !reaches(plan.leeward_span(), origin_O, leeward_O, leeward_O.squaredNorm())))
        continue;
      mask = windward ? plan.windward_mask : plan.leeward_mask;
    }
    if (windward) {
      packet.add(i, origin_O, upstream_f, mask);
    } else {
      const std::array<float, 3> leeward_f{embree_direction(leeward_O.x()), embree_direction(leeward_O.y()),
                                           embree_direction(leeward_O.z())};
      packet.add(i, origin_O, leeward_f, mask);
    }
    ++traced;
  }
  packet.flush();

  // New proofs for the queued rays that the body itself blocked, from the triangle Embree met (make_proof).
  for (const auto& [panel, leeward] : s.proof_queue) {
    const Vec3& normal_B = normals[panel];
    const Vec3& c = centroids[panel];
    if (flags[panel] == 0) continue;
    const Vec3 origin_B(c.x() + plan.lift_m * normal_B.x(), c.y() + plan.lift_m * normal_B.y(),
                        c.z() + plan.lift_m * normal_B.z());
    const Vec3& direction_B = leeward != 0 ? normal_B : upstream_B;
    const auto [instance, triangle] = s.blockers[panel];
    SelfHitProof& proof = (*proofs)[leeward][panel];
    if (instance != static_cast<unsigned int>(body)) {
      proof = SelfHitProof{};
      proof.kind = SelfHitProof::Kind::failed;
      proof.origin_B = direction_B;
      continue;
    }
    proof = make_proof(b.mesh_B, triangle, origin_B, direction_B, scale_m);
  }
  s.proved_rays += proved;
  if (traced_rays != nullptr) *traced_rays = traced;
  return cast;
}

// The per-ray loop written plainly with Eigen's products: the definition compute_shadowed's loop is held to,
// ray for ray and flag for flag.
std::size_t ShadowScene::compute_shadowed_reference(int body, const PanelSet& panels_B,
                                                    const Vec3& flow_dir_B, std::span<std::uint8_t> flags,
                                                    ShadowRays rays_for, std::size_t* traced_rays) const {
  assert(body >= 0 && body < body_count());
  const Impl& s = *impl_;
  const std::optional<RayPlan> planned = plan_rays(s.usable() && !s.bodies.empty(), s.needs_commit, s.bodies,
                                                   body, panels_B, flow_dir_B, flags, rays_for, traced_rays);
  if (!planned) return 0;
  const RayPlan& plan = *planned;
  const Body& b = s.bodies[static_cast<std::size_t>(body)];

  const auto reaches_a_body = [](std::span<const Sphere> spheres, const Vec3& origin, const Vec3& direction) {
    return std::any_of(spheres.begin(), spheres.end(), [&](const Sphere& sphere) {
      return half_line_within(sphere.center_O_m, sphere.radius_m, origin, direction);
    });
  };
  const auto clear_of_self = [&](std::size_t i) {
    return plan.self_clear_all ||
           (plan.own_panels && b.clear_of_self[i] != 0 && panels_B.normal[i] == b.own_panels_B.normal[i] &&
            panels_B.centroid_m[i] == b.own_panels_B.centroid_m[i]);
  };

  FlushDenormalsScope denormals;
  OcclusionPacket packet(s.top, flags, s.ray_log);
  std::size_t cast = 0;
  std::size_t traced = 0;
  const std::size_t n = panels_B.normal.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& normal_B = panels_B.normal[i];
    const bool windward = normal_B.dot(plan.flow_hat_B) < 0.0;
    if ((!windward && !plan.leeward_rays) || !(normal_B.squaredNorm() > 0.0)) continue;
    const Vec3 origin_O = b.R_OB * (panels_B.centroid_m[i] + plan.lift_m * normal_B) + b.r_BO_O_m;
    const Vec3 direction_O = windward ? plan.upstream_O : Vec3(b.R_OB * normal_B);
    if (!origin_O.allFinite() || !direction_O.allFinite()) continue;
    ++cast;
    unsigned int mask = ~0u;
    if (clear_of_self(i)) {
      if (plan.others_bounded &&
          !reaches_a_body(windward ? plan.windward_span() : plan.leeward_span(), origin_O, direction_O))
        continue;
      mask = windward ? plan.windward_mask : plan.leeward_mask;
    }
    packet.add(i, origin_O, direction_O, mask);
    ++traced;
  }
  packet.flush();
  if (traced_rays != nullptr) *traced_rays = traced;
  return cast;
}

bool ShadowScene::is_convex(int body) const {
  assert(body >= 0 && body < body_count());
  return impl_->bodies[static_cast<std::size_t>(body)].convex;
}

std::string_view ShadowScene::first_error() const {
  return impl_->error;
}

void ShadowScene::log_rays_for_test(std::vector<std::uint32_t>* log) {
  impl_->ray_log = log;
}

std::size_t ShadowScene::proved_rays() const {
  return impl_->proved_rays;
}

void ShadowScene::record_error_for_test(int code, std::string_view message) {
  impl_->record(code, message);
}

int ShadowScene::body_count() const {
  return static_cast<int>(impl_->bodies.size());
}

}  // namespace breakup::engine
