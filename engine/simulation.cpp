#include "engine/simulation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "engine/collision.hpp"
#include "engine/shadow.hpp"
#include "engine/thermal.hpp"

namespace breakup::engine {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

BodyVector pack(const BodyState& body) {
  BodyVector y;
  y.segment<3>(slot::position) = body.r_BF_F_m;
  y.segment<3>(slot::velocity) = body.v_BF_F_m_s;
  y.segment<4>(slot::attitude) << body.q_FB.w(), body.q_FB.x(), body.q_FB.y(), body.q_FB.z();
  y.segment<3>(slot::rate) = body.omega_BI_B_rad_s;
  y(slot::temperature) = body.temperature_K;
  y(slot::mass) = body.mass_kg;
  y.tail<slot::count - slot::held_work>().setZero();  // held work and budget works, from the step's start
  return y;
}

Quat attitude_of(const BodyVector& y) {
  return Quat(y(slot::attitude), y(slot::attitude + 1), y(slot::attitude + 2), y(slot::attitude + 3));
}

void unpack(const BodyVector& y, BodyState& body) {
  body.r_BF_F_m = y.segment<3>(slot::position);
  body.v_BF_F_m_s = y.segment<3>(slot::velocity);
  body.q_FB = attitude_of(y).normalized();
  body.omega_BI_B_rad_s = y.segment<3>(slot::rate);
  body.temperature_K = y(slot::temperature);
  body.mass_kg = std::max(y(slot::mass), 0.0);
}

Vec3 earth_rate_F(const Model& model) {
  return Vec3(0.0, 0.0, model.environment.earth_rate_rad_s);
}

// Point-mass drag coefficient: constant, or interpolated in Mach or log10(Kn), clamped at the table ends.
double point_mass_cd(const PointMassAero& aero, double mach, double knudsen) {
  if (aero.cd_table.empty()) return aero.cd;
  const double x = aero.table_variable == PointMassAero::Variable::mach ? mach : std::log10(knudsen);
  return interpolate_clamped(aero.cd_table, x);
}

/// Adds the wall-clock time of its scope to `total_s` [s].
class PhaseTimer {
 public:
  explicit PhaseTimer(double& total_s) : total_s_(total_s), start_(std::chrono::steady_clock::now()) {}
  ~PhaseTimer() {
    total_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double& total_s_;
  std::chrono::steady_clock::time_point start_;
};

BodyLoads loads_for(const Model& model, const BodyModel& body_model, const BodyState& body,
                    Workspace& workspace, StepCounters& counters) {
  const PhaseTimer timer(workspace.phase_times.aero_s);
  BodyLoads loads;
  loads.geodetic = ecef_to_geodetic(body.r_BF_F_m);
  loads.gas = model.atmosphere.at(loads.geodetic.height_m, model.environment.density_factor);
  loads.speed_m_s = body.v_BF_F_m_s.norm();
  const Vec3 v_air_B =
      -(body.q_FB.conjugate() * body.v_BF_F_m_s);  // the atmosphere co-rotates with the Earth

  Vec3 force_B = Vec3::Zero();
  if (body_model.point_mass) {
    AeroResult& out = loads.aero;
    const double speed = v_air_B.norm();
    out.mach = speed / loads.gas.speed_of_sound_m_s;
    out.knudsen = loads.gas.mean_free_path_m / body_model.reference_length_m;
    out.dynamic_pressure_Pa = 0.5 * loads.gas.density_kg_m3 * speed * speed;
    const double cd = point_mass_cd(*body_model.point_mass, out.mach, out.knudsen);
    if (speed > 0.0)
      force_B = out.dynamic_pressure_Pa * cd * body_model.point_mass->reference_area_m2 * v_air_B / speed;
    out.force_B_N = force_B;
    out.moment_B_Nm = Vec3::Zero();
    out.stagnation_heat_flux_W_m2 =
        stagnation_heat_flux_continuum(model.engine.aero.heat_flux_model, loads.gas, speed,
                                       body_model.nose_radius_m, body.temperature_K, model.engine.aero);
  } else {
    const AeroInput input{
        .gas = loads.gas,
        .v_air_B_m_s = v_air_B,
        .wall_temperature_K = body.temperature_K,
        .reference_length_m = body_model.reference_length_m,
        .nose_radius_m = body_model.nose_radius_m,
        .center_of_mass_B_m = Vec3::Zero(),
        .omega_air_B_rad_s = model.engine.aero.rotational_damping
                                 ? Vec3(body.omega_BI_B_rad_s - body.q_FB.conjugate() * earth_rate_F(model))
                                 : Vec3::Zero(),
        .heat_bridge_ends = &body_model.heat_bridge_ends};
    evaluate_aerothermo(body_model.aero_panels_B, body.shadowed, input, model.engine.aero, loads.aero);
    ++counters.aero_evaluations;
    force_B = loads.aero.force_B_N;
  }
  loads.force_F_N = body.q_FB * force_B;
  loads.drag_N = loads.speed_m_s > 0.0 ? -loads.force_F_N.dot(body.v_BF_F_m_s) / loads.speed_m_s : 0.0;
  return loads;
}

// Whether a step starting at y0 may melt: only one that starts at or above the melt temperature. A step
// starting below it keeps warming in every stage, and the onset is located (kMeltOnsetTolerance_K).
bool step_may_melt(const BodyModel& body_model, const BodyVector& y0) {
  return y0(slot::temperature) >= body_model.material.melt_temperature_K;
}

// The held resting-contact wrench `held_s` into the step (held_wrench_at): force (ECEF axes) and moment (body
// axes at the attitude in `body`).
std::pair<Vec3, Vec3> held_contact_wrench(const BodyState& body, double held_s) {
  if (body.contact_force_F_N.isZero(0.0) && body.contact_moment_F_Nm.isZero(0.0))
    return {Vec3::Zero(), Vec3::Zero()};
  const auto [force_F, moment_F] = held_wrench_at(
      BodyWrench{body.contact_force_F_N, body.contact_moment_F_Nm, body.contact_turn_rate_F_rad_s}, held_s);
  return {force_F, body.q_FB.conjugate() * moment_F};
}

// dy/dt of one body (physics.md §4.2-4.3; thermal §3.5), `held_s` into the step that starts at flight time
// `step_start_s` (for the held contacts and the inertial axes of the momentum budget); with `contact_free`,
// also the accelerations without the held contacts (BodyAcceleration's).
BodyVector derivative(const Model& model, const BodyModel& body_model, const BodyVector& y,
                      bool melting_allowed, BodyState& scratch, Workspace& workspace, StepCounters& counters,
                      double step_start_s, double held_s, BodyAcceleration* contact_free = nullptr) {
  BodyVector dy = BodyVector::Zero();
  unpack(y, scratch);
  if (scratch.demised) return dy;
  const BodyLoads loads = loads_for(model, body_model, scratch, workspace, counters);
  const auto [contact_force_F_N, contact_moment_B_Nm] = held_contact_wrench(scratch, held_s);
  const Vec3 omega_E_F = earth_rate_F(model);
  const Vec3& r = scratch.r_BF_F_m;
  const Vec3& v = scratch.v_BF_F_m_s;
  const double mass = std::max(scratch.mass_kg, 1e-12 * body_model.mass_kg);

  const Vec3 gravity_F_m_s2 = gravity_F(r, model.environment);
  const Vec3 centripetal_F_m_s2 = omega_E_F.cross(omega_E_F.cross(r));
  dy.segment<3>(slot::position) = v;
  dy.segment<3>(slot::velocity) = (loads.force_F_N + contact_force_F_N) / mass + gravity_F_m_s2 -
                                  2.0 * omega_E_F.cross(v) - centripetal_F_m_s2;

  // Attitude relative to ECEF: the body turns at omega_BI minus the Earth's rate, both in body axes.
  const Vec3& omega_BI_B = scratch.omega_BI_B_rad_s;
  const Vec3 omega_BF_B = omega_BI_B - scratch.q_FB.conjugate() * omega_E_F;
  const Quat q_dot = attitude_of(y) * Quat(0.0, omega_BF_B.x(), omega_BF_B.y(), omega_BF_B.z());
  dy.segment<4>(slot::attitude) << 0.5 * q_dot.w(), 0.5 * q_dot.x(), 0.5 * q_dot.y(), 0.5 * q_dot.z();

  // Euler's equations; melting scales the inertia with the mass (shape kept, density reduced, as TITAN does).
  const Mat3 inertia = body_model.inertia_B_kg_m2 * (mass / body_model.mass_kg);
  const Eigen::LDLT<Mat3> inertia_solver(inertia);
  dy.segment<3>(slot::rate) = inertia_solver.solve(loads.aero.moment_B_Nm + contact_moment_B_Nm -
                                                   omega_BI_B.cross(inertia * omega_BI_B));
  // Its power in the collision world's frame (ECEF; the Earth's rate drops out of a pair's sum).
  dy(slot::held_work) = contact_force_F_N.dot(v) + contact_moment_B_Nm.dot(omega_BF_B);
  if (contact_free != nullptr) {
    contact_free->a_O_m_s2 = dy.segment<3>(slot::velocity) - contact_force_F_N / mass;
    // d(omega_BI)/dt; that of omega_BF differs by omega_BF x (R_BF omega_E), ~1e-4 of omega^2: left out.
    contact_free->alpha_B_rad_s2 = dy.segment<3>(slot::rate) - inertia_solver.solve(contact_moment_B_Nm);
  }

  if (!body_model.point_mass) {
    const ThermalRates rates = lumped_thermal_rates(
        body_model.material, scratch.temperature_K, mass, loads.aero.heat_rate_W, body_model.surface_area_m2,
        model.engine.radiation_sink_temperature_K, melting_allowed);
    dy(slot::temperature) = rates.temperature_K_s;
    dy(slot::mass) = rates.mass_kg_s;
  }
  // The energy budget's powers [W] (EnergyBudget): d(m v^2 / 2)/dt and d(omega_BI . I(m) omega_BI / 2)/dt
  // are their sums (the Coriolis force and Euler's gyroscopic term do no work; I scales with m).
  dy(slot::work_aero_force) = loads.force_F_N.dot(v);
  dy(slot::work_gravity) = mass * gravity_F_m_s2.dot(v);
  dy(slot::work_frame) = -mass * centripetal_F_m_s2.dot(v);
  dy(slot::work_held_force) = contact_force_F_N.dot(v);
  dy(slot::mass_loss_translation) = 0.5 * dy(slot::mass) * v.squaredNorm();
  dy(slot::work_aero_moment) = loads.aero.moment_B_Nm.dot(omega_BI_B);
  dy(slot::work_held_moment) = contact_moment_B_Nm.dot(omega_BI_B);
  dy(slot::mass_loss_rotation) = 0.5 * dy(slot::mass) / mass * omega_BI_B.dot(inertia * omega_BI_B);
  // The momentum budget's rates [N m]: d(R_IB I(m) omega_BI)/dt is their sum (inertial axes, which makes a
  // stage's rates the same whichever step evaluates them, as the first-same-as-last reuse needs).
  const Quat q_IB = rotation_IF(model.environment.earth_rate_rad_s, step_start_s + held_s) * scratch.q_FB;
  dy.segment<3>(slot::impulse_aero_moment) = q_IB * loads.aero.moment_B_Nm;
  dy.segment<3>(slot::impulse_held_moment) = q_IB * contact_moment_B_Nm;
  dy.segment<3>(slot::momentum_mass_loss) = q_IB * ((dy(slot::mass) / mass) * (inertia * omega_BI_B));
  return dy;
}

}  // namespace

/// Where an event's margin (event_margin) comes from.
enum class EventKind {
  termination,  ///< the lowest living body reaches the termination altitude
  trigger,      ///< an altitude or temperature trigger is due
  demise,       ///< a body melts to kDemiseMassFraction of its initial mass
  melt_onset,   ///< a body warming below its melt temperature reaches it
};

/// An event a step may cross, located on the step length to within `tolerance` (the margin's unit).
struct EventWatch {
  EventKind kind = EventKind::termination;
  std::size_t trigger = 0;  ///< EventKind::trigger: which
  std::size_t body = 0;     ///< the body whose state the margin reads (not termination)
  double tolerance = 0.0;
};

/// The earliest event crossed by a trial step, at step length time_s.
struct StepEvent {
  EventWatch watch;
  double time_s = 0.0;
};

struct StageBuffers {
  std::vector<std::array<BodyVector, 7>> k;              // per body, per stage
  std::vector<BodyAcceleration> stage_six_contact_free;  // per body: k[.][6]'s accelerations, contacts out
  std::vector<BodyVector> y0, y_new, y_err;
  std::vector<BodyState> scratch;
  std::vector<std::uint8_t> previous_flags;  // shadow flags before the update, one body at a time
  std::vector<std::size_t> group;            // partition of the components
  std::vector<std::size_t> body_of;          // living body holding each component
  std::vector<EventWatch> watches;           // the events this step may cross (watch_events)
  StageBuffers(std::size_t bodies, std::size_t components, std::size_t triggers)
      : k(bodies),
        stage_six_contact_free(bodies),
        y0(bodies),
        y_new(bodies),
        y_err(bodies),
        scratch(bodies),
        group(components),
        body_of(components) {
    watches.reserve(1 + triggers + 2 * bodies);
  }
};

/// Collision scratch: the bodies in the floating origin, sized once.
struct CollisionBuffers {
  std::vector<CollisionBody> bodies;
  std::vector<BodyAcceleration> accelerations;  // step_limit input, per body
  std::vector<BodyWrench> wrenches;             // begin_step's held wrenches, per body
  Vec3 origin_F_m = Vec3::Zero();               ///< [m] the floating origin O of the last fill, ECEF
  explicit CollisionBuffers(std::size_t capacity)
      : bodies(capacity), accelerations(capacity), wrenches(capacity) {}
};

namespace {

/// Index of the heaviest living body (the floating origin sits at its centre of mass).
std::size_t heaviest_body(const State& state) {
  std::size_t heaviest = state.bodies.size();
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive || state.bodies[i].demised) continue;
    if (heaviest == state.bodies.size() || state.bodies[i].mass_kg > state.bodies[heaviest].mass_kg)
      heaviest = i;
  }
  return heaviest;
}

/// Number of bodies that can collide now.
std::size_t colliding_bodies(const Model& model, const State& state) {
  if (!model.collision.enabled) return 0;
  return static_cast<std::size_t>(std::count_if(state.bodies.begin(), state.bodies.end(),
                                                [](const BodyState& b) { return b.alive && !b.demised; }));
}

/// The living bodies in O (ECEF axes, origin at the heaviest body): velocities and rates relative to the
/// Earth, which O shares over a step.
void fill_collision_bodies(const Model& model, const State& state, CollisionBuffers& buffers) {
  buffers.origin_F_m = state.bodies[heaviest_body(state)].r_BF_F_m;
  const Vec3 omega_E_F = earth_rate_F(model);
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    const BodyState& body = state.bodies[i];
    CollisionBody& out = buffers.bodies[i];
    out.enabled = body.alive && !body.demised;
    if (!out.enabled) continue;
    const double mass = std::max(body.mass_kg, 1e-12 * body.model->mass_kg);
    out.r_BO_O_m = body.r_BF_F_m - buffers.origin_F_m;
    out.q_OB = body.q_FB;
    out.v_BO_O_m_s = body.v_BF_F_m_s;
    out.omega_B_rad_s = body.omega_BI_B_rad_s - body.q_FB.conjugate() * omega_E_F;
    out.inverse_mass_1_kg = 1.0 / mass;
    out.inverse_inertia_B = (body.model->inertia_B_kg_m2 * (mass / body.model->mass_kg)).inverse();
    out.held = body.contact_held;
  }
}

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2).
constexpr std::array<std::array<double, 6>, 7> kDopriA{{
    {0, 0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
}};
constexpr std::array<double, 7> kDopriC{0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
constexpr std::array<double, 7> kDopriError{71.0 / 57600,      0,          -71.0 / 16695, 71.0 / 1920,
                                            -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

// One trial step of size dt from buffers.y0 for every living body. Fills y_new (and y_err for dopri5).
// k[0] must hold f(y0).
void trial_step(const Model& model, State& state, Workspace& workspace, StageBuffers& b, double dt) {
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive) continue;
    const BodyModel& bm = *state.bodies[i].model;
    auto& k = b.k[i];
    const bool melting_allowed = step_may_melt(bm, b.y0[i]);
    if (model.engine.integrator == Integrator::rk4) {
      StepCounters& counters = state.counters;
      k[1] = derivative(model, bm, b.y0[i] + 0.5 * dt * k[0], melting_allowed, b.scratch[i], workspace,
                        counters, state.t_s, 0.5 * dt);
      k[2] = derivative(model, bm, b.y0[i] + 0.5 * dt * k[1], melting_allowed, b.scratch[i], workspace,
                        counters, state.t_s, 0.5 * dt);
      k[3] = derivative(model, bm, b.y0[i] + dt * k[2], melting_allowed, b.scratch[i], workspace, counters,
                        state.t_s, dt);
      b.y_new[i] = b.y0[i] + (dt / 6.0) * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3]);
      b.y_err[i].setZero();
      continue;
    }
    for (int stage = 1; stage < 7; ++stage) {
      BodyVector y = b.y0[i];
      for (int j = 0; j < stage; ++j) {
        if (kDopriA[stage][j] != 0.0) y += (dt * kDopriA[stage][j]) * k[j];
      }
      if (stage == 6) b.y_new[i] = y;
      k[stage] = derivative(model, bm, y, melting_allowed, b.scratch[i], workspace, state.counters, state.t_s,
                            dt * kDopriC[stage], stage == 6 ? &b.stage_six_contact_free[i] : nullptr);
    }
    b.y_err[i].setZero();
    for (int j = 0; j < 7; ++j) b.y_err[i] += (dt * kDopriError[j]) * k[j];
  }
}

double error_norm(const Model& model, const State& state, const StageBuffers& b) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive) continue;
    for (int c = 0; c < kControlledSlots; ++c) {
      const double scale =
          model.engine.atol + model.engine.rtol * std::max(std::abs(b.y0[i](c)), std::abs(b.y_new[i](c)));
      const double e = b.y_err[i](c) / scale;
      sum += e * e;
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

// The first living body whose trial state is not finite, as "body 'name' (quantity)"; empty if none.
std::string nonfinite_trial_state(const State& state, const StageBuffers& b) {
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive || b.y_new[i].allFinite()) continue;
    int c = 0;
    while (std::isfinite(b.y_new[i](c))) ++c;
    const char* quantity = c < slot::velocity          ? "position"
                           : c < slot::attitude        ? "velocity"
                           : c < slot::rate            ? "attitude"
                           : c < slot::temperature     ? "angular velocity"
                           : c < slot::mass            ? "temperature"
                           : c < slot::held_work       ? "mass"
                           : c < slot::work_aero_force ? "held contact work"
                                                       : "energy budget";
    return "body '" + state.bodies[i].model->name + "' (" + quantity + ")";
  }
  return {};
}

double lowest_altitude_m(const State& state, const std::vector<BodyVector>& y) {
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (state.bodies[i].alive && y[i](slot::mass) > 0.0) {
      lowest = std::min(lowest, ecef_to_geodetic(y[i].segment<3>(slot::position)).height_m);
    }
  }
  return lowest;
}

// The trial step in the buffers becomes the state; with dopri5 its last stage is the rates there.
void commit(const Model& model, const StageBuffers& b, State& state) {
  const bool adaptive = model.engine.integrator == Integrator::dopri5;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive) continue;
    BodyState& body = state.bodies[i];
    unpack(b.y_new[i], body);
    body.contact_held.work_J += b.y_new[i](slot::held_work);
    EnergyBudget& budget = body.budget;
    const BodyVector& y = b.y_new[i];
    budget.aero_force_J += y(slot::work_aero_force);
    budget.gravity_J += y(slot::work_gravity);
    budget.frame_J += y(slot::work_frame);
    budget.translation.held_J += y(slot::work_held_force);
    budget.translation.mass_loss_J += y(slot::mass_loss_translation);
    budget.aero_moment_J += y(slot::work_aero_moment);
    budget.rotation.held_J += y(slot::work_held_moment);
    budget.rotation.mass_loss_J += y(slot::mass_loss_rotation);
    AngularMomentumBudget& momentum = body.momentum_budget;
    momentum.aero_I_N_m_s += y.segment<3>(slot::impulse_aero_moment);
    momentum.held_I_N_m_s += y.segment<3>(slot::impulse_held_moment);
    momentum.mass_loss_I_N_m_s += y.segment<3>(slot::momentum_mass_loss);
    if (!adaptive) continue;
    body.last_stage_rates = b.k[i][6];
    body.last_stage_contact_free = b.stage_six_contact_free[i];
  }
  state.last_stage_is_now = adaptive;
}

void fail(RunRecord& record, RunStatus status, std::string message) {
  record.status = status;
  record.message = std::move(message);
}

// ---- triggers ----

void map_components(const State& state, StageBuffers& b) {
  std::fill(b.body_of.begin(), b.body_of.end(), state.bodies.size());
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive) continue;
    for (std::size_t c : state.bodies[i].model->components) b.body_of[c] = i;
  }
}

/// A trigger matters while one of its links still holds two components of one living body.
bool is_live(const Model& model, const State& state, const StageBuffers& b, std::size_t trigger) {
  if (state.fired[trigger] != 0) return false;
  return std::any_of(model.assembly.links.begin(), model.assembly.links.end(), [&](const Link& link) {
    return link.trigger == trigger && b.body_of[link.a] == b.body_of[link.b];
  });
}

/// The body whose altitude or temperature the trigger watches.
std::size_t watched_body(const TriggerModel& trigger, const StageBuffers& b) {
  return b.body_of[trigger.spec.quantity == TriggerSpec::Quantity::temperature ? trigger.spec.component
                                                                               : trigger.components.front()];
}

/// How far an altitude or temperature trigger is from firing: positive before, <= 0 once due.
double margin(const TriggerModel& trigger, const BodyVector& y) {
  if (trigger.spec.quantity == TriggerSpec::Quantity::altitude) {
    return ecef_to_geodetic(y.segment<3>(slot::position)).height_m - trigger.spec.value;
  }
  return trigger.spec.value - y(slot::temperature);
}

double tolerance(const Model& model, const TriggerModel& trigger) {
  return trigger.spec.quantity == TriggerSpec::Quantity::altitude ? model.engine.event_tolerance_m
                                                                  : kTemperatureEventTolerance_K;
}

bool is_located(TriggerSpec::Quantity quantity) {
  return quantity == TriggerSpec::Quantity::altitude || quantity == TriggerSpec::Quantity::temperature;
}

BodyVector as_vector(const BodyState& body) {
  return pack(body);
}

/// Finds the step length in (0, dt] at which margin(tau) crosses zero, by the Illinois method on trial
/// steps (the buffers then hold the trial step of the returned length).
template <typename Margin>
double locate(const Model& model, State& state, Workspace& workspace, StageBuffers& b, double dt,
              double f_start, double f_end, double tolerance_value, const Margin& margin_of) {
  double lo = 0.0, f_lo = f_start, hi = dt, f_hi = f_end;
  int side = 0;
  double tau = hi;
  for (int iteration = 0; iteration < 100; ++iteration) {
    tau = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    trial_step(model, state, workspace, b, tau);
    const double f = margin_of();
    if (std::abs(f) <= tolerance_value) break;
    if (f > 0.0) {
      lo = tau, f_lo = f;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    } else {
      hi = tau, f_hi = f;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
  return tau;
}

/// One sample row of body `index` appended to the track of its name (created the first time).
void record_body(const Model& model, State& state, std::size_t index, Workspace& workspace,
                 RunRecord& record) {
  const BodyState& body = state.bodies[index];
  const BodyLoads loads = loads_for(model, *body.model, body, workspace, state.counters);
  auto track = std::find_if(record.bodies.begin(), record.bodies.end(),
                            [&](const BodyTrack& t) { return t.name == body.model->name; });
  if (track == record.bodies.end())
    track = record.bodies.insert(record.bodies.end(), {body.model->name, {}, {}});
  if (track->segments.empty() || track->segments.back().components.size() != body.model->components.size()) {
    // A new body under this name (a child keeping its parent's name holds fewer components).
    TrackSegment& segment = track->segments.emplace_back();
    segment.t_start_s = state.t_s;
    for (const std::size_t c : body.model->components) segment.components.push_back(model.components[c].name);
    const Vec3& com = body.model->com_in_vehicle_m;
    segment.com_in_vehicle_m = {com.x(), com.y(), com.z()};
  }
  const double windward_area = loads.aero.wetted_area_m2 + loads.aero.shadowed_area_m2;
  std::vector<double>& rows = track->rows;
  const std::size_t start = rows.size();
  rows.resize(start + body_sample_width());
  double* row = rows.data() + start;
  auto put = [&](std::string_view name, std::initializer_list<double> values) {
    std::copy(values.begin(), values.end(), row + body_sample_offset(name));
  };
  put("t_s", {state.t_s});
  put("altitude_m", {loads.geodetic.height_m});
  put("latitude_deg", {loads.geodetic.latitude_rad * kDegPerRad});
  put("longitude_deg", {loads.geodetic.longitude_rad * kDegPerRad});
  put("speed_m_s", {loads.speed_m_s});
  put("r_BF_F_m", {body.r_BF_F_m.x(), body.r_BF_F_m.y(), body.r_BF_F_m.z()});
  put("v_BF_F_m_s", {body.v_BF_F_m_s.x(), body.v_BF_F_m_s.y(), body.v_BF_F_m_s.z()});
  put("q_FB_wxyz", {body.q_FB.w(), body.q_FB.x(), body.q_FB.y(), body.q_FB.z()});
  put("omega_B_rad_s", {body.omega_BI_B_rad_s.x(), body.omega_BI_B_rad_s.y(), body.omega_BI_B_rad_s.z()});
  put("mach", {loads.aero.mach});
  put("knudsen", {loads.aero.knudsen});
  put("dynamic_pressure_Pa", {loads.aero.dynamic_pressure_Pa});
  put("drag_N", {loads.drag_N});
  put("heat_flux_stag_W_m2", {loads.aero.stagnation_heat_flux_W_m2});
  put("heat_flux_max_W_m2", {loads.aero.max_panel_heat_flux_W_m2});
  put("temperature_K", {body.temperature_K});
  put("mass_kg", {body.mass_kg});
  put("shadowed_fraction", {windward_area > 0.0 ? loads.aero.shadowed_area_m2 / windward_area : 0.0});
  const EnergyBudget& budget = body.budget;
  const KineticEnergy energy = kinetic_energy(body);
  put("energy_translation_J", {energy.translation_J});
  put("energy_translation_created_J", {budget.translation.created_J});
  put("work_aero_force_J", {budget.aero_force_J});
  put("work_gravity_J", {budget.gravity_J});
  put("work_frame_J", {budget.frame_J});
  put("work_held_force_J", {budget.translation.held_J});
  put("energy_contacts_translation_J", {budget.translation.contacts_J});
  put("energy_mass_loss_translation_J", {budget.translation.mass_loss_J});
  put("energy_translation_residual_J", {energy.translation_J - budget.explained_translation_J()});
  put("energy_rotation_J", {energy.rotation_J});
  put("energy_rotation_created_J", {budget.rotation.created_J});
  put("work_aero_moment_J", {budget.aero_moment_J});
  put("work_held_moment_J", {budget.rotation.held_J});
  put("energy_contacts_rotation_J", {budget.rotation.contacts_J});
  put("energy_mass_loss_rotation_J", {budget.rotation.mass_loss_J});
  put("energy_rotation_residual_J", {energy.rotation_J - budget.explained_rotation_J()});
  const AngularMomentumBudget& momentum = body.momentum_budget;
  const Vec3 momentum_I =
      angular_momentum_I(body, rotation_IF(model.environment.earth_rate_rad_s, state.t_s));
  const auto put_vector = [&](std::string_view name, const Vec3& v) { put(name, {v.x(), v.y(), v.z()}); };
  put_vector("angular_momentum_I_N_m_s", momentum_I);
  put_vector("angular_momentum_created_I_N_m_s", momentum.created_I_N_m_s);
  put_vector("angular_impulse_aero_I_N_m_s", momentum.aero_I_N_m_s);
  put_vector("angular_impulse_held_I_N_m_s", momentum.held_I_N_m_s);
  put_vector("angular_momentum_contacts_I_N_m_s", momentum.contacts_I_N_m_s);
  put_vector("angular_momentum_mass_loss_I_N_m_s", momentum.mass_loss_I_N_m_s);
  put_vector("angular_momentum_residual_I_N_m_s", momentum_I - momentum.explained_I_N_m_s());
}

/// Splits every living body whose components no longer form one group under state.fired. Returns the
/// number of bodies split.
std::size_t split_bodies(const Model& model, State& state, Workspace& workspace, RunRecord& record,
                         const std::string& cause) {
  StageBuffers& b = workspace.stages();
  partition(model.assembly, state.fired, b.group);
  const Vec3 omega_E_F = earth_rate_F(model);
  const std::size_t existing = state.bodies.size();
  std::size_t splits = 0;
  for (std::size_t i = 0; i < existing; ++i) {
    if (!state.bodies[i].alive) continue;
    const std::vector<std::size_t>& components = state.bodies[i].model->components;
    const std::size_t root = b.group[components.front()];
    if (std::all_of(components.begin(), components.end(),
                    [&](std::size_t c) { return b.group[c] == root; })) {
      continue;
    }
    ++splits;
    record_body(model, state, i, workspace, record);  // the parent's last row
    const BodyState parent = state.bodies[i];
    state.bodies[i].alive = false;
    const RigidMotion parent_motion{parent.r_BF_F_m, parent.v_BF_F_m_s,
                                    parent.q_FB * parent.omega_BI_B_rad_s - omega_E_F};
    const double mass_fraction = parent.mass_kg / parent.model->mass_kg;  // melting so far, shared alike
    std::string children;
    std::vector<std::size_t> members;
    for (std::size_t c : components) {
      if (b.group[c] != c) continue;  // each child once, at its smallest component (the group's root)
      members.clear();
      for (std::size_t m : components) {
        if (b.group[m] == c) members.push_back(m);
      }
      BodyState child;
      child.model = std::make_shared<const BodyModel>(build_body(model, members));
      const RigidMotion motion = split_motion(
          parent_motion,
          parent.r_BF_F_m + parent.q_FB * (child.model->com_in_vehicle_m - parent.model->com_in_vehicle_m));
      child.r_BF_F_m = motion.r_m;
      child.v_BF_F_m_s = motion.v_m_s;
      child.q_FB = parent.q_FB;
      child.omega_BI_B_rad_s = parent.omega_BI_B_rad_s;
      child.temperature_K = parent.temperature_K;
      child.mass_kg = child.model->mass_kg * mass_fraction;
      child.shadowed.assign(child.model->panels_B.area_m2.size(), 0);
      start_budgets(child, rotation_IF(model.environment.earth_rate_rad_s, state.t_s));
      children += (children.empty() ? "" : ", ") + child.model->name;
      state.bodies.push_back(std::move(child));
    }
    record.events.push_back({state.t_s, ecef_to_geodetic(parent.r_BF_F_m).height_m, "fragmentation",
                             parent.model->name, cause + ": " + parent.model->name + " -> " + children});
  }
  workspace.sync(state);
  // The children's first rows with their own shadows (a body freed inside another stays unloaded).
  update_shadowing(model, state, workspace);
  for (std::size_t i = existing; i < state.bodies.size(); ++i)
    record_body(model, state, i, workspace, record);
  state.last_stage_is_now = false;
  return splits;
}

/// Body `index` has melted away (to kDemiseMassFraction: the rest counts as gone, its mass is set to 0): its
/// last row, a "demise" event, and the end of the run when no body is left.
StepOutcome demise(const Model& model, State& state, Workspace& workspace, RunRecord& record,
                   std::size_t index) {
  BodyState& body = state.bodies[index];
  const KineticEnergy left = kinetic_energy(body);  // the last of the mass melts away with its energy
  body.budget.translation.mass_loss_J -= left.translation_J;
  body.budget.rotation.mass_loss_J -= left.rotation_J;
  body.momentum_budget.mass_loss_I_N_m_s -=
      angular_momentum_I(body, rotation_IF(model.environment.earth_rate_rad_s, state.t_s));
  body.mass_kg = 0.0;
  body.demised = true;
  record_body(model, state, index, workspace, record);
  const double altitude_m = ecef_to_geodetic(body.r_BF_F_m).height_m;
  record.events.push_back(
      {state.t_s, altitude_m, "demise", body.model->name, "mass melted to 0.1 % of its initial mass"});
  state.last_stage_is_now = false;
  if (std::any_of(state.bodies.begin(), state.bodies.end(),
                  [](const BodyState& other) { return other.alive && !other.demised; })) {
    return StepOutcome::advanced;
  }
  state.finished = true;
  record.events.push_back({state.t_s, altitude_m, "termination", body.model->name, "every body demised"});
  return StepOutcome::finished;
}

/// Ends the run when a collision capacity was too small.
bool collision_capacity_exceeded(const Model& model, const State& state, RunRecord& record) {
  if (!state.counters.collisions.overflow) return false;
  fail(record, RunStatus::failed_capacity,
       "more than collision.max_contacts = " + std::to_string(model.collision.contact.max_contacts) +
           " contacts (or collision.max_candidates = " +
           std::to_string(model.collision.contact.max_candidates) +
           " triangle pairs) at t = " + std::to_string(state.t_s) + " s; raise them");
  return true;
}

/// The step allowed by the collisions from the current state, whose derivative is in the stage buffers'
/// first stage (ContactPhase::step_limit, with the accelerations of that stage).
double collision_step_limit(const Model& model, State& state, Workspace& workspace, double dt_s) {
  if (colliding_bodies(model, state) < 2) return dt_s;
  workspace.sync(state);
  CollisionBuffers& buffers = workspace.collision_buffers();
  const StageBuffers& stages = workspace.stages();
  fill_collision_bodies(model, state, buffers);
  const std::size_t n = state.bodies.size();
  for (std::size_t i = 0; i < n; ++i) {
    buffers.accelerations[i].a_O_m_s2 = stages.k[i][0].segment<3>(slot::velocity);
    // d(omega_BI)/dt; that of omega_BF differs by omega_BF x (R_BF omega_E), ~1e-4 of omega^2: left out.
    buffers.accelerations[i].alpha_B_rad_s2 = stages.k[i][0].segment<3>(slot::rate);
  }
  return workspace.contact_phase()
      .step_limit(std::span<const CollisionBody>(buffers.bodies.data(), n),
                  std::span<const BodyAcceleration>(buffers.accelerations.data(), n), dt_s,
                  model.engine.dt_min_s, state.counters.collisions)
      .dt_s;
}

}  // namespace

Workspace::Workspace(const Model& model, const char* embree_device_config)
    : Workspace(model, embree_device_config, ContactMethod{}) {}

Workspace::Workspace(const Model& model, const ContactMethod& contact_method)
    : Workspace(model, nullptr, contact_method) {}

Workspace::Workspace(const Model& model, const char* embree_device_config,
                     const ContactMethod& contact_method)
    : shadow_scene_(embree_device_config != nullptr ? std::make_unique<ShadowScene>(embree_device_config)
                                                    : std::make_unique<ShadowScene>()),
      stages_(std::make_unique<StageBuffers>(body_capacity(model), model.components.size(),
                                             model.assembly.triggers.size())),
      contact_phase_(std::make_unique<ContactPhase>(model.collision.contact, contact_method)),
      collision_buffers_(std::make_unique<CollisionBuffers>(body_capacity(model))) {
  for (const BodyModel& body : model.bodies) {
    shadow_scene_->add_body(body.mesh_B);
    contact_phase_->add_body(body.collision_mesh_B, &body.solid_B, body.bounding_radius_m,
                             body.reference_length_m);
  }
  shadow_scene_->commit();
  synced_bodies_ = model.bodies.size();
}

Workspace::~Workspace() = default;

void Workspace::sync(const State& state) {
  for (; synced_bodies_ < state.bodies.size(); ++synced_bodies_) {
    const BodyModel& body = *state.bodies[synced_bodies_].model;
    shadow_scene_->add_body(body.mesh_B);
    contact_phase_->add_body(body.collision_mesh_B, &body.solid_B, body.bounding_radius_m,
                             body.reference_length_m);
  }
  std::size_t flags = 0;
  for (const BodyState& body : state.bodies) flags = std::max(flags, body.shadowed.size());
  stages_->previous_flags.reserve(flags);
}

BodyLoads body_loads(const Model& model, const State& state, std::size_t index, Workspace& workspace) {
  StepCounters uncounted;  // a query outside the run's steps
  return loads_for(model, *state.bodies[index].model, state.bodies[index], workspace, uncounted);
}

bool update_shadowing(const Model& model, State& state, Workspace& workspace) {
  if (!model.engine.aero.shadowing) return false;
  workspace.sync(state);
  ShadowScene& scene = workspace.shadow_scene();
  const auto casts = [](const BodyState& body) {
    return body.alive && !body.demised && !body.model->point_mass;
  };
  // Floating origin O (ECEF axes): the centre of mass of the heaviest body, so Embree's floats stay metres.
  std::size_t heaviest = 0;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (casts(state.bodies[i]) &&
        (!casts(state.bodies[heaviest]) || state.bodies[i].mass_kg > state.bodies[heaviest].mass_kg)) {
      heaviest = i;
    }
  }
  const Vec3 origin_F = state.bodies[heaviest].r_BF_F_m;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    const BodyState& body = state.bodies[i];
    scene.set_enabled(static_cast<int>(i), casts(body));
    if (casts(body))
      scene.set_pose(static_cast<int>(i), body.q_FB.toRotationMatrix(), body.r_BF_F_m - origin_F);
  }
  scene.commit();

  bool changed = false;
  const std::size_t proved_before = scene.proved_rays();
  std::vector<std::uint8_t>& previous = workspace.stages().previous_flags;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    BodyState& body = state.bodies[i];
    if (!casts(body)) continue;
    const Vec3 flow_dir_B = -(body.q_FB.conjugate() * body.v_BF_F_m_s).normalized();
    if (!flow_dir_B.allFinite()) continue;
    const double height_m = ecef_to_geodetic(body.r_BF_F_m).height_m;
    const double knudsen = model.atmosphere.at(height_m, model.environment.density_factor).mean_free_path_m /
                           body.model->reference_length_m;
    const ShadowRays rays = leeward_panels_loaded(knudsen, model.engine.aero) ? ShadowRays::all_panels
                                                                              : ShadowRays::windward_only;
    previous.assign(body.shadowed.begin(), body.shadowed.end());
    std::size_t traced = 0;
    if (state.shadow_proofs.size() < state.bodies.size()) state.shadow_proofs.resize(state.bodies.size());
    state.counters.shadow_rays +=
        scene.compute_shadowed(static_cast<int>(i), body.model->panels_B, flow_dir_B, body.shadowed, rays,
                               &traced, &state.shadow_proofs[i]);
    state.counters.shadow_rays_traced += traced;
    changed = changed || previous != body.shadowed;
  }
  state.counters.shadow_rays_proved += scene.proved_rays() - proved_before;
  return changed;
}

bool shadowing_failed(const Model& model, const State& state, Workspace& workspace, RunRecord& record) {
  if (!model.engine.aero.shadowing) return false;
  const std::string_view error = workspace.shadow_scene().first_error();
  if (error.empty()) return false;
  fail(record, RunStatus::failed_embree,
       "flow shadowing failed at t = " + std::to_string(state.t_s) + " s: " + std::string(error) +
           " (the panels' shadows are unknown; engine.shadowing = false runs without Embree)");
  return true;
}

// The forces held over the last step end with it: each step's contacts are found and resolved afresh.
void release_held_contacts(State& state) {
  for (BodyState& body : state.bodies) {
    if (body.contact_force_F_N.isZero(0.0) && body.contact_moment_F_Nm.isZero(0.0)) continue;
    body.contact_force_F_N.setZero();
    body.contact_moment_F_Nm.setZero();
    body.contact_turn_rate_F_rad_s.setZero();
    state.last_stage_is_now = false;  // the derivative changes
  }
}

// What accelerates each touching body besides its contacts, into `out` (ContactPhase::begin_step's fill),
// with the shadow flags of the last step, as the resolve's impulses are: the last step's last stage less its
// held contacts where that stage is the derivative now (`last_stage_is_now`: dopri5, first same as last),
// else the derivative evaluated now, whose aero loads count as aerodynamics, not as the collision phase the
// call sits in. The resolve's projection is paid against them, and the resting forces hold against them.
void fill_touching_accelerations(const Model& model, State& state, Workspace& workspace,
                                 bool last_stage_is_now, std::span<const std::uint8_t> touching,
                                 std::span<BodyAcceleration> out) {
  const auto start = std::chrono::steady_clock::now();
  const CollisionBuffers& buffers = workspace.collision_buffers();
  StageBuffers& b = workspace.stages();
  for (std::size_t i = 0; i < touching.size(); ++i) {
    if (!touching[i] || !buffers.bodies[i].enabled) continue;
    if (last_stage_is_now) {
      out[i] = state.bodies[i].last_stage_contact_free;
      continue;
    }
    const BodyState& body = state.bodies[i];
    b.scratch[i] = body;
    const BodyVector y = pack(body);
    const BodyVector dy = derivative(model, *body.model, y, step_may_melt(*body.model, y), b.scratch[i],
                                     workspace, state.counters, state.t_s, 0.0);
    out[i].a_O_m_s2 = dy.segment<3>(slot::velocity);
    // d(omega_BI)/dt; that of omega_BF differs by omega_BF x (R_BF omega_E), ~1e-4 of omega^2: left out.
    out[i].alpha_B_rad_s2 = dy.segment<3>(slot::rate);
  }
  // The caller's collision timer runs through this; the loads are in aero_s already.
  if (!last_stage_is_now) {
    workspace.phase_times.collision_s -=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

bool resolve_contacts(const Model& model, State& state, Workspace& workspace, double dt_s,
                      bool last_stage_is_now) {
  if (colliding_bodies(model, state) < 2) return false;
  workspace.sync(state);
  CollisionBuffers& buffers = workspace.collision_buffers();
  fill_collision_bodies(model, state, buffers);
  const std::size_t n = state.bodies.size();
  const ContactStepReport report = workspace.contact_phase().begin_step(
      std::span<CollisionBody>(buffers.bodies.data(), n), dt_s,
      [&](std::span<const std::uint8_t> touching, std::span<BodyAcceleration> out) {
        fill_touching_accelerations(model, state, workspace, last_stage_is_now, touching, out);
      },
      std::span<BodyWrench>(buffers.wrenches.data(), n), state.counters.collisions);
  if (!report.resolved) return false;
  const Vec3 omega_E_F = earth_rate_F(model);
  const Quat q_IF = rotation_IF(model.environment.earth_rate_rad_s, state.t_s);
  for (std::size_t i = 0; i < n; ++i) {
    const CollisionBody& solved = buffers.bodies[i];
    if (!solved.enabled) continue;
    BodyState& body = state.bodies[i];
    const KineticEnergy before = kinetic_energy(body);
    const Vec3 momentum_before_I = angular_momentum_I(body, q_IF);
    body.r_BF_F_m = buffers.origin_F_m + solved.r_BO_O_m;
    body.q_FB = solved.q_OB.normalized();
    body.v_BF_F_m_s = solved.v_BO_O_m_s;
    body.omega_BI_B_rad_s = solved.omega_B_rad_s + body.q_FB.conjugate() * omega_E_F;
    body.contact_held = solved.held;  // the last flight's work paid; the island of the coming hold
    body.contact_force_F_N = buffers.wrenches[i].force_O_N;
    body.contact_moment_F_Nm = buffers.wrenches[i].moment_O_Nm;
    body.contact_turn_rate_F_rad_s = buffers.wrenches[i].turn_rate_O_rad_s;
    const KineticEnergy after = kinetic_energy(body);
    body.budget.translation.contacts_J += after.translation_J - before.translation_J;
    body.budget.rotation.contacts_J += after.rotation_J - before.rotation_J;
    body.momentum_budget.contacts_I_N_m_s += angular_momentum_I(body, q_IF) - momentum_before_I;
  }
  state.last_stage_is_now = false;
  return true;
}

bool check_interpenetration(const Model& model, const State& state, RunRecord& record) {
  const auto solid = [&](std::size_t i) -> const BodySolid& { return state.bodies[i].model->solid_B; };
  ++record.counters.interpenetration_checks;
  const auto checked = [&](std::size_t i) { return state.bodies[i].alive && !state.bodies[i].demised; };
  const auto pose = [&](std::size_t i) {
    return SolidPose{state.bodies[i].q_FB.normalized().toRotationMatrix(), state.bodies[i].r_BF_F_m};
  };
  const double skin_m = model.collision.contact.skin_m;
  bool too_deep = false;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!checked(i)) continue;
    const SolidPose pose_i = pose(i);
    for (std::size_t j = i + 1; j < state.bodies.size(); ++j) {
      if (!checked(j)) continue;
      const SolidPose pose_j = pose(j);
      const VertexInside j_in_i = deepest_vertex_inside(solid(i), pose_i, solid(j), pose_j);
      const VertexInside i_in_j = deepest_vertex_inside(solid(j), pose_j, solid(i), pose_i);
      const bool j_deeper = j_in_i.depth_m >= i_in_j.depth_m;
      const VertexInside& deepest = j_deeper ? j_in_i : i_in_j;
      if (deepest.depth_m <= skin_m && deepest.depth_m <= record.deepest.depth_m) continue;
      const std::size_t inside = j_deeper ? j : i;
      const std::size_t solid_body = j_deeper ? i : j;
      const Vec3 vertex_F =
          (j_deeper ? pose_j : pose_i).rotation_OB * solid(inside).vertices_B_m[deepest.vertex] +
          state.bodies[inside].r_BF_F_m;
      Interpenetration found{state.t_s,
                             state.bodies[inside].model->name,
                             state.bodies[solid_body].model->name,
                             solid(solid_body).pieces[deepest.piece].component,
                             deepest.depth_m,
                             {vertex_F.x(), vertex_F.y(), vertex_F.z()}};
      if (deepest.depth_m > record.deepest.depth_m) record.deepest = found;
      if (deepest.depth_m > skin_m) record.interpenetrations.push_back(found);
      too_deep = too_deep || deepest.depth_m > model.collision.max_interpenetration_m;
    }
  }
  record.counters.max_interpenetration_m = record.deepest.depth_m;
  if (!too_deep || !model.collision.enabled) return true;
  const Interpenetration& d = record.deepest;
  fail(record, RunStatus::failed_interpenetration,
       "bodies " + d.body_inside + " and " + d.body_solid +
           " are inside each other at t = " + std::to_string(d.t_s) + " s: a vertex of " + d.body_inside +
           " lies " + std::to_string(d.depth_m) + " m inside component " + d.component_solid + " of " +
           d.body_solid + ", beyond collision.max_interpenetration_m = " +
           std::to_string(model.collision.max_interpenetration_m) +
           " m (the contacts let them pass through each other; run.h5 /interpenetration has every check)");
  return false;
}

void record_sample(const Model& model, State& state, Workspace& workspace, RunRecord& record) {
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (state.bodies[i].alive && !state.bodies[i].demised) record_body(model, state, i, workspace, record);
  }
}

bool fire_due_triggers(const Model& model, State& state, Workspace& workspace, RunRecord& record) {
  StageBuffers& b = workspace.stages();
  map_components(state, b);
  std::string cause;
  for (std::size_t t = 0; t < model.assembly.triggers.size(); ++t) {
    const TriggerModel& trigger = model.assembly.triggers[t];
    if (!is_live(model, state, b, t)) continue;
    bool due = false;
    if (trigger.spec.quantity == TriggerSpec::Quantity::time) {
      due = trigger.spec.value <= state.t_s;
    } else if (is_located(trigger.spec.quantity)) {
      due = margin(trigger, as_vector(state.bodies[watched_body(trigger, b)])) <= tolerance(model, trigger);
    }
    if (!due) continue;
    state.fired[t] = 1;
    cause += (cause.empty() ? "" : ", ") + trigger.name;
  }
  if (cause.empty()) return false;
  split_bodies(model, state, workspace, record, cause);
  return true;
}

namespace {

// Step-size control (Hairer, Norsett & Wanner, Solving ODEs I, II.4): the next step is the last times
// kSafety err^(-1/5) (the embedded solution is of order 4), held within [kLeastGrowth, kMostGrowth].
constexpr double kSafety = 0.9;
constexpr double kErrorExponent = -0.2;
constexpr double kLeastGrowth = 0.2;
constexpr double kMostGrowth = 5.0;

double step_growth(double error_norm) {
  return error_norm > 0.0
             ? std::clamp(kSafety * std::pow(error_norm, kErrorExponent), kLeastGrowth, kMostGrowth)
             : kMostGrowth;
}

// The first living body that has melted away, or state.bodies.size().
std::size_t melted_body(const State& state) {
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    const BodyState& body = state.bodies[i];
    if (body.alive && !body.demised && body.mass_kg <= kDemiseMassFraction * body.model->mass_kg) return i;
  }
  return state.bodies.size();
}

// Stage 1: contacts first (they change velocities), then shadows, then the first stage of every living body
// (the last step's last stage where dopri5's first same as last holds). False when a collision capacity was
// exceeded or Embree reported an error (the run has failed).
bool begin_step(const Model& model, State& state, Workspace& workspace, RunRecord& record) {
  const EngineSettings& settings = model.engine;
  StageBuffers& b = workspace.stages();
  const bool adaptive = settings.integrator == Integrator::dopri5;
  // The last stage is the derivative now, with the held contacts in it, until they are released.
  const bool last_stage_is_now = adaptive && state.last_stage_is_now;
  release_held_contacts(state);
  const double contact_dt_s =
      std::min(state.dt_next_s > 0.0 ? state.dt_next_s : settings.dt_s, settings.dt_max_s);
  const double deepest_contact_before_m = state.counters.collisions.max_penetration_m;
  {
    const PhaseTimer timer(workspace.phase_times.collision_s);
    resolve_contacts(model, state, workspace, contact_dt_s, last_stage_is_now);
  }
  if (collision_capacity_exceeded(model, state, record)) return false;
  // Contacts deeper than the skin and than any before: the monitor measures the pair now too, so that a run's
  // deepest interpenetration and its limit do not depend on where the output samples fall.
  if (state.counters.collisions.max_penetration_m >
          std::max(deepest_contact_before_m, model.collision.contact.skin_m) &&
      !check_interpenetration(model, state, record))
    return false;
  bool flags_changed = false;
  {
    const PhaseTimer timer(workspace.phase_times.shadow_s);
    flags_changed = update_shadowing(model, state, workspace);
  }
  if (shadowing_failed(model, state, workspace, record)) return false;
  const bool reuse = adaptive && state.last_stage_is_now && !flags_changed;
  if (reuse) ++state.counters.first_stages_reused;
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    BodyState& body = state.bodies[i];
    if (!body.alive) continue;
    b.y0[i] = pack(body);
    b.scratch[i] = body;
    b.k[i][0] = reuse ? body.last_stage_rates
                      : derivative(model, *body.model, b.y0[i], step_may_melt(*body.model, b.y0[i]),
                                   b.scratch[i], workspace, state.counters, state.t_s, 0.0);
  }
  map_components(state, b);
  return true;
}

// [s] The next time a step must land on: an output time, the time limit or a live time trigger.
double next_stop_time(const Model& model, const State& state, const StageBuffers& b) {
  double stop_time_s =
      std::min(static_cast<double>(state.output_index) * model.output.interval_s, model.termination.time_s);
  for (std::size_t t = 0; t < model.assembly.triggers.size(); ++t) {
    const TriggerModel& trigger = model.assembly.triggers[t];
    if (trigger.spec.quantity == TriggerSpec::Quantity::time && is_live(model, state, b, t))
      stop_time_s = std::min(stop_time_s, trigger.spec.value);
  }
  return stop_time_s;
}

// Stage 2: the step to try: what the error control wants (dopri5) or the rest of the rk4 grid step, cut to
// land on the first contact (never integrate through an impact; a shortened rk4 step is finished by the next
// step, which goes to the grid time).
double propose_step(const Model& model, State& state, Workspace& workspace) {
  const EngineSettings& settings = model.engine;
  const bool adaptive = settings.integrator == Integrator::dopri5;
  // rk4 steps on the grid n * dt_s (exact times, no accumulated sum).
  const double next_grid_s = static_cast<double>(state.fixed_steps + 1) * settings.dt_s;
  double proposal =
      adaptive ? (state.dt_next_s > 0.0 ? state.dt_next_s : settings.dt_s) : next_grid_s - state.t_s;
  if (adaptive) proposal = std::min(proposal, settings.dt_max_s);
  const PhaseTimer timer(workspace.phase_times.collision_s);
  return std::min(proposal, collision_step_limit(model, state, workspace, proposal));
}

// The events a step from the state in the buffers may cross, in the order ties are broken: termination,
// altitude and temperature triggers, demise, melt onset.
void watch_events(const Model& model, const State& state, StageBuffers& b) {
  b.watches.clear();
  b.watches.push_back({EventKind::termination, 0, 0, model.engine.event_tolerance_m});
  for (std::size_t t = 0; t < model.assembly.triggers.size(); ++t) {
    const TriggerModel& trigger = model.assembly.triggers[t];
    if (!is_located(trigger.spec.quantity) || !is_live(model, state, b, t)) continue;
    b.watches.push_back({EventKind::trigger, t, watched_body(trigger, b), tolerance(model, trigger)});
  }
  const auto melting = [](const BodyState& body) { return body.alive && !body.demised; };
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (melting(state.bodies[i]))
      b.watches.push_back(
          {EventKind::demise, 0, i, kDemiseLocationFraction * state.bodies[i].model->mass_kg});
  }
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    const BodyModel& bm = *state.bodies[i].model;
    if (melting(state.bodies[i]) && !bm.point_mass && !step_may_melt(bm, b.y0[i]))
      b.watches.push_back({EventKind::melt_onset, 0, i, kMeltOnsetTolerance_K});
  }
}

// How far the event is at the body states y: positive before, <= 0 once reached (termination: < 0).
double event_margin(const Model& model, const State& state, const EventWatch& watch,
                    const std::vector<BodyVector>& y) {
  switch (watch.kind) {
    case EventKind::termination:
      return lowest_altitude_m(state, y) - model.termination.altitude_m;
    case EventKind::trigger:
      return margin(model.assembly.triggers[watch.trigger], y[watch.body]);
    case EventKind::demise:
      return y[watch.body](slot::mass) - kDemiseMassFraction * state.bodies[watch.body].model->mass_kg;
    case EventKind::melt_onset:
      return state.bodies[watch.body].model->material.melt_temperature_K - y[watch.body](slot::temperature);
  }
  return 0.0;
}

bool is_crossed(const EventWatch& watch, double margin_value) {
  return watch.kind == EventKind::termination ? margin_value < 0.0 : margin_value <= 0.0;
}

// Stage 4: every watched event the trial step of length dt crossed, located by the Illinois method on the
// step length; the earliest (the first watched on a tie). The buffers hold the full trial step again after.
std::optional<StepEvent> earliest_event(const Model& model, State& state, Workspace& workspace,
                                        StageBuffers& b, double dt) {
  std::optional<StepEvent> earliest;
  for (const EventWatch& watch : b.watches) {
    const auto margin_at_trial = [&] { return event_margin(model, state, watch, b.y_new); };
    if (!is_crossed(watch, margin_at_trial())) continue;
    const double tau = locate(model, state, workspace, b, dt, event_margin(model, state, watch, b.y0),
                              margin_at_trial(), watch.tolerance, margin_at_trial);
    trial_step(model, state, workspace, b, dt);
    if (!earliest || tau < earliest->time_s) earliest = StepEvent{watch, tau};
  }
  return earliest;
}

// Stage 5a: the step ends at the event: the state there, then what the event does.
StepOutcome end_at_event(const Model& model, State& state, Workspace& workspace, RunRecord& record,
                         const StepEvent& event, double dt, double growth) {
  StageBuffers& b = workspace.stages();
  trial_step(model, state, workspace, b, event.time_s);
  commit(model, b, state);
  state.t_s += event.time_s;
  state.dt_next_s = std::min(std::max(event.time_s, dt * growth), model.engine.dt_max_s);
  switch (event.watch.kind) {
    case EventKind::demise:
      return demise(model, state, workspace, record, event.watch.body);
    case EventKind::melt_onset:
      state.bodies[event.watch.body].temperature_K =
          state.bodies[event.watch.body].model->material.melt_temperature_K;
      state.last_stage_is_now = false;  // the state moved (by at most kMeltOnsetTolerance_K)
      return StepOutcome::advanced;
    case EventKind::termination:
      state.finished = true;
      record.events.push_back(
          {state.t_s, lowest_altitude_m(state, b.y_new), "termination", state.bodies.front().model->name,
           "termination altitude " + std::to_string(model.termination.altitude_m / 1000.0) + " km reached"});
      return StepOutcome::finished;
    case EventKind::trigger:
      break;
  }
  if (fire_due_triggers(model, state, workspace, record) && !check_interpenetration(model, state, record))
    return StepOutcome::failed;
  return StepOutcome::advanced;
}

// Stage 5b: the whole trial step is taken: commit, and at a stop time record, end or fire what is due.
StepOutcome end_at_step(const Model& model, State& state, Workspace& workspace, RunRecord& record, double dt,
                        double growth, double proposal, double stop_time_s, bool lands_on_stop) {
  const EngineSettings& settings = model.engine;
  const bool adaptive = settings.integrator == Integrator::dopri5;
  const double next_output_s = static_cast<double>(state.output_index) * model.output.interval_s;
  const double next_grid_s = static_cast<double>(state.fixed_steps + 1) * settings.dt_s;
  commit(model, workspace.stages(), state);
  state.dt_next_s = std::min(dt * growth, settings.dt_max_s);
  if (lands_on_stop) {
    state.t_s = stop_time_s;  // exact: output and trigger times are landed on, not summed to
    if (stop_time_s == next_output_s) {
      record_sample(model, state, workspace, record);
      ++state.output_index;
      if (!check_interpenetration(model, state, record)) return StepOutcome::failed;
    }
    if (stop_time_s >= model.termination.time_s) {
      state.finished = true;
      record.events.push_back({state.t_s, lowest_altitude_m(state, workspace.stages().y_new), "termination",
                               state.bodies.front().model->name,
                               "time limit " + std::to_string(model.termination.time_s) + " s reached"});
      return StepOutcome::finished;
    }
    if (fire_due_triggers(model, state, workspace, record) && !check_interpenetration(model, state, record))
      return StepOutcome::failed;
    // Keep the step the error control wanted, not the one shortened to land on the stop time.
    if (adaptive) state.dt_next_s = std::max(state.dt_next_s, std::min(proposal, settings.dt_max_s));
  } else if (adaptive) {
    state.t_s += dt;
  } else {
    state.t_s = next_grid_s;
  }
  // A stop time that coincides with a grid time up to rounding completes that grid step.
  if (!adaptive && std::abs(state.t_s - next_grid_s) <= 1e-9 * settings.dt_s) ++state.fixed_steps;
  return StepOutcome::advanced;
}

}  // namespace

StepOutcome step(const Model& model, State& state, Workspace& workspace, RunRecord& record) {
  const EngineSettings& settings = model.engine;
  StageBuffers& b = workspace.stages();
  const bool adaptive = settings.integrator == Integrator::dopri5;

  if (const std::size_t melted = melted_body(state); melted < state.bodies.size())
    return demise(model, state, workspace, record, melted);
  if (!begin_step(model, state, workspace, record)) return StepOutcome::failed;
  const double stop_time_s = next_stop_time(model, state, b);
  double proposal = propose_step(model, state, workspace);
  if (collision_capacity_exceeded(model, state, record)) return StepOutcome::failed;
  watch_events(model, state, b);

  // Stage 3: trial steps until one passes the error control.
  for (;;) {
    const bool lands_on_stop = state.t_s + proposal >= stop_time_s;
    const double dt = lands_on_stop ? stop_time_s - state.t_s : proposal;
    trial_step(model, state, workspace, b, dt);
    const std::string nonfinite = nonfinite_trial_state(state, b);
    if (!adaptive && !nonfinite.empty()) {
      fail(record, RunStatus::failed_nonfinite,
           "non-finite state of " + nonfinite + " at t = " + std::to_string(state.t_s) +
               " s; lower engine.dt_s or use engine.integrator = \"dopri5\"");
      return StepOutcome::failed;
    }
    double growth = 1.0;
    if (adaptive) {
      // A trial step whose state or error estimate is not finite (a stage pushed outside the model's
      // domain, e.g. a melting body's mass below zero) fails the error test like any other and is retried
      // at the smallest step ratio; a NaN must not slip through the comparison below as a pass.
      double err = error_norm(model, state, b);
      if (!nonfinite.empty() || !std::isfinite(err)) err = std::numeric_limits<double>::infinity();
      growth = step_growth(err);
      if (err > 1.0) {
        ++state.counters.steps_rejected;
        proposal = dt * growth;
        if (proposal < settings.dt_min_s && !nonfinite.empty()) {
          fail(record, RunStatus::failed_nonfinite,
               "non-finite state of " + nonfinite + " at t = " + std::to_string(state.t_s) +
                   " s, still at a step of engine.dt_min_s = " + std::to_string(settings.dt_min_s) + " s");
          return StepOutcome::failed;
        }
        if (proposal < settings.dt_min_s) {
          fail(record, RunStatus::failed_step_size,
               "step size fell below engine.dt_min_s = " + std::to_string(settings.dt_min_s) + " s at t = " +
                   std::to_string(state.t_s) + " s; loosen engine.rtol/atol or lower dt_min_s");
          return StepOutcome::failed;
        }
        continue;
      }
    }
    ++state.counters.steps_accepted;
    if (state.counters.steps_accepted > settings.max_steps) {
      fail(record, RunStatus::failed_capacity,
           "more than engine.max_steps = " + std::to_string(settings.max_steps) +
               " steps; raise engine.max_steps");
      return StepOutcome::failed;
    }
    if (const std::optional<StepEvent> event = earliest_event(model, state, workspace, b, dt))
      return end_at_event(model, state, workspace, record, *event, dt, growth);
    return end_at_step(model, state, workspace, record, dt, growth, proposal, stop_time_s, lands_on_stop);
  }
}

RunRecord start_run(const Model& model, State& state, Workspace& workspace) {
  RunRecord record;
  workspace.sync(state);
  record_sample(model, state, workspace, record);
  ++state.output_index;
  fire_due_triggers(model, state, workspace, record);
  if (shadowing_failed(model, state, workspace, record)) return record;
  check_interpenetration(model, state, record);
  return record;
}

void finish_run(const Model& model, State& state, Workspace& workspace, RunRecord& record) {
  // The final state (termination between output times) is checked too.
  if (record.status == RunStatus::completed) check_interpenetration(model, state, record);
  // The final state, wherever the run ended, for every body whose last row is not already at that time.
  for (std::size_t i = 0; i < state.bodies.size(); ++i) {
    if (!state.bodies[i].alive || state.bodies[i].demised) continue;
    const auto track = std::find_if(record.bodies.begin(), record.bodies.end(), [&](const BodyTrack& t) {
      return t.name == state.bodies[i].model->name;
    });
    if (track == record.bodies.end() ||
        track->rows[(track->sample_count() - 1) * body_sample_width()] != state.t_s) {
      record_body(model, state, i, workspace, record);
    }
  }
  const StepCounters& counters = state.counters;
  record.counters.steps_accepted = counters.steps_accepted;
  record.counters.steps_rejected = counters.steps_rejected;
  record.counters.aero_evaluations = counters.aero_evaluations;
  record.counters.shadow_rays = counters.shadow_rays;
  record.counters.shadow_rays_traced = counters.shadow_rays_traced;
  record.counters.shadow_rays_proved = counters.shadow_rays_proved;
  const CollisionCounters& collisions = counters.collisions;
  record.counters.contact_steps = collisions.contact_steps;
  record.counters.contacts = collisions.contacts;
  record.counters.pgs_iterations = collisions.pgs_iterations;
  record.counters.toi_iterations = collisions.toi_iterations;
  record.counters.toi_limited_steps = collisions.toi_limited_steps;
  record.counters.resting_steps = collisions.resting_steps;
  record.counters.resting_contacts = collisions.resting_contacts;
  record.counters.restitution_capped = collisions.restitution_capped;
  record.counters.pgs_max_residual_m_s = collisions.pgs_max_residual_m_s;
  record.counters.max_penetration_m = collisions.max_penetration_m;
  record.phase_times = workspace.phase_times;
}

RunRecord run(const Model& model, State& state, Workspace& workspace) {
  RunRecord record = start_run(model, state, workspace);
  while (record.status == RunStatus::completed && !state.finished) {
    if (step(model, state, workspace, record) == StepOutcome::failed) break;
  }
  finish_run(model, state, workspace, record);
  return record;
}

}  // namespace breakup::engine
