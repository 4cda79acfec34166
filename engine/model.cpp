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
                         ? Atmosphere::from_table(spec.environment.atmosphere_table, spec.engine.aero.gas)
                         : Atmosphere::ussa76(spec.engine.aero.gas);
  model.assembly = build_assembly(spec);
  model.body_names = spec.body_names;
  model.case_name = spec.name;
  model.collision = spec.collision;
  for (const ComponentSpec& component : spec.components) {
    model.components.push_back({component.name, component.mesh,
                                rigid_mass(compute_mass_properties(component.mesh), component.density_kg_m3),
                                component.material, component.collision_mesh.value_or(component.mesh)});
  }
  std::vector<std::size_t> group(spec.components.size());
  partition(model.assembly, std::vector<std::uint8_t>(model.assembly.triggers.size(), 0), group);
  for (const std::vector<std::size_t>& members : groups_of(group))
    model.bodies.push_back(build_body(model, members));
  return model;
}

BodyModel build_body(const Model& model, std::span<const std::size_t> components) {
  BodyModel body;
  body.name = body_name(model, components);
  body.components.assign(components.begin(), components.end());
  RigidMass total;
  double heaviest_kg = -1.0;
  for (std::size_t c : components) {
    const ComponentModel& component = model.components[c];
    total = total.mass_kg > 0.0 ? combine(total, component.mass) : component.mass;
    append_mesh(body.mesh_B, component.mesh_V);
    append_mesh(body.collision_mesh_B, component.collision_mesh_V);
    if (component.mass.mass_kg > heaviest_kg) {
      heaviest_kg = component.mass.mass_kg;
      body.material = component.material;
    }
  }
  body.mass_kg = total.mass_kg;
  body.inertia_B_kg_m2 = total.inertia_kg_m2;
  body.com_in_vehicle_m = total.center_of_mass_m;
  transform_mesh(body.mesh_B, Mat3::Identity(), -total.center_of_mass_m);
  transform_mesh(body.collision_mesh_B, Mat3::Identity(), -total.center_of_mass_m);
  body.panels_B = compute_panels(body.mesh_B);
  body.aero_panels_B = make_aero_panels(body.panels_B);
  for (double area : body.panels_B.area_m2) body.surface_area_m2 += area;
  body.reference_length_m = largest_extent_m(body.mesh_B);
  for (const Vec3& vertex : body.mesh_B.vertices_m)
    body.bounding_radius_m = std::max(body.bounding_radius_m, vertex.norm());
  const Aabb box = bounding_box(body.mesh_B);
  body.nose_radius_m = model.engine.nose_radius_m.value_or(0.5 * (box.max_m - box.min_m).minCoeff());
  body.point_mass = model.engine.point_mass;
  if (body.point_mass && body.point_mass->table_variable == PointMassAero::Variable::knudsen) {
    for (auto& row : body.point_mass->cd_table)
      row.first = std::log10(row.first);  // interpolated in log10 Kn
  }
  if (model.engine.aero.heat_flux_bridge_ends == HeatFluxBridgeEnds::limit_altitude && !body.point_mass) {
    body.heat_bridge_ends = heat_bridge_ends(model.atmosphere, model.environment.density_factor,
                                             body.reference_length_m, model.engine.aero);
  }
  body.solid_B = build_body_solid(model, body);
  return body;
}

std::string body_name(const Model& model, std::span<const std::size_t> components) {
  std::string named;
  for (const BodyNameSpec& entry : model.body_names) {
    if (std::binary_search(components.begin(), components.end(), entry.component)) {
      named += (named.empty() ? "" : "+") + entry.name;
    }
  }
  if (!named.empty()) return named;
  if (components.size() == 1) return model.components[components.front()].name;
  if (components.size() == model.components.size()) return model.case_name;
  std::string joined;
  for (std::size_t c : components) joined += (joined.empty() ? "" : "+") + model.components[c].name;
  return joined;
}

std::size_t body_capacity(const Model& model) {
  return model.bodies.size() + 2 * (model.components.size() - 1);
}

State initial_state(const Model& model) {
  const InitialSpec& initial = model.initial;
  State state;
  state.dt_next_s = model.engine.dt_s;
  state.fired.assign(model.assembly.triggers.size(), 0);
  state.bodies.reserve(body_capacity(model));

  // The entry state is that of the whole vehicle's centre of mass; each body moves rigidly with it.
  double vehicle_mass_kg = 0.0;
  Vec3 vehicle_com_m = Vec3::Zero();
  for (const BodyModel& body : model.bodies) {
    vehicle_mass_kg += body.mass_kg;
    vehicle_com_m += body.mass_kg * body.com_in_vehicle_m;
  }
  vehicle_com_m /= vehicle_mass_kg;

  const Vec3 r_F = geodetic_to_ecef({initial.latitude_rad, initial.longitude_rad, initial.altitude_m});
  const Mat3 R_FN = rotation_FN(initial.latitude_rad, initial.longitude_rad);
  // Earth-relative velocity from speed, flight-path angle and heading, in NED (physics.md §4.2: no omega x
  // r).
  const double gamma = initial.flight_path_angle_rad, chi = initial.heading_rad;
  const Vec3 v_N(initial.speed_m_s * std::cos(gamma) * std::cos(chi),
                 initial.speed_m_s * std::cos(gamma) * std::sin(chi), -initial.speed_m_s * std::sin(gamma));
  const auto& q = initial.q_NB_wxyz;
  const Quat q_FB = (Quat(R_FN) * Quat(q[0], q[1], q[2], q[3])).normalized();
  // Points of the vehicle move relative to the Earth at omega_BI minus the Earth's rate.
  const Vec3 omega_E_F(0.0, 0.0, model.environment.earth_rate_rad_s);
  const RigidMotion vehicle{r_F, R_FN * v_N, q_FB * initial.omega_BI_B_rad_s - omega_E_F};

  for (const BodyModel& body_model : model.bodies) {
    BodyState body;
    body.model = std::make_shared<const BodyModel>(body_model);
    const Vec3 offset_F = q_FB * (body_model.com_in_vehicle_m - vehicle_com_m);
    const RigidMotion motion = split_motion(vehicle, model.bodies.size() == 1 ? r_F : r_F + offset_F);
    body.r_BF_F_m = motion.r_m;
    body.v_BF_F_m_s = motion.v_m_s;
    body.q_FB = q_FB;
    body.omega_BI_B_rad_s = initial.omega_BI_B_rad_s;
    body.temperature_K = initial.temperature_K;
    body.mass_kg = body_model.mass_kg;
    body.shadowed.assign(body_model.panels_B.area_m2.size(), 0);
    start_budgets(body, Quat::Identity());  // t = 0: the inertial axes are the Earth-fixed ones
    state.bodies.push_back(std::move(body));
  }
  return state;
}

KineticEnergy kinetic_energy(const BodyState& body) {
  const BodyModel& model = *body.model;
  const double mass_kg = body.mass_kg;
  if (!(mass_kg > 0.0)) return {};
  const Mat3 inertia = model.inertia_B_kg_m2 * (mass_kg / model.mass_kg);
  return {0.5 * mass_kg * body.v_BF_F_m_s.squaredNorm(),
          0.5 * body.omega_BI_B_rad_s.dot(inertia * body.omega_BI_B_rad_s)};
}

Quat rotation_IF(double earth_rate_rad_s, double t_s) {
  return Quat(Eigen::AngleAxisd(earth_rate_rad_s * t_s, Vec3::UnitZ()));
}

Vec3 angular_momentum_I(const BodyState& body, const Quat& q_IF) {
  const BodyModel& model = *body.model;
  if (!(body.mass_kg > 0.0)) return Vec3::Zero();
  const Mat3 inertia = model.inertia_B_kg_m2 * (body.mass_kg / model.mass_kg);
  return q_IF * (body.q_FB * (inertia * body.omega_BI_B_rad_s));
}

void start_budgets(BodyState& body, const Quat& q_IF) {
  const KineticEnergy energy = kinetic_energy(body);
  body.budget = EnergyBudget{};
  body.budget.translation.created_J = energy.translation_J;
  body.budget.rotation.created_J = energy.rotation_J;
  body.momentum_budget = AngularMomentumBudget{};
  body.momentum_budget.created_I_N_m_s = angular_momentum_I(body, q_IF);
}

}  // namespace breakup::engine
