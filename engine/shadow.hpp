#pragma once
// Flow shadowing with Embree 3 (reference collision.md §2): the only place Embree is used (RAII seam).
//
// One Embree scene per body (its triangles in body axes, float, built once at HIGH quality since a body
// lives for many steps), instanced in a top-level scene (LOW quality, dynamic) whose transforms place the
// bodies in a local floating origin O. The caller keeps O near the bodies (metres from them, never ECEF):
// Embree is single precision, so centroids are transformed to O in double and only then rounded to float.
//
// Visibility rule (one occlusion ray per panel from its centroid, against every enabled body, the source
// body included: a concave body may shadow itself):
// - windward panel (n . flow_dir < 0): the ray goes upstream, along -flow_dir (physics.md §2, TITAN);
// - leeward panel (n . flow_dir >= 0, n != 0), only with ShadowRays::all_panels: in rarefied flow molecules
//   reach it from the open half-space above it, so the ray goes along its own outward normal n.
// flags[i] = 1 means the ray of panel i is blocked. A single ray is a crude visibility test: a leeward
// panel that sees half of the sky past a neighbour counts as fully exposed or fully blocked depending on
// what lies straight above its centroid, and the free-molecular flux reaching it is not reduced by what
// the incoming molecules' thermal spread would have met. It does give the right answer in the limits that
// matter: a body sealed inside another gets no flow, a convex body alone is fully exposed, and the lee side
// of a body in another's wake is blocked where that body covers it.
//
// The ray origin is lifted off the source triangle along its outward normal by 1e-5 of the body's scale
// (its largest vertex distance from the body origin plus the distance of that origin from O): about 100
// float ulps, so the source triangle lies behind the ray (t < 0) even at grazing incidence, while a
// neighbour meeting it at a concave edge still can shadow it. Rays with a non-finite origin or direction,
// and panels with a zero normal, are not cast (Embree aborts on NaN).
//
// Tracing: rays go to Embree in packets of 16 (rtcOccluded16, about 1.7 times the rate of rtcOccluded1 or
// of rtcOccluded1M streams here) under FTZ/DAZ (the caller's MXCSR is restored afterwards). Embree 3.13
// replaces a direction component of magnitude below 1e-18 by +1e-18 before taking its reciprocal, so a
// component in (-1e-18, 0) gets a reciprocal of the wrong sign. Its rtcOccluded1M stream traversal let
// such rays through a closed box (normals perpendicular to the flow, rotated by a pose with 1e-20
// rounding entries: issue 3 §2). Components below 1e-18 in magnitude are passed as +0, which Embree
// treats as the +1e-18 it would use anyway, with a consistent sign: with that, the streams block
// those rays too, and the packets block them with or without it (shadow_test
// ClosedBoxBlocksEveryRayFromInside, TinyDirectionComponentsDoNotLeak).
//
// Rays that need no tracing (counted as cast, unblocked):
// - Another body can block a ray only if the ray's half-line meets that body's bounding sphere (about its
//   bounding-box centre, in double, inflated by 1e-5 of both bodies' scales: far more than the float
//   rounding of vertices, poses and ray origins). The bodies within reach of any ray of the queried body
//   are gathered first (at most 64; with more, every ray is traced).
// - The queried body itself can block no ray when it is convex or disabled. Otherwise add_body records,
//   for each of its own panels (compute_panels of its mesh), whether any mesh vertex lies more than the
//   convexity tolerance (below) in front of the panel's plane. If none does, the whole mesh lies within
//   the tolerance behind that plane, while the ray starts the lift (at least 5 tolerances) in front of it
//   and moves away from it, so the body cannot block it. This applies to a panel of `panels_B` that
//   equals (bit for bit) the body's own panel of that index; other panel sets are traced.
// A ray that passes both tests is not traced. A ray clear of the queried body but within reach of another
// is traced without the queried body's instance (each instance has the Embree geometry mask bit
// 1 << (index % 32); the ray's mask leaves out the queried body's bit unless a body within reach shares
// it). Every other ray is traced against the whole scene.
//
// Self-hit proofs (rays answered in double precision, without Embree): a concave body blocks many of its own
// rays (the inner walls of a bay, racks and tanks inside a hull), and the same rays again at every query,
// since its shape does not change. When Embree finds the ray of one of the body's own panels blocked by the
// body itself (an occlusion filter records the instance and triangle of the blocking hit), compute_shadowed
// makes a SelfHitProof in body axes, kept by the caller (the engine: State::shadow_proofs): the three face
// planes of that triangle's cone seen from the ray origin (the rays from o meeting triangle v_0 v_1 v_2 are
// those along non-negative combinations of v_k - o). At a later query the ray, with the flow direction then,
// is answered blocked without Embree while its direction lies inside the cone with a margin on every face:
// each sine's rounding bound (a few eps of the geometry, derived in shadow.cpp), plus max(1e-5, 32 float ulps
// of the body scale / the distance to the triangle's plane) so that Embree's float ray would be blocked too
// (the scale when the proof was made: a body that later moves much farther from O keeps smaller margins than
// a new proof would get), plus what a move of the origin since the proof costs (its lift changes with the
// body's distance from O: a move D needs asin(D / (d - 2D)) more, d the plane distance, and D <= d / 8). A
// windward ray's direction follows the flow; a leeward ray's is the panel's normal, fixed in body axes, so
// its proof holds as long as the body does. When the direction leaves the cone, the proof moves to the edge
// neighbour past the weakest face or is remade on the same triangle; if neither holds, Embree traces the ray
// and a new proof is made from its hit. Proofs are made only for bodies that are not convex and only used
// while the body is enabled (its instance is in the scene); a ray another body blocks gets none (retried
// after the ray turned 1e-3 rad). A proved ray is blocked by the body's mesh in double precision (shadow_test
// SelfHitProofs* check every proof against an exact ray-triangle test). The rays left to Embree travel in
// other packets than they would without proofs, and Embree's answer for a ray that passes within float
// rounding of an edge shared by two triangles can depend on its packet's other rays: such a ray can flip
// (CHANGELOG, issue 25: 20 runs of the 823-run study). The proofs are therefore part of the run's State, not
// of the scene: a run continued from a copy traces the same rays in the same packets.
//
// Convex shortcut: add_body records whether the mesh is one closed, consistently wound shell whose every
// edge is convex (the opposite vertex of each adjacent triangle lies on or behind the other triangle's
// plane, within 1e-6 of the largest bounding-box extent: flatter dents than that are below the ray lift
// anyway). When the queried body is the only enabled one and convex (or no body is enabled),
// compute_shadowed returns all-zero flags and casts no ray: a convex body cannot block its own upstream or
// normal rays.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "engine/mesh.hpp"

namespace breakup::engine {

/// Which panels get a visibility ray (see the header comment).
enum class ShadowRays {
  windward_only,  ///< continuum: Modified Newtonian loads windward panels only
  all_panels,     ///< transitional and free molecular: leeward panels carry Schaaf-Chambre loads too
};

/// That the ray of one of a body's own panels is blocked by the body itself, in body axes (see the header
/// comment): triangle `triangle`'s cone seen from `origin_B`. A direction u whose sine to every face plane,
/// (face[k][0], face[k][1], face[k][2]) . u, exceeds face[k][3] (its rounding, storage and float margin)
/// plus what a move of the origin costs points into the cone, and its ray meets the triangle ahead.
struct SelfHitProof {
  enum class Kind : std::uint8_t { none, failed, cone };
  std::array<std::array<float, 4>, 3> face{};  ///< inward unit normal of each face plane, margin
  Vec3 origin_B = Vec3::Zero();                ///< [m] the ray origin; kind failed: the direction tried
  float plane_distance_m = 0.0f;               ///< [m] lower bound, origin to the triangle's plane
  std::uint32_t triangle = 0;                  ///< the triangle of the body's mesh
  Kind kind = Kind::none;

  /// Whether the proof shows the ray from `ray_origin_B` along `direction_B` (unit) blocked. `weakest_face`,
  /// if given, receives the face with the least excess over its margin.
  [[nodiscard]] bool blocks(const Vec3& ray_origin_B, const Vec3& direction_B,
                            std::size_t* weakest_face = nullptr) const;
};

/// One body's self-hit proofs, per panel: [0] of its windward rays, [1] of its leeward rays. Part of a run's
/// State (engine::State::shadow_proofs), so that a run continued from a copy answers the same rays the same
/// way: Embree's answer for a ray at a shared triangle edge can depend on which rays share its packet.
using SelfHitProofs = std::array<std::vector<SelfHitProof>, 2>;

class ShadowScene {
 public:
  /// `device_config` goes to rtcNewDevice. The default "threads=1,start_threads=1" suits the campaign,
  /// which runs one single-threaded worker process per core: threads=1 also caps TBB's process-wide
  /// parallelism so scene builds do not oversubscribe the cores, and start_threads=1 pays TBB's start-up
  /// in the constructor instead of in the first commit.
  explicit ShadowScene(const char* device_config = "threads=1,start_threads=1");
  ~ShadowScene();
  ShadowScene(const ShadowScene&) = delete;
  ShadowScene& operator=(const ShadowScene&) = delete;
  ShadowScene(ShadowScene&&) noexcept;
  ShadowScene& operator=(ShadowScene&&) noexcept;

  /// Adds a body (triangles in body axes), enabled, at the identity pose. Returns its index (0, 1, ...).
  int add_body(const TriangleMesh& mesh_B);
  /// Pose of body B in the floating origin O: x_O = R_OB x_B + r_BO_O_m. Takes effect at commit().
  void set_pose(int body, const Mat3& R_OB, const Vec3& r_BO_O_m);
  /// A disabled body casts no shadow (its own panels can still be queried). Takes effect at commit().
  void set_enabled(int body, bool enabled);
  /// Applies pose and enable changes; required before compute_shadowed after any change.
  void commit();

  /// flags[i] = 1 if the visibility ray of panel i of `body` is blocked, 0 otherwise (and 0 for every
  /// leeward panel with ShadowRays::windward_only). `flow_dir_B` is the direction the air moves, in body
  /// axes (any length > 0). `flags.size()` must equal the panel count. Returns the number of rays cast
  /// (0 under the convex shortcut), whether the bounds test, a proof or Embree answered them; `traced_rays`,
  /// if given, receives how many of them Embree traced (the others were answered by the bounds test or by a
  /// self-hit proof). `proofs`, if given, are the body's self-hit proofs (the engine keeps them in its
  /// State): used and updated for `panels_B` when it is the body's own panel count; without them Embree
  /// answers every ray the bounds test does not. Not const: it keeps scratch and proved_rays().
  std::size_t compute_shadowed(int body, const PanelSet& panels_B, const Vec3& flow_dir_B,
                               std::span<std::uint8_t> flags, ShadowRays rays = ShadowRays::windward_only,
                               std::size_t* traced_rays = nullptr, SelfHitProofs* proofs = nullptr);

  /// Test seam: compute_shadowed with its per-ray loop written plainly (same contract, same rays); tests
  /// require the two to give identical flags and counts.
  std::size_t compute_shadowed_reference(int body, const PanelSet& panels_B, const Vec3& flow_dir_B,
                                         std::span<std::uint8_t> flags,
                                         ShadowRays rays = ShadowRays::windward_only,
                                         std::size_t* traced_rays = nullptr) const;

  /// Whether add_body found the body's mesh convex (see the header comment).
  [[nodiscard]] bool is_convex(int body) const;
  /// The first error Embree reported (empty if none): "Embree error <code> (<RTCError name>): <message>",
  /// or "rtcNewDevice(...) failed: ..." for a device that could not be made. A failed device makes every
  /// call a no-op, and after any error the flags are not to be trusted: the engine ends the run
  /// failed_embree with this text (engine::update_shadowing's callers).
  [[nodiscard]] std::string_view first_error() const;
  /// Test seam: records an error exactly as the device's error callback does (rtcSetDeviceErrorFunction), for
  /// a test of what the engine does after a scene error that Embree cannot be made to raise on demand.
  void record_error_for_test(int code, std::string_view message);
  /// Test seam: while `log` is set (nullptr ends it), every packet handed to rtcOccluded16 is appended to it:
  /// the ray count, then per ray the bits of its RTCRay16 fields and its panel index.
  void log_rays_for_test(std::vector<std::uint32_t>* log);
  /// Rays compute_shadowed answered by a self-hit proof instead of Embree, over the scene's life.
  [[nodiscard]] std::size_t proved_rays() const;
  [[nodiscard]] int body_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace breakup::engine
