// `breakup aero CASE ...`: point evaluations and sweeps of the panel method, for aerodynamic databases.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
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

/// One point of the aerodynamic database: the model's first body at a flow condition.
struct AeroPoint {
  double altitude_m, speed_m_s, alpha_rad, beta_rad, wall_temperature_K;
};

struct AeroEvaluation {
  engine::AeroResult result;
  engine::GasState gas;  ///< the freestream it used
  double reference_area_m2 = 0.0;
  double cd = 0.0;
  std::string regime;
  engine::PanelField field;
};

const char* regime_name(engine::FlowRegime regime) {
  switch (regime) {
    case engine::FlowRegime::continuum:
      return "continuum";
    case engine::FlowRegime::transitional:
      return "transitional";
    case engine::FlowRegime::free_molecular:
      return "free_molecular";
  }
  return "unknown";
}

/// Embree reported an error (engine::ShadowScene::first_error): the command fails (kExitRunFailed).
struct ShadowingFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

AeroEvaluation evaluate_point(const engine::Model& model, engine::Workspace& workspace,
                              const AeroPoint& point, bool with_field) {
  const engine::BodyModel& body = model.bodies.front();
  // Body velocity relative to the air in body axes (x forward, alpha about -y... standard aircraft
  // convention).
  const engine::Vec3 v_body_B =
      point.speed_m_s * engine::Vec3(std::cos(point.alpha_rad) * std::cos(point.beta_rad),
                                     std::sin(point.beta_rad),
                                     std::sin(point.alpha_rad) * std::cos(point.beta_rad));
  const engine::Vec3 v_air_B = -v_body_B;
  std::vector<std::uint8_t> shadowed(body.panels_B.area_m2.size(), 0);
  if (model.engine.aero.shadowing) {
    workspace.shadow_scene().compute_shadowed(0, body.panels_B, v_air_B.normalized(), shadowed);
    // A device or scene error leaves every panel unshadowed: no loads are given from that.
    if (const std::string_view error = workspace.shadow_scene().first_error(); !error.empty())
      throw ShadowingFailed("flow shadowing failed: " + std::string(error) +
                            " (engine.shadowing = false evaluates without Embree)");
  }
  AeroEvaluation evaluation;
  const engine::AeroInput input{
      .gas = model.atmosphere.at(point.altitude_m, model.environment.density_factor),
      .v_air_B_m_s = v_air_B,
      .wall_temperature_K = point.wall_temperature_K,
      .reference_length_m = body.reference_length_m,
      .nose_radius_m = body.nose_radius_m,
      .center_of_mass_B_m = engine::Vec3::Zero(),
      .heat_bridge_ends = &body.heat_bridge_ends};
  evaluation.gas = input.gas;
  engine::evaluate_aerothermo(body.aero_panels_B, shadowed, input, model.engine.aero, evaluation.result,
                              with_field ? &evaluation.field : nullptr);
  // Reference area: the visible frontal area (windward, unshadowed panels projected on the flow-normal
  // plane).
  const engine::Vec3 flow_dir = v_air_B.normalized();
  for (std::size_t i = 0; i < shadowed.size(); ++i) {
    const double facing = -body.panels_B.normal[i].dot(flow_dir);
    if (facing > 0.0 && shadowed[i] == 0) evaluation.reference_area_m2 += facing * body.panels_B.area_m2[i];
  }
  const double drag_N = evaluation.result.force_B_N.dot(flow_dir);
  evaluation.cd = drag_N / (evaluation.result.dynamic_pressure_Pa * evaluation.reference_area_m2);
  evaluation.regime = regime_name(evaluation.result.regime);
  return evaluation;
}

int aero(const std::vector<std::string>& args) {
  po::options_description options("breakup aero options");
  std::string case_file, sweep_file, vtk_file, output_file;
  double altitude_km = std::nan(""), speed = std::nan(""), alpha_deg = 0.0, beta_deg = 0.0;
  double wall_temperature_K = std::nan("");
  bool json_output = false, force = false;
  options.add_options()("case", po::value(&case_file)->required(), "case file (TOML)")(
      "altitude-km", po::value(&altitude_km), "geometric altitude [km]")("velocity-m-s", po::value(&speed),
                                                                         "speed relative to the air [m/s]")(
      "alpha-deg", po::value(&alpha_deg), "angle of attack [deg] (default 0)")(
      "beta-deg", po::value(&beta_deg), "sideslip angle [deg] (default 0)")(
      "wall-temperature-K", po::value(&wall_temperature_K),
      "wall temperature [K] (default: initial.temperature_K)")("json", po::bool_switch(&json_output),
                                                               "print one JSON object (SI units)")(
      "sweep", po::value(&sweep_file),
      "CSV of conditions: altitude_km,velocity_m_s[,alpha_deg,beta_deg,wall_temperature_K]")(
      "output,o", po::value(&output_file), "with --sweep: write the result table here instead of stdout")(
      "vtk", po::value(&vtk_file),
      "write the per-panel pressure, shear and heat flux as a VTK PolyData file (.vtp)")(
      "force", po::bool_switch(&force), "overwrite existing -o and --vtk files");
  po::positional_options_description positional;
  positional.add("case", 1);
  po::variables_map values;
  if (!parse_options("aero",
                     "CASE --altitude-km H --velocity-m-s V [--alpha-deg A --beta-deg B] [--json] [--vtk "
                     "FILE] [--force] | --sweep FILE.csv [-o FILE]",
                     options, positional, args, values)) {
    return kExitOk;
  }
  if (!output_file.empty()) check_output_file(output_file, force);
  if (!vtk_file.empty()) check_output_file(vtk_file, force);
  const engine::CaseSpec spec = io::load_case(case_file);
  const engine::Model model = engine::build_model(spec);
  if (model.engine.point_mass)
    throw UsageError(case_file + ": aero needs a panel model, the case uses engine.point_mass");
  engine::Workspace workspace(model);
  const double default_wall_K =
      std::isnan(wall_temperature_K) ? spec.initial.temperature_K : wall_temperature_K;

  if (!sweep_file.empty()) {
    const std::vector<io::AeroCondition> conditions =
        io::load_aero_conditions_csv(sweep_file, default_wall_K);
    std::ostringstream table;
    table << "altitude_km,velocity_m_s,alpha_deg,beta_deg,wall_temperature_K,mach,knudsen,regime,force_x_N,"
             "force_y_N,"
             "force_z_N,moment_x_Nm,moment_y_Nm,moment_z_Nm,cd,reference_area_m2,stagnation_heat_flux_W_m2,"
             "max_panel_pressure_Pa,max_panel_shear_Pa,max_panel_heat_flux_W_m2\n";
    table.precision(10);
    for (const io::AeroCondition& c : conditions) {
      const AeroEvaluation e =
          evaluate_point(model, workspace,
                         {c.altitude_km * 1000.0, c.velocity_m_s, c.alpha_deg * kRadPerDeg,
                          c.beta_deg * kRadPerDeg, c.wall_temperature_K},
                         false);
      const engine::AeroResult& r = e.result;
      table << c.altitude_km << ',' << c.velocity_m_s << ',' << c.alpha_deg << ',' << c.beta_deg << ','
            << c.wall_temperature_K << ',' << r.mach << ',' << r.knudsen << ',' << e.regime << ','
            << r.force_B_N.x() << ',' << r.force_B_N.y() << ',' << r.force_B_N.z() << ',' << r.moment_B_Nm.x()
            << ',' << r.moment_B_Nm.y() << ',' << r.moment_B_Nm.z() << ',' << e.cd << ','
            << e.reference_area_m2 << ',' << r.stagnation_heat_flux_W_m2 << ',' << r.max_panel_pressure_Pa
            << ',' << r.max_panel_shear_Pa << ',' << r.max_panel_heat_flux_W_m2 << '\n';
    }
    if (output_file.empty()) {
      std::cout << table.str();
    } else {
      io::write_text_file_atomically(output_file, table.str());
    }
    return kExitOk;
  }

  if (std::isnan(altitude_km) || std::isnan(speed)) {
    throw UsageError("breakup aero: give --altitude-km and --velocity-m-s, or --sweep FILE.csv");
  }
  if (speed <= 0.0) throw UsageError("breakup aero: --velocity-m-s must be > 0");
  const AeroEvaluation e = evaluate_point(
      model, workspace,
      {altitude_km * 1000.0, speed, alpha_deg * kRadPerDeg, beta_deg * kRadPerDeg, default_wall_K},
      !vtk_file.empty());
  const engine::AeroResult& r = e.result;
  if (!vtk_file.empty()) {
    io::write_panel_field_vtp(vtk_file, model.bodies.front().mesh_B,
                              {{"pressure_Pa", e.field.pressure_Pa},
                               {"shear_Pa", e.field.shear_Pa},
                               {"heat_flux_W_m2", e.field.heat_flux_W_m2}});
  }
  if (json_output) {
    JsonWriter json;
    json.begin_object().field("mach", r.mach).field("knudsen", r.knudsen).field("regime", e.regime);
    json.field("mean_free_path_m", e.gas.mean_free_path_m).field("viscosity_Pa_s", e.gas.viscosity_Pa_s);
    json.field("force_B_N", r.force_B_N).field("moment_B_Nm", r.moment_B_Nm).field("cd", e.cd);
    json.field("reference_area_m2", e.reference_area_m2);
    json.field("stagnation_heat_flux_W_m2", r.stagnation_heat_flux_W_m2);
    json.field("max_panel_pressure_Pa", r.max_panel_pressure_Pa)
        .field("max_panel_shear_Pa", r.max_panel_shear_Pa);
    json.field("max_panel_heat_flux_W_m2", r.max_panel_heat_flux_W_m2).end_object();
    std::cout << json.str() << "\n";
  } else {
    std::printf("Mach %.4f, Knudsen %.4g (%s)\n", r.mach, r.knudsen, e.regime.c_str());
    std::printf("mean free path %.6g m, viscosity %.6g Pa s\n", e.gas.mean_free_path_m, e.gas.viscosity_Pa_s);
    std::printf("force_B   [%.6g, %.6g, %.6g] N\nmoment_B  [%.6g, %.6g, %.6g] N m\n", r.force_B_N.x(),
                r.force_B_N.y(), r.force_B_N.z(), r.moment_B_Nm.x(), r.moment_B_Nm.y(), r.moment_B_Nm.z());
    std::printf("cd        %.6g (reference area %.6g m^2, visible frontal area)\n", e.cd,
                e.reference_area_m2);
    std::printf("stagnation heat flux %.6g W/m^2\n", r.stagnation_heat_flux_W_m2);
    std::printf("max panel pressure %.6g Pa, shear %.6g Pa, heat flux %.6g W/m^2\n", r.max_panel_pressure_Pa,
                r.max_panel_shear_Pa, r.max_panel_heat_flux_W_m2);
  }
  return kExitOk;
}

}  // namespace

int command_aero(const std::vector<std::string>& args) {
  try {
    return aero(args);
  } catch (const ShadowingFailed& error) {
    std::cerr << "error: breakup aero: " << error.what() << "\n";
    return kExitRunFailed;
  }
}

}  // namespace breakup::campaign
