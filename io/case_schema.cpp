#include "io/case_schema.hpp"

#include <algorithm>

namespace breakup::io {

namespace {

using K = KeyKind;

/// The case file, in the order the reader meets the keys.
constexpr SchemaKey kCaseSchema[] = {
    {"name", K::string},
    {"materials_file", K::string},
    {.path = "component", .kind = K::table_array, .element_name = "name"},
    {"component[].name", K::string},
    {"component[].shape", K::table},
    {"component[].shape.type", K::string},
    {"component[].shape.size_m", K::vector3},
    {"component[].shape.wall_thickness_m", K::number},
    {"component[].shape.open_face", K::string},
    {"component[].shape.radius_m", K::number},
    {"component[].shape.length_m", K::number},
    {"component[].shape.segments", K::integer},
    {"component[].shape.collision_segments", K::integer},
    {"component[].shape.outer_radius_m", K::number},
    {"component[].shape.inner_radius_m", K::number},
    {"component[].shape.radius_start_m", K::number},
    {"component[].shape.radius_end_m", K::number},
    {"component[].shape.subdivisions", K::integer},
    {"component[].shape.nose_radius_m", K::number},
    {"component[].shape.base_radius_m", K::number},
    {"component[].shape.half_angle_deg", K::number},
    {"component[].mesh", K::string},
    {"component[].scale_m", K::number},
    {"component[].material", K::string},
    {.path = "component[].density_kg_m3", .kind = K::number, .replaces = {"mass_kg"}},
    {.path = "component[].mass_kg", .kind = K::number, .replaces = {"density_kg_m3"}},
    {"component[].position_m", K::vector3},
    {"component[].orientation_deg", K::vector3},
    {"initial", K::table},
    {"initial.altitude_km", K::number},
    {"initial.latitude_deg", K::number},
    {"initial.longitude_deg", K::number},
    {"initial.velocity_m_s", K::number},
    {"initial.flight_path_angle_deg", K::number},
    {"initial.heading_deg", K::number},
    {"initial.attitude", K::table},
    {"initial.attitude.roll_deg", K::number},
    {"initial.attitude.pitch_deg", K::number},
    {"initial.attitude.yaw_deg", K::number},
    {.path = "initial.attitude.quaternion_wxyz",
     .kind = K::vector4,
     .replaces = {"roll_deg", "pitch_deg", "yaw_deg"}},
    {"initial.angular_velocity_deg_s", K::vector3},
    {"initial.temperature_K", K::number},
    {"environment", K::table},
    {"environment.atmosphere", K::string_or_table},
    {"environment.atmosphere.table", K::string},
    {"environment.density_factor", K::number},
    {"environment.gravity", K::string},
    {"engine", K::table},
    {"engine.integrator", K::string},
    {"engine.rtol", K::number},
    {"engine.atol", K::number},
    {"engine.dt_s", K::number},
    {"engine.dt_min_s", K::number},
    {"engine.dt_max_s", K::number},
    {"engine.event_tolerance_m", K::number},
    {"engine.max_steps", K::integer},
    {"engine.heat_flux_model", K::string},
    {"engine.mean_free_path_model", K::string},
    {"engine.viscosity_model", K::string},
    {"engine.heat_flux_bridge_ends", K::string},
    {"engine.heat_flux_bridge_variable", K::string},
    {"engine.knudsen_continuum", K::number},
    {"engine.knudsen_free_molecular", K::number},
    {"engine.knudsen_continuum_heat", K::number},
    {"engine.accommodation_normal", K::number},
    {"engine.accommodation_tangential", K::number},
    {"engine.accommodation_thermal", K::number},
    {"engine.lees_floor", K::number},
    {"engine.shadowing", K::boolean},
    {"engine.rotational_damping", K::boolean},
    {"engine.nose_radius_m", K::number},
    {"engine.point_mass", K::table},
    {"engine.point_mass.reference_area_m2", K::number},
    {"engine.point_mass.cd", K::number},
    {"engine.point_mass.cd_table", K::string},
    {"engine.point_mass.table_variable", K::string},
    {.path = "joint", .kind = K::table_array, .element_name = "name"},
    {"joint[].name", K::string},
    {"joint[].components", K::string_array},
    {"joint[].trigger", K::string_or_table},
    {"joint[].trigger.altitude_km", K::number},
    {"joint[].trigger.time_s", K::number},
    {"joint[].trigger.temperature_K", K::number},
    {"joint[].trigger.component", K::string},
    {.path = "release", .kind = K::table_array, .element_name = "component"},
    {"release[].component", K::string},
    {"release[].hosts", K::string_array},
    {"release[].trigger", K::string_or_table},
    {"release[].trigger.altitude_km", K::number},
    {"release[].trigger.time_s", K::number},
    {"release[].trigger.temperature_K", K::number},
    {"release[].trigger.component", K::string},
    {.path = "body_name", .kind = K::table_array, .element_name = "name"},
    {"body_name[].name", K::string},
    {"body_name[].contains", K::string},
    {"assembly", K::table},
    {"assembly.overlap_tolerance_m", K::number},
    {"collision", K::table},
    {"collision.enabled", K::boolean},
    {"collision.restitution", K::number},
    {"collision.friction", K::number},
    {"collision.iterations", K::integer},
    {"collision.tolerance", K::number},
    {"collision.stabilisation", K::string},
    {"collision.baumgarte_beta", K::number},
    {"collision.split_impulse_beta", K::number},
    {"collision.slop_m", K::number},
    {"collision.margin_m", K::number},
    {"collision.skin_m", K::number},
    {"collision.max_interpenetration_m", K::number},
    {"collision.restitution_threshold_m_s", K::number},
    {"collision.max_contacts", K::integer},
    {"collision.max_candidates", K::integer},
    {"termination", K::table},
    {"termination.altitude_km", K::number},
    {"termination.time_s", K::number},
    {"output", K::table},
    {"output.interval_s", K::number},
};

/// The material library.
constexpr SchemaKey kMaterialSchema[] = {
    {"<material>", K::table},
    {"<material>.density_kg_m3", K::number},
    {"<material>.cp_J_kgK_by_K", K::pairs},
    {"<material>.emissivity_by_K", K::pairs},
    {"<material>.melt_temperature_K", K::number},
    {"<material>.latent_heat_J_kg", K::number},
};

constexpr const SchemaKey* find_in(std::span<const SchemaKey> schema, std::string_view path) {
  for (const SchemaKey& key : schema) {
    if (key.path == path) return &key;
  }
  return nullptr;
}

/// The path of the table holding `path` ("component[].shape" for "component[].shape.type", "component"
/// for "component[].name"), empty at the top level.
constexpr std::string_view parent_of(std::string_view path) {
  const std::size_t dot = path.rfind('.');
  if (dot == std::string_view::npos) return {};
  std::string_view parent = path.substr(0, dot);
  if (parent.ends_with("[]")) parent.remove_suffix(2);
  return parent;
}

/// True if `schema` has the key prefix + separator + name, of `kind`.
constexpr bool is_child(std::span<const SchemaKey> schema, std::string_view prefix,
                        std::string_view separator, std::string_view name, KeyKind kind) {
  for (const SchemaKey& other : schema) {
    std::string_view rest = other.path;
    if (!rest.starts_with(prefix)) continue;
    rest.remove_prefix(prefix.size());
    if (!rest.starts_with(separator)) continue;
    rest.remove_prefix(separator.size());
    if (rest == name && other.kind == kind) return true;
  }
  return false;
}

/// The rules every schema row keeps; a row that breaks one fails the build.
constexpr bool well_formed(std::span<const SchemaKey> schema) {
  for (std::size_t i = 0; i < schema.size(); ++i) {
    const SchemaKey& key = schema[i];
    if (key.path.empty()) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (schema[j].path == key.path) return false;  // listed twice
    }
    // A key sits in a table of the schema: a section, an inline table or an array-of-tables element.
    const std::string_view parent = parent_of(key.path);
    if (!parent.empty()) {
      const SchemaKey* holder = find_in(schema, parent);
      if (holder == nullptr) return false;
      const bool element = key.path.substr(parent.size()).starts_with("[]");
      if (element != (holder->kind == K::table_array)) return false;
      if (!element && holder->kind != K::table && holder->kind != K::string_or_table) return false;
    }
    // A unit in the name is a number's unit.
    if (!unit_of(key.path).empty() && numeric_width(key.kind) == 0 && key.kind != K::pairs) return false;
    // An array of tables is addressed by a string key of its elements; nothing else is.
    if ((key.kind == K::table_array) != !key.element_name.empty()) return false;
    if (key.kind == K::table_array && !is_child(schema, key.path, "[].", key.element_name, K::string))
      return false;
    // An override replaces sibling keys of its own table, and only a numeric key is overridden.
    const std::string_view table = key.path.substr(0, key.path.rfind('.') + 1);  // "initial.attitude."
    for (const std::string_view& replaced : key.replaces) {  // by reference: GCC 12 rejects a copy here
      if (replaced.empty()) continue;
      if (numeric_width(key.kind) == 0 || !is_child(schema, table, "", replaced, K::number)) return false;
    }
  }
  return true;
}

static_assert(well_formed(kCaseSchema), "io/case_schema.cpp: a case-schema row breaks a rule of well_formed");
static_assert(well_formed(kMaterialSchema), "io/case_schema.cpp: a material-schema row breaks a rule");

}  // namespace

std::span<const SchemaKey> case_schema() {
  return kCaseSchema;
}

std::span<const SchemaKey> material_schema() {
  return kMaterialSchema;
}

const SchemaKey* find_key(std::span<const SchemaKey> schema, std::string_view path) {
  return find_in(schema, path);
}

}  // namespace breakup::io
