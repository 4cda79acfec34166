#include "engine/model.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace breakup::engine {

Model build_model(const CaseSpec& spec) {
  assert(!spec.components.empty());
  Model model;
  model.environment = spec.environment;
  model.engine = spec.engine;
  model.initial = spec.initial;
  model.termination = spec.termination;
  model.output = spec.output;
  model.atmosphere = spec.environment.atmosphere == EnvironmentSpec::Atmosphere::table
                         ? Atmosphere::from_table(spec.environment.atmosphere_table)
                         : Atmosphere::ussa76();

  BodyModel body;
  body.name = spec.components.size() == 1 ? spec.components.front().name : spec.name;
  RigidMass total;
  double heaviest_kg = -1.0;
  for (const ComponentSpec& component : spec.components) {
    const RigidMass part = rigid_mass(compute_mass_properties(component.mesh), component.density_kg_m3);
    total = total.mass_kg > 0.0 ? combine(total, part) : part;
    append_mesh(body.mesh_B, component.mesh);
    if (part.mass_kg > heaviest_kg) {
      heaviest_kg = part.mass_kg;
      body.material = component.material;
    }
  }
  body.mass_kg = total.mass_kg;
  body.inertia_B_kg_m2 = total.inertia_kg_m2;
  body.com_in_vehicle_m = total.center_of_mass_m;
  transform_mesh(body.mesh_B, Mat3::Identity(), -total.center_of_mass_m);
  body.panels_B = compute_panels(body.mesh_B);
  for (double area : body.panels_B.area_m2) body.surface_area_m2 += area;
  body.reference_length_m = largest_extent_m(body.mesh_B);
  const Aabb box = bounding_box(body.mesh_B);
  body.nose_radius_m = spec.engine.nose_radius_m.value_or(0.5 * (box.max_m - box.min_m).minCoeff());
  body.point_mass = spec.engine.point_mass;
  if (body.point_mass && body.point_mass->table_variable == PointMassAero::Variable::knudsen) {
    for (auto& row : body.point_mass->cd_table)
      row.first = std::log10(row.first);  // interpolated in log10 Kn
  }
  model.bodies.push_back(std::move(body));
  return model;
}

State initial_state(const Model& model) {
  const InitialSpec& initial = model.initial;
  State state;
  state.dt_next_s = model.engine.dt_s;
  for (const BodyModel& body_model : model.bodies) {
    BodyState body;
    body.r_BF_F_m = geodetic_to_ecef({initial.latitude_rad, initial.longitude_rad, initial.altitude_m});
    const Mat3 R_FN = rotation_FN(initial.latitude_rad, initial.longitude_rad);
    // Earth-relative velocity from speed, flight-path angle and heading, in NED (physics.md §4.2: no omega x
    // r).
    const double gamma = initial.flight_path_angle_rad, chi = initial.heading_rad;
    const Vec3 v_N(initial.speed_m_s * std::cos(gamma) * std::cos(chi),
                   initial.speed_m_s * std::cos(gamma) * std::sin(chi), -initial.speed_m_s * std::sin(gamma));
    body.v_BF_F_m_s = R_FN * v_N;
    const auto& q = initial.q_NB_wxyz;
    body.q_FB = (Quat(R_FN) * Quat(q[0], q[1], q[2], q[3])).normalized();
    body.omega_BI_B_rad_s = initial.omega_BI_B_rad_s;
    body.temperature_K = initial.temperature_K;
    body.mass_kg = body_model.mass_kg;
    body.shadowed.assign(body_model.panels_B.area_m2.size(), 0);
    state.bodies.push_back(std::move(body));
  }
  return state;
}

}  // namespace breakup::engine
