#include "io/case_file.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <optional>

#include "engine/frames.hpp"
#include "engine/primitives.hpp"
#include "io/atmosphere_file.hpp"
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

/// A path from the case file, relative to the case file's folder unless absolute.
fs::path resolve(const fs::path& case_dir, const std::string& value) {
  const fs::path path(value);
  return (path.is_absolute() ? path : case_dir / path).lexically_normal();
}

void require_regular_file(const ConfigTable& table, std::string_view key, const fs::path& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw table.error(key, "file not found: " + path.string());
}

// ---- components ----

/// A component as read from the file; meshes are built after every key has been checked.
struct ComponentInput {
  ConfigTable table;
  std::string name;
  std::function<engine::TriangleMesh()> make_primitive{};  ///< empty for a mesh file
  std::string shape_description{};
  fs::path mesh_file{};
  double scale_m = 1.0;
  const engine::Material* material = nullptr;
  std::optional<double> density_kg_m3{};
  std::optional<double> mass_kg{};
  Vec3 position_m = Vec3::Zero();
  engine::Mat3 rotation = engine::Mat3::Identity();  ///< component axes -> vehicle axes
};

int segments(const ConfigTable& shape) {
  return static_cast<int>(shape.integer("segments", 3, kMaxSegments));
}

std::string with_segments(std::string text, int count) {
  return text + ", " + std::to_string(count) + " segments";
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
      const int count = segments(shape);
      input.make_primitive = [=] { return engine::make_cylinder(radius_m, length_m, count); };
      input.shape_description = with_segments(
          "cylinder radius " + format_number(radius_m) + " m, length " + format_number(length_m) + " m",
          count);
      return;
    }
    case 3: {
      const double outer_m = shape.number("outer_radius_m", positive);
      const double inner_m = shape.number("inner_radius_m", Interval{0.0, outer_m, true, true});
      const double length_m = shape.number("length_m", positive);
      const int count = segments(shape);
      input.make_primitive = [=] { return engine::make_hollow_cylinder(outer_m, inner_m, length_m, count); };
      input.shape_description =
          with_segments("hollow cylinder radii " + format_number(outer_m) + " / " + format_number(inner_m) +
                            " m, length " + format_number(length_m) + " m",
                        count);
      return;
    }
    case 4: {
      const double start_m = shape.number("radius_start_m", Interval::non_negative());
      const double end_m = shape.number("radius_end_m", Interval::non_negative());
      if (start_m == 0.0 && end_m == 0.0) throw shape.error("radius_end_m", "both frustum radii are 0");
      const double length_m = shape.number("length_m", positive);
      const int count = segments(shape);
      input.make_primitive = [=] { return engine::make_frustum(start_m, end_m, length_m, count); };
      input.shape_description =
          with_segments("frustum radii " + format_number(start_m) + " -> " + format_number(end_m) +
                            " m, length " + format_number(length_m) + " m",
                        count);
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
      const int count = segments(shape);
      input.make_primitive = [=] { return engine::make_sphere_cone(nose_m, base_m, half_angle_rad, count); };
      input.shape_description = with_segments("sphere-cone nose radius " + format_number(nose_m) +
                                                  " m, base radius " + format_number(base_m) +
                                                  " m, half angle " + format_number(half_angle_deg) + " deg",
                                              count);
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

  const ConfigTable initial = root.table("initial");
  spec.initial = read_initial(initial);
  EnvironmentInput environment = read_environment(root.optional_table("environment"), case_dir);
  EngineInput engine_input = read_engine(root.optional_table("engine"), case_dir);

  const ConfigTable termination = root.table("termination");
  spec.termination.altitude_m = termination.number("altitude_km", Interval::closed(0.0, 1000.0)) * 1e3;
  spec.termination.time_s = termination.number("time_s", Interval::positive());
  if (!(spec.initial.altitude_m > spec.termination.altitude_m)) {
    throw initial.error("altitude_km", "the start (" + format_number(spec.initial.altitude_m / 1e3) +
                                           " km) must be above termination.altitude_km (" +
                                           format_number(spec.termination.altitude_m / 1e3) + " km)");
  }
  if (const auto output = root.optional_table("output")) {
    spec.output.interval_s = output->number_or("interval_s", spec.output.interval_s, Interval::positive());
  }

  // Every key is known before any mesh or table file is read: a typo is reported first, and fast.
  document.reject_unread_keys();

  for (const ComponentInput& input : components) spec.components.push_back(build_component(input));
  if (environment.atmosphere_table) {
    require_regular_file(*environment.atmosphere_table, "table", environment.atmosphere_file);
    try {
      environment.spec.atmosphere_table = load_atmosphere_csv(environment.atmosphere_file);
    } catch (const AtmosphereFileError& error) {
      throw environment.atmosphere_table->error("table", error.what());
    }
  }
  spec.environment = std::move(environment.spec);
  if (engine_input.cd_table) engine_input.spec.point_mass->cd_table = read_cd_table(*engine_input.cd_table);
  spec.engine = std::move(engine_input.spec);
  return spec;
}

}  // namespace

engine::CaseSpec load_case(const fs::path& case_file) {
  const auto document = ConfigDocument::load(case_file.string());
  return parse_case(*document, case_file);
}

std::vector<std::string> keys_looked_up(const fs::path& case_file) {
  const auto document = ConfigDocument::load(case_file.string());
  parse_case(*document, case_file);
  return {document->keys_looked_up().begin(), document->keys_looked_up().end()};
}

std::vector<std::string> case_keys() {
  return {
      "name",
      "materials_file",
      "component",
      "component[].name",
      "component[].shape",
      "component[].shape.type",
      "component[].shape.size_m",
      "component[].shape.wall_thickness_m",
      "component[].shape.open_face",
      "component[].shape.radius_m",
      "component[].shape.length_m",
      "component[].shape.segments",
      "component[].shape.outer_radius_m",
      "component[].shape.inner_radius_m",
      "component[].shape.radius_start_m",
      "component[].shape.radius_end_m",
      "component[].shape.subdivisions",
      "component[].shape.nose_radius_m",
      "component[].shape.base_radius_m",
      "component[].shape.half_angle_deg",
      "component[].mesh",
      "component[].scale_m",
      "component[].material",
      "component[].density_kg_m3",
      "component[].mass_kg",
      "component[].position_m",
      "component[].orientation_deg",
      "initial",
      "initial.altitude_km",
      "initial.latitude_deg",
      "initial.longitude_deg",
      "initial.velocity_m_s",
      "initial.flight_path_angle_deg",
      "initial.heading_deg",
      "initial.attitude",
      "initial.attitude.roll_deg",
      "initial.attitude.pitch_deg",
      "initial.attitude.yaw_deg",
      "initial.attitude.quaternion_wxyz",
      "initial.angular_velocity_deg_s",
      "initial.temperature_K",
      "environment",
      "environment.atmosphere",
      "environment.atmosphere.table",
      "environment.density_factor",
      "environment.gravity",
      "engine",
      "engine.integrator",
      "engine.rtol",
      "engine.atol",
      "engine.dt_s",
      "engine.dt_min_s",
      "engine.dt_max_s",
      "engine.event_tolerance_m",
      "engine.max_steps",
      "engine.heat_flux_model",
      "engine.knudsen_continuum",
      "engine.knudsen_free_molecular",
      "engine.knudsen_continuum_heat",
      "engine.accommodation_normal",
      "engine.accommodation_tangential",
      "engine.accommodation_thermal",
      "engine.lees_floor",
      "engine.shadowing",
      "engine.nose_radius_m",
      "engine.point_mass",
      "engine.point_mass.reference_area_m2",
      "engine.point_mass.cd",
      "engine.point_mass.cd_table",
      "engine.point_mass.table_variable",
      "termination",
      "termination.altitude_km",
      "termination.time_s",
      "output",
      "output.interval_s",
  };
}

}  // namespace breakup::io
