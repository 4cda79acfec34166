// `breakup inspect CASE [--json]`: what an analyst checks before spending a campaign on a model.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "campaign/json.hpp"
#include "engine/engine.hpp"
#include "io/io.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

void write_mass_json(JsonWriter& json, const engine::TriangleMesh& mesh, const engine::RigidMass& mass) {
  const engine::Aabb box = engine::bounding_box(mesh);
  const engine::MassProperties properties = engine::compute_mass_properties(mesh);
  json.field("triangles", static_cast<double>(mesh.triangles.size()));
  json.field("bbox_min_m", box.min_m).field("bbox_max_m", box.max_m);
  json.field("volume_m3", properties.volume_m3).field("mass_kg", mass.mass_kg);
  json.field("center_of_mass_m", mass.center_of_mass_m).field("inertia_kg_m2", mass.inertia_kg_m2);
}

void print_mass_text(const engine::TriangleMesh& mesh, const engine::RigidMass& mass) {
  const engine::Aabb box = engine::bounding_box(mesh);
  const engine::MassProperties properties = engine::compute_mass_properties(mesh);
  const engine::Mat3& I = mass.inertia_kg_m2;
  std::printf("    triangles      %zu\n", mesh.triangles.size());
  std::printf("    bounding box   [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g] m\n", box.min_m.x(), box.min_m.y(),
              box.min_m.z(), box.max_m.x(), box.max_m.y(), box.max_m.z());
  std::printf("    volume         %.9g m^3\n", properties.volume_m3);
  std::printf("    mass           %.9g kg\n", mass.mass_kg);
  std::printf("    centre of mass [%.9g, %.9g, %.9g] m (vehicle frame)\n", mass.center_of_mass_m.x(),
              mass.center_of_mass_m.y(), mass.center_of_mass_m.z());
  std::printf("    inertia about the centre of mass, vehicle axes [kg m^2]:\n");
  for (int r = 0; r < 3; ++r) std::printf("      % .9g % .9g % .9g\n", I(r, 0), I(r, 1), I(r, 2));
}

}  // namespace

int command_inspect(const std::vector<std::string>& args) {
  po::options_description options("breakup inspect options");
  std::string case_file;
  bool json_output = false;
  options.add_options()("case", po::value(&case_file)->required(), "case file (TOML)")(
      "json", po::bool_switch(&json_output), "print one JSON object");
  po::positional_options_description positional;
  positional.add("case", 1);
  po::variables_map values;
  if (!parse_options("inspect", "CASE [--json]", options, positional, args, values)) return kExitOk;

  const engine::CaseSpec spec = io::load_case(case_file);
  const engine::Model model = engine::build_model(spec);
  JsonWriter json;
  json.begin_object().field("case", spec.name).key("components").begin_array();
  if (!json_output) std::printf("case %s (%s)\ncomponents\n", spec.name.c_str(), spec.source_path.c_str());
  for (const engine::ComponentSpec& component : spec.components) {
    const engine::RigidMass mass =
        engine::rigid_mass(engine::compute_mass_properties(component.mesh), component.density_kg_m3);
    if (json_output) {
      json.begin_object().field("name", component.name).field("shape", component.shape_description);
      json.field("material", component.material.name).field("density_kg_m3", component.density_kg_m3);
      write_mass_json(json, component.mesh, mass);
      json.key("repairs").begin_array();
      for (const std::string& repair : component.repairs) json.value(repair);
      json.end_array().end_object();
    } else {
      std::printf("  %s: %s, material %s, density %.6g kg/m^3\n", component.name.c_str(),
                  component.shape_description.c_str(), component.material.name.c_str(),
                  component.density_kg_m3);
      print_mass_text(component.mesh, mass);
      for (const std::string& repair : component.repairs) std::printf("    repaired: %s\n", repair.c_str());
    }
  }
  json.end_array().key("bodies").begin_array();
  if (!json_output) std::printf("bodies\n");
  for (const engine::BodyModel& body : model.bodies) {
    engine::TriangleMesh mesh_vehicle = body.mesh_B;
    engine::transform_mesh(mesh_vehicle, engine::Mat3::Identity(), body.com_in_vehicle_m);
    const engine::RigidMass mass{body.mass_kg, body.com_in_vehicle_m, body.inertia_B_kg_m2};
    if (json_output) {
      json.begin_object().field("name", body.name);
      write_mass_json(json, mesh_vehicle, mass);
      json.field("reference_length_m", body.reference_length_m).field("nose_radius_m", body.nose_radius_m);
      json.end_object();
    } else {
      std::printf("  %s\n", body.name.c_str());
      print_mass_text(mesh_vehicle, mass);
      std::printf("    Knudsen length %.6g m, nose radius %.6g m\n", body.reference_length_m,
                  body.nose_radius_m);
    }
  }
  json.end_array().end_object();
  if (json_output) std::cout << json.str() << "\n";
  return kExitOk;
}

}  // namespace breakup::campaign
