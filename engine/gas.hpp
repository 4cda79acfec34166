#pragma once
// The freestream gas state at one point: what the aerothermodynamics consumes.

namespace breakup::engine {

/// Local atmospheric state (SI). Produced by `Atmosphere::at`, consumed by the panel method.
struct GasState {
  double temperature_K = 0.0;       ///< [K] kinetic temperature
  double pressure_Pa = 0.0;         ///< [Pa] static pressure
  double density_kg_m3 = 0.0;       ///< [kg/m^3] mass density (density factor already applied)
  double number_density_m3 = 0.0;   ///< [1/m^3] particle number density
  double molar_mass_kg_mol = 0.0;   ///< [kg/mol] mean molar mass
  double gamma = 1.4;               ///< [-] ratio of specific heats
  double gas_constant_J_kgK = 0.0;  ///< [J/(kg K)] specific gas constant R*/M
  double cp_J_kgK = 0.0;            ///< [J/(kg K)] specific heat at constant pressure, gamma R/(gamma-1)
  double speed_of_sound_m_s = 0.0;  ///< [m/s] sqrt(gamma R T)
  double viscosity_Pa_s = 0.0;      ///< [Pa s] Sutherland dynamic viscosity
  double conductivity_W_mK = 0.0;   ///< [W/(m K)] USSA-76 thermal conductivity
  double mean_free_path_m = 0.0;    ///< [m] hard-sphere mean free path 1/(sqrt(2) pi sigma^2 n)
};

}  // namespace breakup::engine
