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
  std::vector<Vec3> vertices_m;                         ///< [m] vertex positions in the mesh's frame
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< vertex indices, outward winding
};

/// Mass properties of a closed mesh at unit density (multiply by density for physical values).
struct MassProperties {
  double volume_m3 = 0.0;          ///< [m^3] enclosed volume
  Vec3 centroid_m = Vec3::Zero();  ///< [m] centre of volume in the mesh's frame
  Mat3 inertia_about_centroid_m5 =
      Mat3::Zero();  ///< [m^5] inertia tensor per unit density about the centroid, mesh axes
};

/// Per-panel geometry derived from a mesh (one panel per triangle).
struct PanelSet {
  std::vector<Vec3> centroid_m;  ///< [m] triangle centroid in the mesh's frame
  std::vector<Vec3> normal;      ///< [-] outward unit normal in the mesh's frame
  std::vector<double> area_m2;   ///< [m^2] triangle area
};

/// What the mesh checker found and what it changed. `problems` non-empty means the mesh is unusable.
struct MeshDiagnosis {
  std::vector<std::string>
      repairs;  ///< human-readable repairs made, e.g. "flipped 12 triangles to a consistent winding"
  std::vector<std::string> problems;  ///< human-readable fatal problems, e.g. "not closed: 6 boundary edges"
};

/// Axis-aligned bounding box.
struct Aabb {
  Vec3 min_m = Vec3::Zero();  ///< [m] smallest coordinate on each axis
  Vec3 max_m = Vec3::Zero();  ///< [m] largest coordinate on each axis
};

/// Mass, centre of mass and inertia of a rigid body.
struct RigidMass {
  double mass_kg = 0.0;                  ///< [kg] total mass
  Vec3 center_of_mass_m = Vec3::Zero();  ///< [m] centre of mass in the body's frame
  Mat3 inertia_kg_m2 = Mat3::Zero();     ///< [kg m^2] inertia tensor about the centre of mass, body axes
};

/// One panel per triangle: centroid, outward unit normal from the winding, area. A zero-area triangle
/// gets a zero normal.
PanelSet compute_panels(const TriangleMesh& mesh);

/// Volume, centroid and inertia about the centroid per unit density, exact for a closed, consistently
/// wound mesh (divergence theorem: a signed tetrahedron per triangle). An empty or zero-volume mesh
/// gives all zeros.
MassProperties compute_mass_properties(const TriangleMesh& mesh);

/// Bounding box of the vertices (all zeros for a mesh without vertices).
Aabb bounding_box(const TriangleMesh& mesh);

/// [m] Largest side of the bounding box: the Knudsen reference length.
double largest_extent_m(const TriangleMesh& mesh);

/// Maps every vertex x to rotation * x + translation_m. `rotation` must be proper (det +1), which keeps
/// the winding outward.
void transform_mesh(TriangleMesh& mesh, const Mat3& rotation, const Vec3& translation_m);

/// Appends the vertices and triangles of `part` to `into` (indices shifted).
void append_mesh(TriangleMesh& into, const TriangleMesh& part);

/// Scales unit-density properties by a density [kg/m^3].
RigidMass rigid_mass(const MassProperties& properties, double density_kg_m3);

/// Mass properties of two rigidly joined bodies given in the same frame (parallel-axis theorem).
RigidMass combine(const RigidMass& a, const RigidMass& b);

/// Checks a mesh and repairs what is unambiguous, in this order: welds vertices closer than
/// `weld_tolerance_m` (0 welds exact duplicates only), removes degenerate triangles (a repeated vertex;
/// or a height below the tolerance where removing it opens no edge, e.g. a dangling sliver) and
/// duplicate triangles (same three vertices, first kept), drops unreferenced vertices, makes the
/// winding consistent across each edge-connected shell, then orients each shell so that its normals
/// point out of the solid (a shell nested an odd number of times inside others is a cavity and points
/// inwards). Zero-area slivers inside a closed surface are kept (zero normal and area in compute_panels).
/// Problems reported: empty mesh, non-finite vertices, indices out of range, boundary edges ("not
/// closed"), edges shared by more than two triangles, non-orientable shells, zero or negative enclosed
/// volume.
MeshDiagnosis diagnose_and_repair(TriangleMesh& mesh, double weld_tolerance_m);

}  // namespace breakup::engine
