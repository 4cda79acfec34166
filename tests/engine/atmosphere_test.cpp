// Atmosphere and gas properties against the reference tables of physics.md §1 (USSA-76) and closed forms.
#include "engine/atmosphere.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace breakup::engine {
namespace {

constexpr double r0_m = 6356766.0;  // physics.md §1.1

/// Geometric altitude of a geopotential altitude: inverse of H = r0 z/(r0 + z) (physics.md §1.1).
double geometric_from_geopotential(double geopotential_m) {
  return r0_m * geopotential_m / (r0_m - geopotential_m);
}

void expect_relative(double actual, double expected, double tolerance, const char* what, double altitude_m) {
  EXPECT_NEAR(actual / expected, 1.0, tolerance)
      << what << " at " << altitude_m << " m: " << actual << " vs " << expected;
}

/// Half a unit in the last printed digit of a value printed with `significant_digits` digits, relative.
double printing_tolerance(double printed, int significant_digits) {
  const double unit = std::pow(10.0, std::floor(std::log10(std::abs(printed))) - (significant_digits - 1));
  return 0.5 * unit / std::abs(printed);
}

TEST(Ussa76, LayerBasePressuresAndTemperatures) {
  // physics.md §1.1 layer table: H_b, T_b (molecular-scale), P_b.
  struct Base {
    double geopotential_m, temperature_K, pressure_Pa;
  };
  const std::array<Base, 7> bases{{{0.0, 288.15, 101325.0},
                                   {11000.0, 216.65, 22632.06},
                                   {20000.0, 216.65, 5474.889},
                                   {32000.0, 228.65, 868.0187},
                                   {47000.0, 270.65, 110.9063},
                                   {51000.0, 270.65, 66.93887},
                                   {71000.0, 214.65, 3.956420}}};
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (const Base& base : bases) {
    const double z_m = geometric_from_geopotential(base.geopotential_m);
    const GasState gas = atmosphere.at(z_m);
    // Below 80 km M = M0, so the kinetic temperature is the molecular-scale one.
    expect_relative(gas.temperature_K, base.temperature_K, 1e-12, "T_b", z_m);
    // The table's seven digits; the code derives P_b from P0 by the layer equations, as the reference did.
    expect_relative(gas.pressure_Pa, base.pressure_Pa, printing_tolerance(base.pressure_Pa, 7), "P_b", z_m);
  }
}

TEST(Ussa76, DensityCheckpointsByGeopotentialAltitude) {
  // physics.md §1.1: USSA Table I densities at geopotential 49.4, 61.5, 79.5, 84.0 km.
  const std::array<std::array<double, 2>, 4> checkpoints{
      {{49400.0, 1.0544e-3}, {61500.0, 2.3764e-4}, {79500.0, 1.7035e-5}, {84000.0, 8.0510e-6}}};
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (const auto& [geopotential_m, density] : checkpoints) {
    const double z_m = geometric_from_geopotential(geopotential_m);
    expect_relative(atmosphere.at(z_m).density_kg_m3, density, 1e-4, "rho", z_m);
  }
}

TEST(Ussa76, ValidationTable60To85Km) {
  // physics.md §1.3: USSA T, p, rho and hard-sphere mean free path. §1.3 prints the molecular-scale
  // temperature T_M (as USSA Table I does in 80-86 km); the kinetic temperature is T_M M/M0, with M/M0 =
  // 0.999694 at 85 km (USSA-76 Table 8) and 1 at and below 80 km.
  struct Row {
    double z_km, molecular_temperature_K, pressure_Pa, density_kg_m3, mean_free_path_m, molar_mass_ratio;
  };
  const std::array<Row, 11> rows{{{60.0, 247.02, 21.959, 3.0968e-4, 2.62e-4, 1.0},
                                  {63.0, 238.78, 14.516, 2.1178e-4, 3.84e-4, 1.0},
                                  {65.0, 233.29, 10.930, 1.6321e-4, 4.98e-4, 1.0},
                                  {69.4, 221.23, 5.7183, 9.0045e-5, 9.02e-4, 1.0},
                                  {70.0, 219.59, 5.2209, 8.2829e-5, 9.81e-4, 1.0},
                                  {71.2, 216.30, 4.3435, 6.9955e-5, 1.16e-3, 1.0},
                                  {73.0, 212.31, 3.2802, 5.3824e-5, 1.51e-3, 1.0},
                                  {75.0, 208.40, 2.3881, 3.9921e-5, 2.04e-3, 1.0},
                                  {78.0, 202.54, 1.4674, 2.5239e-5, 3.22e-3, 1.0},
                                  {80.0, 198.64, 1.0525, 1.8458e-5, 4.40e-3, 1.0},
                                  {85.0, 188.89, 0.44568, 8.2195e-6, 9.89e-3, 0.999694}}};
  const Atmosphere atmosphere = Atmosphere::ussa76({.mean_free_path = MeanFreePathModel::hard_sphere});
  for (const Row& row : rows) {
    const double z_m = row.z_km * 1e3;
    const GasState gas = atmosphere.at(z_m);
    expect_relative(gas.temperature_K, row.molecular_temperature_K * row.molar_mass_ratio, 1e-4, "T", z_m);
    expect_relative(gas.pressure_Pa, row.pressure_Pa, 1e-4, "p", z_m);
    expect_relative(gas.density_kg_m3, row.density_kg_m3, 1e-4, "rho", z_m);
    // lambda = 1/(sqrt(2) pi sigma^2 n) with n = p/(k T) is proportional to T: the same M/M0 correction.
    expect_relative(gas.mean_free_path_m, row.mean_free_path_m * row.molar_mass_ratio,
                    printing_tolerance(row.mean_free_path_m, 3), "mean free path", z_m);
    expect_relative(gas.molar_mass_kg_mol, 28.9644e-3 * row.molar_mass_ratio, 1e-12, "M", z_m);
  }
}

TEST(Ussa76, MolecularWeightRatioTableInTheTransition) {
  // USSA-76 Table 8 entries (M/M0 at 0.5 km steps from 80 km, physics.md §1.1 gives 0.999579 at 86 km); the
  // density p M0/(R* T_M) does not depend on the ratio, the kinetic temperature and M scale with it.
  const std::array<std::array<double, 2>, 4> entries{
      {{81000.0, 0.999989}, {83000.0, 0.999870}, {84500.0, 0.999741}, {85500.0, 0.999641}}};
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (const auto& [z_m, ratio] : entries) {
    const GasState gas = atmosphere.at(z_m);
    EXPECT_NEAR(gas.molar_mass_kg_mol / 28.9644e-3, ratio, 1e-15) << z_m;
    // T_M from the layer-6 equation (physics.md §1.1): 214.65 - 0.002 (H - 71000).
    const double geopotential_m = r0_m * z_m / (r0_m + z_m);
    const double molecular_temperature_K = 214.65 - 0.0020 * (geopotential_m - 71000.0);
    expect_relative(gas.temperature_K, molecular_temperature_K * ratio, 1e-13, "T", z_m);
    expect_relative(gas.density_kg_m3, gas.pressure_Pa * 28.9644e-3 / (8.31432 * molecular_temperature_K),
                    1e-13, "rho", z_m);
  }
}

// physics.md §1.2 published upper table (T, rho, p) and, for 200-1000 km, USSA-76 Table I (rho; physics.md's
// Table VIII sums agree to 1e-3: 2.541e-10, 1.918e-11, 5.216e-13; 1000 km: Table I's 3.561e-15).
struct UpperRow {
  double z_km, temperature_K, density_kg_m3, pressure_Pa;  // 0: not printed
};
constexpr std::array<UpperRow, 13> upper_rows{{{86.0, 186.87, 6.958e-6, 0.37338},
                                               {90.0, 186.87, 3.416e-6, 0.18359},
                                               {95.0, 188.42, 1.393e-6, 7.5966e-2},
                                               {100.0, 195.08, 5.604e-7, 3.2011e-2},
                                               {110.0, 240.00, 9.708e-8, 7.1042e-3},
                                               {115.0, 0.0, 4.289e-8, 0.0},
                                               {120.0, 360.00, 2.222e-8, 2.5382e-3},
                                               {130.0, 469.27, 8.152e-9, 1.2505e-3},
                                               {150.0, 634.39, 2.076e-9, 4.5422e-4},
                                               {200.0, 854.56, 2.541e-10, 0.0},
                                               {300.0, 0.0, 1.916e-11, 0.0},
                                               {500.0, 999.24, 5.215e-13, 0.0},
                                               {1000.0, 0.0, 3.561e-15, 0.0}}};

TEST(Ussa76, UpperTableDensitiesAtTheNodesExactly) {
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (const UpperRow& row : upper_rows) {
    EXPECT_EQ(atmosphere.at(row.z_km * 1e3).density_kg_m3, row.density_kg_m3) << row.z_km << " km";
  }
}

TEST(Ussa76, UpperTemperaturesAndPressures) {
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (const UpperRow& row : upper_rows) {
    const double z_m = row.z_km * 1e3;
    const GasState gas = atmosphere.at(z_m);
    // physics.md §1.2 temperature checks, T(100) = 195.08 K etc.
    if (row.temperature_K > 0.0) expect_relative(gas.temperature_K, row.temperature_K, 1e-4, "T", z_m);
    // p = rho R* T/M with rho printed to four digits: the pressure is good to the density's printing.
    if (row.pressure_Pa > 0.0) {
      expect_relative(gas.pressure_Pa, row.pressure_Pa, printing_tolerance(row.density_kg_m3, 4) + 1e-5, "p",
                      z_m);
    }
  }
}

TEST(Ussa76, UpperTemperaturePieces) {
  // physics.md §1.2 formulas evaluated by hand between the checkpoints.
  const Atmosphere atmosphere = Atmosphere::ussa76();
  EXPECT_DOUBLE_EQ(atmosphere.at(88000.0).temperature_K, 186.8673);
  const double x = (105.0 - 91.0) / -19.9429;
  EXPECT_DOUBLE_EQ(atmosphere.at(105000.0).temperature_K, 263.1905 - 76.3232 * std::sqrt(1.0 - x * x));
  EXPECT_DOUBLE_EQ(atmosphere.at(115000.0).temperature_K, 240.0 + 12.0 * 5.0);
  const double xi = (400.0 - 120.0) * (6356.766 + 120.0) / (6356.766 + 400.0);
  EXPECT_DOUBLE_EQ(atmosphere.at(400000.0).temperature_K, 1000.0 - 640.0 * std::exp(-0.01875 * xi));
}

/// Oracle: M and gamma of a Table VIII row (physics.md §1.2 molar masses; 7/5 diatomic, 5/3 atomic).
struct Composition {
  double N2, O, O2, Ar, He;
};
void expect_composition(const GasState& gas, const Composition& n, double z_km) {
  const double total = n.N2 + n.O + n.O2 + n.Ar + n.He;
  const double mass =
      n.N2 * 0.0280134 + n.O * 0.01599939 + n.O2 * 0.0319988 + n.Ar * 0.039948 + n.He * 0.0040026;
  const double gamma = ((n.N2 + n.O2) * 1.4 + (n.O + n.Ar + n.He) * 5.0 / 3.0) / total;
  EXPECT_NEAR(gas.molar_mass_kg_mol / (mass / total), 1.0, 1e-14) << z_km;
  EXPECT_NEAR(gas.gamma, gamma, 1e-14) << z_km;
}

TEST(Ussa76, MolarMassAndGammaFromTheSpeciesTable) {
  const Atmosphere atmosphere = Atmosphere::ussa76();
  // physics.md §1.2 Table VIII rows (86 km: the exact Z7 values of the same section).
  expect_composition(atmosphere.at(86e3), {1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14}, 86.0);
  expect_composition(atmosphere.at(100e3), {9.210e18, 4.298e17, 2.151e18, 9.501e16, 1.133e14}, 100.0);
  expect_composition(atmosphere.at(120e3), {3.726e17, 9.275e16, 4.395e16, 1.366e15, 3.888e13}, 120.0);
  // Between nodes M and gamma are linear in altitude.
  const GasState mid = atmosphere.at(105e3);
  const GasState low = atmosphere.at(100e3);
  const GasState high = atmosphere.at(110e3);
  EXPECT_NEAR(mid.molar_mass_kg_mol, 0.5 * (low.molar_mass_kg_mol + high.molar_mass_kg_mol), 1e-16);
  EXPECT_NEAR(mid.gamma, 0.5 * (low.gamma + high.gamma), 1e-14);
  // And the density log-linearly: the geometric mean at the midpoint.
  EXPECT_NEAR(mid.density_kg_m3 / std::sqrt(5.604e-7 * 9.708e-8), 1.0, 1e-14);
}

TEST(Ussa76, ContinuityAt86Km) {
  // Below 86 km: the layer-6 equation of physics.md §1.1 at H(86 km) = 84852.0458 m'. (The layer-7 row's
  // P_7 = 0.3733836 Pa belongs to H_7 = 84852.0 m', 0.046 m' lower: 7.9e-6 denser.) Above: Table I's printed
  // 6.958e-6, a step of 2.5e-5, within the printing of its four digits.
  const double geopotential_m = r0_m * 86000.0 / (r0_m + 86000.0);
  const double molecular_temperature_K = 214.65 - 0.0020 * (geopotential_m - 71000.0);
  const double exponent = 9.80665 * 28.9644e-3 / (8.31432 * -0.0020);
  const double pressure_Pa = 3.956420 * std::pow(214.65 / molecular_temperature_K, exponent);
  const double layer_density = pressure_Pa * 28.9644e-3 / (8.31432 * molecular_temperature_K);
  const Atmosphere atmosphere = Atmosphere::ussa76();
  const GasState below = atmosphere.at(86000.0 - 1e-6);
  const GasState above = atmosphere.at(86000.0);
  expect_relative(below.density_kg_m3, layer_density, printing_tolerance(3.956420, 7), "rho", 86e3);
  const double density_step = above.density_kg_m3 / below.density_kg_m3 - 1.0;
  EXPECT_NEAR(density_step, 6.958e-6 / layer_density - 1.0, printing_tolerance(3.956420, 7));
  EXPECT_NEAR(density_step, 2.53e-5, 0.01e-5);
  EXPECT_LT(std::abs(density_step), printing_tolerance(6.958e-6, 4));
  // T7 = 186.8673 K (physics.md §1.1) against T_M(86 km) 0.999579 = 186.8672 K.
  EXPECT_NEAR(above.temperature_K / below.temperature_K - 1.0, 0.0, 1e-6);
  EXPECT_NEAR(above.molar_mass_kg_mol / below.molar_mass_kg_mol - 1.0, 0.0, 1e-6);
  EXPECT_NEAR(above.pressure_Pa / below.pressure_Pa - 1.0, density_step, 2e-6);
  // gamma: 1.4 below (USSA-76), the mole-weighted composition above (argon and O monatomic).
  EXPECT_EQ(below.gamma, 1.4);
  EXPECT_NEAR(above.gamma, 1.4026, 1e-4);
}

TEST(Ussa76, ContinuousAtTheLayerBoundaries) {
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (double geopotential_m : {11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0}) {
    const double z_m = geometric_from_geopotential(geopotential_m);
    const GasState below = atmosphere.at(z_m - 1e-6);
    const GasState above = atmosphere.at(z_m + 1e-6);
    expect_relative(above.temperature_K, below.temperature_K, 1e-9, "T", z_m);
    expect_relative(above.pressure_Pa, below.pressure_Pa, 1e-9, "p", z_m);
    expect_relative(above.density_kg_m3, below.density_kg_m3, 1e-9, "rho", z_m);
  }
  for (double z_m : {80000.0, 91000.0, 110000.0, 120000.0}) {
    expect_relative(atmosphere.at(z_m + 1e-6).temperature_K, atmosphere.at(z_m - 1e-6).temperature_K, 2e-6,
                    "T", z_m);
  }
}

TEST(Ussa76, DensityFallsMonotonicallyTo1000Km) {
  // Hydrostatic balance: density decreases with altitude everywhere.
  const Atmosphere atmosphere = Atmosphere::ussa76();
  double previous = atmosphere.at(-1000.0).density_kg_m3;
  for (double z_m = -900.0; z_m <= 1.0e6; z_m += 100.0) {
    const double density = atmosphere.at(z_m).density_kg_m3;
    ASSERT_LT(density, previous) << z_m;
    previous = density;
  }
}

TEST(GasProperties, SutherlandConductivityAndSpeedOfSound) {
  // physics.md §1.6: mu(288.15) = 1.7894e-5 Pa s; "mu(219.6, i.e. 70 km) = 1.4377e-5" is the value at the 70
  // km temperature 219.59 K of §1.3 (at 219.60 K it is 1.43778e-5, which rounds to 1.4378e-5).
  EXPECT_NEAR(sutherland_viscosity_Pa_s(288.15) / 1.7894e-5, 1.0, printing_tolerance(1.7894e-5, 5));
  EXPECT_NEAR(sutherland_viscosity_Pa_s(219.59) / 1.4377e-5, 1.0, printing_tolerance(1.4377e-5, 5));
  // USSA-76 sea-level thermal conductivity 2.5326e-2 W/(m K) (the standard's Table III; eq. 53 with 245.4).
  EXPECT_NEAR(ussa76_conductivity_W_mK(288.15) / 2.5326e-2, 1.0, printing_tolerance(2.5326e-2, 5));
  const GasState sea_level = Atmosphere::ussa76().at(0.0);
  // USSA-76 sea-level speed of sound 340.29 m/s: sqrt(1.4 R*/M0 T0).
  EXPECT_NEAR(sea_level.speed_of_sound_m_s, 340.29, 0.005);
  EXPECT_NEAR(sea_level.density_kg_m3, 1.225, 0.0005);  // USSA-76 rho0 = 1.225 kg/m^3
  EXPECT_DOUBLE_EQ(sea_level.viscosity_Pa_s, sutherland_viscosity_Pa_s(288.15));
}

TEST(GasProperties, DerivedFromThePrimaryQuantities) {
  // R = R*/M, cp = gamma R/(gamma - 1), a = sqrt(gamma R T), n = p/(k T), lambda = 1/(sqrt(2) pi sigma^2 n).
  for (double z_m : {30e3, 84e3, 140e3}) {
    const GasState gas = Atmosphere::ussa76({.mean_free_path = MeanFreePathModel::hard_sphere}).at(z_m);
    const double gas_constant = 8.31432 / gas.molar_mass_kg_mol;
    EXPECT_DOUBLE_EQ(gas.gas_constant_J_kgK, gas_constant);
    EXPECT_DOUBLE_EQ(gas.cp_J_kgK, gas.gamma * gas_constant / (gas.gamma - 1.0));
    EXPECT_DOUBLE_EQ(gas.speed_of_sound_m_s, std::sqrt(gas.gamma * gas_constant * gas.temperature_K));
    EXPECT_DOUBLE_EQ(gas.number_density_m3, gas.pressure_Pa / (1.380622e-23 * gas.temperature_K));
    EXPECT_DOUBLE_EQ(gas.mean_free_path_m,
                     1.0 / (std::sqrt(2.0) * std::numbers::pi * 3.65e-10 * 3.65e-10 * gas.number_density_m3));
    EXPECT_DOUBLE_EQ(gas.pressure_Pa, gas.density_kg_m3 * gas_constant * gas.temperature_K);
  }
  // gas_state() is the same completion from (T, rho, M, gamma).
  const GasState gas = gas_state(250.0, 1e-3, 0.028, 1.4);
  EXPECT_DOUBLE_EQ(gas.pressure_Pa, 1e-3 * 8.31432 * 250.0 / 0.028);
  EXPECT_DOUBLE_EQ(gas.viscosity_Pa_s, sutherland_viscosity_Pa_s(250.0));
  EXPECT_DOUBLE_EQ(gas.conductivity_W_mK, ussa76_conductivity_W_mK(250.0));
}

std::vector<AtmosphereRow> example_rows() {
  return {{.altitude_m = 60e3,
           .temperature_K = 240.0,
           .density_kg_m3 = 3.0e-4,
           .molar_mass_kg_mol = 0.029,
           .gamma = 1.40},
          {.altitude_m = 80e3,
           .temperature_K = 200.0,
           .density_kg_m3 = 2.0e-5,
           .molar_mass_kg_mol = 0.028,
           .gamma = 1.42},
          {.altitude_m = 100e3,
           .temperature_K = 190.0,
           .density_kg_m3 = 5.0e-7,
           .molar_mass_kg_mol = 0.027,
           .gamma = 1.44}};
}

void expect_density_factor_scaling(const Atmosphere& atmosphere, double z_m) {
  const GasState nominal = atmosphere.at(z_m);
  // A power of two scales every floating-point product exactly.
  const GasState doubled = atmosphere.at(z_m, 2.0);
  EXPECT_EQ(doubled.density_kg_m3, 2.0 * nominal.density_kg_m3) << z_m;
  EXPECT_EQ(doubled.pressure_Pa, 2.0 * nominal.pressure_Pa) << z_m;
  EXPECT_EQ(doubled.number_density_m3, 2.0 * nominal.number_density_m3) << z_m;
  EXPECT_EQ(1.0 / doubled.mean_free_path_m, 2.0 / nominal.mean_free_path_m) << z_m;
  EXPECT_EQ(doubled.temperature_K, nominal.temperature_K) << z_m;
  EXPECT_EQ(doubled.viscosity_Pa_s, nominal.viscosity_Pa_s) << z_m;
  EXPECT_EQ(doubled.speed_of_sound_m_s, nominal.speed_of_sound_m_s) << z_m;
  EXPECT_EQ(doubled.gamma, nominal.gamma) << z_m;
  const GasState scaled = atmosphere.at(z_m, 0.8);
  EXPECT_DOUBLE_EQ(scaled.density_kg_m3, 0.8 * nominal.density_kg_m3) << z_m;
  EXPECT_DOUBLE_EQ(scaled.pressure_Pa, 0.8 * nominal.pressure_Pa) << z_m;
  EXPECT_DOUBLE_EQ(scaled.number_density_m3, 0.8 * nominal.number_density_m3) << z_m;
  EXPECT_DOUBLE_EQ(1.0 / scaled.mean_free_path_m, 0.8 / nominal.mean_free_path_m) << z_m;
  EXPECT_EQ(scaled.temperature_K, nominal.temperature_K) << z_m;
}

TEST(DensityFactor, ScalesDensityPressureNumberDensityAndInverseMeanFreePath) {
  for (double z_m : {0.0, 50e3, 83e3, 86e3, 125e3, 700e3})
    expect_density_factor_scaling(Atmosphere::ussa76(), z_m);
  const Atmosphere table = Atmosphere::from_table(example_rows());
  for (double z_m : {50e3, 70e3, 100e3, 120e3}) expect_density_factor_scaling(table, z_m);
}

TEST(TableAtmosphere, ReproducesItsRowsExactly) {
  const Atmosphere table = Atmosphere::from_table(example_rows());
  EXPECT_TRUE(table.is_table());
  EXPECT_FALSE(Atmosphere::ussa76().is_table());
  for (const AtmosphereRow& row : example_rows()) {
    const GasState gas = table.at(row.altitude_m);
    EXPECT_EQ(gas.density_kg_m3, row.density_kg_m3);
    EXPECT_EQ(gas.temperature_K, row.temperature_K);
    EXPECT_EQ(gas.molar_mass_kg_mol, row.molar_mass_kg_mol);
    EXPECT_EQ(gas.gamma, row.gamma);
    EXPECT_DOUBLE_EQ(gas.pressure_Pa,
                     row.density_kg_m3 * 8.31432 * row.temperature_K / row.molar_mass_kg_mol);
  }
}

TEST(TableAtmosphere, LogInterpolatesBetweenRows) {
  const Atmosphere table = Atmosphere::from_table(example_rows());
  // Midpoint 70 km: rho = sqrt(3e-4 2e-5) = 7.745966692e-5 (geometric mean), T, M, gamma arithmetic means.
  const GasState mid = table.at(70e3);
  EXPECT_NEAR(mid.density_kg_m3, 7.745966692414834e-5, 1e-18);
  EXPECT_NEAR(mid.temperature_K, 220.0, 1e-12);
  EXPECT_NEAR(mid.molar_mass_kg_mol, 0.0285, 1e-16);
  EXPECT_NEAR(mid.gamma, 1.41, 1e-14);
  EXPECT_NEAR(mid.pressure_Pa, 7.745966692414834e-5 * 8.31432 * 220.0 / 0.0285, 1e-12);
  // A quarter of the way: rho = 3e-4 (2e-5/3e-4)^(1/4).
  EXPECT_NEAR(table.at(65e3).density_kg_m3 / (3e-4 * std::pow(2e-5 / 3e-4, 0.25)), 1.0, 1e-14);
}

TEST(TableAtmosphere, ExtrapolatesTheEndSegmentsScaleHeights) {
  const Atmosphere table = Atmosphere::from_table(example_rows());
  // One segment above the top: rho = 5e-7 (5e-7/2e-5); T, M, gamma of the top row.
  const GasState above = table.at(120e3);
  EXPECT_NEAR(above.density_kg_m3 / (5e-7 * 5e-7 / 2e-5), 1.0, 1e-14);
  EXPECT_EQ(above.temperature_K, 190.0);
  EXPECT_EQ(above.molar_mass_kg_mol, 0.027);
  EXPECT_EQ(above.gamma, 1.44);
  // Half a segment below the bottom: rho = 3e-4 sqrt(3e-4/2e-5); T, M, gamma of the bottom row.
  const GasState below = table.at(50e3);
  EXPECT_NEAR(below.density_kg_m3 / (3e-4 * std::sqrt(3e-4 / 2e-5)), 1.0, 1e-14);
  EXPECT_EQ(below.temperature_K, 240.0);
  EXPECT_EQ(below.molar_mass_kg_mol, 0.029);
  EXPECT_EQ(below.gamma, 1.40);
}

TEST(Composition, Table8RowSumsAndMeanMolarMass) {
  // physics.md §1.2 Table VIII, 100 km: the row sums to rho = 5.604e-7 kg/m^3.
  const AtmosphereRow row = row_from_composition(
      100e3, 195.08,
      {.N2_m3 = 9.210e18, .O2_m3 = 2.151e18, .O_m3 = 4.298e17, .He_m3 = 1.133e14, .Ar_m3 = 9.501e16});
  EXPECT_NEAR(row.density_kg_m3 / 5.604e-7, 1.0, printing_tolerance(5.604e-7, 4));
  EXPECT_EQ(row.altitude_m, 100e3);
  EXPECT_EQ(row.temperature_K, 195.08);
  // Pure N and pure H: their own molar masses (N = N2/2, physics.md §1.2) and gamma 5/3.
  const AtmosphereRow nitrogen = row_from_composition(0.0, 300.0, {.N_m3 = 1e20});
  EXPECT_DOUBLE_EQ(nitrogen.molar_mass_kg_mol, 0.0140067);
  EXPECT_DOUBLE_EQ(nitrogen.gamma, 5.0 / 3.0);
  const AtmosphereRow hydrogen = row_from_composition(0.0, 300.0, {.H_m3 = 1e20});
  EXPECT_DOUBLE_EQ(hydrogen.density_kg_m3, 1e20 * 0.00100797 / 6.022169e23);
}

// ---- Gas models (physics.md §1.5, §1.6)
// --------------------------------------------------------------------

constexpr double boltzmann = 1.380622e-23;  // USSA-76 k, physics.md §1.2
constexpr double avogadro = 6.022169e23;    // USSA-76 N_A, physics.md §1.2

MoleFractions pure(Species species) {
  MoleFractions x{};
  x[static_cast<std::size_t>(species)] = 1.0;
  return x;
}

/// Bird's viscosity-based mean free path, as physics.md §1.5 writes its "equivalent form":
/// lambda = [2 (5 - 2w)(7 - 2w)/15] mu_HS / (rho sqrt(2 pi R T)), with the hard-sphere (Chapman-Enskog first
/// approximation) viscosity of diameter d, mu_HS = 5/16 sqrt(pi m k T)/(pi d^2), rho = n m, R = k/m.
double bird_mean_free_path(double diameter_m, double omega, double molar_mass_kg_mol, double temperature_K,
                           double number_density_m3) {
  const double pi = std::numbers::pi;
  const double m = molar_mass_kg_mol / avogadro;
  const double mu_hs =
      5.0 / 16.0 * std::sqrt(pi * m * boltzmann * temperature_K) / (pi * diameter_m * diameter_m);
  const double rho = number_density_m3 * m;
  const double r = boltzmann / m;
  return 2.0 * (5.0 - 2.0 * omega) * (7.0 - 2.0 * omega) / 15.0 * mu_hs /
         (rho * std::sqrt(2.0 * pi * r * temperature_K));
}

/// TITAN's form as physics.md §1.5 lists it: C0 = (5 m/16) sqrt(pi R)/(pi d^2),
/// C1 = 2 C0 (5 - 2w)(7 - 2w)/(15 sqrt(2 pi R)), lambda = C1/rho.
double titan_mean_free_path(double diameter_m, double omega, double molar_mass_kg_mol,
                            double number_density_m3) {
  const double pi = std::numbers::pi;
  const double m = molar_mass_kg_mol / avogadro;
  const double r = boltzmann / m;
  const double c0 = 5.0 * m / 16.0 * std::sqrt(pi * r) / (pi * diameter_m * diameter_m);
  const double c1 = 2.0 * c0 * (5.0 - 2.0 * omega) * (7.0 - 2.0 * omega) / (15.0 * std::sqrt(2.0 * pi * r));
  return c1 / (number_density_m3 * m);
}

TEST(VhsMeanFreePath, SingleSpeciesEqualsBirdsFormula) {
  // Pure N2 (physics.md §1.5: d = 3.784e-10 m, omega = 0.74) at T = 200 K, n = 1e20 m^-3: Bird's
  // viscosity-based form and TITAN's C1/rho both, 1.2726e-2 m; the same at 1000 K (temperature-independent).
  const double n = 1e20;
  const double expected = bird_mean_free_path(3.784e-10, 0.74, 0.0280134, 200.0, n);
  EXPECT_NEAR(expected / titan_mean_free_path(3.784e-10, 0.74, 0.0280134, n), 1.0, 1e-14);
  EXPECT_NEAR(expected / bird_mean_free_path(3.784e-10, 0.74, 0.0280134, 1000.0, n), 1.0, 1e-14);
  EXPECT_NEAR(expected, 1.27263e-2, 1e-7);
  EXPECT_NEAR(mean_free_path_m(MeanFreePathModel::vhs_mixture, pure(Species::N2), n) / expected, 1.0, 1e-14);
  // Through the gas state: n = p/(k T) of (T, rho, M).
  const double rho = n * 0.0280134 / avogadro;
  const GasState gas = gas_state(200.0, rho, 0.0280134, 1.4, pure(Species::N2));
  EXPECT_NEAR(
      gas.mean_free_path_m / bird_mean_free_path(3.784e-10, 0.74, 0.0280134, 200.0, gas.number_density_m3),
      1.0, 1e-14);
  // 0.81 x the hard sphere of the same diameter (physics.md §1.5: "about 0.80 x"): (5 - 1.48)(7 - 1.48)/24.
  EXPECT_NEAR(expected * std::sqrt(2.0) * std::numbers::pi * 3.784e-10 * 3.784e-10 * n, 3.52 * 5.52 / 24.0,
              1e-14);
}

TEST(VhsMeanFreePath, MixtureOfOneSpeciesIsThatSpecies) {
  // physics.md §1.5 species table: a mixture with one mole fraction 1 is that species' own formula.
  struct Row {
    Species species;
    double diameter_m, omega, molar_mass_kg_mol;
  };
  const std::array<Row, 7> rows{{{Species::N2, 3.784e-10, 0.74, 0.0280134},
                                 {Species::O2, 3.636e-10, 0.77, 0.0319988},
                                 {Species::O, 3.0e-10, 0.8, 0.01599939},
                                 {Species::N, 3.0e-10, 0.8, 0.0140067},
                                 {Species::Ar, 3.659e-10, 0.81, 0.039948},
                                 {Species::He, 2.33e-10, 0.66, 0.0040026},
                                 {Species::H, 3.0e-10, 0.8, 0.00100797}}};
  const double n = 3e19;
  for (const Row& row : rows) {
    EXPECT_NEAR(mean_free_path_m(MeanFreePathModel::vhs_mixture, pure(row.species), n) /
                    bird_mean_free_path(row.diameter_m, row.omega, row.molar_mass_kg_mol, 250.0, n),
                1.0, 1e-14)
        << static_cast<int>(row.species);
  }
  // Half N2, half O2: the mole-fraction averages d = 3.71e-10 m, omega = 0.755.
  MoleFractions half{};
  half[static_cast<std::size_t>(Species::N2)] = 0.5;
  half[static_cast<std::size_t>(Species::O2)] = 0.5;
  EXPECT_NEAR(mean_free_path_m(MeanFreePathModel::vhs_mixture, half, n) /
                  bird_mean_free_path(3.71e-10, 0.755, 0.029, 250.0, n),
              1.0, 1e-14);
}

TEST(VhsMeanFreePath, AtmosphereAgreesWithTitansValueAt70Km) {
  // physics.md §1.5 [CALC]: TITAN's lambda at 70 km is 1.07e-3 m on its MSIS density 5.7689e-5 kg/m^3
  // (§3.4); lambda rho = C1 depends only on the composition (both well mixed, sea level), so USSA-76's
  // lambda rho at 70 km equals it to the 3 printed digits.
  const GasState gas = Atmosphere::ussa76().at(70e3);
  EXPECT_NEAR(gas.mean_free_path_m * gas.density_kg_m3 / (1.07e-3 * 5.7689e-5), 1.0,
              printing_tolerance(1.07e-3, 3));
  // And the 1.31: the hard sphere's Knudsen number over this one at 90 km (composition of Table
  // VIII).
  const GasState hard = Atmosphere::ussa76({.mean_free_path = MeanFreePathModel::hard_sphere}).at(90e3);
  EXPECT_NEAR(hard.mean_free_path_m / Atmosphere::ussa76().at(90e3).mean_free_path_m, 1.31, 0.005);
}

TEST(HardSphereMeanFreePath, IsTodaysFormula) {
  // USSA-76 (physics.md §1.5): 1/(sqrt(2) pi sigma^2 n), sigma = 3.65e-10 m, whatever the composition;
  // USSA-76 Table I prints 9.81e-4 m at 70 km (physics.md §1.3).
  const double n = 7.7e20;
  for (const MoleFractions& x : {sea_level_mole_fractions, pure(Species::He)}) {
    EXPECT_EQ(mean_free_path_m(MeanFreePathModel::hard_sphere, x, n),
              1.0 / (std::sqrt(2.0) * std::numbers::pi * 3.65e-10 * 3.65e-10 * n));
  }
  const Atmosphere hard = Atmosphere::ussa76({.mean_free_path = MeanFreePathModel::hard_sphere});
  EXPECT_NEAR(hard.at(70e3).mean_free_path_m / 9.81e-4, 1.0, printing_tolerance(9.81e-4, 3));
}

TEST(Composition, SeaLevelMoleFractionsMatchThe86KmDefiningValues) {
  // USSA-76 keeps the sea-level mixing ratios of N2, Ar and He up to 86 km: their ratios in gas.hpp equal
  // those of the 86 km defining number densities (physics.md §1.2) to 4 digits (O2 is partly dissociated).
  const auto x = [](Species s) { return sea_level_mole_fractions[static_cast<std::size_t>(s)]; };
  EXPECT_NEAR((x(Species::N2) / x(Species::Ar)) / (1.129794e20 / 1.351400e18), 1.0, 1e-4);
  EXPECT_NEAR((x(Species::N2) / x(Species::He)) / (1.129794e20 / 7.5817e14), 1.0, 1e-4);
  double sum = 0.0;
  for (double fraction : sea_level_mole_fractions) sum += fraction;
  EXPECT_NEAR(sum, 1.0, 1e-15);
  // Below 86 km the gas carries it; at 90 km Table VIII's (physics.md §1.2): O = 2.443e17 / sum.
  EXPECT_EQ(Atmosphere::ussa76().at(50e3).mole_fractions, sea_level_mole_fractions);
  const double sum90 = 5.547e19 + 2.443e17 + 1.479e19 + 6.574e17 + 3.976e14;
  const GasState at90 = Atmosphere::ussa76().at(90e3);
  EXPECT_NEAR(at90.mole_fractions[static_cast<std::size_t>(Species::O)], 2.443e17 / sum90, 1e-15);
  EXPECT_NEAR(at90.mole_fractions[static_cast<std::size_t>(Species::Ar)], 6.574e17 / sum90, 1e-15);
  // Halfway between the 90 and 95 km nodes: linear in altitude.
  const double sum95 = 2.268e19 + 4.365e17 + 5.83e18 + 2.583e17 + 1.973e14;
  EXPECT_NEAR(Atmosphere::ussa76().at(92.5e3).mole_fractions[static_cast<std::size_t>(Species::O)],
              0.5 * (2.443e17 / sum90 + 4.365e17 / sum95), 1e-15);
}

TEST(SpeciesMixtureViscosity, PureNitrogenIsNitrogensSutherlandLaw) {
  // physics.md §1.6: N2 C1 = 111 K, C2 = 1.4067e-6; mu = C2 T^1.5/(T + C1), at 250 K 1.5403e-5 Pa s.
  const GasState gas = gas_state(250.0, 1e-3, 0.0280134, 1.4, pure(Species::N2),
                                 {.viscosity = ViscosityModel::species_mixture});
  EXPECT_NEAR(gas.viscosity_Pa_s / (1.4067e-6 * std::pow(250.0, 1.5) / (250.0 + 111.0)), 1.0, 1e-14);
  EXPECT_EQ(gas.sutherland_temperature_K, 111.0);
  EXPECT_NEAR(gas.viscosity_index, 0.74, 1e-15);  // N2's VHS omega (physics.md §1.5), for SCARAB
  // The air law keeps USSA-76's constants and SCARAB's 0.75 (physics.md §1.6, §3.4).
  const GasState air = gas_state(250.0, 1e-3, 0.0280134, 1.4, pure(Species::N2));
  EXPECT_EQ(air.viscosity_Pa_s, sutherland_viscosity_Pa_s(250.0));
  EXPECT_EQ(air.sutherland_temperature_K, 110.4);
  EXPECT_EQ(air.viscosity_index, 0.75);
}

TEST(SpeciesMixtureViscosity, ArgonConstantFromItsReferenceViscosity) {
  // White, Viscous Fluid Flow, Table 1-2 (Sutherland's law): argon mu0 = 2.125e-5 Pa s at T0 = 273 K,
  // S = 144 K (physics.md §1.6's C1). The law through (T0, mu0): C2 T0^1.5/(T0 + C1) = mu0.
  const SutherlandLaw argon = species_sutherland(Species::Ar);
  EXPECT_EQ(argon.c1_K, 144.0);
  EXPECT_NEAR(argon.c2_kg_msK05 * std::pow(273.0, 1.5) / (273.0 + 144.0) / 2.125e-5, 1.0, 1e-14);
  EXPECT_NEAR(argon.viscosity_Pa_s(273.0), 2.125e-5, 1e-19);
  // TITAN's 21.25e-6 (physics.md §1.6, "sic") is mu0 in C2's place: 10.8 times this C2.
  EXPECT_NEAR(21.25e-6 / argon.c2_kg_msK05, 10.82, 0.005);
  // Bird's VHS table gives argon 2.117e-5 Pa s at 273 K [MEM]: the derived law agrees to 0.4 %.
  EXPECT_NEAR(argon.viscosity_Pa_s(273.0) / 2.117e-5, 1.0, 0.004);
}

TEST(SpeciesMixtureViscosity, SeaLevelMixtureNearTheAirLawAndThePeersArgonGap) {
  // At 70 km (T = 219.59 K, physics.md §1.3) the mixed constants with the derived argon C2 stay within 0.5 %
  // of USSA-76's air law; with TITAN's argon value the mixture is 11.9 % above it (issue 25, item 4).
  const GasState gas = Atmosphere::ussa76({.viscosity = ViscosityModel::species_mixture}).at(70e3);
  const double air = sutherland_viscosity_Pa_s(gas.temperature_K);
  EXPECT_NEAR(gas.viscosity_Pa_s / air, 1.0, 0.005);
  SutherlandLaw peer = mixture_sutherland(sea_level_mole_fractions);
  peer.c2_kg_msK05 += sea_level_mole_fractions[static_cast<std::size_t>(Species::Ar)] *
                      (21.25e-6 - species_sutherland(Species::Ar).c2_kg_msK05);
  EXPECT_NEAR(peer.viscosity_Pa_s(gas.temperature_K) / air, 1.119, 0.0015);
  // SCARAB's exponent is the mole-averaged omega, about 0.746 (physics.md §3.1).
  EXPECT_NEAR(gas.viscosity_index, 0.746, 0.001);
}

TEST(Atmosphere, AltitudeOfAMeanFreePath) {
  // The inverse of at(): the altitude returned has the mean free path asked for, to the 1 mm bisection.
  const Atmosphere atmosphere = Atmosphere::ussa76();
  for (double lambda_m : {1e-6, 4e-2, 80.0}) {
    const double z_m = atmosphere.altitude_of_mean_free_path(lambda_m);
    EXPECT_NEAR(atmosphere.at(z_m).mean_free_path_m / lambda_m, 1.0, 1e-6) << lambda_m;
  }
  // A density factor 2 halves the mean free path everywhere.
  const double z_m = atmosphere.altitude_of_mean_free_path(4e-2, 2.0);
  EXPECT_NEAR(atmosphere.at(z_m, 2.0).mean_free_path_m / 4e-2, 1.0, 1e-6);
  // Outside the search range: its ends.
  EXPECT_EQ(atmosphere.altitude_of_mean_free_path(1e-12), Atmosphere::min_search_altitude_m);
  EXPECT_EQ(atmosphere.altitude_of_mean_free_path(1e30), Atmosphere::max_search_altitude_m);
}

TEST(TableAtmosphere, InterpolatesTheComposition) {
  // Species rows carry their mole fractions (linear between rows); rows without them the sea-level ones.
  std::vector<AtmosphereRow> rows{row_from_composition(80e3, 200.0, {.N2_m3 = 3e20, .O2_m3 = 1e20}),
                                  row_from_composition(100e3, 190.0, {.N2_m3 = 1e18, .O_m3 = 1e18})};
  const Atmosphere table = Atmosphere::from_table(rows);
  const MoleFractions mid = table.at(90e3).mole_fractions;
  EXPECT_NEAR(mid[static_cast<std::size_t>(Species::N2)], 0.5 * (0.75 + 0.5), 1e-15);
  EXPECT_NEAR(mid[static_cast<std::size_t>(Species::O2)], 0.5 * 0.25, 1e-15);
  EXPECT_NEAR(mid[static_cast<std::size_t>(Species::O)], 0.5 * 0.5, 1e-15);
  EXPECT_EQ(table.at(120e3).mole_fractions, rows.back().mole_fractions);
  EXPECT_EQ(Atmosphere::from_table(example_rows()).at(70e3).mole_fractions, sea_level_mole_fractions);
}

}  // namespace
}  // namespace breakup::engine
