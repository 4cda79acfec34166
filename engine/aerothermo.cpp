#include "engine/aerothermo.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>

#include "engine/lane_math.hpp"

// Lanes (32-byte vectors) pass by value only between always-inlined functions of this file.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace breakup::engine {

namespace {

constexpr double sqrt_pi = 1.7724538509055160273;  // sqrt(pi)
constexpr double dkr_constant_W_m2 = 1.1035e8;  // [W/m^2 m^0.5] Detra-Kemp-Riddell in SI (physics.md §3.1)
constexpr double dkr_sea_level_density_kg_m3 = 1.225;
constexpr double dkr_circular_speed_m_s = 7925.0;

// ---- Monotone piecewise-cubic Hermite interpolation (PCHIP) ---------------------------------------------

constexpr std::size_t max_knots = 12;

struct Pchip {
  std::size_t count = 0;
  std::array<double, max_knots> x{};
  std::array<double, max_knots> y{};
  std::array<double, max_knots> slope{};
};

double sign(double v) {
  return (v > 0.0) - (v < 0.0);
}

/// Shape-preserving end slope from the two end intervals (h0, d0 next to the end).
double pchip_end_slope(double h0, double h1, double d0, double d1) {
  const double s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
  if (sign(s) != sign(d0)) return 0.0;
  if (sign(d0) != sign(d1) && std::abs(s) > 3.0 * std::abs(d0)) return 3.0 * d0;
  return s;
}

/// Slopes of the Fritsch-Carlson monotone interpolant (Fritsch-Butland weighted harmonic means).
void pchip_fit(Pchip& p) {
  const std::size_t n = p.count;
  assert(n >= 3);
  std::array<double, max_knots> h{};
  std::array<double, max_knots> delta{};
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = p.x[k + 1] - p.x[k];
    delta[k] = (p.y[k + 1] - p.y[k]) / h[k];
  }
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (delta[k - 1] * delta[k] <= 0.0) {
      p.slope[k] = 0.0;
    } else {
      const double w1 = 2.0 * h[k] + h[k - 1];
      const double w2 = h[k] + 2.0 * h[k - 1];
      p.slope[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
    }
  }
  p.slope[0] = pchip_end_slope(h[0], h[1], delta[0], delta[1]);
  p.slope[n - 1] = pchip_end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
}

/// Value at x, clamped to the knot range.
double pchip_eval(const Pchip& p, double x) {
  const std::size_t n = p.count;
  if (x <= p.x[0]) return p.y[0];
  if (x >= p.x[n - 1]) return p.y[n - 1];
  std::size_t k = 0;
  while (x > p.x[k + 1]) ++k;
  const double h = p.x[k + 1] - p.x[k];
  const double t = (x - p.x[k]) / h;
  const double u = 1.0 - t;
  return (1.0 + 2.0 * t) * u * u * p.y[k] + t * u * u * h * p.slope[k] +
         t * t * (3.0 - 2.0 * t) * p.y[k + 1] - t * t * u * h * p.slope[k + 1];
}

// FOSTRAD DSMC calibrations of the heat-flux bridge (physics.md §3.3): (Kn, value) knots per nose radius.
struct BridgeTable {
  double radius_m;
  std::size_t count;
  std::array<std::array<double, 2>, max_knots> knots;
};

constexpr std::array<BridgeTable, 4> bridge_tables{{
    {0.0875,
     10,
     {{{0.001, 0.0},
       {0.0017, 0.028301},
       {0.0063, 0.185826},
       {0.0261, 0.436749},
       {0.0583, 0.594931},
       {0.2903, 0.811123},
       {0.93, 0.905561},
       {2.2, 0.937041},
       {9.3, 0.974679},
       {79.8, 0.974679}}}},
    {0.664,
     12,
     {{{0.00103, 0.0},
       {0.00357, 0.064249},
       {0.014, 0.234197},
       {0.0271, 0.370984},
       {0.0547, 0.527461},
       {0.109, 0.639378},
       {0.206, 0.713892},
       {0.404, 0.780311},
       {1.54, 0.876490},
       {5.03, 0.943005},
       {24.1, 0.980311},
       {100.0, 0.980311}}}},
    {3.0,
     12,
     {{{0.001, 0.0},
       {0.0033, 0.032985},
       {0.0073, 0.085730},
       {0.0161, 0.167257},
       {0.0456, 0.342486},
       {0.0788, 0.447153},
       {0.3857, 0.714092},
       {0.8532, 0.802795},
       {2.5, 0.890752},
       {7.0, 0.944434},
       {20.0, 0.973270},
       {100.0, 0.973270}}}},
    {5.3,
     12,
     {{{0.001, 0.0},
       {0.0033, 0.017846},
       {0.0073, 0.045890},
       {0.0161, 0.080790},
       {0.04562, 0.198265},
       {0.0788, 0.305769},
       {0.3857, 0.652585},
       {0.8532, 0.771307},
       {2.5, 0.876757},
       {7.0, 0.938378},
       {20.0, 0.969189},
       {100.0, 0.969189}}}},
}};

/// The four curves with the abscissa log10 Kn (`in_log`) or Kn.
std::array<Pchip, 4> make_bridge_curves(bool in_log) {
  std::array<Pchip, 4> c{};
  for (std::size_t i = 0; i < bridge_tables.size(); ++i) {
    c[i].count = bridge_tables[i].count;
    for (std::size_t k = 0; k < c[i].count; ++k) {
      const double knudsen = bridge_tables[i].knots[k][0];
      c[i].x[k] = in_log ? std::log10(knudsen) : knudsen;
      c[i].y[k] = bridge_tables[i].knots[k][1];
    }
    pchip_fit(c[i]);
  }
  return c;
}

const std::array<Pchip, 4>& bridge_curves(HeatFluxBridgeVariable variable) {
  static const std::array<Pchip, 4> log_curves = make_bridge_curves(true);
  static const std::array<Pchip, 4> linear_curves = make_bridge_curves(false);
  return variable == HeatFluxBridgeVariable::log_knudsen ? log_curves : linear_curves;
}

// ---- Stagnation-point state ------------------------------------------------------------------------------

struct Stagnation {
  double mach;
  double p02_Pa;  // Rayleigh pitot pressure
  double total_temperature_K;
};

Stagnation stagnation_state(const GasState& gas, double speed_m_s) {
  const double mach = speed_m_s / gas.speed_of_sound_m_s;
  const double q = 0.5 * gas.density_kg_m3 * speed_m_s * speed_m_s;
  return {mach, gas.pressure_Pa + cp_max_rayleigh(mach, gas.gamma) * q,
          gas.temperature_K * (1.0 + 0.5 * (gas.gamma - 1.0) * mach * mach)};
}

/// Free-molecular heat flux with e = exp(-a^2) and f = 1 + erf(a) = erfc(-a) already evaluated (erfc keeps
/// f accurate on the lee side, where 1 + erf(a) would cancel). T: double or Lanes.
template <typename T>
T fm_heat_flux(double flux_scale_W_m2, double energy_term, T a, T e, T f) {
  return flux_scale_W_m2 * (energy_term * (e + sqrt_pi * a * f) - 0.5 * e);
}

/// The panels' bridged free-molecular heat flux w_fm q_fm(gas, sin theta) rho / rho_gas, the gas being the
/// freestream (`own_speed_ratio` false: the panel's a, e, f are reused) or the free-molecular end point.
struct FmHeat {
  double flux_scale_W_m2 = 0.0;  // w_fm alpha p sqrt(R T / (2 pi)) rho / rho_gas
  double energy_term = 0.0;
  double speed_ratio = 0.0;  // s of the gas
  bool own_speed_ratio = false;

  FmHeat(const GasState& gas, double speed_m_s, double wall_temperature_K, double accommodation_thermal,
         double weight, double density_ratio, bool own)
      : own_speed_ratio(own) {
    const double rt = gas.gas_constant_J_kgK * gas.temperature_K;
    speed_ratio = speed_m_s / std::sqrt(2.0 * rt);
    const double g = gas.gamma;
    energy_term = speed_ratio * speed_ratio + g / (g - 1.0) -
                  (g + 1.0) / (2.0 * (g - 1.0)) * wall_temperature_K / gas.temperature_K;
    flux_scale_W_m2 =
        weight * accommodation_thermal * gas.pressure_Pa * std::sqrt(rt / (2.0 * std::numbers::pi));
    if (own) flux_scale_W_m2 *= density_ratio;
  }

  /// At inclination sin theta; a, e, f are the freestream panel's (a = s sin theta, exp(-a^2), erfc(-a)),
  /// with the C library's exp and erfc (the scalar reference).
  double panel(double sin_theta, double a, double e, double f) const {
    if (own_speed_ratio) {
      a = speed_ratio * sin_theta;
      e = std::exp(-a * a);
      f = std::erfc(-a);
    }
    return fm_heat_flux(flux_scale_W_m2, energy_term, a, e, f);
  }
  /// The same for four panels, with engine/lane_math.hpp's exp and erfc.
  [[gnu::always_inline]] Lanes panel(Lanes sin_theta, Lanes a, Lanes e, Lanes f) const {
    if (own_speed_ratio) {
      a = speed_ratio * sin_theta;
      e = exp_nonpositive(-a * a);
      f = erfc_negated(a, e);
    }
    return fm_heat_flux(flux_scale_W_m2, energy_term, a, e, f);
  }
};

}  // namespace

double cp_max_rayleigh(double mach, double gamma) {
  if (!(mach > 1.0)) return 1.0;
  if (std::isinf(mach)) {
    return std::pow((gamma + 1.0) * (gamma + 1.0) / (4.0 * gamma), gamma / (gamma - 1.0)) * 4.0 /
           (gamma + 1.0);
  }
  const double m2 = mach * mach;
  const double p02_over_p = std::pow(0.5 * (gamma + 1.0) * m2, gamma / (gamma - 1.0)) *
                            std::pow((gamma + 1.0) / (2.0 * gamma * m2 - (gamma - 1.0)), 1.0 / (gamma - 1.0));
  return (p02_over_p - 1.0) / (0.5 * gamma * m2);
}

double bridging_factor(double knudsen, double knudsen_continuum, double knudsen_free_molecular) {
  const double x = (std::log(knudsen) - std::log(knudsen_continuum)) /
                   (std::log(knudsen_free_molecular) - std::log(knudsen_continuum));
  const double e = 0.5 * (1.0 + std::erf(4.0 * x - 2.0));
  double c = x / e;
  if (c > 1.0) {
    c = 1.0 + 0.1508 * (c - 1.0);
  } else if (c < 1.0) {
    c = 1.0 + 1e-6 * (c - 1.0);
  }
  return e * c;
}

double stagnation_heat_flux_continuum(HeatFluxModel model, const GasState& gas, double speed_m_s,
                                      double nose_radius_m, double wall_temperature_K,
                                      const AeroSettings& settings) {
  const double rho = gas.density_kg_m3;
  const double v3 = speed_m_s * speed_m_s * speed_m_s;
  switch (model) {
    case HeatFluxModel::sutton_graves:
      return settings.sutton_graves_k * std::sqrt(rho / nose_radius_m) * v3;
    case HeatFluxModel::detra_kemp_riddell:
      return dkr_constant_W_m2 / std::sqrt(nose_radius_m) * std::sqrt(rho / dkr_sea_level_density_kg_m3) *
             std::pow(speed_m_s / dkr_circular_speed_m_s, 3.15);
    case HeatFluxModel::scarab: {
      const Stagnation st = stagnation_state(gas, speed_m_s);
      const double mu0 =
          gas.viscosity_Pa_s * std::pow(st.total_temperature_K / gas.temperature_K, gas.viscosity_index);
      const double reynolds0 = rho * speed_m_s * 2.0 * nose_radius_m / mu0;
      return 2.1 / std::sqrt(reynolds0) * 0.5 * rho * v3;
    }
    case HeatFluxModel::van_driest: {
      const Stagnation st = stagnation_state(gas, speed_m_s);
      const double t0 = st.total_temperature_K;
      const double t = gas.temperature_K;
      const double rho_s = st.p02_Pa / (gas.gas_constant_J_kgK * t0);
      const double s_K = gas.sutherland_temperature_K;
      const double mu_s = gas.viscosity_Pa_s * std::pow(t0 / t, 1.5) * (t + s_K) / (t0 + s_K);
      const double prandtl = gas.viscosity_Pa_s * gas.cp_J_kgK / gas.conductivity_W_mK;
      const double velocity_gradient_1_s =
          std::sqrt(2.0 * (st.p02_Pa - gas.pressure_Pa) / rho_s) / nose_radius_m;
      return 0.763 * std::pow(prandtl, -0.6) * std::sqrt(rho_s * mu_s) * std::sqrt(velocity_gradient_1_s) *
             gas.cp_J_kgK * (t0 - wall_temperature_K);
    }
  }
  return 0.0;
}

double free_molecular_heat_flux(const GasState& gas, double speed_m_s, double sin_theta,
                                double wall_temperature_K, double accommodation_thermal) {
  const double rt = gas.gas_constant_J_kgK * gas.temperature_K;
  const double s = speed_m_s / std::sqrt(2.0 * rt);
  const double g = gas.gamma;
  const double energy_term =
      s * s + g / (g - 1.0) - (g + 1.0) / (2.0 * (g - 1.0)) * wall_temperature_K / gas.temperature_K;
  const double a = s * sin_theta;
  const double scale = accommodation_thermal * gas.pressure_Pa * std::sqrt(rt / (2.0 * std::numbers::pi));
  return fm_heat_flux(scale, energy_term, a, std::exp(-a * a), std::erfc(-a));
}

bool leeward_panels_loaded(double knudsen, const AeroSettings& settings) {
  return knudsen > settings.knudsen_continuum || knudsen > settings.knudsen_continuum_heat;
}

Vec3 force_coefficients(const AeroResult& result, double reference_area_m2) {
  const double scale = result.dynamic_pressure_Pa * reference_area_m2;
  if (!(result.dynamic_pressure_Pa > 0.0) || !(reference_area_m2 > 0.0) || !std::isfinite(scale))
    return Vec3::Zero();
  return result.force_B_N / scale;
}

DragLift split_drag_lift(const Vec3& force_coefficient_B, const Vec3& v_air_B_m_s) {
  const double speed = v_air_B_m_s.norm();
  if (!(speed > 0.0) || !std::isfinite(speed)) return {};
  const Vec3 drag_direction = v_air_B_m_s / speed;
  const double drag = force_coefficient_B.dot(drag_direction);
  return {drag, force_coefficient_B - drag * drag_direction};
}

double heat_flux_bridge(double knudsen, double nose_radius_m, HeatFluxBridgeVariable variable) {
  const std::array<Pchip, 4>& curves = bridge_curves(variable);
  Pchip across_radius{};
  across_radius.count = curves.size();
  const double x = variable == HeatFluxBridgeVariable::log_knudsen ? std::log10(knudsen) : knudsen;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    across_radius.x[i] = bridge_tables[i].radius_m;
    across_radius.y[i] = std::clamp(pchip_eval(curves[i], x), 0.0, 1.0);
  }
  pchip_fit(across_radius);
  return std::clamp(pchip_eval(across_radius, nose_radius_m), 0.0, 1.0);
}

HeatBridgeEnds heat_bridge_ends(const Atmosphere& atmosphere, double density_factor,
                                double reference_length_m, const AeroSettings& settings) {
  HeatBridgeEnds ends;
  ends.continuum_altitude_m = atmosphere.altitude_of_mean_free_path(
      settings.knudsen_continuum_heat * reference_length_m, density_factor);
  ends.free_molecular_altitude_m = atmosphere.altitude_of_mean_free_path(
      settings.knudsen_free_molecular * reference_length_m, density_factor);
  ends.continuum = atmosphere.at(ends.continuum_altitude_m, density_factor);
  ends.free_molecular = atmosphere.at(ends.free_molecular_altitude_m, density_factor);
  return ends;
}

AeroPanels make_aero_panels(const PanelSet& panels) {
  AeroPanels out;
  out.count = panels.area_m2.size();
  const std::size_t padded = (out.count + lane_count - 1) / lane_count * lane_count;
  for (std::vector<double>* v :
       {&out.normal_x, &out.normal_y, &out.normal_z, &out.centroid_x, &out.centroid_y, &out.centroid_z,
        &out.arm_x, &out.arm_y, &out.arm_z, &out.area_m2})
    v->assign(padded, 0.0);
  for (std::size_t i = 0; i < out.count; ++i) {
    const Vec3& n = panels.normal[i];
    const Vec3& c = panels.centroid_m[i];
    const Vec3 arm = c.cross(n);
    out.normal_x[i] = n.x();
    out.normal_y[i] = n.y();
    out.normal_z[i] = n.z();
    out.centroid_x[i] = c.x();
    out.centroid_y[i] = c.y();
    out.centroid_z[i] = c.z();
    out.arm_x[i] = arm.x();
    out.arm_y[i] = arm.y();
    out.arm_z[i] = arm.z();
    out.area_m2[i] = panels.area_m2[i];
  }
  return out;
}

namespace {

/// What every panel of one evaluation shares: the flow, the bridges, the free-molecular constants.
struct PanelConstants {
  Vec3 v_hat = Vec3::Zero();  // direction the air moves relative to the body, body axes
  double q_inf = 0.0;         // [Pa]
  double b_p = 0.0;           // pressure bridge: 0 continuum, 1 free molecular
  bool need_cont_p = false;
  bool need_fm_p = false;
  bool need_fm_heat = false;
  bool load_leeward = false;
  double q_cont_stag = 0.0;  // [W/m^2] bridged continuum stagnation heat flux, times the Lees distribution
  double s = 0.0;            // speed ratio V / sqrt(2 R T)
  double inv_s2 = 0.0;
  double sigma_n = 0.0;
  double diffuse_term = 0.0;
  double specular_term = 0.0;
  double shear_scale = 0.0;  // [Pa] times cos(theta) and the momentum term
  double lees_k = 0.0;
  double newtonian_p = 0.0;  // [Pa] times sin^2(theta)
  FmHeat fm_heat;
};

/// The shared constants, and `out`'s freestream fields. False for a zero speed, density or temperature.
std::optional<PanelConstants> panel_constants(const AeroInput& in, const AeroSettings& settings,
                                              AeroResult& out) {
  const GasState& gas = in.gas;
  const double speed = in.v_air_B_m_s.norm();
  if (!(speed > 0.0) || !(gas.density_kg_m3 > 0.0) || !(gas.temperature_K > 0.0) || !std::isfinite(speed))
    return std::nullopt;

  const Vec3 v_hat = in.v_air_B_m_s / speed;
  const double q_inf = 0.5 * gas.density_kg_m3 * speed * speed;
  const double knudsen = gas.mean_free_path_m / in.reference_length_m;
  out.mach = speed / gas.speed_of_sound_m_s;
  out.knudsen = knudsen;
  out.dynamic_pressure_Pa = q_inf;

  const double kn_c = settings.knudsen_continuum;
  const double kn_fm = settings.knudsen_free_molecular;
  const double kn_c_heat = settings.knudsen_continuum_heat;
  double b_p = 0.0;
  if (knudsen >= kn_fm) {
    out.regime = FlowRegime::free_molecular;
    b_p = 1.0;
  } else if (knudsen > kn_c) {
    out.regime = FlowRegime::transitional;
    b_p = bridging_factor(knudsen, kn_c, kn_fm);
  }

  // Heat flux: q = w_cont * q_cont_stag * lees + w_fm * q_fm, lees = max(0, K + (1 - K) sin theta).
  double q_cont_stag = 0.0;
  double w_fm_heat = 0.0;
  // The gas of the free-molecular heat flux: the freestream, or the free-molecular end point.
  const GasState* fm_heat_gas = &gas;
  if (knudsen >= kn_fm) {
    w_fm_heat = 1.0;
  } else if (knudsen > kn_c_heat) {
    // St_cont at the continuum end point, times rho V^3 / 2 at the actual density.
    w_fm_heat = heat_flux_bridge(knudsen, in.nose_radius_m, settings.heat_flux_bridge_variable);
    if (settings.heat_flux_bridge_ends == HeatFluxBridgeEnds::limit_altitude) {
      assert(in.heat_bridge_ends != nullptr);
      const GasState& continuum_end = in.heat_bridge_ends->continuum;
      q_cont_stag = (1.0 - w_fm_heat) * gas.density_kg_m3 / continuum_end.density_kg_m3 *
                    stagnation_heat_flux_continuum(settings.heat_flux_model, continuum_end, speed,
                                                   in.nose_radius_m, in.wall_temperature_K, settings);
      fm_heat_gas = &in.heat_bridge_ends->free_molecular;
    } else {
      // The density where Kn = kn_c_heat at the current temperature.
      const double density_scale = knudsen / kn_c_heat;
      GasState continuum_end = gas;
      continuum_end.density_kg_m3 *= density_scale;
      continuum_end.pressure_Pa *= density_scale;
      continuum_end.number_density_m3 *= density_scale;
      continuum_end.mean_free_path_m /= density_scale;
      q_cont_stag = (1.0 - w_fm_heat) / density_scale *
                    stagnation_heat_flux_continuum(settings.heat_flux_model, continuum_end, speed,
                                                   in.nose_radius_m, in.wall_temperature_K, settings);
    }
  } else {
    q_cont_stag = stagnation_heat_flux_continuum(settings.heat_flux_model, gas, speed, in.nose_radius_m,
                                                 in.wall_temperature_K, settings);
  }

  // Free-molecular constants (physics.md §2.2, §3.1).
  const double rt = gas.gas_constant_J_kgK * gas.temperature_K;
  const double s = speed / std::sqrt(2.0 * rt);
  const double sigma_n = settings.accommodation_normal;
  const double sqrt_tw = std::sqrt(in.wall_temperature_K / gas.temperature_K);
  const double cp_max = cp_max_rayleigh(out.mach, gas.gamma);
  return PanelConstants{
      .v_hat = v_hat,
      .q_inf = q_inf,
      .b_p = b_p,
      .need_cont_p = b_p<1.0, .need_fm_p = b_p> 0.0,
      .need_fm_heat = w_fm_heat > 0.0,
      .load_leeward = leeward_panels_loaded(knudsen, settings),
      .q_cont_stag = q_cont_stag,
      .s = s,
      .inv_s2 = 1.0 / (s * s),
      .sigma_n = sigma_n,
      .diffuse_term = 0.5 * sigma_n * sqrt_tw,
      .specular_term = (2.0 - sigma_n) / sqrt_pi,
      .shear_scale = settings.accommodation_tangential / (s * sqrt_pi) * q_inf,
      .lees_k = settings.lees_floor,
      .newtonian_p = (1.0 - b_p) * cp_max * q_inf,
      .fm_heat = FmHeat(*fm_heat_gas, speed, in.wall_temperature_K, settings.accommodation_thermal, w_fm_heat,
                        gas.density_kg_m3 / fm_heat_gas->density_kg_m3, fm_heat_gas != &gas),
  };
}

/// The scalar panel loop (the definition; what runs with rotational damping), compiled once per flow: with
/// rotational damping each panel sees its local flow; without, the local-flow terms (a division, a second
/// exp and erfc) fold away and the freestream loop remains.
template <bool kRotating>
void reference_panel_loop(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                          const AeroInput& in, const PanelConstants& c, AeroResult& out, PanelField* field) {
  const Vec3& v_hat = c.v_hat;
  const double speed = in.v_air_B_m_s.norm();
  const double s = c.s;
  const double sigma_n = c.sigma_n;
  Vec3 force = Vec3::Zero();
  Vec3 moment = Vec3::Zero();
  double heat_rate = 0.0;
  double wetted_area = 0.0;
  double shadowed_area = 0.0;
  double max_p = 0.0;
  double max_tau = 0.0;
  double max_q = 0.0;
  for (std::size_t i = 0; i < panels.count; ++i) {
    const Vec3 normal(panels.normal_x[i], panels.normal_y[i], panels.normal_z[i]);
    const Vec3 centroid(panels.centroid_x[i], panels.centroid_y[i], panels.centroid_z[i]);
    const double sin_theta = -normal.dot(v_hat);
    const bool windward = sin_theta > 0.0;
    // The flow the panel's loads see: the freestream, or with rotational damping the air relative to the
    // moving panel, v_air - omega x r; speed_ratio = local speed / freestream speed. The heat flux, the
    // wetted area and the shadowing keep the freestream incidence.
    Vec3 v_hat_load = v_hat;
    double sin_load = sin_theta;
    double speed_ratio = 1.0;
    if constexpr (kRotating) {
      const Vec3 v_local = in.v_air_B_m_s - in.omega_air_B_rad_s.cross(centroid - in.center_of_mass_B_m);
      const double local_speed = v_local.norm();
      if (local_speed > 1e-9 * speed) {  // else the panel moves with the air: its loads are ~0 either way
        v_hat_load = v_local / local_speed;
        sin_load = -normal.dot(v_hat_load);
        speed_ratio = local_speed / speed;
      }
    }
    const bool windward_load = sin_load > 0.0;
    if (!windward && !windward_load && !c.load_leeward) continue;
    const double area = panels.area_m2[i];
    if (!(area > 0.0)) continue;
    if (!shadowed.empty() && shadowed[i] != 0) {
      if (windward) shadowed_area += area;
      continue;
    }
    double p = 0.0;
    double q = 0.0;
    double tau = 0.0;
    Vec3 panel_force = Vec3::Zero();
    const double load_scale = speed_ratio * speed_ratio;  // local dynamic pressure / q_inf
    if (windward) {
      wetted_area += area;
      q = c.q_cont_stag * std::max(0.0, c.lees_k + (1.0 - c.lees_k) * sin_theta);
    }
    if (windward_load && c.need_cont_p) p = c.newtonian_p * load_scale * sin_load * sin_load;
    if (c.need_fm_p || c.need_fm_heat) {
      const double a = s * sin_theta;
      const double e = std::exp(-a * a);
      const double f = std::erfc(-a);
      const double momentum_term = e + sqrt_pi * a * f;
      if (c.need_fm_p) {
        // The same terms at the local speed ratio s * speed_ratio and incidence (equal without rotation).
        double a_load = a, e_load = e, f_load = f, momentum_load = momentum_term;
        if constexpr (kRotating) {
          a_load = s * speed_ratio * sin_load;
          e_load = std::exp(-a_load * a_load);
          f_load = std::erfc(-a_load);
          momentum_load = e_load + sqrt_pi * a_load * f_load;
        }
        const double cp_fm =
            c.inv_s2 / load_scale *
            ((c.specular_term * a_load + c.diffuse_term) * e_load +
             ((2.0 - sigma_n) * (a_load * a_load + 0.5) + c.diffuse_term * sqrt_pi * a_load) * f_load);
        p += c.b_p * cp_fm * (c.q_inf * load_scale);
        // tau t_hat = tau_per_cos * (V_hat + sin(theta) n): V_hat's tangential part has length cos(theta);
        // the shear scales with q / s, so with the local speed ratio once.
        const double tau_per_cos = c.b_p * c.shear_scale * speed_ratio * momentum_load;
        tau = tau_per_cos * std::sqrt(std::max(0.0, 1.0 - sin_load * sin_load));
        panel_force = tau_per_cos * area * (v_hat_load + sin_load * normal);
      }
      if (c.need_fm_heat) q += c.fm_heat.panel(sin_theta, a, e, f);
    }
    panel_force -= p * area * normal;
    force += panel_force;
    moment += (centroid - in.center_of_mass_B_m).cross(panel_force);
    heat_rate += q * area;
    max_p = std::max(max_p, p);
    max_tau = std::max(max_tau, tau);
    max_q = std::max(max_q, q);
    if (field != nullptr) {
      field->pressure_Pa[i] = p;
      field->shear_Pa[i] = tau;
      field->heat_flux_W_m2[i] = q;
    }
  }
  out.force_B_N = force;
  out.moment_B_Nm = moment;
  out.heat_rate_W = heat_rate;
  out.wetted_area_m2 = wetted_area;
  out.shadowed_area_m2 = shadowed_area;
  out.max_panel_pressure_Pa = max_p;
  out.max_panel_shear_Pa = max_tau;
  out.max_panel_heat_flux_W_m2 = max_q;
}

/// The lane kernel's sums over the panels (reduced from per-lane partial sums in a fixed order).
struct KernelSums {
  double wetted_area_m2 = 0.0;
  double shadowed_area_m2 = 0.0;
  double heat_rate_W = 0.0;
  double max_p = 0.0;
  double max_tau = 0.0;
  double max_q = 0.0;
  double shear_N = 0.0;     // sum w_i: w_i = tau_i / cos(theta_i) A_i, the force along V_hat
  Vec3 shear_centroid_N_m;  // sum w_i c_i
  Vec3 normal_force_N;      // sum u_i n_i, u_i = w_i sin(theta_i) - p_i A_i
  Vec3 normal_moment_N_m;   // sum u_i (c_i x n_i)
};

[[gnu::always_inline]] inline Lanes load_lanes(const std::vector<double>& v, std::size_t i) {
  Lanes out;
  std::memcpy(&out, v.data() + i, sizeof(out));
  return out;
}

/// Panels i..i+3's shadow flags as a mask (flags past the span's end: 0). Most blocks have none set.
[[gnu::always_inline]] inline LaneMask load_flags(std::span<const std::uint8_t> flags, std::size_t i) {
  std::array<std::uint8_t, lane_count> bytes{};
  if (i + lane_count <= flags.size()) {
    std::memcpy(bytes.data(), flags.data() + i, lane_count);
  } else {
    for (std::size_t j = 0; i + j < flags.size(); ++j) bytes[j] = flags[i + j];
  }
  if (std::bit_cast<std::uint32_t>(bytes) == 0) return LaneMask{0, 0, 0, 0};
  return LaneMask{bytes[0], bytes[1], bytes[2], bytes[3]} != 0;
}

/// The panels, four at a time; kFmPressure / kFmHeat: whether the free-molecular pressure and shear / heat
/// flux enter. Each lane does the reference loop's arithmetic for the freestream (speed ratio 1, whose
/// products and quotients by 1 are exact), with masks in place of its `continue`s.
template <bool kFmPressure, bool kFmHeat, bool kField>
[[gnu::always_inline]] inline void lane_panel_loop(const AeroPanels& panels,
                                                   std::span<const std::uint8_t> shadowed,
                                                   const PanelConstants& c, PanelField* field,
                                                   KernelSums& out) {
  const Lanes zero = broadcast(0.0);
  const Lanes vx = broadcast(c.v_hat.x());
  const Lanes vy = broadcast(c.v_hat.y());
  const Lanes vz = broadcast(c.v_hat.z());
  const LaneMask load_leeward = c.load_leeward ? LaneMask{-1, -1, -1, -1} : LaneMask{0, 0, 0, 0};
  const double two_minus_sigma = 2.0 - c.sigma_n;
  const double diffuse_sqrt_pi = c.diffuse_term * sqrt_pi;
  const double shear_bridged = c.b_p * c.shear_scale;
  Lanes wetted = zero, shadowed_area = zero, heat = zero, max_p = zero, max_tau2 = zero, max_q = zero;
  Lanes shear = zero, wc_x = zero, wc_y = zero, wc_z = zero;
  Lanes un_x = zero, un_y = zero, un_z = zero, um_x = zero, um_y = zero, um_z = zero;
  const std::size_t n = panels.count;
  for (std::size_t i = 0; i < n; i += lane_count) {
    const Lanes nx = load_lanes(panels.normal_x, i);
    const Lanes ny = load_lanes(panels.normal_y, i);
    const Lanes nz = load_lanes(panels.normal_z, i);
    const Lanes area = load_lanes(panels.area_m2, i);
    const Lanes sin_theta = -((nx * vx + ny * vy) + nz * vz);
    const LaneMask windward = sin_theta > 0.0;
    const LaneMask considered = (windward | load_leeward) & (area > 0.0);
    // Four panels without a load (leeward in continuum flow, or padding): nothing to add. Neighbouring
    // panels face alike, so in continuum flow about half of the blocks end here.
    if (none(considered)) continue;
    const LaneMask flagged = shadowed.empty() ? LaneMask{0, 0, 0, 0} : load_flags(shadowed, i);
    shadowed_area += select(considered & flagged & windward, area, zero);
    const LaneMask live = considered & ~flagged;
    // Likewise four shadowed panels (a body inside another, or in its wake: shadows are coherent too).
    if (none(live)) continue;
    const LaneMask wet = live & windward;
    wetted += select(wet, area, zero);
    Lanes q = select(windward, c.q_cont_stag * lane_max(zero, c.lees_k + (1.0 - c.lees_k) * sin_theta), zero);
    Lanes p = select(windward, c.newtonian_p * sin_theta * sin_theta, zero);
    Lanes cos2 = zero;              // cos^2(theta)
    Lanes tau_per_cos_live = zero;  // tau / cos(theta)
    Lanes w = zero;                 // tau / cos(theta) A
    if constexpr (kFmPressure || kFmHeat) {
      const Lanes a = c.s * sin_theta;
      const Lanes e = exp_nonpositive(-a * a);
      const Lanes f = erfc_negated(a, e);
      if constexpr (kFmPressure) {
        const Lanes momentum = e + sqrt_pi * a * f;
        const Lanes cp_fm = c.inv_s2 * ((c.specular_term * a + c.diffuse_term) * e +
                                        (two_minus_sigma * (a * a + 0.5) + diffuse_sqrt_pi * a) * f);
        p += c.b_p * cp_fm * c.q_inf;
        const Lanes tau_per_cos = shear_bridged * momentum;
        cos2 = lane_max(zero, 1.0 - sin_theta * sin_theta);
        tau_per_cos_live = tau_per_cos;
        w = tau_per_cos * area;
      }
      if constexpr (kFmHeat) q += c.fm_heat.panel(sin_theta, a, e, f);
    }
    p = select(live, p, zero);
    tau_per_cos_live = select(live, tau_per_cos_live, zero);
    q = select(live, q, zero);
    w = select(live, w, zero);
    const Lanes u = kFmPressure ? w * sin_theta - p * area : -(p * area);
    if constexpr (kFmPressure) {
      shear += w;
      wc_x += w * load_lanes(panels.centroid_x, i);
      wc_y += w * load_lanes(panels.centroid_y, i);
      wc_z += w * load_lanes(panels.centroid_z, i);
      // The largest shear from its square: one square root per evaluation instead of one per panel.
      max_tau2 = lane_max(max_tau2, tau_per_cos_live * tau_per_cos_live * cos2);
    }
    un_x += u * nx;
    un_y += u * ny;
    un_z += u * nz;
    um_x += u * load_lanes(panels.arm_x, i);
    um_y += u * load_lanes(panels.arm_y, i);
    um_z += u * load_lanes(panels.arm_z, i);
    heat += q * area;
    max_p = lane_max(max_p, p);
    max_q = lane_max(max_q, q);
    if constexpr (kField) {
      for (std::size_t j = 0; j < lane_count && i + j < n; ++j) {
        field->pressure_Pa[i + j] = p[j];
        field->shear_Pa[i + j] = tau_per_cos_live[j] * std::sqrt(cos2[j]);
        field->heat_flux_W_m2[i + j] = q[j];
      }
    }
  }
  out.wetted_area_m2 = lane_sum(wetted);
  out.shadowed_area_m2 = lane_sum(shadowed_area);
  out.heat_rate_W = lane_sum(heat);
  out.max_p = lane_max(max_p);
  out.max_tau = std::sqrt(lane_max(max_tau2));
  out.max_q = lane_max(max_q);
  out.shear_N = lane_sum(shear);
  out.shear_centroid_N_m = Vec3(lane_sum(wc_x), lane_sum(wc_y), lane_sum(wc_z));
  out.normal_force_N = Vec3(lane_sum(un_x), lane_sum(un_y), lane_sum(un_z));
  out.normal_moment_N_m = Vec3(lane_sum(um_x), lane_sum(um_y), lane_sum(um_z));
}

// The kernel once per instruction set (GCC function multi-versioning: the loader picks AVX2 where the CPU
// has it). Both clones give the same bits (engine/lane_math.hpp).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define BREAKUP_KERNEL_CLONES __attribute__((target_clones("avx2", "default"), flatten))
#else
#define BREAKUP_KERNEL_CLONES __attribute__((flatten))
#endif

BREAKUP_KERNEL_CLONES void run_lane_kernel(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                                           const PanelConstants& c, PanelField* field, KernelSums& out) {
  // One loop per flow (which free-molecular terms enter) and per output (with or without the field).
  const auto loop = [&]<bool kFmPressure, bool kFmHeat>() {
    if (field != nullptr) {
      lane_panel_loop<kFmPressure, kFmHeat, true>(panels, shadowed, c, field, out);
    } else {
      lane_panel_loop<kFmPressure, kFmHeat, false>(panels, shadowed, c, nullptr, out);
    }
  };
  if (c.need_fm_p) {
    if (c.need_fm_heat) {
      loop.template operator()<true, true>();
    } else {
      loop.template operator()<true, false>();
    }
  } else if (c.need_fm_heat) {
    loop.template operator()<false, true>();
  } else {
    loop.template operator()<false, false>();
  }
}

void reset_outputs(std::size_t n, AeroResult& out, PanelField* field) {
  out = AeroResult{};
  if (field != nullptr) {
    field->pressure_Pa.assign(n, 0.0);
    field->shear_Pa.assign(n, 0.0);
    field->heat_flux_W_m2.assign(n, 0.0);
  }
}

}  // namespace

void evaluate_aerothermo(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                         const AeroInput& in, const AeroSettings& settings, AeroResult& out,
                         PanelField* field) {
  if (settings.rotational_damping && !in.omega_air_B_rad_s.isZero(0.0)) {
    evaluate_aerothermo_reference(panels, shadowed, in, settings, out, field);
    return;
  }
  assert(shadowed.empty() || shadowed.size() == panels.count);
  reset_outputs(panels.count, out, field);
  const std::optional<PanelConstants> constants = panel_constants(in, settings, out);
  if (!constants) return;
  const PanelConstants& c = *constants;
  // Stagnation heat flux: the panel formula at sin(theta) = 1, with the kernel's exp and erfc.
  if (c.need_fm_heat) {
    const double e = exp_nonpositive(-c.s * c.s);
    out.stagnation_heat_flux_W_m2 =
        c.q_cont_stag +
        c.fm_heat.panel(broadcast(1.0), broadcast(c.s), broadcast(e), broadcast(erfc_negated(c.s, e)))[0];
  } else {
    out.stagnation_heat_flux_W_m2 = c.q_cont_stag;
  }
  KernelSums sums;
  run_lane_kernel(panels, shadowed, c, field, sums);
  const Vec3 force = c.v_hat * sums.shear_N + sums.normal_force_N;
  out.force_B_N = force;
  out.moment_B_Nm =
      sums.shear_centroid_N_m.cross(c.v_hat) + sums.normal_moment_N_m - in.center_of_mass_B_m.cross(force);
  out.heat_rate_W = sums.heat_rate_W;
  out.wetted_area_m2 = sums.wetted_area_m2;
  out.shadowed_area_m2 = sums.shadowed_area_m2;
  out.max_panel_pressure_Pa = sums.max_p;
  out.max_panel_shear_Pa = sums.max_tau;
  out.max_panel_heat_flux_W_m2 = sums.max_q;
}

void evaluate_aerothermo(const PanelSet& panels, std::span<const std::uint8_t> shadowed, const AeroInput& in,
                         const AeroSettings& settings, AeroResult& out, PanelField* field) {
  evaluate_aerothermo(make_aero_panels(panels), shadowed, in, settings, out, field);
}

void evaluate_aerothermo_reference(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                                   const AeroInput& in, const AeroSettings& settings, AeroResult& out,
                                   PanelField* field) {
  assert(shadowed.empty() || shadowed.size() == panels.count);
  reset_outputs(panels.count, out, field);
  const std::optional<PanelConstants> constants = panel_constants(in, settings, out);
  if (!constants) return;
  const PanelConstants& c = *constants;
  out.stagnation_heat_flux_W_m2 =
      c.q_cont_stag +
      (c.need_fm_heat ? c.fm_heat.panel(1.0, c.s, std::exp(-c.s * c.s), std::erfc(-c.s)) : 0.0);
  if (settings.rotational_damping && !in.omega_air_B_rad_s.isZero(0.0)) {
    reference_panel_loop<true>(panels, shadowed, in, c, out, field);
  } else {
    reference_panel_loop<false>(panels, shadowed, in, c, out, field);
  }
}

}  // namespace breakup::engine
