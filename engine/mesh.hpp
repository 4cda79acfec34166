#pragma once
// Triangle meshes in double precision and their exact mass properties.
#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace breakup::engine {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// A triangle mesh. Triangles are counter-clockwise seen from outside, so the right-hand normal
/// (b - a) x (c - a) points out of the solid.
struct TriangleMesh {
  std::vector<Vec3> vertices_m;                       ///< [m] vertex positions in the mesh's frame
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< vertex indices, outward winding
};

/// Mass properties of a closed mesh at unit density (multiply by density for physical values).
struct MassProperties {
  double volume_m3 = 0.0;       ///< [m^3] enclosed volume
  Vec3 centroid_m = Vec3::Zero();  ///< [m] centre of volume in the mesh's frame
  Mat3 inertia_about_centroid_m5 = Mat3::Zero();  ///< [m^5] inertia tensor per unit density about the centroid, mesh axes
};

/// Per-panel geometry derived from a mesh (one panel per triangle).
struct PanelSet {
  std::vector<Vec3> centroid_m;  ///< [m] triangle centroid in the mesh's frame
  std::vector<Vec3> normal;      ///< [-] outward unit normal in the mesh's frame
  std::vector<double> area_m2;   ///< [m^2] triangle area
};

/// What the mesh checker found and what it changed. `problems` non-empty means the mesh is unusable.
struct MeshDiagnosis {
  std::vector<std::string> repairs;   ///< human-readable repairs made, e.g. "flipped 12 triangles to a consistent winding"
  std::vector<std::string> problems;  ///< human-readable fatal problems, e.g. "not closed: 6 boundary edges"
};

}  // namespace breakup::engine
