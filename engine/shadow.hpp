#pragma once
// Flow shadowing with Embree 3 (reference collision.md §2): the only place Embree is used (RAII seam).
//
// One Embree scene per body (its triangles in body axes, float, built once at HIGH quality since a body
// lives for many steps), instanced in a top-level scene (LOW quality, dynamic) whose transforms place the
// bodies in a local floating origin O. The caller keeps O near the bodies (metres from them, never ECEF):
// Embree is single precision, so centroids are transformed to O in double and only then rounded to float.
//
// Rays: from each windward panel centroid (n . flow_dir < 0) upstream along -flow_dir, against every
// enabled body, the source body included (a concave body may shadow itself). The origin is lifted off the
// source triangle along its outward normal by 1e-5 of the body's scale (its largest vertex distance from
// the body origin plus the distance of that origin from O): about 100 float ulps, so the source triangle
// lies behind the ray (t < 0) even at grazing incidence, while a neighbour meeting it at a concave edge still
// can shadow it. Rays with a non-finite origin or direction are not cast (Embree aborts on NaN). Tracing uses
// rtcOccluded1M streams with the coherent flag under FTZ/DAZ; the caller's MXCSR is restored afterwards.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "engine/mesh.hpp"

namespace breakup::engine {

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

  /// flags[i] = 1 if windward panel i of `body` is blocked upstream, 0 otherwise (leeward panels get 0:
  /// the panel method zeroes them anyway). `flow_dir_B` is the direction the air moves, in body axes
  /// (any length > 0). `flags.size()` must equal the panel count. Returns the number of rays cast.
  std::size_t compute_shadowed(int body, const PanelSet& panels_B, const Vec3& flow_dir_B,
                               std::span<std::uint8_t> flags) const;

  /// The first error Embree reported (empty if none). A failed device makes every call a no-op.
  [[nodiscard]] std::string_view first_error() const;
  [[nodiscard]] int body_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace breakup::engine
