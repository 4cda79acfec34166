#pragma once
// Rigid-body collisions between triangle meshes: time of impact, contact manifolds and a projected
// Gauss-Seidel contact solver with Baumgarte or split-impulse stabilisation.
//
// Geometry. Every mesh is surrounded by a thin `skin_m`: two bodies touch when the distance between
// their closest triangles equals the skin, so a penetration up to the skin still has a well-defined
// depth and normal (from the closest points of the triangles, which never touch). Meshes may be open
// (a zero-thickness wall is a single layer of triangles); contacts are two-sided.
//
// Protocol of one step (engine/contact_phase.hpp puts it together): find_contacts -> resolve ->
// resting_forces -> time_of_impact -> move the bodies to that time; repeat until the step is used up.
// time_of_impact never lets the triangles of two bodies meet before the contacts have been resolved,
// including a full pass through a thin wall within one step and a fast rotation: it is conservative
// advancement with bounds on the closing speed of every triangle pair, both in O and in the larger body's
// rotating frame (so that a capsule carried by a tumbling host, or a round body spinning along a wall, is not
// stopped by motion that does not close the gap), see collision.cpp.
//
// Units SI; all poses in one local floating-origin frame O (metres near 0, e.g. centred on the largest
// body), never in ECEF. One world per thread: the const queries use preallocated scratch buffers.
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/interpenetration.hpp"
#include "engine/mesh.hpp"

namespace breakup::engine {

/// Contact and solver settings (defaults from reference/collision.md §1.4-1.6 and the study).
struct ContactSettings {
  double restitution = 0.5;  ///< [-] coefficient of restitution e (Newton, on the normal velocity)
  double friction = 0.0;     ///< [-] Coulomb coefficient mu (0 = frictionless)
  int max_iterations = 50;   ///< [-] PGS iteration cap (velocity solve and position solve each)
  double tolerance = 1e-10;  ///< [-] PGS convergence: largest impulse change as the bodies receive it
                             ///< (contact-velocity change / k per sweep) relative to the largest impulse
  enum class Stabilisation {
    baumgarte,     ///< penetration beyond the slop pushed out through a bias on the real velocity
    split_impulse  ///< penetration removed by pseudo-velocities moving the poses; real velocities untouched
  };
  Stabilisation stabilisation = Stabilisation::split_impulse;  ///< how penetration is removed
  double baumgarte_beta = 0.2;      ///< [-] fraction of the penetration removed per step (velocity bias)
  double split_impulse_beta = 0.6;  ///< [-] fraction of the penetration removed per step (pose projection)
  double slop_m = 1e-4;             ///< [m] penetration left alone by the stabilisation
  double margin_m = 1e-3;           ///< [m] speculative band: contacts are reported up to this separation
  double skin_m = 5e-4;             ///< [m] triangle distance at which two bodies touch (separation 0)
  double restitution_threshold_m_s = 0.0;    ///< [m/s] approach speeds at or below this do not bounce
  double manifold_angle_rad = 0.0872664626;  ///< [rad] contacts of a pair within this normal angle (5 deg)
                                             ///< form one manifold of at most 4 points
  double internal_edge_angle_rad = 0.0872664626;  ///< [rad] edges between faces whose normals differ by
                                                  ///< less (5 deg) are internal: a contact on one whose
                                                  ///< direction leaves the face normal by more is a ghost
                                                  ///< of the neighbouring face's contact and is dropped
  std::size_t max_contacts = 256;                 ///< [-] capacity of the contact list; overflow is reported
  std::size_t max_candidates = 16384;  ///< [-] capacity for triangle pairs within the margin, per call
  int max_toi_iterations = 200;        ///< [-] conservative-advancement iterations per body pair
};

/// Parts of the contact method that a test or benchmark switches off to compare with and without them.
/// A run always uses the whole method (ContactMethod{}); these are not settings of a case.
struct ContactMethod {
  /// Queries take the triangle pairs of a body pair from the last walk of their trees while the relative
  /// pose has moved less than the room that walk left (same answers, bit for bit); false walks the trees
  /// every time.
  bool reuse_near_pairs = true;
  /// The contact phase holds resting_forces on touching bodies over each step (false: impulses alone, the
  /// bodies closing by a dt^2/2 per step under a steady pressing acceleration).
  bool hold_resting_contacts = true;
};

/// What a held resting-contact wrench (BodyWrench) did to a body since the last resolve. A held force is
/// exact only to second order in the step: it acts at fixed points of each body while contact points move,
/// and turns at one rate. Its flights add the work; resolve pays each island's sum (the islands held
/// together joined to its own) from the island's kinetic energy and clears it (CollisionWorld::resolve).
struct HeldWork {
  double work_J = 0.0;    ///< [J] by the wrench over the flights since
  int island_body = -1;   ///< [-] one body of the island it was held in, the same for all of it; -1: none
  bool anchored = false;  ///< that island touched a body of infinite mass (paid relative to rest)
};

/// State of one body in the local frame O. Body frame B: origin at the centre of mass.
struct CollisionBody {
  Vec3 r_BO_O_m = Vec3::Zero();                              ///< [m] centre of mass in O
  Eigen::Quaterniond q_OB = Eigen::Quaterniond::Identity();  ///< attitude: B components -> O components
  Vec3 v_BO_O_m_s = Vec3::Zero();                            ///< [m/s] velocity of the centre of mass in O
  Vec3 omega_B_rad_s = Vec3::Zero();                         ///< [rad/s] angular velocity, body axes
  double inverse_mass_1_kg = 0.0;                            ///< [1/kg] 0 = kinematic or static
  Mat3 inverse_inertia_B = Mat3::Zero();  ///< [1/(kg m^2)] body axes; 0 = no rotation by contacts
  bool enabled = true;                    ///< false: ignored by every query
  HeldWork held;                          ///< of the resting-contact wrench held since the last resolve
};

/// Moves a body for `t_s` (back for t_s < 0) with constant linear velocity and constant body-axis angular
/// velocity: r += v t, q_OB <- q_OB * exp(omega_B t). This is the motion time_of_impact assumes.
void advance_pose(CollisionBody& body, double t_s);

/// [m/s^2] time_of_impact's bound on the acceleration of b's centre of mass seen in a's rotating frame
/// (a's body axes, a at rest) while both move by advance_pose for up to `horizon_s` (exposed for its test).
double frame_drift_bound_m_s2(const CollisionBody& a, const CollisionBody& b, double horizon_s);

/// The earliest impact found by time_of_impact.
struct ToiResult {
  double time_s = 0.0;             ///< [s] in [0, dt]; dt when no pair comes into contact
  int body_a = -1;                 ///< first body of the impacting pair, -1 when none
  int body_b = -1;                 ///< second body (body_a < body_b)
  double separation_m = 0.0;       ///< [m] separation of the impacting pair at time_s
  int iterations = 0;              ///< [-] conservative-advancement iterations summed over all pairs
  int pairs_tested = 0;            ///< [-] body pairs that passed the bounding-sphere test
  std::size_t triangle_tests = 0;  ///< [-] exact triangle-triangle distance evaluations
  bool iteration_cap_hit = false;  ///< a pair used max_toi_iterations; time_s is then still safe but early
  int deep_pairs = 0;       ///< [-] body pairs with triangles that already meet (penetration beyond the skin)
  int touching_reused = 0;  ///< [-] body pairs whose touching triangle pairs came from the last find_contacts
  int near_reused = 0;      ///< [-] tree walks (touching list, advancement iterations) served by near pairs
  int sphere_cleared = 0;   ///< [-] body pairs kept apart over the whole horizon by the bounding-sphere bound
  /// [-] after an advancement's first iteration: triangle pairs tested again (not yet clear to the horizon)
  /// and node pairs walked again (pruned only for the advance found so far), summed over the iterations
  std::size_t pairs_retested = 0;
  std::size_t node_pairs_rewalked = 0;
  bool overflow = false;  ///< max_candidates too small for the touching triangle pairs of a body pair
};

/// One contact point. The normal points from body_a to body_b.
struct Contact {
  int body_a = 0;                 ///< index into the bodies span
  int body_b = 0;                 ///< index into the bodies span, body_a < body_b
  Vec3 point_O_m = Vec3::Zero();  ///< [m] midway between the closest points of the two triangles
  Vec3 normal_O = Vec3::UnitZ();  ///< [-] unit normal from body_a to body_b
  double separation_m = 0.0;      ///< [m] triangle distance minus skin; negative = penetration
  std::uint32_t triangle_a = 0;   ///< triangle of body_a's mesh (index in the mesh given to add_body)
  std::uint32_t triangle_b = 0;   ///< triangle of body_b's mesh
  /// Where the normal comes from, so whose rotation turns it: the face of triangle_a (a point of b over
  /// it; meeting triangles; interfaces), the face of triangle_b (a point of a over it), or neither (edge
  /// against edge, or a vertex off both faces: the normal joins the closest points and turns with both).
  enum class NormalSource : std::uint8_t { face_a, face_b, edges };
  NormalSource normal_source = NormalSource::face_a;
};

/// Counters of one find_contacts call.
struct ContactReport {
  std::size_t contacts = 0;        ///< contacts written (after manifold reduction)
  std::size_t candidates = 0;      ///< triangle pairs found within the margin (before reduction)
  std::size_t triangle_tests = 0;  ///< exact triangle-triangle distance evaluations
  std::size_t manifolds = 0;       ///< normal clusters over all pairs
  std::size_t near_reused =
      0;  ///< body pairs whose triangle pairs came from the near pairs of an earlier call
  double max_penetration_m = 0.0;  ///< [m] largest -separation over the contacts (0 if none penetrate)
  bool overflow = false;           ///< max_contacts or max_candidates was too small: some contacts dropped
};

/// Counters of one resolve call.
struct SolveReport {
  int iterations = 0;              ///< [-] PGS sweeps of the velocity solve
  int position_iterations = 0;     ///< [-] PGS sweeps of the split-impulse position solve
  double residual_m_s = 0.0;       ///< [m/s] largest |min(w_i, k_i lambda_i)| of the normal LCP at the end
  double max_penetration_m = 0.0;  ///< [m] largest penetration among the contacts before the solve
  bool converged = false;          ///< tolerance reached within max_iterations
  int restitution_capped = 0;      ///< [-] impact islands whose restitution was lowered from e so that
                                   ///< the impact adds no kinetic energy (unconverged impulses)
  int islands_paid = 0;            ///< [-] islands that paid the projection's and the held wrench's work from
                                   ///< their motion
  double work_paid_J = 0.0;        ///< [J] kinetic energy those islands gave up for it
};

/// What moves a body apart from its contacts: its acceleration from aerodynamics, gravity and the frame.
struct BodyAcceleration {
  Vec3 a_O_m_s2 = Vec3::Zero();        ///< [m/s^2] of the centre of mass, O axes
  Vec3 alpha_B_rad_s2 = Vec3::Zero();  ///< [rad/s^2] angular acceleration, body axes
};

/// A force and moment held on a body over a step. Both turn over the step at `turn_rate_O_rad_s`, the rate of
/// the body's host in its resting contacts (the largest body among it and the bodies it rests on): contact
/// normals belong to the host's faces, so a capsule riding on the wall of a tumbling bay is pushed along
/// the wall's normal all through the step. Action and reaction of a pair turn alike and stay opposite when
/// the pair's larger body rests on nothing larger (otherwise the two turn at different rates).
struct BodyWrench {
  Vec3 force_O_N = Vec3::Zero();          ///< [N] at the step's start, O axes
  Vec3 moment_O_Nm = Vec3::Zero();        ///< [N m] about the centre of mass, at the step's start, O axes
  Vec3 turn_rate_O_rad_s = Vec3::Zero();  ///< [rad/s] O axes
  int island_body = -1;                   ///< [-] HeldWork::island_body of the island it is held in
  bool anchored = false;                  ///< [-] HeldWork::anchored
};

/// Counters of one resting_forces call.
struct RestingReport {
  std::size_t contacts = 0;  ///< [-] contacts found resting (touching, not opening past the slop this step)
  int iterations = 0;        ///< [-] PGS sweeps of the force solve
  bool converged = false;    ///< tolerance reached within max_iterations
};

/// The collision shapes of all bodies and the queries on them. Indices returned by add_body match the
/// index of the body's state in the spans passed to the queries.
class CollisionWorld {
 public:
  explicit CollisionWorld(const ContactSettings& settings, const ContactMethod& method = {});
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  /// Adds a body's collision mesh (body frame, about the centre of mass; closed or open) and builds its
  /// bounding-volume tree once. Returns the body index. Allocates (not for the hot loop). With `solid_B` (its
  /// closed component solids, same axes), triangles of a pair that cross (beyond the skin) give way to
  /// contacts at the vertices inside the other body's solid; without, to the crossing face's normal.
  int add_body(const TriangleMesh& collision_mesh_B, const BodySolid* solid_B = nullptr);

  /// Earliest time in [0, dt] at which an enabled pair (at least one with finite mass) comes into
  /// contact, both moving as advance_pose. Per triangle pair: one separated by more than the margin now
  /// is stopped when its separation reaches between margin/2 and 3 margin/4; one already within the
  /// margin (a touching feature, kept apart by its contacts) only if its distance falls below
  /// min(skin, distance now)/2..3/4. Conservative: never skips an impact. Returns dt when none.
  /// The triangle pairs within the band now are those the last find_contacts found for the body pair when
  /// their relative pose has since moved by at most margin/4 (a resolve's position projection, rounding),
  /// each re-measured where that drift could change its stopping distance; otherwise they are searched
  /// again.
  ToiResult time_of_impact(std::span<const CollisionBody> bodies, double dt_s) const;

  /// Contacts among enabled bodies at the current poses (separation <= margin), clustered by normal and
  /// reduced to at most 4 points per cluster (deepest, farthest, then the two that add the most area).
  /// `out` is cleared and filled up to settings.max_contacts (reserve it once).
  ContactReport find_contacts(std::span<const CollisionBody> bodies, std::vector<Contact>& out) const;

  /// PGS on the contact LCP over the next step dt_s, with Poisson restitution. Compression: normal
  /// impulses >= 0 with target normal velocity 0 for bouncing contacts (e > 0, approaching faster than
  /// the threshold and closing within the step) and for every contact of their impact island (bodies
  /// linked by contacts), -max(separation, 0)/dt for the others (speculative), optional Coulomb friction
  /// (disc clamp), manifolds solved as exact blocks; then each contact of a bouncing island gets e times its
  /// compression impulse (a single contact leaves at -e v_n; multi-contact impacts never gain energy for e <=
  /// 1, which Newton's per-contact law -e v_n inside the LCP does not guarantee). Baumgarte raises the target
  /// to beta max(0, -separation - slop)/dt; split impulse solves that push as a separate pseudo-velocity LCP
  /// and moves the poses by it. Modifies velocities (and poses for split impulse).
  /// `accelerations`, one per body (or empty), is what accelerates the bodies besides their contacts
  /// (gravity, loads, frame): the split-impulse projection's work against it, and the held wrench's work
  /// since the last resolve (CollisionBody::held, cleared here), are taken from the island's kinetic
  /// energy where the island has it (ContactSolver::pay_contact_work).
  SolveReport resolve(std::span<CollisionBody> bodies, std::span<const Contact> contacts, double dt_s,
                      std::span<const BodyAcceleration> accelerations = {}) const;

  /// Contact forces that hold resting contacts over the next step dt_s, called after resolve. A contact is
  /// resting when it touches (separation <= 0) and its normal velocity, `bodies` as resolve left them, would
  /// not open it past the slop within the step (<= slop/dt). Over those contacts: the least normal forces
  /// >= 0 (Coulomb friction within the disc) under which no contact point accelerates into the other body,
  /// given `accelerations` (one per body). That is resolve's LCP with accelerations for velocities, no
  /// restitution and no stabilisation: Baraff's resting-contact problem, with its terms in the velocities
  /// (centripetal, normal turning): a pair the motion parts needs less force, a body carried round by a
  /// spinning host gets the centripetal force that keeps it on the wall. The forces are chosen to do no work
  /// over the step (the .cpp says how): an opening pair comes back only to its starting separation, friction
  /// stops a slip within the step and never pushes along it, and on a slipping contact the velocity terms
  /// only lower the force. The wrench turns with the host over the step (BodyWrench).
  /// Without it, a body pressed against another by a steady acceleration a (a capsule held against its
  /// decelerating host's wall) closes by a dt^2/2 in every step, and the time of impact cuts the steps to
  /// what the skin allows. Writes one wrench per body to `out` (zero for bodies without resting contacts).
  RestingReport resting_forces(std::span<const CollisionBody> bodies, std::span<const Contact> contacts,
                               std::span<const BodyAcceleration> accelerations, double dt_s,
                               std::span<BodyWrench> out) const;

  const ContactSettings& settings() const { return settings_; }
  const ContactMethod& method() const { return method_; }
  std::size_t body_count() const;

 private:
  struct Impl;
  ContactSettings settings_;
  ContactMethod method_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace breakup::engine
