#include "engine/collision.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "engine/collision_geometry.hpp"
#include "engine/collision_solver.hpp"

namespace breakup::engine {

using collision_detail::Shape;
using collision_detail::Triangle;

void advance_pose(CollisionBody& body, double t_s) {
  body.r_BO_O_m += body.v_BO_O_m_s * t_s;
  const double angle = body.omega_B_rad_s.norm() * t_s;  // negative for t_s < 0: the pose t_s ago
  if (angle != 0.0) {
    const Eigen::Quaterniond turn(Eigen::AngleAxisd(angle, body.omega_B_rad_s.normalized()));
    body.q_OB = (body.q_OB * turn).normalized();
  }
}

namespace {
/// Pose of body b relative to body a: x_A = rotation * x_B + translation.
struct RelativePose {
  Mat3 rotation_a = Mat3::Identity();  ///< A components -> O components
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
};

/// The triangle pairs of a body pair that were within `band_m` at one relative pose of b in a
/// (x_A = rotation x_B + translation), with the leaf pair of the trees above each, in traversal order.
/// While b has moved by less than band_m minus some needed band, they include every triangle pair within
/// that needed band.
struct NearPairs {
  std::uint64_t key = 0;  ///< the owner's name for the body pair and query
  bool built = false;
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();
  double band_m = 0.0;
  /// Time of impact only: the entries its walks of the list went through since the last rebuild, how many
  /// of them reached the leaf test (the others were pruned with their node pair), and how many calls in a
  /// row walked the trees instead.
  std::size_t walked = 0;
  std::size_t tested = 0;
  int calls_walking_trees = 0;
  struct Entry {
    std::int32_t node_a, node_b, triangle_a, triangle_b;
  };
  std::vector<Entry> entries;
};

/// A body pair of the last contact search, in time_of_impact's convention (frame body a = the larger;
/// entries keyed i_a * triangles_b + j_b, sorted), with the relative pose its distances were measured at.
struct SearchedPair {
  std::size_t a = 0;
  std::size_t b = 0;
  RelativePose pose;
  std::size_t begin = 0;  ///< first entry in the world's searched_touching
  std::size_t end = 0;
};
}  // namespace

struct CollisionWorld::Impl {
  std::vector<Shape> shapes;
  std::vector<BodySolid> solids;  ///< per body: its closed component solids (none: no deep contacts)
  mutable collision_detail::PosedShape posed_b;
  mutable std::vector<std::array<std::int32_t, 2>> stack;
  mutable std::vector<std::int32_t> node_stack;  ///< point_distance_m's scratch
  mutable std::vector<Contact> candidates;
  mutable std::vector<Contact> ghosts;  ///< find_contacts: a pair's ghost contacts, used when it has no other
  mutable std::vector<int> cluster_of;
  mutable std::vector<int> cluster_seed;
  mutable std::vector<std::pair<std::uint64_t, double>> touching;  ///< (triangle pair key, distance at t = 0)
  /// time_of_impact's advancement: triangle pairs (a, b) not yet clear to the horizon, and node pairs
  /// pruned only for the advance found so far (this iteration's and the next's).
  mutable std::vector<std::array<std::int32_t, 2>> active_pairs, next_active_pairs;
  mutable std::vector<std::array<std::int32_t, 2>> deferred_nodes, next_deferred_nodes;
  /// The last find_contacts' triangle pairs within the contact band: time_of_impact's touching list while
  /// the relative pose has hardly moved.
  mutable std::vector<SearchedPair> searched_pairs;
  mutable std::vector<std::pair<std::uint64_t, double>> searched_touching;
  mutable collision_detail::ContactSolver solver;
  mutable std::vector<Contact> resting;  ///< resting_forces: the resting contacts
  mutable std::vector<CollisionBody>
      accelerating;  ///< resting_forces: bodies with accelerations as velocities
  mutable std::vector<double> least_acceleration;  ///< resting_forces: per resting contact [m/s^2]
  mutable std::vector<collision_detail::ContactSolver::FrictionTarget>
      friction_targets;           ///< resting_forces: per resting contact (accelerations: m/s^2, O axes)
  mutable std::vector<int> host;  ///< resting_forces: per body, the body its wrench turns with
  /// Per body pair and query (time of impact, contact search): the triangle pairs near at the last rebuild.
  mutable std::vector<NearPairs> near_pairs;
  NearPairs& near(std::size_t a, std::size_t b, bool for_contacts) const {
    const std::uint64_t key = ((static_cast<std::uint64_t>(a) << 32) + b) * 2 + (for_contacts ? 1 : 0);
    for (auto& entry : near_pairs) {
      if (entry.key == key) return entry;
    }
    near_pairs.emplace_back().key = key;  // its entries grow to what the pair needs, then stay
    return near_pairs.back();
  }
};

CollisionWorld::CollisionWorld(const ContactSettings& settings, const ContactMethod& method)
    : settings_(settings), method_(method), impl_(std::make_unique<Impl>()) {
  impl_->candidates.reserve(settings.max_candidates);
  impl_->ghosts.reserve(settings.max_candidates);
  impl_->cluster_of.reserve(settings.max_candidates);
  impl_->cluster_seed.reserve(settings.max_candidates);
  impl_->touching.reserve(settings.max_candidates);
  impl_->searched_touching.reserve(settings.max_candidates);
  impl_->searched_pairs.reserve(64);
  impl_->near_pairs.reserve(64);
  impl_->solver.reserve(settings.max_contacts, 0);
}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

std::size_t CollisionWorld::body_count() const {
  return impl_->shapes.size();
}

int CollisionWorld::add_body(const TriangleMesh& collision_mesh_B, const BodySolid* solid_B) {
  impl_->shapes.push_back(collision_detail::build_shape(collision_mesh_B, settings_.internal_edge_angle_rad));
  impl_->solids.push_back(solid_B != nullptr ? *solid_B : BodySolid{});
  int deepest = 0;
  for (const Shape& shape : impl_->shapes) deepest = std::max(deepest, shape.depth);
  impl_->stack.resize(static_cast<std::size_t>(4 * deepest + 4));
  impl_->posed_b.reserve(impl_->shapes.back());
  impl_->solver.reserve(settings_.max_contacts, impl_->shapes.size());
  return static_cast<int>(impl_->shapes.size()) - 1;
}

namespace {

/// [m] triangle distance at or below which two triangles of a body pair of shape `sa` meet: rounding of
/// coordinates of that size, not a gap (the closest points then give no direction).
double meeting_distance_m(const Shape& sa) {
  return 1e-12 * (1.0 + sa.bounding_radius_m);
}

/// [m] triangle distance at or below which two triangles touch without a direction between them: 1 % of the
/// skin. Below it the closest points' direction is rounding: poses come from ECEF coordinates (6.4e6 m,
/// steps of 1e-9 m), and a flush cut's faces, placed from rounded case dimensions, are µm apart: a
/// direction taken from such a distance is noise (two flush cubes would get 45-degree seam normals).
double touching_distance_m(const Shape& sa, double skin_m) {
  return std::max(meeting_distance_m(sa), 0.01 * skin_m);
}

RelativePose relative_pose(const CollisionBody& a, const CollisionBody& b) {
  RelativePose pose;
  pose.rotation_a = a.q_OB.toRotationMatrix();
  pose.rotation = pose.rotation_a.transpose() * b.q_OB.toRotationMatrix();
  pose.translation = pose.rotation_a.transpose() * (b.r_BO_O_m - a.r_BO_O_m);
  return pose;
}

bool can_interact(const CollisionBody& a, const CollisionBody& b) {
  const auto movable = [](const CollisionBody& body) {
    return body.inverse_mass_1_kg > 0.0 || !body.inverse_inertia_B.isZero(0.0);
  };
  return a.enabled && b.enabled && (movable(a) || movable(b));
}

/// Relative motion of b seen from a over one conservative-advancement iteration, in A components at its
/// start. Two descriptions, each giving valid bounds: in O (both bodies translate and spin about their
/// centres of mass) and in A's rotating frame (A at rest, b's centre moving at frame_velocity and b spinning
/// at frame_omega). The second is the tight one for a body inside a tumbling host: a wall point 3 m from the
/// host's centre moves at 5 m/s in O at 1.7 rad/s, while a capsule carried along barely moves relative to it.
struct RelativeMotion {
  Vec3 velocity = Vec3::Zero();        ///< [m/s] v_b - v_a
  Vec3 omega_a = Vec3::Zero();         ///< [rad/s] a's inertial rate; constant in O and in A (advance_pose)
  Vec3 omega_b = Vec3::Zero();         ///< [rad/s] b's inertial rate
  Vec3 centre_b = Vec3::Zero();        ///< [m] b's centre of mass in A
  Vec3 frame_velocity = Vec3::Zero();  ///< [m/s] d(centre_b)/dt in A: velocity - omega_a x centre_b
  Vec3 frame_omega = Vec3::Zero();     ///< [rad/s] b's rate relative to A: omega_b - omega_a
  double frame_drift_m_s2 = 0.0;       ///< [m/s^2] bound on |d(frame_velocity)/dt| over the advance
  double speed = 0.0;                  ///< [m/s] |velocity|
  double frame_speed = 0.0;            ///< [m/s] |frame_velocity|
  double spin_a = 0.0;                 ///< [rad/s] |omega_a|
  double spin_b = 0.0;                 ///< [rad/s] |omega_b|
  double frame_spin = 0.0;             ///< [rad/s] |frame_omega|
};

/// The motion of b relative to a at the current poses, for advances up to `horizon_s`.
RelativeMotion relative_motion(const CollisionBody& a, const CollisionBody& b, const RelativePose& pose,
                               double horizon_s) {
  RelativeMotion motion;
  motion.velocity = pose.rotation_a.transpose() * (b.v_BO_O_m_s - a.v_BO_O_m_s);
  motion.omega_a = a.omega_B_rad_s;
  motion.omega_b = pose.rotation * b.omega_B_rad_s;
  motion.centre_b = pose.translation;
  motion.frame_velocity = motion.velocity - motion.omega_a.cross(motion.centre_b);
  motion.frame_omega = motion.omega_b - motion.omega_a;
  // In A, with u = R_a^T dv (fixed in O, turning at -omega_a in A) and c = centre_b,
  // d(frame_velocity)/dt = D = -omega_a x (u + frame_velocity) = -2 omega_a x u + omega_a x (omega_a x c).
  // Two bounds on |D| over the advance, the smaller kept:
  //  - term by term: 2 |omega_a| |dv| + |omega_a|^2 |c|, with |c| growing by at most |dv| per second;
  //  - D now plus its change: dD/dt = 2 omega_a x (omega_a x u) + omega_a x (omega_a x frame_velocity), so
  //    |dD/dt| <= 3 |omega_a|^2 |dv| + |omega_a|^3 |c|. Tight where b rides along with A (u ~ omega_a x c,
  //    the centrifugal and Coriolis terms then partly cancel): a capsule resting on a tumbling bay's wall,
  //    which the first bound would see drifting off at three times its centripetal acceleration.
  const double spin_a = motion.omega_a.norm();
  const double speed = motion.velocity.norm();
  const double farthest_m = motion.centre_b.norm() + speed * horizon_s;  // [m] bound on |c| over the advance
  const double term_by_term = spin_a * (2.0 * speed + spin_a * farthest_m);
  const Vec3 drift_now = -motion.omega_a.cross(motion.velocity + motion.frame_velocity);
  const double from_now =
      drift_now.norm() + horizon_s * spin_a * spin_a * (3.0 * speed + spin_a * farthest_m);
  motion.frame_drift_m_s2 = std::min(term_by_term, from_now);
  motion.speed = speed;
  motion.frame_speed = motion.frame_velocity.norm();
  motion.spin_a = spin_a;
  motion.spin_b = motion.omega_b.norm();
  motion.frame_spin = motion.frame_omega.norm();
  return motion;
}

/// b's pose and motion relative to a once both have moved on by t_s from a0 and b0 (advance_pose), with
/// bounds for advances up to horizon_s from the start.
std::pair<RelativePose, RelativeMotion> relative_state_at(const CollisionBody& a0, const CollisionBody& b0,
                                                          double t_s, double horizon_s) {
  CollisionBody a = a0;
  CollisionBody b = b0;
  advance_pose(a, t_s);
  advance_pose(b, t_s);
  const RelativePose pose = relative_pose(a, b);
  return {pose, relative_motion(a, b, pose, horizon_s - t_s)};
}

/// [m/s] bound on how fast a point of b within `radius_b_m` of its centre can approach a point of a within
/// `radius_a_m` of a's centre over an advance of up to `advance_s`: the smaller of the bounds in O and in A.
double approach_speed_bound(const RelativeMotion& motion, double radius_a_m, double radius_b_m,
                            double advance_s) {
  const double in_o = motion.speed + motion.spin_a * radius_a_m + motion.spin_b * radius_b_m;
  const double in_a =
      motion.frame_speed + motion.frame_drift_m_s2 * advance_s + motion.frame_spin * radius_b_m;
  return std::min(in_o, in_a);
}

/// [s] time for a gap of `room_m` to close at a speed of at most initial + growth tau (m/s, m/s^2):
/// room = initial tau + growth tau^2 / 2, solved in the form that stays accurate for growth -> 0.
double time_to_close(double room_m, double initial_m_s, double growth_m_s2) {
  const double root = std::sqrt(initial_m_s * initial_m_s + 2.0 * growth_m_s2 * room_m);
  const double denominator = initial_m_s + root;
  return denominator > 0.0 ? 2.0 * room_m / denominator : std::numeric_limits<double>::infinity();
}

/// [m/s] largest |p.lever| over the vertices p of triangle t about `centre`: the spin's share of a speed
/// along n with lever = n x omega. n.(omega x p) = p.(n x omega) is linear in p, so its extreme over the
/// triangle is at a vertex.
double spin_share(const Triangle& t, const Vec3& centre, const Vec3& lever) {
  double share = 0.0;
  for (const Vec3& vertex : t) share = std::max(share, std::abs((vertex - centre).dot(lever)));
  return share;
}

/// Time for which triangles ta (frame A, about A's centre of mass) and tb (in A components) stay farther
/// apart than `target_m` along `direction` (unit, or zero for none: 0): the time the gap along it needs
/// to close to the target; 0 when it is already within. The gap along any direction bounds the distance of
/// the two convex triangles from below, so the largest over several directions is safe too (the caller
/// takes the closest-point direction and the two face normals). Four bounds on its closing speed, each
/// valid over the whole advance; the longest time is kept:
///  - n fixed in O: n.v + |n x omega| r per body (constant); or n.v + the vertices' spin shares, growing as
///    the spin turns the vertices by at most |omega| r per second (growth |n x omega| |omega| r);
///  - n fixed in A (A at rest): n.frame_velocity + |frame_omega| r_b, growing by the frame drift; or the
///    spin share of b's vertices for frame_omega, whose growth also counts frame_omega turning in A at
///    |omega_a|: r_b |frame_omega| (|frame_omega| + |omega_a|).
/// Stops at the first bound that reaches `enough_s` (the caller's horizon): beyond it the value is not used.
double safe_time_along(const Triangle& ta, const Triangle& tb, const Vec3& direction, double radius_a_m,
                       double radius_b_m, const RelativeMotion& motion, double target_m, double enough_s) {
  if (direction.squaredNorm() == 0.0) return 0.0;
  double min_a = std::numeric_limits<double>::infinity();
  double max_a = -min_a;
  double min_b = min_a;
  double max_b = -min_a;
  for (int k = 0; k < 3; ++k) {
    const double pa = direction.dot(ta[static_cast<std::size_t>(k)]);
    const double pb = direction.dot(tb[static_cast<std::size_t>(k)]);
    min_a = std::min(min_a, pa);
    max_a = std::max(max_a, pa);
    min_b = std::min(min_b, pb);
    max_b = std::max(max_b, pb);
  }
  const double gap_forward = min_b - max_a;  // b ahead of a along +direction
  const double gap_backward = min_a - max_b;
  const double sign = gap_forward >= gap_backward ? 1.0 : -1.0;
  const double gap = std::max(gap_forward, gap_backward);
  if (gap <= target_m) return 0.0;
  const Vec3 n = sign * direction;
  const double room = gap - target_m;
  const Vec3 lever_a = n.cross(motion.omega_a);
  const Vec3 lever_b = n.cross(motion.omega_b);
  const Vec3 lever_rel = n.cross(motion.frame_omega);
  const double in_o = -n.dot(motion.velocity);
  const double in_a = -n.dot(motion.frame_velocity);
  // The two bounds without spin shares first: they are the cheap ones.
  double best = std::max(
      {0.0, time_to_close(room, in_o + lever_a.norm() * radius_a_m + lever_b.norm() * radius_b_m, 0.0),
       time_to_close(room, in_a + motion.frame_spin * radius_b_m, motion.frame_drift_m_s2)});
  if (best >= enough_s) return best;
  best = std::max(
      best, time_to_close(
                room, in_o + spin_share(ta, Vec3::Zero(), lever_a) + spin_share(tb, motion.centre_b, lever_b),
                lever_a.norm() * motion.spin_a * radius_a_m + lever_b.norm() * motion.spin_b * radius_b_m));
  if (best >= enough_s) return best;
  return std::max(best, time_to_close(room, in_a + spin_share(tb, motion.centre_b, lever_rel),
                                      motion.frame_drift_m_s2 + radius_b_m * motion.frame_spin *
                                                                    (motion.frame_spin + motion.spin_a)));
}

/// Triangle i of shape a and triangle j of b posed in a's frame, with their face normals there.
struct PosedPair {
  const Triangle& a;
  const Vec3& normal_a;
  const Triangle& b;
  const Vec3& normal_b;
};
PosedPair posed_pair(const Shape& sa, collision_detail::PosedShape& posed_b, std::int32_t i, std::int32_t j) {
  const Vec3* normal_b = nullptr;
  const Triangle& tb = posed_b.triangle(static_cast<std::size_t>(j), normal_b);
  const auto si = static_cast<std::size_t>(i);
  return {sa.triangles[si], sa.normals[si], tb, *normal_b};
}

/// Lower bound on the distance of triangles ta and tb from their planes: the gap between one triangle's
/// plane and the other's vertices when all lie on one side (0 otherwise). Three dot products per side,
/// against the exact distance's 6 point-triangle and 9 segment-segment tests.
double plane_gap(const Triangle& ta, const Vec3& normal_a, const Triangle& tb, const Vec3& normal_b) {
  const auto side_gap = [](const Triangle& plane, const Vec3& normal, const Triangle& other) {
    const double d0 = normal.dot(other[0] - plane[0]);
    const double d1 = normal.dot(other[1] - plane[0]);
    const double d2 = normal.dot(other[2] - plane[0]);
    return std::max({0.0, std::min({d0, d1, d2}), -std::max({d0, d1, d2})});
  };
  return std::max(side_gap(ta, normal_a, tb), side_gap(tb, normal_b, ta));
}

/// Body-level advances of time_of_impact per body pair (bounding sphere against the other's triangles) before
/// the triangle pairs take over: each closes the gap by a fraction, so that a few cover what they can.
constexpr int kSphereAdvances = 4;

/// [m] how much farther than needed the near triangle pairs of a body pair reach when rebuilt: room for
/// the relative pose to move over the next steps before the next rebuild.
double near_fat_m(double contact_band_m) {
  return 3.0 * contact_band_m;
}

/// [m] bound on how far any point of b (within its bounding radius of its centre) moves in A when b's pose
/// in A changes from (rotation_0, translation_0) to (rotation, translation): |dt| + |dR|_2 r_b, where for
/// a difference of two rotations |dR|_2 = |dR|_F / sqrt(2); plus rounding.
double point_drift_m(const Shape& sb, const Mat3& rotation_0, const Vec3& translation_0, const Mat3& rotation,
                     const Vec3& translation) {
  return (translation - translation_0).norm() +
         0.7072 * (rotation - rotation_0).norm() * sb.bounding_radius_m +
         1e-12 * (1.0 + sb.bounding_radius_m + translation.norm());
}

/// Visits the triangle pairs that traverse(sa, sb, ...) visits and that are within `needed_band_m`, in the
/// same order, with the same pruning by `visit` at their leaf pairs: from `near` while it still holds every
/// triangle pair within needed_band_m at this pose; otherwise first rebuilt for `build_band_m` (>= needed)
/// plus `fat_m`, kept for the next calls. A rebuild that would hold more than `capacity` pairs (bodies
/// sweeping far within the horizon, not resting on each other), and every call with `use_near` false, is a
/// plain traversal. With `count_tests`, a walk of the list adds its entries and those that reached `leaf`
/// to near.walked and near.tested. Equivalent
/// to traverse when `visit` accepts no pair farther than needed_band_m and no child of a pair it rejected
/// earlier in the traversal (a test lower_bound < threshold whose threshold shrinks with the nodes' radii and
/// as the traversal goes on), and `leaf` changes no answer for pairs farther than needed_band_m (up to
/// rounding; counters may differ).
/// `edge_axes_everywhere` false tests a rebuild's edge axes only on pairs that no face plane separates.
/// `reuse` false is the plain traversal (the reference). Returns whether the near pairs held.
template <class Visit, class Leaf>
bool traverse_near(NearPairs& near, const Shape& sa, const Shape& sb, const RelativePose& pose,
                   double needed_band_m, double build_band_m, double fat_m, std::size_t capacity, bool reuse,
                   bool use_near, bool count_tests, bool edge_axes_everywhere,
                   std::vector<std::array<std::int32_t, 2>>& stack, collision_detail::PosedShape& posed_b,
                   Visit&& visit, Leaf&& leaf) {
  if (!reuse || !use_near) {
    collision_detail::traverse(sa, sb, pose.rotation, pose.translation, stack, posed_b, visit, leaf);
    return false;
  }
  const bool holds = near.built && needed_band_m + point_drift_m(sb, near.rotation, near.translation,
                                                                 pose.rotation, pose.translation) <=
                                       near.band_m;
  if (holds) {
    posed_b.begin(sb, pose.rotation, pose.translation);
  } else {
    near.built = true;
    near.walked = 0;
    near.tested = 0;
    near.rotation = pose.rotation;
    near.translation = pose.translation;
    const double band_m = std::max(needed_band_m, build_band_m) + fat_m;
    near.band_m = band_m;
    near.entries.clear();
    bool full = false;
    collision_detail::traverse_nodes(
        sa, sb, pose.rotation, pose.translation, stack, posed_b,
        [&](const auto&, const auto&, double lower_bound) { return !full && lower_bound <= band_m; },
        [&](std::int32_t ia, std::int32_t ib) {
          const auto& na = sa.nodes[static_cast<std::size_t>(ia)];
          const auto& nb = sb.nodes[static_cast<std::size_t>(ib)];
          for (std::int32_t i = na.first; i < na.first + na.count; ++i) {
            for (std::int32_t j = nb.first; j < nb.first + nb.count; ++j) {
              const auto [ta, normal_a, tb, normal_b] = posed_pair(sa, posed_b, i, j);
              // The edge axes reject far pairs here, once per rebuild; the contact search then goes from
              // the plane gap straight to the exact distance. The time of impact's lists, rebuilt at
              // nearly every call while a body moves about (capsule in bay), test them only where the
              // face planes do not separate the pair (flush faces): elsewhere they cost more than they
              // save (docs/physics-notes.md §1; costs: tests/benchmarks/results/multibody_bench.csv).
              const double gap_m = plane_gap(ta, normal_a, tb, normal_b);
              if (gap_m > band_m) continue;
              if ((edge_axes_everywhere || gap_m == 0.0) &&
                  collision_detail::edge_axes_separate(ta, tb, band_m))
                continue;
              if (near.entries.size() == capacity) {
                full = true;
                return;
              }
              near.entries.push_back({ia, ib, i, j});
            }
          }
        });
    if (full) {
      near.built = false;
      near.entries.clear();
      collision_detail::traverse(sa, sb, pose.rotation, pose.translation, stack, posed_b, visit, leaf);
      return false;
    }
  }
  std::int32_t node_a = -1;
  std::int32_t node_b = -1;
  bool accepted = false;
  std::size_t tested = 0;  // counted here, not in `leaf`: a counter captured there slowed the nominal run 8 %
  for (const NearPairs::Entry& entry : near.entries) {
    if (entry.node_a != node_a || entry.node_b != node_b) {
      node_a = entry.node_a;
      node_b = entry.node_b;
      accepted = visit(
          sa.nodes[static_cast<std::size_t>(node_a)], sb.nodes[static_cast<std::size_t>(node_b)],
          posed_b.box_distance(sa.nodes[static_cast<std::size_t>(node_a)], static_cast<std::size_t>(node_b)));
    }
    if (accepted) {
      ++tested;
      leaf(entry.triangle_a, entry.triangle_b);
    }
  }
  if (count_tests) {
    near.walked += near.entries.size();
    near.tested += tested;
  }
  return holds;
}

/// The triangle pairs within `band_m` now, sorted by key i * (triangles of b) + j, with their distance, found
/// by traverse_near (`near` rebuilt, when needed, for `build_band_m`; a plain traversal unless `use_near`).
/// Returns false when the capacity is exceeded.
bool touching_pairs(const Shape& sa, const Shape& sb, const RelativePose& pose, double band_m,
                    NearPairs& near, double build_band_m, std::size_t capacity, bool reuse, bool use_near,
                    int& near_reused, std::vector<std::array<std::int32_t, 2>>& stack,
                    collision_detail::PosedShape& posed_b,
                    std::vector<std::pair<std::uint64_t, double>>& touching) {
  touching.clear();
  bool fits = true;
  near_reused += traverse_near(
      near, sa, sb, pose, band_m, build_band_m, near_fat_m(band_m), capacity, reuse, use_near, false, false,
      stack, posed_b, [&](const auto&, const auto&, double lower_bound) { return lower_bound <= band_m; },
      [&](std::int32_t i, std::int32_t j) {
        const auto [ta, normal_a, tb, normal_b] = posed_pair(sa, posed_b, i, j);
        if (plane_gap(ta, normal_a, tb, normal_b) > band_m) return;
        const double d = collision_detail::triangle_distance(ta, tb).distance_m;
        if (d > band_m) return;
        if (touching.size() == touching.capacity()) {
          fits = false;
          return;
        }
        touching.emplace_back(
            static_cast<std::uint64_t>(i) * sb.triangles.size() + static_cast<std::uint64_t>(j), d);
      });
  std::sort(touching.begin(), touching.end());
  return fits;
}

/// The touching list of body pair (a, b) from the last find_contacts, if their relative pose has moved by
/// at most `max_drift_m` since (split-impulse projection, rounding): every point of b then lies within the
/// drift of where it was, and so does each triangle distance. A pair keeps its searched distance where the
/// drift cannot change what time_of_impact makes of it: deep by more than the drift, or farther than the
/// skin by more (its target is then skin/2 either way); any other is measured again. Pairs within the
/// band at the search but just beyond it now count as touching (they have their contacts), pairs beyond
/// it at the search but up to the drift inside it now as free (stopped at the band).
bool reuse_searched_pairs(std::span<const SearchedPair> pairs,
                          const std::vector<std::pair<std::uint64_t, double>>& entries, std::size_t a,
                          std::size_t b, const Shape& sa, const Shape& sb, const RelativePose& pose_now,
                          double deep_m, double skin_m, double max_drift_m,
                          std::vector<std::pair<std::uint64_t, double>>& touching) {
  const auto searched =
      std::find_if(pairs.begin(), pairs.end(), [&](const SearchedPair& p) { return p.a == a && p.b == b; });
  if (searched == pairs.end()) return false;
  // |dR|_F, not point_drift_m's |dR|_2: the tighter bound reuses more often, but it put the nominal ATV-3
  // run on a path with more steps and more time (tests/benchmarks/results/atv3_nominal.csv).
  const double drift_m = (pose_now.translation - searched->pose.translation).norm() +
                         (pose_now.rotation - searched->pose.rotation).norm() * sb.bounding_radius_m +
                         meeting_distance_m(sa);
  if (drift_m > max_drift_m) return false;
  touching.assign(entries.begin() + static_cast<std::ptrdiff_t>(searched->begin),
                  entries.begin() + static_cast<std::ptrdiff_t>(searched->end));
  for (auto& [key, distance_m] : touching) {
    if (distance_m + drift_m <= deep_m) continue;
    if (distance_m - drift_m > deep_m && distance_m - drift_m >= skin_m) continue;
    const Triangle& tb = sb.triangles[key % sb.triangles.size()];
    const Triangle posed{pose_now.rotation * tb[0] + pose_now.translation,
                         pose_now.rotation * tb[1] + pose_now.translation,
                         pose_now.rotation * tb[2] + pose_now.translation};
    distance_m =
        collision_detail::triangle_distance(sa.triangles[key / sb.triangles.size()], posed).distance_m;
  }
  return true;
}

}  // namespace

double frame_drift_bound_m_s2(const CollisionBody& a, const CollisionBody& b, double horizon_s) {
  return relative_motion(a, b, relative_pose(a, b), horizon_s).frame_drift_m_s2;
}

ToiResult CollisionWorld::time_of_impact(std::span<const CollisionBody> bodies, double dt_s) const {
  ToiResult result;
  result.time_s = dt_s;
  const double contact_band_m = settings_.skin_m + settings_.margin_m;
  const std::size_t n = std::min(bodies.size(), impl_->shapes.size());
  for (std::size_t ia = 0; ia < n; ++ia) {
    for (std::size_t ib = ia + 1; ib < n; ++ib) {
      if (!can_interact(bodies[ia], bodies[ib])) continue;
      // The larger body is the frame body A: the rotating-frame bounds (RelativeMotion) are tight for a
      // small body carried by a tumbling host, and loose the other way round.
      const bool swap = impl_->shapes[ib].bounding_radius_m > impl_->shapes[ia].bounding_radius_m;
      const CollisionBody& a0 = bodies[swap ? ib : ia];
      const CollisionBody& b0 = bodies[swap ? ia : ib];
      const Shape& sa = impl_->shapes[swap ? ib : ia];
      const Shape& sb = impl_->shapes[swap ? ia : ib];
      if (sa.triangles.empty() || sb.triangles.empty()) continue;
      const double horizon_s = result.time_s;  // only impacts earlier than the best so far matter
      // Bounding spheres about the centres of mass contain the bodies whatever their attitude: only the
      // centres' relative speed closes their gap.
      const double centre_speed_m_s = (b0.v_BO_O_m_s - a0.v_BO_O_m_s).norm();
      const double centre_gap =
          (b0.r_BO_O_m - a0.r_BO_O_m).norm() - sa.bounding_radius_m - sb.bounding_radius_m - contact_band_m;
      if (centre_gap > centre_speed_m_s * horizon_s) continue;
      ++result.pairs_tested;
      // Triangle pairs separated by more than the band now are stopped when they reach the band
      // [skin + m/2, skin + 3m/4]. Pairs within the band now (touching features, kept apart by their
      // contacts) are stopped only before they come closer than 3/4 of min(skin, their distance now).
      const double free_target_m = settings_.skin_m + 0.5 * settings_.margin_m;
      const double free_tolerance_m = 0.25 * settings_.margin_m;
      // Triangles that meet have no distance to advance on.
      const double deep_m = touching_distance_m(sa, settings_.skin_m);
      auto& touching = impl_->touching;
      const RelativePose pose_now = relative_pose(a0, b0);
      NearPairs& near = impl_->near(swap ? ib : ia, swap ? ia : ib, false);
      // [m] farthest apart a triangle pair can be and still matter from the pose at t over what remains of
      // the horizon: the free target (the largest; touching pairs have smaller ones) plus the most any pair
      // can close. A pair farther apart has a safe time covering the horizon, so it can neither stop nor
      // shorten the advance: the near pairs must reach that far.
      const auto reach_m = [&](const RelativeMotion& motion, double remaining_s) {
        return free_target_m +
               approach_speed_bound(motion, sa.nodes[0].max_radius_m, sb.nodes[0].max_radius_m, remaining_s) *
                   remaining_s;
      };
      // Body-level advance first. b lies within its bounding sphere about its centre of mass, which turns
      // into itself; in A's frame (A at rest) the centre moves at frame_velocity, which changes by at most
      // the frame drift. While that sphere stays farther than the free target from every triangle of A, no
      // triangle pair comes within its target (touching pairs have smaller ones, and there are none while
      // the sphere is clear by the contact band). A capsule flying clear of a bay's walls so costs a few
      // point-to-mesh queries instead of a walk of every triangle pair within reach.
      double t = 0.0;  // [s] where the triangle-level advance starts
      const auto sphere_clearance_m = [&](const RelativePose& pose, double beyond_m) {
        return collision_detail::point_distance_m(sa, pose.translation, sb.bounding_radius_m + beyond_m,
                                                  impl_->node_stack) -
               sb.bounding_radius_m;
      };
      const bool sphere_clear = sphere_clearance_m(pose_now, contact_band_m) > contact_band_m;
      if (sphere_clear) {
        for (int k = 0; k < kSphereAdvances && t < horizon_s; ++k) {
          ++result.iterations;
          const auto [pose, motion] = relative_state_at(a0, b0, t, horizon_s);
          const double remaining_s = horizon_s - t;
          // Beyond this clearance the sphere cannot reach the free target within the horizon.
          const double enough_m = free_target_m + motion.frame_speed * remaining_s +
                                  0.5 * motion.frame_drift_m_s2 * remaining_s * remaining_s;
          const double room_m = sphere_clearance_m(pose, enough_m) - free_target_m;
          if (room_m <= 0.0) break;
          t += time_to_close(room_m, motion.frame_speed, motion.frame_drift_m_s2);
        }
        if (t >= horizon_s) {  // no triangle pair of the two comes within its target
          ++result.sphere_cleared;
          continue;
        }
      }
      // Near pairs pay where the walks test most of their entries: bodies resting on each other. Where a
      // walk prunes most of them with their node pairs (a body moving within reach of a wall: the list
      // reaches as far as it could move within the step), walking the trees costs less (capsule in bay:
      // 1 entry in 8 tested). The list is tried again after kRetryCalls calls without it.
      constexpr int kRetryCalls = 8;
      const bool use_near =
          !near.built || near.calls_walking_trees >= kRetryCalls || 4 * near.tested >= near.walked;
      if (!use_near) {
        ++near.calls_walking_trees;
      } else {
        if (near.calls_walking_trees >= kRetryCalls) near.walked = near.tested = 0;
        near.calls_walking_trees = 0;
      }
      // A sphere clear by the contact band has nothing touching at the start.
      if (sphere_clear) {
        touching.clear();
      } else {
        if (reuse_searched_pairs(impl_->searched_pairs, impl_->searched_touching, swap ? ib : ia,
                                 swap ? ia : ib, sa, sb, pose_now, deep_m, settings_.skin_m,
                                 0.25 * settings_.margin_m, touching)) {
          ++result.touching_reused;
        } else if (!touching_pairs(sa, sb, pose_now, contact_band_m, near,
                                   reach_m(relative_motion(a0, b0, pose_now, horizon_s), horizon_s),
                                   settings_.max_candidates, method_.reuse_near_pairs, use_near,
                                   result.near_reused, impl_->stack, impl_->posed_b, touching)) {
          result.overflow = true;
        }
      }
      if (std::any_of(touching.begin(), touching.end(), [&](const auto& e) { return e.second <= deep_m; })) {
        ++result.deep_pairs;  // some triangles already meet: those pairs have no distance to advance on
      }
      double least_target_m = free_target_m;
      for (const auto& entry : touching) {
        if (entry.second > deep_m)
          least_target_m = std::min(least_target_m, 0.5 * std::min(settings_.skin_m, entry.second));
      }
      // Conservative advancement. A triangle pair whose safe time from some pose covers the horizon stays
      // clear to the horizon from any later pose, and so does a node pair whose bound covers it: only the
      // rest is tested again. The first iteration walks the trees (or the near pairs); the later ones test
      // the triangle pairs not yet clear (`active`) and walk below the node pairs that were pruned only
      // for the advance found so far, not for the horizon (`deferred`).
      auto& active = impl_->active_pairs;
      auto& next_active = impl_->next_active_pairs;
      auto& deferred = impl_->deferred_nodes;
      auto& next_deferred = impl_->next_deferred_nodes;
      active.clear();
      deferred.clear();
      bool capped = false;
      for (int iteration = 0;; ++iteration) {
        if (iteration == settings_.max_toi_iterations) {
          capped = true;
          break;
        }
        ++result.iterations;
        const auto [pose, motion] = relative_state_at(a0, b0, t, horizon_s);
        const double enough_s = horizon_s - t;
        double advance_s = enough_s;
        bool hit = false;
        double hit_distance = 0.0;
        // [s] how long triangles i of A and j of B stay clear of their target from `pose` (>= enough_s:
        // to the horizon); flags a hit when they are at it now.
        const auto safe_time_of_pair = [&](std::int32_t i, std::int32_t j) {
          const auto si = static_cast<std::size_t>(i);
          const auto sj = static_cast<std::size_t>(j);
          const auto [ta, normal_a, tb, normal_b] = posed_pair(sa, impl_->posed_b, i, j);
          const double radius_a_m = sa.max_radius_m[si];
          const double radius_b_m = sb.max_radius_m[sj];
          const auto safe_along = [&](const Vec3& direction, double target_m) {
            return safe_time_along(ta, tb, direction, radius_a_m, radius_b_m, motion, target_m, enough_s);
          };
          // The face normals bound the safe time from below; with the free target first, the largest (a
          // touching pair's smaller target only lengthens the time). When that covers the horizon the pair
          // can neither hit nor shorten the advance: no touching lookup, no exact distance.
          double bound = safe_along(normal_a, free_target_m);
          if (bound >= enough_s) return bound;
          bound = std::max(bound, safe_along(normal_b, free_target_m));
          if (bound >= enough_s) return bound;
          double target_m = free_target_m;
          double tolerance_m = free_tolerance_m;
          const std::uint64_t key =
              static_cast<std::uint64_t>(i) * sb.triangles.size() + static_cast<std::uint64_t>(j);
          const auto found = std::lower_bound(touching.begin(), touching.end(), std::make_pair(key, -1.0));
          if (found != touching.end() && found->first == key) {
            if (found->second <= deep_m) return std::numeric_limits<double>::infinity();
            target_m = 0.5 * std::min(settings_.skin_m, found->second);
            tolerance_m = 0.5 * target_m;
            bound = std::max(safe_along(normal_a, target_m), safe_along(normal_b, target_m));
            if (bound >= enough_s) return bound;
          }
          // Triangles crossing each other's planes (no face-normal gap): an edge-edge direction may still
          // keep them farther apart than the target plus the most the pair can close within the horizon.
          // Where a face plane does separate them, the edge axes rarely prove more.
          if (bound == 0.0 &&
              collision_detail::edge_axes_separate(
                  ta, tb,
                  target_m + approach_speed_bound(motion, radius_a_m, radius_b_m, enough_s) * enough_s))
            return std::numeric_limits<double>::infinity();
          ++result.triangle_tests;
          const auto closest = collision_detail::triangle_distance(ta, tb);
          const double safe =
              closest.distance_m > 0.0
                  ? std::max(bound, safe_along((closest.on_b - closest.on_a) / closest.distance_m, target_m))
                  : bound;
          if (closest.distance_m <= target_m + tolerance_m && safe < enough_s) {
            hit = true;
            hit_distance = closest.distance_m;
          }
          return safe;
        };
        next_active.clear();
        next_deferred.clear();
        const auto visit = [&](const collision_detail::BvhNode& na, const collision_detail::BvhNode& nb,
                               double lower_bound) {
          if (hit) return false;
          const double gap_m = lower_bound - least_target_m;
          const auto closing_m = [&](double over_s) {
            return approach_speed_bound(motion, na.max_radius_m, nb.max_radius_m, over_s) * over_s;
          };
          if (gap_m < closing_m(advance_s)) return true;
          if (advance_s < enough_s && gap_m < closing_m(enough_s)) {
            next_deferred.push_back({static_cast<std::int32_t>(&na - sa.nodes.data()),
                                     static_cast<std::int32_t>(&nb - sb.nodes.data())});
          }
          return false;
        };
        const auto leaf = [&](std::int32_t i, std::int32_t j) {
          if (hit) return;
          const double safe = safe_time_of_pair(i, j);
          if (safe >= enough_s) return;
          next_active.push_back({i, j});
          advance_s = std::min(advance_s, safe);
        };
        if (iteration == 0) {
          const double needed_m = reach_m(motion, enough_s);
          result.near_reused += traverse_near(
              near, sa, sb, pose, needed_m, needed_m, near_fat_m(contact_band_m), settings_.max_candidates,
              method_.reuse_near_pairs, use_near, true, false, impl_->stack, impl_->posed_b, visit, leaf);
        } else {
          impl_->posed_b.begin(sb, pose.rotation, pose.translation);
          result.pairs_retested += active.size();
          result.node_pairs_rewalked += deferred.size();
          for (const auto& [i, j] : active) leaf(i, j);
          for (const auto& start : deferred) {
            if (hit) break;
            collision_detail::traverse_nodes_from(sa, sb, start, impl_->stack, impl_->posed_b, visit,
                                                  collision_detail::each_triangle_pair(sa, sb, leaf));
          }
        }
        std::swap(active, next_active);
        std::swap(deferred, next_deferred);
        if (hit) {
          if (t < result.time_s) {
            result.time_s = t;
            result.body_a = static_cast<int>(ia);
            result.body_b = static_cast<int>(ib);
            result.separation_m = hit_distance - settings_.skin_m;
          }
          break;
        }
        t += advance_s;
        if (t >= horizon_s) break;
      }
      if (capped && t < result.time_s) {
        result.iteration_cap_hit = true;
        result.time_s = t;  // safe: conservative advancement never passes an impact
        result.body_a = static_cast<int>(ia);
        result.body_b = static_cast<int>(ib);
      }
    }
  }
  return result;
}

ContactReport CollisionWorld::find_contacts(std::span<const CollisionBody> bodies,
                                            std::vector<Contact>& out) const {
  ContactReport report;
  out.clear();
  const double band_m = settings_.skin_m + settings_.margin_m;
  const double cos_angle = std::cos(settings_.manifold_angle_rad);
  const double cos_internal = std::cos(settings_.internal_edge_angle_rad);
  const std::size_t n = std::min(bodies.size(), impl_->shapes.size());
  auto& candidates = impl_->candidates;
  auto& ghosts = impl_->ghosts;
  auto& cluster_of = impl_->cluster_of;
  auto& seeds = impl_->cluster_seed;
  auto& searched = impl_->searched_touching;
  impl_->searched_pairs.clear();
  searched.clear();
  for (std::size_t ia = 0; ia < n; ++ia) {
    for (std::size_t ib = ia + 1; ib < n; ++ib) {
      const CollisionBody& a = bodies[ia];
      const CollisionBody& b = bodies[ib];
      if (!can_interact(a, b)) continue;
      const Shape& sa = impl_->shapes[ia];
      const Shape& sb = impl_->shapes[ib];
      // [m] below this triangle distance the closest points give no direction (the triangles meet).
      const double rounding_m = touching_distance_m(sa, settings_.skin_m);
      if (sa.triangles.empty() || sb.triangles.empty()) continue;
      if ((b.r_BO_O_m - a.r_BO_O_m).norm() > sa.bounding_radius_m + sb.bounding_radius_m + band_m) continue;
      const RelativePose pose = relative_pose(a, b);
      candidates.clear();
      // Crossing triangles give no direction; with both bodies' solids known, the vertices inside give it.
      const bool solids_known = !impl_->solids[ia].pieces.empty() && !impl_->solids[ib].pieces.empty();
      bool crossing = false;
      // The pairs within the band, keyed as time_of_impact keys them (its frame body is the larger).
      const bool swap = sb.bounding_radius_m > sa.bounding_radius_m;
      const std::size_t searched_begin = searched.size();
      bool searched_fits = true;
      report.near_reused += traverse_near(
          impl_->near(ia, ib, true), sa, sb, pose, band_m, band_m, near_fat_m(band_m),
          settings_.max_candidates, method_.reuse_near_pairs, true, false, true, impl_->stack, impl_->posed_b,
          [&](const auto&, const auto&, double lower_bound) { return lower_bound <= band_m; },
          [&](std::int32_t i, std::int32_t j) {
            const auto si = static_cast<std::size_t>(i);
            const auto sj = static_cast<std::size_t>(j);
            const auto [ta, face_normal_a, tb, normal_b] = posed_pair(sa, impl_->posed_b, i, j);
            if (plane_gap(ta, face_normal_a, tb, normal_b) > band_m) return;
            ++report.triangle_tests;
            const auto closest = collision_detail::triangle_distance(ta, tb);
            if (closest.distance_m > band_m) return;
            ++report.candidates;
            if (searched.size() == searched.capacity()) {
              searched_fits = false;
            } else {
              searched.emplace_back(swap ? static_cast<std::uint64_t>(sj) * sa.triangles.size() + si
                                         : static_cast<std::uint64_t>(si) * sb.triangles.size() + sj,
                                    closest.distance_m);
            }
            const auto add = [&](const Vec3& on_a, const Vec3& on_b, double distance_m) {
              Vec3 normal_a;
              bool is_ghost = false;
              Contact::NormalSource source = Contact::NormalSource::face_a;
              if (distance_m > rounding_m) {
                normal_a = (on_b - on_a) / distance_m;
                // Closed solids: a direction from a face's interior into its own body means the triangles
                // have passed each other (parallel faces pressed through by more than the touching distance
                // turn the direction round, and the contact would push them on); the vertices inside give
                // the contacts instead. The same holds on an internal edge or vertex of a flat region (a
                // face's diagonal), where the face normal is the surface's (a rim pressed across a larger
                // face's diagonal).
                const auto on_flat = [](const Vec3& on, const Triangle& t, std::uint8_t features) {
                  return (collision_detail::feature_of(on, t) & features) == 0;
                };
                if (solids_known &&
                    ((on_flat(on_a, ta, sa.features[si]) && normal_a.dot(face_normal_a) < 0.0) ||
                     (on_flat(on_b, tb, sb.features[sj]) && normal_a.dot(normal_b) > 0.0))) {
                  crossing = true;
                  return;
                }
                if (collision_detail::feature_of(on_a, ta) != 0)
                  source = collision_detail::feature_of(on_b, tb) == 0 ? Contact::NormalSource::face_b
                                                                       : Contact::NormalSource::edges;
                // Ghost contact (reference/collision.md §1.1, internal edges): the closest point lies on an
                // internal edge or vertex of a nearly flat region and the direction leans out of the face's
                // normal cone, towards a neighbouring face that is at least as close and gives the true
                // contact. Set aside, not dropped: see below.
                const auto ghost = [&](const Vec3& on, const Triangle& t, std::uint8_t features,
                                       const Vec3& face_normal) {
                  const std::uint8_t at = collision_detail::feature_of(on, t);
                  return at != 0 && (at & features) == 0 &&
                         std::abs(normal_a.dot(face_normal)) < cos_internal;
                };
                is_ghost = ghost(on_a, ta, sa.features[si], face_normal_a) ||
                           ghost(on_b, tb, sb.features[sj], normal_b);
              } else {
                // The triangles touch (a flush cut) or cross: the closest points give no direction. A face
                // pushes a triangle that lies on its outer side (on its plane at a flush cut): opposed end
                // faces push across the cut, and a side face edge-on to the other part's end face is pushed
                // by that end face. Continuing faces side by side (one outward normal, the seam of a cut
                // wall) push nothing: held along their normal, a cut's seams would hold its parts together.
                if (face_normal_a.dot(normal_b) >= cos_angle) return;
                const auto outside = [&](const Triangle& t, const Vec3& normal, const Vec3& on_plane) {
                  return std::all_of(t.begin(), t.end(),
                                     [&](const Vec3& v) { return normal.dot(v - on_plane) >= -rounding_m; });
                };
                if (outside(tb, face_normal_a, ta[0])) {
                  normal_a = face_normal_a;
                } else if (outside(ta, normal_b, tb[0])) {
                  normal_a = -normal_b;
                  source = Contact::NormalSource::face_b;
                } else if (collision_detail::feature_of(on_a, ta) != 0 &&
                           collision_detail::feature_of(on_b, tb) != 0) {
                  return;  // edge on edge, each face beside the other (a cut's corner): no direction
                } else if (solids_known) {
                  crossing = true;  // the vertices inside the other's solid give the contacts, below
                  return;
                } else {  // crossing: a's face normal, turned towards b
                  const Vec3 towards_b = (tb[0] + tb[1] + tb[2] - ta[0] - ta[1] - ta[2]) / 3.0;
                  normal_a = face_normal_a.dot(towards_b) >= 0.0 ? face_normal_a : Vec3(-face_normal_a);
                }
              }
              std::vector<Contact>& list = is_ghost ? ghosts : candidates;
              if (list.size() == settings_.max_candidates) {
                report.overflow = report.overflow || !is_ghost;
                return;
              }
              Contact contact;
              contact.body_a = static_cast<int>(ia);
              contact.body_b = static_cast<int>(ib);
              contact.point_O_m = pose.rotation_a * (0.5 * (on_a + on_b)) + a.r_BO_O_m;
              contact.normal_O = pose.rotation_a * normal_a;
              contact.separation_m = distance_m - settings_.skin_m;
              contact.triangle_a = sa.original[si];
              contact.triangle_b = sb.original[sj];
              contact.normal_source = source;
              list.push_back(contact);
            };
            add(closest.on_a, closest.on_b, closest.distance_m);
            // Faces nearly parallel within the band touch along a patch, and their closest points are not
            // unique (rounding picks one): the vertices of each triangle over the other's face interior
            // are contacts too, so that a manifold always gets the corners of the patch.
            // Opposed faces flush at a cut coincide: vertices on the other face's boundary are corners of the
            // patch too (a symmetric manifold, so the cut's push turns neither part).
            const bool flush = closest.distance_m <= rounding_m && face_normal_a.dot(normal_b) <= -cos_angle;
            if (closest.distance_m <= rounding_m && !flush) return;
            const auto on_patch = [&](const Vec3& on, const Triangle& t, double distance_m) {
              return collision_detail::feature_of(on, t) == 0 || (flush && distance_m <= rounding_m);
            };
            for (std::size_t k = 0; k < 3; ++k) {
              const Vec3 on_a = collision_detail::closest_point_on_triangle(tb[k], ta);
              const double d_b = (tb[k] - on_a).norm();
              if (d_b <= band_m && tb[k] != closest.on_b && on_patch(on_a, ta, d_b)) add(on_a, tb[k], d_b);
              const Vec3 on_b = collision_detail::closest_point_on_triangle(ta[k], tb);
              const double d_a = (ta[k] - on_b).norm();
              if (d_a <= band_m && ta[k] != closest.on_a && on_patch(on_b, tb, d_a)) add(ta[k], on_b, d_a);
            }
          });
      // A pair whose every contact is a ghost has no neighbouring face giving the true one: a smooth tip
      // (the fan of a sphere-cone's nose, each face 6.8 deg off its axis, every edge and the apex internal)
      // meeting a wall head-on. Dropping them all let the ATV's REBR run its nose into a rack; its ghosts,
      // along the closest points' direction, are its contacts.
      if (crossing) {
        // Beyond the skin: every vertex of either body inside the other's closed component solids gets a
        // contact along the outward normal of the nearest face of the solid it is deepest in, as deep as it
        // is (separation -(depth + skin)), at the midpoint of the vertex and its way out.
        const auto add_inside = [&](const CollisionBody& holder, const BodySolid& solid,
                                    const CollisionBody& visitor, const BodySolid& visiting,
                                    bool holder_is_a) {
          const SolidPose holder_pose{holder.q_OB.toRotationMatrix(), holder.r_BO_O_m};
          const SolidPose visitor_pose{visitor.q_OB.toRotationMatrix(), visitor.r_BO_O_m};
          visit_vertices_inside(solid, holder_pose, visiting, visitor_pose,
                                [&](std::size_t vertex, double depth_m, std::size_t, const Vec3& out_H) {
                                  if (depth_m <= rounding_m)
                                    return;  // on the surface: the triangle contacts hold it
                                  if (candidates.size() == settings_.max_candidates) {
                                    report.overflow = true;
                                    return;
                                  }
                                  const Vec3 out_O = holder_pose.rotation_OB * out_H;
                                  Contact contact;
                                  contact.body_a = static_cast<int>(ia);
                                  contact.body_b = static_cast<int>(ib);
                                  contact.point_O_m =
                                      visitor_pose.rotation_OB * visiting.vertices_B_m[vertex] +
                                      visitor.r_BO_O_m + 0.5 * depth_m * out_O;
                                  contact.normal_O = holder_is_a ? out_O : Vec3(-out_O);
                                  contact.separation_m = -(depth_m + settings_.skin_m);
                                  contact.normal_source = holder_is_a ? Contact::NormalSource::face_a
                                                                      : Contact::NormalSource::face_b;
                                  candidates.push_back(contact);
                                });
        };
        add_inside(a, impl_->solids[ia], b, impl_->solids[ib], true);
        add_inside(b, impl_->solids[ib], a, impl_->solids[ia], false);
      }
      if (candidates.empty()) candidates.swap(ghosts);
      ghosts.clear();
      if (searched_fits) {
        std::sort(searched.begin() + static_cast<std::ptrdiff_t>(searched_begin), searched.end());
        impl_->searched_pairs.push_back({swap ? ib : ia, swap ? ia : ib, swap ? relative_pose(b, a) : pose,
                                         searched_begin, searched.size()});
      } else {
        searched.resize(searched_begin);
      }
      // Clusters by normal (greedy, in traversal order, against each cluster's first contact).
      cluster_of.clear();
      seeds.clear();
      for (std::size_t k = 0; k < candidates.size(); ++k) {
        int cluster = -1;
        for (std::size_t c = 0; c < seeds.size(); ++c) {
          if (candidates[static_cast<std::size_t>(seeds[c])].normal_O.dot(candidates[k].normal_O) >=
              cos_angle) {
            cluster = static_cast<int>(c);
            break;
          }
        }
        if (cluster < 0) {
          cluster = static_cast<int>(seeds.size());
          seeds.push_back(static_cast<int>(k));
        }
        cluster_of.push_back(cluster);
      }
      report.manifolds += seeds.size();
      // Per cluster: the deepest point, the farthest from it, then the farthest on each side of their line.
      const auto emit = [&](std::size_t k) {
        if (out.size() == settings_.max_contacts) {
          report.overflow = true;
          return;
        }
        out.push_back(candidates[k]);
        report.max_penetration_m = std::max(report.max_penetration_m, -candidates[k].separation_m);
      };
      constexpr double kSame_m2 = 1e-18;
      for (std::size_t c = 0; c < seeds.size(); ++c) {
        const auto members = [&](auto&& visit) {
          for (std::size_t k = 0; k < candidates.size(); ++k) {
            if (cluster_of[k] == static_cast<int>(c)) visit(k);
          }
        };
        std::size_t deepest = static_cast<std::size_t>(seeds[c]);
        members([&](std::size_t k) {
          if (candidates[k].separation_m < candidates[deepest].separation_m) deepest = k;
        });
        emit(deepest);
        const Vec3 p1 = candidates[deepest].point_O_m;
        const Vec3 normal = candidates[deepest].normal_O;
        std::size_t farthest = deepest;
        double far_d2 = kSame_m2;
        members([&](std::size_t k) {
          const double d2 = (candidates[k].point_O_m - p1).squaredNorm();
          if (d2 > far_d2) {
            far_d2 = d2;
            farthest = k;
          }
        });
        if (farthest == deepest) continue;
        emit(farthest);
        const Vec3 p2 = candidates[farthest].point_O_m;
        std::size_t left = deepest;
        std::size_t right = deepest;
        double left_area = kSame_m2;
        double right_area = -kSame_m2;
        members([&](std::size_t k) {
          const double area = (p2 - p1).cross(candidates[k].point_O_m - p1).dot(normal);
          if (area > left_area) {
            left_area = area;
            left = k;
          }
          if (area < right_area) {
            right_area = area;
            right = k;
          }
        });
        if (left != deepest) emit(left);
        if (right != deepest) emit(right);
      }
    }
  }
  report.contacts = out.size();
  return report;
}

SolveReport CollisionWorld::resolve(std::span<CollisionBody> bodies, std::span<const Contact> contacts,
                                    double dt_s, std::span<const BodyAcceleration> accelerations) const {
  return impl_->solver.solve(settings_, bodies, contacts, dt_s, {}, {}, accelerations);
}

namespace {
/// [m/s] slips up to this are the drift of a sticking contact (rounding and unconverged sweeps leave
/// 1e-11 to 1e-8 m/s, and a box's four points slip in different directions): friction may push either way
/// while stopping them, doing at most mu F 1e-6 m/s dt / 2 of work, 1.3e-9 J at 5 N, mu 0.5 and 1 ms.
/// Above it friction never pushes along the slip.
constexpr double kRealSlip_m_s = 1e-6;
}  // namespace

RestingReport CollisionWorld::resting_forces(std::span<const CollisionBody> bodies,
                                             std::span<const Contact> contacts,
                                             std::span<const BodyAcceleration> accelerations, double dt_s,
                                             std::span<BodyWrench> out) const {
  assert(accelerations.size() == bodies.size() && out.size() == bodies.size());
  RestingReport report;
  std::fill(out.begin(), out.end(), BodyWrench{});
  const auto point_velocity = [](const CollisionBody& body, const Vec3& point_O) -> Vec3 {
    return body.v_BO_O_m_s + (body.q_OB * body.omega_B_rad_s).cross(point_O - body.r_BO_O_m);
  };
  const double opening_limit_m_s = settings_.slop_m / dt_s;
  const bool baumgarte = settings_.stabilisation == ContactSettings::Stabilisation::baumgarte;
  impl_->resting.clear();
  impl_->least_acceleration.clear();
  impl_->friction_targets.clear();
  for (const Contact& contact : contacts) {
    if (contact.separation_m > 0.0) continue;
    const CollisionBody& a = bodies[static_cast<std::size_t>(contact.body_a)];
    const CollisionBody& b = bodies[static_cast<std::size_t>(contact.body_b)];
    const Vec3 v_rel = point_velocity(b, contact.point_O_m) - point_velocity(a, contact.point_O_m);
    // Under Baumgarte stabilisation the resolve leaves a penetrating pair opening at its bias speed: that is
    // the correction, not a pair coming apart, so it is neither counted as opening (a pressed pair would lose
    // its hold beyond slop (1 + 1 / beta) of penetration) nor held back (the correction would never act).
    const double bias_m_s =
        baumgarte ? settings_.baumgarte_beta * std::max(0.0, -contact.separation_m - settings_.slop_m) / dt_s
                  : 0.0;
    const double normal_speed_m_s = contact.normal_O.dot(v_rel);
    const double opening_m_s = normal_speed_m_s - bias_m_s;
    if (opening_m_s > opening_limit_m_s) continue;
    // The separation d = n.(p_b - p_a) of the contact points has d'' = n.(a_b + alpha_b x r_b - a_a -
    // alpha_a x r_a) + c at contact, with the velocity terms c = n.(w_b x (w_b x r_b) - w_a x (w_a x r_a))
    // + 2 n'.v_rel: centripetal, and the normal turning with the body whose face it is (n' = w x n), which
    // enters twice (d'' = n''.(p_b - p_a) + 2 n'.(v_b - v_a) + n.(a_b - a_a), the first 0 at contact;
    // Baraff 1994). Where c > 0 the motion itself parts the points (a pair spinning apart needs less
    // force). Where c < 0 the forces would supply it, which is right for a pair moving together at the
    // contact (a body carried round by a spinning host, pressed outwards). But a held force acts at fixed
    // points of each body and turns with the host, while a sliding contact's point moves: it then does
    // work -F n'.v_rel dt^2 / 2 besides F (d(dt) - d(0)), positive where the turning presses the pair
    // together (e = 0 fragments in a closed box without gravity gained up to 3.5e-3 J in a step). So on a
    // slipping contact c only lowers the force; what it presses is left to the next step's impulses.
    // The held work is F (d(dt) - d(0)) = F (d' dt + d'' dt^2 / 2) otherwise: a pair opening at d' = v_n > 0
    // is held only as far as it would close again by the step's end, d'' >= -2 v_n / dt, and then exactly
    // to its starting separation (held to d'' >= 0 instead, the force pushed opening pairs apart: +1.2e-4 J
    // in a step). Friction aims to stop the slip within the step and, on a real slip, never pushes along
    // it (FrictionTarget); holding the tangential acceleration at 0 instead, it pushed sliding fragments
    // along their slip and gained up to 1e-4 J per step. The wrench turns with the host over the step
    // (BodyWrench): held fixed in O a centripetal force keeps its step-start direction and does work (a
    // capsule tumbled at 100 deg/s in a closed box gained 3.6 times its energy in 200 s at e = 0 that way).
    const Vec3 w_a = a.q_OB * a.omega_B_rad_s;
    const Vec3 w_b = b.q_OB * b.omega_B_rad_s;
    const Vec3 r_a = contact.point_O_m - a.r_BO_O_m;
    const Vec3 r_b = contact.point_O_m - b.r_BO_O_m;
    // (an edge or vertex pair's normal turns with both bodies; taken as a's, as for a's faces)
    const Vec3& w_n = contact.normal_source == Contact::NormalSource::face_b ? w_b : w_a;
    const Vec3 n_dot = w_n.cross(contact.normal_O);
    const double velocity_terms_m_s2 =
        contact.normal_O.dot(w_b.cross(w_b.cross(r_b)) - w_a.cross(w_a.cross(r_a))) + 2.0 * n_dot.dot(v_rel);
    const Vec3 slip_m_s = v_rel - normal_speed_m_s * contact.normal_O;
    const bool slipping = slip_m_s.norm() > kRealSlip_m_s;
    impl_->resting.push_back(contact);
    impl_->least_acceleration.push_back(
        -(slipping ? std::max(velocity_terms_m_s2, 0.0) : velocity_terms_m_s2) -
        2.0 * std::max(opening_m_s, 0.0) / dt_s);
    impl_->friction_targets.push_back({-slip_m_s / dt_s, slipping});
  }
  report.contacts = impl_->resting.size();
  if (impl_->resting.empty()) return report;
  std::vector<CollisionBody>& accelerating = impl_->accelerating;
  accelerating.assign(bodies.begin(), bodies.end());
  for (std::size_t i = 0; i < accelerating.size(); ++i) {
    accelerating[i].v_BO_O_m_s = accelerations[i].a_O_m_s2;
    accelerating[i].omega_B_rad_s = accelerations[i].alpha_B_rad_s2;
    accelerating[i].held = HeldWork{};  // nothing to pay in a solve of accelerations
  }
  // With least values given, the solve has no bounce, no stabilisation and no position projection.
  const SolveReport solved = impl_->solver.solve(settings_, accelerating, impl_->resting, 1.0,
                                                 impl_->least_acceleration, impl_->friction_targets);
  report.iterations = solved.iterations;
  report.converged = solved.converged;
  // Each body's host: the largest body among it and those it rests on (the lower index among equals).
  std::vector<int>& host = impl_->host;
  host.resize(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) host[i] = static_cast<int>(i);
  const auto larger = [&](int candidate, int current) {
    const double r_candidate = impl_->shapes[static_cast<std::size_t>(candidate)].bounding_radius_m;
    const double r_current = impl_->shapes[static_cast<std::size_t>(current)].bounding_radius_m;
    return r_candidate > r_current || (r_candidate == r_current && candidate < current);
  };
  for (const Contact& contact : impl_->resting) {
    int& host_a = host[static_cast<std::size_t>(contact.body_a)];
    int& host_b = host[static_cast<std::size_t>(contact.body_b)];
    if (larger(contact.body_b, host_a)) host_a = contact.body_b;
    if (larger(contact.body_a, host_b)) host_b = contact.body_a;
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const CollisionBody& body = bodies[i];
    if (!body.enabled || body.inverse_mass_1_kg == 0.0) continue;
    out[i].force_O_N = (accelerating[i].v_BO_O_m_s - accelerations[i].a_O_m_s2) / body.inverse_mass_1_kg;
    if (!body.inverse_inertia_B.isZero(0.0)) {
      out[i].moment_O_Nm = body.q_OB * (body.inverse_inertia_B.inverse() *
                                        (accelerating[i].omega_B_rad_s - accelerations[i].alpha_B_rad_s2));
    }
    const CollisionBody& carrier = bodies[static_cast<std::size_t>(host[i])];
    out[i].turn_rate_O_rad_s = carrier.q_OB * carrier.omega_B_rad_s;
  }
  // The islands held together, for HeldWork: the force solve's (bodies linked by resting contacts), anchored
  // where one of their contacts is with a body of infinite mass.
  const auto dynamic = [&](int i) { return bodies[static_cast<std::size_t>(i)].inverse_mass_1_kg > 0.0; };
  for (const Contact& contact : impl_->resting) {
    for (const int body : {contact.body_a, contact.body_b}) {
      if (dynamic(body)) out[static_cast<std::size_t>(body)].island_body = impl_->solver.island_of(body);
    }
  }
  for (const Contact& contact : impl_->resting) {
    if (dynamic(contact.body_a) != dynamic(contact.body_b)) {
      const int body = dynamic(contact.body_a) ? contact.body_a : contact.body_b;
      out[static_cast<std::size_t>(out[static_cast<std::size_t>(body)].island_body)].anchored = true;
    }
  }
  for (BodyWrench& wrench : out) {
    if (wrench.island_body >= 0) wrench.anchored = out[static_cast<std::size_t>(wrench.island_body)].anchored;
  }
  return report;
}

}  // namespace breakup::engine
