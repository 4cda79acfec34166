#pragma once
// Lumped-mass thermal model (physics.md §3.5): absorbed heat minus re-radiation, melting with latent heat.
#include "engine/spec.hpp"

namespace breakup::engine {

/// Stefan-Boltzmann constant [W/(m^2 K^4)] (CODATA 2018).
inline constexpr double kStefanBoltzmann_W_m2K4 = 5.670374419e-8;

/// Piecewise-linear lookup, clamped at both ends. `table` is sorted by its first element and not empty.
double interpolate_clamped(const std::vector<std::pair<double, double>>& table, double x);

struct ThermalRates {
  double temperature_K_s = 0.0;  ///< [K/s] dT/dt
  double mass_kg_s = 0.0;        ///< [kg/s] dm/dt (<= 0: melting)
  double net_heat_W = 0.0;       ///< [W] absorbed minus radiated
};

/// Rates of the lumped model. Below the melt temperature the net heat warms the body; at or above it with net
/// heating, the temperature holds and the net heat melts mass at net / latent heat. With `melting_allowed`
/// false the body keeps warming past its melt temperature: an integration step that starts below it holds
/// that phase in every stage and locates the onset instead of integrating across the switch.
ThermalRates lumped_thermal_rates(const Material& material, double temperature_K, double mass_kg,
                                  double absorbed_heat_W, double radiating_area_m2, double sink_temperature_K,
                                  bool melting_allowed);

}  // namespace breakup::engine
