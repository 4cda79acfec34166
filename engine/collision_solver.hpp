#pragma once
// Internal to the collision library: projected Gauss-Seidel on the contact LCP, with scratch buffers
// sized once so that a solve does not allocate.
#include <array>
#include <span>
#include <vector>

#include "engine/collision.hpp"

namespace breakup::engine::collision_detail {

/// The restitution coefficient that an impact island gets, e or less: with the island's kinetic energy
/// changing by dE(s) = compression_J + s linear_J + s^2 quadratic_J / 2 when its compression impulses are
/// returned s times, e when dE(e) <= rounding_J, else the largest s in [0, e] with dE(s) <= 0, else the s of
/// least dE.
double restitution_energy_cap(double e, double compression_J, double linear_J, double quadratic_J,
                              double rounding_J);

class ContactSolver {
 public:
  /// Sizes the scratch for up to `contacts` contacts among `bodies` bodies.
  void reserve(std::size_t contacts, std::size_t bodies);

  /// Friction's aim for one contact in resting_forces' solve (accelerations for velocities): the relative
  /// tangential value it drives towards instead of 0 (O axes, normal part ignored) and whether it may only
  /// push towards it (the half of its disc on the target's side: it never pushes along a real slip).
  struct FrictionTarget {
    Vec3 tangential_m_s = Vec3::Zero();
    bool one_sided = false;
  };

  /// `least_normal_velocity_m_s`, when given (one per contact), replaces every row's target: no bounce, no
  /// stabilisation (resting_forces, where the "velocities" are accelerations); `friction_targets` (one per
  /// contact, or empty: 0, both sides) then sets friction's aim.
  /// `accelerations` (one per body, or empty: none): what the bodies are under, against which the
  /// split-impulse projection does work (paid from the island's kinetic energy, see the .cpp).
  SolveReport solve(const ContactSettings& settings, std::span<CollisionBody> bodies,
                    std::span<const Contact> contacts, double dt_s,
                    std::span<const double> least_normal_velocity_m_s = {},
                    std::span<const FrictionTarget> friction_targets = {},
                    std::span<const BodyAcceleration> accelerations = {});

  /// After solve: one body of `body`'s island (bodies linked by the solve's contacts, static and
  /// kinematic ones not linking; joined to the held islands where it paid their work), the same for all
  /// of the island.
  int island_of(int body);

 private:
  struct Row {
    int a = 0;
    int b = 0;
    Vec3 r_a = Vec3::Zero();  ///< [m] contact point from a's centre of mass, O axes
    Vec3 r_b = Vec3::Zero();
    Vec3 normal = Vec3::Zero();
    Vec3 tangent_1 = Vec3::Zero();
    Vec3 tangent_2 = Vec3::Zero();
    double k_normal = 0.0;  ///< [1/kg] effective inverse mass along the normal
    double k_tangent_1 = 0.0;
    double k_tangent_2 = 0.0;
    double target_m_s =
        0.0;  ///< [m/s] least normal velocity after the compression solve (<= 0 unless Baumgarte)
    bool bounces = false;  ///< approaching faster than the threshold and closing within the step (e > 0)
    double push_target_m_s = 0.0;       ///< [m/s] least normal pseudo-velocity (split impulse)
    double tangent_target_1_m_s = 0.0;  ///< [m/s] tangential velocities friction aims at (0 but for
    double tangent_target_2_m_s = 0.0;  ///< resting_forces)
    bool one_sided_friction = false;    ///< friction only towards the tangential target (FrictionTarget)
    double lambda = 0.0;                ///< [N s] accumulated normal impulse
    double lambda_tangent_1 = 0.0;
    double lambda_tangent_2 = 0.0;
    Vec3 velocity_before_m_s = Vec3::Zero();  ///< [m/s] contact velocity of b relative to a before the solve
  };
  struct Motion {
    Vec3 v = Vec3::Zero();      ///< [m/s] O axes
    Vec3 omega = Vec3::Zero();  ///< [rad/s] O axes
    double inverse_mass = 0.0;
    Mat3 inverse_inertia = Mat3::Zero();  ///< O axes
  };

  /// Up to 4 consecutive normal rows of one body pair with normals within the manifold angle (one manifold
  /// of find_contacts), solved together exactly inside the Gauss-Seidel sweep.
  struct Block {
    static constexpr int kMaxRows = 4;
    int first = 0;  ///< first row in rows_
    int count = 0;
    std::array<double, kMaxRows * kMaxRows> a{};  ///< [1/kg] J M^-1 J^T of the normal rows, row-major
  };

  static double relative_velocity(const Row& row, const std::vector<Motion>& motion, const Vec3& direction);
  static Vec3 contact_velocity(const Row& row, const std::vector<Motion>& motion);
  static void apply(const Row& row, std::vector<Motion>& motion, const Vec3& impulse);
  /// Sweeps until converged (see the measure in the .cpp); `push` solves the pseudo-velocity LCP (normal
  /// only) instead of the real one.
  int sweep(const ContactSettings& settings, std::vector<Motion>& motion, bool push, bool& converged);

  /// Exact solution of the block's normal LCP given the other rows' impulses (the least-violation active
  /// set of all 2^count); applies the impulse change.
  void solve_block(const Block& block, std::vector<Motion>& motion, bool push);

  /// After the velocity solve and the projection (when `projected`): what each island's resolve and its
  /// held wrench's work since the last resolve would add, taken from its kinetic energy.
  void pay_contact_work(std::span<CollisionBody> bodies, std::span<const BodyAcceleration> accelerations,
                        double dt_s, bool projected, SolveReport& report);

  std::vector<Row> rows_;
  std::vector<Block> blocks_;
  std::vector<int> island_parent_;    ///< union-find over bodies linked by contacts (dynamic bodies only)
  std::vector<char> island_bounces_;  ///< per island root: some contact of the island bounces
  std::vector<Motion> motion_;
  std::vector<Motion> pseudo_;
  std::vector<Motion> sweep_start_;    ///< motion at the start of the current sweep (convergence measure)
  std::vector<Motion> unit_response_;  ///< restitution: the motion the compression impulses alone give
  /// Per island root: the coefficients of restitution_energy_cap, the size of the terms they sum (for the
  /// rounding margin), and the restitution it gives.
  struct IslandEnergy {
    double compression_J = 0.0;
    double linear_J = 0.0;
    double quadratic_J = 0.0;
    double magnitude_J = 0.0;
    double restitution = 0.0;
  };
  std::vector<IslandEnergy> island_energy_;
  /// Per island root: the projection's work against the accelerations, the velocity solve's change of
  /// kinetic energy, the kinetic energy relative to the reference velocity (that of the centre of mass, or
  /// 0 where the island touches a body of infinite mass, taken to be static) and the momentum and mass
  /// for that velocity.
  struct IslandMotion {
    double projection_work_J = 0.0;
    double velocity_solve_J = 0.0;  ///< [J] change of kinetic energy over the velocity solve
    double held_work_J = 0.0;       ///< [J] HeldWork::work_J summed
    double kinetic_J = 0.0;
    Vec3 momentum_kg_m_s = Vec3::Zero();
    double mass_kg = 0.0;
    bool anchored = false;
    bool pays = false;   ///< the excess is positive and there is kinetic energy to pay it with
    double scale = 1.0;  ///< [-] of the motion about the reference velocity, when it pays
  };
  std::vector<IslandMotion> island_motion_;
  std::vector<Motion> entry_motion_;  ///< per body, before the solve (when paying the contact work)
  /// [J] of a body moving at v_m_s and its rate (0 for infinite mass)
  static double kinetic_energy(const Motion& m, const Vec3& v_m_s);
};

}  // namespace breakup::engine::collision_detail
