#include "engine/atmosphere.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <span>

namespace breakup::engine {
namespace {

using ussa76::avogadro_1_mol;
using ussa76::boltzmann_J_K;
using ussa76::gas_constant_J_molK;
using ussa76::sea_level_molar_mass_kg_mol;

constexpr double standard_gravity_m_s2 = 9.80665;   // g0, physics.md §1.1
constexpr double lower_atmosphere_top_m = 86000.0;  // Z7: layer 7 base, 84.852 km geopotential
constexpr double lower_atmosphere_gamma = 1.4;      // USSA-76's ratio of specific heats below 86 km

// Species molar masses [kg/mol], physics.md §1.2; N is half of N2.
constexpr double molar_mass_N2 = 0.0280134;
constexpr double molar_mass_O2 = 0.0319988;
constexpr double molar_mass_O = 0.01599939;
constexpr double molar_mass_He = 0.0040026;
constexpr double molar_mass_Ar = 0.039948;
constexpr double molar_mass_N = 0.5 * molar_mass_N2;
constexpr double molar_mass_H = 0.00100797;
constexpr double gamma_diatomic = 7.0 / 5.0;
constexpr double gamma_monatomic = 5.0 / 3.0;

constexpr std::size_t index(Species species) {
  return static_cast<std::size_t>(species);
}

// Bird's VHS reference diameters [m] and viscosity indices, physics.md §1.5 (TITAN's table), by Species.
constexpr std::array<double, species_count> vhs_diameter_m{3.784e-10, 3.636e-10, 3.0e-10, 3.0e-10,
                                                           3.659e-10, 2.33e-10,  3.0e-10};
constexpr std::array<double, species_count> vhs_viscosity_index{0.74, 0.77, 0.8, 0.8, 0.81, 0.66, 0.8};

// Sutherland constants, physics.md §1.6 (TITAN's table), by Species; argon's C2 is derived below.
constexpr std::array<double, species_count> sutherland_c1_K{111.0, 127.0, 127.0, 111.0, 144.0, 79.4, 72.0};
constexpr std::array<double, species_count> sutherland_c2{1.4067e-6, 1.6934e-6,  1.6934e-6, 1.4067e-6,
                                                          0.0,       1.48438e-6, 0.63624e-6};
// Argon (White, Viscous Fluid Flow, Table 1-2): mu0 at T0 and S; C2 = mu0 (T0 + S)/T0^1.5.
constexpr double argon_reference_viscosity_Pa_s = 2.125e-5;
constexpr double argon_reference_temperature_K = 273.0;

/// One USSA-76 layer below 86 km (physics.md §1.1), with its base pressure derived from P0 by the layer
/// equations.
struct Layer {
  double base_geopotential_m = 0.0;  ///< [m'] H_b
  double lapse_K_m = 0.0;            ///< [K/m'] L_b
  double base_temperature_K = 0.0;   ///< [K] molecular-scale temperature T_b
  double base_pressure_Pa = 0.0;     ///< [Pa] P_b
  double pressure_exponent = 0.0;    ///< L_b != 0: g0 M0/(R* L_b) [-]; L_b = 0: g0 M0/(R* T_b) [1/m']
};

constexpr std::size_t layer_count = 7;

std::array<Layer, layer_count> make_layers() {
  constexpr std::array<double, layer_count> base_geopotential_m{0.0,     11000.0, 20000.0, 32000.0,
                                                                47000.0, 51000.0, 71000.0};
  constexpr std::array<double, layer_count> lapse_K_m{-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020};
  constexpr double g0_M0_over_R = standard_gravity_m_s2 * sea_level_molar_mass_kg_mol / gas_constant_J_molK;
  std::array<Layer, layer_count> layers{};
  double temperature_K = 288.15;  // T0
  double pressure_Pa = 101325.0;  // P0
  for (std::size_t b = 0; b < layer_count; ++b) {
    Layer& layer = layers[b];
    layer.base_geopotential_m = base_geopotential_m[b];
    layer.lapse_K_m = lapse_K_m[b];
    layer.base_temperature_K = temperature_K;
    layer.base_pressure_Pa = pressure_Pa;
    layer.pressure_exponent =
        layer.lapse_K_m != 0.0 ? g0_M0_over_R / layer.lapse_K_m : g0_M0_over_R / layer.base_temperature_K;
    if (b + 1 < layer_count) {
      const double thickness_m = base_geopotential_m[b + 1] - base_geopotential_m[b];
      const double top_temperature_K = temperature_K + layer.lapse_K_m * thickness_m;
      pressure_Pa = layer.lapse_K_m != 0.0
                        ? pressure_Pa * std::pow(temperature_K / top_temperature_K, layer.pressure_exponent)
                        : pressure_Pa * std::exp(-layer.pressure_exponent * thickness_m);
      temperature_K = top_temperature_K;
    }
  }
  return layers;
}

const std::array<Layer, layer_count>& lower_layers() {
  static const std::array<Layer, layer_count> layers = make_layers();
  return layers;
}

// USSA-76 Table 8: M/M0 at geometric 80.0, 80.5, ..., 86.0 km, interpolated linearly between entries.
constexpr double molar_mass_ratio_start_m = 80000.0;
constexpr double molar_mass_ratio_step_m = 500.0;
constexpr std::array<double, 13> molar_mass_ratio{1.000000, 0.999996, 0.999989, 0.999971, 0.999941,
                                                  0.999909, 0.999870, 0.999829, 0.999786, 0.999741,
                                                  0.999694, 0.999641, 0.999579};

double molar_mass_ratio_at(double altitude_m) {
  if (altitude_m <= molar_mass_ratio_start_m) return 1.0;
  const double steps = (altitude_m - molar_mass_ratio_start_m) / molar_mass_ratio_step_m;
  const std::size_t i = std::min(static_cast<std::size_t>(steps), molar_mass_ratio.size() - 2);
  const double fraction = steps - static_cast<double>(i);
  return molar_mass_ratio[i] + fraction * (molar_mass_ratio[i + 1] - molar_mass_ratio[i]);
}

/// Kinetic temperature above 86 km, physics.md §1.2 (geometric Z).
double upper_temperature_K(double altitude_m) {
  const double z_km = altitude_m * 1e-3;
  if (z_km <= 91.0) return 186.8673;
  if (z_km <= 110.0) {
    const double x = (z_km - 91.0) / -19.9429;
    return 263.1905 - 76.3232 * std::sqrt(1.0 - x * x);
  }
  if (z_km <= 120.0) return 240.0 + 12.0 * (z_km - 110.0);
  constexpr double r0_km = ussa76::earth_radius_m * 1e-3;
  const double xi_km = (z_km - 120.0) * (r0_km + 120.0) / (r0_km + z_km);
  return 1000.0 - (1000.0 - 360.0) * std::exp(-0.01875 * xi_km);
}

/// Interpolation nodes with slopes (see Atmosphere::Node). Rows must be ascending, at least two.
std::vector<Atmosphere::Node> make_nodes(std::span<const AtmosphereRow> rows) {
  assert(rows.size() >= 2);
  std::vector<Atmosphere::Node> nodes(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const AtmosphereRow& row = rows[i];
    assert(row.temperature_K > 0.0 && row.density_kg_m3 > 0.0 && row.molar_mass_kg_mol > 0.0 &&
           row.gamma > 1.0);
    Atmosphere::Node& node = nodes[i];
    node.altitude_m = row.altitude_m;
    node.density_kg_m3 = row.density_kg_m3;
    node.temperature_K = row.temperature_K;
    node.molar_mass_kg_mol = row.molar_mass_kg_mol;
    node.gamma = row.gamma;
    node.mole_fractions = row.mole_fractions;
    if (i + 1 < rows.size()) {
      const AtmosphereRow& next = rows[i + 1];
      const double dz = next.altitude_m - row.altitude_m;
      assert(dz > 0.0);
      node.dlog_density_dz = std::log(next.density_kg_m3 / row.density_kg_m3) / dz;
      node.dtemperature_dz = (next.temperature_K - row.temperature_K) / dz;
      node.dmolar_mass_dz = (next.molar_mass_kg_mol - row.molar_mass_kg_mol) / dz;
      node.dgamma_dz = (next.gamma - row.gamma) / dz;
      for (std::size_t k = 0; k < species_count; ++k)
        node.dmole_fractions_dz[k] = (next.mole_fractions[k] - row.mole_fractions[k]) / dz;
    } else {  // the top row: the last segment's scale height, for extrapolation
      const AtmosphereRow& previous = rows[i - 1];
      node.dlog_density_dz =
          std::log(row.density_kg_m3 / previous.density_kg_m3) / (row.altitude_m - previous.altitude_m);
    }
  }
  return nodes;
}

/// USSA-76 above 86 km: Table I densities and Table VIII compositions (pp. 210-215) at the nodes.
/// 86 km: the standard's defining values at Z7 (physics.md §1.2). 115, 130, 140 and 750 km are Table VIII
/// rows that physics.md does not list; without them the interpolated M is 0.2-0.3 % off at 115-130 km and the
/// log-linear density 7 % off at 140 km and a factor 2.4 at 750 km. At 300 km O is 5.433e14 (physics.md
/// prints 5.443e14, which does not sum to Table I's 1.916e-11).
std::vector<Atmosphere::Node> make_upper_nodes() {
  struct TableRow {
    double altitude_km, density_kg_m3, N2, O, O2, Ar, He, H;
  };
  constexpr std::array<TableRow, 15> table{{
      {86.0, 6.958e-6, 1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14, 0.0},
      {90.0, 3.416e-6, 5.547e19, 2.443e17, 1.479e19, 6.574e17, 3.976e14, 0.0},
      {95.0, 1.393e-6, 2.268e19, 4.365e17, 5.83e18, 2.583e17, 1.973e14, 0.0},
      {100.0, 5.604e-7, 9.210e18, 4.298e17, 2.151e18, 9.501e16, 1.133e14, 0.0},
      {110.0, 9.708e-8, 1.641e18, 2.303e17, 2.621e17, 1.046e16, 5.821e13, 0.0},
      {115.0, 4.289e-8, 7.254e17, 1.428e17, 9.646e16, 3.386e15, 4.648e13, 0.0},
      {120.0, 2.222e-8, 3.726e17, 9.275e16, 4.395e16, 1.366e15, 3.888e13, 0.0},
      {130.0, 8.152e-9, 1.326e17, 4.625e16, 1.375e16, 3.458e14, 2.972e13, 0.0},
      {140.0, 3.831e-9, 6.009e16, 2.729e16, 5.702e15, 1.205e14, 2.449e13, 0.0},
      {150.0, 2.076e-9, 3.124e16, 1.780e16, 2.750e15, 5.0e13, 2.106e13, 3.767e11},
      {200.0, 2.541e-10, 2.925e15, 4.050e15, 1.918e14, 1.938e12, 1.310e13, 1.630e11},
      {300.0, 1.916e-11, 9.593e13, 5.433e14, 3.942e12, 1.568e10, 7.566e12, 1.049e11},
      {500.0, 5.215e-13, 2.592e11, 1.836e13, 4.607e9, 3.445e6, 3.215e12, 8.0e10},
      {750.0, 1.788e-14, 2.741e8, 3.666e11, 1.838e6, 1.967e2, 1.208e12, 6.249e10},
      {1000.0, 3.561e-15, 4.626e5, 9.562e9, 1.251e3, 2.188e-2, 4.850e11, 4.967e10},
  }};
  std::vector<AtmosphereRow> rows;
  rows.reserve(table.size());
  for (const TableRow& t : table) {
    const double altitude_m = t.altitude_km * 1e3;
    const SpeciesNumberDensities n{
        .N2_m3 = t.N2, .O2_m3 = t.O2, .O_m3 = t.O, .He_m3 = t.He, .Ar_m3 = t.Ar, .N_m3 = 0.0, .H_m3 = t.H};
    AtmosphereRow row = row_from_composition(altitude_m, upper_temperature_K(altitude_m), n);
    row.density_kg_m3 = t.density_kg_m3;  // Table I's printed density, not the 4-digit species sum
    rows.push_back(row);
  }
  return make_nodes(rows);
}

const std::vector<Atmosphere::Node>& upper_nodes() {
  static const std::vector<Atmosphere::Node> nodes = make_upper_nodes();
  return nodes;
}

struct Interpolated {
  double density_kg_m3, temperature_K, molar_mass_kg_mol, gamma;
  MoleFractions mole_fractions;
};

/// Anchors at the last node at or below the altitude (the first node below the table): log-linear density
/// along the anchor's slope (extrapolating outside), linear T, M, gamma clamped at the end rows.
Interpolated interpolate(const std::vector<Atmosphere::Node>& nodes, double altitude_m) {
  const auto above =
      std::upper_bound(nodes.begin(), nodes.end(), altitude_m,
                       [](double z, const Atmosphere::Node& node) { return z < node.altitude_m; });
  const Atmosphere::Node& anchor = above == nodes.begin() ? nodes.front() : *(above - 1);
  const double dz = altitude_m - anchor.altitude_m;
  const double dz_linear = std::max(dz, 0.0);
  Interpolated value{anchor.density_kg_m3 * std::exp(anchor.dlog_density_dz * dz),
                     anchor.temperature_K + anchor.dtemperature_dz * dz_linear,
                     anchor.molar_mass_kg_mol + anchor.dmolar_mass_dz * dz_linear,
                     anchor.gamma + anchor.dgamma_dz * dz_linear, anchor.mole_fractions};
  for (std::size_t k = 0; k < species_count; ++k)
    value.mole_fractions[k] += anchor.dmole_fractions_dz[k] * dz_linear;
  return value;
}

GasState complete_gas_state(double temperature_K, double pressure_Pa, double density_kg_m3,
                            double molar_mass_kg_mol, double gamma, const MoleFractions& mole_fractions,
                            GasModel model) {
  GasState gas;
  gas.temperature_K = temperature_K;
  gas.pressure_Pa = pressure_Pa;
  gas.density_kg_m3 = density_kg_m3;
  gas.number_density_m3 = pressure_Pa / (boltzmann_J_K * temperature_K);
  gas.molar_mass_kg_mol = molar_mass_kg_mol;
  gas.gamma = gamma;
  gas.gas_constant_J_kgK = gas_constant_J_molK / molar_mass_kg_mol;
  gas.cp_J_kgK = gamma * gas.gas_constant_J_kgK / (gamma - 1.0);
  gas.speed_of_sound_m_s = std::sqrt(gamma * gas.gas_constant_J_kgK * temperature_K);
  gas.mole_fractions = mole_fractions;
  switch (model.viscosity) {
    case ViscosityModel::sutherland_air:
      gas.viscosity_Pa_s = sutherland_viscosity_Pa_s(temperature_K);
      gas.sutherland_temperature_K = 110.4;
      gas.viscosity_index = 0.75;
      break;
    case ViscosityModel::species_mixture: {
      const SutherlandLaw law = mixture_sutherland(mole_fractions);
      gas.viscosity_Pa_s = law.viscosity_Pa_s(temperature_K);
      gas.sutherland_temperature_K = law.c1_K;
      gas.viscosity_index = mixture_vhs(mole_fractions).viscosity_index;
      break;
    }
  }
  gas.conductivity_W_mK = ussa76_conductivity_W_mK(temperature_K);
  gas.mean_free_path_m = mean_free_path_m(model.mean_free_path, mole_fractions, gas.number_density_m3);
  return gas;
}

GasState lower_atmosphere(double altitude_m, double density_factor, GasModel model) {
  const auto& layers = lower_layers();
  const double geopotential_m = ussa76::earth_radius_m * altitude_m / (ussa76::earth_radius_m + altitude_m);
  std::size_t b = layer_count - 1;
  while (b > 0 && geopotential_m < layers[b].base_geopotential_m) --b;
  const Layer& layer = layers[b];
  const double dh_m = geopotential_m - layer.base_geopotential_m;
  double molecular_temperature_K = layer.base_temperature_K;
  double pressure_Pa = 0.0;
  if (layer.lapse_K_m != 0.0) {
    molecular_temperature_K += layer.lapse_K_m * dh_m;
    pressure_Pa = layer.base_pressure_Pa *
                  std::pow(layer.base_temperature_K / molecular_temperature_K, layer.pressure_exponent);
  } else {
    pressure_Pa = layer.base_pressure_Pa * std::exp(-layer.pressure_exponent * dh_m);
  }
  const double density_kg_m3 =
      pressure_Pa * sea_level_molar_mass_kg_mol / (gas_constant_J_molK * molecular_temperature_K);
  const double ratio = molar_mass_ratio_at(altitude_m);
  return complete_gas_state(molecular_temperature_K * ratio, density_factor * pressure_Pa,
                            density_factor * density_kg_m3, sea_level_molar_mass_kg_mol * ratio,
                            lower_atmosphere_gamma, sea_level_mole_fractions, model);
}

GasState from_interpolated(const Interpolated& value, double temperature_K, double density_factor,
                           GasModel model) {
  const double density_kg_m3 = density_factor * value.density_kg_m3;
  const double pressure_Pa = density_kg_m3 * gas_constant_J_molK * temperature_K / value.molar_mass_kg_mol;
  return complete_gas_state(temperature_K, pressure_Pa, density_kg_m3, value.molar_mass_kg_mol, value.gamma,
                            value.mole_fractions, model);
}

}  // namespace

double sutherland_viscosity_Pa_s(double temperature_K) {
  return 1.458e-6 * temperature_K * std::sqrt(temperature_K) / (temperature_K + 110.4);
}

double SutherlandLaw::viscosity_Pa_s(double temperature_K) const {
  return c2_kg_msK05 * temperature_K * std::sqrt(temperature_K) / (temperature_K + c1_K);
}

SutherlandLaw species_sutherland(Species species) {
  const std::size_t k = index(species);
  if (species == Species::Ar) {
    const double t0 = argon_reference_temperature_K;
    return {argon_reference_viscosity_Pa_s * (t0 + sutherland_c1_K[k]) / (t0 * std::sqrt(t0)),
            sutherland_c1_K[k]};
  }
  return {sutherland_c2[k], sutherland_c1_K[k]};
}

VhsParameters species_vhs(Species species) {
  return {vhs_diameter_m[index(species)], vhs_viscosity_index[index(species)]};
}

VhsParameters mixture_vhs(const MoleFractions& x) {
  VhsParameters mixture;
  for (std::size_t k = 0; k < species_count; ++k) {
    mixture.diameter_m += x[k] * vhs_diameter_m[k];
    mixture.viscosity_index += x[k] * vhs_viscosity_index[k];
  }
  return mixture;
}

SutherlandLaw mixture_sutherland(const MoleFractions& x) {
  SutherlandLaw mixture;
  for (std::size_t k = 0; k < species_count; ++k) {
    const SutherlandLaw law = species_sutherland(static_cast<Species>(k));
    mixture.c2_kg_msK05 += x[k] * law.c2_kg_msK05;
    mixture.c1_K += x[k] * law.c1_K;
  }
  return mixture;
}

double mean_free_path_m(MeanFreePathModel model, const MoleFractions& x, double number_density_m3) {
  switch (model) {
    case MeanFreePathModel::hard_sphere: {
      constexpr double collision_area_m2 = std::numbers::sqrt2 * std::numbers::pi *
                                           ussa76::collision_diameter_m * ussa76::collision_diameter_m;
      return 1.0 / (collision_area_m2 * number_density_m3);
    }
    case MeanFreePathModel::vhs_mixture: {
      const VhsParameters vhs = mixture_vhs(x);
      const double w = vhs.viscosity_index;
      return (5.0 - 2.0 * w) * (7.0 - 2.0 * w) / 24.0 /
             (std::numbers::sqrt2 * std::numbers::pi * vhs.diameter_m * vhs.diameter_m * number_density_m3);
    }
  }
  return 0.0;
}

double ussa76_conductivity_W_mK(double temperature_K) {
  return 2.64638e-3 * temperature_K * std::sqrt(temperature_K) /
         (temperature_K + 245.4 * std::exp(-12.0 * std::numbers::ln10 / temperature_K));
}

GasState gas_state(double temperature_K, double density_kg_m3, double molar_mass_kg_mol, double gamma,
                   const MoleFractions& mole_fractions, GasModel model) {
  const double pressure_Pa = density_kg_m3 * gas_constant_J_molK * temperature_K / molar_mass_kg_mol;
  return complete_gas_state(temperature_K, pressure_Pa, density_kg_m3, molar_mass_kg_mol, gamma,
                            mole_fractions, model);
}

AtmosphereRow row_from_composition(double altitude_m, double temperature_K, const SpeciesNumberDensities& n) {
  const double diatomic_m3 = n.N2_m3 + n.O2_m3;
  const double monatomic_m3 = n.O_m3 + n.He_m3 + n.Ar_m3 + n.N_m3 + n.H_m3;
  const double total_m3 = diatomic_m3 + monatomic_m3;
  assert(total_m3 > 0.0);
  const double mass_kg_mol_m3 = n.N2_m3 * molar_mass_N2 + n.O2_m3 * molar_mass_O2 + n.O_m3 * molar_mass_O +
                                n.He_m3 * molar_mass_He + n.Ar_m3 * molar_mass_Ar + n.N_m3 * molar_mass_N +
                                n.H_m3 * molar_mass_H;
  AtmosphereRow row;
  row.altitude_m = altitude_m;
  row.temperature_K = temperature_K;
  row.density_kg_m3 = mass_kg_mol_m3 / avogadro_1_mol;
  row.molar_mass_kg_mol = mass_kg_mol_m3 / total_m3;
  row.gamma = (diatomic_m3 * gamma_diatomic + monatomic_m3 * gamma_monatomic) / total_m3;
  row.mole_fractions[index(Species::N2)] = n.N2_m3 / total_m3;
  row.mole_fractions[index(Species::O2)] = n.O2_m3 / total_m3;
  row.mole_fractions[index(Species::O)] = n.O_m3 / total_m3;
  row.mole_fractions[index(Species::N)] = n.N_m3 / total_m3;
  row.mole_fractions[index(Species::Ar)] = n.Ar_m3 / total_m3;
  row.mole_fractions[index(Species::He)] = n.He_m3 / total_m3;
  row.mole_fractions[index(Species::H)] = n.H_m3 / total_m3;
  return row;
}

Atmosphere Atmosphere::ussa76(GasModel model) {
  return Atmosphere({}, model);
}

Atmosphere Atmosphere::from_table(std::vector<AtmosphereRow> rows, GasModel model) {
  return Atmosphere(make_nodes(rows), model);
}

GasState Atmosphere::at(double altitude_m, double density_factor) const {
  if (!nodes_.empty()) {
    const Interpolated value = interpolate(nodes_, altitude_m);
    return from_interpolated(value, value.temperature_K, density_factor, gas_model_);
  }
  if (altitude_m < lower_atmosphere_top_m) return lower_atmosphere(altitude_m, density_factor, gas_model_);
  return from_interpolated(interpolate(upper_nodes(), altitude_m), upper_temperature_K(altitude_m),
                           density_factor, gas_model_);
}

double Atmosphere::altitude_of_mean_free_path(double mean_free_path_m, double density_factor) const {
  double low = min_search_altitude_m;
  double high = max_search_altitude_m;
  if (!(at(low, density_factor).mean_free_path_m < mean_free_path_m)) return low;
  if (!(at(high, density_factor).mean_free_path_m > mean_free_path_m)) return high;
  while (high - low > 1e-3) {
    const double middle = 0.5 * (low + high);
    (at(middle, density_factor).mean_free_path_m < mean_free_path_m ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

}  // namespace breakup::engine
