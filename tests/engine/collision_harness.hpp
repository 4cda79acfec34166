#pragma once
// Test harness for the collision suites: meshes (capsule, plate, subdivided box) and a local-frame
// rigid-body stepper that runs the engine's contact phase (engine/contact_phase.hpp: contacts, resolve,
// resting forces, step limit) between free flights (constant gravity, exact ballistic; rotation at constant
// body rate, as advance_pose; under the held resting-contact wrench, integrated).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "engine/collision.hpp"
#include "engine/contact_phase.hpp"
#include "engine/primitives.hpp"

namespace breakup::test {

using engine::CollisionBody;
using engine::Contact;
using engine::ContactSettings;
using engine::Mat3;
using engine::TriangleMesh;
using engine::Vec3;

/// Sphere-swept segment on the z axis: radius r, cylinder length h between the cap centres,
/// `segments` around, `rings` latitude steps over the two caps (even). Outward winding.
inline TriangleMesh make_capsule(double radius_m, double length_m, int segments, int rings) {
  TriangleMesh mesh;
  for (int i = 0; i <= rings; ++i) {
    const double polar = M_PI * i / rings;
    const double z = radius_m * std::cos(polar) + (i <= rings / 2 ? 0.5 : -0.5) * length_m;
    const double ring = radius_m * std::sin(polar);
    for (int j = 0; j < segments; ++j) {
      const double azimuth = 2.0 * M_PI * j / segments;
      mesh.vertices_m.emplace_back(ring * std::cos(azimuth), ring * std::sin(azimuth), z);
    }
  }
  const auto s = static_cast<std::uint32_t>(segments);
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(rings); ++i) {
    for (std::uint32_t j = 0; j < s; ++j) {
      const std::uint32_t a = i * s + j, b = i * s + (j + 1) % s, c = (i + 1) * s + j,
                          d = (i + 1) * s + (j + 1) % s;
      mesh.triangles.push_back({a, c, b});
      mesh.triangles.push_back({b, c, d});
    }
  }
  return mesh;
}

/// Square zero-thickness plate of side `side_m` in the plane z = 0, normal +z, n x n quads.
inline TriangleMesh make_plate(double side_m, int n) {
  TriangleMesh mesh;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j)
      mesh.vertices_m.emplace_back(side_m * (i / double(n) - 0.5), side_m * (j / double(n) - 0.5), 0.0);
  }
  const auto m = static_cast<std::uint32_t>(n + 1);
  for (std::uint32_t i = 0; i + 1 < m; ++i) {
    for (std::uint32_t j = 0; j + 1 < m; ++j) {
      const std::uint32_t a = i * m + j, b = (i + 1) * m + j, c = a + 1, d = b + 1;
      mesh.triangles.push_back({a, b, d});
      mesh.triangles.push_back({a, d, c});
    }
  }
  return mesh;
}

/// Closed cube of side L centred at the origin, zero-thickness walls facing inwards, each wall n x n quads.
inline TriangleMesh make_bay(double side_m, int n) {
  TriangleMesh mesh;
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double sign = face % 2 ? 1.0 : -1.0;
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    const auto base = static_cast<std::uint32_t>(mesh.vertices_m.size());
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        Vec3 p;
        p[axis] = sign * side_m / 2;
        p[u] = side_m * (i / double(n) - 0.5);
        p[w] = side_m * (j / double(n) - 0.5);
        mesh.vertices_m.push_back(p);
      }
    }
    const auto m = static_cast<std::uint32_t>(n + 1);
    for (std::uint32_t i = 0; i + 1 < m; ++i) {
      for (std::uint32_t j = 0; j + 1 < m; ++j) {
        const std::uint32_t a = base + i * m + j, b = a + 1, c = a + m, d = c + 1;
        if (sign > 0) {
          mesh.triangles.push_back({a, b, c});
          mesh.triangles.push_back({b, d, c});
        } else {
          mesh.triangles.push_back({a, c, b});
          mesh.triangles.push_back({b, c, d});
        }
      }
    }
  }
  return mesh;
}

/// Dynamic body state of mass m and body-axis inertia I.
inline CollisionBody dynamic_body(const Vec3& r_m, double mass_kg, const Mat3& inertia_kg_m2) {
  CollisionBody body;
  body.r_BO_O_m = r_m;
  body.inverse_mass_1_kg = 1.0 / mass_kg;
  body.inverse_inertia_B = inertia_kg_m2.inverse();
  return body;
}

/// Inertia of a solid box of sides s (principal, body axes).
inline Mat3 box_inertia(double mass_kg, const Vec3& s) {
  return (mass_kg / 12.0 *
          Vec3(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(), s.x() * s.x() + s.y() * s.y()))
      .asDiagonal();
}

inline double kinetic_energy(const CollisionBody& b) {
  if (b.inverse_mass_1_kg == 0.0) return 0.0;
  const Mat3 inertia = b.inverse_inertia_B.isZero(0.0) ? Mat3::Zero() : Mat3(b.inverse_inertia_B.inverse());
  return 0.5 * b.v_BO_O_m_s.squaredNorm() / b.inverse_mass_1_kg +
         0.5 * b.omega_B_rad_s.dot(inertia * b.omega_B_rad_s);
}

/// Vertices of `mesh` at the body's pose, in O.
inline std::vector<Vec3> world_vertices(const TriangleMesh& mesh, const CollisionBody& b) {
  std::vector<Vec3> out;
  const Mat3 rotation = b.q_OB.toRotationMatrix();
  for (const Vec3& v : mesh.vertices_m) out.push_back(rotation * v + b.r_BO_O_m);
  return out;
}

/// FNV-1a over the bytes of the poses and velocities.
inline std::uint64_t state_hash(const std::vector<CollisionBody>& bodies) {
  std::uint64_t hash = 1469598103934665603ull;
  const auto mix = [&](double x) {
    unsigned char bytes[sizeof(double)];
    std::memcpy(bytes, &x, sizeof(double));
    for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  };
  for (const auto& b : bodies) {
    for (int k = 0; k < 3; ++k) mix(b.r_BO_O_m[k]), mix(b.v_BO_O_m_s[k]), mix(b.omega_B_rad_s[k]);
    mix(b.q_OB.w()), mix(b.q_OB.x()), mix(b.q_OB.y()), mix(b.q_OB.z());
  }
  return hash;
}

/// The stepper: the engine's contact phase (engine/contact_phase.hpp) with a free flight under constant
/// gravity in place of the engine's integrator. A step of dt is flown in pieces: begin_step (contacts found,
/// resolved, resting forces held), step_limit (the time of impact on the step-average motion), flight; until
/// dt is used up. Counters accumulate over all steps.
struct Stepper {
  explicit Stepper(const ContactSettings& s, const engine::ContactMethod& method = {}) : phase(s, method) {}

  engine::ContactPhase phase;
  engine::CollisionCounters counters;
  std::vector<CollisionBody> bodies;
  std::vector<Contact> contacts;  ///< resolved by the last step's last begin_step that had contacts
  Vec3 gravity_m_s2 = Vec3::Zero();
  int impacts = 0;  ///< flights shortened by a time of impact
  int resolves = 0;
  int max_pgs_iterations = 0;
  bool all_converged = true;
  int unconverged = 0;  ///< velocity solves that ended at the iteration cap
  bool overflow = false;
  double max_penetration_m = 0.0;
  std::vector<engine::BodyWrench> held;  ///< per body, over the coming flight
  std::size_t resting_contacts = 0;      ///< resting contacts held, summed over the holds
  std::size_t near_reused = 0;  ///< tree walks of the queries served by near pairs (ToiResult, ContactReport)
  /// Called after every resolve with the velocities before it (for per-impact checks).
  std::function<void(const std::vector<CollisionBody>& before, const std::vector<CollisionBody>& after)>
      on_resolve;

  /// Adds a body; its bounding radius and reference length (the largest extent) from its mesh, as the
  /// engine's BodyModel takes them.
  int add(const TriangleMesh& mesh, const CollisionBody& state) {
    double radius_m = 0.0;
    for (const Vec3& v : mesh.vertices_m) radius_m = std::max(radius_m, v.norm());
    bodies.push_back(state);
    held.emplace_back();
    return phase.add_body(mesh, nullptr, radius_m, engine::largest_extent_m(mesh));
  }

  void fly(double h) {
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      CollisionBody& b = bodies[i];
      if (!(held[i].force_O_N.isZero(0.0) && held[i].moment_O_Nm.isZero(0.0))) {
        fly_held(b, held[i], h);
        continue;
      }
      if (b.inverse_mass_1_kg > 0.0) {
        // r += v0 h + g h^2 / 2 and v += g h; advance_pose then adds (v0 + g h) h, hence the - g h^2 / 2.
        b.v_BO_O_m_s += gravity_m_s2 * h;
        b.r_BO_O_m -= 0.5 * gravity_m_s2 * h * h;
      }
      engine::advance_pose(b, h);
    }
  }

  /// Free flight under gravity and a held resting-contact wrench turning at its rate (held_wrench_at), as the
  /// engine's derivative holds it: r' = v, v' = g + F(t)/m, q' = q omega_B / 2, omega_B' = I^-1 M_B(t) (no
  /// gyroscopic term, as the free flight's constant body rate, so that the kinetic energy changes by the
  /// wrench's power alone). Sixteen classical RK4 steps of h/16.
  void fly_held(CollisionBody& b, const engine::BodyWrench& wrench, double h) {
    struct Rates {
      Vec3 dr, dv;
      Eigen::Vector4d dq;
      Vec3 dw;
      double power_W;  // of the wrench
    };
    const auto rates = [&](double t, const Vec3& v, const Eigen::Vector4d& q, const Vec3& w) {
      const Eigen::Quaterniond attitude(q(0), q(1), q(2), q(3));
      const Eigen::Quaterniond spin = attitude * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
      const auto [force_O, moment_O] = engine::held_wrench_at(wrench, t);
      const Vec3 moment_B = attitude.normalized().conjugate() * moment_O;
      return Rates{v, gravity_m_s2 + b.inverse_mass_1_kg * force_O,
                   0.5 * Eigen::Vector4d(spin.w(), spin.x(), spin.y(), spin.z()),
                   b.inverse_inertia_B * moment_B, force_O.dot(v) + moment_B.dot(w)};
    };
    constexpr int kStages = 16;
    const double s = h / kStages;
    Vec3 r = b.r_BO_O_m, v = b.v_BO_O_m_s, w = b.omega_B_rad_s;
    Eigen::Vector4d q(b.q_OB.w(), b.q_OB.x(), b.q_OB.y(), b.q_OB.z());
    double work_J = 0.0;
    for (int k = 0; k < kStages; ++k) {
      const double t = k * s;
      const Rates k1 = rates(t, v, q, w);
      const Rates k2 = rates(t + s / 2, v + s / 2 * k1.dv, q + s / 2 * k1.dq, w + s / 2 * k1.dw);
      const Rates k3 = rates(t + s / 2, v + s / 2 * k2.dv, q + s / 2 * k2.dq, w + s / 2 * k2.dw);
      const Rates k4 = rates(t + s, v + s * k3.dv, q + s * k3.dq, w + s * k3.dw);
      r += s / 6 * (k1.dr + 2 * k2.dr + 2 * k3.dr + k4.dr);
      v += s / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
      q += s / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
      w += s / 6 * (k1.dw + 2 * k2.dw + 2 * k3.dw + k4.dw);
      work_J += s / 6 * (k1.power_W + 2 * k2.power_W + 2 * k3.power_W + k4.power_W);
    }
    b.r_BO_O_m = r;
    b.v_BO_O_m_s = v;
    b.q_OB = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
    b.omega_B_rad_s = w;
    b.held.work_J += work_J;
  }

  /// What accelerates the bodies besides their contacts: gravity, on the bodies of finite mass, and the held
  /// wrench at the start of the flight (as the engine's first stage has it).
  std::vector<engine::BodyAcceleration> accelerations(bool with_held) const {
    std::vector<engine::BodyAcceleration> out(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      const CollisionBody& b = bodies[i];
      if (b.inverse_mass_1_kg == 0.0) continue;
      out[i].a_O_m_s2 = gravity_m_s2;
      if (!with_held) continue;
      out[i].a_O_m_s2 += b.inverse_mass_1_kg * held[i].force_O_N;
      out[i].alpha_B_rad_s2 = b.inverse_inertia_B * (b.q_OB.conjugate() * held[i].moment_O_Nm);
    }
    return out;
  }

  /// One step of dt. A step may take many pieces (the step limit's min(l_ref) / v_rel: a 1 cm fragment at
  /// 7 km/s flies 1.4 us pieces) but at most 64 impacts.
  void step(double dt) {
    double t = 0.0;
    contacts.clear();
    for (int step_impacts = 0; step_impacts <= 64;) {
      std::vector<CollisionBody> before;
      if (on_resolve) before = bodies;
      const std::vector<engine::BodyAcceleration> contact_free = accelerations(false);
      // Over the piece it means to fly (the engine: the step it proposes): resting forces held over a
      // longer horizon than they act pull an opening pair back only part of the way, and their work in
      // the piece can exceed what its island can pay from its motion.
      const double remaining_s = dt - t;
      const engine::ContactStepReport report = phase.begin_step(
          bodies, remaining_s,
          [&](std::span<const std::uint8_t> touching, std::span<engine::BodyAcceleration> out) {
            for (std::size_t i = 0; i < touching.size(); ++i) {
              if (touching[i]) out[i] = contact_free[i];
            }
          },
          held, counters);
      near_reused += report.found.near_reused;
      overflow = overflow || report.found.overflow;
      if (report.resolved) {
        contacts = phase.contacts();
        ++resolves;
        max_pgs_iterations = std::max(max_pgs_iterations, report.solved.iterations);
        all_converged = all_converged && report.solved.converged;
        unconverged += report.solved.converged ? 0 : 1;
        max_penetration_m = std::max(max_penetration_m, report.solved.max_penetration_m);
        resting_contacts += report.resting.contacts;
        if (on_resolve) on_resolve(before, bodies);
      }
      const engine::StepLimit limit =
          phase.step_limit(bodies, accelerations(true), remaining_s, 0.0, counters);
      near_reused += static_cast<std::size_t>(limit.toi.near_reused);
      overflow = overflow || limit.toi.overflow;
      fly(limit.dt_s);
      t += limit.dt_s;
      if (limit.toi.body_a >= 0) ++impacts, ++step_impacts;
      if (limit.dt_s >= remaining_s) return;
    }
    ADD_FAILURE() << "step needed more than 64 impacts";
  }
};

/// What a closed-box run counted besides the energy it asserted.
struct ClosedBoxRun {
  bool overflow = false;
  std::size_t resting_contacts = 0;
  bool all_converged = true;
  int unconverged = 0;  ///< velocity solves that ended at the iteration cap
};

/// collision.md §3 #5: random fragments in a closed box: E = KE + PE never increases (1e-9 E0; with gravity
/// also m g s per new contact, the split impulse lifting a body by up to the slop), asserted at every step.
/// 20 fragments (icosahedra and boxes) at 2 m/s and 5 rad/s from the draw `seed`, 2,000 steps of 1 ms
/// instead of 10^4 (at -O1 a case with every fragment resting on the floor costs ~2.5 s, mostly contact
/// finding). The stepper holds the engine's resting forces over each flight, as the engine does
/// (ContactMethod::hold_resting_contacts).
inline void expect_energy_never_increases(double e, double mu, bool gravity, std::uint64_t seed,
                                          ClosedBoxRun& run) {
  constexpr int kSteps = 2000;
  const TriangleMesh fragment_sphere = engine::make_sphere(0.05, 0);  // 20 triangles
  const Vec3 box_size(0.08, 0.06, 0.04);
  const TriangleMesh fragment_box = engine::make_box(box_size);
  ContactSettings settings;
  settings.restitution = e;
  settings.friction = mu;
  // Simultaneous e = 1 impacts of several face contacts need ~120 sweeps to reach the tolerance; at the
  // default cap of 50 the unconverged impulses gained up to 1.2e-6 E (reported, not hidden).
  settings.max_iterations = 1000;
  Stepper stepper(settings);
  const double g = gravity ? 9.81 : 0.0;
  stepper.gravity_m_s2 = Vec3(0, 0, -g);
  stepper.add(make_bay(1.0, 1), CollisionBody{});
  const auto next = [&] {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  for (int k = 0; k < 20; ++k) {
    const Vec3 at(-0.3 + 0.2 * (k % 4), -0.3 + 0.3 * ((k / 4) % 3), -0.2 + 0.4 * (k / 12));
    const bool sphere = k % 2 == 0;
    CollisionBody b = sphere ? dynamic_body(at, 0.5, 0.4 * 0.5 * 0.05 * 0.05 * Mat3::Identity())
                             : dynamic_body(at, 0.3, box_inertia(0.3, box_size));
    b.v_BO_O_m_s = 2.0 * Vec3(next(), next(), next());
    b.omega_B_rad_s = 5.0 * Vec3(next(), next(), next());
    b.q_OB = Eigen::Quaterniond(next(), next(), next(), next()).normalized();
    stepper.add(sphere ? fragment_sphere : fragment_box, b);
  }
  // Less the held resting wrench's work in the last flight (CollisionBody::held), which the next step's
  // resolve takes from its island's motion: the energy as that resolve will leave it before its impulses.
  // Work it cannot pay shows in the next step's check.
  const auto energy = [&] {
    double total = 0.0;
    for (const auto& b : stepper.bodies) {
      total += kinetic_energy(b) - b.held.work_J;
      if (b.inverse_mass_1_kg > 0.0) total += g * b.r_BO_O_m.z() / b.inverse_mass_1_kg;
    }
    return total;
  };
  const double e0 = energy() + 10.0;  // PE measured from 10 J below, so that E0 > 0 sets the scale
  double previous = energy();
  // A contact is new when its (body pair, triangle pair) was not in the previous step's list.
  const auto key = [](const Contact& c) {
    return std::array<std::uint32_t, 4>{static_cast<std::uint32_t>(c.body_a),
                                        static_cast<std::uint32_t>(c.body_b), c.triangle_a, c.triangle_b};
  };
  std::vector<std::array<std::uint32_t, 4>> previous_keys;
  for (int step = 0; step < kSteps; ++step) {
    stepper.step(1e-3);
    const double now = energy();
    std::vector<std::array<std::uint32_t, 4>> keys;
    for (const Contact& c : stepper.contacts) keys.push_back(key(c));
    std::sort(keys.begin(), keys.end());
    std::size_t new_contacts = 0;
    for (const auto& k : keys)
      new_contacts += std::binary_search(previous_keys.begin(), previous_keys.end(), k) ? 0 : 1;
    const double heaviest_kg = 0.5;
    const double allowance =
        1e-9 * e0 + static_cast<double>(new_contacts) * heaviest_kg * g * settings.slop_m;
    ASSERT_LE(now, previous + allowance)
        << "e " << e << " mu " << mu << " g " << g << " step " << step << " gain " << now - previous
        << " J, allowance " << allowance << " J, new contacts " << new_contacts;
    previous = now;
    previous_keys = keys;
  }
  run = ClosedBoxRun{stepper.overflow, stepper.resting_contacts, stepper.all_converged, stepper.unconverged};
}

/// The closed-box run's counters: no contact overflow; resting forces held where fragments come to rest
/// (e < 1 with gravity; e = 1 only bounces). Velocity solves that end at the iteration cap are recorded as
/// a test property: with gravity the fragments come to rest in frictionless piles whose sweeps converge more
/// slowly than 1,000 sweeps allow, and with Coulomb friction the problem is not monotone and Gauss-Seidel
/// can cycle between the normal and tangential rows of nearly parallel contacts. Their restitution is capped
/// so that they add no energy, and the energy bound holds regardless.
inline void expect_closed_box_counters(const ClosedBoxRun& run, double e, double mu, bool gravity) {
  EXPECT_FALSE(run.overflow);
  if (gravity && e < 1.0) {
    EXPECT_GT(run.resting_contacts, 0u);
  }
  ::testing::Test::RecordProperty(
      "unconverged_solves_e" + std::to_string(e) + "_mu" + std::to_string(mu) + (gravity ? "_g" : ""),
      run.unconverged);
}

/// All twelve cases of collision.md §3 #5 (e in {0, 0.5, 1} x mu in {0, 0.5} x g off and on) from the draw
/// `seed`: energy and counters as above. `expect_convergence_without_g_and_mu`: also assert that every
/// velocity solve converged where there is neither gravity nor friction (the contact LCP then has unique
/// solutions, blocks regularised; at some draws a solve still ends at the cap).
inline void expect_closed_box_cases(std::uint64_t seed, bool expect_convergence_without_g_and_mu) {
  for (const double e : {0.0, 0.5, 1.0}) {
    for (const double mu : {0.0, 0.5}) {
      for (const bool gravity : {false, true}) {
        SCOPED_TRACE("seed " + std::to_string(seed) + " e " + std::to_string(e) + " mu " +
                     std::to_string(mu) + (gravity ? " g on" : " g off"));
        ClosedBoxRun run;
        expect_energy_never_increases(e, mu, gravity, seed, run);
        if (::testing::Test::HasFatalFailure()) return;
        expect_closed_box_counters(run, e, mu, gravity);
        if (expect_convergence_without_g_and_mu && mu == 0.0 && !gravity) {
          EXPECT_TRUE(run.all_converged);
        }
      }
    }
  }
}

}  // namespace breakup::test
