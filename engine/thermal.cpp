#include "engine/thermal.hpp"

#include <algorithm>
#include <cassert>

namespace breakup::engine {

double interpolate_clamped(const std::vector<std::pair<double, double>>& table, double x) {
  assert(!table.empty());
  if (x <= table.front().first) return table.front().second;
  if (x >= table.back().first) return table.back().second;
  const auto upper = std::upper_bound(table.begin(), table.end(), x,
                                      [](double value, const auto& row) { return value < row.first; });
  const auto lower = upper - 1;
  const double w = (x - lower->first) / (upper->first - lower->first);
  return lower->second + w * (upper->second - lower->second);
}

ThermalRates lumped_thermal_rates(const Material& material, double temperature_K, double mass_kg,
                                  double absorbed_heat_W, double radiating_area_m2, double sink_temperature_K,
                                  bool melting_allowed) {
  const double emissivity = interpolate_clamped(material.emissivity_by_K, temperature_K);
  const double t4 = temperature_K * temperature_K * temperature_K * temperature_K;
  const double sink4 = sink_temperature_K * sink_temperature_K * sink_temperature_K * sink_temperature_K;
  ThermalRates rates;
  rates.net_heat_W =
      absorbed_heat_W - emissivity * kStefanBoltzmann_W_m2K4 * (t4 - sink4) * radiating_area_m2;
  if (melting_allowed && temperature_K >= material.melt_temperature_K && rates.net_heat_W > 0.0) {
    rates.mass_kg_s = -rates.net_heat_W / material.latent_heat_J_kg;
    return rates;
  }
  const double cp = interpolate_clamped(material.cp_J_kgK_by_K, temperature_K);
  rates.temperature_K_s = rates.net_heat_W / (mass_kg * cp);
  return rates;
}

}  // namespace breakup::engine
