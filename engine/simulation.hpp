#pragma once
// Time stepping: step(const Model&, State&, Workspace&) and run(...) (docs/architecture.md has the pipeline
// order).
#include <memory>

#include "engine/aerothermo.hpp"
#include "engine/model.hpp"
#include "engine/record.hpp"

namespace breakup::engine {

class ShadowScene;
struct StageBuffers;

/// Per-run scratch space: the Embree scene and integrator buffers. Sized once, reused every step.
class Workspace {
 public:
  explicit Workspace(const Model& model);
  ~Workspace();
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  ShadowScene& shadow_scene() { return *shadow_scene_; }
  StageBuffers& stages() { return *stages_; }
  std::uint64_t shadow_rays = 0;       ///< rays cast so far
  std::uint64_t aero_evaluations = 0;  ///< panel-method evaluations so far

 private:
  std::unique_ptr<ShadowScene> shadow_scene_;
  std::unique_ptr<StageBuffers> stages_;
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

/// Loads on body `index` in `state` (shadow flags as stored in the state).
BodyLoads body_loads(const Model& model, const State& state, std::size_t index, Workspace& workspace);

/// Recomputes the per-panel shadow flags of every body for the current state.
void update_shadowing(const Model& model, State& state, Workspace& workspace);

enum class StepOutcome { advanced, finished, failed };

/// One accepted integration step (adaptive: retried internally until the error test passes), stopping exactly
/// at output times, at the time limit, and within event_tolerance_m of the termination altitude.
StepOutcome step(const Model& model, State& state, Workspace& workspace, RunRecord& record);

/// Runs from `state` to termination, recording samples at every output interval.
RunRecord run(const Model& model, State& state, Workspace& workspace);

/// Appends one sample row for every body to the record's tracks.
void record_sample(const Model& model, const State& state, Workspace& workspace, RunRecord& record);

}  // namespace breakup::engine
