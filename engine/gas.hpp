#pragma once
// The freestream gas state at one point: what the aerothermodynamics consumes.
#include <array>
#include <cstddef>

namespace breakup::engine {

/// The species the gas models know (reference physics.md §1.2, §1.5, §1.6), in this order.
enum class Species : std::size_t { N2, O2, O, N, Ar, He, H };
inline constexpr std::size_t species_count = 7;

/// [-] Mole fractions, indexed by Species (sum 1).
using MoleFractions = std::array<double, species_count>;

/// [-] USSA-76 sea-level composition (the standard's Table 3, fractional volume) of the species above:
/// N2 0.78084, O2 0.209476, Ar 0.00934, He 5.24e-6, renormalised over these four (the 0.034 % of CO2, Ne,
/// Kr, Xe, CH4 and H2 have no gas-model parameters). USSA-76 holds it from 0 to 86 km (well mixed); its
/// N2 : Ar : He ratios are those of the 86 km defining number densities of physics.md §1.2 to 4 digits.
inline constexpr MoleFractions sea_level_mole_fractions = [] {
  constexpr double sum = 0.78084 + 0.209476 + 0.00934 + 5.24e-6;
  MoleFractions x{};
  x[static_cast<std::size_t>(Species::N2)] = 0.78084 / sum;
  x[static_cast<std::size_t>(Species::O2)] = 0.209476 / sum;
  x[static_cast<std::size_t>(Species::Ar)] = 0.00934 / sum;
  x[static_cast<std::size_t>(Species::He)] = 5.24e-6 / sum;
  return x;
}();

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
  double viscosity_Pa_s = 0.0;      ///< [Pa s] dynamic viscosity of the viscosity model (Sutherland form)
  double sutherland_temperature_K = 110.4;  ///< [K] S of that Sutherland law (mu_s at other temperatures)
  double viscosity_index = 0.75;            ///< [-] omega of mu ~ T^omega (SCARAB's mu0) of the model
  double conductivity_W_mK = 0.0;           ///< [W/(m K)] USSA-76 thermal conductivity
  double mean_free_path_m = 0.0;            ///< [m] of the mean-free-path model, proportional to 1/n
  MoleFractions mole_fractions = sea_level_mole_fractions;  ///< [-] composition
};

}  // namespace breakup::engine
