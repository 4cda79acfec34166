#pragma once
// What one run records. One field list drives the HDF5 schema, CSV export and test diffs.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace breakup::engine {

/// One recorded quantity of a body sample: `width` consecutive doubles in a sample row.
struct SampleField {
  std::string_view name;         ///< dataset name, with its unit suffix
  int width;                     ///< 1 (scalar), 3 (vector) or 4 (quaternion wxyz)
  std::string_view unit;         ///< SI unit string, "1" when dimensionless
  std::string_view description;  ///< what it is, frame included
};

/// The body sample layout, in row order.
inline constexpr std::array<SampleField, 41> kBodySampleFields{{
    {"t_s", 1, "s", "flight time since the entry interface"},
    {"altitude_m", 1, "m", "WGS-84 geodetic height of the centre of mass"},
    {"latitude_deg", 1, "deg", "WGS-84 geodetic latitude"},
    {"longitude_deg", 1, "deg", "longitude, east positive"},
    {"speed_m_s", 1, "m/s", "Earth-relative speed |v_BF_F|"},
    {"r_BF_F_m", 3, "m", "centre-of-mass position in the Earth-fixed frame (ECEF)"},
    {"v_BF_F_m_s", 3, "m/s", "Earth-relative velocity in ECEF components"},
    {"q_FB_wxyz", 4, "1", "attitude quaternion mapping body to ECEF components, scalar first"},
    {"omega_B_rad_s", 3, "rad/s", "inertial angular velocity in body axes (what a rate gyro measures)"},
    {"mach", 1, "1", "freestream Mach number"},
    {"knudsen", 1, "1", "freestream Knudsen number on the body's largest extent"},
    {"dynamic_pressure_Pa", 1, "Pa", "0.5 rho V^2"},
    {"drag_N", 1, "N", "aerodynamic force component against the Earth-relative velocity"},
    {"heat_flux_stag_W_m2", 1, "W/m^2", "stagnation-point heat flux"},
    {"heat_flux_max_W_m2", 1, "W/m^2", "largest panel heat flux"},
    {"temperature_K", 1, "K", "lumped body temperature"},
    {"mass_kg", 1, "kg", "body mass"},
    {"shadowed_fraction", 1, "1", "fraction of windward panel area shadowed from the flow"},
    {"energy_translation_J", 1, "J", "translational kinetic energy m v^2 / 2, v relative to the Earth"},
    {"energy_translation_created_J", 1, "J", "it when the body came into being (entry or split)"},
    {"work_aero_force_J", 1, "J", "work of the aerodynamic force since then"},
    {"work_gravity_J", 1, "J", "work of gravity"},
    {"work_frame_J", 1, "J", "work of the Earth-fixed frame's centrifugal force (Coriolis does none)"},
    {"work_held_force_J", 1, "J", "work of the held resting-contact forces"},
    {"energy_contacts_translation_J", 1, "J", "its changes at the contact resolves"},
    {"energy_mass_loss_translation_J", 1, "J", "carried off by melted mass"},
    {"energy_translation_residual_J", 1, "J", "translational energy less the seven above: integration error"},
    {"energy_rotation_J", 1, "J", "rotational kinetic energy omega_BI . I omega_BI / 2, inertial rate"},
    {"energy_rotation_created_J", 1, "J", "it when the body came into being (entry or split)"},
    {"work_aero_moment_J", 1, "J", "work of the aerodynamic moment since then"},
    {"work_held_moment_J", 1, "J", "work of the held resting-contact moments"},
    {"energy_contacts_rotation_J", 1, "J", "its changes at the contact resolves"},
    {"energy_mass_loss_rotation_J", 1, "J", "carried off by melted mass"},
    {"energy_rotation_residual_J", 1, "J", "rotational energy less the five above: integration error"},
    {"angular_momentum_I_N_m_s", 3, "N*m*s",
     "angular momentum about the centre of mass R_IB I omega_BI, inertial axes (Earth-fixed axes at t = 0)"},
    {"angular_momentum_created_I_N_m_s", 3, "N*m*s", "it when the body came into being (entry or split)"},
    {"angular_impulse_aero_I_N_m_s", 3, "N*m*s", "angular impulse of the aerodynamic moment since then"},
    {"angular_impulse_held_I_N_m_s", 3, "N*m*s", "angular impulse of the held resting-contact moments"},
    {"angular_momentum_contacts_I_N_m_s", 3, "N*m*s", "its changes at the contact resolves"},
    {"angular_momentum_mass_loss_I_N_m_s", 3, "N*m*s", "carried off by melted mass"},
    {"angular_momentum_residual_I_N_m_s", 3, "N*m*s",
     "angular momentum less the five above: integration error"},
}};

/// Number of doubles in one sample row.
constexpr std::size_t body_sample_width() {
  std::size_t width = 0;
  for (const auto& field : kBodySampleFields) width += static_cast<std::size_t>(field.width);
  return width;
}

/// Offset of a field in a sample row; returns body_sample_width() if the name is unknown.
constexpr std::size_t body_sample_offset(std::string_view name) {
  std::size_t offset = 0;
  for (const auto& field : kBodySampleFields) {
    if (field.name == name) return offset;
    offset += static_cast<std::size_t>(field.width);
  }
  return offset;
}

/// A rigid body that recorded under a track's name: a track starts with one and gains another each time a
/// split leaves a child with the parent's name but fewer components (docs/config.md "Body names").
struct TrackSegment {
  double t_start_s = 0.0;                    ///< [s] flight time of its first row
  std::vector<std::string> components;       ///< the case's component names it holds, in file order
  std::array<double, 3> com_in_vehicle_m{};  ///< [m] its centre of mass in the vehicle frame (the origin of
                                             ///< its body frame B; B has the vehicle's axes)
};

/// The time series of one body: `rows` samples of body_sample_width() doubles, row-major.
struct BodyTrack {
  std::string name;
  std::vector<double> rows;
  std::vector<TrackSegment> segments;  ///< what the track's rows are of, in time order
  std::size_t sample_count() const { return rows.size() / body_sample_width(); }
};

/// The largest residual of one budget over a track: |residual| / (|created| + sum |source|) at the worst
/// sample, the scale at least kBudgetScaleFloor (a body that barely moves is judged against that).
struct BudgetResidual {
  double relative = 0.0;    ///< [-] largest relative residual
  double t_s = 0.0;         ///< [s] flight time of that sample
  std::string_view source;  ///< the source term that changed most since the sample before it
};
/// [J] or [N m s]: the least scale of a relative budget residual.
inline constexpr double kBudgetScaleFloor = 1e-9;

/// A track's three budgets (docs/output.md): translational and rotational energy, angular momentum.
struct TrackBudgetCheck {
  BudgetResidual translation;
  BudgetResidual rotation;
  BudgetResidual angular_momentum;
  /// The largest of the three and its name ("translation", "rotation", "angular momentum").
  std::pair<std::string_view, const BudgetResidual*> worst() const;
};
TrackBudgetCheck check_budgets(const BodyTrack& track);

/// Two bodies found inside each other by the interpenetration monitor (engine/interpenetration.hpp), which
/// tests every vertex of each body's collision surface against the other's closed collision solids,
/// independently of the contact search.
struct Interpenetration {
  double t_s = 0.0;                    ///< [s] flight time of the check
  std::string body_inside;             ///< the body whose vertex lies inside the other
  std::string body_solid;              ///< the body whose closed solid holds that vertex
  std::string component_solid;         ///< the component of body_solid that holds it
  double depth_m = 0.0;                ///< [m] the vertex's distance to that component's surface
  std::array<double, 3> vertex_F_m{};  ///< [m] the vertex, ECEF
};

/// Something that happened during a run (trigger fired, demise, termination).
struct Event {
  double t_s = 0.0;         ///< [s] flight time
  double altitude_m = 0.0;  ///< [m] geodetic height of the body concerned
  std::string kind;         ///< "termination", "demise", "fragmentation", ...
  std::string body;         ///< body concerned
  std::string detail;       ///< free text, e.g. "altitude 63 km reached"
};

/// How a run ended. Numerical/physical failure is a status, never a crash.
enum class RunStatus : std::int32_t {
  completed = 0,
  failed_nonfinite = 1,
  failed_step_size = 2,
  failed_capacity = 3,
  failed_interpenetration = 4,  ///< two bodies inside each other deeper than collision.max_interpenetration_m
  failed_embree =
      5  ///< Embree reported a device or scene error: the flow shadows are unknown (message: the error)
};

constexpr std::string_view to_string(RunStatus status) {
  switch (status) {
    case RunStatus::completed:
      return "completed";
    case RunStatus::failed_nonfinite:
      return "failed_nonfinite";
    case RunStatus::failed_step_size:
      return "failed_step_size";
    case RunStatus::failed_capacity:
      return "failed_capacity";
    case RunStatus::failed_interpenetration:
      return "failed_interpenetration";
    case RunStatus::failed_embree:
      return "failed_embree";
  }
  return "unknown";
}

/// Engine work counters, written with the results (docs/output.md "Root attributes").
struct RunCounters {
  std::uint64_t steps_accepted = 0;      ///< integrator steps accepted
  std::uint64_t steps_rejected = 0;      ///< integrator steps rejected by the error control
  std::uint64_t aero_evaluations = 0;    ///< aerothermal evaluations (all bodies)
  std::uint64_t shadow_rays = 0;         ///< flow-shadowing rays cast
  std::uint64_t shadow_rays_traced = 0;  ///< of those, traced by Embree
  std::uint64_t shadow_rays_proved = 0;  ///< of those, answered blocked by a self-hit proof
  std::uint64_t contact_steps = 0;       ///< steps that started with contacts to resolve
  std::uint64_t contacts = 0;            ///< contact points resolved, summed over those steps
  std::uint64_t pgs_iterations = 0;      ///< PGS sweeps of the velocity solve, summed
  std::uint64_t toi_iterations = 0;     ///< conservative-advancement iterations of the time of impact, summed
  std::uint64_t toi_limited_steps = 0;  ///< steps shortened to land on a first contact
  std::uint64_t resting_steps = 0;      ///< steps that held resting-contact forces
  std::uint64_t resting_contacts = 0;   ///< resting contacts held, summed over those steps
  std::uint64_t restitution_capped = 0;  ///< impact islands whose restitution was lowered (SolveReport)
  double pgs_max_residual_m_s = 0.0;     ///< [m/s] largest PGS residual at the end of a contact solve
  double max_penetration_m = 0.0;        ///< [m] deepest penetration met before a contact solve
  double max_interpenetration_m = 0.0;   ///< [m] deepest vertex of one body inside another's solid at a check
  std::uint64_t interpenetration_checks = 0;  ///< monitor checks (samples, events, new deepest contacts)
};

/// One integer counter of RunCounters as a root attribute of the run file (uint64).
struct CountField {
  std::string_view name;
  std::uint64_t RunCounters::*member;
  std::string_view description;
  bool added_within_schema = false;  ///< added within the schema version: a file without it reads as 0
};

/// One measured value of RunCounters as a root attribute of the run file (float64, name with its unit).
struct MeasureField {
  std::string_view name;
  double RunCounters::*member;
  std::string_view description;
  bool added_within_schema = false;  ///< added within the schema version: a file without it reads as 0
};

/// The integer counters, in attribute order.
inline constexpr std::array<CountField, 15> kRunCountFields{{
    {"steps_accepted", &RunCounters::steps_accepted, "integrator steps accepted"},
    {"steps_rejected", &RunCounters::steps_rejected, "integrator steps rejected by the error control"},
    {"aero_evaluations", &RunCounters::aero_evaluations, "aerothermal evaluations (all bodies)"},
    {"shadow_rays", &RunCounters::shadow_rays, "flow-shadowing rays cast"},
    {"shadow_rays_traced", &RunCounters::shadow_rays_traced,
     "of those, rays Embree traced (the others were answered by the bounds test or a self-hit proof)", true},
    {"shadow_rays_proved", &RunCounters::shadow_rays_proved,
     "of those, rays answered blocked by a self-hit proof, without Embree", true},
    {"contact_steps", &RunCounters::contact_steps, "steps that started with contacts to resolve"},
    {"contacts", &RunCounters::contacts, "contact points resolved, summed over the contact steps"},
    {"pgs_iterations", &RunCounters::pgs_iterations, "PGS sweeps of the contact velocity solve, summed"},
    {"toi_iterations", &RunCounters::toi_iterations,
     "conservative-advancement iterations of the time-of-impact search, summed"},
    {"toi_limited_steps", &RunCounters::toi_limited_steps, "steps shortened to land on a first contact"},
    {"resting_steps", &RunCounters::resting_steps, "steps that held resting-contact forces", true},
    {"resting_contacts", &RunCounters::resting_contacts,
     "resting contacts held, summed over the resting steps", true},
    {"restitution_capped", &RunCounters::restitution_capped,
     "impact islands whose restitution was lowered from e so that they gained no kinetic energy (solves "
     "short of convergence)",
     true},
    {"interpenetration_checks", &RunCounters::interpenetration_checks,
     "interpenetration monitor checks (every recorded sample and event, and every step whose contacts "
     "reached a "
     "new deepest penetration beyond the skin)",
     true},
}};

/// The measured values, in attribute order after the counters.
inline constexpr std::array<MeasureField, 3> kRunMeasureFields{{
    {"pgs_max_residual_m_s", &RunCounters::pgs_max_residual_m_s,
     "[m/s] largest PGS residual of the normal contact LCP at the end of a solve"},
    {"max_penetration_m", &RunCounters::max_penetration_m,
     "[m] deepest penetration met before a contact solve, along the contact's own normal: beyond the skin"
     " it can exceed the least distance out of the solid (max_interpenetration_m, which the monitor measures "
     "at every step that raises this beyond the skin)"},
    {"max_interpenetration_m", &RunCounters::max_interpenetration_m,
     "[m] deepest vertex of one body inside another body's closed collision solid, over the monitor's checks",
     true},
}};

/// [s] Wall-clock time spent in the engine's phases (provenance, not a result: it varies run to run).
struct PhaseTimes {
  double aero_s = 0.0;       ///< [s] panel loads and heating (every stage and sample of every body)
  double shadow_s = 0.0;     ///< [s] flow shadowing (ray casting), once per step
  double collision_s = 0.0;  ///< [s] contact search and solve, time-of-impact step limit
};

/// Everything a run produces.
struct RunRecord {
  std::vector<BodyTrack> bodies;
  std::vector<Event> events;
  RunStatus status = RunStatus::completed;
  std::string message;  ///< human-readable reason for the status
  RunCounters counters;
  double wall_time_s = 0.0;  ///< [s] wall-clock time of the run (provenance, not a result)
  PhaseTimes phase_times;    ///< [s] where engine::run spent it (the rest: integration, events, output)
  /// Per check, every pair inside each other deeper than collision.skin_m (its deepest vertex), time order.
  std::vector<Interpenetration> interpenetrations;
  Interpenetration deepest;  ///< the deepest over the run (depth 0 and no names when none)
};

}  // namespace breakup::engine
