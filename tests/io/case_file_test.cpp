// The case file parser: the example configs give the expected SI values, and every kind of bad input
// gives an InputError with the right file, line, column and key path.
#include "io/case_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "engine/mesh.hpp"
#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"
#include "io/config_reader.hpp"
#include "io/errors.hpp"
#include "io/materials.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

namespace fs = std::filesystem;
using engine::Vec3;
using test::fresh_temp_dir;
using test::source_dir;
using test::write_file;

constexpr double kDegree = std::numbers::pi / 180.0;

// A material library with round numbers, so the tests do not depend on configs/materials.toml.
const std::string kMaterials = R"(# test library
[test_metal]
density_kg_m3 = 2000.0
cp_J_kgK_by_K = [[300.0, 900.0], [900.0, 1200.0]]
emissivity_by_K = [[300.0, 0.5]]
melt_temperature_K = 900.0
latent_heat_J_kg = 4.0e5
)";

// The smallest valid case; bad-input tests change one line of it.
const std::string kBase = R"(name = "t"
[[component]]
name = "ball"
shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 }
material = "test_metal"
[initial]
altitude_km = 120.0
latitude_deg = 10.0
longitude_deg = 20.0
velocity_m_s = 7500.0
flight_path_angle_deg = -2.0
heading_deg = 90.0
[termination]
altitude_km = 60.0
time_s = 100.0
)";

/// Writes `text` as case.toml next to the test material library and returns its path.
fs::path write_case(const std::string& text, const std::string& tag = "case") {
  const fs::path dir = fresh_temp_dir("config_" + tag);
  write_file(dir / "materials.toml", kMaterials);
  return write_file(dir / "case.toml", text);
}

/// `text` with the first occurrence of `from` replaced by `to` (which must be there).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

/// 1-based line and column of the first occurrence of `snippet` in `text`: the oracle for error positions.
std::pair<int, int> position_of(const std::string& text, const std::string& snippet) {
  const auto at = text.find(snippet);
  EXPECT_NE(at, std::string::npos) << snippet;
  const auto line_start = text.rfind('\n', at);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  const int column = static_cast<int>(at - (line_start == std::string::npos ? 0 : line_start + 1)) + 1;
  return {line, column};
}

/// Loads `text` and returns the InputError it must raise.
InputError error_of(const std::string& text, const std::string& tag = "bad") {
  const fs::path file = write_case(text, tag);
  try {
    load_case(file);
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, file.string());
    return error;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError("", 0, 0, "", "");
}

/// Checks an error's line, key and message text; the expected line is where the test put the mistake.
void expect_error(const std::string& text, const std::string& snippet, const std::string& key,
                  const std::string& message_part) {
  const InputError error = error_of(text);
  EXPECT_EQ(error.line, position_of(text, snippet).first) << error.what();
  EXPECT_EQ(error.key, key) << error.what();
  EXPECT_NE(error.message.find(message_part), std::string::npos) << error.what();
  EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
}

// ---- the example configs ----

TEST(CaseFile, SphereExampleGivesSiValues) {
  const fs::path file = source_dir() / "configs/examples/sphere.toml";
  const engine::CaseSpec spec = load_case(file);
  EXPECT_EQ(spec.name, "sphere");
  EXPECT_EQ(spec.source_path, file.string());
  EXPECT_NE(spec.source_text.find("[termination]"), std::string::npos);

  // Values: configs/examples/sphere.toml (the study's nominal case table), converted km -> m, deg -> rad.
  EXPECT_DOUBLE_EQ(spec.initial.altitude_m, 129363.8);
  EXPECT_DOUBLE_EQ(spec.initial.latitude_rad, -21.1286 * kDegree);
  EXPECT_DOUBLE_EQ(spec.initial.longitude_rad, -174.0972 * kDegree);
  EXPECT_DOUBLE_EQ(spec.initial.speed_m_s, 7564.3);
  EXPECT_DOUBLE_EQ(spec.initial.flight_path_angle_rad, -1.4678 * kDegree);
  EXPECT_DOUBLE_EQ(spec.initial.heading_rad, 140.8619 * kDegree);
  EXPECT_DOUBLE_EQ(spec.initial.omega_BI_B_rad_s.y(), 10.0 * kDegree);
  EXPECT_EQ(spec.initial.omega_BI_B_rad_s.x(), 0.0);
  EXPECT_EQ(spec.initial.omega_BI_B_rad_s.z(), 0.0);
  EXPECT_EQ(spec.initial.q_NB_wxyz, (std::array<double, 4>{1.0, 0.0, 0.0, 0.0}));  // zero Euler angles
  EXPECT_EQ(spec.initial.temperature_K, 300.0);

  ASSERT_EQ(spec.components.size(), 1u);
  const engine::ComponentSpec& ball = spec.components[0];
  EXPECT_EQ(ball.name, "ball");
  EXPECT_EQ(ball.mesh.triangles.size(), 20u * 256u);  // icosphere: 20 * 4^4 triangles
  // configs/materials.toml "aluminium": the TITAN ATV table, reference/physics.md §3.5.
  EXPECT_EQ(ball.material.name, "aluminium");
  EXPECT_EQ(ball.density_kg_m3, 2700.0);
  EXPECT_EQ(ball.material.melt_temperature_K, 906.15);
  EXPECT_EQ(ball.material.latent_heat_J_kg, 361.5e3);
  ASSERT_EQ(ball.material.cp_J_kgK_by_K.size(), 2u);
  EXPECT_EQ(ball.material.cp_J_kgK_by_K[0], (std::pair{293.0, 877.5}));
  EXPECT_EQ(ball.material.cp_J_kgK_by_K[1], (std::pair{906.15, 1131.6}));
  EXPECT_EQ(ball.material.emissivity_by_K.front(), (std::pair{250.0, 0.105}));

  EXPECT_EQ(spec.environment.atmosphere, engine::EnvironmentSpec::Atmosphere::ussa76);
  EXPECT_EQ(spec.environment.gravity, engine::EnvironmentSpec::Gravity::point_mass);
  EXPECT_EQ(spec.environment.density_factor, 1.0);
  EXPECT_EQ(spec.engine.integrator, engine::Integrator::dopri5);
  EXPECT_EQ(spec.engine.rtol, 1e-8);
  EXPECT_EQ(spec.engine.dt_max_s, 0.5);
  EXPECT_EQ(spec.engine.aero.heat_flux_model, engine::HeatFluxModel::van_driest);
  EXPECT_FALSE(spec.engine.aero.rotational_damping);  // docs/config.md: off unless asked for
  // The gas-model defaults of docs/config.md (issue 25).
  EXPECT_EQ(spec.engine.aero.gas.mean_free_path, engine::MeanFreePathModel::vhs_mixture);
  EXPECT_EQ(spec.engine.aero.gas.viscosity, engine::ViscosityModel::sutherland_air);
  EXPECT_EQ(spec.engine.aero.heat_flux_bridge_ends, engine::HeatFluxBridgeEnds::density_scaling);
  EXPECT_EQ(spec.engine.aero.heat_flux_bridge_variable, engine::HeatFluxBridgeVariable::log_knudsen);
  EXPECT_FALSE(spec.engine.point_mass.has_value());
  EXPECT_DOUBLE_EQ(spec.termination.altitude_m, 63000.0);
  EXPECT_EQ(spec.termination.time_s, 365.0);
  EXPECT_EQ(spec.output.interval_s, 0.5);
}

TEST(CaseFile, PointMassExampleResolvesMassAndDrag) {
  const engine::CaseSpec spec = load_case(source_dir() / "configs/examples/point_mass_sphere.toml");
  ASSERT_TRUE(spec.engine.point_mass.has_value());
  EXPECT_EQ(spec.engine.point_mass->reference_area_m2, 3.14159265358979);
  EXPECT_EQ(spec.engine.point_mass->cd, 0.92);
  EXPECT_TRUE(spec.engine.point_mass->cd_table.empty());
  EXPECT_EQ(spec.engine.integrator, engine::Integrator::rk4);
  EXPECT_EQ(spec.engine.dt_s, 0.05);
  EXPECT_EQ(spec.environment.gravity, engine::EnvironmentSpec::Gravity::j2);
  // mass_kg = 350: density = mass / volume, so density * volume is 350 up to the two roundings (<= 1 ulp).
  const engine::ComponentSpec& ball = spec.components.at(0);
  EXPECT_DOUBLE_EQ(ball.density_kg_m3 * engine::compute_mass_properties(ball.mesh).volume_m3, 350.0);
  EXPECT_EQ(spec.output.interval_s, 0.5);  // [output] left out: the documented default
}

TEST(CaseFile, MaterialLibraryHasEveryStudyMaterial) {
  const MaterialLibrary library = load_materials(source_dir() / "configs/materials.toml");
  // Bulk densities: the study's appendix table "ATV3 Model Material Properties"; carbon_ablator is the
  // REBR's component density 562 kg/m^3 from the same table.
  const std::map<std::string, double> density_by_name{
      {"AA7075", 2813.0}, {"aluminium", 2700.0}, {"TiAl6V4", 4417.0},       {"AA2219", 3000.0},
      {"CFRP", 1580.0},   {"Inconel", 8190.0},   {"carbon_ablator", 562.0}, {"panel_material", 50.0}};
  EXPECT_EQ(library.size(), density_by_name.size());
  for (const auto& [name, density] : density_by_name) {
    ASSERT_EQ(library.count(name), 1u) << name;
    EXPECT_EQ(library.at(name).density_kg_m3, density) << name;
    EXPECT_EQ(library.at(name).name, name);
    EXPECT_GT(library.at(name).melt_temperature_K, 0.0) << name;
  }
}

TEST(CaseFile, MultiBodyExamplesLoad) {
  // configs/examples/two_cubes.toml: one joint at 100 km between the two cubes.
  const engine::CaseSpec cubes = load_case(source_dir() / "configs/examples/two_cubes.toml");
  ASSERT_EQ(cubes.joints.size(), 1u);
  EXPECT_EQ(cubes.joints[0].components, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(cubes.joints[0].trigger.value, 100e3);
  // configs/examples/capsule_in_box.toml: the capsule's release mounting defaults to the box it sits in
  // (its bounding box lies inside the box's; the lid's is 0.7 m away); contacts in the study's setting.
  const engine::CaseSpec box = load_case(source_dir() / "configs/examples/capsule_in_box.toml");
  ASSERT_EQ(box.releases.size(), 1u);
  EXPECT_EQ(box.releases[0].hosts, (std::vector<std::size_t>{0}));
  EXPECT_EQ(box.releases[0].trigger.value, 111e3);
  EXPECT_EQ(box.collision.contact.split_impulse_beta, 0.6);
  EXPECT_EQ(box.collision.contact.stabilisation, engine::ContactSettings::Stabilisation::split_impulse);
}

// Oracle: docs/config.md, collision.max_interpenetration_m: default 4 x collision.skin_m (a power-of-two
// factor, so the products below are exact), an explicit value as written.
TEST(CaseFile, RotationalDampingIsReadFromTheEngineTable) {
  EXPECT_FALSE(load_case(write_case(kBase)).engine.aero.rotational_damping);
  EXPECT_TRUE(
      load_case(write_case(kBase + "[engine]\nrotational_damping = true\n")).engine.aero.rotational_damping);
}

TEST(CaseFile, MaxInterpenetrationDefaultsToFourSkins) {
  EXPECT_EQ(load_case(write_case(kBase)).collision.max_interpenetration_m, 2e-3);  // default skin 5e-4 m
  EXPECT_EQ(
      load_case(write_case(kBase + "[collision]\nrestitution = 0.5\n")).collision.max_interpenetration_m,
      2e-3);
  const engine::CaseSpec thin = load_case(write_case(kBase + "[collision]\nskin_m = 1e-4\n"));
  EXPECT_EQ(thin.collision.contact.skin_m, 1e-4);
  EXPECT_EQ(thin.collision.max_interpenetration_m, 4e-4);
  EXPECT_EQ(load_case(write_case(kBase + "[collision]\nmax_interpenetration_m = 0.02\n"))
                .collision.max_interpenetration_m,
            0.02);
  // Exactly the skin is allowed (the bound is "not below skin_m").
  EXPECT_EQ(load_case(write_case(kBase + "[collision]\nmax_interpenetration_m = 5e-4\n"))
                .collision.max_interpenetration_m,
            5e-4);
  // The examples keep the default: capsule_in_box.toml sets [collision] but not this key.
  const engine::CaseSpec box = load_case(source_dir() / "configs/examples/capsule_in_box.toml");
  EXPECT_EQ(box.collision.max_interpenetration_m, 4.0 * box.collision.contact.skin_m);
}

TEST(CaseFileErrors, MaxInterpenetrationMustBePositiveAndAtLeastTheSkin) {
  expect_error(kBase + "[collision]\nmax_interpenetration_m = 0.0\n", "max_interpenetration_m",
               "collision.max_interpenetration_m", "must be > 0");
  expect_error(kBase + "[collision]\nmax_interpenetration_m = -1e-3\n", "max_interpenetration_m",
               "collision.max_interpenetration_m", "must be > 0");
  expect_error(kBase + "[collision]\nmax_interpenetration_m = 1e-4\n", "max_interpenetration_m",
               "collision.max_interpenetration_m", "must not be below skin_m (5e-04 m)");
  expect_error(kBase + "[collision]\nmargin_m = 0.1\nskin_m = 0.01\nmax_interpenetration_m = 0.005\n",
               "max_interpenetration_m", "collision.max_interpenetration_m", "(0.005 m) must not be below");
  const std::string below = kBase + "[collision]\nmax_interpenetration_m = 1e-4\n";
  EXPECT_EQ(error_of(below).column, position_of(below, "1e-4").second);  // the value's column (toml++)
}

TEST(CaseFile, TwoCubesExampleSplitConservesMassAndMomentum) {
  // configs/examples/two_cubes.toml split at its entry state (the bolts' trigger moved above the entry
  // altitude, so it is due at once): a rigid split (issue 3 §1) conserves the mass and the linear momentum
  // sum m v, and the angular momentum sum m r x v + R I omega about the Earth's centre, to 1e-12 relative.
  engine::CaseSpec spec = load_case(source_dir() / "configs/examples/two_cubes.toml");
  ASSERT_EQ(spec.joints.size(), 1u);
  spec.joints[0].trigger.value = spec.initial.altitude_m + 1.0;
  const engine::Model model = engine::build_model(spec);
  engine::State state = engine::initial_state(model);
  engine::Workspace workspace(model);
  engine::RunRecord record;
  const Vec3 omega_E_F(0.0, 0.0, model.environment.earth_rate_rad_s);
  const auto totals = [&](double& mass_kg, Vec3& momentum, Vec3& angular) {
    mass_kg = 0.0;
    momentum = angular = Vec3::Zero();
    for (const engine::BodyState& body : state.bodies) {
      if (!body.alive) continue;
      const Vec3 omega_BF_B = body.omega_BI_B_rad_s - body.q_FB.conjugate() * omega_E_F;
      mass_kg += body.mass_kg;
      momentum += body.mass_kg * body.v_BF_F_m_s;
      angular += body.mass_kg * body.r_BF_F_m.cross(body.v_BF_F_m_s) +
                 body.q_FB * (body.model->inertia_B_kg_m2 * omega_BF_B);
    }
  };
  double mass_before = 0.0, mass_after = 0.0;
  Vec3 momentum_before, momentum_after, angular_before, angular_after;
  totals(mass_before, momentum_before, angular_before);
  ASSERT_TRUE(engine::fire_due_triggers(model, state, workspace, record));
  totals(mass_after, momentum_after, angular_after);
  EXPECT_EQ(std::count_if(state.bodies.begin(), state.bodies.end(), [](const auto& b) { return b.alive; }),
            2);
  EXPECT_LT(std::abs(mass_after / mass_before - 1.0), 1e-12);
  EXPECT_LT((momentum_after - momentum_before).norm() / momentum_before.norm(), 1e-12);
  EXPECT_LT((angular_after - angular_before).norm() / angular_before.norm(), 1e-12);
}

// ---- conversions ----

TEST(CaseFile, EulerAttitudeBecomesQuaternion) {
  // q_NB = q_z(yaw) q_y(pitch) q_x(roll), half angles; by hand for roll 30, pitch 20, yaw 10 deg:
  // w = cr cp cy + sr sp sy, x = sr cp cy - cr sp sy, y = cr sp cy + sr cp sy, z = cr cp sy - sr sp cy.
  const std::string text =
      replaced(kBase, "heading_deg = 90.0\n",
               "heading_deg = 90.0\nattitude = { roll_deg = 30, pitch_deg = 20, yaw_deg = 10 }\n");
  const auto q = load_case(write_case(text)).initial.q_NB_wxyz;
  EXPECT_NEAR(q[0], 0.951548524643788, 1e-15);
  EXPECT_NEAR(q[1], 0.239298337744730, 1e-15);
  EXPECT_NEAR(q[2], 0.189307857412000, 1e-15);
  EXPECT_NEAR(q[3], 0.038134576474850, 1e-15);

  // A pure yaw of 90 deg: (cos 45, 0, 0, sin 45).
  const std::string yaw_only =
      replaced(kBase, "heading_deg = 90.0\n",
               "heading_deg = 90.0\nattitude = { roll_deg = 0, pitch_deg = 0, yaw_deg = 90 }\n");
  const auto q_yaw = load_case(write_case(yaw_only)).initial.q_NB_wxyz;
  EXPECT_NEAR(q_yaw[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q_yaw[1], 0.0, 1e-15);
  EXPECT_NEAR(q_yaw[2], 0.0, 1e-15);
  EXPECT_NEAR(q_yaw[3], std::sqrt(0.5), 1e-15);
}

TEST(CaseFile, QuaternionAttitudeIsNormalised) {
  const std::string text =
      replaced(kBase, "heading_deg = 90.0\n",
               "heading_deg = 90.0\nattitude = { quaternion_wxyz = [1.0, 1.0, 0.0, 0.0] }\n");
  const auto q = load_case(write_case(text)).initial.q_NB_wxyz;
  EXPECT_DOUBLE_EQ(q[0], 1.0 / std::sqrt(2.0));  // [1, 1, 0, 0] / |[1, 1, 0, 0]|
  EXPECT_DOUBLE_EQ(q[1], 1.0 / std::sqrt(2.0));
  EXPECT_EQ(q[2], 0.0);
  EXPECT_EQ(q[3], 0.0);
}

TEST(CaseFile, ComponentPlacementIsApplied) {
  // A 2 x 1 x 1 m box yawed 90 deg and moved to x = 10 m: its long side now lies along y, so the bounding
  // box is x in [9.5, 10.5], y in [-1, 1], z in [-0.5, 0.5].
  const std::string text = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "shape = { type = \"box\", size_m = [2.0, 1.0, 1.0] }\n"
                                    "position_m = [10.0, 0.0, 0.0]\norientation_deg = [0.0, 0.0, 90.0]");
  const engine::ComponentSpec component = load_case(write_case(text)).components.at(0);
  const engine::Aabb box = engine::bounding_box(component.mesh);
  EXPECT_NEAR(box.min_m.x(), 9.5, 1e-12);
  EXPECT_NEAR(box.max_m.x(), 10.5, 1e-12);
  EXPECT_NEAR(box.min_m.y(), -1.0, 1e-12);
  EXPECT_NEAR(box.max_m.y(), 1.0, 1e-12);
  EXPECT_NEAR(box.min_m.z(), -0.5, 1e-12);
  EXPECT_NEAR(box.max_m.z(), 0.5, 1e-12);
  EXPECT_EQ(component.shape_description, "box 2 x 1 x 1 m");
}

TEST(CaseFile, CollisionSegmentsCoarsenOnlyTheSurfaceThatCollides) {
  // A hollow cylinder flown as a 48-gon and collided as a 16-gon, moved to x = 3 m. Oracle: the primitive
  // builder itself at each ring count, placed the same way; the mass properties and the aerodynamic body
  // surface stay those of the 48-gon, and the body's collision surface is the 16-gon about the same centre
  // of mass.
  const std::string text = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "shape = { type = \"hollow_cylinder\", outer_radius_m = 2.0, "
                                    "inner_radius_m = 1.9, length_m = 1.0, segments = 48, "
                                    "collision_segments = 16 }\nposition_m = [3.0, 0.0, 0.0]");
  const engine::CaseSpec spec = load_case(write_case(text));
  const engine::ComponentSpec& component = spec.components.at(0);
  engine::TriangleMesh flown = engine::make_hollow_cylinder(2.0, 1.9, 1.0, 48);
  engine::TriangleMesh collided = engine::make_hollow_cylinder(2.0, 1.9, 1.0, 16);
  engine::transform_mesh(flown, engine::Mat3::Identity(), engine::Vec3(3.0, 0.0, 0.0));
  engine::transform_mesh(collided, engine::Mat3::Identity(), engine::Vec3(3.0, 0.0, 0.0));
  EXPECT_EQ(component.mesh.vertices_m, flown.vertices_m);
  EXPECT_EQ(component.mesh.triangles, flown.triangles);
  ASSERT_TRUE(component.collision_mesh.has_value());
  EXPECT_EQ(component.collision_mesh->vertices_m, collided.vertices_m);
  EXPECT_EQ(component.collision_mesh->triangles, collided.triangles);
  EXPECT_EQ(component.shape_description,
            "hollow cylinder radii 2 / 1.9 m, length 1 m, 48 segments (16 for collisions)");

  const engine::Model model = engine::build_model(spec);
  const engine::BodyModel& body = model.bodies.at(0);
  const engine::MassProperties exact = engine::compute_mass_properties(flown);
  EXPECT_EQ(body.mass_kg, 2000.0 * exact.volume_m3);
  EXPECT_EQ(body.mesh_B.triangles.size(), flown.triangles.size());
  ASSERT_EQ(body.collision_mesh_B.vertices_m.size(), collided.vertices_m.size());
  for (std::size_t v = 0; v < collided.vertices_m.size(); ++v) {
    EXPECT_EQ(body.collision_mesh_B.vertices_m[v], collided.vertices_m[v] - body.com_in_vehicle_m) << v;
  }
  // Without the key the flown surface collides.
  const engine::CaseSpec plain = load_case(write_case(replaced(text, ", collision_segments = 16", "")));
  EXPECT_FALSE(plain.components.at(0).collision_mesh.has_value());
  EXPECT_EQ(engine::build_model(plain).bodies.at(0).collision_mesh_B.vertices_m,
            engine::build_model(plain).bodies.at(0).mesh_B.vertices_m);
}

TEST(CaseFile, CollisionSegmentsAboveTheFlownOnesOrOnABoxAreErrors) {
  const std::string tube = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "shape = { type = \"cylinder\", radius_m = 1.0, length_m = 1.0, "
                                    "segments = 12, collision_segments = 24 }");
  expect_error(tube, "shape = { type = \"cylinder\"", "component[0].shape.collision_segments", "12");
  const std::string box =
      replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
               "shape = { type = \"box\", size_m = [1.0, 1.0, 1.0], collision_segments = 8 }");
  expect_error(box, "shape = { type = \"box\"", "component[0].shape.collision_segments", "");
}

TEST(CaseFile, DensityResolution) {
  // The material's density (kMaterials: 2000), an override, and a mass: density * volume = mass (<= 1 ulp).
  EXPECT_EQ(load_case(write_case(kBase)).components.at(0).density_kg_m3, 2000.0);
  const std::string with_density =
      replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\ndensity_kg_m3 = 1234.5");
  EXPECT_EQ(load_case(write_case(with_density)).components.at(0).density_kg_m3, 1234.5);
  const std::string box_mass =
      replaced(replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                        "shape = { type = \"box\", size_m = [2.0, 1.0, 0.5] }"),
               "material = \"test_metal\"", "material = \"test_metal\"\nmass_kg = 350.0");
  const engine::ComponentSpec box = load_case(write_case(box_mass)).components.at(0);
  EXPECT_DOUBLE_EQ(box.density_kg_m3, 350.0);  // volume 2 * 1 * 0.5 = 1 m^3
  const engine::ComponentSpec sphere =
      load_case(write_case(
                    replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\nmass_kg = 4.0")))
          .components.at(0);
  EXPECT_DOUBLE_EQ(sphere.density_kg_m3 * engine::compute_mass_properties(sphere.mesh).volume_m3, 4.0);
}

TEST(CaseFile, MaterialsFileIsFoundInAParentFolder) {
  const fs::path dir = fresh_temp_dir("config_parent");
  write_file(dir / "materials.toml", kMaterials);
  const fs::path file = write_file(dir / "cases" / "deep" / "case.toml", kBase);
  EXPECT_EQ(load_case(file).components.at(0).material.name, "test_metal");
}

TEST(CaseFile, PointMassCdTableIsRead) {
  const fs::path dir = fresh_temp_dir("config_cd");
  write_file(dir / "materials.toml", kMaterials);
  write_file(dir / "cd.csv", "# Cd against Knudsen number\nknudsen,cd\n0.001,0.92\n1.0,1.5\n100.0,2.0\n");
  const fs::path file =
      write_file(dir / "case.toml", kBase +
                                        "[engine]\npoint_mass = { reference_area_m2 = 2.0, cd_table = "
                                        "\"cd.csv\", table_variable = \"knudsen\" }\n");
  const engine::CaseSpec spec = load_case(file);
  ASSERT_TRUE(spec.engine.point_mass.has_value());
  EXPECT_EQ(spec.engine.point_mass->table_variable, engine::PointMassAero::Variable::knudsen);
  const std::vector<std::pair<double, double>> expected{{0.001, 0.92}, {1.0, 1.5}, {100.0, 2.0}};  // cd.csv
  EXPECT_EQ(spec.engine.point_mass->cd_table, expected);
}

TEST(CaseFile, AtmosphereTableIsRead) {
  const fs::path dir = fresh_temp_dir("config_atmosphere");
  write_file(dir / "materials.toml", kMaterials);
  write_file(dir / "atmosphere.csv",
             "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol\n60,247.0,3.1e-4,0.0289644\n"
             "130,469.0,8.2e-9,0.0250\n");
  const fs::path file =
      write_file(dir / "case.toml", kBase + "[environment]\natmosphere = { table = \"atmosphere.csv\" }\n");
  const engine::CaseSpec spec = load_case(file);
  EXPECT_EQ(spec.environment.atmosphere, engine::EnvironmentSpec::Atmosphere::table);
  ASSERT_EQ(spec.environment.atmosphere_table.size(), 2u);
  EXPECT_DOUBLE_EQ(spec.environment.atmosphere_table[1].altitude_m, 130e3);  // atmosphere.csv, km -> m
  EXPECT_EQ(spec.environment.atmosphere_table[1].density_kg_m3, 8.2e-9);
}

// A unit cube [0, 1]^3 as ASCII STL, outward normals: volume 1 file-unit^3.
const std::string kCubeStl = [] {
  const double v[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                          {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                            {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::string text = "solid cube\n";
  for (const auto& face : faces) {
    text += " facet normal 0 0 0\n  outer loop\n";
    for (int corner : face) {
      text += "   vertex " + std::to_string(v[corner][0]) + " " + std::to_string(v[corner][1]) + " " +
              std::to_string(v[corner][2]) + "\n";
    }
    text += "  endloop\n endfacet\n";
  }
  return text + "endsolid cube\n";
}();

TEST(CaseFile, MeshFileWithScale) {
  const fs::path dir = fresh_temp_dir("config_mesh");
  write_file(dir / "materials.toml", kMaterials);
  write_file(dir / "parts" / "cube.stl", kCubeStl);
  const std::string text = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "mesh = \"parts/cube.stl\"\nscale_m = 0.5\nmass_kg = 10.0");
  const engine::ComponentSpec cube = load_case(write_file(dir / "case.toml", text)).components.at(0);
  // The unit cube scaled by 0.5 m: volume 0.125 m^3, so 10 kg gives 80 kg/m^3.
  EXPECT_NEAR(engine::compute_mass_properties(cube.mesh).volume_m3, 0.125, 1e-12);
  EXPECT_DOUBLE_EQ(cube.density_kg_m3, 80.0);
}

// ---- bad input: each names the line and key of the mistake ----

TEST(CaseFileErrors, MalformedToml) {
  const std::string text = replaced(kBase, "velocity_m_s = 7500.0", "velocity_m_s = ");
  const InputError error = error_of(text);
  EXPECT_EQ(error.line, position_of(text, "velocity_m_s = ").first);
  EXPECT_GT(error.column, 0);
  EXPECT_NE(error.message.find("malformed TOML"), std::string::npos) << error.what();
}

TEST(CaseFileErrors, UnknownKeysAnywhere) {
  expect_error(kBase + "colour = \"red\"\n", "colour", "termination.colour", "unknown key");
  expect_error("colour = \"red\"\n" + kBase, "colour", "colour", "unknown key");
  // Inside an inline table, with a suggestion.
  const std::string inline_typo = replaced(kBase, "subdivisions = 2", "subdivisions = 2, radus_m = 2.0");
  expect_error(inline_typo, "radus_m", "component[0].shape.radus_m", "did you mean 'radius_m'");
  // In the second [[component]] element.
  const std::string second =
      kBase +
      "[[component]]\nname = \"other\"\nshape = { type = \"box\", size_m = [1, 1, 1] }\n"
      "material = \"test_metal\"\nmaterail = \"x\"\n";
  expect_error(second, "materail", "component[1].materail", "did you mean 'material'");
  // An unknown section lists nothing to suggest but is still named.
  expect_error(kBase + "[hinge]\nname = \"j\"\n", "[hinge]", "hinge", "unknown key");
  // A misspelled required key is reported as the misspelling, not as "missing".
  expect_error(replaced(kBase, "heading_deg", "headng_deg"), "headng_deg", "initial.headng_deg",
               "did you mean 'heading_deg'");
}

TEST(CaseFileErrors, UnknownKeyColumnIsTheKeys) {
  const std::string text = kBase + "[output]\ninterval = 1.0\n";
  const InputError error = error_of(text);
  EXPECT_EQ(error.line, position_of(text, "interval =").first);
  EXPECT_EQ(error.column, 1);
  EXPECT_EQ(error.key, "output.interval");
  EXPECT_NE(error.message.find("did you mean 'interval_s'"), std::string::npos) << error.what();
}

TEST(CaseFileErrors, WrongTypes) {
  expect_error(replaced(kBase, "altitude_km = 120.0", "altitude_km = \"high\""), "altitude_km = \"high\"",
               "initial.altitude_km", "expected a number, got a string");
  expect_error(replaced(kBase, "subdivisions = 2", "subdivisions = 2.5"), "subdivisions",
               "component[0].shape.subdivisions", "expected an integer");
  expect_error(replaced(kBase, "name = \"ball\"", "name = 3"), "name = 3", "component[0].name",
               "expected a string");
  expect_error(kBase + "[engine]\nshadowing = 1\n", "shadowing", "engine.shadowing", "expected a boolean");
  expect_error(kBase + "[engine]\nrotational_damping = \"on\"\n", "rotational_damping",
               "engine.rotational_damping", "expected a boolean");
  expect_error(
      replaced(kBase, "heading_deg = 90.0", "heading_deg = 90.0\nangular_velocity_deg_s = [1.0, 2.0]"),
      "angular_velocity_deg_s", "initial.angular_velocity_deg_s", "expected 3 numbers, got 2");
  expect_error(replaced(kBase, "altitude_km = 120.0", "altitude_km = nan"), "altitude_km = nan",
               "initial.altitude_km", "out of range");
}

TEST(CaseFileErrors, MissingRequiredKeys) {
  const std::string no_heading = replaced(kBase, "heading_deg = 90.0\n", "");
  expect_error(no_heading, "[initial]", "initial.heading_deg", "missing required key");
  // A missing section: the root table has no line worth naming, so the message names file and key only.
  const InputError no_section =
      error_of(replaced(kBase, "[termination]\naltitude_km = 60.0\ntime_s = 100.0\n", ""));
  EXPECT_EQ(no_section.line, 0);
  EXPECT_EQ(no_section.key, "termination");
  EXPECT_EQ(no_section.message, "missing required key");
  expect_error(replaced(kBase, "material = \"test_metal\"\n", ""), "[[component]]", "component[0].material",
               "missing required key");
  expect_error(replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })", ""),
               "[[component]]", "component[0]", "'shape' (or 'mesh')");
  const std::string no_radius = replaced(kBase, "radius_m = 1.0, ", "");
  expect_error(no_radius, "shape =", "component[0].shape.radius_m", "missing required key");
}

TEST(CaseFileErrors, OutOfRangeValues) {
  expect_error(replaced(kBase, "radius_m = 1.0", "radius_m = -1.0"), "radius_m",
               "component[0].shape.radius_m", "must be > 0");
  expect_error(replaced(kBase, "subdivisions = 2", "subdivisions = 9"), "subdivisions",
               "component[0].shape.subdivisions", "must be in [0, 8]");
  expect_error(replaced(kBase, "latitude_deg = 10.0", "latitude_deg = 91.0"), "latitude_deg",
               "initial.latitude_deg", "must be in [-90, 90]");
  expect_error(
      replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\ndensity_kg_m3 = -5.0"),
      "density_kg_m3", "component[0].density_kg_m3", "must be > 0");
  expect_error(replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\nmass_kg = -1"),
               "mass_kg", "component[0].mass_kg", "must be > 0");
  const std::string cylinder =
      replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
               R"(shape = { type = "cylinder", radius_m = 1.0, length_m = 2.0, segments = 2 })");
  expect_error(cylinder, "segments", "component[0].shape.segments", "must be in [3, 4096]");
  expect_error(kBase + "[engine]\nrtol = 0.0\n", "rtol", "engine.rtol", "out of range");
  expect_error(kBase + "[engine]\ndt_min_s = 1.0\ndt_max_s = 0.5\n", "dt_min_s", "engine.dt_min_s",
               "exceeds dt_max_s");
  expect_error(kBase + "[engine]\naccommodation_normal = 1.5\n", "accommodation_normal",
               "engine.accommodation_normal", "must be in [0, 1]");
  expect_error(kBase + "[engine]\nknudsen_continuum = 200.0\n", "knudsen_continuum",
               "engine.knudsen_continuum", "below knudsen_free_molecular");
  expect_error(kBase + "[output]\ninterval_s = 0\n", "interval_s", "output.interval_s", "must be > 0");
}

// Issue 25: the gas-model keys and their choices (docs/config.md, the peer's settings).
TEST(CaseFile, GasModelKeysReadTheirChoices) {
  const engine::CaseSpec spec =
      load_case(write_case(kBase + "[engine]\nmean_free_path_model = \"hard_sphere\"\n"
                                   "viscosity_model = \"species_mixture\"\n"
                                   "heat_flux_bridge_ends = \"limit_altitude\"\n"
                                   "heat_flux_bridge_variable = \"knudsen\"\n",
                           "gas_models"));
  EXPECT_EQ(spec.engine.aero.gas.mean_free_path, engine::MeanFreePathModel::hard_sphere);
  EXPECT_EQ(spec.engine.aero.gas.viscosity, engine::ViscosityModel::species_mixture);
  EXPECT_EQ(spec.engine.aero.heat_flux_bridge_ends, engine::HeatFluxBridgeEnds::limit_altitude);
  EXPECT_EQ(spec.engine.aero.heat_flux_bridge_variable, engine::HeatFluxBridgeVariable::knudsen);
}

// Issue 23: sizes the file decides are bounded when it is read (before, rk4 with dt_s = 1e-300 spun to
// max_steps for ~400 s and interval_s = 1e-9 grew ~16 MB/s towards out-of-memory). kBase flies 100 s.
TEST(CaseFileErrors, StepAndSampleCountsAreBoundedAtReadTime) {
  const std::string rk4 = kBase + "[engine]\nintegrator = \"rk4\"\n";
  // Below the default dt_min_s = 1e-6 s (engine/spec.hpp).
  expect_error(rk4 + "dt_s = 1e-300\n", "dt_s", "engine.dt_s", "below engine.dt_min_s (1e-06 s)");
  // 100 s / 1e-6 s = 1e8 steps, above the default max_steps = 1e7.
  expect_error(rk4 + "dt_s = 1e-6\n", "dt_s", "engine.dt_s", "1e+08 rk4 steps, above engine.max_steps");
  // ... which a larger max_steps admits.
  EXPECT_EQ(load_case(write_case(rk4 + "dt_s = 1e-6\nmax_steps = 200000000\n", "rk4_steps")).engine.dt_s,
            1e-6);
  // 100 s / 1e-9 s = 1e11 samples per body, above io::kMaxSamplesPerBody = 1e6.
  expect_error(kBase + "[output]\ninterval_s = 1e-9\n", "interval_s", "output.interval_s",
               "1e+11 samples per body, above the 1e+06 a run records");
  // Exactly at the bound (100 s / 1e-4 s = 1e6) is accepted.
  EXPECT_EQ(load_case(write_case(kBase + "[output]\ninterval_s = 1e-4\n", "samples")).output.interval_s,
            1e-4);
}

TEST(CaseFileErrors, InconsistentValues) {
  const std::string thick =
      replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
               R"(shape = { type = "hollow_box", size_m = [2, 1, 1], wall_thickness_m = 0.5 })");
  expect_error(thick, "wall_thickness_m", "component[0].shape.wall_thickness_m",
               "less than half the smallest");
  const std::string face =
      replaced(thick, "wall_thickness_m = 0.5", "wall_thickness_m = 0.1, open_face = \"top\"");
  expect_error(face, "open_face", "component[0].shape.open_face", "unknown face \"top\"");
  expect_error(replaced(kBase, "altitude_km = 120.0", "altitude_km = 60.0"), "altitude_km = 60.0",
               "initial.altitude_km", "must be above termination.altitude_km");
  expect_error(kBase +
                   "[[component]]\nname = \"ball\"\nshape = { type = \"box\", size_m = [1, 1, 1] }\n"
                   "material = \"test_metal\"\n",
               "name = \"ball\"\nshape = { type = \"box\"", "component[1].name",
               "duplicate component name (first used on line 3)");
  expect_error(replaced(kBase, "material = \"test_metal\"", "material = \"unobtainium\""),
               "material =", "component[0].material",
               "unknown material \"unobtainium\"; the library has: test_metal");
  expect_error(replaced(kBase, "material = \"test_metal\"",
                        "material = \"test_metal\"\ndensity_kg_m3 = 10.0\nmass_kg = 5.0"),
               "mass_kg", "component[0].mass_kg", "not both");
  expect_error(replaced(kBase, "shape = {", "mesh = \"ball.stl\"\nshape = {"), "mesh =", "component[0].mesh",
               "either shape or mesh");
  expect_error(replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\nscale_m = 0.001"),
               "scale_m", "component[0].scale_m", "only to a mesh file");
  expect_error(replaced(kBase, "type = \"sphere\"", "type = \"torus\""), "type =", "component[0].shape.type",
               "unknown value \"torus\"");
  expect_error(kBase + "[engine]\nintegrator = \"euler\"\n", "integrator", "engine.integrator",
               "expected one of \"dopri5\", \"rk4\"");
  expect_error(kBase + "[engine]\nmean_free_path_model = \"bird\"\n", "mean_free_path_model",
               "engine.mean_free_path_model", "expected one of \"vhs_mixture\", \"hard_sphere\"");
  expect_error(kBase + "[engine]\nviscosity_model = \"titan\"\n", "viscosity_model", "engine.viscosity_model",
               "expected one of \"sutherland_air\", \"species_mixture\"");
  expect_error(kBase + "[engine]\nheat_flux_bridge_ends = \"altitude\"\n", "heat_flux_bridge_ends",
               "engine.heat_flux_bridge_ends", "expected one of \"density_scaling\", \"limit_altitude\"");
  expect_error(kBase + "[engine]\nheat_flux_bridge_variable = \"log10\"\n", "heat_flux_bridge_variable",
               "engine.heat_flux_bridge_variable", "expected one of \"log_knudsen\", \"knudsen\"");
  const std::string zero_q = replaced(kBase, "heading_deg = 90.0",
                                      "heading_deg = 90.0\nattitude = { quaternion_wxyz = [0, 0, 0, 0] }");
  expect_error(zero_q, "attitude", "initial.attitude.quaternion_wxyz", "zero-norm");
  const std::string both =
      replaced(kBase, "heading_deg = 90.0",
               "heading_deg = 90.0\nattitude = { quaternion_wxyz = [1, 0, 0, 0], yaw_deg = 3 }");
  expect_error(both, "attitude", "initial.attitude.yaw_deg", "not both");
  expect_error(kBase + "[engine]\npoint_mass = { reference_area_m2 = 1.0 }\n", "point_mass",
               "engine.point_mass", "'cd' (or 'cd_table')");
}

TEST(CaseFileErrors, MissingFiles) {
  // The case file itself: no line to name.
  try {
    load_case("/nonexistent/case.toml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, "/nonexistent/case.toml");
    EXPECT_EQ(error.line, 0);
    EXPECT_NE(std::string(error.what()).find("cannot open"), std::string::npos) << error.what();
  }
  const std::string mesh = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "mesh = \"parts/missing.stl\"");
  expect_error(mesh, "mesh =", "component[0].mesh", "file not found");
  expect_error(kBase + "[environment]\natmosphere = { table = \"none.csv\" }\n", "atmosphere",
               "environment.atmosphere.table", "file not found");
  expect_error("materials_file = \"nowhere.toml\"\n" + kBase, "materials_file", "materials_file",
               "file not found");
}

TEST(CaseFileErrors, BadMeshFileNamesTheCaseLine) {
  const fs::path dir = fresh_temp_dir("config_bad_mesh");
  write_file(dir / "materials.toml", kMaterials);
  write_file(dir / "broken.stl", "solid broken\nthis is not an STL file\n");
  const std::string text = replaced(kBase, R"(shape = { type = "sphere", radius_m = 1.0, subdivisions = 2 })",
                                    "mesh = \"broken.stl\"");
  const fs::path file = write_file(dir / "case.toml", text);
  try {
    load_case(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, file.string());
    EXPECT_EQ(error.line, position_of(text, "mesh =").first);
    EXPECT_EQ(error.key, "component[0].mesh");
  }
}

TEST(CaseFileErrors, BadTablesNameTheirOwnFile) {
  const fs::path dir = fresh_temp_dir("config_bad_cd");
  write_file(dir / "materials.toml", kMaterials);
  const fs::path csv = write_file(dir / "cd.csv", "knudsen,cd\n1.0,1.5\n0.5,1.0\n");
  const fs::path file =
      write_file(dir / "case.toml", kBase +
                                        "[engine]\npoint_mass = { reference_area_m2 = 2.0, cd_table = "
                                        "\"cd.csv\", table_variable = \"knudsen\" }\n");
  try {
    load_case(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, csv.string());
    EXPECT_EQ(error.line, 3);  // 0.5 follows 1.0
    EXPECT_EQ(error.key, "knudsen");
  }
}

TEST(CaseFileErrors, BadAtmosphereTableNamesBothFiles) {
  // io/atmosphere_file.hpp needs at least two rows; its error is wrapped at the case file's `table` key.
  const fs::path dir = fresh_temp_dir("config_bad_atmosphere");
  write_file(dir / "materials.toml", kMaterials);
  const fs::path csv = write_file(
      dir / "thin.csv", "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol\n60,247.0,3.1e-4,0.029\n");
  const std::string text = kBase + "[environment]\natmosphere = { table = \"thin.csv\" }\n";
  const fs::path file = write_file(dir / "case.toml", text);
  try {
    load_case(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, file.string());
    EXPECT_EQ(error.line, position_of(text, "atmosphere =").first);
    EXPECT_EQ(error.key, "environment.atmosphere.table");
    EXPECT_NE(error.message.find(csv.string()), std::string::npos) << error.what();
  }
}

// Issue 23: a 50-100 km table for an entry at 120 km (kBase) was extrapolated 20 km above its top, silently.
TEST(CaseFileErrors, AtmosphereTableBelowTheEntryAltitudeIsRefused) {
  const fs::path dir = fresh_temp_dir("config_low_atmosphere");
  write_file(dir / "materials.toml", kMaterials);
  const fs::path csv =
      write_file(dir / "low.csv",
                 "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol\n50,270.65,1.027e-3,"
                 "0.0289644\n100,195.08,5.604e-7,0.0289644\n");
  const std::string text = kBase + "[environment]\natmosphere = { table = \"low.csv\" }\n";
  const fs::path file = write_file(dir / "case.toml", text);
  try {
    load_case(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.line, position_of(text, "atmosphere =").first);
    EXPECT_EQ(error.key, "environment.atmosphere.table");
    EXPECT_EQ(error.message,
              csv.string() +
                  " covers 50 to 100 km; the entry at 120 km (initial.altitude_km) is 20 km above "
                  "its top, where the density would be extrapolated; extend the table up to the "
                  "entry altitude or start lower");
  }
}

TEST(CaseFileErrors, BadMaterialLibraryNamesItsFile) {
  const fs::path dir = fresh_temp_dir("config_bad_materials");
  const std::string library = replaced(kMaterials, "latent_heat_J_kg", "latent_heat_kJ_kg");
  const fs::path materials = write_file(dir / "materials.toml", library);
  try {
    load_case(write_file(dir / "case.toml", kBase));
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, materials.string());
    EXPECT_EQ(error.line, position_of(library, "latent_heat_kJ_kg").first);
    EXPECT_EQ(error.key, "test_metal.latent_heat_kJ_kg");
    EXPECT_NE(error.message.find("did you mean 'latent_heat_J_kg'"), std::string::npos) << error.what();
  }
  const std::string unsorted =
      replaced(kMaterials, "[[300.0, 900.0], [900.0, 1200.0]]", "[[900.0, 900.0], [300.0, 1200.0]]");
  write_file(dir / "materials.toml", unsorted);
  try {
    load_case(dir / "case.toml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_EQ(error.key, "test_metal.cp_J_kgK_by_K[1]");
    EXPECT_NE(error.message.find("strictly ascending"), std::string::npos) << error.what();
  }
}

TEST(CaseFileErrors, WhatNamesFileLineColumnKey) {
  // io/errors.hpp: "<file>:<line>:<column>: <key>: <message>", location parts left out when 0.
  EXPECT_STREQ(InputError("a.toml", 3, 7, "initial.altitude_km", "bad").what(),
               "a.toml:3:7: initial.altitude_km: bad");
  EXPECT_STREQ(InputError("a.toml", 3, 0, "k", "bad").what(), "a.toml:3: k: bad");
  EXPECT_STREQ(InputError("a.toml", 0, 0, "", "cannot open").what(), "a.toml: cannot open");
}

// ---- overrides (the campaign's hook) ----

/// The InputError `load_case` raises for `overrides` on `text`.
InputError override_error(const std::string& text, const std::vector<CaseOverride>& overrides) {
  const fs::path file = write_case(text, "override_bad");
  try {
    load_case(file, overrides);
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, file.string());
    return error;
  }
  ADD_FAILURE() << "no InputError for the override " << overrides.front().key_path;
  return InputError("", 0, 0, "", "");
}

TEST(CaseOverrides, ReplaceAndAddValuesInFileUnits) {
  const fs::path file = write_case(kBase, "override");
  // kBase has no [environment] and no angular velocity: both are added; the altitude is replaced.
  const std::vector<CaseOverride> overrides{{"initial.altitude_km", {100.5}},
                                            {"environment.density_factor", {1.25}},
                                            {"initial.angular_velocity_deg_s", {1.0, -2.0, 3.0}},
                                            {"termination.time_s", {50}}};
  const engine::CaseSpec spec = load_case(file, overrides);
  EXPECT_EQ(spec.initial.altitude_m, 100.5e3);  // km -> m, as for a written value
  EXPECT_EQ(spec.environment.density_factor, 1.25);
  EXPECT_EQ(spec.initial.omega_BI_B_rad_s, (Vec3(1.0, -2.0, 3.0) * kDegree));
  EXPECT_EQ(spec.termination.time_s, 50.0);
  EXPECT_EQ(spec.initial.latitude_rad, 10.0 * kDegree);  // untouched
  // The text as run has the overrides written in, and nothing else changed.
  EXPECT_NE(spec.source_text.find("altitude_km = 100.5\n"), std::string::npos) << spec.source_text;
  EXPECT_NE(spec.source_text.find("angular_velocity_deg_s = [1, -2, 3]"), std::string::npos);
  EXPECT_NE(spec.source_text.find("heading_deg = 90.0\n"), std::string::npos);
  // No overrides: the file as written.
  EXPECT_EQ(load_case(file).source_text, kBase);
}

TEST(CaseOverrides, QuaternionReplacesEulerAngles) {
  // [1, 1, 1, 1] normalised is (1/2, 1/2, 1/2, 1/2), whatever the file's Euler angles were.
  const std::array<double, 4> half{0.5, 0.5, 0.5, 0.5};
  const std::vector<CaseOverride> quaternion{{"initial.attitude.quaternion_wxyz", {1.0, 1.0, 1.0, 1.0}}};
  const std::string inline_euler =
      replaced(kBase, "heading_deg = 90.0\n",
               "heading_deg = 90.0\nattitude = { roll_deg = 30, pitch_deg = 20, yaw_deg = 10 }\n");
  EXPECT_EQ(load_case(write_case(inline_euler), quaternion).initial.q_NB_wxyz, half);
  const std::string table_euler =
      kBase + "[initial.attitude]\nroll_deg = 30.0\npitch_deg = 20.0\nyaw_deg = 10.0\n";
  EXPECT_EQ(load_case(write_case(table_euler), quaternion).initial.q_NB_wxyz, half);
  EXPECT_EQ(load_case(write_case(kBase), quaternion).initial.q_NB_wxyz, half);  // no attitude at all
}

TEST(CaseOverrides, ComponentsAreAddressedByName) {
  // mass_kg replaces the file's density: density * volume = mass (<= 1 ulp).
  const std::string text =
      replaced(kBase, "material = \"test_metal\"", "material = \"test_metal\"\ndensity_kg_m3 = 1234.5");
  const engine::CaseSpec spec =
      load_case(write_case(text), std::vector<CaseOverride>{{"component.ball.mass_kg", {4.0}}});
  const engine::ComponentSpec& ball = spec.components.at(0);
  EXPECT_DOUBLE_EQ(ball.density_kg_m3 * engine::compute_mass_properties(ball.mesh).volume_m3, 4.0);
}

TEST(CaseOverrides, BadValuesMeetTheParsersChecksAtTheirLine) {
  // initial.altitude_km must be in [0, 1000]: the error is at the overridden value's line and names it.
  const InputError range = override_error(kBase, {{"initial.altitude_km", {2000.0}}});
  EXPECT_EQ(range.line, position_of(kBase, "altitude_km = 120.0").first) << range.what();
  EXPECT_EQ(range.key, "initial.altitude_km");
  EXPECT_NE(range.message.find("out of range"), std::string::npos) << range.what();
  EXPECT_NE(range.message.find("set by the override initial.altitude_km"), std::string::npos) << range.what();

  // An added line does not move the positions of errors below it: termination.time_s = -1 stays at its line.
  const std::string bad_time = replaced(kBase, "time_s = 100.0", "time_s = -1.0");
  const InputError shifted = override_error(bad_time, {{"initial.angular_velocity_deg_s", {0.0, 0.0, 1.0}}});
  EXPECT_EQ(shifted.line, position_of(bad_time, "time_s = -1.0").first) << shifted.what();
  EXPECT_EQ(shifted.column, position_of(bad_time, "-1.0").second) << shifted.what();
  EXPECT_EQ(shifted.key, "termination.time_s");
}

TEST(CaseOverrides, TargetsTheCaseCannotTake) {
  const fs::path file = write_case(kBase, "override_targets");
  // Each: key path, width, a part of the message.
  const std::vector<std::tuple<std::string, std::size_t, std::string>> bad{
      {"initial.altitud_km", 1, "not a case-file key"},
      {"initial.angular_velocity_deg_s", 1, "takes 3 numbers, not 1"},
      {"initial.altitude_km", 2, "takes 1 number, not 2"},
      {"engine.integrator", 1, "does not take numbers"},
      {"component.nosuch.mass_kg", 1, "no [[component]] with name \"nosuch\"; the case has: ball"},
      {"joint.bay.trigger.altitude_km", 1, "the case has no [[joint]]"},
      {"initial.altitude_km.x", 1, "initial.altitude_km is not a table"},
      {"initial", 1, "names a section"},
  };
  for (const auto& [key_path, width, message] : bad) {
    try {
      validate_override_target(file, key_path, width);
      ADD_FAILURE() << "accepted " << key_path;
    } catch (const InputError& error) {
      EXPECT_EQ(error.file, file.string());
      EXPECT_EQ(error.key, key_path);
      EXPECT_NE(error.message.find(message), std::string::npos) << error.what();
    }
  }
  for (const auto& [key_path, width] :
       std::vector<std::pair<std::string, std::size_t>>{{"initial.altitude_km", 1},
                                                        {"environment.density_factor", 1},
                                                        {"initial.angular_velocity_deg_s", 3},
                                                        {"initial.attitude.quaternion_wxyz", 4},
                                                        {"component.ball.density_kg_m3", 1}}) {
    EXPECT_NO_THROW(validate_override_target(file, key_path, width)) << key_path;
  }
  const InputError twice =
      override_error(kBase, {{"initial.altitude_km", {100.0}}, {"initial.altitude_km", {90.0}}});
  EXPECT_NE(twice.message.find("overridden twice"), std::string::npos) << twice.what();
}

// ---- assemblies ----

// Three 1 m cubes in a row touching at their faces, and a small sphere touching the last one.
const std::string kAssembly = kBase + R"([[component]]
name = "a"
shape = { type = "box", size_m = [1, 1, 1] }
material = "test_metal"
position_m = [10.0, 0.0, 0.0]
[[component]]
name = "b"
shape = { type = "box", size_m = [1, 1, 1] }
material = "test_metal"
position_m = [11.0, 0.0, 0.0]
[[component]]
name = "c"
shape = { type = "box", size_m = [1, 1, 1] }
material = "test_metal"
position_m = [12.0, 0.0, 0.0]
[[component]]
name = "d"
shape = { type = "sphere", radius_m = 0.2, subdivisions = 1 }
material = "test_metal"
position_m = [12.7, 0.0, 0.0]
[[joint]]
name = "ab"
components = ["a", "b"]
trigger = { altitude_km = 73.0 }
[[joint]]
name = "bc"
components = ["b", "c"]
trigger = { temperature_K = 900.0, component = "c" }
[[joint]]
name = "ball_to_a"
components = ["ball", "a"]
trigger = "none"
[[release]]
component = "d"
trigger = { time_s = 5 }
[[body_name]]
name = "main"
contains = "a"
)";

TEST(CaseFile, AssemblyIsRead) {
  const engine::CaseSpec spec = load_case(write_case(kAssembly, "assembly"));
  using Quantity = engine::TriggerSpec::Quantity;
  ASSERT_EQ(spec.joints.size(), 3u);
  EXPECT_EQ(spec.joints[0].name, "ab");
  EXPECT_EQ(spec.joints[0].components, (std::vector<std::size_t>{1, 2}));  // component order: ball a b c d
  EXPECT_EQ(spec.joints[0].trigger.quantity, Quantity::altitude);
  EXPECT_EQ(spec.joints[0].trigger.value, 73e3);  // km -> m
  EXPECT_EQ(spec.joints[1].trigger.quantity, Quantity::temperature);
  EXPECT_EQ(spec.joints[1].trigger.value, 900.0);
  EXPECT_EQ(spec.joints[1].trigger.component, 3u);
  EXPECT_EQ(spec.joints[2].trigger.quantity, Quantity::none);
  ASSERT_EQ(spec.releases.size(), 1u);
  EXPECT_EQ(spec.releases[0].component, 4u);
  // No hosts given: the one component it touches, c (bounding boxes meet at x = 12.5).
  EXPECT_EQ(spec.releases[0].hosts, (std::vector<std::size_t>{3}));
  EXPECT_EQ(spec.releases[0].trigger.quantity, Quantity::time);
  EXPECT_EQ(spec.releases[0].trigger.value, 5.0);
  ASSERT_EQ(spec.body_names.size(), 1u);
  EXPECT_EQ(spec.body_names[0].name, "main");
  EXPECT_EQ(spec.body_names[0].component, 1u);

  // Overrides reach triggers by joint name and by released component.
  const engine::CaseSpec changed =
      load_case(write_case(kAssembly, "assembly_override"),
                std::vector<CaseOverride>{{"joint.ab.trigger.altitude_km", {70.5}},
                                          {"release.d.trigger.time_s", {7.0}}});
  EXPECT_EQ(changed.joints[0].trigger.value, 70.5e3);
  EXPECT_EQ(changed.releases[0].trigger.value, 7.0);
  const fs::path file = write_case(kAssembly, "assembly_targets");
  EXPECT_NO_THROW(validate_override_target(file, "joint.bc.trigger.temperature_K", 1));
  try {
    validate_override_target(file, "joint.bc.trigger.altitude_km", 1);
    ADD_FAILURE() << "an altitude override of a temperature trigger was accepted";
  } catch (const InputError& error) {
    EXPECT_EQ(error.key, "joint.bc.trigger.altitude_km");
    EXPECT_NE(error.message.find("not on altitude_km"), std::string::npos) << error.what();
  }
}

TEST(CaseFileErrors, BadAssemblies) {
  expect_error(replaced(kAssembly, R"(components = ["a", "b"])", R"(components = ["a", "bb"])"), "\"bb\"",
               "joint[0].components", "unknown component \"bb\"; the case has: ball, a, b, c, d");
  expect_error(replaced(kAssembly, R"(components = ["a", "b"])", R"(components = ["a", "a"])"), "\"a\"]",
               "joint[0].components", "listed twice");
  expect_error(replaced(kAssembly, "name = \"bc\"", "name = \"ab\""), "name = \"ab\"\ncomponents = [\"b\"",
               "joint[1].name", "duplicate joint name (first used on line");
  expect_error(replaced(kAssembly, "trigger = { altitude_km = 73.0 }", "trigger = { pressure_Pa = 3.0 }"),
               "trigger = { pressure_Pa", "joint[0].trigger", "exactly one quantity");
  expect_error(replaced(kAssembly, "trigger = { altitude_km = 73.0 }",
                        "trigger = { altitude_km = 73.0, time_s = 3.0 }"),
               "trigger = { altitude_km = 73.0, time_s", "joint[0].trigger", "exactly one quantity");
  expect_error(replaced(kAssembly, "trigger = { altitude_km = 73.0 }",
                        "trigger = { altitude_km = 73.0, component = \"a\" }"),
               "\"a\" }", "joint[0].trigger.component", "only to a temperature_K trigger");
  expect_error(replaced(kAssembly, "component = \"c\" }", "component = \"x\" }"), "\"x\" }",
               "joint[1].trigger.component", "unknown component \"x\"");
  expect_error(replaced(kAssembly, "trigger = \"none\"", "trigger = \"never\""), "\"never\"",
               "joint[2].trigger", "unknown value \"never\"");
  expect_error(kAssembly + "[[release]]\ncomponent = \"d\"\ntrigger = \"none\"\n",
               "\"d\"\ntrigger = \"none\"", "release[1].component", "already released on line");
  expect_error(kAssembly + "[[body_name]]\nname = \"main\"\ncontains = \"b\"\n",
               "name = \"main\"\ncontains = \"b\"", "body_name[1].name", "duplicate body name");
  expect_error(kAssembly + "[[body_name]]\nname = \"b\"\ncontains = \"c\"\n",
               "name = \"b\"\ncontains = \"c\"", "body_name[1].name", "is the name of another component");
  // One component in two named bodies: both names would claim the body that holds it.
  expect_error(kAssembly + "[[body_name]]\nname = \"other\"\ncontains  = \"a\"\n", "contains  = \"a\"",
               "body_name[1].contains", "the component already names a body on line");
  expect_error(replaced(kAssembly, R"(components = ["a", "b"])", R"(components = ["a"])"),
               "components = [\"a\"]", "joint[0].components", "a joint joins at least two components");
  expect_error(replaced(kAssembly, "component = \"d\"\n", "component = \"d\"\nhosts = [\"d\"]\n"), "\"d\"]",
               "release[0].hosts", "a component is not its own host");
  // Moved away from everything, d touches nothing: its release has no host.
  expect_error(replaced(kAssembly, "position_m = [12.7, 0.0, 0.0]", "position_m = [30.0, 0.0, 0.0]"),
               "component = \"d\"", "release[0].component", "touches no other component");
  // A release could never free d from a host it is joined to by a joint that never fails.
  expect_error(replaced(kAssembly, "component = \"d\"\n", "component = \"d\"\nhosts = [\"c\"]\n") +
                   "[[joint]]\nname = \"weld\"\ncomponents = [\"c\", \"d\"]\ntrigger = \"none\"\n",
               "hosts = [", "release[0].hosts", "could never free it");
}

TEST(CaseFileErrors, SeparateBodiesMustNotOverlapAtTheStart) {
  // b moved 0.3 m into a: the centre of b's -x face lies 0.3 m deep in a (a's +x face is the nearest; the
  // y and z faces are 1/3 m away from the triangle centroids). a and b are joined by "ab", which can fail,
  // so they can be separate bodies. (0.3 to the rounding of coordinates near 10 m.)
  const std::string text =
      replaced(kAssembly, "position_m = [11.0, 0.0, 0.0]", "position_m = [10.7, 0.0, 0.0]");
  expect_error(text, "name = \"b\"", "component[2].name", "overlaps component \"a\" by 0.3000000000000");
  // Within the tolerance it is accepted.
  EXPECT_NO_THROW(load_case(write_case(text + "[assembly]\noverlap_tolerance_m = 0.31\n", "overlap_ok")));
  // Joined for good, they are one body and may overlap.
  EXPECT_NO_THROW(load_case(
      write_case(replaced(text, "trigger = { altitude_km = 73.0 }", "trigger = \"none\""), "overlap_rigid")));
}

// ---- the parser reads exactly the documented keys ----

TEST(CaseFile, KeysLookedUpEqualCaseKeys) {
  // Every branch of the parser, once: the examples plus the shapes, mesh, quaternion, table and cd-table
  // forms.
  const fs::path dir = fresh_temp_dir("config_keys");
  write_file(dir / "materials.toml", kMaterials);
  write_file(dir / "cube.stl", kCubeStl);
  write_file(dir / "cd.csv", "mach,cd\n0.0,1.0\n25.0,0.92\n");
  write_file(dir / "atmosphere.csv",
             "altitude_km,temperature_K,density_kg_m3,molar_mass_kg_mol\n60,247.0,3.1e-4,0.0289644\n"
             "130,469.0,8.2e-9,0.0250\n");
  const std::string shapes[] = {
      R"(shape = { type = "box", size_m = [1, 2, 3] })",
      R"(shape = { type = "hollow_box", size_m = [1, 2, 3], wall_thickness_m = 0.1, open_face = "+x" })",
      R"(shape = { type = "cylinder", radius_m = 1, length_m = 2, segments = 8 })",
      R"(shape = { type = "hollow_cylinder", outer_radius_m = 1, inner_radius_m = 0.5, length_m = 2, segments = 8 })",
      R"(shape = { type = "frustum", radius_start_m = 1, radius_end_m = 0.5, length_m = 2, segments = 8 })",
      R"(shape = { type = "sphere_cone", nose_radius_m = 0.1, base_radius_m = 0.15, half_angle_deg = 45, segments = 8 })",
      "mesh = \"cube.stl\"",
  };
  std::string components;
  int index = 0;
  for (const std::string& shape : shapes) {
    components += "[[component]]\nname = \"c" + std::to_string(index++) + "\"\n" + shape +
                  "\nmaterial = \"test_metal\"\n";
  }
  const std::string tail =
      "[[joint]]\nname = \"j\"\ncomponents = [\"c0\", \"c1\"]\ntrigger = { temperature_K = 900, component = "
      "\"c0\" }\n"
      "[[joint]]\nname = \"k\"\ncomponents = [\"c1\", \"c2\"]\ntrigger = { time_s = 1 }\n"
      "[[release]]\ncomponent = \"c3\"\nhosts = [\"c4\"]\ntrigger = { altitude_km = 70 }\n"
      "[[body_name]]\nname = \"main\"\ncontains = \"c0\"\n"
      "[assembly]\noverlap_tolerance_m = 1.0e6\n"
      "[collision]\nenabled = true\nrestitution = 0.3\nfriction = 0.2\niterations = 20\ntolerance = 1e-8\n"
      "stabilisation = \"baumgarte\"\nbaumgarte_beta = 0.2\nsplit_impulse_beta = 0.6\nslop_m = 1e-4\n"
      "margin_m = 2e-3\nskin_m = 5e-4\nrestitution_threshold_m_s = 0.1\nmax_contacts = 64\n"
      "max_candidates = 1000\nmax_interpenetration_m = 0.01\n"
      "[initial.attitude]\nquaternion_wxyz = [1, 0, 0, 0]\n"
      "[environment]\natmosphere = { table = \"atmosphere.csv\" }\n"
      "[engine]\npoint_mass = { reference_area_m2 = 1.0, cd_table = \"cd.csv\", table_variable = \"mach\" "
      "}\n";
  const fs::path branches = write_file(dir / "branches.toml", kBase + components + tail);

  std::set<std::string> looked_up;
  for (const fs::path& file : {source_dir() / "configs/examples/sphere.toml",
                               source_dir() / "configs/examples/point_mass_sphere.toml", branches}) {
    for (const std::string& key : keys_looked_up(file)) looked_up.insert(key);
  }
  const std::vector<std::string> keys = case_keys();
  const std::set<std::string> documented(keys.begin(), keys.end());
  EXPECT_EQ(documented.size(), keys.size()) << "case_keys() has duplicates";
  for (const std::string& key : looked_up)
    EXPECT_EQ(documented.count(key), 1u) << "read but not in case_keys(): " << key;
  for (const std::string& key : documented)
    EXPECT_EQ(looked_up.count(key), 1u) << "in case_keys() but never read: " << key;
}

}  // namespace
}  // namespace breakup::io
