// Lumped-mass thermal model (physics.md §3.5): heating, re-radiation, melting with latent heat.
#include <gtest/gtest.h>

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
  const ThermalRates rates = lumped_thermal_rates(m, T, mass, q_in, area, sink);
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
  const ThermalRates rates = lumped_thermal_rates(m, T, 5.0, radiated, area, sink);
  EXPECT_NEAR(rates.temperature_K_s, 0.0, 1e-12);
  EXPECT_EQ(rates.mass_kg_s, 0.0);
}

TEST(Thermal, AtTheMeltTemperatureNetHeatMeltsMassAtTheLatentHeat) {
  // dm/dt = -Q_net / L_melt and T holds (physics.md §3.5).
  const Material m = aluminium();
  const double T = m.melt_temperature_K, area = 1.0, q_in = 1e6, sink = 273.0;
  const ThermalRates rates = lumped_thermal_rates(m, T, 2.0, q_in, area, sink);
  EXPECT_EQ(rates.temperature_K_s, 0.0);
  EXPECT_NEAR(rates.mass_kg_s, -rates.net_heat_W / 361.5e3, 1e-15);
  EXPECT_LT(rates.mass_kg_s, 0.0);
  // Net cooling at the melt temperature: it cools, nothing melts.
  const ThermalRates cooling = lumped_thermal_rates(m, T, 2.0, 0.0, area, sink);
  EXPECT_LT(cooling.temperature_K_s, 0.0);
  EXPECT_EQ(cooling.mass_kg_s, 0.0);
}

}  // namespace
}  // namespace breakup::engine
