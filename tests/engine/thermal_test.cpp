// Lumped-mass thermal model (physics.md §3.5): heating, re-radiation, melting with latent heat.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <string>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "engine/thermal.hpp"

namespace breakup::engine {
namespace {

// TITAN's aluminium table (physics.md §3.5): cp 877.5 J/(kg K) at 293 K rising linearly to 1131.6 at 906.15
// K.
Material aluminium() {
  Material m;
  m.name = "aluminium";
  m.cp_J_kgK_by_K = {{293.0, 877.5}, {906.15, 1131.6}};
  m.emissivity_by_K = {{250.0, 0.105}, {360.0, 0.12}, {580.0, 0.14}, {800.0, 0.16}};
  m.melt_temperature_K = 906.15;
  m.latent_heat_J_kg = 361.5e3;
  return m;
}

TEST(Thermal, InterpolationIsLinearInsideAndClampedOutside) {
  const Material m = aluminium();
  EXPECT_DOUBLE_EQ(interpolate_clamped(m.cp_J_kgK_by_K, 100.0), 877.5);
  EXPECT_DOUBLE_EQ(interpolate_clamped(m.cp_J_kgK_by_K, 2000.0), 1131.6);
  // Midpoint of the segment: the mean of its ends.
  EXPECT_NEAR(interpolate_clamped(m.cp_J_kgK_by_K, 0.5 * (293.0 + 906.15)), 0.5 * (877.5 + 1131.6), 1e-12);
  EXPECT_NEAR(interpolate_clamped(m.emissivity_by_K, 470.0), 0.13, 1e-15);  // halfway between 360 K and 580 K
}

TEST(Thermal, HeatingBelowTheMeltTemperatureWarmsTheBody) {
  // dT/dt = (Q_in - eps sigma (T^4 - T_sink^4) A) / (m cp(T)).
  const Material m = aluminium();
  const double T = 500.0, mass = 10.0, area = 2.0, q_in = 5e4, sink = 273.0;
  const ThermalRates rates = lumped_thermal_rates(m, T, mass, q_in, area, sink, true);
  const double emissivity = 0.12 + (500.0 - 360.0) / (580.0 - 360.0) * (0.14 - 0.12);
  const double radiated =
      emissivity * kStefanBoltzmann_W_m2K4 * (T * T * T * T - sink * sink * sink * sink) * area;
  const double cp = 877.5 + (500.0 - 293.0) / (906.15 - 293.0) * (1131.6 - 877.5);
  EXPECT_NEAR(rates.net_heat_W, q_in - radiated, 1e-9);
  EXPECT_NEAR(rates.temperature_K_s, (q_in - radiated) / (mass * cp), 1e-12);
  EXPECT_EQ(rates.mass_kg_s, 0.0);
}

TEST(Thermal, RadiativeEquilibriumHoldsTheTemperature) {
  // Absorbed heat equal to the re-radiated heat: no change.
  const Material m = aluminium();
  const double T = 800.0, area = 3.0, sink = 273.0;
  const double radiated = 0.16 * kStefanBoltzmann_W_m2K4 * (T * T * T * T - sink * sink * sink * sink) * area;
  const ThermalRates rates = lumped_thermal_rates(m, T, 5.0, radiated, area, sink, true);
  EXPECT_NEAR(rates.temperature_K_s, 0.0, 1e-12);
  EXPECT_EQ(rates.mass_kg_s, 0.0);
}

TEST(Thermal, AtTheMeltTemperatureNetHeatMeltsMassAtTheLatentHeat) {
  // dm/dt = -Q_net / L_melt and T holds (physics.md §3.5).
  const Material m = aluminium();
  const double T = m.melt_temperature_K, area = 1.0, q_in = 1e6, sink = 273.0;
  const ThermalRates rates = lumped_thermal_rates(m, T, 2.0, q_in, area, sink, true);
  EXPECT_EQ(rates.temperature_K_s, 0.0);
  EXPECT_NEAR(rates.mass_kg_s, -rates.net_heat_W / 361.5e3, 1e-15);
  EXPECT_LT(rates.mass_kg_s, 0.0);
  // Net cooling at the melt temperature: it cools, nothing melts.
  const ThermalRates cooling = lumped_thermal_rates(m, T, 2.0, 0.0, area, sink, true);
  EXPECT_LT(cooling.temperature_K_s, 0.0);
  EXPECT_EQ(cooling.mass_kg_s, 0.0);
  // A step that began below the melt temperature keeps warming past it (cp clamped at the table's end).
  const ThermalRates held = lumped_thermal_rates(m, T + 0.5, 2.0, q_in, area, sink, false);
  EXPECT_EQ(held.mass_kg_s, 0.0);
  EXPECT_NEAR(held.temperature_K_s, held.net_heat_W / (2.0 * 1131.6), 1e-12);
}

// An aluminium sphere of radius `radius_m` at 600 km and 7.5 km/s with the density scaled by 1e-6 (the
// aerodynamic heat is negligible), starting at `temperature_K`, heated or cooled by a radiative sink at
// `sink_K`.
CaseSpec radiating_ball(const std::string& name, double radius_m, double temperature_K, double sink_K) {
  CaseSpec spec;
  spec.name = name;
  ComponentSpec ball;
  ball.name = "ball";
  ball.mesh = make_sphere(radius_m, 2);
  ball.density_kg_m3 = 2700.0;
  ball.material = aluminium();
  spec.components.push_back(ball);
  spec.initial.altitude_m = 600e3;
  spec.initial.speed_m_s = 7500.0;
  spec.initial.temperature_K = temperature_K;
  spec.environment.density_factor = 1e-6;
  spec.engine.radiation_sink_temperature_K = sink_K;
  return spec;
}

TEST(ThermalFlight, BodyMeltedAwayDemisesAtTheClosedFormTime) {
  // An aluminium sphere starting at its melt temperature, re-radiating towards a 2000 K sink: the net heat
  // is the constant Q = eps sigma (T_sink^4 - T_melt^4) A (eps clamped at 0.16 above 800 K), T holds and
  // the mass falls linearly, dm/dt = -Q / L, so it demises (mass down to kDemiseMassFraction f of m0) at
  // t* = (1 - f) m0 L / Q (physics.md §3.5). The aerodynamic heat at 600 km with the density scaled by 1e-6
  // is below 1e-12 of Q; dopri5 integrates the linear mass exactly and the demise is located to 1e-9 of m0,
  // so t* holds to 1e-7.
  CaseSpec spec = radiating_ball("melting", 0.1, aluminium().melt_temperature_K, 2000.0);
  const ComponentSpec& ball = spec.components.front();
  spec.termination.altitude_m = 100e3;
  spec.termination.time_s = 1000.0;
  spec.output.interval_s = 10.0;
  const Model model = build_model(spec);
  const BodyModel& body = model.bodies.front();
  const double T_melt = ball.material.melt_temperature_K, T_sink = 2000.0;
  const double net_heat_W = 0.16 * kStefanBoltzmann_W_m2K4 *
                            (T_sink * T_sink * T_sink * T_sink - T_melt * T_melt * T_melt * T_melt) *
                            body.surface_area_m2;
  const double melt_time_s =
      (1.0 - kDemiseMassFraction) * body.mass_kg * ball.material.latent_heat_J_kg / net_heat_W;

  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  EXPECT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_EQ(record.events.size(), 2u);
  EXPECT_EQ(record.events[0].kind, "demise");
  EXPECT_EQ(record.events[0].body, body.name);
  EXPECT_NEAR(record.events[0].t_s, melt_time_s, 1e-7 * melt_time_s);
  EXPECT_EQ(record.events[1].kind, "termination");
  EXPECT_EQ(record.events[1].detail, "every body demised");
  EXPECT_TRUE(state.bodies.front().demised);
  EXPECT_EQ(state.bodies.front().mass_kg, 0.0);
  // The track ends with the demise row (mass 0), not with a frozen body sampled on to the time limit.
  const BodyTrack& track = record.bodies.front();
  const std::size_t last = (track.sample_count() - 1) * body_sample_width();
  EXPECT_EQ(track.rows[last + body_sample_offset("t_s")], record.events[0].t_s);
  EXPECT_EQ(track.rows[last + body_sample_offset("mass_kg")], 0.0);
}

TEST(ThermalFlight, MeltOnsetInsideOneLongStepIsLocatedNotIntegratedThrough) {
  // Regression (ATV-3 demo campaign, seed 20121003, run 10: a melted-down wing mount ended the run
  // "non-finite state"). A body reaching its melt temperature inside a step switches from dm/dt = 0 to
  // dm/dt = -Q/L between dopri5 stages; stage 5 weights the third stage's rates by a_42 = 64448/6561 = 9.8,
  // so a long step drives that stage's mass below zero and the rates overflow. Such a trial step must be
  // rejected like any failed error test (were a NaN error norm to pass, the 20,000 K case would demise
  // 10 % late), and the onset must be located so that no step integrates across the switch (without that
  // the 4000 K case demises 3.9e-6 late). Oracle: heating from T0 to T_melt takes t_h = integral m0 cp(T) /
  // Q(T) dT (Simpson, 2000 intervals), Q(T) = eps sigma (T_sink^4 - T^4) A with eps clamped at 0.16, then
  // melting takes t_m = (1 - kDemiseMassFraction) m0 L / Q(T_melt) (physics.md §3.5). The radiative sink is
  // the heat source: on a 5 cm sphere Q = 73 kW at 4000 K (t_h = 22 ms, t_m = 6.9 s) and 46 MW at 20,000 K
  // (t_m = 11 ms), so the 2 s first step (engine.dt_s) straddles the onset; the aerodynamic heat at 600 km
  // with the density scaled by 1e-6 is below 1e-9 of Q. Tolerance 1e-8: the onset is located to 1e-6 K (at
  // most 2e-8 s of heating), the demise to 1e-9 of m0.
  for (const double T_sink : {4000.0, 20000.0}) {
    SCOPED_TRACE("sink " + std::to_string(T_sink) + " K");
    const double T_melt = aluminium().melt_temperature_K, T0 = T_melt - 1.0;
    CaseSpec spec = radiating_ball("melt_onset", 0.05, T0, T_sink);
    const ComponentSpec& ball = spec.components.front();
    spec.engine.dt_s = 2.0;
    spec.engine.dt_max_s = 2.0;
    spec.termination.altitude_m = 100e3;
    spec.termination.time_s = 100.0;
    spec.output.interval_s = 10.0;
    const Model model = build_model(spec);
    const BodyModel& body = model.bodies.front();
    const Material& m = ball.material;
    const auto net_heat_W = [&](double T) {
      return 0.16 * kStefanBoltzmann_W_m2K4 * (T_sink * T_sink * T_sink * T_sink - T * T * T * T) *
             body.surface_area_m2;
    };
    const auto dt_dT = [&](double T) {
      return body.mass_kg * interpolate_clamped(m.cp_J_kgK_by_K, T) / net_heat_W(T);
    };
    constexpr int kIntervals = 2000;
    const double h = (T_melt - T0) / kIntervals;
    double simpson = dt_dT(T0) + dt_dT(T_melt);
    for (int i = 1; i < kIntervals; ++i) simpson += (i % 2 == 1 ? 4.0 : 2.0) * dt_dT(T0 + i * h);
    const double heating_s = simpson * h / 3.0;
    const double demise_s =
        heating_s + (1.0 - kDemiseMassFraction) * body.mass_kg * m.latent_heat_J_kg / net_heat_W(T_melt);

    State state = initial_state(model);
    Workspace workspace(model);
    const RunRecord record = run(model, state, workspace);
    EXPECT_EQ(record.status, RunStatus::completed) << record.message;
    ASSERT_GE(record.events.size(), 1u);
    EXPECT_EQ(record.events[0].kind, "demise");
    EXPECT_NEAR(record.events[0].t_s, demise_s, 1e-8 * demise_s);
    EXPECT_GT(record.counters.steps_rejected, 0u);  // the 2 s first trial
  }
}

TEST(ThermalFlight, TumblingPanelMeltsDownToItsDemiseWithoutTheStepSizeCollapsing) {
  // Regression (ATV-3 nominal with collision.skin_m = 2 mm: a 13 kg panel-and-hinge ended the run
  // "failed_step_size" at 3.7e-6 of its mass). A body keeps its shape as it melts, so near the end its area
  // and torque act on almost no mass and inertia, and with the demise at 1e-6 of m0 the tumbling outran
  // any step: this panel (an ATV solar-array panel's 1.715 m x 1.158 m x 8 cm box at 0.8 kg, TITAN's
  // aluminium table) entering at 90 km and 7.5 km/s, tumbling, at its melt temperature, failed the step
  // size at t = 0.267 s that way. It must melt down to kDemiseMassFraction and demise at a time that
  // converges with the error control: rtol = atol = 1e-8 and 1e-11 agree to 1e-5 (measured 6.0e-6; 1e-6 to
  // 1e-10 give 7.9e-5, 3.7e-5, 6.0e-6, 6.2e-7, 5.7e-8).
  const auto demise_time_s = [](double rtol, double atol) {
    CaseSpec spec;
    spec.name = "melting_panel";
    ComponentSpec panel;
    panel.name = "panel";
    panel.mesh = make_box(Vec3(0.08, 1.715, 1.158));
    panel.density_kg_m3 = 0.8 / (0.08 * 1.715 * 1.158);
    panel.material = aluminium();
    spec.components.push_back(panel);
    spec.initial.altitude_m = 90e3;
    spec.initial.speed_m_s = 7500.0;
    spec.initial.flight_path_angle_rad = -1.5 * std::numbers::pi / 180.0;
    spec.initial.omega_BI_B_rad_s = Vec3(0.3, 1.0, 0.2);
    spec.initial.temperature_K = aluminium().melt_temperature_K;
    spec.engine.rtol = rtol;
    spec.engine.atol = atol;
    spec.termination.altitude_m = 60e3;
    spec.termination.time_s = 10.0;
    spec.output.interval_s = 0.5;
    const Model model = build_model(spec);
    State state = initial_state(model);
    Workspace workspace(model);
    const RunRecord record = run(model, state, workspace);
    EXPECT_EQ(record.status, RunStatus::completed) << record.message;
    EXPECT_FALSE(record.events.empty());
    if (record.events.empty()) return 0.0;
    EXPECT_EQ(record.events[0].kind, "demise");
    return record.events[0].t_s;
  };
  const double coarse_s = demise_time_s(1e-8, 1e-8);
  const double fine_s = demise_time_s(1e-11, 1e-11);
  EXPECT_NEAR(coarse_s, fine_s, 1e-5 * fine_s);
}

}  // namespace
}  // namespace breakup::engine
