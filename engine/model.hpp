#pragma once
// The immutable Model of one run (built once from a CaseSpec) and its mutable value-type State.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/atmosphere.hpp"
#include "engine/frames.hpp"
#include "engine/mesh.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

/// A rigid body as the integrator sees it. Body frame B: vehicle-frame axes, origin at the centre of mass.
struct BodyModel {
  std::string name;
  TriangleMesh mesh_B;                  ///< [m] surface in body axes about the centre of mass
  PanelSet panels_B;                    ///< one panel per triangle of mesh_B
  double mass_kg = 0.0;                 ///< [kg] initial mass
  Mat3 inertia_B_kg_m2 = Mat3::Zero();  ///< [kg m^2] about the centre of mass, body axes, at the initial mass
  Vec3 com_in_vehicle_m =
      Vec3::Zero();                 ///< [m] centre of mass in the vehicle frame (where B sits in the vehicle)
  double reference_length_m = 0.0;  ///< [m] Knudsen length: largest bounding-box extent
  double nose_radius_m = 0.0;       ///< [m] stagnation heat-flux radius
  double surface_area_m2 = 0.0;     ///< [m^2] total wetted-or-not surface, for re-radiation
  Material material;                ///< thermal properties (those of the most massive component)
  std::optional<PointMassAero> point_mass;  ///< set: drag from a coefficient, no panel method, no heating
};

struct Model {
  std::vector<BodyModel> bodies;
  Atmosphere atmosphere;
  EnvironmentSpec environment;
  EngineSettings engine;
  InitialSpec initial;
  TerminationSpec termination;
  OutputSpec output;
};

/// Builds the model; components become one rigid body (multi-body assemblies come with joints).
Model build_model(const CaseSpec& spec);

/// Dynamic state of one body.
struct BodyState {
  Vec3 r_BF_F_m = Vec3::Zero();          ///< [m] centre of mass, ECEF
  Vec3 v_BF_F_m_s = Vec3::Zero();        ///< [m/s] Earth-relative velocity, ECEF components
  Quat q_FB = Quat::Identity();          ///< attitude: body -> ECEF components
  Vec3 omega_BI_B_rad_s = Vec3::Zero();  ///< [rad/s] inertial angular velocity, body axes
  double temperature_K = 0.0;            ///< [K] lumped temperature
  double mass_kg = 0.0;                  ///< [kg] current mass (melting removes mass)
  bool demised = false;                  ///< mass reached zero
  std::vector<std::uint8_t> shadowed;    ///< per panel: 1 = shadowed during the current step
};

struct State {
  double t_s = 0.0;                ///< [s] flight time
  std::uint64_t output_index = 0;  ///< samples recorded so far; the next sample is at output_index * interval
  std::vector<BodyState> bodies;
  double dt_next_s = 0.0;         ///< [s] step the adaptive integrator proposes next
  std::uint64_t fixed_steps = 0;  ///< rk4: whole steps taken; the grid time is fixed_steps * dt_s exactly
  bool finished = false;
};

/// The entry-interface state of the model.
State initial_state(const Model& model);

}  // namespace breakup::engine
