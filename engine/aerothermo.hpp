#pragma once
// Per-panel aerothermodynamics (reference physics.md §2-3, §8): Modified Newtonian pressure with the
// Rayleigh pitot Cp_max, Schaaf-Chambre free-molecular pressure and shear, erf Knudsen bridging (TITAN's
// `bridging`), a stagnation heat flux spread as K + (1 - K) sin(theta), the free-molecular heat flux and
// TITAN's nose-radius heat-flux bridging.
//
// Conventions:
// - theta is the inclination of a panel to the flow: sin(theta) = n_out . (-V_hat), V_hat the direction
//   the air moves relative to the body. Windward panels have sin(theta) > 0, leeward ones sin(theta) <= 0.
// - Which panels are loaded: a panel flagged in `shadowed` gets nothing. Windward unflagged panels get the
//   Newtonian and the free-molecular parts, bridged. Leeward unflagged panels have no continuum part
//   (Modified Newtonian), so in continuum flow they get nothing (TITAN's rule), but whenever a free-molecular
//   part is blended in (leeward_panels_loaded) they get the Schaaf-Chambre pressure and shear and the
//   free-molecular heat flux with their negative a = s sin(theta), times the same bridge as windward panels:
//   p = B p_fm, tau = B tau_fm, q = B_q q_fm. This is the lee-side term that TITAN drops (physics.md §2.2),
//   about 1/(2 s^2) of the sphere Cd. The flags for leeward panels must then come from a visibility test
//   (ShadowScene with ShadowRays::all_panels); an empty span means every panel is exposed. The
//   free-molecular heat flux of a panel can be negative (net cooling) when the wall is much hotter than
//   the gas and the panel sees little of the flow.
// - Pressures are gauge (p_inf is not added). Force on panel i: F_i = (-p_i n_i + tau_i t_i) A_i, t_i the
//   unit tangential projection of V_hat; moments about `center_of_mass_B_m` (physics.md §2.5).
// - Pressure regime from Kn = mean free path / reference length: Kn <= knudsen_continuum continuum,
//   Kn >= knudsen_free_molecular free molecular, in between p = p_cont + (p_fm - p_cont) B and
//   tau = tau_fm B with B = bridging_factor (physics.md §2.4).
// - Heat flux regime: Kn <= knudsen_continuum_heat continuum, Kn >= knudsen_free_molecular free
//   molecular, in between TITAN's nose-radius bridging of Stanton numbers St = q / (rho V^3 / 2)
//   (physics.md §3.3): St = St_cont + (St_fm - St_cont) B_q(Kn, R_N). The end points (heat_flux_bridge_ends):
//   density_scaling evaluates St_cont with the density (and pressure) scaled by Kn / knudsen_continuum_heat
//   and St_fm with the density scaled by Kn / knudsen_free_molecular, at the current temperature and speed
//   (every mean free path model is proportional to 1/n; why: docs/physics-notes.md §2); limit_altitude
//   evaluates them with the gas states at the altitudes where Kn equals the two limits (TITAN;
//   AeroInput::heat_bridge_ends), at the current speed and wall temperature.
// - B_q(Kn, R): a monotone PCHIP per FOSTRAD calibration radius in log10 Kn or in Kn
//   (heat_flux_bridge_variable), Kn clamped to the knot range, clipped to [0, 1], then a PCHIP across the
//   four radii, R clamped to [0.0875, 5.3] m (the slopes and why log10 Kn: docs/physics-notes.md §2).
// - The stagnation heat flux reported is the same bridged expression at sin(theta) = 1, so it equals the
//   value of a panel facing the flow.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/atmosphere.hpp"
#include "engine/gas.hpp"
#include "engine/mesh.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

enum class FlowRegime { continuum, transitional, free_molecular };

/// The heat-flux bridge's end points for HeatFluxBridgeEnds::limit_altitude: the gas states at the
/// altitudes where Kn = mean free path / reference length equals the two limits (physics.md §3.3 step 1).
struct HeatBridgeEnds {
  double continuum_altitude_m = 0.0;       ///< [m] where Kn = knudsen_continuum_heat
  double free_molecular_altitude_m = 0.0;  ///< [m] where Kn = knudsen_free_molecular
  GasState continuum;                      ///< the gas there
  GasState free_molecular;                 ///< the gas there
};

/// The end points of a body of Knudsen length `reference_length_m` in `atmosphere` (with its gas model and
/// `density_factor`), by Atmosphere::altitude_of_mean_free_path. Allocates nothing; about 100 atmosphere
/// evaluations: computed once per body.
HeatBridgeEnds heat_bridge_ends(const Atmosphere& atmosphere, double density_factor,
                                double reference_length_m, const AeroSettings& settings);

struct AeroInput {
  GasState gas;                            ///< freestream state
  Vec3 v_air_B_m_s = Vec3::Zero();         ///< [m/s] air velocity relative to the body, body axes
  double wall_temperature_K = 300.0;       ///< [K] surface temperature (free-molecular and van Driest)
  double reference_length_m = 1.0;         ///< [m] Knudsen length: largest bounding-box extent of the body
  double nose_radius_m = 1.0;              ///< [m] stagnation heat-flux radius
  Vec3 center_of_mass_B_m = Vec3::Zero();  ///< [m] moment reference point, body axes
  Vec3 omega_air_B_rad_s = Vec3::Zero();   ///< [rad/s] body's rate relative to the air, body axes (used
                                           ///< with AeroSettings::rotational_damping)
  /// the end points when settings.heat_flux_bridge_ends is limit_altitude (required then), else unused
  const HeatBridgeEnds* heat_bridge_ends = nullptr;
};

struct AeroResult {
  Vec3 force_B_N = Vec3::Zero();              ///< [N] aerodynamic force, body axes
  Vec3 moment_B_Nm = Vec3::Zero();            ///< [N m] moment about the centre of mass, body axes
  double mach = 0.0;                          ///< [-] freestream Mach number
  double knudsen = 0.0;                       ///< [-] mean free path / reference length
  FlowRegime regime = FlowRegime::continuum;  ///< pressure regime (heat flux has its own continuum limit)
  double dynamic_pressure_Pa = 0.0;           ///< [Pa] rho V^2 / 2
  double stagnation_heat_flux_W_m2 = 0.0;     ///< [W/m^2] heat flux of a panel facing the flow
  double heat_rate_W = 0.0;                   ///< [W] sum of q_i A_i over wetted panels
  double max_panel_pressure_Pa = 0.0;         ///< [Pa] largest panel gauge pressure
  double max_panel_shear_Pa = 0.0;            ///< [Pa] largest panel shear stress
  double max_panel_heat_flux_W_m2 = 0.0;      ///< [W/m^2] largest panel heat flux
  double wetted_area_m2 = 0.0;                ///< [m^2] windward area that is visible to the flow
  double shadowed_area_m2 = 0.0;              ///< [m^2] windward area that is shadowed
};

/// Aerodynamic force coefficient split along the air velocity.
struct DragLift {
  double drag = 0.0;           ///< [-] C_D: component along the air velocity relative to the body
  Vec3 lift_B = Vec3::Zero();  ///< [-] C_L vector: the rest, perpendicular to the air velocity, body axes
};

/// Optional per-panel output (resized by evaluate_aerothermo to the panel count).
struct PanelField {
  std::vector<double> pressure_Pa;     ///< [Pa] gauge pressure
  std::vector<double> shear_Pa;        ///< [Pa] shear stress magnitude
  std::vector<double> heat_flux_W_m2;  ///< [W/m^2] convective heat flux
};

/// A body's panels as the load kernel reads them: one array per component (structure of arrays), padded
/// with zero-area panels to a multiple of lane_count (engine/lane_math.hpp). Built once per body.
struct AeroPanels {
  std::size_t count = 0;                                   ///< panels (the arrays hold count rounded up)
  std::vector<double> normal_x, normal_y, normal_z;        ///< [-] outward unit normal, the mesh's frame
  std::vector<double> centroid_x, centroid_y, centroid_z;  ///< [m] centroid, the mesh's frame
  std::vector<double> arm_x, arm_y, arm_z;  ///< [m] centroid x normal: a unit normal force's moment about the
                                            ///< frame's origin
  std::vector<double> area_m2;              ///< [m^2] area; 0 for the padding
};

AeroPanels make_aero_panels(const PanelSet& panels);

/// Loads and heat of one body. `shadowed[i] != 0`: panel i receives no load and no heat; an empty span
/// means nothing is shadowed (otherwise its size must equal the panel count). A zero speed, density or
/// temperature gives a zero result. Allocates nothing unless `field` is given.
///
/// Without rotational damping the panels go through a four-lane kernel (engine/lane_math.hpp's exp and
/// erfc; blocks of four panels with no load, leeward in continuum flow or shadowed, skipped; the forces
/// summed as F = V_hat sum w_i + sum u_i n_i and the moment as (sum w_i c_i) x V_hat + sum u_i (c_i x n_i)
/// - c_m x F, with w_i the shear's and u_i the normal load's share; partial sums per lane); with rotational
/// damping, and in evaluate_aerothermo_reference, panel by panel with the C library's exp and erfc. The two
/// agree within 1e-13 of the sum of the panels' |loads| (tests/engine/aerothermo_test.cpp,
/// Kernel.MatchesTheScalarReference; the special functions alone are within 1e-15 (1 + a^2)).
void evaluate_aerothermo(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                         const AeroInput& in, const AeroSettings& settings, AeroResult& out,
                         PanelField* field = nullptr);
/// The same for a PanelSet (builds its AeroPanels: allocates).
void evaluate_aerothermo(const PanelSet& panels, std::span<const std::uint8_t> shadowed, const AeroInput& in,
                         const AeroSettings& settings, AeroResult& out, PanelField* field = nullptr);
/// The scalar definition: panel by panel, std::exp and std::erfc, forces and moments summed in panel order.
void evaluate_aerothermo_reference(const AeroPanels& panels, std::span<const std::uint8_t> shadowed,
                                   const AeroInput& in, const AeroSettings& settings, AeroResult& out,
                                   PanelField* field = nullptr);

/// Whether evaluate_aerothermo loads unflagged leeward panels at this Knudsen number: true when a
/// free-molecular part enters the pressure (Kn > knudsen_continuum) or the heat flux
/// (Kn > knudsen_continuum_heat). Shadow rays for leeward panels are needed exactly then.
bool leeward_panels_loaded(double knudsen, const AeroSettings& settings);

/// [-] Force coefficient C_F = F / (q_inf A), body axes; zero when q_inf or A is not positive.
Vec3 force_coefficients(const AeroResult& result, double reference_area_m2);

/// Splits a force coefficient (body axes) into drag along `v_air_B_m_s` (the air velocity relative to the
/// body, any length > 0) and the perpendicular lift vector; all zero for a zero or non-finite velocity.
DragLift split_drag_lift(const Vec3& force_coefficient_B, const Vec3& v_air_B_m_s);

/// [-] Modified Newtonian stagnation pressure coefficient (p02 - p_inf) / q_inf with the Rayleigh pitot
/// p02 (physics.md §2.1); 1 for M <= 1 (TITAN); the M -> infinity limit for an infinite Mach number.
double cp_max_rayleigh(double mach, double gamma);

/// [-] TITAN's erf bridging function of physics.md §2.4, exactly; meaningful for Kn_c < Kn < Kn_fm.
double bridging_factor(double knudsen, double knudsen_continuum, double knudsen_free_molecular);

/// [W/m^2] Continuum stagnation-point heat flux of the chosen correlation (physics.md §3.1). van Driest
/// takes Pr = mu cp / k and cp from the freestream, rho_s = p02 / (R T0), mu_s from Sutherland's law
/// (the gas's sutherland_temperature_K) scaled from the freestream viscosity, T0 the perfect-gas total
/// temperature. SCARAB carries the viscosity to T0 with the gas's viscosity_index (0.75 for air).
double stagnation_heat_flux_continuum(HeatFluxModel model, const GasState& gas, double speed_m_s,
                                      double nose_radius_m, double wall_temperature_K,
                                      const AeroSettings& settings);

/// [W/m^2] Free-molecular heat flux on a panel of inclination sin(theta) (physics.md §3.1, last item):
/// alpha p sqrt(R T / (2 pi)) {[s^2 + g/(g-1) - (g+1)/(2(g-1)) Tw/T] [e^-a^2 + sqrt(pi) a (1 + erf a)]
/// - e^-a^2 / 2}, a = s sin(theta), s = V / sqrt(2 R T).
double free_molecular_heat_flux(const GasState& gas, double speed_m_s, double sin_theta,
                                double wall_temperature_K, double accommodation_thermal);

/// [-] Nose-radius heat-flux bridging B_q(Kn, R_N) of physics.md §3.3 (see the header comment).
double heat_flux_bridge(double knudsen, double nose_radius_m,
                        HeatFluxBridgeVariable variable = HeatFluxBridgeVariable::log_knudsen);

}  // namespace breakup::engine
