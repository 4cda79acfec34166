#pragma once
// The contact phase of a step, in the floating origin O (collision.hpp's frame). engine::step and the
// collision tests' stepper both go through it, in this order:
//   1. begin_step: the contacts at the step's start are found and resolved over the coming step (impulses;
//      the split-impulse projection and the last flight's held work paid against the bodies' other
//      accelerations), and the resting contacts among them get forces held over the step (BodyWrench);
//   2. step_limit: the longest step that carries no two bodies into each other (time of impact on the
//      step-average motion, held within half the skin of the integrated path);
//   3. the caller flies the bodies for that step with the held wrench in their equations of motion
//      (held_wrench_at), adding its work to CollisionBody::held for the next begin_step to pay.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "engine/collision.hpp"

namespace breakup::engine {

/// Collision work summed over the calls of a run (copied into RunCounters at its end).
struct CollisionCounters {
  std::uint64_t contact_steps = 0;       ///< steps that started with contacts to resolve
  std::uint64_t contacts = 0;            ///< contact points resolved, summed over those steps
  std::uint64_t pgs_iterations = 0;      ///< PGS sweeps (velocity solve), summed
  std::uint64_t toi_iterations = 0;      ///< conservative-advancement iterations of time_of_impact, summed
  std::uint64_t toi_limited_steps = 0;   ///< steps shortened to land on a first contact
  std::uint64_t resting_steps = 0;       ///< steps that held resting-contact forces
  std::uint64_t resting_contacts = 0;    ///< resting contacts, summed over those steps
  std::uint64_t restitution_capped = 0;  ///< impact islands whose restitution was lowered, summed
  double max_penetration_m = 0.0;        ///< [m] deepest penetration met before a solve
  double pgs_max_residual_m_s = 0.0;     ///< [m/s] largest PGS residual at the end of a solve
  bool overflow = false;                 ///< a contact or candidate capacity was exceeded
};

/// What one begin_step did.
struct ContactStepReport {
  bool resolved = false;  ///< there were contacts, and they were resolved
  ContactReport found;    ///< of find_contacts (zero when no bounding spheres came within the margin)
  SolveReport solved;     ///< of resolve (when resolved)
  RestingReport resting;  ///< of resting_forces (when resolved and holding)
};

/// What one step_limit found.
struct StepLimit {
  double dt_s = 0.0;  ///< [s] the step allowed
  ToiResult toi;      ///< of time_of_impact on the step-average motion (empty when no pair was near)
};

/// [N], [N m] The held wrench `held_s` into the step, both turned by its turn rate: force and moment in O
/// axes.
std::pair<Vec3, Vec3> held_wrench_at(const BodyWrench& wrench, double held_s);

class ContactPhase {
 public:
  explicit ContactPhase(const ContactSettings& settings, const ContactMethod& method = {});

  /// Adds a body (index = its place in the spans of the calls below): its collision mesh and closed solid
  /// (CollisionWorld::add_body), [m] its bounding radius about the centre of mass and its reference length
  /// (the study's step limit min(l_ref) / v_rel for bodies whose swept bounding spheres meet).
  int add_body(const TriangleMesh& collision_mesh_B, const BodySolid* solid_B, double bounding_radius_m,
               double reference_length_m);

  /// Step 1 over the coming step dt_s: find_contacts among the enabled bodies whose bounding spheres come
  /// within the margin; resolve them; with method.hold_resting_contacts, resting_forces into `held` (one
  /// per body; zero where nothing rests) and each body's HeldWork set to its island.
  /// `fill_accelerations(touching, out)` writes what accelerates each touching body (touching[i] != 0)
  /// besides its contacts (gravity, loads, frame) into out[i]; it is called only when some contact touches,
  /// and out is zero elsewhere. Changes velocities (and poses, split impulse) in `bodies`.
  template <class FillAccelerations>
  ContactStepReport begin_step(std::span<CollisionBody> bodies, double dt_s,
                               FillAccelerations&& fill_accelerations, std::span<BodyWrench> held,
                               CollisionCounters& counters) {
    ContactStepReport report;
    for (BodyWrench& wrench : held) wrench = BodyWrench{};
    if (!find(bodies, report, counters)) return report;
    const bool touching = mark_touching(bodies.size());
    if (touching) {
      fill_accelerations(std::span<const std::uint8_t>(touching_.data(), bodies.size()),
                         std::span<BodyAcceleration>(accelerations_.data(), bodies.size()));
    }
    resolve_and_hold(bodies, dt_s, touching, held, report, counters);
    return report;
  }

  /// Step 2: the step (at most dt_s, at least dt_min_s) allowed from `bodies` whose accelerations now are
  /// `accelerations` (one per body): the first contact within it by conservative advancement on the motion
  /// with the step-average velocities v + a dt/2 and rates omega + alpha dt/2 (which end the step where a
  /// flight under those accelerations does, and stray from its path by at most (|a_rel| + |alpha| r) dt^2 /
  /// 8, held below half the skin); and, for bodies whose swept bounding spheres meet, min(l_ref) / v_rel.
  StepLimit step_limit(std::span<const CollisionBody> bodies, std::span<const BodyAcceleration> accelerations,
                       double dt_s, double dt_min_s, CollisionCounters& counters);

  /// The contacts of the last begin_step.
  const std::vector<Contact>& contacts() const { return contacts_; }
  const CollisionWorld& world() const { return world_; }
  const ContactSettings& settings() const { return world_.settings(); }
  std::size_t body_count() const { return shapes_.size(); }

 private:
  struct Shape {
    double bounding_radius_m = 0.0;
    double reference_length_m = 0.0;
  };
  bool find(std::span<const CollisionBody> bodies, ContactStepReport& report, CollisionCounters& counters);
  bool mark_touching(std::size_t bodies);
  void resolve_and_hold(std::span<CollisionBody> bodies, double dt_s, bool touching,
                        std::span<BodyWrench> held, ContactStepReport& report, CollisionCounters& counters);

  CollisionWorld world_;
  std::vector<Shape> shapes_;
  std::vector<Contact> contacts_;
  std::vector<std::uint8_t> touching_;           // per body: in a touching contact
  std::vector<BodyAcceleration> accelerations_;  // per body: fill_accelerations' output
  std::vector<CollisionBody> moving_;            // step_limit's bodies at their step-average velocities
};

}  // namespace breakup::engine
