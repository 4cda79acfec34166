// Components for hand-built test cases (engine only, no material library).
#pragma once

#include <string>
#include <utility>

#include "engine/mesh.hpp"
#include "engine/primitives.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

/// `mesh` moved by `position_m` [m, vehicle frame], of uniform density [kg/m^3], in a plain test material:
/// cp 900 J/(kg K), emissivity 0.5, latent heat 4e5 J/kg, melting at `melt_temperature_K` [K].
inline ComponentSpec test_component(const std::string& name, TriangleMesh mesh,
                                    const Vec3& position_m = Vec3::Zero(), double density_kg_m3 = 2700.0,
                                    double melt_temperature_K = 5000.0) {
  ComponentSpec spec;
  spec.name = name;
  transform_mesh(mesh, Mat3::Identity(), position_m);
  spec.mesh = std::move(mesh);
  spec.density_kg_m3 = density_kg_m3;
  spec.material.name = "test";
  spec.material.cp_J_kgK_by_K = {{300.0, 900.0}};
  spec.material.emissivity_by_K = {{300.0, 0.5}};
  spec.material.melt_temperature_K = melt_temperature_K;
  spec.material.latent_heat_J_kg = 4e5;
  return spec;
}

}  // namespace breakup::engine
