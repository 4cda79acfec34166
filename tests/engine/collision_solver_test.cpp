// PGS contact solver against a dense LCP oracle and the impact scenarios of reference/collision.md §3
// (#2 velocity swap, #3 oblique impact, #4 Newton's cradle, #10 restitution threshold, #11 friction).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/collision.hpp"
#include "engine/collision_solver.hpp"
#include "engine/primitives.hpp"
#include "tests/engine/collision_harness.hpp"

namespace breakup::test {
namespace {

using engine::make_box;

/// Deterministic uniform numbers in [lo, hi) (splitmix64; no std distributions).
struct Uniform {
  std::uint64_t state;
  double operator()(double lo, double hi) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  Vec3 vec(double lo, double hi) { return {(*this)(lo, hi), (*this)(lo, hi), (*this)(lo, hi)}; }
};

Vec3 momentum(const std::vector<CollisionBody>& bodies) {
  Vec3 p = Vec3::Zero();
  for (const auto& b : bodies) {
    if (b.inverse_mass_1_kg > 0.0) p += b.v_BO_O_m_s / b.inverse_mass_1_kg;
  }
  return p;
}

/// Angular momentum about the origin of O: r x m v + R I_B omega_B.
Vec3 angular_momentum(const std::vector<CollisionBody>& bodies) {
  Vec3 l = Vec3::Zero();
  for (const auto& b : bodies) {
    if (b.inverse_mass_1_kg == 0.0) continue;
    l += b.r_BO_O_m.cross(b.v_BO_O_m_s / b.inverse_mass_1_kg) +
         b.q_OB.toRotationMatrix() * (b.inverse_inertia_B.inverse() * b.omega_B_rad_s);
  }
  return l;
}

double kinetic_energy(const std::vector<CollisionBody>& bodies) {
  double e = 0.0;
  for (const auto& b : bodies) e += test::kinetic_energy(b);
  return e;
}

// Slow obvious oracle: the frictionless compression LCP w = A lambda + q >= 0, lambda >= 0, w.lambda = 0
// with A = J M^-1 J^T (positive definite here: 5 contacts, 18 degrees of freedom), q = J v - target,
// solved by enumerating all active sets, then the Poisson restitution impulse e lambda over the impact
// island (collision.hpp: resolve).
TEST(CollisionSolver, PgsMatchesDenseActiveSetLcpOnRandomProblems) {
  Uniform uniform{42};
  for (int problem = 0; problem < 20; ++problem) {
    ContactSettings settings;
    settings.restitution = 0.5;
    settings.max_iterations = 100000;
    settings.tolerance = 1e-15;
    engine::CollisionWorld world(settings);
    std::vector<CollisionBody> bodies;
    const int n_bodies = 3;
    for (int i = 0; i < n_bodies; ++i) {
      world.add_body(make_box(Vec3(0.2, 0.2, 0.2)));
      Mat3 a;
      for (int r = 0; r < 3; ++r) a.row(r) = uniform.vec(-1.0, 1.0).transpose();
      const Mat3 inertia = a * a.transpose() + 0.3 * Mat3::Identity();
      CollisionBody b = dynamic_body(uniform.vec(-1.0, 1.0), uniform(1.0, 5.0), inertia);
      b.q_OB =
          Eigen::Quaterniond(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
      b.v_BO_O_m_s = uniform.vec(-2.0, 2.0);
      b.omega_B_rad_s = uniform.vec(-3.0, 3.0);
      bodies.push_back(b);
    }
    const int n_contacts = 5;
    std::vector<Contact> contacts;
    for (int k = 0; k < n_contacts; ++k) {
      Contact c;
      constexpr int kPairs[5][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 1}, {1, 2}};
      c.body_a = kPairs[k][0];
      c.body_b = kPairs[k][1];
      c.point_O_m = uniform.vec(-1.0, 1.0);
      c.normal_O = uniform.vec(-1.0, 1.0).normalized();
      c.separation_m = -uniform(0.0, 0.5 * settings.slop_m);  // within the slop: no stabilisation term
      contacts.push_back(c);
    }
    const double dt = 1e-3;
    // Dense system in O axes: generalised velocity u = (v_i, omega_i) per body.
    const int n = 6 * n_bodies;
    Eigen::MatrixXd inverse_mass = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd u(n);
    for (int i = 0; i < n_bodies; ++i) {
      const auto& b = bodies[static_cast<std::size_t>(i)];
      const Mat3 rotation = b.q_OB.toRotationMatrix();
      inverse_mass.block<3, 3>(6 * i, 6 * i) = b.inverse_mass_1_kg * Mat3::Identity();
      inverse_mass.block<3, 3>(6 * i + 3, 6 * i + 3) = rotation * b.inverse_inertia_B * rotation.transpose();
      u.segment<3>(6 * i) = b.v_BO_O_m_s;
      u.segment<3>(6 * i + 3) = rotation * b.omega_B_rad_s;
    }
    Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(n_contacts, n);
    Eigen::VectorXd target(n_contacts);
    Eigen::VectorXd bounce(n_contacts);
    for (int k = 0; k < n_contacts; ++k) {
      const auto& c = contacts[static_cast<std::size_t>(k)];
      const Vec3 ra = c.point_O_m - bodies[static_cast<std::size_t>(c.body_a)].r_BO_O_m;
      const Vec3 rb = c.point_O_m - bodies[static_cast<std::size_t>(c.body_b)].r_BO_O_m;
      jacobian.block<1, 3>(k, 6 * c.body_a) = -c.normal_O.transpose();
      jacobian.block<1, 3>(k, 6 * c.body_a + 3) = -ra.cross(c.normal_O).transpose();
      jacobian.block<1, 3>(k, 6 * c.body_b) = c.normal_O.transpose();
      jacobian.block<1, 3>(k, 6 * c.body_b + 3) = rb.cross(c.normal_O).transpose();
      const double v_n = jacobian.row(k).dot(u);
      // Separation <= 0: the compression target is 0; approaching contacts bounce with e.
      target[k] = 0.0;
      bounce[k] = (v_n < 0.0 && v_n * dt + c.separation_m < 0.0) ? settings.restitution : 0.0;
    }
    const Eigen::MatrixXd a = jacobian * inverse_mass * jacobian.transpose();
    const Eigen::VectorXd q = jacobian * u - target;
    Eigen::VectorXd lambda_ref;
    int solutions = 0;
    for (int mask = 0; mask < (1 << n_contacts); ++mask) {
      std::vector<int> active;
      for (int k = 0; k < n_contacts; ++k) {
        if (mask & (1 << k)) active.push_back(k);
      }
      Eigen::VectorXd lambda = Eigen::VectorXd::Zero(n_contacts);
      if (!active.empty()) {
        const auto m = static_cast<Eigen::Index>(active.size());
        Eigen::MatrixXd a_ss(m, m);
        Eigen::VectorXd q_s(m);
        for (Eigen::Index r = 0; r < m; ++r) {
          q_s[r] = q[active[static_cast<std::size_t>(r)]];
          for (Eigen::Index s = 0; s < m; ++s) {
            a_ss(r, s) = a(active[static_cast<std::size_t>(r)], active[static_cast<std::size_t>(s)]);
          }
        }
        const Eigen::VectorXd lambda_s = a_ss.fullPivLu().solve(-q_s);
        for (Eigen::Index r = 0; r < m; ++r) lambda[active[static_cast<std::size_t>(r)]] = lambda_s[r];
      }
      const Eigen::VectorXd w = a * lambda + q;
      if (lambda.minCoeff() >= -1e-12 && w.minCoeff() >= -1e-12) {
        lambda_ref = lambda;
        ++solutions;
      }
    }
    ASSERT_GE(solutions, 1) << "problem " << problem;
    // All three bodies form one island (contacts 0-1, 1-2, 0-2): if any contact bounces, every contact that
    // carried compression impulse returns e times it.
    const double island_e = bounce.maxCoeff();
    const Eigen::VectorXd u_ref = u + inverse_mass * jacobian.transpose() * ((1.0 + island_e) * lambda_ref);

    const Vec3 p0 = momentum(bodies);
    const Vec3 l0 = angular_momentum(bodies);
    const auto report = world.resolve(bodies, contacts, dt);
    EXPECT_TRUE(report.converged) << "problem " << problem;
    const double scale = u.cwiseAbs().maxCoeff();
    for (int i = 0; i < n_bodies; ++i) {
      const auto& b = bodies[static_cast<std::size_t>(i)];
      const Vec3 omega_O = b.q_OB.toRotationMatrix() * b.omega_B_rad_s;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(b.v_BO_O_m_s[k], u_ref[6 * i + k], 1e-9 * scale) << "problem " << problem;
        EXPECT_NEAR(omega_O[k], u_ref[6 * i + 3 + k], 1e-9 * scale) << "problem " << problem;
      }
    }
    // Equal and opposite impulses conserve momentum and angular momentum about any point.
    EXPECT_LE((momentum(bodies) - p0).norm(), 1e-12 * p0.norm()) << "problem " << problem;
    EXPECT_LE((angular_momentum(bodies) - l0).norm(), 1e-12 * l0.norm()) << "problem " << problem;
  }
}

// One manifold against a static body (a flat patch: 4 points with one normal give a rank-3 LCP matrix,
// and a point 1 um from another makes it ill-conditioned on top): at the default settings (50 sweeps,
// tolerance 1e-10) the manifold's rows are solved together exactly, in at most 3 sweeps, and the velocities
// match the same slow oracle as above (velocities are unique even where the impulses are not).
TEST(CollisionSolver, FlatAndNearDuplicateManifoldsMatchTheDenseLcpAtDefaultSettings) {
  Uniform uniform{7};
  for (int problem = 0; problem < 20; ++problem) {
    ContactSettings settings;
    settings.restitution = 0.5;
    engine::CollisionWorld world(settings);
    world.add_body(make_box(Vec3(1.0, 1.0, 1.0)));
    world.add_body(make_box(Vec3(0.2, 0.2, 0.2)));
    std::vector<CollisionBody> bodies(2);
    Mat3 m;
    for (int r = 0; r < 3; ++r) m.row(r) = uniform.vec(-1.0, 1.0).transpose();
    bodies[1] =
        dynamic_body(uniform.vec(-0.1, 0.1), uniform(1.0, 5.0), m * m.transpose() + 0.1 * Mat3::Identity());
    bodies[1].q_OB =
        Eigen::Quaterniond(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
    const Vec3 normal = uniform.vec(-1.0, 1.0).normalized();
    bodies[1].v_BO_O_m_s = -uniform(0.5, 2.0) * normal + 0.3 * uniform.vec(-1.0, 1.0);
    bodies[1].omega_B_rad_s = uniform.vec(-3.0, 3.0);
    const Vec3 u_axis = normal.unitOrthogonal();
    const Vec3 w_axis = normal.cross(u_axis);
    const Vec3 centre = bodies[1].r_BO_O_m - 0.1 * normal;
    const bool near_duplicate = problem % 2 == 1;
    const std::array<std::array<double, 2>, 4> corners{
        {{-0.1, -0.1},
         {0.1, -0.1},
         {0.1, 0.1},
         {near_duplicate ? 0.1 + 1e-6 : -0.1, near_duplicate ? 0.1 : 0.1}}};
    std::vector<Contact> contacts;
    for (const auto& corner : corners) {
      Contact c;
      c.body_a = 0;
      c.body_b = 1;
      c.point_O_m = centre + corner[0] * u_axis + corner[1] * w_axis;
      c.normal_O = normal;
      c.separation_m = -uniform(0.0, 0.5 * settings.slop_m);  // within the slop: no stabilisation term
      contacts.push_back(c);
    }
    // Dense oracle in O axes for the one dynamic body: u = (v, omega).
    const Mat3 rotation = bodies[1].q_OB.toRotationMatrix();
    Eigen::Matrix<double, 6, 6> inverse_mass = Eigen::Matrix<double, 6, 6>::Zero();
    inverse_mass.block<3, 3>(0, 0) = bodies[1].inverse_mass_1_kg * Mat3::Identity();
    inverse_mass.block<3, 3>(3, 3) = rotation * bodies[1].inverse_inertia_B * rotation.transpose();
    Eigen::Matrix<double, 6, 1> u;
    u << bodies[1].v_BO_O_m_s, rotation * bodies[1].omega_B_rad_s;
    Eigen::Matrix<double, 4, 6> jacobian;
    for (int k = 0; k < 4; ++k) {
      const Vec3 r = contacts[static_cast<std::size_t>(k)].point_O_m - bodies[1].r_BO_O_m;
      jacobian.block<1, 3>(k, 0) = normal.transpose();
      jacobian.block<1, 3>(k, 3) = r.cross(normal).transpose();
    }
    const Eigen::Matrix4d a = jacobian * inverse_mass * jacobian.transpose();
    const Eigen::Vector4d q = jacobian * u;  // targets 0 (the island bounces: every v_n < 0 here)
    ASSERT_LT(q.maxCoeff(), 0.0) << "problem " << problem;
    Eigen::Vector4d lambda_ref = Eigen::Vector4d::Constant(-1.0);
    for (int mask = 0; mask < 16 && lambda_ref.minCoeff() < 0.0; ++mask) {
      std::vector<int> active;
      for (int k = 0; k < 4; ++k) {
        if (mask & (1 << k)) active.push_back(k);
      }
      Eigen::Vector4d lambda = Eigen::Vector4d::Zero();
      if (!active.empty()) {
        const auto n = static_cast<Eigen::Index>(active.size());
        Eigen::MatrixXd a_ss(n, n);
        Eigen::VectorXd q_s(n);
        for (Eigen::Index r = 0; r < n; ++r) {
          q_s[r] = q[active[static_cast<std::size_t>(r)]];
          for (Eigen::Index c = 0; c < n; ++c)
            a_ss(r, c) = a(active[static_cast<std::size_t>(r)], active[static_cast<std::size_t>(c)]);
        }
        Eigen::FullPivLU<Eigen::MatrixXd> lu(a_ss);
        lu.setThreshold(1e-9);
        if (lu.rank() < n) continue;  // rank-deficient set: a smaller one gives the same velocities
        const Eigen::VectorXd lambda_s = lu.solve(-q_s);
        for (Eigen::Index r = 0; r < n; ++r) lambda[active[static_cast<std::size_t>(r)]] = lambda_s[r];
      }
      const Eigen::Vector4d w = a * lambda + q;
      const double scale = q.cwiseAbs().maxCoeff();
      if (lambda.minCoeff() >= -1e-12 * scale && w.minCoeff() >= -1e-12 * scale) lambda_ref = lambda;
    }
    ASSERT_GE(lambda_ref.minCoeff(), -1e-9) << "problem " << problem;
    const Eigen::Matrix<double, 6, 1> u_ref =
        u + inverse_mass * jacobian.transpose() * ((1.0 + settings.restitution) * lambda_ref);
    const auto report = world.resolve(bodies, contacts, 1e-3);
    EXPECT_TRUE(report.converged) << "problem " << problem;
    EXPECT_LE(report.iterations, 3) << "problem " << problem;
    const Vec3 omega_O = rotation * bodies[1].omega_B_rad_s;
    const double scale = u.cwiseAbs().maxCoeff();
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(bodies[1].v_BO_O_m_s[k], u_ref[k], 1e-9 * scale) << "problem " << problem;
      EXPECT_NEAR(omega_O[k], u_ref[3 + k], 1e-9 * scale) << "problem " << problem;
    }
  }
}

/// A world of a static 1 m plate box (body 0) and a 0.4 x 0.2 x 0.1 m box (body 1) of a random mass in
/// 0.5-3 kg at the origin: the impact tests below give the contacts themselves (resolve uses no meshes).
struct BoxOnPlate {
  BoxOnPlate(const ContactSettings& settings, Uniform& uniform) : world(settings), bodies(2) {
    const Vec3 size(0.4, 0.2, 0.1);
    world.add_body(make_box(Vec3(1.0, 1.0, 1.0)));
    world.add_body(make_box(size));
    const double mass = uniform(0.5, 3.0);
    bodies[1] = dynamic_body(Vec3::Zero(), mass, box_inertia(mass, size));
  }
  engine::CollisionWorld world;
  std::vector<CollisionBody> bodies;
};

// §3 #5 at one impact: with friction, restitution that returned only the normal impulse could gain energy
// (an off-centre contact couples the normal and tangential rows). Returning e times the whole compression
// impulse changes the kinetic energy by (1 + e) lambda.w - (1 - e^2) lambda.A.lambda / 2 with lambda.w <= 0
// (complementarity; friction opposes the slip), so KE never increases for e <= 1, and with e = 1 it is
// conserved when the contact sticks (w = 0). Random boxes striking a static plate with a corner.
TEST(CollisionSolver, FrictionalRestitutionNeverGainsEnergy) {
  Uniform uniform{11};
  int sticking = 0;
  for (int problem = 0; problem < 40; ++problem) {
    for (const double e : {0.5, 1.0}) {
      ContactSettings settings;
      settings.restitution = e;
      settings.friction = problem % 2 ? 0.5 : 2.0;  // 2.0: most impacts stick
      settings.max_iterations = 100000;
      settings.tolerance = 1e-15;  // the bound is for the converged impulses
      BoxOnPlate scene(settings, uniform);
      auto& world = scene.world;
      auto& bodies = scene.bodies;
      bodies[1].q_OB =
          Eigen::Quaterniond(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).normalized();
      bodies[1].v_BO_O_m_s = Vec3(uniform(-2.0, 2.0), uniform(-2.0, 2.0), -uniform(0.5, 2.0));
      bodies[1].omega_B_rad_s = uniform.vec(-10.0, 10.0);
      // The lowest corner touches the static plate there (normal +z, plate -> box; resolve uses only the
      // contact, not the meshes).
      Vec3 corner = Vec3::Zero();
      for (int k = 0; k < 8; ++k) {
        const Vec3 c(k & 1 ? 0.2 : -0.2, k & 2 ? 0.1 : -0.1, k & 4 ? 0.05 : -0.05);
        const Vec3 c_O = bodies[1].q_OB * c;
        if (c_O.z() < corner.z()) corner = c_O;
      }
      Contact contact;
      contact.body_a = 0;
      contact.body_b = 1;
      contact.point_O_m = corner;
      contact.normal_O = Vec3::UnitZ();
      contact.separation_m = 0.0;
      const auto contact_velocity = [&] {
        return Vec3(bodies[1].v_BO_O_m_s + (bodies[1].q_OB * bodies[1].omega_B_rad_s).cross(corner));
      };
      const Vec3 approach = contact_velocity();
      if (approach.z() >= 0.0) continue;  // not approaching
      const double ke0 = kinetic_energy(bodies);
      const auto report = world.resolve(bodies, std::span<const Contact>(&contact, 1), 1e-3);
      ASSERT_TRUE(report.converged) << "problem " << problem;
      const double ke1 = kinetic_energy(bodies);
      EXPECT_LE(ke1, ke0 * (1 + 1e-12)) << "problem " << problem << " e " << e;
      // Sticking (the contact velocity leaves at -e times its approach): lambda.w = 0, so with e = 1 the
      // energy is kept exactly.
      if (e == 1.0 && (contact_velocity() + approach).norm() <= 1e-9 * approach.norm()) {
        EXPECT_NEAR(ke1, ke0, 1e-9 * ke0) << "problem " << problem;
        ++sticking;
      }
    }
  }
  EXPECT_GE(sticking, 5);
}

// The restitution an impact island gets when its energy change dE(s) = c + l s + q s^2 / 2 (s the share of
// the compression impulses returned) would be positive at e: the largest root in [0, e], else e, else the
// minimum (closed forms of the parabola).
TEST(CollisionSolver, RestitutionEnergyCapIsTheLargestScaleThatAddsNoEnergy) {
  using engine::collision_detail::restitution_energy_cap;
  EXPECT_EQ(restitution_energy_cap(1.0, -1.0, 0.0, 2.0, 0.0), 1.0);                      // dE(1) = 0: kept
  EXPECT_EQ(restitution_energy_cap(0.5, -1.0, 0.0, 4.0, 0.0), 0.5);                      // dE(0.5) = -0.5
  EXPECT_NEAR(restitution_energy_cap(1.0, -1.0, 0.0, 4.0, 0.0), std::sqrt(0.5), 1e-15);  // -1 + 2 s^2 = 0
  // Compression gained 0.1 but returning the impulse spends it: 0.1 - s + s^2/2 <= 0 from s = 1 - sqrt(0.8).
  EXPECT_EQ(restitution_energy_cap(1.0, 0.1, -1.0, 1.0, 0.0), 1.0);
  // 0.1 - s + 5 s^2 has no root: its minimum, s = 0.1.
  EXPECT_DOUBLE_EQ(restitution_energy_cap(1.0, 0.1, -1.0, 10.0, 0.0), 0.1);
  EXPECT_EQ(restitution_energy_cap(1.0, 0.5, 0.0, 1.0, 0.0), 0.0);  // never <= 0: least dE at s = 0
  EXPECT_EQ(restitution_energy_cap(1.0, -1.0, 0.0, 2.0 + 1e-13, 1e-12), 1.0);  // within the rounding margin
}

// Short of convergence the compression can end with a contact still pushing while it separates, and
// returning e times that push would add energy; the island's restitution is then lowered so that it adds
// none. A box strikes a static plate with an edge (its two lowest corners, nearly level, as the contacts)
// at e = 1, mu = 0.5, and the solve is cut off after 1 to 4 sweeps.
TEST(CollisionSolver, UnconvergedFrictionalImpactsNeverGainEnergy) {
  Uniform uniform{23};
  int capped = 0;
  int solves = 0;
  for (int problem = 0; problem < 400; ++problem) {
    ContactSettings settings;
    settings.restitution = 1.0;
    settings.friction = 0.5;
    settings.max_iterations = 1 + problem % 4;
    BoxOnPlate scene(settings, uniform);
    auto& world = scene.world;
    auto& bodies = scene.bodies;
    // The long edge at y = -0.1, z = -0.05 lowest, tilted about x by 5-30 deg and about y by up to 2 deg.
    bodies[1].q_OB = Eigen::AngleAxisd(uniform(-0.035, 0.035), Vec3::UnitY()) *
                     Eigen::AngleAxisd(uniform(0.09, 0.52), Vec3::UnitX());
    bodies[1].v_BO_O_m_s = Vec3(uniform(-2.0, 2.0), uniform(-2.0, 2.0), -uniform(0.5, 2.0));
    bodies[1].omega_B_rad_s = uniform.vec(-10.0, 10.0);
    std::array<Contact, 2> contacts;
    for (int k = 0; k < 2; ++k) {
      Contact& c = contacts[static_cast<std::size_t>(k)];
      c.body_a = 0;
      c.body_b = 1;
      c.point_O_m = bodies[1].q_OB * Vec3(k ? 0.2 : -0.2, -0.1, -0.05);
      c.normal_O = Vec3::UnitZ();
      c.separation_m = 0.0;
    }
    const double ke0 = kinetic_energy(bodies);
    const auto report = world.resolve(bodies, contacts, 1e-3);
    ++solves;
    capped += report.restitution_capped;
    EXPECT_LE(kinetic_energy(bodies), ke0 * (1 + 1e-12)) << "problem " << problem;
  }
  // The path under test runs: 9 of the 400 islands are capped; without the cap those 9 would gain up to
  // 11 % of their kinetic energy (8.09 J from 7.55 J).
  EXPECT_GE(capped, 5);
  EXPECT_EQ(solves, 400);
}

// §3 #2: equal masses, e = 1, head-on: velocities swap. Boxes (face to face) rather than polygonal spheres,
// so that the contact normal passes exactly through both centres of mass.
TEST(CollisionSolver, HeadOnImpactSwapsOrSharesVelocities) {
  struct Case {
    double e, m1, m2;
  };
  for (const Case c : {Case{1.0, 1.0, 1.0}, Case{0.5, 1.0, 3.0}}) {
    ContactSettings settings;
    settings.restitution = c.e;
    Stepper stepper(settings);
    const Vec3 size(0.2, 0.2, 0.2);
    CollisionBody a = dynamic_body(Vec3(-0.15, 0, 0), c.m1, box_inertia(c.m1, size));
    CollisionBody b = dynamic_body(Vec3(0.15, 0, 0), c.m2, box_inertia(c.m2, size));
    const double v1 = 1.0, v2 = -1.0;
    a.v_BO_O_m_s = Vec3(v1, 0, 0);
    b.v_BO_O_m_s = Vec3(v2, 0, 0);
    stepper.add(make_box(size), a);
    stepper.add(make_box(size), b);
    const Vec3 p0 = momentum(stepper.bodies);
    const double ke0 = kinetic_energy(stepper.bodies);
    for (int k = 0; k < 200; ++k) stepper.step(1e-3);
    ASSERT_GE(stepper.impacts, 1);
    // Newtonian impact of two point masses (reference §3 #2).
    const double v1_after = ((c.m1 - c.e * c.m2) * v1 + (1 + c.e) * c.m2 * v2) / (c.m1 + c.m2);
    const double v2_after = ((c.m2 - c.e * c.m1) * v2 + (1 + c.e) * c.m1 * v1) / (c.m1 + c.m2);
    EXPECT_NEAR(stepper.bodies[0].v_BO_O_m_s.x(), v1_after, 1e-9 * std::abs(v1));
    EXPECT_NEAR(stepper.bodies[1].v_BO_O_m_s.x(), v2_after, 1e-9 * std::abs(v1));
    EXPECT_LE((momentum(stepper.bodies) - p0).norm(), 1e-12 * (c.m1 + c.m2));
    const double mu = c.m1 * c.m2 / (c.m1 + c.m2);
    EXPECT_NEAR(kinetic_energy(stepper.bodies) - ke0, -0.5 * mu * (1 - c.e * c.e) * 4.0, 1e-9 * ke0);
    EXPECT_LE(stepper.bodies[0].omega_B_rad_s.norm() + stepper.bodies[1].omega_B_rad_s.norm(), 1e-9);
  }
}

// §3 #3: oblique, off-centre impact of two rotated boxes, with and without friction: the impulses conserve
// p (1e-10) and L about a fixed point (1e-9), and KE does not increase.
TEST(CollisionSolver, ObliqueOffCentreImpactConservesMomentumAndAngularMomentum) {
  for (const double friction : {0.0, 0.5}) {
    ContactSettings settings;
    settings.restitution = 0.5;
    settings.friction = friction;
    Stepper stepper(settings);
    const Vec3 size_a(0.4, 0.2, 0.1), size_b(0.3, 0.3, 0.3);
    CollisionBody a = dynamic_body(Vec3(-0.6, 0.12, 0.05), 2.0, box_inertia(2.0, size_a));
    CollisionBody b = dynamic_body(Vec3(0.0, 0.0, 0.0), 5.0, box_inertia(5.0, size_b));
    a.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3(0.2, 0.5, 1.0).normalized()));
    b.q_OB = Eigen::Quaterniond(Eigen::AngleAxisd(-0.4, Vec3(1.0, -0.3, 0.4).normalized()));
    a.v_BO_O_m_s = Vec3(3.0, 0.5, -0.2);
    a.omega_B_rad_s = Vec3(0.5, -1.0, 2.0);
    b.omega_B_rad_s = Vec3(-0.2, 0.3, 0.1);
    stepper.add(make_box(size_a), a);
    stepper.add(make_box(size_b), b);
    int checked = 0;
    stepper.on_resolve = [&](const std::vector<CollisionBody>& before,
                             const std::vector<CollisionBody>& after) {
      const Vec3 p0 = momentum(before);
      const Vec3 l0 = angular_momentum(before);
      EXPECT_LE((momentum(after) - p0).norm(), 1e-10 * p0.norm());
      EXPECT_LE((angular_momentum(after) - l0).norm(), 1e-9 * l0.norm());
      EXPECT_LE(kinetic_energy(after), kinetic_energy(before) * (1 + 1e-12));
      ++checked;
    };
    const Vec3 v_before = a.v_BO_O_m_s;
    for (int k = 0; k < 400; ++k) stepper.step(1e-3);
    EXPECT_GE(checked, 1);
    EXPECT_GT((stepper.bodies[0].v_BO_O_m_s - v_before).norm(), 0.5) << "the boxes must have collided";
  }
}

// §3 #4: Newton's cradle of 5 cubes, e = 1. (a) Gaps wider than margin + v dt: pairwise impacts hand v0 on
// to the last cube. (b) Touching: one simultaneous PGS solve; p conserved, KE never above its start.
TEST(CollisionSolver, NewtonsCradle) {
  const Vec3 size(0.1, 0.1, 0.1);
  const double v0 = 1.0;
  for (const bool touching : {false, true}) {
    ContactSettings settings;
    settings.restitution = 1.0;
    Stepper stepper(settings);
    const double pitch = touching ? 0.1 + settings.skin_m : 0.11;
    for (int k = 0; k < 5; ++k) {
      CollisionBody b =
          dynamic_body(Vec3(k * pitch + (k > 0 ? 0.02 : 0.0), 0, 0), 1.0, box_inertia(1.0, size));
      if (k == 0) b.v_BO_O_m_s = Vec3(v0, 0, 0);
      stepper.add(make_box(size), b);
    }
    const double ke0 = kinetic_energy(stepper.bodies);
    const Vec3 p0 = momentum(stepper.bodies);
    for (int step = 0; step < 150; ++step) {
      stepper.step(1e-3);
      EXPECT_LE(kinetic_energy(stepper.bodies), ke0 * (1 + 1e-9)) << "step " << step;
      EXPECT_LE((momentum(stepper.bodies) - p0).norm(), 1e-12 * p0.norm()) << "step " << step;
    }
    if (!touching) {
      EXPECT_NEAR(stepper.bodies[4].v_BO_O_m_s.x(), v0, 1e-6 * v0);
      for (int k = 0; k < 4; ++k)
        EXPECT_LT(stepper.bodies[static_cast<std::size_t>(k)].v_BO_O_m_s.norm(), 1e-6 * v0);
    }
  }
}

// §3 #10: below the restitution threshold no bounce (the body stops on the contact), above it v' = -e v.
TEST(CollisionSolver, RestitutionThreshold) {
  const double threshold = 1.0;
  for (const double speed : {0.5 * threshold, 2.0 * threshold}) {
    ContactSettings settings;
    settings.restitution = 0.5;
    settings.restitution_threshold_m_s = threshold;
    Stepper stepper(settings);
    CollisionBody wall;  // static
    stepper.add(make_plate(2.0, 2), wall);
    const Vec3 size(0.2, 0.2, 0.2);
    CollisionBody box = dynamic_body(Vec3(0, 0, 0.15), 1.0, box_inertia(1.0, size));
    box.v_BO_O_m_s = Vec3(0, 0, -speed);
    stepper.add(make_box(size), box);
    for (int k = 0; k < 300; ++k) stepper.step(1e-3);
    const Vec3 v = stepper.bodies[1].v_BO_O_m_s;
    if (speed < threshold) {
      EXPECT_LE(v.norm(), 1e-12);  // exact 0 up to rounding of the last speculative step (s/dt, s ~ 1e-19 m)
    } else {
      EXPECT_NEAR(v.z(), settings.restitution * speed, 1e-6 * speed);
    }
  }
}

// §3 #11: a block on an incline (gravity tilted by theta instead of the plane): mu >= tan(theta) holds it,
// mu < tan(theta) slides with a = g (sin(theta) - mu cos(theta)).
TEST(CollisionSolver, FrictionOnAnIncline) {
  const double g = 9.81, theta = 20.0 * M_PI / 180.0;
  for (const double mu : {0.5, 0.2}) {
    ContactSettings settings;
    settings.restitution = 0.0;
    settings.friction = mu;
    Stepper stepper(settings);
    stepper.gravity_m_s2 = g * Vec3(std::sin(theta), 0, -std::cos(theta));
    stepper.add(make_plate(100.0, 1), CollisionBody{});
    const Vec3 size(0.2, 0.2, 0.2);
    stepper.add(make_box(size),
                dynamic_body(Vec3(-40, 0, 0.1 + settings.skin_m), 1.0, box_inertia(1.0, size)));
    const double dt = 1e-3;
    double v_half = 0.0;
    for (int k = 1; k <= 1000; ++k) {
      stepper.step(dt);
      if (k == 500) v_half = stepper.bodies[1].v_BO_O_m_s.x();
      if (mu >= std::tan(theta) && k > 100) {
        ASSERT_LT(stepper.bodies[1].v_BO_O_m_s.norm(), 1e-6) << "step " << k;
      }
    }
    if (mu < std::tan(theta)) {
      const double a = (stepper.bodies[1].v_BO_O_m_s.x() - v_half) / (500 * dt);
      const double expected = g * (std::sin(theta) - mu * std::cos(theta));
      EXPECT_NEAR(a, expected, 1e-3 * expected);
    }
  }
}

// The held resting wrench's work since the last resolve (HeldWork) is paid from the kinetic energy of the
// islands it was held in, joined to the resolve's: a box sliding frictionless on a static plate (its one
// contact neither approaching nor penetrating, so the solve itself changes nothing) and a box in free flight
// that was held against it in the last step. Kinetic energy is exact arithmetic here (1e-12 relative).
TEST(CollisionSolver, HeldWorkIsPaidByTheIslandItWasHeldIn) {
  ContactSettings settings;
  settings.friction = 0.0;
  engine::CollisionWorld world(settings);
  const Vec3 size(0.2, 0.2, 0.2);
  const double mass_kg = 2.0;
  world.add_body(make_plate(4.0, 1));
  world.add_body(make_box(size));
  world.add_body(make_box(size));
  std::vector<CollisionBody> start(3);
  start[1] = dynamic_body(Vec3(0, 0, settings.skin_m + 0.1), mass_kg, box_inertia(mass_kg, size));
  start[1].v_BO_O_m_s = Vec3(1.0, 0, 0);  // 1 J, sliding
  start[2] = dynamic_body(Vec3(1.0, 0, 1.0), mass_kg, box_inertia(mass_kg, size));
  start[2].v_BO_O_m_s = Vec3(0, 2.0, 0);  // 4 J, free
  std::vector<Contact> contacts;
  contacts.reserve(settings.max_contacts);
  world.find_contacts(start, contacts);
  ASSERT_FALSE(contacts.empty());
  for (const Contact& c : contacts) ASSERT_EQ(c.body_b + c.body_a, 1);  // box 1 on the plate only
  const auto resolved = [&](engine::HeldWork held_1, engine::HeldWork held_2) {
    std::vector<CollisionBody> bodies = start;
    bodies[1].held = held_1;
    bodies[2].held = held_2;
    world.resolve(bodies, contacts, 1e-3, std::vector<engine::BodyAcceleration>(3));
    EXPECT_EQ(bodies[1].held.work_J, 0.0);  // cleared
    EXPECT_EQ(bodies[1].held.island_body, -1);
    return bodies;
  };
  // Nothing held: the solve leaves both alone.
  std::vector<CollisionBody> after = resolved({}, {});
  EXPECT_NEAR(test::kinetic_energy(after[1]), 1.0, 1e-12);
  EXPECT_NEAR(test::kinetic_energy(after[2]), 4.0, 1e-12);
  // 0.1 J of held work on the sliding box, held against the plate: its 1 J becomes 0.9 J, along +x.
  after = resolved({0.1, 1, true}, {});
  EXPECT_NEAR(test::kinetic_energy(after[1]), 0.9, 1e-12);
  EXPECT_NEAR(after[1].v_BO_O_m_s.normalized().x(), 1.0, 1e-15);
  EXPECT_NEAR(test::kinetic_energy(after[2]), 4.0, 1e-12);
  // The two boxes were held against each other: +5 J and -5 J (each alone depends on the frame, as F.v in
  // ECEF) sum to nothing, and nothing is paid though box 1 alone would have had 1 J to pay with.
  after = resolved({5.0, 1, false}, {-5.0, 1, false});
  EXPECT_NEAR(test::kinetic_energy(after[1]), 1.0, 1e-12);
  EXPECT_NEAR(test::kinetic_energy(after[2]), 4.0, 1e-12);
  // +5.05 J and -5 J: the joined island (on the plate, so about rest) pays 0.05 J of its 5 J, each
  // velocity scaled alike by sqrt(1 - 0.05 / 5).
  after = resolved({5.05, 1, false}, {-5.0, 1, false});
  EXPECT_NEAR(test::kinetic_energy(after[1]) + test::kinetic_energy(after[2]), 4.95, 1e-12);
  EXPECT_NEAR(after[2].v_BO_O_m_s.y(), 2.0 * std::sqrt(0.99), 1e-12);
}

}  // namespace
}  // namespace breakup::test
