#include "engine/collision_solver.hpp"

#include <algorithm>
#include <cmath>

namespace breakup::engine::collision_detail {

void ContactSolver::reserve(std::size_t contacts, std::size_t bodies) {
  rows_.reserve(contacts);
  motion_.reserve(bodies);
  pseudo_.reserve(bodies);
  island_parent_.reserve(bodies);
  island_bounces_.reserve(bodies);
}

int ContactSolver::island_of(int body) {
  auto index = static_cast<std::size_t>(body);
  while (island_parent_[index] != static_cast<int>(index)) {
    island_parent_[index] = island_parent_[static_cast<std::size_t>(island_parent_[index])];
    index = static_cast<std::size_t>(island_parent_[index]);
  }
  return static_cast<int>(index);
}

double ContactSolver::relative_velocity(const Row& row, const std::vector<Motion>& motion,
                                        const Vec3& direction) {
  const Motion& a = motion[static_cast<std::size_t>(row.a)];
  const Motion& b = motion[static_cast<std::size_t>(row.b)];
  return direction.dot(b.v + b.omega.cross(row.r_b) - a.v - a.omega.cross(row.r_a));
}

void ContactSolver::apply(const Row& row, std::vector<Motion>& motion, const Vec3& impulse) {
  Motion& a = motion[static_cast<std::size_t>(row.a)];
  Motion& b = motion[static_cast<std::size_t>(row.b)];
  a.v -= a.inverse_mass * impulse;
  a.omega -= a.inverse_inertia * row.r_a.cross(impulse);
  b.v += b.inverse_mass * impulse;
  b.omega += b.inverse_inertia * row.r_b.cross(impulse);
}

int ContactSolver::sweep(const ContactSettings& settings, std::vector<Motion>& motion, bool push,
                         bool& converged) {
  converged = false;
  int iteration = 0;
  while (iteration < settings.max_iterations && !converged) {
    ++iteration;
    double largest_change = 0.0;
    double largest_impulse = 0.0;
    for (Row& row : rows_) {
      const double target = push ? row.push_target_m_s : row.target_m_s;
      const double v_n = relative_velocity(row, motion, row.normal);
      const double lambda = std::max(0.0, row.lambda + (target - v_n) / row.k_normal);
      const double change = lambda - row.lambda;
      row.lambda = lambda;
      apply(row, motion, change * row.normal);
      largest_change = std::max(largest_change, std::abs(change));
      largest_impulse = std::max(largest_impulse, lambda);
      if (push || settings.friction <= 0.0) continue;
      // Coulomb friction: both tangential impulses from the same velocities, then clamped to the disc mu
      // lambda_n.
      double t1 = row.lambda_tangent_1 - relative_velocity(row, motion, row.tangent_1) / row.k_tangent_1;
      double t2 = row.lambda_tangent_2 - relative_velocity(row, motion, row.tangent_2) / row.k_tangent_2;
      const double limit = settings.friction * row.lambda;
      const double length = std::hypot(t1, t2);
      if (length > limit) {
        t1 *= limit / length;
        t2 *= limit / length;
      }
      const double c1 = t1 - row.lambda_tangent_1;
      const double c2 = t2 - row.lambda_tangent_2;
      row.lambda_tangent_1 = t1;
      row.lambda_tangent_2 = t2;
      apply(row, motion, c1 * row.tangent_1 + c2 * row.tangent_2);
      largest_change = std::max({largest_change, std::abs(c1), std::abs(c2)});
      largest_impulse = std::max(largest_impulse, length);
    }
    converged = largest_change <= settings.tolerance * largest_impulse;
  }
  return iteration;
}

SolveReport ContactSolver::solve(const ContactSettings& settings, std::span<CollisionBody> bodies,
                                 std::span<const Contact> contacts, double dt_s) {
  SolveReport report;
  motion_.clear();
  for (const CollisionBody& body : bodies) {
    const Mat3 rotation = body.q_OB.toRotationMatrix();
    Motion m;
    m.v = body.v_BO_O_m_s;
    m.omega = rotation * body.omega_B_rad_s;
    m.inverse_mass = body.enabled ? body.inverse_mass_1_kg : 0.0;
    m.inverse_inertia =
        body.enabled ? Mat3(rotation * body.inverse_inertia_B * rotation.transpose()) : Mat3::Zero();
    motion_.push_back(m);
  }
  const bool baumgarte = settings.stabilisation == ContactSettings::Stabilisation::baumgarte;
  rows_.clear();
  for (const Contact& contact : contacts) {
    Row row;
    row.a = contact.body_a;
    row.b = contact.body_b;
    row.r_a = contact.point_O_m - bodies[static_cast<std::size_t>(row.a)].r_BO_O_m;
    row.r_b = contact.point_O_m - bodies[static_cast<std::size_t>(row.b)].r_BO_O_m;
    row.normal = contact.normal_O;
    const Motion& a = motion_[static_cast<std::size_t>(row.a)];
    const Motion& b = motion_[static_cast<std::size_t>(row.b)];
    const auto effective = [&](const Vec3& direction) {
      const Vec3 ua = row.r_a.cross(direction);
      const Vec3 ub = row.r_b.cross(direction);
      return a.inverse_mass + b.inverse_mass + ua.dot(a.inverse_inertia * ua) +
             ub.dot(b.inverse_inertia * ub);
    };
    row.k_normal = effective(row.normal);
    if (!(row.k_normal > 0.0)) continue;  // two bodies of infinite mass: nothing can change
    const double penetration = -contact.separation_m;
    report.max_penetration_m = std::max(report.max_penetration_m, penetration);
    const double v_n = relative_velocity(row, motion_, row.normal);
    const bool closes_this_step = v_n * dt_s + contact.separation_m < 0.0;
    const bool bounces =
        settings.restitution > 0.0 && v_n < -settings.restitution_threshold_m_s && closes_this_step;
    // A bouncing contact is compressed where it is (target 0), then restituted; any other may close its
    // gap within the step (speculative). Both targets are <= 0, which keeps the compression dissipative.
    row.target_m_s = bounces ? 0.0 : -std::max(contact.separation_m, 0.0) / dt_s;
    row.bounces = bounces;
    const double excess = std::max(0.0, penetration - settings.slop_m) / dt_s;
    if (baumgarte) {
      row.target_m_s = std::max(row.target_m_s, settings.baumgarte_beta * excess);
    } else {
      row.push_target_m_s = settings.split_impulse_beta * excess;
    }
    if (settings.friction > 0.0) {
      const Vec3 helper = std::abs(row.normal.x()) < 0.57735 ? Vec3::UnitX() : Vec3::UnitY();
      row.tangent_1 = row.normal.cross(helper).normalized();
      row.tangent_2 = row.normal.cross(row.tangent_1);
      row.k_tangent_1 = effective(row.tangent_1);
      row.k_tangent_2 = effective(row.tangent_2);
    }
    rows_.push_back(row);
  }
  report.iterations = sweep(settings, motion_, false, report.converged);
  for (const Row& row : rows_) {
    const double w = relative_velocity(row, motion_, row.normal) - row.target_m_s;
    report.residual_m_s = std::max(report.residual_m_s, std::abs(std::min(w, row.k_normal * row.lambda)));
  }
  // Poisson restitution, uniform over each impact island (bodies linked by contacts; static and kinematic
  // bodies do not link): every contact of an island in which some contact bounces returns e times its
  // compression impulse. Then the energy change is lambda.b - (1 - e^2) lambda.A.lambda / 2 <= 0 (targets
  // b <= 0), exactly 0 for e = 1 and b = 0; a per-contact e would not bound it (a touching Newton's cradle
  // would gain half its energy).
  island_parent_.resize(bodies.size());
  island_bounces_.assign(bodies.size(), 0);
  for (std::size_t i = 0; i < bodies.size(); ++i) island_parent_[i] = static_cast<int>(i);
  const auto dynamic = [&](int body) {
    const Motion& m = motion_[static_cast<std::size_t>(body)];
    return m.inverse_mass > 0.0 || !m.inverse_inertia.isZero(0.0);
  };
  for (const Row& row : rows_) {
    if (dynamic(row.a) && dynamic(row.b))
      island_parent_[static_cast<std::size_t>(island_of(row.a))] = island_of(row.b);
  }
  const auto island = [&](const Row& row) { return island_of(dynamic(row.a) ? row.a : row.b); };
  for (const Row& row : rows_) {
    if (row.bounces) island_bounces_[static_cast<std::size_t>(island(row))] = 1;
  }
  for (const Row& row : rows_) {
    if (row.lambda > 0.0 && island_bounces_[static_cast<std::size_t>(island(row))]) {
      apply(row, motion_, settings.restitution * row.lambda * row.normal);
    }
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (motion_[i].inverse_mass == 0.0 && motion_[i].inverse_inertia.isZero(0.0)) continue;
    bodies[i].v_BO_O_m_s = motion_[i].v;
    bodies[i].omega_B_rad_s = bodies[i].q_OB.toRotationMatrix().transpose() * motion_[i].omega;
  }
  if (baumgarte) return report;
  const bool any_push =
      std::any_of(rows_.begin(), rows_.end(), [](const Row& r) { return r.push_target_m_s > 0.0; });
  if (!any_push) return report;
  pseudo_.clear();
  for (const Motion& m : motion_) {
    Motion p = m;
    p.v.setZero();
    p.omega.setZero();
    pseudo_.push_back(p);
  }
  for (Row& row : rows_) row.lambda = 0.0;
  bool push_converged = false;
  report.position_iterations = sweep(settings, pseudo_, true, push_converged);
  report.converged = report.converged && push_converged;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (pseudo_[i].inverse_mass == 0.0 && pseudo_[i].inverse_inertia.isZero(0.0)) continue;
    CollisionBody moved = bodies[i];
    moved.v_BO_O_m_s = pseudo_[i].v;
    moved.omega_B_rad_s = bodies[i].q_OB.toRotationMatrix().transpose() * pseudo_[i].omega;
    advance_pose(moved, dt_s);
    bodies[i].r_BO_O_m = moved.r_BO_O_m;
    bodies[i].q_OB = moved.q_OB;
  }
  return report;
}

}  // namespace breakup::engine::collision_detail
