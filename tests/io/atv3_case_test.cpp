// The ATV-3 / REBR-4 reference case (configs/atv3/nominal.toml): the component masses of the study's
// appendix table, the totals and the mass properties against the study's tab:ATV_mass; the joint graph
// (configs/atv3/README.md "Events and bodies") and the REBR inside the closed payload bay.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "engine/mesh.hpp"
#include "engine/model.hpp"
#include "io/case_file.hpp"
#include "tests/support/support.hpp"

namespace breakup {
namespace {

using engine::CaseSpec;
using engine::ComponentSpec;

/// One row of the study's appendix table tab:ATV_material and the components that model it.
struct TableRow {
  std::string label;
  double mass_each_kg;             ///< [kg] appendix mass of one item
  std::vector<std::string> names;  ///< components of the case file (one per item, or the parts of one item)
  bool parts_of_one_item = false;  ///< the components share one item's mass (the EPM cap's two cones)
};

std::vector<std::string> numbered(const std::string& stem, int count) {
  std::vector<std::string> names;
  for (int i = 1; i <= count; ++i) names.push_back(stem + std::to_string(i));
  return names;
}

std::vector<std::string> wing_parts(const std::string& part, int count) {
  std::vector<std::string> names;
  for (int wing = 1; wing <= 4; ++wing) {
    const std::string stem = "wing_" + std::to_string(wing) + "_" + part;
    if (count == 1) {
      names.push_back(stem);
    } else {
      for (const std::string& name : numbered(stem + "_", count)) names.push_back(name);
    }
  }
  return names;
}

// reference/000_d978bb6055074064.txt, appendix table tab:ATV_material ("ATV3 Model Material Properties").
std::vector<TableRow> appendix_table() {
  return {
      {"Russian Docking System", 161.0, {"docking_system"}},
      {"EPM Cap", 472.0, {"epm_cap_front_cone", "epm_cap_rear_cone"}, true},
      {"EPM Walls", 1214.0, {"epm_walls"}},
      {"EPM Racks", 1387.0, numbered("epm_rack_", 4)},
      {"EPM Rack Mounts", 299.0, numbered("epm_rack_mount_", 4)},
      {"EEB Walls", 573.0, {"eeb_walls"}},
      {"EEB Baseplate", 687.0, {"eeb_baseplate"}},
      {"EEB Yellow Tanks", 13.0, numbered("eeb_yellow_tank_", 6)},
      {"EEB Green Tanks", 50.0, numbered("eeb_green_tank_", 4)},
      {"EEB Small Black Tanks", 4.0, numbered("eeb_small_black_tank_", 3)},
      {"EEB Large Black Tanks", 286.0, numbered("eeb_large_black_tank_", 3)},
      {"Equipped Avionics Bay", 418.0, {"avionics_bay"}},
      {"EPB Walls", 620.0, {"epb_walls"}},
      {"EPB Upper Tank Plate", 543.0, {"epb_upper_tank_plate"}},
      {"EPB Lower Tank Plate", 1020.0, {"epb_lower_tank_plate"}},
      {"EPB MMH Tanks", 309.0, numbered("epb_mmh_tank_", 2)},
      {"EPB MON Tanks", 326.0, numbered("epb_mon_tank_", 2)},
      {"EPB COPV Tanks", 110.0, numbered("epb_copv_tank_", 2)},
      {"SDM Walls", 196.0, {"sdm_walls"}},
      {"SDM Thruster Plate", 396.0, {"sdm_thruster_plate"}},
      {"Thruster Assembly", 45.0, numbered("sdm_thruster_", 4)},
      {"Thruster Nozzle", 78.0, numbered("sdm_nozzle_", 4)},
      {"Solar Array Panels", 8.0, wing_parts("panel", 4)},
      {"Solar Array Joints", 5.0, wing_parts("joint", 3)},
      {"Solar Array Mounts", 9.0, wing_parts("mount", 1)},
      {"REBR", 4.0, {"rebr"}},
  };
}

double component_mass_kg(const ComponentSpec& component) {
  return component.density_kg_m3 * engine::compute_mass_properties(component.mesh).volume_m3;
}

bool is_solar_array(const std::string& name) {
  return name.rfind("wing_", 0) == 0;
}

CaseSpec load_nominal() {
  return io::load_case(test::source_dir() / "configs/atv3/nominal.toml");
}

/// The whole vehicle as one rigid body (parallel-axis sums of the components), with or without the wings.
engine::RigidMass vehicle_mass(const CaseSpec& spec, bool with_solar_arrays) {
  engine::RigidMass total;
  for (const ComponentSpec& component : spec.components) {
    if (!with_solar_arrays && is_solar_array(component.name)) continue;
    const engine::RigidMass part =
        engine::rigid_mass(engine::compute_mass_properties(component.mesh), component.density_kg_m3);
    total = total.mass_kg > 0.0 ? engine::combine(total, part) : part;
  }
  return total;
}

// [m] Vehicle length: the docking-probe tip is x = 0, the aft face of the SDM cone x = 10.269 m
// (reference/physics.md §5: 10.269 m with the docking probe extended).
constexpr double kVehicleLength_m = 10.269;

/// A study row of tab:ATV_mass.
struct StudyMass {
  double mass_kg, cog_m, ixx, iyy, izz;
};
constexpr StudyMass kStudyWithArrays{16540.0, 4.26, 56130.0, 104930.0, 112160.0};
constexpr StudyMass kStudyWithoutArrays{16325.0, 4.29, 44620.0, 101950.0, 100910.0};

double deviation_percent(double value, double reference) {
  return 100.0 * (value / reference - 1.0);
}

void print_comparison(const char* label, const engine::RigidMass& body, const StudyMass& study) {
  const double cog_from_aft_m = kVehicleLength_m - body.center_of_mass_m.x();
  std::printf("%s: mass %.3f kg (study %.0f, %+.2f %%)\n", label, body.mass_kg, study.mass_kg,
              deviation_percent(body.mass_kg, study.mass_kg));
  std::printf("  CoG x %.4f m from the docking end = %.4f m from the aft end (study %.2f, %+.1f %%)\n",
              body.center_of_mass_m.x(), cog_from_aft_m, study.cog_m,
              deviation_percent(cog_from_aft_m, study.cog_m));
  const double reference[3] = {study.ixx, study.iyy, study.izz};
  for (int axis = 0; axis < 3; ++axis) {
    const double value = body.inertia_kg_m2(axis, axis);
    std::printf("  I%c%c %.0f kg m^2 (study %.0f, %+.1f %%)\n", "xyz"[axis], "xyz"[axis], value,
                reference[axis], deviation_percent(value, reference[axis]));
  }
}

TEST(Atv3Case, EveryComponentHasItsAppendixMass) {
  const CaseSpec spec = load_nominal();
  std::map<std::string, const ComponentSpec*> by_name;
  for (const ComponentSpec& component : spec.components) by_name[component.name] = &component;

  std::size_t covered = 0;
  double table_total_kg = 0.0;
  for (const TableRow& row : appendix_table()) {
    double row_kg = 0.0;
    for (const std::string& name : row.names) {
      ASSERT_EQ(by_name.count(name), 1u) << name;
      const ComponentSpec& component = *by_name.at(name);
      const double mass_kg = component_mass_kg(component);
      row_kg += mass_kg;
      ++covered;
      if (name == "rebr") {
        // No mass_kg: the carbon ablator's 562 kg/m^3 (the appendix component density) times the
        // sphere-cone's mesh volume; its half angle was chosen so that the product is 4 kg.
        EXPECT_EQ(component.density_kg_m3, 562.0);
        EXPECT_NEAR(mass_kg, row.mass_each_kg, 1e-5);
      } else if (!row.parts_of_one_item) {
        // mass_kg: density = mass / volume, so density * volume is the table value up to rounding.
        EXPECT_NEAR(mass_kg, row.mass_each_kg, 1e-9 * row.mass_each_kg) << name;
      }
      std::printf("  %-24s %-22s %10.4f kg  %10.2f kg/m^3\n", name.c_str(), component.material.name.c_str(),
                  mass_kg, component.density_kg_m3);
    }
    const double expected_row_kg =
        row.parts_of_one_item ? row.mass_each_kg : row.mass_each_kg * row.names.size();
    EXPECT_NEAR(row_kg, expected_row_kg, 1e-5) << row.label;
    table_total_kg += expected_row_kg;
  }
  EXPECT_EQ(covered, spec.components.size()) << "every component of the case belongs to one table row";

  // The appendix rows sum to 16,402 kg (224 kg of solar arrays): 138 kg (0.8 %) below tab:ATV_mass's
  // 16,540 kg; the study does not say what the difference is.
  EXPECT_DOUBLE_EQ(table_total_kg, 16402.0);
  EXPECT_NEAR(vehicle_mass(spec, true).mass_kg, 16402.0, 1e-5);
  EXPECT_NEAR(vehicle_mass(spec, false).mass_kg, 16402.0 - 16.0 * 8.0 - 12.0 * 5.0 - 4.0 * 9.0, 1e-5);
}

// The study's CoG (tab:ATV_mass) is read as measured from the aft end: with the solar arrays the CoG
// moves from 4.29 to 4.26 m, towards the origin, and the arrays sit on the service module at the aft end,
// so the study's x grows from the aft end forwards. Measured from the docking end our CoG is 6.2 m.
TEST(Atv3Case, CentreOfMassAndAxialInertiaAreWithinTenPercentOfTheStudy) {
  const CaseSpec spec = load_nominal();
  const engine::RigidMass with_arrays = vehicle_mass(spec, true);
  const engine::RigidMass without_arrays = vehicle_mass(spec, false);
  print_comparison("with solar arrays", with_arrays, kStudyWithArrays);
  print_comparison("without solar arrays", without_arrays, kStudyWithoutArrays);

  for (const auto& [body, study] :
       {std::pair{&with_arrays, kStudyWithArrays}, std::pair{&without_arrays, kStudyWithoutArrays}}) {
    const double cog_from_aft_m = kVehicleLength_m - body->center_of_mass_m.x();
    EXPECT_NEAR(cog_from_aft_m, study.cog_m, 0.10 * study.cog_m);
    EXPECT_NEAR(body->inertia_kg_m2(0, 0), study.ixx, 0.10 * study.ixx);
    // Axisymmetric but for the two COPV tanks and the REBR: centre of mass on the axis within 1 mm.
    EXPECT_NEAR(body->center_of_mass_m.y(), 0.0, 1e-3);
    EXPECT_NEAR(body->center_of_mass_m.z(), 0.0, 1e-3);
  }
}

// The solar arrays' share: tab:ATV_mass's two rows differ by dIxx = 11,510, dIyy = 2,980 and dIzz = 11,250
// kg m^2; the wings lie in the y-z plane, so dIxx is about dIyy + dIzz less twice the shift term, and the
// split between dIyy and dIzz sets the wings' angle from the y axis (22 deg, configs/atv3/README.md).
TEST(Atv3Case, SolarArrayInertiaIncrementsMatchTheStudyWithinFifteenPercent) {
  const CaseSpec spec = load_nominal();
  const engine::RigidMass with_arrays = vehicle_mass(spec, true);
  const engine::RigidMass without_arrays = vehicle_mass(spec, false);
  const double study_increment[3] = {kStudyWithArrays.ixx - kStudyWithoutArrays.ixx,
                                     kStudyWithArrays.iyy - kStudyWithoutArrays.iyy,
                                     kStudyWithArrays.izz - kStudyWithoutArrays.izz};
  for (int axis = 0; axis < 3; ++axis) {
    const double increment = with_arrays.inertia_kg_m2(axis, axis) - without_arrays.inertia_kg_m2(axis, axis);
    std::printf("  dI%c%c %.0f kg m^2 (study %.0f, %+.1f %%)\n", "xyz"[axis], "xyz"[axis], increment,
                study_increment[axis], deviation_percent(increment, study_increment[axis]));
    EXPECT_NEAR(increment, study_increment[axis], 0.15 * study_increment[axis]);
  }
}

// The transverse inertias are 44-47 % above the study's (configs/atv3/README.md, "Mass properties"): the
// study's Iyy - Ixx/2 implies an rms axial mass spread of 2.21 m about the CoG; the appendix masses at the
// module stations of a 10.27 m ATV give 2.8 m. Checked here against the README's closed-form values for
// the same layout with smooth (not faceted) primitives: the faceting moves them by less than 0.5 %.
TEST(Atv3Case, TransverseInertiaIsTheDocumentedLayoutsValue) {
  const CaseSpec spec = load_nominal();
  const engine::RigidMass with_arrays = vehicle_mass(spec, true);
  const engine::RigidMass without_arrays = vehicle_mass(spec, false);
  EXPECT_NEAR(with_arrays.inertia_kg_m2(1, 1), 151168.0, 0.005 * 151168.0);
  EXPECT_NEAR(with_arrays.inertia_kg_m2(2, 2), 159669.0, 0.005 * 159669.0);
  EXPECT_NEAR(without_arrays.inertia_kg_m2(1, 1), 147837.0, 0.005 * 147837.0);
  EXPECT_NEAR(without_arrays.inertia_kg_m2(2, 2), 147757.0, 0.005 * 147757.0);
  const double spread_m =
      std::sqrt((without_arrays.inertia_kg_m2(1, 1) - 0.5 * without_arrays.inertia_kg_m2(0, 0)) /
                without_arrays.mass_kg);
  const double study_spread_m =
      std::sqrt((kStudyWithoutArrays.iyy - 0.5 * kStudyWithoutArrays.ixx) / kStudyWithoutArrays.mass_kg);
  std::printf("  rms axial spread about the CoG: %.3f m (study %.3f m)\n", spread_m, study_spread_m);
  EXPECT_NEAR(study_spread_m, 2.209, 1e-3);
}

// configs/atv3/README.md "Events and bodies": one body at the start; with every trigger fired, 20 bodies
// (equipped bay, cap, propulsion bay, REBR, and each wing in four pieces) under their documented names.
TEST(Atv3Case, JointGraphGivesTheDocumentedBodies) {
  const engine::Model model = engine::build_model(load_nominal());
  ASSERT_EQ(model.bodies.size(), 1u);
  EXPECT_EQ(model.bodies.front().components.size(), 83u);
  // 3 module structures, 2 separations, 7 joints per wing (root, inboard, 2 segments, 3 hinges), 1 release
  ASSERT_EQ(model.assembly.triggers.size(), 5u + 4u * 7u + 1u);
  std::vector<std::uint8_t> fired(model.assembly.triggers.size(), 0);
  for (std::size_t t = 0; t < fired.size(); ++t) {
    fired[t] = model.assembly.triggers[t].spec.quantity == engine::TriggerSpec::Quantity::none ? 0 : 1;
  }
  std::vector<std::size_t> group(model.components.size());
  engine::partition(model.assembly, fired, group);
  std::map<std::string, std::size_t> sizes;
  for (const std::vector<std::size_t>& members : engine::groups_of(group)) {
    sizes[engine::body_name(model, members)] = members.size();
  }
  const std::map<std::string, std::size_t> expected{{"equipped_bay", 28},
                                                    {"cap", 3},
                                                    {"propulsion_bay", 19},
                                                    {"rebr", 1},
                                                    {"wing_1", 3},
                                                    {"wing_1_panel_2+wing_1_joint_2", 2},
                                                    {"wing_1_panel_3+wing_1_joint_3", 2},
                                                    {"wing_1_panel_4", 1},
                                                    {"wing_2", 3},
                                                    {"wing_2_panel_2+wing_2_joint_2", 2},
                                                    {"wing_2_panel_3+wing_2_joint_3", 2},
                                                    {"wing_2_panel_4", 1},
                                                    {"wing_3", 3},
                                                    {"wing_3_panel_2+wing_3_joint_2", 2},
                                                    {"wing_3_panel_3+wing_3_joint_3", 2},
                                                    {"wing_3_panel_4", 1},
                                                    {"wing_4", 3},
                                                    {"wing_4_panel_2+wing_4_joint_2", 2},
                                                    {"wing_4_panel_3+wing_4_joint_3", 2},
                                                    {"wing_4_panel_4", 1}};
  EXPECT_EQ(sizes, expected);
}

// The payload bay (README): the racks' aisle |y|, |z| <= 1.15 m between the cap's aft face x = 1.728 m and
// the EEB's front face x = 6.512 m. Every REBR vertex starts inside it, 2 cm above the lower rack (z = -1.15
// m).
TEST(Atv3Case, RebrStartsInsideTheClosedBay) {
  const engine::Model model = engine::build_model(load_nominal());
  const engine::ComponentModel* rebr = nullptr;
  for (const engine::ComponentModel& component : model.components) {
    if (component.name == "rebr") rebr = &component;
  }
  ASSERT_NE(rebr, nullptr);
  double lowest_z = 1e9, clearance = 1e9;
  for (const engine::Vec3& v : rebr->mesh_V.vertices_m) {
    lowest_z = std::min(lowest_z, v.z());
    clearance =
        std::min({clearance, v.x() - 1.728, 6.512 - v.x(), 1.15 - std::abs(v.y()), 1.15 - std::abs(v.z())});
  }
  EXPECT_NEAR(lowest_z, -1.13, 1e-9);
  EXPECT_NEAR(clearance, 0.02, 1e-9);
}

}  // namespace
}  // namespace breakup
