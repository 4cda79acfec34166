#pragma once
// Typed description of one case, as parsed from a case file by io/. Pure data: every field is SI
// and names its unit; angles are radians here even where the file says degrees.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/collision.hpp"
#include "engine/gas.hpp"
#include "engine/mesh.hpp"

namespace breakup::engine {

/// A material: thermal properties for the lumped-mass model.
struct Material {
  std::string name;
  double density_kg_m3 = 0.0;  ///< [kg/m^3] bulk density
  std::vector<std::pair<double, double>>
      cp_J_kgK_by_K;  ///< (T [K], cp [J/(kg K)]) piecewise linear, clamped at the ends
  std::vector<std::pair<double, double>>
      emissivity_by_K;              ///< (T [K], emissivity [-]) piecewise linear, clamped
  double melt_temperature_K = 0.0;  ///< [K] melting temperature
  double latent_heat_J_kg = 0.0;    ///< [J/kg] latent heat of melting
};

/// One rigid component: a closed surface with a density.
struct ComponentSpec {
  std::string name;
  TriangleMesh mesh;  ///< [m] surface in the vehicle frame (placement already applied)
  /// [m] coarser surface for collisions only (vehicle frame); absent: `mesh` collides. Mass properties,
  /// aerodynamics, shadowing and heating always use `mesh`.
  std::optional<TriangleMesh> collision_mesh;
  std::string shape_description;     ///< e.g. "sphere radius 1 m, 4 subdivisions" or the mesh file path
  std::vector<std::string> repairs;  ///< repairs io made while loading the mesh
  double density_kg_m3 = 0.0;  ///< [kg/m^3] resolved density (from density, mass/volume or the material)
  Material material;           ///< thermal properties
};

/// Aerodynamics skipped: drag from a given coefficient (DRAMA-style object-oriented run).
struct PointMassAero {
  double reference_area_m2 = 0.0;  ///< [m^2] drag reference area
  double cd = 0.0;                 ///< [-] constant drag coefficient, used when the table is empty
  enum class Variable { mach, knudsen } table_variable = Variable::mach;  ///< abscissa of `cd_table`
  std::vector<std::pair<double, double>>
      cd_table;  ///< (Mach or Kn, Cd); interpolated linearly in Mach or in log10 Kn
};

/// Attitude at the entry interface: q_NB maps body components to local North-East-Down components.
struct InitialSpec {
  double altitude_m = 0.0;                              ///< [m] WGS-84 geodetic height
  double latitude_rad = 0.0;                            ///< [rad] geodetic latitude
  double longitude_rad = 0.0;                           ///< [rad] longitude, east positive
  double speed_m_s = 0.0;                               ///< [m/s] Earth-relative speed
  double flight_path_angle_rad = 0.0;                   ///< [rad] above local horizontal, negative descending
  double heading_rad = 0.0;                             ///< [rad] from north, clockwise
  std::array<double, 4> q_NB_wxyz{1.0, 0.0, 0.0, 0.0};  ///< attitude, scalar first
  Vec3 omega_BI_B_rad_s = Vec3::Zero();                 ///< [rad/s] inertial angular velocity in body axes
  double temperature_K = 300.0;                         ///< [K] initial lumped temperature of every body
};

/// One row of a tabulated atmosphere (NRLMSISE-00 or GRAM output, converted by io).
struct AtmosphereRow {
  double altitude_m = 0.0;         ///< [m] geometric altitude
  double temperature_K = 0.0;      ///< [K]
  double density_kg_m3 = 0.0;      ///< [kg/m^3]
  double molar_mass_kg_mol = 0.0;  ///< [kg/mol] mean molar mass
  double gamma = 1.4;              ///< [-] from the composition (1.4 diatomic, 5/3 monatomic, mole weighted)
  MoleFractions mole_fractions = sea_level_mole_fractions;  ///< [-] the composition (sea level if not given)
};

struct EnvironmentSpec {
  enum class Atmosphere { ussa76, table } atmosphere = Atmosphere::ussa76;
  std::vector<AtmosphereRow> atmosphere_table;  ///< used when atmosphere == table, ascending altitude
  double density_factor = 1.0;                  ///< [-] multiplies density (and pressure) everywhere
  enum class Gravity { point_mass, j2 } gravity = Gravity::point_mass;
  double mu_m3_s2 = 3.986004418e14;       ///< [m^3/s^2] Earth gravitational parameter (WGS-84)
  double j2 = 1.08262668e-3;              ///< [-] second zonal harmonic (EGM96 -C20)
  double earth_rate_rad_s = 7.292115e-5;  ///< [rad/s] Earth rotation rate (WGS-84)
};

enum class HeatFluxModel { van_driest, scarab, sutton_graves, detra_kemp_riddell };

/// Mean free path (physics.md §1.5): Bird's variable-hard-sphere mixture form of TITAN,
/// lambda = (5 - 2 w)(7 - 2 w)/24 / (sqrt(2) pi d^2 n), d and w mole-fraction averages; or the USSA-76
/// hard sphere 1/(sqrt(2) pi sigma^2 n), sigma = 3.65e-10 m.
enum class MeanFreePathModel { vhs_mixture, hard_sphere };

/// Viscosity (physics.md §1.6): Sutherland's air law of USSA-76 (beta = 1.458e-6, S = 110.4 K, SCARAB's
/// omega 0.75); or per-species Sutherland constants mole-fraction mixed (argon corrected) with the
/// mole-averaged VHS omega of physics.md §1.5.
enum class ViscosityModel { sutherland_air, species_mixture };

/// Where the transitional heat flux takes its continuum and free-molecular Stanton numbers (physics.md
/// §3.3): at the current temperature with the density scaled to the Knudsen limits, or at the altitudes
/// where Kn equals the limits (TITAN).
enum class HeatFluxBridgeEnds { density_scaling, limit_altitude };

/// The abscissa of the heat-flux bridge B_q's PCHIP curves (physics.md §3.3): log10 Kn, or Kn (scipy, TITAN).
enum class HeatFluxBridgeVariable { log_knudsen, knudsen };

/// The models the atmosphere completes a gas state with.
struct GasModel {
  MeanFreePathModel mean_free_path = MeanFreePathModel::vhs_mixture;
  ViscosityModel viscosity = ViscosityModel::sutherland_air;
};

/// Panel-method settings (reference physics.md §2-3; defaults are TITAN uq-dev's).
struct AeroSettings {
  double knudsen_continuum = 1e-3;        ///< [-] below: continuum pressure (Modified Newtonian)
  double knudsen_free_molecular = 100.0;  ///< [-] above: free-molecular pressure and heat flux
  double knudsen_continuum_heat = 5e-2;   ///< [-] below: continuum heat flux
  double accommodation_normal = 1.0;      ///< [-] Schaaf-Chambre sigma_n
  double accommodation_tangential = 1.0;  ///< [-] Schaaf-Chambre sigma_t
  double accommodation_thermal = 1.0;     ///< [-] free-molecular energy accommodation alpha
  double lees_floor = 0.1;                ///< [-] K in q = q_stag (K + (1 - K) sin theta)
  HeatFluxModel heat_flux_model = HeatFluxModel::van_driest;
  GasModel gas;  ///< mean free path and viscosity (docs/config.md: why these defaults)
  HeatFluxBridgeEnds heat_flux_bridge_ends = HeatFluxBridgeEnds::density_scaling;
  HeatFluxBridgeVariable heat_flux_bridge_variable = HeatFluxBridgeVariable::log_knudsen;
  bool shadowing = true;  ///< cast occlusion rays upstream from windward panels
  /// Panel loads see the local air velocity v_air - omega_BF x r (r from the centre of mass), so a
  /// rotating body feels the damping moment; false: every panel sees the freestream (as the study's code).
  bool rotational_damping = false;
  double sutton_graves_k = 1.7415e-4;  ///< [kg^0.5/m] Sutton-Graves constant for Earth air
};

enum class Integrator { rk4, dopri5 };

struct EngineSettings {
  Integrator integrator = Integrator::dopri5;
  double rtol = 1e-8;              ///< [-] relative tolerance (dopri5)
  double atol = 1e-6;              ///< [-] absolute tolerance on the scaled state (dopri5)
  double dt_s = 0.1;               ///< [s] fixed step (rk4) and first trial step (dopri5)
  double dt_min_s = 1e-6;          ///< [s] smallest step before the run fails
  double dt_max_s = 0.5;           ///< [s] largest step
  double event_tolerance_m = 1.0;  ///< [m] altitude accuracy of located triggers and termination
  AeroSettings aero;
  std::optional<PointMassAero> point_mass;  ///< set: skip the panel method for the body
  std::optional<double> nose_radius_m;  ///< [m] stagnation heat-flux radius; unset: half the smallest extent
  std::size_t max_steps = 10'000'000;   ///< capacity: the run fails with a status beyond it
  double radiation_sink_temperature_K =
      273.0;  ///< [K] bodies re-radiate towards this temperature (TITAN: 273 K)
};

/// What makes a joint or a release mounting fail. Located like the termination altitude (altitude,
/// temperature) or landed on exactly (time).
struct TriggerSpec {
  enum class Quantity {
    none,         ///< never fails: the components are one rigid group for the whole run
    altitude,     ///< geodetic height of the body holding the joint, descending through `value`
    time,         ///< flight time reaches `value`
    temperature,  ///< lumped temperature of the body holding `component` reaches `value`
  };
  Quantity quantity = Quantity::none;
  double value = 0.0;         ///< [m] altitude, [s] time or [K] temperature, by `quantity`
  std::size_t component = 0;  ///< temperature: index into CaseSpec::components of the watched component
};

/// A rigid connection: its components are one body (with whatever else they are joined to) until the
/// trigger fires.
struct JointSpec {
  std::string name;
  std::vector<std::size_t> components;  ///< indices into CaseSpec::components, two or more
  TriggerSpec trigger;
};

/// A release mounting: `component` (with everything joined to it) is attached to each of `hosts` until
/// the trigger fires, then it comes loose from all of them at once.
struct ReleaseSpec {
  std::size_t component = 0;       ///< index into CaseSpec::components
  std::vector<std::size_t> hosts;  ///< components it is mounted on (indices)
  TriggerSpec trigger;
};

/// A stable name: the body holding `component` is called `name` (docs/config.md has the exact rule).
struct BodyNameSpec {
  std::string name;
  std::size_t component = 0;  ///< index into CaseSpec::components
};

struct TerminationSpec {
  double altitude_m = 0.0;  ///< [m] stop when descending through it
  double time_s = 0.0;      ///< [s] stop at this flight time
};

struct OutputSpec {
  double interval_s = 0.5;  ///< [s] sample interval of the recorded time series
};

/// Contacts between bodies (engine/collision.hpp has the method and the meaning of each setting).
struct CollisionSpec {
  bool enabled = true;      ///< bodies collide (no effect on a single body)
  ContactSettings contact;  ///< restitution, friction, PGS, stabilisation, margins, capacities
  /// [m] a run whose bodies are found inside each other deeper than this (the interpenetration monitor, at
  /// every recorded sample and event, and at a step whose contacts are deeper than the skin and than any
  /// before) ends failed_interpenetration; the case reader's default is 4 x skin_m
  double max_interpenetration_m = 2e-3;
};

/// Everything one deterministic run needs.
struct CaseSpec {
  std::string name;
  std::string source_text;  ///< the case file's text, stored with the results
  std::string source_path;
  std::vector<ComponentSpec> components;
  std::vector<JointSpec> joints;
  std::vector<ReleaseSpec> releases;
  std::vector<BodyNameSpec> body_names;
  CollisionSpec collision;
  InitialSpec initial;
  EnvironmentSpec environment;
  EngineSettings engine;
  TerminationSpec termination;
  OutputSpec output;
};

}  // namespace breakup::engine
