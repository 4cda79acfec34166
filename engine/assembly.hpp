#pragma once
// The joint graph of a vehicle: which components form one rigid body while which triggers have not
// fired, the rigid split of a body's motion, and the start-up overlap check.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/mesh.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

/// Components `a` and `b` are in one body while trigger `trigger` has not fired.
struct Link {
  std::size_t a = 0;
  std::size_t b = 0;
  std::size_t trigger = 0;  ///< index into the assembly's triggers
};

/// A failure condition: one per [[joint]] and per [[release]].
struct TriggerModel {
  std::string name;                     ///< the joint's name, or "release <component>"
  TriggerSpec spec;                     ///< what makes it fire
  std::vector<std::size_t> components;  ///< the components it connects; the body holding the first is watched
  bool release = false;  ///< a [[release]] mounting: the bodies it frees keep colliding with their hosts
                         ///< (a failed [[joint]]'s do not while they still touch, see simulation.hpp)
};

/// The joint graph of a case.
struct Assembly {
  std::size_t component_count = 0;
  std::vector<TriggerModel> triggers;
  std::vector<Link> links;
};

Assembly build_assembly(const CaseSpec& spec);

/// group[c] = smallest component index in the body of component c, when the triggers with fired[t] != 0
/// have fired (union-find over the remaining links). `group` must have component_count entries.
void partition(const Assembly& assembly, std::span<const std::uint8_t> fired, std::span<std::size_t> group);

/// The groups of a partition (from `partition`), each as its sorted component indices, ordered by their
/// smallest component.
std::vector<std::vector<std::size_t>> groups_of(std::span<const std::size_t> group);

/// Linear and angular state of a rigid body at the instant of a split, in one frame: the children move
/// rigidly with the parent, v_child = v + omega x (r_child - r_parent), omega unchanged.
struct RigidMotion {
  Vec3 r_m = Vec3::Zero();          ///< [m] centre of mass
  Vec3 v_m_s = Vec3::Zero();        ///< [m/s] velocity of the centre of mass
  Vec3 omega_rad_s = Vec3::Zero();  ///< [rad/s] angular velocity, same frame as v (relative to that frame)
};
RigidMotion split_motion(const RigidMotion& parent, const Vec3& r_child_m);

/// Largest depth [m] by which a vertex or triangle centroid of `a` lies inside the closed solid of `b` (0 if
/// none), both in one frame. A slow, exact test for start-up checks: point-in-solid by ray parity, depth by
/// the distance to the nearest triangle.
double overlap_depth_m(const TriangleMesh& a, const TriangleMesh& b);

}  // namespace breakup::engine
