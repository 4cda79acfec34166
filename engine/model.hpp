#pragma once
// The immutable Model of one run (built once from a CaseSpec) and its mutable value-type State.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/aerothermo.hpp"
#include "engine/assembly.hpp"
#include "engine/atmosphere.hpp"
#include "engine/body_vector.hpp"
#include "engine/collision.hpp"
#include "engine/contact_phase.hpp"
#include "engine/frames.hpp"
#include "engine/interpenetration.hpp"
#include "engine/mesh.hpp"
#include "engine/shadow.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

/// A rigid body as the integrator sees it: one group of components of the joint graph. Body frame B:
/// vehicle-frame axes, origin at the centre of mass (every body of a run has the same axes).
struct BodyModel {
  std::string name;                     ///< stable name (docs/config.md "Body names")
  std::vector<std::size_t> components;  ///< indices into the case's components, sorted
  TriangleMesh mesh_B;                  ///< [m] surface in body axes about the centre of mass
  PanelSet panels_B;                    ///< one panel per triangle of mesh_B
  AeroPanels aero_panels_B;             ///< panels_B laid out for the load kernel
  TriangleMesh collision_mesh_B;  ///< [m] what collides (body axes); mesh_B unless coarser ones are given
  BodySolid solid_B;     ///< its components' closed collision solids (body axes): inside tests and depths
  double mass_kg = 0.0;  ///< [kg] initial mass
  Mat3 inertia_B_kg_m2 = Mat3::Zero();  ///< [kg m^2] about the centre of mass, body axes, at the initial mass
  Vec3 com_in_vehicle_m =
      Vec3::Zero();                 ///< [m] centre of mass in the vehicle frame (where B sits in the vehicle)
  double reference_length_m = 0.0;  ///< [m] Knudsen length: largest bounding-box extent
  double nose_radius_m = 0.0;       ///< [m] stagnation heat-flux radius
  double surface_area_m2 = 0.0;     ///< [m^2] total wetted-or-not surface, for re-radiation
  double bounding_radius_m = 0.0;   ///< [m] largest vertex distance from the centre of mass
  Material material;                ///< thermal properties (those of the most massive component)
  std::optional<PointMassAero> point_mass;  ///< set: drag from a coefficient, no panel method, no heating
  HeatBridgeEnds heat_bridge_ends;          ///< set when engine.aero.heat_flux_bridge_ends is limit_altitude
};

/// A component as the fragmentation needs it: bodies are built from these when they appear.
struct ComponentModel {
  std::string name;
  TriangleMesh mesh_V;  ///< [m] surface in the vehicle frame
  RigidMass mass;       ///< exact mass properties in the vehicle frame
  Material material;
  TriangleMesh collision_mesh_V;  ///< [m] collision surface in the vehicle frame (mesh_V unless coarser)
};

struct Model {
  std::vector<BodyModel> bodies;  ///< the bodies at the start (later ones: State::bodies[i].model)
  std::vector<ComponentModel> components;
  Assembly assembly;
  std::vector<BodyNameSpec> body_names;
  std::string case_name;
  CollisionSpec collision;
  Atmosphere atmosphere;
  EnvironmentSpec environment;
  EngineSettings engine;
  InitialSpec initial;
  TerminationSpec termination;
  OutputSpec output;
};

/// Builds the model: components with exact mass properties, the joint graph, and the bodies at the
/// start (components joined by joints or release mountings whose trigger has not fired).
Model build_model(const CaseSpec& spec);

/// The rigid body made of `components` (sorted indices): mass properties combined exactly, meshes merged,
/// panels, stable name. Allocates: called when a body appears, not per step.
BodyModel build_body(const Model& model, std::span<const std::size_t> components);

/// Stable name of the body made of `components` (docs/config.md "Body names").
std::string body_name(const Model& model, std::span<const std::size_t> components);

/// [J] A body's kinetic energy by source, since the body came into being (entry or split), in two parts:
/// translation relative to the Earth, m v^2 / 2, and rotation at the inertial rate, omega_BI . I(m) omega_BI
/// / 2 (inertia scaled by the mass left, as the equations of motion have it). Each part less its created_*
/// and its sources is what no source explains, the budget's residual (integration error). Works are
/// integrated with the body over each step; the contact terms are the changes at the resolves (impulses,
/// split-impulse and held-work payments).
struct EnergyBudget {
  struct Part {
    double created_J = 0.0;    ///< when the body came into being
    double held_J = 0.0;       ///< held resting-contact force . v, or its moment . omega_BI
    double contacts_J = 0.0;   ///< changes at the contact resolves
    double mass_loss_J = 0.0;  ///< carried off by melted mass (all that is left at demise)
  };
  Part translation;
  Part rotation;
  double aero_force_J = 0.0;   ///< aerodynamic force . v
  double gravity_J = 0.0;      ///< m g . v
  double frame_J = 0.0;        ///< the Earth-fixed frame's centrifugal force . v (Coriolis does no work)
  double aero_moment_J = 0.0;  ///< aerodynamic moment . omega_BI (Euler's gyroscopic term does none)
  double explained_translation_J() const {
    return translation.created_J + translation.held_J + translation.contacts_J + translation.mass_loss_J +
           aero_force_J + gravity_J + frame_J;
  }
  double explained_rotation_J() const {
    return rotation.created_J + rotation.held_J + rotation.contacts_J + rotation.mass_loss_J + aero_moment_J;
  }
};

/// [N m s] A body's angular momentum about its centre of mass by source, since the body came into being, in
/// the inertial axes I (the Earth-fixed axes at t = 0, not turning): H_I = R_IB I(m) omega_BI. Point gravity
/// makes no moment about the centre of mass and omega_BI is inertial, so these are all the sources; H_I less
/// them is the residual (integration error). Impulses are integrated with the body over each step.
struct AngularMomentumBudget {
  Vec3 created_I_N_m_s = Vec3::Zero();    ///< when the body came into being
  Vec3 aero_I_N_m_s = Vec3::Zero();       ///< angular impulse of the aerodynamic moment
  Vec3 held_I_N_m_s = Vec3::Zero();       ///< angular impulse of the held resting-contact moments
  Vec3 contacts_I_N_m_s = Vec3::Zero();   ///< changes at the contact resolves
  Vec3 mass_loss_I_N_m_s = Vec3::Zero();  ///< carried off by melted mass (I scales with m: dI/dt omega)
  Vec3 explained_I_N_m_s() const {
    return created_I_N_m_s + aero_I_N_m_s + held_I_N_m_s + contacts_I_N_m_s + mass_loss_I_N_m_s;
  }
};

/// [J] The two parts of a body's kinetic energy (EnergyBudget).
struct KineticEnergy {
  double translation_J = 0.0;
  double rotation_J = 0.0;
};

/// Dynamic state of one body.
struct BodyState {
  std::shared_ptr<const BodyModel> model;  ///< what the body is made of (shared by copies of the State)
  Vec3 r_BF_F_m = Vec3::Zero();            ///< [m] centre of mass, ECEF
  Vec3 v_BF_F_m_s = Vec3::Zero();          ///< [m/s] Earth-relative velocity, ECEF components
  Quat q_FB = Quat::Identity();            ///< attitude: body -> ECEF components
  Vec3 omega_BI_B_rad_s = Vec3::Zero();    ///< [rad/s] inertial angular velocity, body axes
  double temperature_K = 0.0;              ///< [K] lumped temperature
  double mass_kg = 0.0;                    ///< [kg] current mass (melting removes mass)
  bool demised = false;                    ///< mass reached zero
  bool alive = true;                       ///< false once the body has split into others
  std::vector<std::uint8_t> shadowed;      ///< per panel: 1 = shadowed during the current step
  /// Resting-contact wrench held over the current step (CollisionWorld::resting_forces): force and moment
  /// about the centre of mass at the step's start, ECEF axes, turning over the step at the turn rate.
  Vec3 contact_force_F_N = Vec3::Zero();          ///< [N]
  Vec3 contact_moment_F_Nm = Vec3::Zero();        ///< [N m]
  Vec3 contact_turn_rate_F_rad_s = Vec3::Zero();  ///< [rad/s] ECEF axes
  HeldWork contact_held;  ///< that wrench's work since the last resolve, which pays it (CollisionBody::held)
  /// dopri5's last stage of the step that ended here: the rates at this state while
  /// State::last_stage_is_now (first same as last), so the next step's first stage, and its accelerations
  /// without the held contacts (what the next resolve pays against).
  BodyVector last_stage_rates = BodyVector::Zero();
  BodyAcceleration last_stage_contact_free;
  EnergyBudget budget;                    ///< where its kinetic energy came from since it came into being
  AngularMomentumBudget momentum_budget;  ///< where its angular momentum came from
};

/// [J] A body's kinetic energy in the budget's two parts.
KineticEnergy kinetic_energy(const BodyState& body);

/// The rotation from Earth-fixed (F) to inertial (I) components at flight time `t_s`: the Earth has turned by
/// earth_rate t about z since t = 0, when the two coincide.
Quat rotation_IF(double earth_rate_rad_s, double t_s);

/// [N m s] A body's angular momentum about its centre of mass, R_IB I(m) omega_BI, in inertial axes.
Vec3 angular_momentum_I(const BodyState& body, const Quat& q_IF);

/// Sets what the body has when it comes into being (entry or split) at `q_IF`: the energy and momentum
/// budgets' created terms, every source zero.
void start_budgets(BodyState& body, const Quat& q_IF);

/// Work counted over a run so far (copied into RunCounters at its end).
struct StepCounters {
  std::uint64_t steps_accepted = 0;       ///< integrator steps accepted (engine.max_steps bounds them)
  std::uint64_t steps_rejected = 0;       ///< integrator steps rejected by the error control
  std::uint64_t aero_evaluations = 0;     ///< panel-method evaluations
  std::uint64_t shadow_rays = 0;          ///< flow-shadowing rays cast
  std::uint64_t shadow_rays_traced = 0;   ///< of those, traced by Embree
  std::uint64_t shadow_rays_proved = 0;   ///< of those, answered by a self-hit proof
  std::uint64_t first_stages_reused = 0;  ///< dopri5 steps that reused the last stage (first same as last)
  CollisionCounters collisions;
};

/// The whole mutable state of a run (MuJoCo's mjData without the scratch): everything that changes its
/// results or its counters from here on. A copy continued in a fresh Workspace is the same run
/// (tests/engine/state_test.cpp); the Workspace holds only scratch and the phase timers.
struct State {
  double t_s = 0.0;                ///< [s] flight time
  std::uint64_t output_index = 0;  ///< samples recorded so far; the next sample is at output_index * interval
  std::vector<BodyState> bodies;   ///< every body so far, in order of appearance; split ones stay, not alive
  std::vector<std::uint8_t> fired;  ///< per Assembly trigger: 1 once it has fired
  double dt_next_s = 0.0;           ///< [s] step the adaptive integrator proposes next
  std::uint64_t fixed_steps = 0;    ///< rk4: whole steps taken; the grid time is fixed_steps * dt_s exactly
  /// BodyState::last_stage_rates are the rates at this state (dopri5, nothing but the integration changed it
  /// since): the next step reuses them as its first stage.
  bool last_stage_is_now = false;
  bool finished = false;
  StepCounters counters;
  /// Per body (same index as `bodies`, filled as they appear): the self-hit proofs its shadow rays are
  /// answered from (engine/shadow.hpp). Carried here, not in the Workspace: which rays Embree traces can
  /// change its answer for a ray at a shared triangle edge, so a continued run needs the same proofs.
  std::vector<SelfHitProofs> shadow_proofs;
};

/// Most bodies a run can have had: every split ends a body and starts at least two, and there are at most
/// component_count - 1 splits. Buffers are sized to this once.
std::size_t body_capacity(const Model& model);

/// The entry-interface state of the model: every body at the start moves rigidly with the vehicle.
State initial_state(const Model& model);

}  // namespace breakup::engine
