#include "io/case_file.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <utility>

#include "engine/assembly.hpp"
#include "engine/frames.hpp"
#include "engine/primitives.hpp"
#include "io/atmosphere_file.hpp"
#include "io/case_schema.hpp"
#include "io/config_reader.hpp"
#include "io/csv.hpp"
#include "io/materials.hpp"
#include "io/mesh_file.hpp"

namespace breakup::io {

namespace {

namespace fs = std::filesystem;
using engine::Vec3;

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr std::int64_t kMaxSegments = 4096;
constexpr std::int64_t kMaxSubdivisions = 8;

/// A path from the case file, relative to the case file's folder unless absolute (and redirected to a copy
/// under an InputRedirect).
fs::path resolve(const fs::path& case_dir, const std::string& value) {
  const fs::path path(value);
  return InputRedirect::apply((path.is_absolute() ? path : case_dir / path).lexically_normal());
}

thread_local const InputRedirect* innermost_redirect = nullptr;

void require_regular_file(const ConfigTable& table, std::string_view key, const fs::path& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw table.error(key, "file not found: " + path.string());
}

// ---- components ----

/// A component as read from the file; meshes are built after every key has been checked.
struct ComponentInput {
  ConfigTable table;
  std::string name;
  std::function<engine::TriangleMesh()> make_primitive{};            ///< empty for a mesh file
  std::function<engine::TriangleMesh()> make_collision_primitive{};  ///< empty: the primitive itself collides
  std::string shape_description{};
  fs::path mesh_file{};
  double scale_m = 1.0;
  const engine::Material* material = nullptr;
  std::optional<double> density_kg_m3{};
  std::optional<double> mass_kg{};
  Vec3 position_m = Vec3::Zero();
  engine::Mat3 rotation = engine::Mat3::Identity();  ///< component axes -> vehicle axes
};

/// A shape with circular cross-sections: built by `make` at `segments` sides for the flow, and at
/// `collision_segments` (at most `segments`, default the same) for the surface that collides. Coarser rings
/// make the time of impact and the contact search cheaper (docs/config.md, Components).
void set_ring_primitive(const ConfigTable& shape, ComponentInput& input, const std::string& description,
                        const std::function<engine::TriangleMesh(int)>& make) {
  const int count = static_cast<int>(shape.integer("segments", 3, kMaxSegments));
  const int collide = static_cast<int>(shape.integer_or("collision_segments", count, 3, count));
  input.make_primitive = [=] { return make(count); };
  if (collide != count) input.make_collision_primitive = [=] { return make(collide); };
  input.shape_description = description + ", " + std::to_string(count) + " segments";
  if (collide != count) input.shape_description += " (" + std::to_string(collide) + " for collisions)";
}

void read_shape(const ConfigTable& shape, ComponentInput& input) {
  const std::size_t type = shape.choice(
      "type", {"box", "hollow_box", "cylinder", "hollow_cylinder", "frustum", "sphere", "sphere_cone"});
  const Interval positive = Interval::positive();
  switch (type) {
    case 0: {
      const auto size = shape.vector3("size_m", positive);
      const Vec3 size_m(size[0], size[1], size[2]);
      input.make_primitive = [size_m] { return engine::make_box(size_m); };
      input.shape_description = "box " + format_number(size[0]) + " x " + format_number(size[1]) + " x " +
                                format_number(size[2]) + " m";
      return;
    }
    case 1: {
      const auto size = shape.vector3("size_m", positive);
      const Vec3 size_m(size[0], size[1], size[2]);
      const double wall_m = shape.number("wall_thickness_m", positive);
      if (!(2.0 * wall_m < size_m.minCoeff())) {
        throw shape.error("wall_thickness_m", "must be less than half the smallest outer size (" +
                                                  format_number(size_m.minCoeff()) + " m)");
      }
      const auto face = shape.optional_string("open_face");
      const std::optional<int> open_face = face ? engine::parse_face(*face) : std::nullopt;
      if (face && !open_face) {
        throw shape.error("open_face",
                          "unknown face \"" + *face + "\"; expected one of -x, +x, -y, +y, -z, +z");
      }
      input.make_primitive = [size_m, wall_m, open_face] {
        return engine::make_hollow_box(size_m, wall_m, open_face);
      };
      input.shape_description = "hollow box " + format_number(size[0]) + " x " + format_number(size[1]) +
                                " x " + format_number(size[2]) + " m, wall " + format_number(wall_m) + " m" +
                                (face ? ", open at " + *face : std::string());
      return;
    }
    case 2: {
      const double radius_m = shape.number("radius_m", positive);
      const double length_m = shape.number("length_m", positive);
      set_ring_primitive(
          shape, input,
          "cylinder radius " + format_number(radius_m) + " m, length " + format_number(length_m) + " m",
          [=](int n) { return engine::make_cylinder(radius_m, length_m, n); });
      return;
    }
    case 3: {
      const double outer_m = shape.number("outer_radius_m", positive);
      const double inner_m = shape.number("inner_radius_m", Interval{0.0, outer_m, true, true});
      const double length_m = shape.number("length_m", positive);
      set_ring_primitive(shape, input,
                         "hollow cylinder radii " + format_number(outer_m) + " / " + format_number(inner_m) +
                             " m, length " + format_number(length_m) + " m",
                         [=](int n) { return engine::make_hollow_cylinder(outer_m, inner_m, length_m, n); });
      return;
    }
    case 4: {
      const double start_m = shape.number("radius_start_m", Interval::non_negative());
      const double end_m = shape.number("radius_end_m", Interval::non_negative());
      if (start_m == 0.0 && end_m == 0.0) throw shape.error("radius_end_m", "both frustum radii are 0");
      const double length_m = shape.number("length_m", positive);
      set_ring_primitive(shape, input,
                         "frustum radii " + format_number(start_m) + " -> " + format_number(end_m) +
                             " m, length " + format_number(length_m) + " m",
                         [=](int n) { return engine::make_frustum(start_m, end_m, length_m, n); });
      return;
    }
    case 5: {
      const double radius_m = shape.number("radius_m", positive);
      const int subdivisions = static_cast<int>(shape.integer("subdivisions", 0, kMaxSubdivisions));
      input.make_primitive = [=] { return engine::make_sphere(radius_m, subdivisions); };
      input.shape_description = "sphere radius " + format_number(radius_m) + " m, " +
                                std::to_string(subdivisions) + " subdivisions";
      return;
    }
    default: {
      const double nose_m = shape.number("nose_radius_m", positive);
      const double half_angle_deg = shape.number("half_angle_deg", Interval::open(0.0, 90.0));
      const double half_angle_rad = half_angle_deg * kDegree;
      const double base_m = shape.number("base_radius_m", positive);
      // The cone is tangent to the nose sphere at radius R_n cos(a): the base cannot be narrower.
      if (base_m < nose_m * std::cos(half_angle_rad)) {
        throw shape.error("base_radius_m", "must be at least nose_radius_m * cos(half_angle_deg) = " +
                                               format_number(nose_m * std::cos(half_angle_rad)) + " m");
      }
      set_ring_primitive(shape, input,
                         "sphere-cone nose radius " + format_number(nose_m) + " m, base radius " +
                             format_number(base_m) + " m, half angle " + format_number(half_angle_deg) +
                             " deg",
                         [=](int n) { return engine::make_sphere_cone(nose_m, base_m, half_angle_rad, n); });
      return;
    }
  }
}

ComponentInput read_component(const ConfigTable& table, const MaterialLibrary& materials,
                              const fs::path& case_dir) {
  ComponentInput input{table, table.string("name")};
  const bool has_shape = table.contains("shape");
  const bool has_mesh = table.contains("mesh");
  if (has_shape && has_mesh) throw table.error("mesh", "give either shape or mesh, not both");
  if (has_shape) {
    if (table.contains("scale_m"))
      throw table.error("scale_m", "applies only to a mesh file (mesh = \"...\")");
    read_shape(table.table("shape"), input);
  } else if (has_mesh) {
    input.mesh_file = resolve(case_dir, table.string("mesh"));
    input.scale_m = table.number_or("scale_m", 1.0, Interval::positive());
    input.shape_description = input.mesh_file.string() +
                              (input.scale_m == 1.0 ? "" : ", scale " + format_number(input.scale_m) + " m");
  } else {
    throw table.error_here("missing required key 'shape' (or 'mesh')");
  }

  const std::string material = table.string("material");
  const auto found = materials.find(material);
  if (found == materials.end()) {
    std::string known;
    for (const auto& entry : materials) known += (known.empty() ? "" : ", ") + entry.first;
    throw table.error("material", "unknown material \"" + material + "\"; the library has: " + known);
  }
  input.material = &found->second;

  input.density_kg_m3 = table.optional_number("density_kg_m3", Interval::positive());
  input.mass_kg = table.optional_number("mass_kg", Interval::positive());
  if (input.density_kg_m3 && input.mass_kg)
    throw table.error("mass_kg", "give density_kg_m3 or mass_kg, not both");

  const auto position = table.optional_vector3("position_m", Interval::any());
  if (position) input.position_m = Vec3((*position)[0], (*position)[1], (*position)[2]);
  if (const auto angles = table.optional_vector3("orientation_deg", Interval::closed(-360.0, 360.0))) {
    input.rotation = engine::quaternion_from_euler_321((*angles)[0] * kDegree, (*angles)[1] * kDegree,
                                                       (*angles)[2] * kDegree)
                         .toRotationMatrix();
  }
  return input;
}

engine::ComponentSpec build_component(const ComponentInput& input) {
  engine::ComponentSpec component;
  component.name = input.name;
  component.shape_description = input.shape_description;
  component.material = *input.material;
  if (input.make_primitive) {
    component.mesh = input.make_primitive();
  } else {
    require_regular_file(input.table, "mesh", input.mesh_file);
    try {
      component.mesh = load_mesh_file(input.mesh_file, input.scale_m, component.repairs);
    } catch (const MeshError& error) {
      throw input.table.error("mesh", error.what());
    }
  }
  engine::transform_mesh(component.mesh, input.rotation, input.position_m);
  if (input.make_collision_primitive) {
    component.collision_mesh = input.make_collision_primitive();
    engine::transform_mesh(*component.collision_mesh, input.rotation, input.position_m);
  }

  if (input.mass_kg) {
    const double volume_m3 = engine::compute_mass_properties(component.mesh).volume_m3;
    if (!(volume_m3 > 0.0)) throw input.table.error("mass_kg", "the component's mesh encloses no volume");
    component.density_kg_m3 = *input.mass_kg / volume_m3;
  } else {
    component.density_kg_m3 = input.density_kg_m3.value_or(input.material->density_kg_m3);
  }
  return component;
}

// ---- initial state ----

engine::InitialSpec read_initial(const ConfigTable& table) {
  engine::InitialSpec initial;
  initial.altitude_m = table.number("altitude_km", Interval::closed(0.0, 1000.0)) * 1e3;
  initial.latitude_rad = table.number("latitude_deg", Interval::closed(-90.0, 90.0)) * kDegree;
  initial.longitude_rad = table.number("longitude_deg", Interval::closed(-360.0, 360.0)) * kDegree;
  initial.speed_m_s = table.number("velocity_m_s", Interval::non_negative());
  initial.flight_path_angle_rad =
      table.number("flight_path_angle_deg", Interval::closed(-90.0, 90.0)) * kDegree;
  initial.heading_rad = table.number("heading_deg", Interval::closed(-360.0, 360.0)) * kDegree;

  if (const auto attitude = table.optional_table("attitude")) {
    if (attitude->contains("quaternion_wxyz")) {
      for (const char* euler_key : {"roll_deg", "pitch_deg", "yaw_deg"}) {
        if (attitude->contains(euler_key)) {
          throw attitude->error(euler_key, "give Euler angles or quaternion_wxyz, not both");
        }
      }
      const auto q = attitude->vector4("quaternion_wxyz", Interval::any());
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!(norm > 1e-12)) throw attitude->error("quaternion_wxyz", "zero-norm quaternion");
      initial.q_NB_wxyz = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
    } else {
      const Interval angle = Interval::closed(-360.0, 360.0);
      const double roll_rad = attitude->number("roll_deg", angle) * kDegree;
      const double pitch_rad = attitude->number("pitch_deg", angle) * kDegree;
      const double yaw_rad = attitude->number("yaw_deg", angle) * kDegree;
      const engine::Quat q_NB = engine::quaternion_from_euler_321(roll_rad, pitch_rad, yaw_rad);
      initial.q_NB_wxyz = {q_NB.w(), q_NB.x(), q_NB.y(), q_NB.z()};
    }
  }
  if (const auto rate = table.optional_vector3("angular_velocity_deg_s", Interval::any())) {
    initial.omega_BI_B_rad_s = Vec3((*rate)[0], (*rate)[1], (*rate)[2]) * kDegree;
  }
  initial.temperature_K = table.number_or("temperature_K", initial.temperature_K, Interval::positive());
  return initial;
}

// ---- environment ----

struct EnvironmentInput {
  engine::EnvironmentSpec spec;
  std::optional<ConfigTable>
      atmosphere_table;  ///< set for a tabulated atmosphere: names the CSV's key in errors
  fs::path atmosphere_file;
};

EnvironmentInput read_environment(const std::optional<ConfigTable>& table, const fs::path& case_dir) {
  EnvironmentInput input;
  if (!table) return input;
  if (table->is_table("atmosphere")) {
    const ConfigTable atmosphere = table->table("atmosphere");
    input.spec.atmosphere = engine::EnvironmentSpec::Atmosphere::table;
    input.atmosphere_file = resolve(case_dir, atmosphere.string("table"));
    input.atmosphere_table = atmosphere;
  } else if (table->contains("atmosphere") && !table->is_string("atmosphere")) {
    throw table->error("atmosphere", "expected \"ussa76\" or { table = \"file.csv\" }");
  } else {
    table->choice_or("atmosphere", 0, {"ussa76"});  // the one built-in model: only checks the name
  }
  input.spec.density_factor = table->number_or("density_factor", 1.0, Interval::positive());
  input.spec.gravity = table->choice_or("gravity", 0, {"point_mass", "j2"}) == 0
                           ? engine::EnvironmentSpec::Gravity::point_mass
                           : engine::EnvironmentSpec::Gravity::j2;
  return input;
}

// ---- engine settings ----

struct CdTableInput {
  ConfigTable table;
  fs::path file;
  std::string variable;
};

/// Cd table CSV (io/csv.hpp): columns "<variable>,cd", the variable strictly ascending.
std::vector<std::pair<double, double>> read_cd_table(const CdTableInput& input) {
  require_regular_file(input.table, "cd_table", input.file);
  const CsvTable csv = read_csv(input.file);
  csv.allow_only({input.variable, "cd"});
  const auto x_column = static_cast<std::size_t>(csv.require(input.variable));
  const auto cd_column = static_cast<std::size_t>(csv.require("cd"));
  const Interval x_range = input.variable == "mach" ? Interval::non_negative() : Interval::positive();
  std::vector<std::pair<double, double>> rows;
  rows.reserve(csv.rows.size());
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    const double x = csv.rows[r][x_column];
    const double cd = csv.rows[r][cd_column];
    if (!x_range.contains(x)) {
      throw InputError(csv.file, csv.lines[r], 0, input.variable,
                       "value " + format_number(x) + " out of range: must be " + x_range.describe());
    }
    if (!(cd > 0.0)) {
      throw InputError(csv.file, csv.lines[r], 0, "cd",
                       "value " + format_number(cd) + " out of range: must be > 0");
    }
    if (!rows.empty() && !(x > rows.back().first)) {
      throw InputError(csv.file, csv.lines[r], 0, input.variable, "values must be strictly ascending");
    }
    rows.emplace_back(x, cd);
  }
  return rows;
}

struct EngineInput {
  engine::EngineSettings spec;
  std::optional<CdTableInput> cd_table;
};

EngineInput read_engine(const std::optional<ConfigTable>& table, const fs::path& case_dir) {
  EngineInput input;
  if (!table) return input;
  engine::EngineSettings& settings = input.spec;
  const Interval positive = Interval::positive();
  const Interval unit = Interval::closed(0.0, 1.0);

  settings.integrator = table->choice_or("integrator", 0, {"dopri5", "rk4"}) == 0 ? engine::Integrator::dopri5
                                                                                  : engine::Integrator::rk4;
  // A relative tolerance below ~100 machine epsilons cannot be met in double precision.
  settings.rtol = table->number_or("rtol", settings.rtol, Interval{1e-14, 1.0, false, true});
  settings.atol = table->number_or("atol", settings.atol, positive);
  settings.dt_s = table->number_or("dt_s", settings.dt_s, positive);
  settings.dt_min_s = table->number_or("dt_min_s", settings.dt_min_s, positive);
  settings.dt_max_s = table->number_or("dt_max_s", settings.dt_max_s, positive);
  if (settings.dt_min_s > settings.dt_max_s) {
    throw table->error(table->contains("dt_min_s") ? "dt_min_s" : "dt_max_s",
                       "dt_min_s (" + format_number(settings.dt_min_s) + " s) exceeds dt_max_s (" +
                           format_number(settings.dt_max_s) + " s)");
  }
  settings.event_tolerance_m = table->number_or("event_tolerance_m", settings.event_tolerance_m, positive);
  settings.max_steps = static_cast<std::size_t>(
      table->integer_or("max_steps", static_cast<std::int64_t>(settings.max_steps), 1, 1'000'000'000'000));

  engine::AeroSettings& aero = settings.aero;
  aero.heat_flux_model = static_cast<engine::HeatFluxModel>(table->choice_or(
      "heat_flux_model", 0, {"van_driest", "scarab", "sutton_graves", "detra_kemp_riddell"}));
  aero.gas.mean_free_path = static_cast<engine::MeanFreePathModel>(
      table->choice_or("mean_free_path_model", 0, {"vhs_mixture", "hard_sphere"}));
  aero.gas.viscosity = static_cast<engine::ViscosityModel>(
      table->choice_or("viscosity_model", 0, {"sutherland_air", "species_mixture"}));
  aero.heat_flux_bridge_ends = static_cast<engine::HeatFluxBridgeEnds>(
      table->choice_or("heat_flux_bridge_ends", 0, {"density_scaling", "limit_altitude"}));
  aero.heat_flux_bridge_variable = static_cast<engine::HeatFluxBridgeVariable>(
      table->choice_or("heat_flux_bridge_variable", 0, {"log_knudsen", "knudsen"}));
  aero.knudsen_continuum = table->number_or("knudsen_continuum", aero.knudsen_continuum, positive);
  aero.knudsen_free_molecular =
      table->number_or("knudsen_free_molecular", aero.knudsen_free_molecular, positive);
  aero.knudsen_continuum_heat =
      table->number_or("knudsen_continuum_heat", aero.knudsen_continuum_heat, positive);
  for (const auto& [key, value] : {std::pair{"knudsen_continuum", aero.knudsen_continuum},
                                   std::pair{"knudsen_continuum_heat", aero.knudsen_continuum_heat}}) {
    if (!(value < aero.knudsen_free_molecular)) {
      throw table->error(table->contains(key) ? key : "knudsen_free_molecular",
                         std::string(key) + " (" + format_number(value) +
                             ") must be below knudsen_free_molecular (" +
                             format_number(aero.knudsen_free_molecular) + ")");
    }
  }
  aero.accommodation_normal = table->number_or("accommodation_normal", aero.accommodation_normal, unit);
  aero.accommodation_tangential =
      table->number_or("accommodation_tangential", aero.accommodation_tangential, unit);
  aero.accommodation_thermal = table->number_or("accommodation_thermal", aero.accommodation_thermal, unit);
  aero.lees_floor = table->number_or("lees_floor", aero.lees_floor, unit);
  aero.shadowing = table->boolean_or("shadowing", aero.shadowing);
  aero.rotational_damping = table->boolean_or("rotational_damping", aero.rotational_damping);
  settings.nose_radius_m = table->optional_number("nose_radius_m", positive);

  if (const auto point_mass = table->optional_table("point_mass")) {
    engine::PointMassAero aero_model;
    aero_model.reference_area_m2 = point_mass->number("reference_area_m2", positive);
    const bool has_cd = point_mass->contains("cd");
    const bool has_table = point_mass->contains("cd_table");
    if (has_cd && has_table) throw point_mass->error("cd_table", "give cd or cd_table, not both");
    if (has_table) {
      const std::size_t variable = point_mass->choice("table_variable", {"mach", "knudsen"});
      aero_model.table_variable =
          variable == 0 ? engine::PointMassAero::Variable::mach : engine::PointMassAero::Variable::knudsen;
      input.cd_table = CdTableInput{*point_mass, resolve(case_dir, point_mass->string("cd_table")),
                                    variable == 0 ? "mach" : "knudsen"};
    } else if (has_cd) {
      if (point_mass->contains("table_variable")) {
        throw point_mass->error("table_variable", "applies only with cd_table");
      }
      aero_model.cd = point_mass->number("cd", positive);
    } else {
      throw point_mass->error_here("missing required key 'cd' (or 'cd_table')");
    }
    settings.point_mass = aero_model;
  }
  return input;
}

// ---- assembly: joints, release mountings, body names ----

struct AssemblyInput {
  std::map<std::string, std::size_t> component_index;
  std::vector<std::string> component_names;
};

std::string known_components(const AssemblyInput& input) {
  std::string known;
  for (const std::string& name : input.component_names) known += (known.empty() ? "" : ", ") + name;
  return known;
}

std::size_t component_named(const AssemblyInput& input, const ConfigTable& table, std::string_view key,
                            const std::string& name, std::pair<int, int> where = {0, 0}) {
  const auto found = input.component_index.find(name);
  if (found != input.component_index.end()) return found->second;
  const std::string message = "unknown component \"" + name + "\"; the case has: " + known_components(input);
  if (where.first == 0) throw table.error(key, message);
  throw InputError(table.error(key, "").file, where.first, where.second, table.path(key), message);
}

engine::TriggerSpec read_trigger(const ConfigTable& owner, const AssemblyInput& input) {
  engine::TriggerSpec trigger;
  if (owner.is_string("trigger")) {
    owner.choice("trigger", {"none"});
    return trigger;
  }
  if (owner.contains("trigger") && !owner.is_table("trigger")) {
    throw owner.error("trigger", "expected \"none\" or a table such as { altitude_km = 73.0 }");
  }
  const ConfigTable table = owner.table("trigger");
  const bool altitude = table.contains("altitude_km");
  const bool time = table.contains("time_s");
  const bool temperature = table.contains("temperature_K");
  if (altitude + time + temperature != 1) {
    throw owner.error("trigger",
                      "a trigger is on exactly one quantity: altitude_km, time_s or temperature_K "
                      "(temperature_K with component), or the string \"none\"");
  }
  if (!temperature && table.contains("component")) {
    throw table.error("component", "applies only to a temperature_K trigger");
  }
  if (altitude) {
    trigger.quantity = engine::TriggerSpec::Quantity::altitude;
    trigger.value = table.number("altitude_km", Interval::closed(0.0, 1000.0)) * 1e3;
  } else if (time) {
    trigger.quantity = engine::TriggerSpec::Quantity::time;
    trigger.value = table.number("time_s", Interval::non_negative());
  } else {
    trigger.quantity = engine::TriggerSpec::Quantity::temperature;
    trigger.value = table.number("temperature_K", Interval::positive());
    trigger.component = component_named(input, table, "component", table.string("component"));
  }
  return trigger;
}

/// The tables of an optional array of tables ([[joint]] may be left out).
std::vector<ConfigTable> optional_table_array(const ConfigTable& root, std::string_view key) {
  return root.contains(key) ? root.table_array(key) : std::vector<ConfigTable>{};
}

struct AssemblyTables {
  std::vector<ConfigTable> joints, releases, body_names;
  std::optional<ConfigTable> assembly;
  double overlap_tolerance_m = 1e-3;
};

AssemblyTables read_assembly(const ConfigTable& root, const AssemblyInput& input, engine::CaseSpec& spec) {
  AssemblyTables tables{optional_table_array(root, "joint"), optional_table_array(root, "release"),
                        optional_table_array(root, "body_name"), root.optional_table("assembly")};
  if (tables.assembly) {
    tables.overlap_tolerance_m = tables.assembly->number_or("overlap_tolerance_m", tables.overlap_tolerance_m,
                                                            Interval::non_negative());
  }
  std::map<std::string, int> joint_lines;
  for (std::size_t j = 0; j < tables.joints.size(); ++j) {
    const ConfigTable& table = tables.joints[j];
    engine::JointSpec joint;
    joint.name = table.string("name");
    const auto [entry, inserted] = joint_lines.emplace(joint.name, table.location("name").first);
    if (!inserted) {
      throw table.error("name",
                        "duplicate joint name (first used on line " + std::to_string(entry->second) + ")");
    }
    const auto names = table.string_array("components", "component name");
    for (const auto& [name, where] : names) {
      const std::size_t index = component_named(input, table, "components", name, where);
      if (std::find(joint.components.begin(), joint.components.end(), index) != joint.components.end()) {
        throw InputError(table.error("components", "").file, where.first, where.second,
                         table.path("components"), "component \"" + name + "\" is listed twice");
      }
      joint.components.push_back(index);
    }
    if (joint.components.size() < 2) throw table.error("components", "a joint joins at least two components");
    joint.trigger = read_trigger(table, input);
    spec.joints.push_back(std::move(joint));
  }
  std::map<std::size_t, int> release_lines;
  for (std::size_t r = 0; r < tables.releases.size(); ++r) {
    const ConfigTable& table = tables.releases[r];
    engine::ReleaseSpec release;
    release.component = component_named(input, table, "component", table.string("component"));
    const auto [entry, inserted] =
        release_lines.emplace(release.component, table.location("component").first);
    if (!inserted) {
      throw table.error("component",
                        "the component is already released on line " + std::to_string(entry->second));
    }
    if (table.contains("hosts")) {
      for (const auto& [name, where] : table.string_array("hosts", "component name")) {
        const std::size_t host = component_named(input, table, "hosts", name, where);
        if (host == release.component) {
          throw InputError(table.error("hosts", "").file, where.first, where.second, table.path("hosts"),
                           "a component is not its own host");
        }
        release.hosts.push_back(host);
      }
    }
    release.trigger = read_trigger(table, input);
    spec.releases.push_back(std::move(release));
  }
  std::map<std::string, int> name_lines;
  std::map<std::size_t, int> named_components;
  for (const ConfigTable& table : tables.body_names) {
    engine::BodyNameSpec entry;
    entry.name = table.string("name");
    entry.component = component_named(input, table, "contains", table.string("contains"));
    const auto [line, inserted] = name_lines.emplace(entry.name, table.location("name").first);
    if (!inserted) {
      throw table.error("name",
                        "duplicate body name (first used on line " + std::to_string(line->second) + ")");
    }
    const auto component = input.component_index.find(entry.name);
    if (component != input.component_index.end() && component->second != entry.component) {
      throw table.error("name", "is the name of another component (\"" + entry.name +
                                    "\"): the two bodies' records would share it");
    }
    const auto [named, fresh] = named_components.emplace(entry.component, table.location("contains").first);
    if (!fresh) {
      throw table.error("contains",
                        "the component already names a body on line " + std::to_string(named->second));
    }
    spec.body_names.push_back(entry);
  }
  return tables;
}

/// Components held together for the whole run (joints that never fail): group[c] is c's group root.
std::vector<std::size_t> permanent_groups(const engine::CaseSpec& spec) {
  engine::CaseSpec rigid;
  rigid.components.resize(spec.components.size());
  for (const engine::JointSpec& joint : spec.joints) {
    if (joint.trigger.quantity == engine::TriggerSpec::Quantity::none) rigid.joints.push_back(joint);
  }
  const engine::Assembly assembly = engine::build_assembly(rigid);
  std::vector<std::size_t> group(spec.components.size());
  engine::partition(assembly, std::vector<std::uint8_t>(assembly.triggers.size(), 0), group);
  return group;
}

bool boxes_touch(const engine::Aabb& a, const engine::Aabb& b, double tolerance_m) {
  return ((a.min_m.array() - tolerance_m) <= b.max_m.array()).all() &&
         ((b.min_m.array() - tolerance_m) <= a.max_m.array()).all();
}

/// Checks that need the meshes: default release hosts, releases that could never free their component,
/// components of different bodies overlapping at the start, and the point-mass model on a multi-body case.
void check_assembly(engine::CaseSpec& spec, const AssemblyTables& tables, const ConfigTable& root,
                    const std::vector<ComponentInput>& inputs) {
  const std::vector<std::size_t> rigid = permanent_groups(spec);
  std::vector<engine::Aabb> boxes;
  for (const engine::ComponentSpec& component : spec.components)
    boxes.push_back(engine::bounding_box(component.mesh));
  for (std::size_t r = 0; r < spec.releases.size(); ++r) {
    engine::ReleaseSpec& release = spec.releases[r];
    const ConfigTable& table = tables.releases[r];
    if (release.hosts.empty()) {
      // Everything the released group touches (bounding boxes within the overlap tolerance).
      for (std::size_t host = 0; host < spec.components.size(); ++host) {
        if (rigid[host] == rigid[release.component]) continue;
        for (std::size_t member = 0; member < spec.components.size(); ++member) {
          if (rigid[member] == rigid[release.component] &&
              boxes_touch(boxes[member], boxes[host], tables.overlap_tolerance_m)) {
            release.hosts.push_back(host);
            break;
          }
        }
      }
      if (release.hosts.empty()) {
        throw table.error("component", "the component touches no other component: give hosts = [...]");
      }
    }
    for (std::size_t host : release.hosts) {
      if (rigid[host] == rigid[release.component]) {
        throw table.error(table.contains("hosts") ? "hosts" : "component",
                          "\"" + spec.components[host].name + "\" is joined to \"" +
                              spec.components[release.component].name +
                              "\" by joints with trigger \"none\": the release could never free it");
      }
    }
  }
  const bool one_body =
      std::all_of(rigid.begin(), rigid.end(), [&](std::size_t g) { return g == rigid.front(); });
  if (spec.engine.point_mass && !one_body) {
    throw root.error("engine",
                     "point_mass applies to a case that stays one body (join every component by "
                     "joints with trigger \"none\")");
  }
  // Components that are (or can become) separate bodies must not start inside one another.
  for (std::size_t a = 0; a < spec.components.size(); ++a) {
    for (std::size_t b = a + 1; b < spec.components.size(); ++b) {
      if (rigid[a] == rigid[b] || !boxes_touch(boxes[a], boxes[b], 0.0)) continue;
      double depth_m = std::max(engine::overlap_depth_m(spec.components[a].mesh, spec.components[b].mesh),
                                engine::overlap_depth_m(spec.components[b].mesh, spec.components[a].mesh));
      if (spec.components[a].collision_mesh || spec.components[b].collision_mesh) {
        const auto collides = [&](std::size_t c) -> const engine::TriangleMesh& {
          return spec.components[c].collision_mesh ? *spec.components[c].collision_mesh
                                                   : spec.components[c].mesh;
        };
        depth_m = std::max({depth_m, engine::overlap_depth_m(collides(a), collides(b)),
                            engine::overlap_depth_m(collides(b), collides(a))});
      }
      if (depth_m > tables.overlap_tolerance_m) {
        throw inputs[b].table.error(
            "name", "overlaps component \"" + spec.components[a].name + "\" by " + format_number(depth_m) +
                        " m at the start, more than assembly.overlap_tolerance_m = " +
                        format_number(tables.overlap_tolerance_m) +
                        " m; they can be separate bodies, so move them apart (or join them by a joint with "
                        "trigger \"none\")");
      }
    }
  }
}

// ---- overrides (applied to the case text, so that every value goes through the parser's checks) ----

/// The schema key of an array-of-tables section, whose elements an override addresses by name
/// ("joint.<name>...."), or nullptr.
const SchemaKey* named_array(std::string_view schema) {
  const SchemaKey* key = find_key(case_schema(), schema);
  return key != nullptr && key->kind == KeyKind::table_array ? key : nullptr;
}

/// Keys an override of `schema` replaces: the alternatives the parser rejects next to it.
std::vector<std::string_view> keys_replaced_by(std::string_view schema) {
  std::vector<std::string_view> keys;
  if (const SchemaKey* key = find_key(case_schema(), schema)) {
    for (std::string_view replaced : key->replaces) {
      if (!replaced.empty()) keys.push_back(replaced);
    }
  }
  return keys;
}

std::vector<std::string> split_key_path(std::string_view key_path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key_path.find('.', start);
    parts.emplace_back(key_path.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (dot == std::string_view::npos) return parts;
    start = dot + 1;
  }
}

/// Where an override lands in a parsed case: the value it replaces, or the table it is added to.
struct OverrideTarget {
  const toml::table* table = nullptr;     ///< the deepest existing table on the path
  std::vector<std::string> missing_keys;  ///< keys from `table` down to the value, when the value is absent
  const toml::node* value = nullptr;      ///< the value replaced; nullptr when absent
  std::string schema;                     ///< e.g. "joint[].trigger.altitude_km"
};

OverrideTarget resolve_override(const toml::table& root, const std::string& file, std::string_view key_path,
                                std::size_t width) {
  const auto fail = [&](const std::string& message) {
    return InputError(file, 0, 0, std::string(key_path), "cannot override: " + message);
  };
  const std::vector<std::string> parts = split_key_path(key_path);
  OverrideTarget target;
  target.table = &root;
  std::string walked;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& key = parts[i];
    if (key.empty()) throw fail("empty key in the path");
    walked += (walked.empty() ? "" : ".") + key;
    target.schema += (target.schema.empty() ? "" : ".") + key;
    const toml::node* node = target.table->get(key);
    if (const SchemaKey* array_key = named_array(target.schema)) {
      const toml::array* elements = node == nullptr ? nullptr : node->as_array();
      if (elements == nullptr) throw fail("the case has no [[" + key + "]]");
      // The element is named by the next parts; a name may itself contain dots.
      const std::string_view name_key = array_key->element_name;
      const toml::table* found = nullptr;
      std::string names;
      for (const toml::node& element : *elements) {
        const toml::table* table = element.as_table();
        const auto name = table == nullptr ? std::nullopt : (*table)[name_key].value<std::string>();
        if (!name) continue;
        names += (names.empty() ? "" : ", ") + *name;
        std::string candidate;
        for (std::size_t j = i + 1; j + 1 < parts.size() && found == nullptr; ++j) {
          candidate += (candidate.empty() ? "" : ".") + parts[j];
          if (candidate == *name) {
            found = table;
            walked += "." + candidate;
            i = j;
          }
        }
        if (found != nullptr) break;
      }
      if (found == nullptr) {
        throw fail("no [[" + key + "]] with " + std::string(name_key) + " \"" +
                   (i + 1 < parts.size() ? parts[i + 1] : std::string()) + "\"; the case has: " + names);
      }
      target.table = found;
      target.schema += "[]";
      continue;
    }
    if (node == nullptr) {
      target.missing_keys.assign(parts.begin() + static_cast<long>(i), parts.end());
      for (std::size_t j = i + 1; j < parts.size(); ++j) target.schema += "." + parts[j];
      break;
    }
    if (i + 1 == parts.size()) {
      target.value = node;
      break;
    }
    target.table = node->as_table();
    if (target.table == nullptr) throw fail(walked + " is not a table in this case");
  }
  if ((target.value == nullptr && target.missing_keys.empty()) ||
      (target.value != nullptr && target.value->is_table())) {
    throw fail("names a section, not a value");
  }

  const SchemaKey* schema_key = find_key(case_schema(), target.schema);
  if (schema_key == nullptr) throw fail("not a case-file key (docs/config.md lists them)");
  const std::size_t expected = numeric_width(schema_key->kind);
  if (expected == 0) throw fail("the key does not take numbers");
  // A trigger is one quantity: an override can change its value, not add another quantity.
  if (!target.missing_keys.empty() && (target.schema.rfind("joint[].trigger.", 0) == 0 ||
                                       target.schema.rfind("release[].trigger.", 0) == 0)) {
    throw fail("the trigger in the case is not on " + target.missing_keys.back());
  }
  if (width != expected) {
    throw fail("takes " + std::to_string(expected) + (expected == 1 ? " number" : " numbers") + ", not " +
               std::to_string(width));
  }
  return target;
}

/// A replacement of `removed` characters at `offset` of the original text by `inserted`.
struct TextEdit {
  std::size_t offset = 0;
  std::size_t removed = 0;
  std::string inserted;
  std::string key_path;  ///< the override that made it
};

/// Byte offset of a 1-based (line, column) in `text`.
std::size_t offset_of(const std::string& text, toml::source_position position) {
  std::size_t offset = 0;
  for (toml::source_index line = 1; line < position.line && offset != std::string::npos; ++line) {
    offset = text.find('\n', offset);
    if (offset != std::string::npos) ++offset;
  }
  return offset == std::string::npos ? text.size() : std::min(text.size(), offset + position.column - 1);
}

std::string toml_value(std::span<const double> values) {
  if (values.size() == 1) return format_number(values[0]);
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i == 0 ? "" : ", ") + format_number(values[i]);
  return text + "]";
}

std::string dotted(const std::vector<std::string>& keys) {
  std::string text;
  for (const std::string& key : keys) text += (text.empty() ? "" : ".") + key;
  return text;
}

/// The edits that put `values` at `target` in `text`.
void plan_override(const std::string& text, const toml::table& root, const OverrideTarget& target,
                   std::string_view key_path, std::span<const double> values, std::vector<TextEdit>& edits) {
  const std::string path(key_path);
  const std::string value_text = toml_value(values);
  if (target.value != nullptr) {
    const std::size_t begin = offset_of(text, target.value->source().begin);
    edits.push_back({begin, offset_of(text, target.value->source().end) - begin, value_text, path});
  }
  const std::string entry = dotted(target.missing_keys) + " = " + value_text;
  // Alternatives the new value replaces.
  const std::vector<std::string_view> replaced =
      target.missing_keys.size() == 1 ? keys_replaced_by(target.schema) : std::vector<std::string_view>{};
  const auto is_replaced = [&](std::string_view key) {
    return std::find(replaced.begin(), replaced.end(), key) != replaced.end();
  };
  const bool replaces_any = std::any_of(target.table->begin(), target.table->end(),
                                        [&](const auto& item) { return is_replaced(item.first.str()); });
  if (replaces_any && target.table->is_inline()) {
    // Rewritten whole: the kept entries as written, then the new one.
    std::string rewritten = "{ ";
    for (const auto& [key, value] : *target.table) {
      if (is_replaced(key.str())) continue;
      const std::size_t begin = offset_of(text, key.source().begin);
      rewritten += text.substr(begin, offset_of(text, value.source().end) - begin) + ", ";
    }
    const std::size_t begin = offset_of(text, target.table->source().begin);
    edits.push_back(
        {begin, offset_of(text, target.table->source().end) - begin, rewritten + entry + " }", path});
    return;
  }
  if (replaces_any) {
    for (const auto& [key, value] : *target.table) {
      if (!is_replaced(key.str())) continue;
      const std::size_t key_begin = offset_of(text, key.source().begin);
      const std::size_t newline = key_begin == 0 ? std::string::npos : text.rfind('\n', key_begin - 1);
      const std::size_t begin = newline == std::string::npos ? 0 : newline + 1;
      edits.push_back({begin, offset_of(text, value.source().end) - begin, "", path});
    }
  }
  if (target.value != nullptr) return;

  if (target.table == &root) {
    edits.push_back({0, 0, entry + "\n", path});
  } else if (target.table->is_inline()) {
    const std::size_t close = offset_of(text, target.table->source().end) - 1;
    edits.push_back({close, 0, (target.table->empty() ? " " : ", ") + entry + " ", path});
  } else {
    const std::size_t header = offset_of(text, target.table->source().begin);
    const std::size_t line_end = text.find('\n', header);
    edits.push_back({line_end == std::string::npos ? text.size() : line_end + 1, 0,
                     std::string(line_end == std::string::npos ? "\n" : "") + entry + "\n", path});
  }
}

std::string apply_edits(const std::string& text, std::vector<TextEdit>& edits) {
  // Insertions before removals at the same offset.
  std::stable_sort(edits.begin(), edits.end(), [](const TextEdit& a, const TextEdit& b) {
    return a.offset != b.offset ? a.offset < b.offset : a.removed < b.removed;
  });
  std::string result;
  std::size_t at = 0;
  for (const TextEdit& edit : edits) {
    result.append(text, at, edit.offset - at);
    result += edit.inserted;
    at = edit.offset + edit.removed;
  }
  result.append(text, at, std::string::npos);
  return result;
}

/// True if `node` holds exactly `values` (a number, or an array of them).
bool holds(const toml::node* node, std::span<const double> values) {
  if (node == nullptr) return false;
  if (values.size() == 1) return node->value<double>() == values[0];
  const toml::array* array = node->as_array();
  if (array == nullptr || array->size() != values.size()) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if ((*array)[i].value<double>() != values[i]) return false;
  }
  return true;
}

/// The overridden text of a case, and how to map positions in it back to the file.
struct OverriddenText {
  std::string text;
  std::vector<TextEdit> edits;  ///< sorted by offset in the original text
};

OverriddenText override_text(const std::string& file, const std::string& text,
                             std::span<const CaseOverride> overrides) {
  OverriddenText result{text, {}};
  if (overrides.empty()) return result;
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error&) {
    return result;  // the parser reports the malformed TOML itself
  }
  std::set<std::string> seen;
  for (const CaseOverride& entry : overrides) {
    if (!seen.insert(entry.key_path).second) {
      throw InputError(file, 0, 0, entry.key_path, "cannot override: the key is overridden twice");
    }
    for (double value : entry.values) {
      if (!std::isfinite(value))
        throw InputError(file, 0, 0, entry.key_path, "cannot override: non-finite value");
    }
    const OverrideTarget target = resolve_override(root, file, entry.key_path, entry.values.size());
    plan_override(text, root, target, entry.key_path, entry.values, result.edits);
  }
  result.text = apply_edits(text, result.edits);

  // The edits must say what they mean: the new text has every override where it was asked for.
  const auto unapplied = [&](const std::string& key_path, const std::string& why) {
    return InputError(file, 0, 0, key_path,
                      "cannot override: this file's layout does not take the key (" + why +
                          "); write the key into the file, then override it");
  };
  toml::table check;
  try {
    check = toml::parse(result.text, file);
  } catch (const toml::parse_error& error) {
    throw unapplied(overrides.front().key_path, std::string(error.description()));
  }
  for (const CaseOverride& entry : overrides) {
    const OverrideTarget landed = resolve_override(check, file, entry.key_path, entry.values.size());
    if (!holds(landed.value, entry.values)) throw unapplied(entry.key_path, "the value did not land there");
    for (std::string_view key : keys_replaced_by(landed.schema)) {
      if (landed.table->contains(key)) throw unapplied(entry.key_path, std::string(key) + " is still there");
    }
  }
  return result;
}

/// `error` with its position mapped from the overridden text back to the case file, naming the override
/// when the position lies in a value an override wrote.
InputError map_error(const InputError& error, const OverriddenText& overridden, const std::string& original) {
  if (overridden.edits.empty() || error.line <= 0) return error;
  const std::size_t position =
      offset_of(overridden.text, {static_cast<toml::source_index>(error.line),
                                  static_cast<toml::source_index>(std::max(error.column, 1))});
  std::ptrdiff_t shift = 0;
  std::size_t original_offset = position;
  std::string set_by;
  for (const TextEdit& edit : overridden.edits) {
    const auto start = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(edit.offset) + shift);
    if (position < start) break;
    if (position < start + edit.inserted.size()) {
      original_offset = edit.offset;
      set_by = edit.key_path;
      shift = 0;
      break;
    }
    shift += static_cast<std::ptrdiff_t>(edit.inserted.size()) - static_cast<std::ptrdiff_t>(edit.removed);
  }
  if (set_by.empty())
    original_offset = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(position) - shift);
  const int line = 1 + static_cast<int>(std::count(
                           original.begin(), original.begin() + static_cast<long>(original_offset), '\n'));
  const std::size_t newline =
      original_offset == 0 ? std::string::npos : original.rfind('\n', original_offset - 1);
  const std::size_t line_start = newline == std::string::npos ? 0 : newline + 1;
  const int column = error.column <= 0 ? 0 : static_cast<int>(original_offset - line_start) + 1;
  return InputError(
      error.file, line, column, error.key,
      set_by.empty() ? error.message : error.message + " (value set by the override " + set_by + ")");
}

// ---- collisions ----

/// [m/s^2] standard gravity (CGPM 1901), for the default restitution threshold.
constexpr double kStandardGravity_m_s2 = 9.80665;
/// [1] default collision.max_interpenetration_m in skins (collision.skin_m).
constexpr double kInterpenetrationPerSkin = 4.0;

engine::CollisionSpec read_collision(const std::optional<ConfigTable>& table, double dt_s) {
  engine::CollisionSpec spec;
  // Default threshold 2 g dt: an approach no faster than what gravity (or drag) adds over about two steps
  // is a resting contact, which does not bounce (collision.md §1.4: Bullet, Jolt, Box2D thresholds).
  spec.contact.restitution_threshold_m_s = 2.0 * kStandardGravity_m_s2 * dt_s;
  spec.max_interpenetration_m = kInterpenetrationPerSkin * spec.contact.skin_m;
  if (!table) return spec;
  engine::ContactSettings& contact = spec.contact;
  const Interval unit = Interval::closed(0.0, 1.0);
  const Interval positive = Interval::positive();
  spec.enabled = table->boolean_or("enabled", spec.enabled);
  contact.restitution = table->number_or("restitution", contact.restitution, unit);
  contact.friction = table->number_or("friction", contact.friction, Interval::non_negative());
  contact.max_iterations =
      static_cast<int>(table->integer_or("iterations", contact.max_iterations, 1, 100000));
  contact.tolerance = table->number_or("tolerance", contact.tolerance, positive);
  contact.stabilisation = table->choice_or("stabilisation", 0, {"split_impulse", "baumgarte"}) == 0
                              ? engine::ContactSettings::Stabilisation::split_impulse
                              : engine::ContactSettings::Stabilisation::baumgarte;
  contact.baumgarte_beta = table->number_or("baumgarte_beta", contact.baumgarte_beta, unit);
  contact.split_impulse_beta = table->number_or("split_impulse_beta", contact.split_impulse_beta, unit);
  contact.slop_m = table->number_or("slop_m", contact.slop_m, Interval::non_negative());
  contact.margin_m = table->number_or("margin_m", contact.margin_m, positive);
  contact.skin_m = table->number_or("skin_m", contact.skin_m, positive);
  contact.restitution_threshold_m_s = table->number_or(
      "restitution_threshold_m_s", contact.restitution_threshold_m_s, Interval::non_negative());
  contact.max_contacts = static_cast<std::size_t>(
      table->integer_or("max_contacts", static_cast<std::int64_t>(contact.max_contacts), 1, 100'000'000));
  contact.max_candidates = static_cast<std::size_t>(table->integer_or(
      "max_candidates", static_cast<std::int64_t>(contact.max_candidates), 1, 1'000'000'000));
  if (!(contact.skin_m < contact.margin_m)) {
    throw table->error(table->contains("skin_m") ? "skin_m" : "margin_m",
                       "skin_m (" + format_number(contact.skin_m) + " m) must be below margin_m (" +
                           format_number(contact.margin_m) + " m)");
  }
  // Default: a few skins deep, well past what a resolved contact leaves (at most the skin once triangles
  // cross) and far below the decimetres of a body passing through another (issue 21).
  spec.max_interpenetration_m = table->number_or(
      "max_interpenetration_m", kInterpenetrationPerSkin * contact.skin_m, Interval::positive());
  if (!(spec.max_interpenetration_m >= contact.skin_m)) {
    throw table->error(table->contains("max_interpenetration_m") ? "max_interpenetration_m" : "skin_m",
                       "max_interpenetration_m (" + format_number(spec.max_interpenetration_m) +
                           " m) must not be below skin_m (" + format_number(contact.skin_m) +
                           " m): a resolved contact may leave the bodies a skin deep");
  }
  return spec;
}

// ---- the whole case ----

fs::path find_materials_file(const ConfigTable& root, const fs::path& case_dir) {
  if (const auto named = root.optional_string("materials_file")) {
    const fs::path path = resolve(case_dir, *named);
    require_regular_file(root, "materials_file", path);
    return path;
  }
  std::error_code error;
  for (fs::path dir = fs::absolute(case_dir, error).lexically_normal();; dir = dir.parent_path()) {
    const fs::path candidate = dir / "materials.toml";
    if (fs::is_regular_file(candidate, error)) return candidate;
    if (dir == dir.parent_path()) break;
  }
  throw root.error("materials_file",
                   "not given, and no materials.toml in the case file's folder or its parents");
}

engine::CaseSpec parse_case(ConfigDocument& document, const fs::path& case_file) {
  const fs::path case_dir = case_file.has_parent_path() ? case_file.parent_path() : fs::path(".");
  document.use_schema(case_schema());  // every look-up below is of a schema key, read as its kind
  const ConfigTable root = document.root();
  engine::CaseSpec spec;
  spec.name = root.string("name");
  spec.source_text = document.text();
  spec.source_path = case_file.string();
  const MaterialLibrary materials = load_materials(find_materials_file(root, case_dir));

  std::vector<ComponentInput> components;
  std::map<std::string, int> first_line_by_name;
  for (const ConfigTable& table : root.table_array("component")) {
    components.push_back(read_component(table, materials, case_dir));
    const int line = table.location("name").first;
    const auto [entry, inserted] = first_line_by_name.emplace(components.back().name, line);
    if (!inserted) {
      throw table.error(
          "name", "duplicate component name (first used on line " + std::to_string(entry->second) + ")");
    }
  }

  AssemblyInput assembly_input;
  for (std::size_t c = 0; c < components.size(); ++c) {
    assembly_input.component_index.emplace(components[c].name, c);
    assembly_input.component_names.push_back(components[c].name);
  }
  const AssemblyTables assembly_tables = read_assembly(root, assembly_input, spec);

  const ConfigTable initial = root.table("initial");
  spec.initial = read_initial(initial);
  EnvironmentInput environment = read_environment(root.optional_table("environment"), case_dir);
  EngineInput engine_input = read_engine(root.optional_table("engine"), case_dir);

  spec.collision = read_collision(root.optional_table("collision"), engine_input.spec.dt_s);
  const ConfigTable termination = root.table("termination");
  spec.termination.altitude_m = termination.number("altitude_km", Interval::closed(0.0, 1000.0)) * 1e3;
  spec.termination.time_s = termination.number("time_s", Interval::positive());
  if (!(spec.initial.altitude_m > spec.termination.altitude_m)) {
    throw initial.error("altitude_km", "the start (" + format_number(spec.initial.altitude_m / 1e3) +
                                           " km) must be above termination.altitude_km (" +
                                           format_number(spec.termination.altitude_m / 1e3) + " km)");
  }
  const std::optional<ConfigTable> output = root.optional_table("output");
  if (output)
    spec.output.interval_s = output->number_or("interval_s", spec.output.interval_s, Interval::positive());
  // Sizes decided by the file are bounded here, before a run can spin or grow towards out-of-memory.
  const double samples = spec.termination.time_s / spec.output.interval_s;
  if (samples > kMaxSamplesPerBody) {
    const std::string message = "termination.time_s / output.interval_s = " + format_number(samples) +
                                " samples per body, above the " + format_number(kMaxSamplesPerBody) +
                                " a run records (each body's time series is held in memory until the run "
                                "file is written); raise output.interval_s";
    if (output && output->contains("interval_s")) throw output->error("interval_s", message);
    throw termination.error("time_s", message);
  }
  if (const std::optional<ConfigTable> engine_table = root.optional_table("engine")) {
    const engine::EngineSettings& settings = engine_input.spec;
    if (settings.integrator == engine::Integrator::rk4 && settings.dt_s < settings.dt_min_s)
      throw engine_table->error("dt_s", "the rk4 step (" + format_number(settings.dt_s) +
                                            " s) is below engine.dt_min_s (" +
                                            format_number(settings.dt_min_s) + " s); raise dt_s");
    const double rk4_steps = spec.termination.time_s / settings.dt_s;
    if (settings.integrator == engine::Integrator::rk4 && rk4_steps > static_cast<double>(settings.max_steps))
      throw engine_table->error("dt_s", "termination.time_s / dt_s = " + format_number(rk4_steps) +
                                            " rk4 steps, above engine.max_steps (" +
                                            format_number(static_cast<double>(settings.max_steps)) +
                                            "); raise dt_s or max_steps");
  }

  // Every key is known before any mesh or table file is read: a typo is reported first, and fast.
  document.reject_unread_keys();

  for (const ComponentInput& input : components) spec.components.push_back(build_component(input));
  check_assembly(spec, assembly_tables, root, components);
  if (environment.atmosphere_table) {
    require_regular_file(*environment.atmosphere_table, "table", environment.atmosphere_file);
    try {
      environment.spec.atmosphere_table = load_atmosphere_csv(environment.atmosphere_file);
    } catch (const InputError& error) {
      throw environment.atmosphere_table->error("table", error.what());
    }
    // A run starting above the table would fly on extrapolated densities from its first step.
    const std::vector<engine::AtmosphereRow>& rows = environment.spec.atmosphere_table;
    const double top_m = rows.back().altitude_m;
    if (spec.initial.altitude_m > top_m)
      throw environment.atmosphere_table->error(
          "table",
          environment.atmosphere_file.string() + " covers " + format_number(rows.front().altitude_m / 1e3) +
              " to " + format_number(top_m / 1e3) + " km; the entry at " +
              format_number(spec.initial.altitude_m / 1e3) + " km (initial.altitude_km) is " +
              format_number((spec.initial.altitude_m - top_m) / 1e3) +
              " km above its top, where the density would be extrapolated; extend the table up to the "
              "entry altitude or start lower");
  }
  spec.environment = std::move(environment.spec);
  if (engine_input.cd_table) engine_input.spec.point_mass->cd_table = read_cd_table(*engine_input.cd_table);
  spec.engine = std::move(engine_input.spec);
  return spec;
}

}  // namespace

InputRedirect::InputRedirect(std::map<fs::path, fs::path> copies)
    : copies_(std::move(copies)), outer_(innermost_redirect) {
  innermost_redirect = this;
}

InputRedirect::~InputRedirect() {
  innermost_redirect = outer_;
}

fs::path InputRedirect::apply(const fs::path& path) {
  if (innermost_redirect == nullptr) return path;
  const auto found = innermost_redirect->copies_.find(path);
  return found == innermost_redirect->copies_.end() ? path : found->second;
}

engine::CaseSpec load_case(const fs::path& case_file, std::span<const CaseOverride> overrides) {
  const auto document = ConfigDocument::load(case_file.string());
  if (overrides.empty()) return parse_case(*document, case_file);
  const OverriddenText overridden = override_text(case_file.string(), document->text(), overrides);
  try {
    ConfigDocument changed(case_file.string(), overridden.text);
    return parse_case(changed, case_file);
  } catch (const InputError& error) {
    if (error.file != case_file.string()) throw;
    throw map_error(error, overridden, document->text());
  }
}

void validate_override_target(const fs::path& case_file, std::string_view key_path, std::size_t width) {
  const auto document = ConfigDocument::load(case_file.string());
  const toml::table root = toml::parse(document->text(), case_file.string());
  resolve_override(root, case_file.string(), key_path, width);
  // Any numbers prove the layout takes the key; the values themselves are checked when a run loads them.
  const CaseOverride probe{std::string(key_path), std::vector<double>(width, 1.0)};
  override_text(case_file.string(), document->text(), std::span(&probe, 1));
}

std::vector<std::string> keys_looked_up(const fs::path& case_file) {
  const auto document = ConfigDocument::load(case_file.string());
  parse_case(*document, case_file);
  return {document->keys_looked_up().begin(), document->keys_looked_up().end()};
}

std::vector<std::string> case_keys() {
  std::vector<std::string> keys;
  for (const SchemaKey& key : case_schema()) keys.emplace_back(key.path);
  return keys;
}

}  // namespace breakup::io
