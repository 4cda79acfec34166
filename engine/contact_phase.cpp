#include "engine/contact_phase.hpp"

#include <algorithm>
#include <cmath>

namespace breakup::engine {

std::pair<Vec3, Vec3> held_wrench_at(const BodyWrench& wrench, double held_s) {
  Vec3 force_O = wrench.force_O_N;
  Vec3 moment_O = wrench.moment_O_Nm;
  const double angle_rad = wrench.turn_rate_O_rad_s.norm() * held_s;
  if (angle_rad > 0.0) {
    const Mat3 turn = Eigen::AngleAxisd(angle_rad, wrench.turn_rate_O_rad_s.normalized()).toRotationMatrix();
    force_O = turn * force_O;
    moment_O = turn * moment_O;
  }
  return {force_O, moment_O};
}

ContactPhase::ContactPhase(const ContactSettings& settings, const ContactMethod& method)
    : world_(settings, method) {
  contacts_.reserve(settings.max_contacts);
}

int ContactPhase::add_body(const TriangleMesh& collision_mesh_B, const BodySolid* solid_B,
                           double bounding_radius_m, double reference_length_m) {
  shapes_.push_back({bounding_radius_m, reference_length_m});
  accelerations_.resize(shapes_.size());
  touching_.reserve(shapes_.size());
  moving_.reserve(shapes_.size());
  return world_.add_body(collision_mesh_B, solid_B);
}

bool ContactPhase::find(std::span<const CollisionBody> bodies, ContactStepReport& report,
                        CollisionCounters& counters) {
  contacts_.clear();
  // Only pairs whose bounding spheres come within the margin can have contacts.
  const double margin_m = settings().margin_m;
  bool close = false;
  for (std::size_t a = 0; a < bodies.size() && !close; ++a) {
    for (std::size_t b = a + 1; b < bodies.size() && !close; ++b) {
      close = bodies[a].enabled && bodies[b].enabled &&
              (bodies[a].r_BO_O_m - bodies[b].r_BO_O_m).norm() <=
                  shapes_[a].bounding_radius_m + shapes_[b].bounding_radius_m + margin_m;
    }
  }
  if (!close) return false;
  report.found = world_.find_contacts(bodies, contacts_);
  counters.overflow = counters.overflow || report.found.overflow;
  return !contacts_.empty();
}

bool ContactPhase::mark_touching(std::size_t bodies) {
  std::fill_n(accelerations_.begin(), bodies, BodyAcceleration{});
  touching_.assign(bodies, 0);
  bool any = false;
  for (const Contact& contact : contacts_) {
    if (contact.separation_m > 0.0) continue;
    touching_[static_cast<std::size_t>(contact.body_a)] = 1;
    touching_[static_cast<std::size_t>(contact.body_b)] = 1;
    any = true;
  }
  return any;
}

void ContactPhase::resolve_and_hold(std::span<CollisionBody> bodies, double dt_s, bool touching,
                                    std::span<BodyWrench> held, ContactStepReport& report,
                                    CollisionCounters& counters) {
  const std::span<const BodyAcceleration> accelerations(accelerations_.data(), bodies.size());
  report.solved =
      world_.resolve(bodies, contacts_, dt_s, touching ? accelerations : std::span<const BodyAcceleration>{});
  report.resolved = true;
  ++counters.contact_steps;
  counters.contacts += contacts_.size();
  counters.pgs_iterations += static_cast<std::uint64_t>(report.solved.iterations);
  counters.restitution_capped += static_cast<std::uint64_t>(report.solved.restitution_capped);
  counters.max_penetration_m = std::max(counters.max_penetration_m, report.solved.max_penetration_m);
  counters.pgs_max_residual_m_s = std::max(counters.pgs_max_residual_m_s, report.solved.residual_m_s);
  if (!world_.method().hold_resting_contacts) return;
  // Against the accelerations taken before the resolve: its impulses change the loads by ~dv/v (1e-4 at
  // orbital speed).
  report.resting = world_.resting_forces(bodies, contacts_, accelerations, dt_s, held);
  if (report.resting.contacts > 0) ++counters.resting_steps;
  counters.resting_contacts += report.resting.contacts;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].enabled) bodies[i].held = HeldWork{0.0, held[i].island_body, held[i].anchored};
  }
}

StepLimit ContactPhase::step_limit(std::span<const CollisionBody> bodies,
                                   std::span<const BodyAcceleration> accelerations, double dt_s,
                                   double dt_min_s, CollisionCounters& counters) {
  const ContactSettings& contact = settings();
  const std::size_t n = bodies.size();
  double limit = dt_s;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      const CollisionBody& body_a = bodies[a];
      const CollisionBody& body_b = bodies[b];
      if (!body_a.enabled || !body_b.enabled) continue;
      const double v_rel = (body_a.v_BO_O_m_s - body_b.v_BO_O_m_s).norm();
      // Linear plus angular acceleration (|alpha| times the bounding radius): what makes the flown path
      // stray from the constant-rate motion time_of_impact assumes.
      const double a_rel = (accelerations[a].a_O_m_s2 - accelerations[b].a_O_m_s2).norm() +
                           accelerations[a].alpha_B_rad_s2.norm() * shapes_[a].bounding_radius_m +
                           accelerations[b].alpha_B_rad_s2.norm() * shapes_[b].bounding_radius_m;
      const double gap = (body_a.r_BO_O_m - body_b.r_BO_O_m).norm() - shapes_[a].bounding_radius_m -
                         shapes_[b].bounding_radius_m;
      if (gap > v_rel * dt_s + 0.5 * a_rel * dt_s * dt_s + contact.margin_m) continue;
      if (v_rel > 0.0)
        limit =
            std::min(limit, std::min(shapes_[a].reference_length_m, shapes_[b].reference_length_m) / v_rel);
      if (a_rel > 0.0) limit = std::min(limit, std::sqrt(4.0 * contact.skin_m / a_rel));
    }
  }
  moving_.assign(bodies.begin(), bodies.end());
  for (std::size_t i = 0; i < n; ++i) {
    CollisionBody& body = moving_[i];
    if (!body.enabled) continue;
    body.v_BO_O_m_s += (0.5 * limit) * accelerations[i].a_O_m_s2;
    body.omega_B_rad_s += (0.5 * limit) * accelerations[i].alpha_B_rad_s2;
  }
  StepLimit out;
  out.toi = world_.time_of_impact(std::span<const CollisionBody>(moving_.data(), n), limit);
  counters.toi_iterations += static_cast<std::uint64_t>(out.toi.iterations);
  counters.overflow = counters.overflow || out.toi.overflow;
  if (out.toi.time_s < limit) ++counters.toi_limited_steps;
  out.dt_s = std::max(out.toi.time_s, dt_min_s);
  return out;
}

}  // namespace breakup::engine
