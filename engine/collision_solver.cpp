#include "engine/collision_solver.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace breakup::engine::collision_detail {

void ContactSolver::reserve(std::size_t contacts, std::size_t bodies) {
  rows_.reserve(contacts);
  blocks_.reserve(contacts);
  motion_.reserve(bodies);
  pseudo_.reserve(bodies);
  sweep_start_.reserve(bodies);
  island_parent_.reserve(bodies);
  island_bounces_.reserve(bodies);
  unit_response_.reserve(bodies);
  island_energy_.reserve(bodies);
}

int ContactSolver::island_of(int body) {
  auto index = static_cast<std::size_t>(body);
  while (island_parent_[index] != static_cast<int>(index)) {
    island_parent_[index] = island_parent_[static_cast<std::size_t>(island_parent_[index])];
    index = static_cast<std::size_t>(island_parent_[index]);
  }
  return static_cast<int>(index);
}

Vec3 ContactSolver::contact_velocity(const Row& row, const std::vector<Motion>& motion) {
  const Motion& a = motion[static_cast<std::size_t>(row.a)];
  const Motion& b = motion[static_cast<std::size_t>(row.b)];
  return b.v + b.omega.cross(row.r_b) - a.v - a.omega.cross(row.r_a);
}

double ContactSolver::relative_velocity(const Row& row, const std::vector<Motion>& motion,
                                        const Vec3& direction) {
  return direction.dot(contact_velocity(row, motion));
}

void ContactSolver::apply(const Row& row, std::vector<Motion>& motion, const Vec3& impulse) {
  Motion& a = motion[static_cast<std::size_t>(row.a)];
  Motion& b = motion[static_cast<std::size_t>(row.b)];
  a.v -= a.inverse_mass * impulse;
  a.omega -= a.inverse_inertia * row.r_a.cross(impulse);
  b.v += b.inverse_mass * impulse;
  b.omega += b.inverse_inertia * row.r_b.cross(impulse);
}

namespace {
constexpr double kRegularisation = 1e-8;  ///< [-] relative proximal diagonal of blocks of several rows
constexpr double kLeastPivot = 1e-13;     ///< [-] relative pivot below which a set counts as singular
}  // namespace

double restitution_energy_cap(double e, double compression_J, double linear_J, double quadratic_J,
                              double rounding_J) {
  const auto energy_change = [&](double s) {
    return compression_J + s * linear_J + 0.5 * s * s * quadratic_J;
  };
  if (energy_change(e) <= rounding_J || !(quadratic_J > 0.0)) return e;
  // dE(s) is a parabola opening upwards: the largest s in [0, e] with dE(s) <= 0 when there is one, else the
  // s of least dE (the compression itself gained, which restitution cannot undo).
  const double discriminant = linear_J * linear_J - 2.0 * quadratic_J * compression_J;
  if (discriminant >= 0.0) {
    const double root = (-linear_J + std::sqrt(discriminant)) / quadratic_J;
    if (root >= 0.0) return std::min(e, root);
  }
  return std::clamp(-linear_J / quadratic_J, 0.0, e);
}

void ContactSolver::solve_block(const Block& block, std::vector<Motion>& motion, bool push) {
  constexpr int kMax = Block::kMaxRows;
  const int m = block.count;
  const auto row_at = [&](int i) -> Row& { return rows_[static_cast<std::size_t>(block.first + i)]; };
  const auto a = [&](int i, int j) { return block.a[static_cast<std::size_t>(i * kMax + j)]; };
  // w = A lambda' + offset: the normal velocities above the targets as a function of the new impulses.
  std::array<double, kMax> offset{};
  for (int i = 0; i < m; ++i) {
    const Row& row = row_at(i);
    offset[i] = relative_velocity(row, motion, row.normal) - (push ? row.push_target_m_s : row.target_m_s);
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) offset[i] -= a(i, j) * row_at(j).lambda;
  }
  // Every active set S: lambda'_S = -A_SS^-1 offset_S (Cholesky), the rest 0; the one violating
  // lambda' >= 0, w >= 0 least (in velocity units) is the LCP's solution. The 4 points of a flat manifold
  // give a rank-3 A (one normal, moments in a plane), whose LCP has a family of solutions, so that the
  // impulses (and the friction limits mu lambda) could jump between sweeps. A block of several rows
  // therefore solves the proximal problem (A + r D) lambda' + offset - r D lambda >= 0 (D = diag A,
  // r = kRegularisation): unique, closest to the current impulses along the null space, and with the same
  // fixed point as the exact LCP (lambda' = lambda), which the sweeps converge to. A set whose A_SS is
  // still singular to rounding is skipped: a smaller set spans the same velocities.
  const double regularisation = m > 1 ? kRegularisation : 0.0;
  for (int i = 0; i < m; ++i) offset[i] -= regularisation * a(i, i) * row_at(i).lambda;
  std::array<double, kMax> best{};
  double best_violation = std::numeric_limits<double>::infinity();
  for (unsigned mask = 0; mask < (1u << m) && best_violation > 0.0; ++mask) {
    std::array<int, kMax> active{};
    int n = 0;
    for (int i = 0; i < m; ++i) {
      if (mask & (1u << i)) active[n++] = i;
    }
    std::array<double, kMax * kMax> l{};
    bool factored = true;
    for (int r = 0; r < n && factored; ++r) {
      for (int c = 0; c <= r; ++c) {
        double sum = a(active[r], active[c]) * (r == c ? 1.0 + regularisation : 1.0);
        for (int k = 0; k < c; ++k) sum -= l[r * kMax + k] * l[c * kMax + k];
        if (r == c) {
          factored = sum > kLeastPivot * a(active[r], active[r]);
          if (!factored) break;
          l[r * kMax + r] = std::sqrt(sum);
        } else {
          l[r * kMax + c] = sum / l[c * kMax + c];
        }
      }
    }
    if (!factored) continue;
    std::array<double, kMax> y{};
    for (int r = 0; r < n; ++r) {
      double sum = -offset[active[r]];
      for (int k = 0; k < r; ++k) sum -= l[r * kMax + k] * y[k];
      y[r] = sum / l[r * kMax + r];
    }
    std::array<double, kMax> candidate{};
    for (int r = n; r-- > 0;) {
      double sum = y[r];
      for (int k = r + 1; k < n; ++k) sum -= l[k * kMax + r] * candidate[active[k]];
      candidate[active[r]] = sum / l[r * kMax + r];
    }
    double violation = 0.0;
    for (int i = 0; i < m; ++i) {
      if (mask & (1u << i)) {
        violation = std::max(violation, -candidate[i] * a(i, i));
      } else {
        double w = offset[i];
        for (int k = 0; k < n; ++k) w += a(i, active[k]) * candidate[active[k]];
        violation = std::max(violation, -w);
      }
    }
    if (violation < best_violation) {
      best_violation = violation;
      best = candidate;
    }
  }
  for (int i = 0; i < m; ++i) {
    Row& row = row_at(i);
    const double lambda = std::max(0.0, best[i]);
    apply(row, motion, (lambda - row.lambda) * row.normal);
    row.lambda = lambda;
  }
}

int ContactSolver::sweep(const ContactSettings& settings, std::vector<Motion>& motion, bool push,
                         bool& converged) {
  converged = false;
  int iteration = 0;
  const bool friction = !push && settings.friction > 0.0;
  while (iteration < settings.max_iterations && !converged) {
    ++iteration;
    sweep_start_ = motion;
    double largest_impulse = 0.0;
    for (const Block& block : blocks_) {
      solve_block(block, motion, push);
      for (int i = 0; i < block.count; ++i) {
        Row& row = rows_[static_cast<std::size_t>(block.first + i)];
        largest_impulse = std::max(largest_impulse, row.lambda);
        if (!friction) continue;
        // Coulomb friction: both tangential impulses from the same velocities, then clamped to the disc
        // mu lambda_n.
        double t1 =
            row.lambda_tangent_1 -
            (relative_velocity(row, motion, row.tangent_1) - row.tangent_target_1_m_s) / row.k_tangent_1;
        double t2 =
            row.lambda_tangent_2 -
            (relative_velocity(row, motion, row.tangent_2) - row.tangent_target_2_m_s) / row.k_tangent_2;
        const double limit = settings.friction * row.lambda;
        const double length = std::hypot(t1, t2);
        if (length > limit) {
          t1 *= limit / length;
          t2 *= limit / length;
        }
        // One-sided (resting_forces, a real slip to stop within the step): friction never pushes along
        // the slip, which would do work; it keeps to the half of the disc on the target's side.
        const double target_length = std::hypot(row.tangent_target_1_m_s, row.tangent_target_2_m_s);
        if (row.one_sided_friction && target_length > 0.0) {
          const double d1 = row.tangent_target_1_m_s / target_length;
          const double d2 = row.tangent_target_2_m_s / target_length;
          const double along = t1 * d1 + t2 * d2;
          if (along < 0.0) {
            t1 -= along * d1;
            t2 -= along * d2;
          }
        }
        const double c1 = t1 - row.lambda_tangent_1;
        const double c2 = t2 - row.lambda_tangent_2;
        row.lambda_tangent_1 = t1;
        row.lambda_tangent_2 = t2;
        apply(row, motion, c1 * row.tangent_1 + c2 * row.tangent_2);
        largest_impulse = std::max(largest_impulse, std::hypot(t1, t2));
      }
    }
    // The sweep's impulse change as the bodies receive it: at every row, the change of the contact
    // velocity over the sweep divided by the row's effective inverse mass. Changes of the impulses along
    // the null space of J^T (redundant contacts: the 4 points of a flat manifold, three collinear points,
    // a face on the floor plus an edge against a wall) move no body; there the LCP's impulses are not
    // unique and Gauss-Seidel keeps sliding along that family at ~2e-4 of the impulse per sweep, driven by
    // a rounding-sized residual (~1e-14 m/s), so that their raw change never reaches a relative 1e-10.
    double largest_change = 0.0;
    for (const Row& row : rows_) {
      const auto change = [&](const Vec3& direction, double k) {
        return std::abs(relative_velocity(row, motion, direction) -
                        relative_velocity(row, sweep_start_, direction)) /
               k;
      };
      largest_change = std::max(largest_change, change(row.normal, row.k_normal));
      if (friction) {
        largest_change = std::max(
            {largest_change, change(row.tangent_1, row.k_tangent_1), change(row.tangent_2, row.k_tangent_2)});
      }
    }
    converged = largest_change <= settings.tolerance * largest_impulse;
  }
  return iteration;
}

double ContactSolver::kinetic_energy(const Motion& m, const Vec3& v_m_s) {
  if (m.inverse_mass == 0.0) return 0.0;
  const Mat3 inertia = m.inverse_inertia.isZero(0.0) ? Mat3::Zero() : Mat3(m.inverse_inertia.inverse());
  return 0.5 * v_m_s.squaredNorm() / m.inverse_mass + 0.5 * m.omega.dot(inertia * m.omega);
}

// The projection moves the poses by pseudo-velocities and leaves the velocities alone, but it moves bodies
// against what accelerates them, and that work -sum m a.dr is potential energy. For a body sliding or
// resting on a face it returns what the step's sag took (the velocity solve removes the approach the sag
// left, the projection lifts the body back): the island's E = KE + PE is unchanged. A fragment slumping
// against a wall, its floor carrying only part of its weight, is lifted against all of it: E rose by up to
// 4e-8 E0 per step for e = 0 fragments in a closed box with gravity (reference/collision.md §3 #5). So
// each island pays what its resolve would add, projection work plus the velocity solve's change of kinetic
// energy, from its kinetic energy relative to its reference velocity, scaling the relative velocities and
// rates by sqrt(1 - excess / kinetic): momentum and the direction of the motion kept. A body at rest that
// is pushed out (placed deep, or newly penetrating) has nothing to pay with: that push adds at most
// m a (depth - slop), as collision.md §3 #5 allows per new contact.
// The held resting forces (CollisionWorld::resting_forces) are chosen to do no work to second order in the
// step, but a sliding, turning pair's held wrench still does work of order F omega^3 r dt^3 (it acts at
// fixed points of each body and turns at one rate): +1e-5 J in one step for e = 0.5 fragments, and energy
// rose in 6 of 120 closed-box runs over ten draws. That work since the last resolve (HeldWork, integrated
// with the flight) is paid here too, by the islands it was held in joined to the resolve's: a pair's held
// work only sums to a frame-free value over both bodies (in ECEF each one's is F.v at 7 km/s).
void ContactSolver::pay_contact_work(std::span<CollisionBody> bodies,
                                     std::span<const BodyAcceleration> accelerations, double dt_s,
                                     bool projected, SolveReport& report) {
  island_motion_.assign(bodies.size(), IslandMotion{});
  const auto moves = [&](std::size_t i) { return motion_[i].inverse_mass > 0.0; };
  // The resolve's islands joined to those the held wrenches acted in: a held pair's work sums over both
  // bodies (each one's alone depends on the frame).
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const int held_with = bodies[i].held.island_body;
    if (!moves(i) || held_with < 0 || !moves(static_cast<std::size_t>(held_with))) continue;
    const int root = island_of(static_cast<int>(i)), other = island_of(held_with);
    if (root != other) island_parent_[static_cast<std::size_t>(root)] = other;
  }
  const auto island_motion = [&](std::size_t body) -> IslandMotion& {
    return island_motion_[static_cast<std::size_t>(island_of(static_cast<int>(body)))];
  };
  for (const Row& row : rows_) {
    // an island touching a static body moves relative to it (at rest in O)
    for (const auto& [self, other] : {std::pair{row.a, row.b}, std::pair{row.b, row.a}}) {
      if (moves(static_cast<std::size_t>(self)) && !moves(static_cast<std::size_t>(other)))
        island_motion(static_cast<std::size_t>(self)).anchored = true;
    }
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (moves(i) && bodies[i].held.anchored) island_motion(i).anchored = true;
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!moves(i)) continue;
    const double mass_kg = 1.0 / motion_[i].inverse_mass;
    IslandMotion& island = island_motion(i);
    if (projected && !accelerations.empty())
      island.projection_work_J -= mass_kg * accelerations[i].a_O_m_s2.dot(pseudo_[i].v) * dt_s;
    island.velocity_solve_J +=
        kinetic_energy(motion_[i], motion_[i].v) - kinetic_energy(entry_motion_[i], entry_motion_[i].v);
    island.held_work_J += bodies[i].held.work_J;
    island.momentum_kg_m_s += mass_kg * motion_[i].v;
    island.mass_kg += mass_kg;
  }
  const auto reference = [](const IslandMotion& island) -> Vec3 {
    return island.anchored ? Vec3::Zero() : Vec3(island.momentum_kg_m_s / island.mass_kg);
  };
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!moves(i)) continue;
    IslandMotion& island = island_motion(i);
    island.kinetic_J += kinetic_energy(motion_[i], motion_[i].v - reference(island));
  }
  const auto excess = [](const IslandMotion& island) {
    return island.projection_work_J + island.velocity_solve_J + island.held_work_J;
  };
  for (IslandMotion& island : island_motion_) {  // per island root
    if (!(excess(island) > 0.0) || !(island.kinetic_J > 0.0)) continue;
    island.scale = std::sqrt(std::max(0.0, 1.0 - excess(island) / island.kinetic_J));
    island.pays = true;
    ++report.islands_paid;
    report.work_paid_J += std::min(excess(island), island.kinetic_J);
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!moves(i) || !island_motion(i).pays) continue;
    const IslandMotion& island = island_motion(i);
    const Vec3 v_ref = reference(island);
    bodies[i].v_BO_O_m_s = v_ref + island.scale * (motion_[i].v - v_ref);
    bodies[i].omega_B_rad_s *= island.scale;
  }
}

SolveReport ContactSolver::solve(const ContactSettings& settings, std::span<CollisionBody> bodies,
                                 std::span<const Contact> contacts, double dt_s,
                                 std::span<const double> least_normal_velocity_m_s,
                                 std::span<const FrictionTarget> friction_targets,
                                 std::span<const BodyAcceleration> accelerations) {
  assert(accelerations.empty() || accelerations.size() == bodies.size());
  assert(least_normal_velocity_m_s.empty() || least_normal_velocity_m_s.size() == contacts.size());
  assert(friction_targets.empty() || friction_targets.size() == contacts.size());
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
  const bool any_held_work = std::any_of(bodies.begin(), bodies.end(),
                                         [](const CollisionBody& body) { return body.held.work_J != 0.0; });
  const bool pays = !accelerations.empty() || any_held_work;
  if (pays) entry_motion_ = motion_;  // for pay_contact_work, after the solve
  const bool baumgarte = settings.stabilisation == ContactSettings::Stabilisation::baumgarte;
  rows_.clear();
  for (std::size_t index = 0; index < contacts.size(); ++index) {
    const Contact& contact = contacts[index];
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
    row.velocity_before_m_s = contact_velocity(row, motion_);
    const double v_n = row.velocity_before_m_s.dot(row.normal);
    const bool closes_this_step = v_n * dt_s + contact.separation_m < 0.0;
    const bool bounces =
        settings.restitution > 0.0 && v_n < -settings.restitution_threshold_m_s && closes_this_step;
    // A bouncing contact is compressed where it is (target 0), then restituted; any other may close its
    // gap within the step (speculative) unless its island bounces (below).
    row.target_m_s = bounces ? 0.0 : -std::max(contact.separation_m, 0.0) / dt_s;
    row.bounces = bounces;
    const double excess = std::max(0.0, penetration - settings.slop_m) / dt_s;
    if (!least_normal_velocity_m_s.empty()) {
      row.target_m_s = least_normal_velocity_m_s[index];
      row.bounces = false;
    } else if (baumgarte) {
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
      if (!friction_targets.empty()) {
        row.tangent_target_1_m_s = friction_targets[index].tangential_m_s.dot(row.tangent_1);
        row.tangent_target_2_m_s = friction_targets[index].tangential_m_s.dot(row.tangent_2);
        row.one_sided_friction = friction_targets[index].one_sided;
      }
    }
    rows_.push_back(row);
  }
  // Impact islands: bodies linked by contacts (static and kinematic bodies do not link). Poisson
  // restitution is uniform over an island in which some contact bounces: every contact returns e times its
  // compression impulse. Then the energy change is lambda.b - (1 - e^2) lambda.A.lambda / 2 (targets b),
  // exactly 0 for e = 1 and b = 0; a per-contact e would not bound it (a touching Newton's cradle would
  // gain half its energy). So in a bouncing island every contact, the speculative ones within the margin
  // too, is compressed to target 0: a speculative target -separation/dt < 0 there would take
  // 2 lambda separation/dt of kinetic energy out of an e = 1 impact (a capsule bouncing off one wall while
  // its other end comes within the margin of the next).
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
  for (Row& row : rows_) {
    if (island_bounces_[static_cast<std::size_t>(island(row))])
      row.target_m_s = std::max(row.target_m_s, 0.0);
  }
  // Consecutive rows of one body pair with normals within twice the manifold angle (a cluster of
  // find_contacts: within the angle of its seed) form a block.
  blocks_.clear();
  const double cos_block = std::cos(2.0 * settings.manifold_angle_rad);
  for (std::size_t k = 0; k < rows_.size(); ++k) {
    const Row& row = rows_[k];
    bool joins = false;
    if (!blocks_.empty()) {
      const Block& last = blocks_.back();
      const Row& head = rows_[static_cast<std::size_t>(last.first)];
      joins = last.count < Block::kMaxRows && head.a == row.a && head.b == row.b &&
              head.normal.dot(row.normal) >= cos_block;
    }
    if (!joins) {
      blocks_.emplace_back();
      blocks_.back().first = static_cast<int>(k);
    }
    ++blocks_.back().count;
  }
  for (Block& block : blocks_) {
    for (int i = 0; i < block.count; ++i) {
      const Row& ri = rows_[static_cast<std::size_t>(block.first + i)];
      const Motion& a = motion_[static_cast<std::size_t>(ri.a)];
      const Motion& b = motion_[static_cast<std::size_t>(ri.b)];
      for (int j = 0; j < block.count; ++j) {
        const Row& rj = rows_[static_cast<std::size_t>(block.first + j)];
        block.a[static_cast<std::size_t>(i * Block::kMaxRows + j)] =
            (a.inverse_mass + b.inverse_mass) * ri.normal.dot(rj.normal) +
            ri.r_a.cross(ri.normal).dot(a.inverse_inertia * rj.r_a.cross(rj.normal)) +
            ri.r_b.cross(ri.normal).dot(b.inverse_inertia * rj.r_b.cross(rj.normal));
      }
    }
  }
  report.iterations = sweep(settings, motion_, false, report.converged);
  for (const Row& row : rows_) {
    const double w = relative_velocity(row, motion_, row.normal) - row.target_m_s;
    report.residual_m_s = std::max(report.residual_m_s, std::abs(std::min(w, row.k_normal * row.lambda)));
  }
  // Restitution returns e times the whole compression impulse of every contact of a bouncing island,
  // friction included. With w the velocities after compression, the kinetic energy then changes by
  // (1 + e) lambda.w - (1 - e^2) lambda.A.lambda / 2 over all rows: lambda_n w_n = lambda_n target_n = 0
  // (complementarity, targets 0 in a bouncing island) and lambda_t.w_t <= 0 (friction opposes the slip
  // or the slip is 0), so it never gains. Returning the normal part alone does not bound it: an
  // off-centre contact couples the normal and tangential rows, and e = 1, mu = 0.5 fragments gained up to
  // 4e-2 of their energy in one impact. For a sticking contact the contact velocity leaves at -e times its
  // approach (tangential restitution e); for one slipping throughout, friction stays mu times the normal.
  //
  // That holds for the impulses the sweeps converge to. Short of convergence (the iteration cap, or a
  // Gauss-Seidel cycle between the normal and friction rows of nearly parallel contacts) a contact can end
  // the compression separating while it still pushes (lambda_n w_n > 0), and e times that push adds energy:
  // two e = 1, mu = 0.5 fragments touching at two points 1.8 deg apart gained 3.6e-3 J (1.3e-4 of the box's
  // energy) after 1,000 sweeps. So each island's restitution is scaled down, from e, to what keeps its
  // kinetic energy (in the frame of any static or kinematic body it touches) from rising over the impact.
  // With Lambda_r the compression impulse of row r and u_r its contact velocity, Kelvin's theorem gives the
  // energy change of impulses as Lambda.(u_before + u_after) / 2; restituting s Lambda after compression
  // changes it by dE(s) = compression + s Lambda.u_c + s^2 Lambda.A.Lambda / 2 (coefficients below). Where
  // the impulses converged, dE(e) <= 0 and e stays (to a rounding margin).
  const auto impulse_of = [](const Row& row) {
    return Vec3(row.lambda * row.normal + row.lambda_tangent_1 * row.tangent_1 +
                row.lambda_tangent_2 * row.tangent_2);
  };
  const auto restitutes = [&](const Row& row) {
    return row.lambda > 0.0 && island_bounces_[static_cast<std::size_t>(island(row))];
  };
  // Only impacts pay for it: resting contacts, and resting_forces' solves, have no bouncing island.
  if (std::any_of(rows_.begin(), rows_.end(), restitutes)) {
    island_energy_.assign(bodies.size(), IslandEnergy{});
    unit_response_ = motion_;
    for (Motion& m : unit_response_) m.v = m.omega = Vec3::Zero();
    for (const Row& row : rows_) {
      if (!restitutes(row)) continue;
      const Vec3 impulse = impulse_of(row);
      const Vec3 after = contact_velocity(row, motion_);
      IslandEnergy& energy = island_energy_[static_cast<std::size_t>(island(row))];
      energy.compression_J += 0.5 * impulse.dot(row.velocity_before_m_s + after);
      energy.linear_J += impulse.dot(after);
      energy.magnitude_J += std::abs(impulse.dot(row.velocity_before_m_s));
      apply(row, unit_response_, impulse);
    }
    for (const Row& row : rows_) {
      if (!restitutes(row)) continue;
      island_energy_[static_cast<std::size_t>(island(row))].quadratic_J +=
          impulse_of(row).dot(contact_velocity(row, unit_response_));
    }
    for (IslandEnergy& energy : island_energy_) {
      energy.restitution = restitution_energy_cap(settings.restitution, energy.compression_J, energy.linear_J,
                                                  energy.quadratic_J, 1e-12 * energy.magnitude_J);
      if (energy.restitution < settings.restitution) ++report.restitution_capped;
    }
    for (const Row& row : rows_) {
      if (restitutes(row))
        apply(row, motion_,
              island_energy_[static_cast<std::size_t>(island(row))].restitution * impulse_of(row));
    }
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (motion_[i].inverse_mass == 0.0 && motion_[i].inverse_inertia.isZero(0.0)) continue;
    bodies[i].v_BO_O_m_s = motion_[i].v;
    bodies[i].omega_B_rad_s = bodies[i].q_OB.toRotationMatrix().transpose() * motion_[i].omega;
  }
  const bool any_push = !baumgarte && std::any_of(rows_.begin(), rows_.end(),
                                                  [](const Row& r) { return r.push_target_m_s > 0.0; });
  if (any_push) {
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
  }
  if (pays && (any_push || any_held_work)) pay_contact_work(bodies, accelerations, dt_s, any_push, report);
  for (CollisionBody& body : bodies) body.held = HeldWork{};
  return report;
}

}  // namespace breakup::engine::collision_detail
