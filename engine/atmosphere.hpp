#pragma once
// Atmosphere models: the US Standard Atmosphere 1976 (0-1000 km) and user tables (NRLMSISE-00, GRAM output),
// plus the gas properties derived from temperature, density and composition (reference physics.md §1).
//
// USSA-76 (physics.md §1.1-1.2):
// - Below 86 km geometric: the exact layer equations in geopotential altitude H = r0 z/(r0 + z). They
//   give the molecular-scale temperature T_M and the pressure; rho = p M0/(R* T_M) exactly. The kinetic
//   temperature is T = T_M (M/M0) with M/M0 = 1 below 80 km and the standard's Table 8 (0.5 km steps in
//   geometric altitude, 0.999579 at 86 km) interpolated linearly in 80-86 km. Below 0 km the first layer
//   is continued.
// - Above 86 km: T from the four pieces of §1.2; density by log-linear interpolation in geometric altitude
//   through the standard's printed Table I densities; mean molar mass and gamma from the Table VIII species
//   (M = sum n_i M_i / sum n_i; gamma mole-weighted, 7/5 for N2 and O2, 5/3 for O, Ar, He, H), interpolated
//   linearly; p = rho R* T / M. Above 1000 km log(rho) follows the last segment's scale height.
// - At 86 km the two definitions meet with a density step of 2.5e-5 (Table I prints 6.958e-6 where the
//   layer equations give 6.95782e-6), a temperature step of 4e-7 and a gamma step from 1.4 (the standard's
//   value below 86 km) to 1.4026 (argon counted as monatomic).
//
// Tables (`from_table`): rows in strictly ascending geometric altitude, at least two (io validates them).
// Between rows log(rho) is linear and T, M and gamma are linear in altitude; p = rho R* T / M. Outside the
// table log(rho) continues with the scale height of the nearest end segment (above the top: the last
// segment's, below the bottom: the first segment's), while T, M and gamma stay at the end row's values.
//
// Gas properties for both: R = R*/M, cp = gamma R/(gamma - 1), a = sqrt(gamma R T), USSA-76 conductivity,
// n = p/(k T), and the viscosity and mean free path of the atmosphere's GasModel (spec.hpp), from the
// composition: below 86 km USSA-76's sea-level mole fractions (gas.hpp), above it those of Table VIII,
// linear in altitude between the nodes; a table's from its species columns (linear between rows, the end
// rows' outside), or the sea-level ones for a table without them.
// - Mean free path, physics.md §1.5: hard_sphere 1/(sqrt(2) pi sigma^2 n), sigma = 3.65e-10 m; vhs_mixture
//   TITAN's lambda = C1/rho = (5 - 2w)(7 - 2w)/24 / (sqrt(2) pi d^2 n), d and w the mole-fraction averages of
//   the species' reference diameters and viscosity indices (Bird). It is Bird's viscosity-based mean free
//   path lambda = 2(5 - 2w)(7 - 2w)/15 sqrt(m/(2 pi k T)) mu/rho with the hard-sphere viscosity of
//   diameter d, mu = 5/16 sqrt(pi m k T)/(pi d^2), so temperature-independent (not Bird's VHS
//   (T_ref/T)^(w - 1/2) form); it is 0.81 times the hard sphere of the same diameter at w = 0.74.
// - Viscosity, physics.md §1.6: sutherland_air USSA-76's beta T^1.5/(T + S); species_mixture
//   C2 T^1.5/(T + C1) with C1 and C2 mole-fraction averaged over the species (species_sutherland).
#include <utility>
#include <vector>

#include "engine/gas.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

/// Constants as USSA-76 defines them (physics.md §1.1, §1.2). Note that k differs from R*/N_A by 2.3e-6.
namespace ussa76 {
inline constexpr double gas_constant_J_molK = 8.31432;             ///< [J/(mol K)] R*
inline constexpr double boltzmann_J_K = 1.380622e-23;              ///< [J/K] k
inline constexpr double avogadro_1_mol = 6.022169e23;              ///< [1/mol] N_A
inline constexpr double sea_level_molar_mass_kg_mol = 28.9644e-3;  ///< [kg/mol] M0
inline constexpr double collision_diameter_m = 3.65e-10;           ///< [m] sigma, hard-sphere mean free path
inline constexpr double earth_radius_m = 6356766.0;                ///< [m] r0, geopotential altitude
}  // namespace ussa76

/// Sutherland's law with the USSA-76 constants: beta T^1.5/(T + S), beta = 1.458e-6, S = 110.4 K.
double sutherland_viscosity_Pa_s(double temperature_K);

/// Sutherland's law mu = C2 T^1.5/(T + C1).
struct SutherlandLaw {
  double c2_kg_msK05 = 0.0;  ///< [kg/(m s K^0.5)] C2 (beta)
  double c1_K = 0.0;         ///< [K] C1 (S)
  double viscosity_Pa_s(double temperature_K) const;
};

/// A species' Sutherland constants as physics.md §1.6 tabulates TITAN's (N and O take N2's and O2's, H
/// takes H2's), except argon: TITAN's 21.25e-6 is argon's reference viscosity mu0 = 2.125e-5 Pa s at
/// T0 = 273 K with S = 144 K (F. M. White, Viscous Fluid Flow, Table 1-2, the Sutherland-law table)
/// written where C2 goes; C2 = mu0 (T0 + S)/T0^1.5 = 1.96449e-6, 10.8 times smaller.
SutherlandLaw species_sutherland(Species species);

/// Bird's VHS parameters of a species as physics.md §1.5 lists them (TITAN's table).
struct VhsParameters {
  double diameter_m = 0.0;       ///< [m] reference diameter d
  double viscosity_index = 0.0;  ///< [-] omega
};
VhsParameters species_vhs(Species species);

/// The mole-fraction averages of the species' VHS diameters and viscosity indices.
VhsParameters mixture_vhs(const MoleFractions& x);

/// Sutherland constants C1 and C2, each mole-fraction averaged over species_sutherland (TITAN's mixing).
SutherlandLaw mixture_sutherland(const MoleFractions& x);

/// [m] Mean free path of the model at number density n [1/m^3] (see the header comment).
double mean_free_path_m(MeanFreePathModel model, const MoleFractions& x, double number_density_m3);

/// USSA-76 thermal conductivity (the standard's eq. 53): 2.64638e-3 T^1.5/(T + 245.4 10^(-12/T)).
double ussa76_conductivity_W_mK(double temperature_K);

/// The full gas state from the four primary quantities: p = rho R* T/M and the derived properties above.
GasState gas_state(double temperature_K, double density_kg_m3, double molar_mass_kg_mol, double gamma,
                   const MoleFractions& mole_fractions = sea_level_mole_fractions, GasModel model = {});

/// Number densities of the species a composition table may carry (USSA-76 Table VIII, NRLMSISE-00 output).
struct SpeciesNumberDensities {
  double N2_m3 = 0.0;  ///< [1/m^3]
  double O2_m3 = 0.0;  ///< [1/m^3]
  double O_m3 = 0.0;   ///< [1/m^3]
  double He_m3 = 0.0;  ///< [1/m^3]
  double Ar_m3 = 0.0;  ///< [1/m^3]
  double N_m3 = 0.0;   ///< [1/m^3]
  double H_m3 = 0.0;   ///< [1/m^3]
};

/// A table row from a composition: rho = sum n_i M_i / N_A, M = rho N_A / sum n_i, gamma mole-weighted
/// (7/5 for N2 and O2, 5/3 for the atoms), the mole fractions n_i / sum n_i. Molar masses of physics.md
/// §1.2; N is half of N2.
/// Precondition: every density >= 0 and their sum > 0.
AtmosphereRow row_from_composition(double altitude_m, double temperature_K, const SpeciesNumberDensities& n);

class Atmosphere {
 public:
  /// USSA-76 (the default-constructed atmosphere is the same, with the default GasModel).
  Atmosphere() = default;
  static Atmosphere ussa76(GasModel model = {});
  /// Precondition: at least two rows in strictly ascending altitude, positive T, rho, M and gamma > 1.
  static Atmosphere from_table(std::vector<AtmosphereRow> rows, GasModel model = {});

  /// Gas state at geometric altitude [m]; density_factor multiplies density, pressure and number density
  /// (temperature, molar mass, gamma and composition unchanged). No allocation.
  GasState at(double altitude_m, double density_factor = 1.0) const;

  /// [m] The geometric altitude where the mean free path is `mean_free_path_m`: bisection to 1 mm in
  /// [min_search_altitude_m, max_search_altitude_m], clamped to those ends when the mean free path lies
  /// outside their values (one of the crossings if it is not monotone in altitude).
  double altitude_of_mean_free_path(double mean_free_path_m, double density_factor = 1.0) const;
  static constexpr double min_search_altitude_m = -5e3;
  static constexpr double max_search_altitude_m = 2000e3;

  const GasModel& gas_model() const { return gas_model_; }

  bool is_table() const { return !nodes_.empty(); }

  /// One interpolation node: log-linear density and linear T, M, gamma towards the next node; the slopes of
  /// the last node carry the extrapolation above the top (density only).
  struct Node {
    double altitude_m = 0.0;             ///< [m] geometric altitude
    double density_kg_m3 = 0.0;          ///< [kg/m^3]
    double temperature_K = 0.0;          ///< [K]
    double molar_mass_kg_mol = 0.0;      ///< [kg/mol]
    double gamma = 1.4;                  ///< [-]
    double dlog_density_dz = 0.0;        ///< [1/m] towards the next node (last node: the last segment's)
    double dtemperature_dz = 0.0;        ///< [K/m] towards the next node (last node: 0)
    double dmolar_mass_dz = 0.0;         ///< [kg/(mol m)] towards the next node (last node: 0)
    double dgamma_dz = 0.0;              ///< [1/m] towards the next node (last node: 0)
    MoleFractions mole_fractions{};      ///< [-]
    MoleFractions dmole_fractions_dz{};  ///< [1/m] towards the next node (last node: 0)
  };

 private:
  Atmosphere(std::vector<Node> nodes, GasModel model) : nodes_(std::move(nodes)), gas_model_(model) {}

  std::vector<Node> nodes_;  ///< empty: USSA-76 (its tables are static), else the user table
  GasModel gas_model_;
};

}  // namespace breakup::engine
