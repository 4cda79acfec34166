// Panel aerothermodynamics against the closed forms and tables of reference physics.md §2-3.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/aerothermo.hpp"
#include "engine/mesh.hpp"
#include "engine/primitives.hpp"

// Counts heap allocations so that the no-allocation contract of evaluate_aerothermo can be checked.
// The replacement operators pair malloc with free by design; g++ 12 at -O1 and above inlines them and then
// reports the (correct) pairing as "mismatched", so that one diagnostic is silenced for this file only.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> allocation_count{0};
}  // namespace

void* operator new(std::size_t size) {
  ++allocation_count;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace breakup::engine {
namespace {

constexpr double pi = std::numbers::pi;

/// Freestream gas from T and rho with the USSA-76 air model of physics.md §1.1, §1.5, §1.6 (M0, R*,
/// Sutherland beta = 1.458e-6 and S = 110.4 K, the USSA conductivity, hard-sphere mean free path).
GasState air(double temperature_K, double density_kg_m3) {
  GasState g;
  g.temperature_K = temperature_K;
  g.density_kg_m3 = density_kg_m3;
  g.molar_mass_kg_mol = 28.9644e-3;
  g.gamma = 1.4;
  g.gas_constant_J_kgK = 8.31432 / g.molar_mass_kg_mol;
  g.pressure_Pa = density_kg_m3 * g.gas_constant_J_kgK * temperature_K;
  g.cp_J_kgK = g.gamma * g.gas_constant_J_kgK / (g.gamma - 1.0);
  g.speed_of_sound_m_s = std::sqrt(g.gamma * g.gas_constant_J_kgK * temperature_K);
  g.viscosity_Pa_s = 1.458e-6 * std::pow(temperature_K, 1.5) / (temperature_K + 110.4);
  g.conductivity_W_mK = 2.64638e-3 * std::pow(temperature_K, 1.5) /
                        (temperature_K + 245.4 * std::pow(10.0, -12.0 / temperature_K));
  g.number_density_m3 = g.pressure_Pa / (1.380622e-23 * temperature_K);
  g.mean_free_path_m = 1.0 / (std::sqrt(2.0) * pi * 3.65e-10 * 3.65e-10 * g.number_density_m3);
  return g;
}

GasState ussa70km() {
  return air(219.59, 8.2829e-5);
}  // physics.md §1.3, 70 km USSA-76

/// Input with the air moving along -z (so sin(theta) = n_z for a panel of normal n), Kn set by the
/// reference length.
AeroInput input_at_knudsen(const GasState& gas, double speed_m_s, double knudsen) {
  AeroInput in;
  in.gas = gas;
  in.v_air_B_m_s = Vec3(0.0, 0.0, -speed_m_s);
  in.wall_temperature_K = 300.0;
  in.reference_length_m = gas.mean_free_path_m / knudsen;
  in.nose_radius_m = 1.0;
  return in;
}

/// One flat panel of unit area with the given outward normal, at the origin.
PanelSet single_panel(const Vec3& normal) {
  PanelSet p;
  p.centroid_m.push_back(Vec3::Zero());
  p.normal.push_back(normal.normalized());
  p.area_m2.push_back(1.0);
  return p;
}

double drag_along(const AeroResult& r, const Vec3& v_air) {
  return r.force_B_N.dot(v_air.normalized());
}

// ---- Building blocks ----------------------------------------------------------------------------------

TEST(CpMaxRayleigh, MatchesReferenceValues) {
  // physics.md §2.1 [CALC], gamma = 1.4, five digits given: tolerance half a unit of the last digit.
  EXPECT_NEAR(cp_max_rayleigh(std::numeric_limits<double>::infinity(), 1.4), 1.83937, 5e-6);
  EXPECT_NEAR(cp_max_rayleigh(25.0, 1.4), 1.83814, 5e-6);
  EXPECT_NEAR(cp_max_rayleigh(10.0, 1.4), 1.83167, 5e-6);
  EXPECT_NEAR(cp_max_rayleigh(3.4, 1.4), 1.77387, 5e-6);
  // TITAN's subsonic choice (physics.md §2.1): Cp_max = 1 for M <= 1.
  EXPECT_EQ(cp_max_rayleigh(0.8, 1.4), 1.0);
  // The M -> infinity branch is the limit of the finite formula.
  EXPECT_NEAR(cp_max_rayleigh(1e6, 1.4), cp_max_rayleigh(std::numeric_limits<double>::infinity(), 1.4), 1e-9);
}

TEST(BridgingFactor, MatchesReferenceTable) {
  // physics.md §2.4 table for Kc = 1e-3, Kf = 100, four digits given.
  const std::vector<std::pair<double, double>> table{
      {1e-3, 0.0023}, {3e-3, 0.0238}, {1e-2, 0.0682}, {3e-2, 0.1495}, {0.1, 0.3030},  {0.3, 0.4905},
      {1.0, 0.7142},  {3.0, 0.8655},  {10.0, 0.9552}, {30.0, 0.9874}, {100.0, 0.9980}};
  for (const auto& [kn, b] : table) EXPECT_NEAR(bridging_factor(kn, 1e-3, 100.0), b, 5e-5) << "Kn " << kn;
}

TEST(HeatFluxBridge, ReproducesKnotsAndScipyPchip) {
  // At a calibration radius and a knot the curve passes through the knot (physics.md §3.3 tables).
  EXPECT_NEAR(heat_flux_bridge(0.0547, 0.664), 0.527461, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.2903, 0.0875), 0.811123, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.3857, 5.3), 0.652585, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(2.5, 3.0), 0.890752, 1e-12);
  // Off the knots: scipy 1.10 PchipInterpolator through (log10 Kn, value) per radius, Kn clamped to the
  // knot range and clipped to [0, 1], then PchipInterpolator across the four radii (R clamped), evaluated
  // offline with /usr/bin/python3 (an independent implementation of the same interpolant).
  EXPECT_NEAR(heat_flux_bridge(0.1, 0.0875), 0.6785916693843653, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.1, 1.0), 0.603977890832217, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.5, 0.15), 0.8541039011070485, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(2.0, 4.0), 0.86824527924558, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.06, 0.3), 0.5779995252336599, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(30.0, 2.0), 0.9767663235841955, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(0.01, 10.0), 0.057856667980122865, 1e-12);
  EXPECT_NEAR(heat_flux_bridge(90.0, 0.05), 0.974679, 1e-12);
  // Monotone in Kn (PCHIP preserves the monotone knot data).
  double previous = 0.0;
  for (double log_kn = -3.0; log_kn <= 2.0; log_kn += 0.01) {
    const double b = heat_flux_bridge(std::pow(10.0, log_kn), 0.3);
    EXPECT_GE(b, previous - 1e-15);
    previous = b;
  }
}

TEST(HeatFluxBridge, LinearAndLogKnudsenAtAMidpoint) {
  // physics.md §3.3, the R = 0.0875 m curve (the first radius node, so B_q is that curve), interval
  // Kn 0.0261 -> 0.0583 (values 0.436749 -> 0.594931). Hermite cubic at the middle of an interval:
  // B = (y3 + y4)/2 + h (m3 - m4)/8, with the Fritsch-Butland slopes at the interior knots
  // m_k = (w1 + w2)/(w1/d_{k-1} + w2/d_k), w1 = 2 h_k + h_{k-1}, w2 = h_k + 2 h_{k-1}, by hand (python3):
  // - in Kn: h = 0.0322, m3 = 7.33774681575728, m4 = 1.89128216673321: B(0.0422) = 0.537762020212322;
  // - in log10 Kn: h = 0.349028047420733, m3 = 0.430742648881251, m4 = 0.376056343787131:
  //   B(sqrt(0.0261 0.0583) = 0.0390080760868823) = 0.518225881785957.
  EXPECT_NEAR(heat_flux_bridge(0.0422, 0.0875, HeatFluxBridgeVariable::knudsen), 0.537762020212322, 1e-13);
  EXPECT_NEAR(heat_flux_bridge(std::sqrt(0.0261 * 0.0583), 0.0875, HeatFluxBridgeVariable::log_knudsen),
              0.518225881785957, 1e-13);
  // At the linear midpoint the log curve gives 0.534433162392254 (same hand evaluation at t = 0.5605):
  // the two readings of the same knots differ by 0.0033 there.
  EXPECT_NEAR(heat_flux_bridge(0.0422, 0.0875), 0.534433162392254, 1e-13);
  // Both pass through the knots.
  EXPECT_NEAR(heat_flux_bridge(0.0583, 0.0875, HeatFluxBridgeVariable::knudsen), 0.594931, 1e-13);
  EXPECT_NEAR(heat_flux_bridge(0.404, 0.664, HeatFluxBridgeVariable::knudsen), 0.780311, 1e-13);
}

TEST(StagnationHeatFlux, ScarabUsesTheGassViscosityIndex) {
  // physics.md §3.1: St = 2.1/sqrt(Re0), Re0 = rho V 2 R_N/mu0, mu0 = mu (T0/T)^omega; omega = 0.7469 (the
  // sea-level mixture's mole-averaged VHS index, physics.md §1.5) instead of the air value 0.75.
  GasState gas = ussa70km();
  gas.viscosity_index = 0.7469;
  const double v = 7500.0;
  const double mach = v / gas.speed_of_sound_m_s;
  const double t0 = gas.temperature_K * (1.0 + 0.2 * mach * mach);
  const double mu0 = gas.viscosity_Pa_s * std::pow(t0 / gas.temperature_K, 0.7469);
  const double expected =
      2.1 / std::sqrt(gas.density_kg_m3 * v * 2.0 / mu0) * 0.5 * gas.density_kg_m3 * v * v * v;
  EXPECT_NEAR(
      stagnation_heat_flux_continuum(HeatFluxModel::scarab, gas, v, 1.0, 300.0, AeroSettings{}) / expected,
      1.0, 1e-14);
}

TEST(StagnationHeatFlux, MatchesReferenceCorrelations) {
  // physics.md §3.4: 1 m sphere, V = 7.5 km/s, 70 km USSA-76 (rho = 8.2829e-5, T = 219.59 K); three
  // significant digits given: tolerance half a unit of the third digit.
  const GasState gas = ussa70km();
  AeroSettings s;
  EXPECT_NEAR(stagnation_heat_flux_continuum(HeatFluxModel::sutton_graves, gas, 7500.0, 1.0, 300.0, s),
              6.69e5, 0.005e5);
  EXPECT_NEAR(stagnation_heat_flux_continuum(HeatFluxModel::detra_kemp_riddell, gas, 7500.0, 1.0, 300.0, s),
              7.63e5, 0.005e5);
  EXPECT_NEAR(stagnation_heat_flux_continuum(HeatFluxModel::scarab, gas, 7500.0, 1.0, 300.0, s), 7.71e5,
              0.005e5);
  s.sutton_graves_k = 1.7623e-4;
  EXPECT_NEAR(stagnation_heat_flux_continuum(HeatFluxModel::sutton_graves, gas, 7500.0, 1.0, 300.0, s),
              6.77e5, 0.005e5);
  // R_N^-0.5 scaling (physics.md §3.4) holds exactly for Sutton-Graves, DKR and SCARAB.
  for (const HeatFluxModel m : {HeatFluxModel::sutton_graves, HeatFluxModel::detra_kemp_riddell,
                                HeatFluxModel::scarab, HeatFluxModel::van_driest}) {
    const double q1 = stagnation_heat_flux_continuum(m, gas, 7500.0, 1.0, 300.0, s);
    const double q4 = stagnation_heat_flux_continuum(m, gas, 7500.0, 4.0, 300.0, s);
    EXPECT_NEAR(q4 / q1, 0.5, 1e-12);
  }
}

TEST(StagnationHeatFlux, VanDriestMatchesTitanValueAndHandEvaluation) {
  // physics.md §3.4 gives TITAN's van Driest 4.91e5 W/m^2 (Tw = 300 K) for its NRLMSISE gas at 70 km
  // (rho = 5.7689e-5, T = 221.7 K, §1.3). With the USSA-76 air model at that rho and T this code gives
  // 4.916e5; an offline evaluation with TITAN's own gas model (NASA-polynomial cp, mole-averaged
  // Sutherland, gamma 1.4022) gives 4.913e5, so the gas model alone moves it by 0.06 % and the table's
  // three digits by up to 0.1 %: tolerance 0.5 %.
  const GasState gas = air(221.7, 5.7689e-5);
  const AeroSettings s;
  const double q = stagnation_heat_flux_continuum(HeatFluxModel::van_driest, gas, 7500.0, 1.0, 300.0, s);
  EXPECT_NEAR(q, 4.91e5, 0.005 * 4.91e5);

  // Independent hand evaluation of the §3.1 van Driest formula, step by step.
  const double g = 1.4;
  const double mach = 7500.0 / gas.speed_of_sound_m_s;
  const double m2 = mach * mach;
  const double p02 = gas.pressure_Pa * std::pow((g + 1.0) * m2 / 2.0, g / (g - 1.0)) *
                     std::pow((g + 1.0) / (2.0 * g * m2 - (g - 1.0)), 1.0 / (g - 1.0));
  const double t0 = gas.temperature_K * (1.0 + (g - 1.0) / 2.0 * m2);
  const double rho_s = p02 / (gas.gas_constant_J_kgK * t0);
  const double mu_s = 1.458e-6 * std::pow(t0, 1.5) / (t0 + 110.4);
  const double pr = gas.viscosity_Pa_s * gas.cp_J_kgK / gas.conductivity_W_mK;
  const double dudx = std::sqrt(2.0 * (p02 - gas.pressure_Pa) / rho_s) / 1.0;
  const double expected = 0.763 * std::pow(pr, -0.6) * std::sqrt(rho_s * mu_s) * std::sqrt(dudx) *
                          (gas.cp_J_kgK * t0 - gas.cp_J_kgK * 300.0);
  EXPECT_NEAR(q, expected, 1e-10 * expected);
  EXPECT_NEAR(pr, 0.73, 0.005);  // the USSA-76 model's Prandtl number here (computed offline)
}

TEST(FreeMolecularHeatFlux, StagnationLimit) {
  // physics.md §3.4: at 130 km (TITAN-MSIS T = 542.4 K, rho = 6.1931e-9), V = 7564 m/s, the stagnation
  // value is about 1.35e3 W/m^2, a ratio 1.010 to rho V^3 / 2. The reference does not state Tw; the large-s
  // closed form q / (rho V^3 / 2) = (s^2 + g/(g-1) - (g+1)/(2(g-1)) Tw/T) / s^2 (from §3.1 with erf = 1,
  // e^-s^2 = 0) gives 1.0100 at Tw = 300 K.
  const GasState gas = air(542.4, 6.1931e-9);
  const double v = 7564.0;
  const double q = free_molecular_heat_flux(gas, v, 1.0, 300.0, 1.0);
  const double half_rho_v3 = 0.5 * gas.density_kg_m3 * v * v * v;
  EXPECT_NEAR(q / half_rho_v3, 1.010, 5e-4);
  EXPECT_NEAR(q, 1.35e3, 0.005e3);
  const double s2 = v * v / (2.0 * gas.gas_constant_J_kgK * gas.temperature_K);
  EXPECT_NEAR(q / half_rho_v3, (s2 + 3.5 - 3.0 * 300.0 / 542.4) / s2, 1e-12);
}

// ---- Continuum (Modified Newtonian) ---------------------------------------------------------------------

TEST(ModifiedNewtonian, SphereDrag) {
  // physics.md §2.3: Cd = Cp_max / 2 with reference pi R^2. Icosphere with 5 subdivisions (20 480
  // facets, vertices on the sphere): facets of circumradius ~0.019 R sit inside the sphere by a sagitta
  // ~1.9e-4 R, which shrinks the projected area and the drag by a few 1e-4: tolerance 1e-3 relative.
  const double radius = 1.0;
  const PanelSet panels = compute_panels(make_sphere(radius, 5));
  const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 1e-5);
  AeroResult r;
  evaluate_aerothermo(panels, {}, in, AeroSettings{}, r);
  EXPECT_EQ(r.regime, FlowRegime::continuum);
  const double cd = drag_along(r, in.v_air_B_m_s) / (r.dynamic_pressure_Pa * pi * radius * radius);
  const double cp_max = cp_max_rayleigh(r.mach, 1.4);
  EXPECT_NEAR(cd, cp_max / 2.0, 1e-3 * cp_max / 2.0);
  EXPECT_NEAR(cp_max, 1.8381, 2e-4);  // M = 25.25 lies between the §2.1 values at M = 25 and M = infinity
  EXPECT_NEAR(r.max_panel_shear_Pa, 0.0, 0.0);
  // Wetted area: the panels facing the air (n_z > 0), none shadowed.
  double windward_area = 0.0;
  for (std::size_t i = 0; i < panels.area_m2.size(); ++i) {
    if (panels.normal[i].z() > 0.0) windward_area += panels.area_m2[i];
  }
  EXPECT_NEAR(r.wetted_area_m2, windward_area, 1e-12 * windward_area);
  EXPECT_EQ(r.shadowed_area_m2, 0.0);
}

TEST(ModifiedNewtonian, CylinderInCrossflow) {
  // physics.md §2.3: Cd = (2/3) Cp_max with reference D L. 512 sides: the inscribed polygon's drag
  // differs from the circle's by O((pi/N)^2) = 4e-5: tolerance 2e-4.
  const double radius = 0.5;
  const double length = 2.0;
  const PanelSet panels = compute_panels(make_cylinder(radius, length, 512));
  const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 1e-5);  // air along -z: across the x axis
  AeroResult r;
  evaluate_aerothermo(panels, {}, in, AeroSettings{}, r);
  const double cd = drag_along(r, in.v_air_B_m_s) / (r.dynamic_pressure_Pa * 2.0 * radius * length);
  const double cp_max = cp_max_rayleigh(r.mach, 1.4);
  EXPECT_NEAR(cd, 2.0 / 3.0 * cp_max, 2e-4 * cp_max);
  EXPECT_NEAR(r.force_B_N.x(), 0.0, 1e-9 * r.force_B_N.norm());  // end caps are parallel to the flow
}

TEST(ModifiedNewtonian, FlatPlateNormalAndAtIncidence) {
  // physics.md §2.3: plate normal to the flow Cd = Cp_max; at incidence alpha CN = Cp_max sin^2 alpha,
  // CD = Cp_max sin^3 alpha, CL = Cp_max sin^2 alpha cos alpha (a one-sided plate of unit area).
  const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 1e-5);
  const double cp_max = cp_max_rayleigh(7500.0 / in.gas.speed_of_sound_m_s, 1.4);
  for (const double alpha_deg : {90.0, 60.0, 30.0, 10.0}) {
    const double alpha = alpha_deg * pi / 180.0;
    // Air along -z; the plate normal tilted from +z towards +x, so sin(theta) = sin(alpha).
    const Vec3 normal(std::cos(alpha), 0.0, std::sin(alpha));
    AeroResult r;
    evaluate_aerothermo(single_panel(normal), {}, in, AeroSettings{}, r);
    const double q = r.dynamic_pressure_Pa;
    const double cn = -r.force_B_N.dot(normal) / q;
    const double cd = drag_along(r, in.v_air_B_m_s) / q;
    const double cl = r.force_B_N.x() / q;  // perpendicular to the flow, in the plane of the normal
    const double sa = std::sin(alpha);
    EXPECT_NEAR(cn, cp_max * sa * sa, 1e-12) << alpha_deg;
    EXPECT_NEAR(cd, cp_max * sa * sa * sa, 1e-12) << alpha_deg;
    EXPECT_NEAR(std::abs(cl), cp_max * sa * sa * std::cos(alpha), 1e-12) << alpha_deg;
  }
  // The lee side of the plate gets nothing.
  AeroResult lee;
  evaluate_aerothermo(single_panel(Vec3(0.0, 0.0, -1.0)), {}, in, AeroSettings{}, lee);
  EXPECT_EQ(lee.force_B_N, Vec3::Zero());
  EXPECT_EQ(lee.heat_rate_W, 0.0);
  EXPECT_EQ(lee.wetted_area_m2, 0.0);
}

// ---- Free molecular (Schaaf-Chambre) --------------------------------------------------------------------

/// Gas whose speed ratio s = V / sqrt(2 R T) is exactly `s` at V = 7500 m/s.
GasState gas_with_speed_ratio(double s) {
  const double r = 8.31432 / 28.9644e-3;
  const double t = 7500.0 * 7500.0 / (2.0 * r * s * s);
  return air(t, 1e-10);
}

/// [-] The §2.2 Schaaf-Chambre Cp and C_tau written out term by term (sigma_n = sigma_t = 1 unless given).
double schaaf_chambre_cp(double s, double sin_theta, double tw_ratio, double sigma_n = 1.0) {
  const double a = s * sin_theta;
  return (((2.0 - sigma_n) / std::sqrt(pi) * a + 0.5 * sigma_n * std::sqrt(tw_ratio)) * std::exp(-a * a) +
          ((2.0 - sigma_n) * (a * a + 0.5) + 0.5 * sigma_n * std::sqrt(pi) * std::sqrt(tw_ratio) * a) *
              (1.0 + std::erf(a))) /
         (s * s);
}
double schaaf_chambre_c_tau(double s, double sin_theta) {
  const double a = s * sin_theta;
  const double cos_theta = std::sqrt(1.0 - sin_theta * sin_theta);
  return cos_theta / (s * std::sqrt(pi)) * (std::exp(-a * a) + std::sqrt(pi) * a * (1.0 + std::erf(a)));
}

/// Slow oracle: the §2.2 Cp and C_tau integrated over the whole sphere in latitude strips (Simpson, 4000
/// intervals). Drag per unit q pi R^2 = 2 int (Cp sin(theta) + C_tau cos(theta)) cos(theta) d theta over
/// theta in [-pi/2, pi/2].
double sphere_cd_by_quadrature(double s, double tw_ratio) {
  const auto integrand = [&](double theta) {
    const double sin_theta = std::sin(theta);
    return 2.0 *
           (schaaf_chambre_cp(s, sin_theta, tw_ratio) * sin_theta +
            schaaf_chambre_c_tau(s, sin_theta) * std::cos(theta)) *
           std::cos(theta);
  };
  const int n = 4000;
  const double h = pi / n;
  double sum = integrand(-pi / 2.0) + integrand(pi / 2.0);
  for (int k = 1; k < n; ++k) sum += (k % 2 == 1 ? 4.0 : 2.0) * integrand(-pi / 2.0 + k * h);
  return sum * h / 3.0;
}

TEST(SchaafChambre, SphereDragTable) {
  // physics.md §2.3: diffuse, fully accommodated free-molecular sphere Cd (reference pi R^2), 4 digits;
  // the table integrates the whole sphere, lee side included. (1) The quadrature oracle reproduces the
  // table to its rounding. (2) The panel sum on an icosphere with 6 subdivisions (81 920 facets), every
  // panel exposed, meets the table within 0.2 % (issue 2 §9) at every s: measured relative errors are
  // -5.7e-5 to -8.7e-5 (the projected area of the mesh is 8e-5 below pi R^2; the table rounds to 2.5e-5).
  const double radius = 1.0;
  const PanelSet panels = compute_panels(make_sphere(radius, 6));
  struct Row {
    double s, cd_tw1, cd_tw5;
  };
  const std::vector<Row> table{{5.0, 2.3155, 2.6076},
                               {10.0, 2.1381, 2.2842},
                               {20.0, 2.0641, 2.1371},
                               {25.7, 2.0490, 2.1058},
                               {30.0, 2.0416, 2.0903}};
  double worst = 0.0;
  std::string errors;
  for (const Row& row : table) {
    for (const double tw_ratio : {1.0, 5.0}) {
      const double expected = tw_ratio == 1.0 ? row.cd_tw1 : row.cd_tw5;
      EXPECT_NEAR(sphere_cd_by_quadrature(row.s, tw_ratio), expected, 5e-5) << row.s << " " << tw_ratio;

      const GasState gas = gas_with_speed_ratio(row.s);
      AeroInput in = input_at_knudsen(gas, 7500.0, 1e3);
      in.wall_temperature_K = tw_ratio * gas.temperature_K;
      AeroResult r;
      evaluate_aerothermo(panels, {}, in, AeroSettings{}, r);
      ASSERT_EQ(r.regime, FlowRegime::free_molecular);
      const double cd = drag_along(r, in.v_air_B_m_s) / (r.dynamic_pressure_Pa * pi * radius * radius);
      EXPECT_NEAR(cd, expected, 2e-3 * expected) << "s " << row.s << " Tw/T " << tw_ratio;
      worst = std::max(worst, std::abs(cd / expected - 1.0));
      errors += " " + std::to_string(cd / expected - 1.0);
      EXPECT_NEAR(r.force_B_N.head<2>().norm(), 0.0, 1e-9 * r.force_B_N.norm());  // no side force
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
  RecordProperty("relative_errors", errors);
}

TEST(SchaafChambre, LeeSideOfAPlate) {
  // physics.md §2.2: a leeward panel (a = s sin(theta) < 0) carries the Schaaf-Chambre pressure and shear
  // with its negative a in free-molecular flow (s = 2 so that the lee terms are sizeable). The hand
  // evaluation of the §2.2 formula at s = 2, sin(theta) = -0.3, Tw/T = 1 gives Cp = 0.0606762 and
  // C_tau = 0.0743764 (evaluated offline with /usr/bin/python3, math.erf).
  const double s = 2.0;
  const GasState gas = gas_with_speed_ratio(s);
  AeroInput in = input_at_knudsen(gas, 7500.0, 1e3);
  in.wall_temperature_K = gas.temperature_K;
  const double sin_theta = -0.3;
  // Air along -z: sin(theta) = n_z.
  const Vec3 normal(std::sqrt(1.0 - sin_theta * sin_theta), 0.0, sin_theta);
  AeroResult r;
  PanelField field;
  evaluate_aerothermo(single_panel(normal), {}, in, AeroSettings{}, r, &field);
  const double q = r.dynamic_pressure_Pa;
  EXPECT_NEAR(field.pressure_Pa[0] / q, schaaf_chambre_cp(s, sin_theta, 1.0), 1e-12);
  EXPECT_NEAR(field.pressure_Pa[0] / q, 0.0606762, 5e-8);
  EXPECT_NEAR(field.shear_Pa[0] / q, schaaf_chambre_c_tau(s, sin_theta), 1e-12);
  EXPECT_NEAR(field.shear_Pa[0] / q, 0.0743764, 5e-8);
  // F = (-p n + tau t_hat) A, t_hat the tangential projection of V_hat (physics.md §2.2).
  const Vec3 v_hat(0.0, 0.0, -1.0);
  const Vec3 t_hat = (v_hat - v_hat.dot(normal) * normal).normalized();
  const Vec3 expected_force = -field.pressure_Pa[0] * normal + field.shear_Pa[0] * t_hat;
  EXPECT_NEAR((r.force_B_N - expected_force).norm(), 0.0, 1e-12 * q);
  // Free-molecular heat flux with the same negative inclination (physics.md §3.1).
  EXPECT_NEAR(field.heat_flux_W_m2[0],
              free_molecular_heat_flux(gas, 7500.0, sin_theta, gas.temperature_K, 1.0),
              1e-12 * std::abs(field.heat_flux_W_m2[0]));
  EXPECT_EQ(r.wetted_area_m2, 0.0);  // wetted and shadowed areas count windward panels only

  // A two-sided plate normal to the flow: the back face (a = -s) pushes upstream by Cp(-s) q A.
  PanelSet two_sided = single_panel(Vec3(0.0, 0.0, 1.0));
  two_sided.centroid_m.push_back(Vec3::Zero());
  two_sided.normal.push_back(Vec3(0.0, 0.0, -1.0));
  two_sided.area_m2.push_back(1.0);
  evaluate_aerothermo(two_sided, {}, in, AeroSettings{}, r);
  EXPECT_NEAR(-r.force_B_N.z() / q, schaaf_chambre_cp(s, 1.0, 1.0) - schaaf_chambre_cp(s, -1.0, 1.0), 1e-12);
  // A shadow flag on the back face removes its load.
  const std::vector<std::uint8_t> back_blocked{0, 1};
  evaluate_aerothermo(two_sided, back_blocked, in, AeroSettings{}, r);
  EXPECT_NEAR(-r.force_B_N.z() / q, schaaf_chambre_cp(s, 1.0, 1.0), 1e-12);

  // Continuum: the lee side stays at zero (Modified Newtonian, physics.md §2.1).
  evaluate_aerothermo(single_panel(normal), {}, input_at_knudsen(gas, 7500.0, 1e-4), AeroSettings{}, r);
  EXPECT_EQ(r.force_B_N, Vec3::Zero());
  EXPECT_EQ(r.heat_rate_W, 0.0);
}

TEST(SchaafChambre, LeeSideTermsStayAccurateDeepInTheWake) {
  // For a << 0, 1 + erf(a) and e^-a^2 + sqrt(pi) a (1 + erf a) cancel; with erfc the panel values keep
  // their asymptotic form: C_tau / cos(theta) -> e^-a^2 / (2 a^2 s sqrt(pi)) (1 - 3/(2 a^2) + ...), from
  // the erfc expansion erfc(x) = e^-x^2 / (x sqrt(pi)) (1 - 1/(2x^2) + 3/(4x^4) - ...). At a = -20
  // the first two terms hold to 2.4e-5 relative (the next one is 15/(4 a^4)).
  const double s = 20.0;
  const GasState gas = gas_with_speed_ratio(s);
  const AeroInput in = input_at_knudsen(gas, 7500.0, 1e3);
  const double sin_theta = -1.0 + 1e-9;  // cos(theta) > 0 so that shear exists
  AeroResult r;
  PanelField field;
  evaluate_aerothermo(single_panel(Vec3(std::sqrt(1.0 - sin_theta * sin_theta), 0.0, sin_theta)), {}, in,
                      AeroSettings{}, r, &field);
  const double a = s * sin_theta;
  const double cos_theta = std::sqrt(1.0 - sin_theta * sin_theta);
  const double asymptotic =
      cos_theta * std::exp(-a * a) / (2.0 * a * a * s * std::sqrt(pi)) * (1.0 - 3.0 / (2.0 * a * a));
  EXPECT_GT(field.shear_Pa[0], 0.0);
  EXPECT_NEAR(field.shear_Pa[0] / r.dynamic_pressure_Pa, asymptotic, 1e-4 * asymptotic);
}

TEST(SchaafChambre, FlatPlateNormal) {
  // physics.md §2.3: plate normal to the flow, s = 25.7, Tw/T = 1. Diffuse (sigma_n = 1): Cp = 2 + 1/s^2 +
  // sqrt(pi) sqrt(Tw/T)/s = 2.0705. Specular (sigma_n = 0): Cp = 4 + 2/s^2 (4.003).
  const double s = 25.7;
  const GasState gas = gas_with_speed_ratio(s);
  AeroInput in = input_at_knudsen(gas, 7500.0, 1e3);
  in.wall_temperature_K = gas.temperature_K;
  const PanelSet plate = single_panel(Vec3(0.0, 0.0, 1.0));
  AeroSettings diffuse;
  AeroResult r;
  evaluate_aerothermo(plate, {}, in, diffuse, r);
  EXPECT_NEAR(r.max_panel_pressure_Pa / r.dynamic_pressure_Pa, 2.0705, 5e-5);
  EXPECT_NEAR(r.max_panel_pressure_Pa / r.dynamic_pressure_Pa, 2.0 + 1.0 / (s * s) + std::sqrt(pi) / s,
              1e-12);
  EXPECT_NEAR(r.max_panel_shear_Pa, 0.0, 1e-12 * r.dynamic_pressure_Pa);  // cos(theta) = 0
  AeroSettings specular;
  specular.accommodation_normal = 0.0;
  evaluate_aerothermo(plate, {}, in, specular, r);
  EXPECT_NEAR(r.max_panel_pressure_Pa / r.dynamic_pressure_Pa, 4.0 + 2.0 / (s * s), 1e-12);
  EXPECT_NEAR(r.max_panel_pressure_Pa / r.dynamic_pressure_Pa, 4.003, 5e-4);
}

TEST(SchaafChambre, ShearOnInclinedPlate) {
  // physics.md §2.2: C_tau = sigma_t cos(theta) / (s sqrt(pi)) {e^-a^2 + sqrt(pi) a (1 + erf a)}, acting
  // along the tangential projection of V_hat.
  const double s = 10.0;
  const GasState gas = gas_with_speed_ratio(s);
  const AeroInput in = input_at_knudsen(gas, 7500.0, 1e3);
  const double theta = 0.4;
  const Vec3 normal(std::cos(theta), 0.0, std::sin(theta));
  AeroResult r;
  evaluate_aerothermo(single_panel(normal), {}, in, AeroSettings{}, r);
  const double a = s * std::sin(theta);
  const double c_tau =
      std::cos(theta) / (s * std::sqrt(pi)) * (std::exp(-a * a) + std::sqrt(pi) * a * (1.0 + std::erf(a)));
  EXPECT_NEAR(r.max_panel_shear_Pa / r.dynamic_pressure_Pa, c_tau, 1e-12);
  const Vec3 v_hat(0.0, 0.0, -1.0);
  const Vec3 t_hat = (v_hat - v_hat.dot(normal) * normal).normalized();
  EXPECT_NEAR(r.force_B_N.dot(t_hat) / r.dynamic_pressure_Pa, c_tau, 1e-12);
  EXPECT_NEAR(-r.force_B_N.dot(normal), r.max_panel_pressure_Pa, 1e-12 * r.max_panel_pressure_Pa);
}

// ---- Regimes, heat distribution, consistency ------------------------------------------------------------

TEST(Bridging, PressureAndShearFollowTheDocumentedBlend) {
  // physics.md §2.4: p = p_cont + (p_fm - p_cont) B, tau = tau_fm B; same gas and speed, Kn set by L_ref.
  const GasState gas = ussa70km();
  const PanelSet plate = single_panel(Vec3(0.3, 0.0, 0.8));
  const AeroSettings settings;
  AeroResult cont, fm, mid;
  evaluate_aerothermo(plate, {}, input_at_knudsen(gas, 7500.0, 1e-4), settings, cont);
  evaluate_aerothermo(plate, {}, input_at_knudsen(gas, 7500.0, 1e3), settings, fm);
  evaluate_aerothermo(plate, {}, input_at_knudsen(gas, 7500.0, 1.0), settings, mid);
  EXPECT_EQ(cont.regime, FlowRegime::continuum);
  EXPECT_EQ(fm.regime, FlowRegime::free_molecular);
  EXPECT_EQ(mid.regime, FlowRegime::transitional);
  const double b = bridging_factor(mid.knudsen, 1e-3, 100.0);
  const double p_c = cont.max_panel_pressure_Pa;
  const double p_f = fm.max_panel_pressure_Pa;
  EXPECT_NEAR(mid.max_panel_pressure_Pa, p_c + (p_f - p_c) * b, 1e-12 * p_f);
  EXPECT_NEAR(mid.max_panel_shear_Pa, fm.max_panel_shear_Pa * b, 1e-12 * p_f);
  const Vec3 expected_force = cont.force_B_N + (fm.force_B_N - cont.force_B_N) * b;
  EXPECT_NEAR((mid.force_B_N - expected_force).norm(), 0.0, 1e-12 * fm.force_B_N.norm());
}

TEST(Bridging, LeewardPanelsGetTheBridgedFreeMolecularPart) {
  // Header rule: a leeward panel has no continuum part, so p = B p_fm, tau = B tau_fm, q = B_q q_fm
  // (physics.md §2.4, §3.3), and nothing at all in continuum.
  const GasState gas = ussa70km();
  const PanelSet lee = single_panel(Vec3(0.6, 0.0, -0.2));
  const AeroSettings settings;
  AeroResult cont, fm, mid;
  PanelField fm_field, mid_field;
  evaluate_aerothermo(lee, {}, input_at_knudsen(gas, 7500.0, 1e-4), settings, cont);
  evaluate_aerothermo(lee, {}, input_at_knudsen(gas, 7500.0, 1e3), settings, fm, &fm_field);
  evaluate_aerothermo(lee, {}, input_at_knudsen(gas, 7500.0, 1.0), settings, mid, &mid_field);
  EXPECT_EQ(cont.force_B_N, Vec3::Zero());
  EXPECT_EQ(cont.heat_rate_W, 0.0);
  const double b = bridging_factor(1.0, 1e-3, 100.0);
  EXPECT_GT(fm_field.pressure_Pa[0], 0.0);
  EXPECT_NEAR(mid_field.pressure_Pa[0], b * fm_field.pressure_Pa[0], 1e-12 * fm_field.pressure_Pa[0]);
  EXPECT_NEAR(mid_field.shear_Pa[0], b * fm_field.shear_Pa[0], 1e-12 * fm_field.shear_Pa[0]);
  EXPECT_NEAR((mid.force_B_N - b * fm.force_B_N).norm(), 0.0, 1e-12 * fm.force_B_N.norm());
  const double q_fm = free_molecular_heat_flux(gas, 7500.0, -0.2 / std::sqrt(0.4), 300.0, 1.0);
  EXPECT_NEAR(mid_field.heat_flux_W_m2[0], heat_flux_bridge(1.0, 1.0) * q_fm, 1e-12 * std::abs(q_fm));
  // Between knudsen_continuum and knudsen_continuum_heat only the pressure has a free-molecular part.
  PanelField low_field;
  AeroResult low;
  evaluate_aerothermo(lee, {}, input_at_knudsen(gas, 7500.0, 1e-2), settings, low, &low_field);
  EXPECT_GT(low_field.pressure_Pa[0], 0.0);
  EXPECT_EQ(low_field.heat_flux_W_m2[0], 0.0);
}

TEST(Bridging, LeewardPanelsLoadedAboveEitherContinuumLimit) {
  AeroSettings settings;  // knudsen_continuum 1e-3, knudsen_continuum_heat 5e-2
  EXPECT_FALSE(leeward_panels_loaded(1e-3, settings));
  EXPECT_TRUE(leeward_panels_loaded(1.1e-3, settings));
  EXPECT_TRUE(leeward_panels_loaded(1e3, settings));
  settings.knudsen_continuum = 0.1;
  EXPECT_FALSE(leeward_panels_loaded(0.05, settings));
  EXPECT_TRUE(leeward_panels_loaded(0.06, settings));
}

TEST(Bridging, HeatFluxUsesEndPointStantonNumbers) {
  // The header's construction of physics.md §3.3: St = St_cont(rho Kn/Kn_c) + (St_fm - St_cont(...)) B_q,
  // St_fm density-independent; checked against an explicit evaluation with a hand-scaled gas.
  const GasState gas = ussa70km();
  const double kn = 1.0;
  const AeroInput in = input_at_knudsen(gas, 7500.0, kn);
  const AeroSettings settings;
  const double v = 7500.0;
  const double half_rho_v3 = 0.5 * gas.density_kg_m3 * v * v * v;
  const double scale = kn / settings.knudsen_continuum_heat;
  GasState denser = air(gas.temperature_K, gas.density_kg_m3 * scale);
  const double st_cont =
      stagnation_heat_flux_continuum(settings.heat_flux_model, denser, v, 1.0, 300.0, settings) /
      (0.5 * denser.density_kg_m3 * v * v * v);
  const double b_q = heat_flux_bridge(kn, 1.0);
  for (const double sin_theta : {1.0, 0.6, 0.2}) {
    const Vec3 normal(std::sqrt(1.0 - sin_theta * sin_theta), 0.0, sin_theta);
    AeroResult r;
    PanelField field;
    evaluate_aerothermo(single_panel(normal), {}, in, settings, r, &field);
    const double st_fm = free_molecular_heat_flux(gas, v, sin_theta, 300.0, 1.0) / half_rho_v3;
    const double st_cont_panel = st_cont * (0.1 + 0.9 * sin_theta);
    const double expected = (st_cont_panel + (st_fm - st_cont_panel) * b_q) * half_rho_v3;
    EXPECT_NEAR(field.heat_flux_W_m2[0], expected, 1e-10 * expected) << sin_theta;
    EXPECT_NEAR(r.heat_rate_W, expected, 1e-10 * expected);
    // The reported stagnation value is the panel facing the flow.
    if (sin_theta == 1.0) {
      EXPECT_NEAR(r.stagnation_heat_flux_W_m2, expected, 1e-12 * expected);
    }
  }
}

TEST(Bridging, LimitAltitudeEndPoints) {
  // physics.md §3.3 steps 1-3 (TITAN): the end points are the gas states where Kn(L_ref) equals
  // knudsen_continuum_heat and knudsen_free_molecular; St_cont there and St_fm there, at the current speed
  // and wall temperature; St = St_cont + (St_fm - St_cont) B_q, q = St rho V^3 / 2 at the actual altitude.
  // Case: USSA-76 at 90 km, V = 7.5 km/s, L_ref = 0.8 m (the sphere), R_N = 0.4 m, Tw = 300 K, the
  // issue's (TITAN main's) limits 1e-4 / 5e-3 / 100 (physics.md §2.4).
  const Atmosphere atmosphere = Atmosphere::ussa76();
  AeroSettings settings;
  settings.knudsen_continuum = 1e-4;
  settings.knudsen_continuum_heat = 5e-3;
  settings.heat_flux_bridge_ends = HeatFluxBridgeEnds::limit_altitude;
  const HeatBridgeEnds ends = heat_bridge_ends(atmosphere, 1.0, 0.8, settings);
  // Kn = 5e-3 and 100 on 0.8 m: mean free paths 4 mm and 80 m (to the 1 mm altitude bisection).
  EXPECT_NEAR(ends.continuum.mean_free_path_m / 0.004, 1.0, 1e-6);
  EXPECT_NEAR(ends.free_molecular.mean_free_path_m / 80.0, 1.0, 1e-6);
  EXPECT_EQ(ends.continuum.temperature_K, atmosphere.at(ends.continuum_altitude_m).temperature_K);
  EXPECT_LT(ends.continuum_altitude_m, 90e3);
  EXPECT_GT(ends.free_molecular_altitude_m, ends.continuum_altitude_m);

  const GasState gas = atmosphere.at(90e3);
  const double v = 7500.0;
  AeroInput in;
  in.gas = gas;
  in.v_air_B_m_s = Vec3(0.0, 0.0, -v);
  in.wall_temperature_K = 300.0;
  in.reference_length_m = 0.8;
  in.nose_radius_m = 0.4;
  in.heat_bridge_ends = &ends;
  const double kn = gas.mean_free_path_m / 0.8;
  ASSERT_GT(kn, settings.knudsen_continuum_heat);
  const double b_q = heat_flux_bridge(kn, 0.4);
  const double half_rho_v3 = 0.5 * gas.density_kg_m3 * v * v * v;
  const GasState& c = ends.continuum;
  const GasState& f = ends.free_molecular;
  const double st_cont =
      stagnation_heat_flux_continuum(settings.heat_flux_model, c, v, 0.4, 300.0, settings) /
      (0.5 * c.density_kg_m3 * v * v * v);
  for (const double sin_theta : {1.0, 0.6}) {
    const Vec3 normal(std::sqrt(1.0 - sin_theta * sin_theta), 0.0, sin_theta);
    AeroResult r;
    PanelField field;
    evaluate_aerothermo(single_panel(normal), {}, in, settings, r, &field);
    const double st_fm =
        free_molecular_heat_flux(f, v, sin_theta, 300.0, 1.0) / (0.5 * f.density_kg_m3 * v * v * v);
    const double st_cont_panel = st_cont * (0.1 + 0.9 * sin_theta);
    const double expected = (st_cont_panel + (st_fm - st_cont_panel) * b_q) * half_rho_v3;
    EXPECT_NEAR(field.heat_flux_W_m2[0] / expected, 1.0, 1e-12) << sin_theta;
    if (sin_theta == 1.0) {
      EXPECT_NEAR(r.stagnation_heat_flux_W_m2 / expected, 1.0, 1e-12);
    }
  }
  // In the continuum heat-flux regime the end points are not used: the same as density scaling.
  AeroInput low = in;
  low.gas = atmosphere.at(60e3);
  AeroResult with_ends, scaled;
  evaluate_aerothermo(single_panel(Vec3::UnitZ()), {}, low, settings, with_ends);
  AeroSettings scaling = settings;
  scaling.heat_flux_bridge_ends = HeatFluxBridgeEnds::density_scaling;
  evaluate_aerothermo(single_panel(Vec3::UnitZ()), {}, low, scaling, scaled);
  EXPECT_EQ(with_ends.stagnation_heat_flux_W_m2, scaled.stagnation_heat_flux_W_m2);
}

TEST(HeatDistribution, LeesFactorInContinuum) {
  // physics.md §3.2: q = q_stag (K + (1 - K) sin theta), K = 0.1; the stagnation value is the model's.
  const GasState gas = ussa70km();
  const AeroInput in = input_at_knudsen(gas, 7500.0, 1e-3);
  AeroSettings settings;
  settings.heat_flux_model = HeatFluxModel::sutton_graves;
  const double q_stag =
      stagnation_heat_flux_continuum(HeatFluxModel::sutton_graves, gas, 7500.0, 1.0, 300.0, settings);
  for (const double sin_theta : {1.0, 0.5, 0.05}) {
    const Vec3 normal(std::sqrt(1.0 - sin_theta * sin_theta), 0.0, sin_theta);
    AeroResult r;
    evaluate_aerothermo(single_panel(normal), {}, in, settings, r);
    EXPECT_NEAR(r.max_panel_heat_flux_W_m2, q_stag * (0.1 + 0.9 * sin_theta), 1e-9 * q_stag);
    EXPECT_NEAR(r.stagnation_heat_flux_W_m2, q_stag, 1e-9 * q_stag);
  }
}

TEST(Shadowing, ShadowedPanelsGetNothing) {
  const PanelSet panels = compute_panels(make_sphere(1.0, 3));
  const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 0.3);
  std::vector<std::uint8_t> all(panels.area_m2.size(), 1);
  AeroResult r;
  PanelField field;
  evaluate_aerothermo(panels, all, in, AeroSettings{}, r, &field);
  EXPECT_EQ(r.force_B_N, Vec3::Zero());
  EXPECT_EQ(r.heat_rate_W, 0.0);
  EXPECT_EQ(r.wetted_area_m2, 0.0);
  EXPECT_NEAR(r.shadowed_area_m2, 2.0 * pi, 0.05 * 2.0 * pi);  // the windward half of the sphere
  for (const double q : field.heat_flux_W_m2) EXPECT_EQ(q, 0.0);
}

// ---- Coefficients
// ------------------------------------------------------------------------------------------

TEST(ForceCoefficients, NewtonianSphere) {
  // physics.md §2.3: Newtonian sphere C_D = Cp_max / 2 = 0.9197 (reference pi R^2, Cp_max = 1.83937 at
  // M -> infinity). Cold gas (T = 10 K, M = 118) puts Cp_max within 1e-5 of the limit; on an icosphere
  // with 7 subdivisions (327 680 facets) the measured C_D is 0.919641, 4.8e-5 below Cp_max / 2 (the
  // inscribed facets' projected area deficit): tolerance 1e-4, with the table's rounding 5e-5.
  const double radius = 0.8;
  const PanelSet panels = compute_panels(make_sphere(radius, 7));
  AeroInput in = input_at_knudsen(air(10.0, 1e-3), 7500.0, 1e-6);
  in.v_air_B_m_s = Vec3(2.0, -3.0, -6.0).normalized() * 7500.0;
  AeroResult r;
  evaluate_aerothermo(panels, {}, in, AeroSettings{}, r);
  const Vec3 c = force_coefficients(r, pi * radius * radius);
  const DragLift split = split_drag_lift(c, in.v_air_B_m_s);
  EXPECT_NEAR(split.drag, 0.9197, 1e-4);
  RecordProperty("drag_coefficient", std::to_string(split.drag));
  // A sphere has no lift; the facets leave 3.6e-7 for this oblique flow (measured): tolerance 1e-5.
  EXPECT_NEAR(split.lift_B.norm(), 0.0, 1e-5);
  EXPECT_NEAR((split.drag * in.v_air_B_m_s.normalized() + split.lift_B - c).norm(), 0.0, 1e-15);
  EXPECT_EQ(force_coefficients(r, 0.0), Vec3::Zero());
  EXPECT_EQ(split_drag_lift(c, Vec3::Zero()).drag, 0.0);
}

TEST(ForceCoefficients, PlateAtIncidenceSplitsIntoDragAndLift) {
  // physics.md §2.3: Newtonian plate at incidence alpha: CD = Cp_max sin^3 alpha, CL = Cp_max sin^2 alpha
  // cos alpha (one-sided plate of unit area, reference area 1).
  const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 1e-5);
  const double cp_max = cp_max_rayleigh(7500.0 / in.gas.speed_of_sound_m_s, 1.4);
  const double alpha = 0.5;
  AeroResult r;
  evaluate_aerothermo(single_panel(Vec3(std::cos(alpha), 0.0, std::sin(alpha))), {}, in, AeroSettings{}, r);
  const DragLift split = split_drag_lift(force_coefficients(r, 1.0), in.v_air_B_m_s);
  const double sa = std::sin(alpha);
  EXPECT_NEAR(split.drag, cp_max * sa * sa * sa, 1e-12);
  EXPECT_NEAR(split.lift_B.norm(), cp_max * sa * sa * std::cos(alpha), 1e-12);
  EXPECT_NEAR(split.lift_B.dot(in.v_air_B_m_s), 0.0, 1e-9);
}

// ---- Moments ----------------------------------------------------------------------------------------------

TEST(Moments, SymmetricBodiesAboutTheirCentreHaveNone) {
  // Mirror symmetry in two planes containing the flow makes the moment (a pseudo-vector) vanish.
  // Icosphere (mirror planes x = 0, y = 0, z = 0) with the air along -z; a cube with the air along its
  // diagonal (three mirror planes contain it). All regimes, shear included.
  const PanelSet sphere = compute_panels(make_sphere(1.0, 4));
  const PanelSet cube = compute_panels(make_box(Vec3(1.0, 1.0, 1.0)));
  for (const double kn : {1e-4, 1.0, 1e3}) {
    AeroInput in = input_at_knudsen(ussa70km(), 7500.0, kn);
    AeroResult r;
    evaluate_aerothermo(sphere, {}, in, AeroSettings{}, r);
    EXPECT_LT(r.moment_B_Nm.norm(), 1e-12 * r.force_B_N.norm()) << kn;
    in.v_air_B_m_s = -7500.0 * Vec3(1.0, 1.0, 1.0).normalized();
    evaluate_aerothermo(cube, {}, in, AeroSettings{}, r);
    EXPECT_LT(r.moment_B_Nm.norm(), 1e-12 * r.force_B_N.norm()) << kn;
  }
}

TEST(Moments, OffCentreSphereGetsRCrossF) {
  // Sphere centred at c, moments about the origin: M = c x F (the sphere's own moment vanishes by the
  // symmetry above); and for any body M_about_P = M_about_O - P x F (transfer of a force system).
  PanelSet sphere = compute_panels(make_sphere(1.0, 4));
  const Vec3 c(0.3, -2.0, 1.5);
  for (Vec3& x : sphere.centroid_m) x += c;
  AeroInput in = input_at_knudsen(ussa70km(), 7500.0, 1.0);
  AeroResult r;
  evaluate_aerothermo(sphere, {}, in, AeroSettings{}, r);
  EXPECT_NEAR((r.moment_B_Nm - c.cross(r.force_B_N)).norm(), 0.0, 1e-12 * c.norm() * r.force_B_N.norm());

  in.v_air_B_m_s = Vec3(1200.0, -300.0, -7000.0);
  AeroResult about_origin, about_p;
  evaluate_aerothermo(sphere, {}, in, AeroSettings{}, about_origin);
  const Vec3 p(-0.7, 0.2, 0.9);
  in.center_of_mass_B_m = p;
  evaluate_aerothermo(sphere, {}, in, AeroSettings{}, about_p);
  EXPECT_NEAR((about_p.moment_B_Nm - (about_origin.moment_B_Nm - p.cross(about_origin.force_B_N))).norm(),
              0.0, 1e-12 * 3.0 * about_origin.force_B_N.norm());
}

// ---- Rotational damping -----------------------------------------------------------------------------------

/// A flat plate in the z = 0 plane, normal +z, length `length_m` along x in `strips` strips of width
/// `span_m` along y, centred on the origin (one panel per strip at its centroid).
PanelSet strip_plate(double length_m, double span_m, int strips) {
  PanelSet p;
  const double dx = length_m / strips;
  for (int k = 0; k < strips; ++k) {
    p.centroid_m.push_back(Vec3(-0.5 * length_m + (k + 0.5) * dx, 0.0, 0.0));
    p.normal.push_back(Vec3(0.0, 0.0, 1.0));
    p.area_m2.push_back(dx * span_m);
  }
  return p;
}

TEST(RotationalDamping, NewtonianPlatePitchingMatchesStripTheory) {
  // Newtonian strip theory (physics.md §2.3, p = Cp_max rho (V_loc . n)^2 / 2 with the local air velocity
  // V_loc = V_air - omega x r): a plate broadside to the flow, pitching at q about its span axis through its
  // centre. At x the air meets it at V - q x, so M_y = -Cp_max rho V q sum(x_k^2 A_k): the damping moment.
  // The panels sit at the strip midpoints, so the sum is the midpoint rule of the integral w int x^2 dx over
  // [-L/2, L/2]: w L^3 (1 - 1/N^2) / 12 exactly (the sum of squares of the midpoints).
  const double length = 4.0, span = 1.5, speed = 7500.0, pitch_rate = 0.8;  // m, m, m/s, rad/s
  const int strips = 64;
  const PanelSet plate = strip_plate(length, span, strips);
  AeroInput in = input_at_knudsen(ussa70km(), speed, 1e-5);
  in.reference_length_m = length;
  in.gas.mean_free_path_m = 1e-5 * length;  // continuum: Kn = 1e-5
  in.omega_air_B_rad_s = Vec3(0.0, pitch_rate, 0.0);
  AeroSettings damped;
  damped.rotational_damping = true;
  AeroResult r;
  evaluate_aerothermo(plate, {}, in, damped, r);
  const double cp_max = cp_max_rayleigh(speed / in.gas.speed_of_sound_m_s, 1.4);
  const double rho = in.gas.density_kg_m3;
  const double n2 = static_cast<double>(strips) * strips;
  const double second_moment = span * length * length * length * (1.0 - 1.0 / n2) / 12.0;  // m^4
  const double expected_my = -cp_max * rho * speed * pitch_rate * second_moment;
  EXPECT_NEAR(r.moment_B_Nm.y(), expected_my, 1e-12 * std::abs(expected_my));
  EXPECT_NEAR(r.moment_B_Nm.x(), 0.0, 1e-12 * std::abs(expected_my));
  EXPECT_NEAR(r.moment_B_Nm.z(), 0.0, 1e-12 * std::abs(expected_my));
  // The normal force gains the q^2 x^2 term: F_z = -Cp_max rho/2 (V^2 L w + q^2 sum(x^2 A)).
  const double expected_fz =
      -cp_max * 0.5 * rho * (speed * speed * length * span + pitch_rate * pitch_rate * second_moment);
  EXPECT_NEAR(r.force_B_N.z(), expected_fz, 1e-12 * std::abs(expected_fz));
  // Dissipative: the moment's power M . omega is negative.
  EXPECT_LT(r.moment_B_Nm.dot(in.omega_air_B_rad_s), 0.0);

  // Off (the default, as the study's code): the plate feels no moment at all, whatever it turns at.
  AeroResult undamped;
  evaluate_aerothermo(plate, {}, in, AeroSettings{}, undamped);
  EXPECT_NEAR(undamped.moment_B_Nm.norm(), 0.0, 1e-12 * std::abs(expected_my));
}

TEST(RotationalDamping, OffOrStillIsBitIdenticalToTheFreestreamEvaluation) {
  // With the option off, or on with omega = 0, every panel sees the freestream: the same bits as an input
  // without a rate, in every regime (the arithmetic reduces to the freestream path's exactly).
  const PanelSet body = compute_panels(make_box(Vec3(1.0, 0.6, 0.3)));
  for (const double kn : {1e-4, 1e-2, 1.0, 1e3}) {
    AeroInput in = input_at_knudsen(ussa70km(), 7500.0, kn);
    in.v_air_B_m_s = Vec3(1200.0, -300.0, -7000.0);
    in.center_of_mass_B_m = Vec3(0.1, 0.05, -0.02);
    AeroResult reference;
    evaluate_aerothermo(body, {}, in, AeroSettings{}, reference);
    AeroSettings damped;
    damped.rotational_damping = true;
    AeroResult still;
    evaluate_aerothermo(body, {}, in, damped, still);
    in.omega_air_B_rad_s = Vec3(0.4, -1.0, 2.0);
    AeroResult off;
    evaluate_aerothermo(body, {}, in, AeroSettings{}, off);
    for (const AeroResult* r : {&still, &off}) {
      EXPECT_EQ(r->force_B_N, reference.force_B_N) << kn;
      EXPECT_EQ(r->moment_B_Nm, reference.moment_B_Nm) << kn;
      EXPECT_EQ(r->heat_rate_W, reference.heat_rate_W) << kn;
    }
  }
}

TEST(RotationalDamping, ShearDampsASphereSpinningAboutTheFlowAxis) {
  // A sphere spinning about its centre: omega x r is tangent to the surface, so in transitional and
  // free-molecular flow the shear along the surface's motion opposes the spin (M . omega < 0). The
  // icosphere's two-fold axis z is the flow and the spin axis, so the moment is along z.
  const PanelSet sphere = compute_panels(make_sphere(1.0, 4));
  AeroSettings damped;
  damped.rotational_damping = true;
  const Vec3 spin(0.0, 0.0, 3.0);  // rad/s, about the flow axis
  AeroInput in;
  AeroResult r;
  for (const double kn : {1.0, 1e3}) {
    in = input_at_knudsen(ussa70km(), 7500.0, kn);
    in.omega_air_B_rad_s = spin;
    evaluate_aerothermo(sphere, {}, in, damped, r);
    EXPECT_LT(r.moment_B_Nm.dot(spin), 0.0) << kn;
    EXPECT_LT(r.moment_B_Nm.head<2>().norm(), 1e-9 * std::abs(r.moment_B_Nm.z())) << kn;
  }
}

// ---- The four-lane kernel against the scalar reference
// -----------------------------------------------------

TEST(Kernel, MatchesTheScalarReference) {
  // evaluate_aerothermo's kernel (engine/lane_math.hpp's exp and erfc, per-lane partial sums, the moment
  // from per-panel c x n) against evaluate_aerothermo_reference, the panel-by-panel definition with the C
  // library's exp and erfc. Bound (aerothermo.hpp): 1e-13 of the sum of the panels' |loads|; the special
  // functions themselves are within 1e-15 (1 + a^2) (lane_math_test), the rest is summation order.
  // Bodies whose panel counts are and are not multiples of four; every regime; shadow flags none, random
  // or all; both heat-flux bridge end-point choices; an off-centre moment reference.
  const std::vector<PanelSet> bodies = {compute_panels(make_sphere(1.0, 3)),
                                        compute_panels(make_box(Vec3(1.0, 0.6, 0.3))),
                                        compute_panels(make_cylinder(0.5, 2.0, 37))};
  HeatBridgeEnds ends;
  ends.continuum = air(190.0, 3.0e-4);
  ends.free_molecular = air(250.0, 2.0e-9);
  std::mt19937_64 rng(25);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::bernoulli_distribution shadow_coin(0.3);
  int cases = 0;
  for (const PanelSet& panels : bodies) {
    const AeroPanels lanes = make_aero_panels(panels);
    for (const double kn : {1e-5, 2e-3, 3e-2, 1.0, 30.0, 1e3}) {
      for (int draw = 0; draw < 6; ++draw) {
        for (const HeatFluxBridgeEnds bridge_ends :
             {HeatFluxBridgeEnds::density_scaling, HeatFluxBridgeEnds::limit_altitude}) {
          AeroSettings settings;
          settings.heat_flux_bridge_ends = bridge_ends;
          AeroInput in = input_at_knudsen(air(200.0 + 100.0 * (unit(rng) + 1.0), 1e-5), 7000.0, kn);
          in.v_air_B_m_s =
              Vec3(unit(rng), unit(rng), unit(rng)).normalized() * (2000.0 + 2900.0 * (unit(rng) + 1.0));
          in.wall_temperature_K = 300.0 + 600.0 * (unit(rng) + 1.0);
          in.center_of_mass_B_m = 0.2 * Vec3(unit(rng), unit(rng), unit(rng));
          in.heat_bridge_ends = &ends;
          std::vector<std::uint8_t> flags;
          if (draw % 3 == 1) {
            for (std::size_t i = 0; i < panels.area_m2.size(); ++i) flags.push_back(shadow_coin(rng) ? 1 : 0);
          } else if (draw % 3 == 2 && kn > 1.0) {
            flags.assign(panels.area_m2.size(), 1);
          }
          AeroResult fast;
          AeroResult slow;
          PanelField fast_field;
          PanelField slow_field;
          evaluate_aerothermo(lanes, flags, in, settings, fast, &fast_field);
          evaluate_aerothermo_reference(lanes, flags, in, settings, slow, &slow_field);
          AeroResult without_field;
          evaluate_aerothermo(lanes, flags, in, settings, without_field);
          double load_scale_N = 0.0;
          double heat_scale_W = 0.0;
          double lever_m = in.center_of_mass_B_m.norm();
          double total_area_m2 = 0.0;
          for (std::size_t i = 0; i < panels.area_m2.size(); ++i) {
            load_scale_N +=
                (std::abs(slow_field.pressure_Pa[i]) + slow_field.shear_Pa[i]) * panels.area_m2[i];
            heat_scale_W += std::abs(slow_field.heat_flux_W_m2[i]) * panels.area_m2[i];
            lever_m = std::max(lever_m, panels.centroid_m[i].norm());
            total_area_m2 += panels.area_m2[i];
          }
          const std::string where = "kn " + std::to_string(kn) + " draw " + std::to_string(draw);
          constexpr double bound = 1e-13;
          EXPECT_LE((fast.force_B_N - slow.force_B_N).norm(), bound * load_scale_N) << where;
          EXPECT_LE((fast.moment_B_Nm - slow.moment_B_Nm).norm(), 2.0 * bound * load_scale_N * lever_m)
              << where;
          EXPECT_LE(std::abs(fast.heat_rate_W - slow.heat_rate_W), bound * heat_scale_W) << where;
          // The areas are the same terms summed in another order: the recursive-summation bound (n - 1) u
          // sum|x_i|, u = eps / 2 (Higham, Accuracy and Stability of Numerical Algorithms, ch. 4), for the
          // reference's running sum plus about n/4 u for the lanes'; 1.25 n eps covers both.
          const double order_bound = 1.25 * static_cast<double>(panels.area_m2.size()) *
                                     std::numeric_limits<double>::epsilon() * total_area_m2;
          EXPECT_LE(std::abs(fast.wetted_area_m2 - slow.wetted_area_m2), order_bound) << where;
          EXPECT_LE(std::abs(fast.shadowed_area_m2 - slow.shadowed_area_m2), order_bound) << where;
          EXPECT_LE(std::abs(fast.stagnation_heat_flux_W_m2 - slow.stagnation_heat_flux_W_m2),
                    bound * std::abs(slow.stagnation_heat_flux_W_m2))
              << where;
          EXPECT_LE(std::abs(fast.max_panel_pressure_Pa - slow.max_panel_pressure_Pa),
                    bound * slow.max_panel_pressure_Pa)
              << where;
          EXPECT_LE(std::abs(fast.max_panel_shear_Pa - slow.max_panel_shear_Pa),
                    bound * slow.max_panel_shear_Pa)
              << where;
          EXPECT_LE(std::abs(fast.max_panel_heat_flux_W_m2 - slow.max_panel_heat_flux_W_m2),
                    bound * std::abs(slow.max_panel_heat_flux_W_m2))
              << where;
          EXPECT_EQ(fast.regime, slow.regime);
          EXPECT_EQ(fast.knudsen, slow.knudsen);
          for (std::size_t i = 0; i < panels.area_m2.size(); ++i) {
            EXPECT_LE(std::abs(fast_field.pressure_Pa[i] - slow_field.pressure_Pa[i]),
                      bound * slow.max_panel_pressure_Pa)
                << where << " panel " << i;
            EXPECT_LE(std::abs(fast_field.shear_Pa[i] - slow_field.shear_Pa[i]),
                      bound * slow.max_panel_shear_Pa)
                << where << " panel " << i;
            EXPECT_LE(std::abs(fast_field.heat_flux_W_m2[i] - slow_field.heat_flux_W_m2[i]),
                      bound * std::max(std::abs(slow.max_panel_heat_flux_W_m2), heat_scale_W / total_area_m2))
                << where << " panel " << i;
          }
          // The field is output only: the sums are the same bits with or without it.
          EXPECT_EQ(without_field.force_B_N, fast.force_B_N) << where;
          EXPECT_EQ(without_field.moment_B_Nm, fast.moment_B_Nm) << where;
          EXPECT_EQ(without_field.heat_rate_W, fast.heat_rate_W) << where;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 3 * 6 * 6 * 2);
}

// ---- Contract ---------------------------------------------------------------------------------------------

TEST(Contract, NoAllocationWithoutFieldAndZeroForVacuum) {
  const AeroPanels panels = make_aero_panels(compute_panels(make_sphere(1.0, 3)));
  AeroResult r;
  for (const double kn : {1e-4, 1e-2, 1.0, 1e3}) {
    const AeroInput in = input_at_knudsen(ussa70km(), 7500.0, kn);
    const long before = allocation_count.load();
    evaluate_aerothermo(panels, {}, in, AeroSettings{}, r);
    EXPECT_EQ(allocation_count.load(), before) << kn;
  }
  AeroInput still = input_at_knudsen(ussa70km(), 7500.0, 1.0);
  still.v_air_B_m_s = Vec3::Zero();
  evaluate_aerothermo(panels, {}, still, AeroSettings{}, r);
  EXPECT_EQ(r.force_B_N, Vec3::Zero());
  EXPECT_EQ(r.heat_rate_W, 0.0);
  EXPECT_TRUE(std::isfinite(r.mach));
}

}  // namespace
}  // namespace breakup::engine
