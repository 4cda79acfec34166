#pragma once
// Time stepping: step(const Model&, State&, Workspace&) and run(...) (docs/architecture.md has the pipeline
// order).
#include <array>
#include <memory>

#include "engine/aerothermo.hpp"
#include "engine/contact_phase.hpp"
#include "engine/model.hpp"
#include "engine/record.hpp"

namespace breakup::engine {

class ShadowScene;
struct StageBuffers;
struct CollisionBuffers;

/// Per-run scratch space: the Embree scene (one geometry per body, instanced), the contact phase (one
/// collision body per body) and the integrator buffers, sized once for body_capacity(model) bodies and
/// reused every step, and the phase timers. Nothing in it changes a result: a State continues the same
/// in a fresh Workspace.
class Workspace {
 public:
  /// `embree_device_config` goes to the ShadowScene (rtcNewDevice); the default is ShadowScene's. Tests pass
  /// an invalid one to see a run with a failed Embree device end failed_embree.
  explicit Workspace(const Model& model, const char* embree_device_config = nullptr);
  /// A run without some part of the contact method (ContactMethod), for tests that compare with and
  /// without it.
  Workspace(const Model& model, const ContactMethod& contact_method);
  ~Workspace();
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  /// Adds the geometry of bodies that appeared in `state` since the last call (after a split; a
  /// workspace may also take over a copied State). Allocates only when there are new bodies.
  void sync(const State& state);

  ShadowScene& shadow_scene() { return *shadow_scene_; }
  StageBuffers& stages() { return *stages_; }
  PhaseTimes phase_times;  ///< [s] wall-clock time by phase so far (measurement, not a result)

  ContactPhase& contact_phase() { return *contact_phase_; }
  CollisionBuffers& collision_buffers() { return *collision_buffers_; }

 private:
  Workspace(const Model& model, const char* embree_device_config, const ContactMethod& contact_method);

  std::unique_ptr<ShadowScene> shadow_scene_;
  std::unique_ptr<StageBuffers> stages_;
  std::unique_ptr<ContactPhase> contact_phase_;
  std::unique_ptr<CollisionBuffers> collision_buffers_;
  std::size_t synced_bodies_ = 0;
};

/// Loads and flow conditions of one body at one state (what the recorder and the ODE both need).
struct BodyLoads {
  GasState gas;
  Geodetic geodetic;
  AeroResult aero;
  Vec3 force_F_N = Vec3::Zero();  ///< [N] aerodynamic force, ECEF components
  double speed_m_s = 0.0;         ///< [m/s] Earth-relative speed
  double drag_N = 0.0;            ///< [N] force component against the Earth-relative velocity
};

/// Loads on body `index` of `state` (shadow flags as stored in the state).
BodyLoads body_loads(const Model& model, const State& state, std::size_t index, Workspace& workspace);

/// Recomputes the per-panel shadow flags of every living body for the current state: all bodies in the
/// one scene, posed in a floating origin at the centre of mass of the heaviest body; leeward panels get
/// visibility rays where free-molecular loads reach them (leeward_panels_loaded at the body's own Knudsen
/// number). Returns whether any flag changed. Embree's first error, if any, stays in
/// workspace.shadow_scene().first_error(): shadowing_failed turns it into the run's status.
bool update_shadowing(const Model& model, State& state, Workspace& workspace);

/// When shadowing is on and Embree has reported an error (ShadowScene::first_error), ends the run
/// failed_embree with that error and the flight time, and returns true: the panels' shadow flags are then
/// unknown (a failed device leaves every panel unshadowed), so no result computed from them is kept as
/// completed.
bool shadowing_failed(const Model& model, const State& state, Workspace& workspace, RunRecord& record);

/// The contact phase's first step (ContactPhase::begin_step) for the living bodies at the start of a step,
/// in a floating origin at the heaviest body: their contacts resolved over `dt_s` (PGS, restitution,
/// stabilisation), changing velocities (and, with split impulse, poses) in `state`, and the resting
/// contacts' forces held over the step (BodyState::contact_force_F_N and its moment and turn rate). Returns
/// whether there were contacts. `last_stage_is_now`: the last step's last stage is the derivative at the
/// state now (dopri5's first same as last, before the held contacts are released), and gives the touching
/// bodies' accelerations.
bool resolve_contacts(const Model& model, State& state, Workspace& workspace, double dt_s,
                      bool last_stage_is_now = false);

enum class StepOutcome { advanced, finished, failed };

/// One accepted integration step (adaptive: retried internally until the error test passes), stopping
/// exactly at output times, at the time limit and at time triggers, and within the event tolerance of
/// the termination altitude and of altitude and temperature triggers; a fired trigger splits its body.
StepOutcome step(const Model& model, State& state, Workspace& workspace, RunRecord& record);

/// The interpenetration monitor (engine/interpenetration.hpp) at the state now, run at every recorded sample
/// and event: for every pair of living bodies, the deepest vertex of either inside the other's solid. Adds
/// the pairs deeper than collision.skin_m to record.interpenetrations, keeps record.deepest, and, when
/// collisions are enabled and a depth exceeds collision.max_interpenetration_m, ends the run
/// failed_interpenetration naming the pair, the time and the depth (returns false then).
bool check_interpenetration(const Model& model, const State& state, RunRecord& record);

/// Runs from `state` to termination, recording samples at every output interval: start_run, step until the
/// run finishes or fails, finish_run.
RunRecord run(const Model& model, State& state, Workspace& workspace);

/// The record of a run starting at `state`: its first sample, the triggers due at the start, the monitor's
/// first check (status failed_interpenetration if that fails).
RunRecord start_run(const Model& model, State& state, Workspace& workspace);

/// Ends the record of a run: the monitor's check and a last row of every living body at the final state,
/// the counters (State::counters) and the phase timers.
void finish_run(const Model& model, State& state, Workspace& workspace, RunRecord& record);

/// Appends one sample row for every living body that has not demised to its track (a new track for a new
/// name).
void record_sample(const Model& model, State& state, Workspace& workspace, RunRecord& record);

/// Fires every trigger that is due in `state` (altitude or temperature at or past its value, a time
/// trigger at or before state.t_s) and splits the bodies concerned; returns whether any fired.
bool fire_due_triggers(const Model& model, State& state, Workspace& workspace, RunRecord& record);

/// [-] A body demises when its mass has melted to this fraction of its initial mass. The shape does not
/// shrink as the body melts (density reduced, as TITAN does), so the last of the mass carries the full area:
/// drag, torque and heat over a vanishing mass give accelerations and heating rates ~1/m that no step size
/// resolves (at 1e-6, ATV wing panels failed the step size; CHANGELOG 2026-12-20). At 1e-3 a 13 kg ATV
/// panel-and-hinge pitches at about 400 rad/s (~ f^-1/2) and its thermal time constant
/// m cp / (4 eps sigma T^3 A) is about 13 ms: resolvable. Melting the last 0.1 % takes 0.1 % of the melt
/// time.
inline constexpr double kDemiseMassFraction = 1e-3;

/// [-] The demise is located to within this fraction of the body's initial mass.
inline constexpr double kDemiseLocationFraction = 1e-9;

/// [K] The onset of melting (a body heating through its melt temperature, where the lumped model switches
/// from warming to melting, a kink in the rates) is located to within this and the body set to its melt
/// temperature, so that no step integrates across the switch.
inline constexpr double kMeltOnsetTolerance_K = 1e-6;

/// [K] Temperature triggers are located to within this.
inline constexpr double kTemperatureEventTolerance_K = 1e-3;

}  // namespace breakup::engine
